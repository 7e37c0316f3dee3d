/* A test-only element family: the proportional throttle, a ctrl-driven type added the way a
 * contributor adds one, with family.h alone and no change to any other engine file. The
 * build appends it to the registry with EXH_EXTRA_TYPES(X)=X(throttle) (CMake:
 * -DEXCAHYD_EXTRA_FAMILIES=tests/c/family_throttle.c -DEXCAHYD_EXTRA_TYPES=throttle);
 * tests/test_new_type.py builds such a library and drives the type from MuJoCo's ctrl and
 * from a scenario. */
#include "elements/family.h"

/* ======================================================================== */
/* throttle                                                                   */
#define THROTTLE_PARAMS(X)                                                                   \
  X(TH_IN, PORT("in", "upstream port"))                                                      \
  X(TH_OUT, PORT("out", "downstream port"))                                                  \
  X(TH_AMAX, NUM("amax", "m^2", "area at command 1", 1, 0, 0, 1))                            \
  X(TH_STROKE, NUM("stroke", "m", "spool travel at command 1", 0, 0.005, 1e-5, 1))           \
  X(TH_LEAK, NUM("leak", "m^2", "leakage area when closed", 0, 0, 0, 1))                     \
  X(TH_CD, NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1))                        \
  X(TH_TAU, NUM("tau", "s", "time constant of the spool (first order); 0: no lag", 0, 0.05, \
                0, 10))                                                                      \
  X(TH_DRIVE, REF("drive", "actuator", "actuator element whose MuJoCo ctrl drives this "     \
                  "throttle", EXH_ROLE_ACTUATOR))
EXH_PARAMS(TH, THROTTLE_PARAMS);
#define THROTTLE_SIGNALS(X)                                                                  \
  X(TH_S_Q, SIG("Q", "m^3/s", "flow in -> out", EXH_SIG_FLOW))                               \
  X(TH_S_DP, SIG("dp", "Pa", "p_in - p_out", EXH_SIG_PRESSURE))                              \
  X(TH_S_A, SIG("A", "m^2", "opening area", EXH_SIG_OTHER))                                  \
  X(TH_S_SPOOL, SIG("spool", "m", "spool travel (the lagged command times the stroke)",      \
                    EXH_SIG_SPOOL))                                                          \
  X(TH_S_E, SIG("E", "J", "energy dissipated", EXH_SIG_LOSS))
EXH_SIGNALS(TH, THROTTLE_SIGNALS);
EXH_INPUTS(TH, EXH_CMD_INPUTS);

static int throttle_setup(exh_build* b, exh_elem* e, char* err, int n) {
  e->aux[0] = e->par[TH_AMAX] / e->par[TH_STROKE]; /* dA/dz of the open throttle */
  exh_claim(b, e, e->par[TH_TAU] > 0 ? 1 : 0, 1);  /* the spool travel; the energy */
  return 0;
}
static void throttle_eval(const exh_elem* e, exh_ctx* c) {
  /* spool travel z: cmd*stroke, through the first-order lag when tau > 0 */
  double zt = c->u[e->u0 + IN_CMD] * e->par[TH_STROKE], z = zt;
  int col = -1;
  if (e->ny > 0) {
    double tau = e->par[TH_TAU];
    col = e->y0;
    z = c->y[col];
    c->f[col] = (zt - z) / tau;
    exh_jac(c, col, col, -1.0 / tau);
  }
  /* area: amax z/stroke for z > 0, closed otherwise; plus the leakage */
  double A = (z > 0 ? e->aux[0] * z : 0.0) + e->par[TH_LEAK];
  int k[3] = {col, -1, -1};
  double dA[3] = {z > 0 ? e->aux[0] : 0.0, 0, 0};
  int a = e->node[TH_IN], bn = e->node[TH_OUT];
  double q = path(c, a, bn, e->par[TH_CD], A, k, dA);
  double dp = c->pn[a] - c->pn[bn];
  acc(c, e, 0, dp * q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[TH_S_Q] = q; s[TH_S_DP] = dp; s[TH_S_A] = A; s[TH_S_SPOOL] = z;
    s[TH_S_E] = accv(c, e, 0);
  }
}
const exh_type exh_type_throttle = {
    .name = "throttle",
    .doc = "Proportional throttle (2-way, test-only family) driven by the input `cmd`: spool "
           "travel `z` follows `cmd*stroke` with the time constant `tau` (none for tau = 0); "
           "area `A = amax max(z, 0)/stroke + leak`; flow as `orifice`. `drive` names the "
           "actuator whose MuJoCo ctrl is the command.",
    .roles = EXH_ROLE_SPOOL,
    EXH_TYPE_PARAMS(TH), EXH_TYPE_SIGNALS(TH), EXH_TYPE_INPUTS(TH),
    .setup = throttle_setup,
    .init = exh_spool_init,
    .eval = throttle_eval,
    .ytol = exh_travel_ytol,
};
