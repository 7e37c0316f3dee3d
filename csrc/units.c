/* Units of parameter values: `pcrack=330bar`, `D=130cc`, `speed=2000rpm`, table points
 * `[0:0, 5mm:1.2cm2]`. One table of accepted spellings, each with its SI unit (the unit
 * string of the parameter tables) and its conversion; values are converted to SI once, as
 * the netlist is read, and checked against the parameter's unit.
 *
 * The conversion of a number N written with unit U (`N` as the plain-number grammar of
 * exh_parse_number reads it):
 *   - U's power of ten p shifts N's decimal exponent: `32.3MPa` is read as `32.3e6`, the
 *     double nearest to the decimal value, exactly as if written in SI;
 *   - then, for units that are not decimal multiples, one multiplication by `mul` and one
 *     division by `div`, in that order (`2000rpm` = 2000 * (2 pi) / 60, `224L/min` =
 *     224e-3 / 60, `69deg` = 69 * pi / 180).
 * A number without a unit takes the plain path (exh_parse_number), bit for bit as before.
 * Spellings are case-sensitive (mbar and Mbar differ, as MPa and mPa); the unit follows the
 * number without a space. */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

typedef struct {
  const char* spelling; /* as written after the number */
  const char* si;       /* the SI unit it converts to: a parameter table's unit string */
  int pow10;            /* decimal exponent shift */
  double mul, div;      /* then * mul / div (1, 1: none) */
  const char* exact;    /* the factor as documented */
  int shown;            /* excahyd info shows values of its quantity in this unit */
} exh_unit;

#define DEC(s, si, p, ex) {s, si, p, 1.0, 1.0, ex, 0}
#define DECS(s, si, p, ex) {s, si, p, 1.0, 1.0, ex, 1}
#define TWO_PI (2.0 * EXH_PI)
/* 1 psi = 0.45359237 kg * 9.80665 m/s^2 / (0.0254 m)^2 = 6894.757293168361... Pa */
#define PSI 6894.757293168361

static const exh_unit units[] = {
    /* pressure */
    DEC("Pa", "Pa", 0, "1"),
    DEC("kPa", "Pa", 3, "1e3"),
    DEC("MPa", "Pa", 6, "1e6"),
    DECS("GPa", "Pa", 9, "1e9"),
    DECS("bar", "Pa", 5, "1e5"),
    DEC("mbar", "Pa", 2, "1e2"),
    {"psi", "Pa", 0, PSI, 1.0, "6894.757293168361 (0.45359237 * 9.80665 / 0.0254^2)", 0},
    /* flow */
    DEC("m^3/s", "m^3/s", 0, "1"),
    DEC("m3/s", "m^3/s", 0, "1"),
    {"L/min", "m^3/s", -3, 1.0, 60.0, "1e-3 / 60", 1},
    DEC("L/s", "m^3/s", -3, "1e-3"),
    /* displacement */
    DEC("m^3/rev", "m^3/rev", 0, "1"),
    DEC("m3/rev", "m^3/rev", 0, "1"),
    DECS("cc", "m^3/rev", -6, "1e-6"),
    DEC("cc/rev", "m^3/rev", -6, "1e-6"),
    DEC("cm^3/rev", "m^3/rev", -6, "1e-6"),
    DEC("cm3/rev", "m^3/rev", -6, "1e-6"),
    /* volume */
    DEC("m^3", "m^3", 0, "1"),
    DEC("m3", "m^3", 0, "1"),
    DECS("L", "m^3", -3, "1e-3"),
    DECS("mL", "m^3", -6, "1e-6"),
    DEC("cm^3", "m^3", -6, "1e-6"),
    DEC("cm3", "m^3", -6, "1e-6"),
    /* angular speed */
    DEC("rad/s", "rad/s", 0, "1"),
    {"rpm", "rad/s", 0, TWO_PI, 60.0, "2 pi / 60", 1},
    {"Hz", "rad/s", 0, TWO_PI, 1.0, "2 pi", 0},
    /* length */
    DEC("m", "m", 0, "1"),
    DEC("cm", "m", -2, "1e-2"),
    DECS("mm", "m", -3, "1e-3"),
    /* area */
    DEC("m^2", "m^2", 0, "1"),
    DEC("m2", "m^2", 0, "1"),
    DEC("cm^2", "m^2", -4, "1e-4"),
    DEC("cm2", "m^2", -4, "1e-4"),
    DECS("mm^2", "m^2", -6, "1e-6"),
    DEC("mm2", "m^2", -6, "1e-6"),
    /* velocity */
    DEC("m/s", "m/s", 0, "1"),
    DEC("mm/s", "m/s", -3, "1e-3"),
    /* force, torque, power, mass, time, angle */
    DEC("N", "N", 0, "1"),
    DEC("kN", "N", 3, "1e3"),
    DEC("N*m", "N*m", 0, "1"),
    DEC("kN*m", "N*m", 3, "1e3"),
    DEC("W", "W", 0, "1"),
    DECS("kW", "W", 3, "1e3"),
    DEC("kg", "kg", 0, "1"),
    DEC("g", "kg", -3, "1e-3"),
    DEC("s", "s", 0, "1"),
    DEC("ms", "s", -3, "1e-3"),
    {"min", "s", 0, 60.0, 1.0, "60", 0},
    {"h", "s", 0, 3600.0, 1.0, "3600", 0},
    DEC("rad", "rad", 0, "1"),
    {"deg", "rad", 0, EXH_PI, 180.0, "pi / 180", 1},
    /* fluid properties */
    DEC("kg/m^3", "kg/m^3", 0, "1"),
    DEC("kg/m3", "kg/m^3", 0, "1"),
    DEC("m^2/s", "m^2/s", 0, "1"),
    DEC("m2/s", "m^2/s", 0, "1"),
    DECS("cSt", "m^2/s", -6, "1e-6"),
    DEC("mm^2/s", "m^2/s", -6, "1e-6"),
    DEC("mm2/s", "m^2/s", -6, "1e-6"),
    /* the other units of the parameter tables, in SI only */
    DEC("N*s/m", "N*s/m", 0, "1"),
    DEC("N/m", "N/m", 0, "1"),
    DEC("N/Pa", "N/Pa", 0, "1"),
    DEC("N*m/rad", "N*m/rad", 0, "1"),
    DEC("N*m*s/rad", "N*m*s/rad", 0, "1"),
    DEC("m^3/(s*Pa)", "m^3/(s*Pa)", 0, "1"),
    DEC("K", "K", 0, "1"),
    DEC("K^-1", "K^-1", 0, "1"),
    DEC("kg*m^2", "kg*m^2", 0, "1"),
    DEC("J/kg", "J/kg", 0, "1"),
    DEC("MJ/kg", "J/kg", 6, "1e6"),
};
#define NUNIT ((int)(sizeof units / sizeof units[0]))

/* what each SI unit of the parameter tables measures, for messages */
static const struct {
  const char* si;
  const char* noun;
} quantities[] = {
    {"Pa", "a pressure"},           {"m^3/s", "a flow"},
    {"m^3/rev", "a displacement"},  {"m^3", "a volume"},
    {"rad/s", "an angular speed"},  {"m", "a length"},
    {"m^2", "an area"},             {"m/s", "a velocity"},
    {"N", "a force"},               {"N*m", "a torque"},
    {"W", "a power"},               {"kg", "a mass"},
    {"s", "a time"},                {"rad", "an angle"},
    {"kg/m^3", "a density"},        {"m^2/s", "a kinematic viscosity"},
    {"N*s/m", "a damping"},         {"N/m", "a stiffness"},
    {"N/Pa", "a force per pressure"}, {"N*m/rad", "a torsional stiffness"},
    {"N*m*s/rad", "a torsional damping"}, {"m^3/(s*Pa)", "a leakage coefficient"},
    {"K", "a temperature"},         {"K^-1", "a thermal expansion coefficient"},
    {"kg*m^2", "a moment of inertia"}, {"J/kg", "a heating value"},
    {"-", "dimensionless"},
};

const char* exh_quantity(const char* si) {
  for (size_t i = 0; i < sizeof quantities / sizeof quantities[0]; i++)
    if (strcmp(quantities[i].si, si) == 0) return quantities[i].noun;
  return NULL;
}

static const exh_unit* find_unit(const char* s) {
  for (int i = 0; i < NUNIT; i++)
    if (strcmp(units[i].spelling, s) == 0) return &units[i];
  return NULL;
}

int exh_is_unit(const char* s) { return find_unit(s) != NULL; }

/* length of the number at the start of s by the plain-number grammar
 * [+-] digits [. digits] [(e|E) [+-] digits] with at least one digit; 0 when none */
static size_t number_length(const char* s) {
  const char* p = s;
  if (*p == '+' || *p == '-') p++;
  int nd = 0;
  while (isdigit((unsigned char)*p)) p++, nd++;
  if (*p == '.') {
    p++;
    while (isdigit((unsigned char)*p)) p++, nd++;
  }
  if (!nd) return 0;
  if (*p == 'e' || *p == 'E') {
    const char* q = p + 1;
    if (*q == '+' || *q == '-') q++;
    if (isdigit((unsigned char)*q)) {
      while (isdigit((unsigned char)*q)) q++;
      p = q;
    }
  }
  return (size_t)(p - s);
}

/* equal but for the case of letters */
static int same_letters(const char* a, const char* b) {
  for (; *a && *b; a++, b++)
    if (tolower((unsigned char)*a) != tolower((unsigned char)*b)) return 0;
  return *a == *b;
}

/* equal but for two neighbouring characters swapped ("bra" for "bar") */
static int swapped(const char* a, const char* b) {
  size_t n = strlen(a), i = 0;
  if (strlen(b) != n) return 0;
  while (i < n && a[i] == b[i]) i++;
  return i + 1 < n && a[i] == b[i + 1] && a[i + 1] == b[i] && strcmp(a + i + 2, b + i + 2) == 0;
}

/* the spellings that convert to si: "Pa, kPa, MPa, GPa, bar, mbar or psi" ("" if none) */
static void units_of(const char* si, char* buf, size_t len) {
  int last = -1;
  for (int i = 0; i < NUNIT; i++)
    if (strcmp(units[i].si, si) == 0) last = i;
  size_t k = 0;
  buf[0] = 0;
  for (int i = 0, j = 0; i < NUNIT && k < len; i++) {
    if (strcmp(units[i].si, si) != 0) continue;
    const char* sep = j == 0 ? "" : i == last ? " or " : ", ";
    int r = snprintf(buf + k, len - k, "%s%s", sep, units[i].spelling);
    if (r > 0) k += (size_t)r;
    j++;
  }
}

/* "(did you mean 'bar'?)" or the list of units of that SI unit, into buf */
static void suggest(const char* given, const char* si, const char* what, char* buf,
                    size_t len) {
  const exh_unit* best = NULL;
  int bd = 99;
  for (int i = 0; i < NUNIT; i++) {
    if (strcmp(units[i].si, si) != 0) continue;
    int d = same_letters(units[i].spelling, given) ? 0
            : swapped(units[i].spelling, given)    ? 1
                                                   : exh_editdist(units[i].spelling, given);
    if (d < bd) {
      bd = d;
      best = &units[i];
    }
  }
  if (best && bd <= 2) {
    snprintf(buf, len, " (did you mean '%s'?)", best->spelling);
    return;
  }
  char list[300];
  units_of(si, list, sizeof list);
  const char* noun = exh_quantity(si);
  if (list[0]) snprintf(buf, len, " (%s takes %s)", noun ? noun : si, list);
  else snprintf(buf, len, ": %s is %s (%s), a plain number", what, noun ? noun : "in", si);
}

/* a value as messages show it: cut after 40 characters */
#define SHOWN(v) (strlen(v) > 48 ? 40 : (int)strlen(v)), (v), (strlen(v) > 48 ? "..." : "")

int exh_parse_value(const char* val, const char* si, const char* what, double* out, char* why,
                    int whylen) {
  size_t n = val ? number_length(val) : 0;
  const char* suffix = val ? val + n : NULL;
  /* a unit begins with a letter (not e, E: a broken exponent; not the x of a hex 0x) or a
   * byte beyond ASCII (a degree sign, a micro sign); anything else is no number at all */
  int hex = (suffix - val == 1 || (suffix - val == 2 && strchr("+-", val[0]))) &&
            suffix[-1] == '0' && (suffix[0] == 'x' || suffix[0] == 'X');
  int unitlike = n > 0 && suffix[0] && !hex &&
                 (((unsigned char)suffix[0] >= 0x80) ||
                  (isalpha((unsigned char)suffix[0]) && !strchr("eE", suffix[0])));
  if (!unitlike) {
    if (exh_parse_number(val, out) == 0) return 0;
    snprintf(why, (size_t)whylen, "'%.*s%s' is not a finite number (e.g. 16.5e6, or with a "
             "unit 165bar)", SHOWN(val ? val : ""));
    return -1;
  }
  const exh_unit* u = find_unit(suffix);
  const char* want = exh_quantity(si);
  if (!u) {
    char hint[400];
    suggest(suffix, si, what, hint, sizeof hint);
    snprintf(why, (size_t)whylen, "unknown unit '%.*s%s' in '%.*s%s'%s", SHOWN(suffix),
             SHOWN(val), hint);
    return -2;
  }
  if (strcmp(u->si, si) != 0) {
    const char* have = exh_quantity(u->si);
    char list[300];
    units_of(si, list, sizeof list);
    snprintf(why, (size_t)whylen, "%.*s%s %s is %s (%s), but %s is %s (%s)%s%s",
             n > 48 ? 40 : (int)n, val, n > 48 ? "..." : "", u->spelling, have ? have : "in",
             u->si, what, want ? want : "in", si,
             list[0] ? "; write it in " : "; write a plain number", list);
    return -2;
  }
  /* the number with its decimal exponent shifted by the unit's power of ten */
  const char* e = val;
  while (e < suffix && *e != 'e' && *e != 'E') e++;
  long ex = 0;
  if (e < suffix) {
    ex = strtol(e + 1, NULL, 10); /* saturates; digits only up to the suffix */
    if (ex > 100000) ex = 100000;
    if (ex < -100000) ex = -100000;
  }
  size_t m = (size_t)(e - val);
  char* buf = (char*)malloc(m + 16);
  if (!buf) {
    snprintf(why, (size_t)whylen, "out of memory");
    return -1;
  }
  memcpy(buf, val, m);
  snprintf(buf + m, 16, "e%ld", ex + u->pow10);
  double v;
  int bad = exh_parse_number(buf, &v);
  free(buf);
  if (!bad && u->mul != 1.0) v *= u->mul;
  if (!bad && u->div != 1.0) v /= u->div;
  if (bad || !isfinite(v)) {
    snprintf(why, (size_t)whylen, "'%.*s%s' is not a finite number in %s", SHOWN(val), si);
    return -1;
  }
  *out = v;
  return 1;
}

EXH_API int exh_nunit(void) { return NUNIT; }

EXH_API int exh_unit_info(int k, const char** spelling, const char** si, const char** quantity,
                          int* pow10, double* mul, double* div, const char** exact,
                          int* shown) {
  if (k < 0 || k >= NUNIT) return -1;
  const exh_unit* u = &units[k];
  *spelling = u->spelling;
  *si = u->si;
  *quantity = exh_quantity(u->si);
  *pow10 = u->pow10;
  *mul = u->mul;
  *div = u->div;
  *exact = u->exact;
  *shown = u->shown;
  return 0;
}

EXH_API int exh_value_si(const char* text, const char* unit, double* out, char* err,
                         int errlen) {
  char dummy[8];
  if (!err || errlen <= 0) {
    err = dummy;
    errlen = (int)sizeof dummy;
  }
  err[0] = 0;
  if (!text || !unit || !out) {
    snprintf(err, (size_t)errlen, "no value, unit or output");
    return -1;
  }
  double v;
  int r = exh_parse_value(text, unit, "the value", &v, err, errlen);
  if (r < 0) return -1;
  *out = v;
  return 0;
}
