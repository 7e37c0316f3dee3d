/* Storage: the gas-charged accumulator. */
#include "family.h"

/* ======================================================================== */
/* accumulator                                                                */
#define ACCUMULATOR_PARAMS(X)                                                                \
  X(AC_PORT, PORT("port", "node the accumulator is connected to"))                           \
  X(AC_P0, NUM("p0", "Pa", "gas precharge pressure, gauge (the pressure below which the "    \
               "accumulator holds no oil)", 1, 0, 0, 1e8))                                   \
  X(AC_V0, NUM("V0", "m^3", "gas volume at the precharge pressure (the nominal size)", 1, 0, \
               1e-7, 10))                                                                    \
  X(AC_N, NUM("n", "-", "polytropic index of the gas: 1 isothermal (slow cycles), 1.4 "      \
              "adiabatic (nitrogen's ratio of specific heats, fast cycles)", 0, 1.4, 1,      \
              1.67))                                                                         \
  X(AC_AREA, NUM("area", "m^2", "area of the inlet restriction (port and poppet)", 1, 0,     \
                 1e-9, 0.1))                                                                 \
  X(AC_CD, NUM("Cd", "-", "discharge coefficient of the inlet", 0, 0.62, 0.05, 1))           \
  X(AC_VPORT, NUM("Vport", "m^3", "oil volume between the inlet restriction and the bladder " \
                  "(default: a 1/2 inch port 80 mm long, an estimate)", 0, 1e-5, 1e-9, 1))
EXH_PARAMS(AC, ACCUMULATOR_PARAMS);
#define ACCUMULATOR_SIGNALS(X)                                                               \
  X(AC_S_P, SIG("p", "Pa", "oil pressure inside the accumulator (behind the inlet)",         \
                EXH_SIG_PRESSURE))                                                           \
  X(AC_S_PG, SIG("pgas", "Pa", "gas pressure, gauge", EXH_SIG_PRESSURE))                     \
  X(AC_S_VOIL, SIG("Voil", "m^3", "oil volume in the accumulator (gas displaced)",           \
                   EXH_SIG_OTHER))                                                           \
  X(AC_S_VGAS, SIG("Vgas", "m^3", "gas volume, V0 - Voil", EXH_SIG_OTHER))                   \
  X(AC_S_Q, SIG("Q", "m^3/s", "flow from the port into the accumulator", EXH_SIG_FLOW))      \
  X(AC_S_VIN, SIG("Vin", "m^3", "oil volume that flowed in, int Q dt", EXH_SIG_OTHER))       \
  X(AC_S_EG, SIG("Eg", "J", "work done on the gas, int pgas dVoil (closed form)",            \
                 EXH_SIG_OTHER))                                                             \
  X(AC_S_ES, SIG("Es", "J", "energy stored, int p Q dt (gas and compressed oil)",            \
                 EXH_SIG_STORED))                                                            \
  X(AC_S_E, SIG("E", "J", "energy dissipated in the inlet", EXH_SIG_LOSS))
EXH_SIGNALS(AC, ACCUMULATOR_SIGNALS);
/* accumulators: the inlet's loss, the energy stored, the volume in */
enum { AA_E, AA_ES, AA_VIN, AA_COUNT };
/* aux: [0] P0 = p0 + patm (absolute precharge), [1] half-width w of the smoothed corner,
 * [2] Vport/beta, the compliance of the port's oil (m^3/Pa) */
#define AC_BAND 0.01 /* w / P0 */
static int accumulator_setup(exh_build* b, exh_elem* e, char* err, int n) {
  e->aux[0] = e->par[AC_P0] + b->m->fluid.patm;
  e->aux[1] = AC_BAND * e->aux[0];
  e->aux[2] = e->par[AC_VPORT] / b->m->fluid.beta;
  exh_claim(b, e, 1, AA_COUNT);
  return 0;
}
/* The gas side at oil pressure p: the gas pressure pe = p0 + smax(p - p0) (gauge), with
 * smax the C1 corner (x + w)^2/(4 w) on |x| < w, and the oil volume Voil(pe). */
typedef struct {
  double pe, voil, cg; /* Pa, m^3, dVoil/dp (m^3/Pa) */
} ac_gas;
static ac_gas accumulator_gas(const exh_elem* e, const exh_fluid* fl, double p) {
  double p0 = e->par[AC_P0], w = e->aux[1], P0 = e->aux[0], V0 = e->par[AC_V0];
  double in = 1.0 / e->par[AC_N];
  double x = p - p0, s, ds;
  if (x <= -w) { s = 0; ds = 0; }
  else if (x >= w) { s = x; ds = 1; }
  else { s = (x + w) * (x + w) / (4 * w); ds = (x + w) / (2 * w); }
  ac_gas g;
  g.pe = p0 + s;
  double Pe = g.pe + fl->patm;
  double r = pow(P0 / Pe, in); /* (P0/Pe)^(1/n) = Vgas/V0 */
  g.voil = V0 * (1.0 - r);
  g.cg = V0 * r * in / Pe * ds;
  return g;
}
/* the content (oil volume beyond the precharge state) at oil pressure p:
 * X(p) = Vport (p - p0)/beta + Voil(p), increasing; its slope X' in *dx */
static double accumulator_content(const exh_elem* e, const exh_fluid* fl, double p,
                                  ac_gas* g, double* dx) {
  *g = accumulator_gas(e, fl, p);
  *dx = e->aux[2] + g->cg;
  return e->aux[2] * (p - e->par[AC_P0]) + g->voil;
}
/* The oil pressure of content x: the inverse of X. Below the corner X is linear; above it
 * Newton's method inside a bracket [lo, hi] (bisection when a step leaves it) from the
 * pressure the gas alone would have, an upper bound; deterministic, 3-5 iterations. */
static double accumulator_pressure(const exh_elem* e, const exh_fluid* fl, double x,
                                   ac_gas* g, double* dx) {
  double p0 = e->par[AC_P0], w = e->aux[1], k = e->aux[2], V0 = e->par[AC_V0];
  if (x <= -k * w) {
    double p = p0 + x / k;
    accumulator_content(e, fl, p, g, dx);
    return p;
  }
  double lo = p0 - w, hi = p0 + w;
  /* an upper bound: X(p) >= Voil(p), and X(p) >= k (p - p0) */
  if (x + k * w < V0) {
    double gi = e->aux[0] * pow(V0 / (V0 - (x + k * w)), e->par[AC_N]) - fl->patm;
    if (gi > hi) hi = gi;
  } else {
    hi = p0 + (x + k * w) / k;
  }
  double p = hi;
  for (int it = 0; it < 200; it++) {
    double f = accumulator_content(e, fl, p, g, dx) - x;
    if (f > 0) hi = p;
    else lo = p;
    double pn = p - f / *dx;
    if (!(pn > lo && pn < hi)) pn = 0.5 * (lo + hi);
    double step = fabs(pn - p);
    p = pn;
    if (step <= 1e-13 * (fabs(p) + fl->patm) || hi - lo <= 1e-13 * (fabs(p) + fl->patm)) break;
  }
  accumulator_content(e, fl, p, g, dx);
  return p;
}
static void accumulator_init(const exh_model* m, const exh_elem* e, double* u, double* y,
                             double* ds) {
  /* in equilibrium with its node at the start */
  const exh_node* nd = &m->node[e->node[AC_PORT]];
  ac_gas g;
  double dx;
  y[e->y0] = accumulator_content(e, &m->fluid, nd->tank >= 0 ? nd->ptank : nd->p0, &g, &dx);
}
/* the content of 1 Pa where the accumulator is stiffest (the port's oil alone): a node's
 * 1 Pa tolerance */
static double accumulator_ytol(const exh_elem* e, int k) { return e->aux[2] * 1.0; }
/* work done on the gas from precharge to gas volume Vgas = V0 - Voil, gauge:
 * int (Pg - pa) dVoil = P0 V0 ((V0/Vgas)^(n-1) - 1)/(n-1) - pa Voil (P0 V0 ln(V0/Vgas) at
 * n = 1), with Pg Vgas^n = P0 V0^n */
static double accumulator_gas_work(const exh_elem* e, const exh_fluid* fl, double voil) {
  double V0 = e->par[AC_V0], P0 = e->aux[0], nm1 = e->par[AC_N] - 1.0;
  double L = log(V0 / (V0 - voil));
  double f = nm1 > 0 ? expm1(nm1 * L) / nm1 : L;
  return P0 * V0 * f - fl->patm * voil;
}
static void accumulator_eval(const exh_elem* e, exh_ctx* c) {
  const exh_fluid* fl = &c->m->fluid;
  int a = e->node[AC_PORT], iy = e->y0, ia = exh_py(c, a);
  ac_gas g;
  double dx;
  double p = accumulator_pressure(e, fl, c->y[iy], &g, &dx), pn = c->pn[a];
  double dpdx = 1.0 / dx;
  /* the inlet: an orifice from the node to the inside; the content grows at its flow */
  double dqdp, dqda;
  double q = exh_orifice(fl, e->par[AC_CD], e->par[AC_AREA], pn - p, &dqdp, &dqda);
  c->q[a] -= q;
  exh_jac(c, ia, ia, -dqdp);
  exh_jac(c, ia, iy, dqdp * dpdx);
  c->f[iy] = q;
  exh_jac(c, iy, ia, dqdp);
  exh_jac(c, iy, iy, -dqdp * dpdx);
  acc(c, e, AA_E, (pn - p) * q);
  acc(c, e, AA_ES, p * q);
  acc(c, e, AA_VIN, q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[AC_S_P] = p; s[AC_S_PG] = g.pe; s[AC_S_VOIL] = g.voil;
    s[AC_S_VGAS] = e->par[AC_V0] - g.voil; s[AC_S_Q] = q; s[AC_S_VIN] = accv(c, e, AA_VIN);
    s[AC_S_EG] = accumulator_gas_work(e, fl, g.voil); s[AC_S_ES] = accv(c, e, AA_ES);
    s[AC_S_E] = accv(c, e, AA_E);
  }
}
const exh_type exh_type_accumulator = {
    .name = "accumulator",
    .doc = "Gas-charged accumulator (bladder or piston) on node `port`, behind an inlet "
    "restriction. The gas follows the polytropic law `(pgas + pa) Vgas^n = (p0 + pa) V0^n`, "
    "so the oil volume is `Voil = V0 (1 - ((p0 + pa)/(pgas + pa))^(1/n))` above the "
    "precharge and 0 below it (the bladder rests on its poppet and the gas holds p0). The "
    "corner at p0 is smoothed: `pgas = p0 + smax(p - p0)`, `smax(x) = (x + w)^2/(4 w)` for "
    "|x| < w, 0 below, x above, with w = 1 % of the absolute precharge p0 + pa, so the law "
    "is exact for p >= p0 + w and the capacitance stays finite and continuous. The dynamic "
    "state is the accumulator's oil content X, the oil volume beyond the empty state at p0 "
    "(tolerance: the content of 1 Pa of the port's oil, as a node's 1 Pa), and it grows at "
    "the inlet's flow, `dX/dt = Q`, so the oil volume is conserved exactly: "
    "`X(p) = Vport (p - p0)/beta + Voil(p)`, where Vport is the oil between the inlet and "
    "the bladder, compressible with the liquid's modulus beta (the oil in the bladder is "
    "counted incompressible: its compliance Voil/beta is the fraction "
    "`Voil n (p + pa)/(beta Vgas)` of the gas's, 1.3 % at a pressure ratio "
    "(p + pa)/(p0 + pa) of 4 from a 2 MPa precharge with n = 1.4 and beta = 1.5 GPa, and "
    "more at higher pressures); below the precharge only the port's oil is left. The oil pressure p inside is X's inverse, by Newton's method "
    "in a bracket. The inlet is an orifice law (as `orifice`) of area `area` from the port "
    "node to p. Energy: the inlet dissipates `E = int (p_port - p) Q dt`; the accumulator "
    "stores `Es = int p Q dt` (booked as stored energy, with the nodes'), which is the "
    "work done on the gas `Eg = int pgas dVoil` (closed form: `(p0 + pa) V0 "
    "((V0/Vgas)^(n-1) - 1)/(n-1) - pa Voil`, `(p0 + pa) V0 ln(V0/Vgas) - pa Voil` at n = 1) "
    "plus the port oil's `Vport (p^2 - p0^2)/(2 beta)`, but for the corner. It starts in "
    "equilibrium with the port node's initial pressure. The gas exchanges no heat beyond "
    "what n implies (no thermal time constant).",
    EXH_TYPE_PARAMS(AC), EXH_TYPE_SIGNALS(AC),
    .setup = accumulator_setup,
    .init = accumulator_init,
    .eval = accumulator_eval,
    .ytol = accumulator_ytol,
};
