/* libFuzzer harness for the excahyd netlist parser, model builder and stepper.
 *
 * Input layout: the netlist text is the input up to its first NUL byte (or all of it); the
 * bytes after that NUL drive the rest (input values, step sizes, the override), and when they
 * run out a PRNG seeded with a hash of the whole input takes over, so that plain text seeds
 * exercise everything too.
 *
 * For a netlist that builds, the harness checks invariants the API documents, and aborts
 * (a crash for libFuzzer) when one breaks:
 *   - the normalised netlist (exh_model_netlist) builds again, to the same layout and the
 *     same normalised text;
 *   - no node pressure is NaN after exh_step, whatever it returned ("never NaN"), unless
 *     one was NaN before (the host may write any finite value into the state, and the
 *     harness does: a NaN pressure can then come from a finite state that is nonsense);
 *   - exh_set_input refuses non-finite motions and speeds (-1) and never stores NaN;
 *   - exh_model_override leaves the original model untouched (its netlist text unchanged).
 * Everything allocated is freed (LeakSanitizer runs at exit and after each input).
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "exh.h"

#define ERRLEN 512

/* EXH_FUZZ_TRACE=1 in the environment prints every action to stderr (for reproducers) */
static int tracing = -1;
#define TRACE(...)                                                    \
  do {                                                                \
    if (tracing < 0) tracing = getenv("EXH_FUZZ_TRACE") != NULL;      \
    if (tracing) fprintf(stderr, __VA_ARGS__);                        \
  } while (0)

typedef struct {
  const uint8_t* p;
  size_t n, i;
  uint64_t s; /* splitmix64 state once the bytes run out */
} ctl;

static uint8_t ctl_byte(ctl* c) {
  if (c->i < c->n) return c->p[c->i++];
  uint64_t z = (c->s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return (uint8_t)((z ^ (z >> 31)) >> 56);
}

static double ctl_double(ctl* c) {
  static const double special[] = {
      0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0, 1e-3, 0.05, 0.3, 0.8, 10.0, 157.08, 1e3, 1e6,
      20e6, 1e300, -1e300, 1e-300, DBL_MAX, -DBL_MAX, DBL_MIN, -0.0, 1.0000000000000002};
  uint8_t b = ctl_byte(c);
  if (b < 0xE0) return special[b % (sizeof special / sizeof special[0])];
  if (b < 0xE8) return NAN;
  if (b < 0xEC) return INFINITY;
  if (b < 0xF0) return -INFINITY;
  uint64_t u = 0;
  for (int k = 0; k < 8; k++) u = (u << 8) | ctl_byte(c);
  double d;
  memcpy(&d, &u, sizeof d);
  return d;
}

static double ctl_step(ctl* c) {
  static const double hs[] = {1e-3, 1e-2, 1e-4, 5e-3, 2e-3, 1e-3, 1e-2, 0.05,
                              0.1,  1.0,  1e-9, 0.0,  -1e-3, NAN, INFINITY, 999.0};
  return hs[ctl_byte(c) % (sizeof hs / sizeof hs[0])];
}

static void fail(const char* what, const char* detail) {
  fprintf(stderr, "fuzz_netlist invariant broken: %s%s%s\n", what, detail ? ": " : "",
          detail ? detail : "");
  abort();
}

static int ends_with(const char* s, const char* suffix) {
  size_t a = strlen(s), b = strlen(suffix);
  return a >= b && strcmp(s + a - b, suffix) == 0;
}

/* set every input from control bytes; check the documented refusals */
static void set_inputs(const exh_model* m, double* st, ctl* c) {
  int ni = exh_ninput(m);
  for (int i = 0; i < ni; i++) {
    double v = ctl_double(c);
    const char* name = exh_input_name(m, i);
    double before = exh_get_input(m, st, i);
    int rc = exh_set_input(m, st, i, v);
    TRACE("set %s = %.17g -> %d\n", name, v, rc);
    double after = exh_get_input(m, st, i);
    int is_cmd = ends_with(name, ".cmd");
    if (isnan(after)) fail("exh_set_input stored NaN", name);
    if (!is_cmd && !isfinite(v) && rc != -1) fail("non-finite motion/speed accepted", name);
    if (rc == -1 && memcmp(&before, &after, sizeof before) != 0)
      fail("refused input changed the state", name);
    if (is_cmd && !(after >= -1.0 && after <= 1.0)) fail("command outside [-1, 1]", name);
  }
  (void)exh_set_input(m, st, -1, 0.0);
  (void)exh_set_input(m, st, ni, 0.0);
}

/* exercise a built model: inputs, pressures, steps, signals, actuator outputs */
static void run_model(const exh_model* m, ctl* c, int nsteps) {
  int ns = exh_nstate(m), nsig = exh_nsignal(m), nn = exh_nnode(m), ne = exh_nelement(m);
  if (ns <= 0 || nsig <= 0) fail("empty state or signal vector", NULL);
  exh_work* w = exh_work_new(m);
  if (!w) return; /* out of memory: nothing to run */
  double* st = (double*)malloc(sizeof(double) * (size_t)ns);
  double* sig = (double*)malloc(sizeof(double) * (size_t)nsig);
  int* pidx = (int*)malloc(sizeof(int) * (size_t)(nn > 0 ? nn : 1));
  if (!st || !sig || !pidx) goto done;
  for (int i = 0; i < nn; i++) {
    char buf[96];
    snprintf(buf, sizeof buf, "%s.p", exh_node_name(m, i));
    pidx[i] = exh_signal_index(m, buf);
    if (pidx[i] < 0) fail("node pressure signal missing", buf);
  }
  exh_state_init(m, st);
  exh_signals(m, w, st, sig);
  for (int k = 0; k < nsteps; k++) {
    set_inputs(m, st, c);
    if (ctl_byte(c) < 64 && nn > 0) {
      int node = ctl_byte(c) % nn;
      double p = ctl_double(c);
      int rc = exh_set_pressure(m, st, node, p);
      TRACE("set_pressure %s = %.17g -> %d\n", exh_node_name(m, node), p, rc);
    }
    if (ctl_byte(c) < 40) {
      /* the host may write the whole state (Circuit.state): poke one entry with a finite
       * value (inputs, pressures, spools, accumulators, counters or the kept matrix) */
      int idx = (int)(((unsigned)ctl_byte(c) << 8 | ctl_byte(c)) % (unsigned)ns);
      double v = ctl_double(c);
      if (isfinite(v)) {
        st[idx] = v;
        TRACE("poke state[%d] = %.17g\n", idx, v);
      }
    }
    int had_nan = 0;
    exh_signals(m, w, st, sig);
    for (int i = 0; i < nn; i++) had_nan |= isnan(sig[pidx[i]]);
    double h = ctl_step(c);
    clock_t t0 = clock();
    int rc = exh_step(m, w, st, h);
    double cpu = (double)(clock() - t0) / CLOCKS_PER_SEC;
    exh_signals(m, w, st, sig);
    TRACE("step h=%g -> %d (%.3f s cpu, %g substeps, %g Newton iterations)\n", h, rc, cpu,
          sig[exh_signal_index(m, "solver.substeps")], sig[exh_signal_index(m, "solver.iter")]);
    for (int i = 0; i < nn; i++) TRACE("  %s.p = %.17g\n", exh_node_name(m, i), sig[pidx[i]]);
    for (int i = 0; i < nn && !had_nan; i++)
      if (isnan(sig[pidx[i]])) fail("NaN node pressure after exh_step", exh_node_name(m, i));
  }
  for (int e = -1; e <= ne; e++) (void)exh_actuator_output(m, w, st, e);
  for (int e = 0; e < ne; e++) {
    (void)exh_element_param(m, e, "area");
    (void)exh_element_index(m, exh_element_name(m, e));
  }
  (void)exh_input_index(m, "P1.cmd");
  (void)exh_signal_index(m, "solver.iter");
done:
  free(pidx);
  free(sig);
  free(st);
  exh_work_free(w);
}

/* the normalised netlist must build again, to the same layout and the same text */
static void check_roundtrip(const exh_model* m) {
  char err[ERRLEN];
  const char* text = exh_model_netlist(m);
  exh_model* r = exh_model_new(text, "<normalised>", err, ERRLEN);
  if (!r) fail("normalised netlist does not build", err);
  if (exh_nstate(r) != exh_nstate(m) || exh_nsignal(r) != exh_nsignal(m) ||
      exh_ninput(r) != exh_ninput(m) || exh_nnode(r) != exh_nnode(m))
    fail("normalised netlist builds a different layout", text);
  if (strcmp(exh_model_netlist(r), text) != 0) fail("normalisation is not idempotent", text);
  exh_model_free(r);
}

static int type_index(const char* name) {
  for (int t = 0; t < exh_ntype(); t++)
    if (strcmp(exh_type_name(t), name) == 0) return t;
  return -1;
}

static void do_override(const exh_model* m, ctl* c) {
  static const char* values[] = {
      "0", "1", "-1", "1e-6", "2e-5", "0.01", "16e6", "1e9", "nan", "inf", "1e400", "",
      "[0:0,1:1]", "[0:0]", "[1:0,0:1]", "[0:0,0.01:1e-6,0.02:2e-6]", "[0:0;1:1]", "[", "]",
      "1e-300", "0x10", " 1e-6 ", "0.5", "2", "1.5", "[0:1,0.8e6:1,3e6:0.15]", "T", "P",
      "330bar", "2000rpm", "1.7mm2", "3L/min", "130cc", "2.5L", "20ms", "69deg", "2kN",
      "[0mm:0,5mm:1.2cm2]", "[0:0,8bar:1]", "1e400bar", "0x10bar", "330 bar", "5mmm", "1e-5e"};
  const int nval = (int)(sizeof values / sizeof values[0]);
  char key[160], val[64], err[ERRLEN];
  int ne = exh_nelement(m);
  uint8_t mode = ctl_byte(c);
  if (mode < 200 && ne > 0) {
    int e = ctl_byte(c) % ne;
    int t = type_index(exh_element_type(m, e));
    int np = t >= 0 ? exh_type_nparam(t) : 0;
    const char* pname = "area";
    if (np > 0) {
      const char *un, *doc;
      int kind, req;
      double def, lo, hi;
      exh_param_info(t, ctl_byte(c) % np, &pname, &un, &doc, &kind, &req, &def, &lo, &hi);
    }
    snprintf(key, sizeof key, "%s.%s", exh_element_name(m, e), pname);
  } else {
    int L = ctl_byte(c) % 24;
    for (int k = 0; k < L; k++) key[k] = (char)(ctl_byte(c) | 1); /* no NUL inside */
    key[L] = 0;
  }
  uint8_t vb = ctl_byte(c);
  if (vb < 160) {
    snprintf(val, sizeof val, "%s", values[vb % nval]);
  } else if (vb < 200 && exh_nnode(m) > 0) {
    snprintf(val, sizeof val, "%s", exh_node_name(m, ctl_byte(c) % exh_nnode(m)));
  } else if (vb < 220 && ne > 0) {
    snprintf(val, sizeof val, "%s", exh_element_name(m, ctl_byte(c) % ne));
  } else {
    int L = ctl_byte(c) % 32;
    for (int k = 0; k < L; k++) val[k] = (char)(ctl_byte(c) | 1);
    val[L] = 0;
  }
  size_t len0 = strlen(exh_model_netlist(m));
  char* before = (char*)malloc(len0 + 1);
  if (!before) return;
  memcpy(before, exh_model_netlist(m), len0 + 1);
  exh_model* o = exh_model_override(m, key, val, err, ERRLEN);
  TRACE("override '%s' = '%s' -> %s\n", key, val, o ? "ok" : err);
  if (strcmp(before, exh_model_netlist(m)) != 0) fail("override changed the original", key);
  free(before);
  if (!o) {
    if (!err[0]) fail("override failed without a message", key);
    return;
  }
  check_roundtrip(o);
  run_model(o, c, 1);
  exh_model_free(o);
}

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  size_t tl = 0;
  while (tl < size && data[tl] != 0) tl++;
  char* text = (char*)malloc(tl + 1);
  if (!text) return 0;
  memcpy(text, data, tl);
  text[tl] = 0;
  ctl c = {data + (tl < size ? tl + 1 : size), tl < size ? size - tl - 1 : 0, 0,
           1469598103934665603ull};
  for (size_t i = 0; i < size; i++) c.s = (c.s ^ data[i]) * 1099511628211ull; /* FNV-1a */

  char err[ERRLEN];
  err[0] = 0;
  const char* source = (c.s & 1) ? "fuzz.exh" : NULL;
  exh_model* m = exh_model_new(text, source, err, ERRLEN);
  TRACE("build -> %s\n", m ? "ok" : err);
  if (!m) {
    if (!err[0]) fail("exh_model_new failed without a message", NULL);
    if (!memchr(err, 0, ERRLEN)) fail("error message not NUL-terminated", NULL);
    /* a tiny error buffer must be respected too */
    char small[8];
    memset(small, 'x', sizeof small);
    exh_model* m2 = exh_model_new(text, source, small, 5);
    if (m2) fail("the same text built once and failed once", NULL);
    if (small[5] != 'x' || small[4] != 0) fail("error buffer overrun or not terminated", NULL);
    free(text);
    return 0;
  }
  check_roundtrip(m);
  run_model(m, &c, 1 + ctl_byte(&c) % 4);
  do_override(m, &c);
  exh_model_free(m);
  free(text);
  return 0;
}
