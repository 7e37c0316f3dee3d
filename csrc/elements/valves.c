/* Fixed orifices and pressure-controlled valves: check, relief, overload (port relief with
 * make-up) and the pilot-operated holding valve. */
#include "family.h"

/* ======================================================================== */
/* orifice                                                                    */
#define ORIFICE_PARAMS(X)                                                                    \
  X(OR_IN, PORT("in", "upstream port (positive flow in -> out)"))                            \
  X(OR_OUT, PORT("out", "downstream port"))                                                  \
  X(OR_AREA, NUM("area", "m^2", "opening area", 1, 0, 0, 1))                                 \
  X(OR_CD, NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1))
EXH_PARAMS(OR, ORIFICE_PARAMS);
#define ORIFICE_SIGNALS(X)                                                                   \
  X(OR_S_Q, SIG("Q", "m^3/s", "flow in -> out", EXH_SIG_FLOW))                               \
  X(OR_S_DP, SIG("dp", "Pa", "pressure drop p_in - p_out", EXH_SIG_PRESSURE))                \
  X(OR_S_E, SIG("E", "J", "energy dissipated, int dp Q dt", EXH_SIG_LOSS))
EXH_SIGNALS(OR, ORIFICE_SIGNALS);
static void orifice_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[OR_IN], b = e->node[OR_OUT];
  double q = path(c, a, b, e->par[OR_CD], e->par[OR_AREA], NOK, NOD);
  double dp = c->pn[a] - c->pn[b];
  acc(c, e, 0, dp * q);
  if (c->sig) {
    c->sig[e->s0 + OR_S_Q] = q;
    c->sig[e->s0 + OR_S_DP] = dp;
    c->sig[e->s0 + OR_S_E] = accv(c, e, 0);
  }
}
/* one energy accumulator, no states: setup of the passive valves */
static int loss_only_setup(exh_build* b, exh_elem* e, char* err, int n) {
  exh_claim(b, e, 0, 1);
  return 0;
}
const exh_type exh_type_orifice = {
    .name = "orifice",
    .doc = "Fixed orifice. `Q = Cd A sqrt(2|dp|/rho) sign(dp)` above the transition pressure "
    "`pt = rho/2 (Re_c nu/(Cd Dh))^2`, `Dh = sqrt(4A/pi)`; below it the odd cubic "
    "`Q = Qt u (5 - u^2)/4`, `u = dp/pt`, which makes Q and dQ/ddp continuous at |dp| = pt "
    "and dQ/ddp finite (5/4 Qt/pt) at dp = 0.",
    .roles = EXH_ROLE_LINE,
    EXH_TYPE_PARAMS(OR), EXH_TYPE_SIGNALS(OR),
    .setup = loss_only_setup,
    .eval = orifice_eval,
};

/* ======================================================================== */
/* check valve                                                                */
#define CHECK_PARAMS(X)                                                                      \
  X(CK_IN, PORT("in", "inlet: flow passes in -> out"))                                       \
  X(CK_OUT, PORT("out", "outlet"))                                                           \
  X(CK_PCRACK, NUM("pcrack", "Pa", "cracking pressure p_in - p_out", 0, 0.05e6, 0, 1e8))     \
  X(CK_PRANGE, NUM("prange", "Pa", "pressure rise from cracking to fully open", 0, 0.2e6,    \
                   1e2, 1e8))                                                                \
  X(CK_AMAX, NUM("amax", "m^2", "area fully open", 1, 0, 1e-9, 1))                           \
  X(CK_LEAK, NUM("leak", "m^2", "leakage area when closed", 0, 0, 0, 1))                     \
  X(CK_CD, NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1))
EXH_PARAMS(CK, CHECK_PARAMS);
#define CHECK_SIGNALS(X)                                                                     \
  X(CK_S_Q, SIG("Q", "m^3/s", "flow in -> out", EXH_SIG_FLOW))                               \
  X(CK_S_DP, SIG("dp", "Pa", "p_in - p_out", EXH_SIG_PRESSURE))                              \
  X(CK_S_E, SIG("E", "J", "energy dissipated", EXH_SIG_LOSS))
EXH_SIGNALS(CK, CHECK_SIGNALS);
static int check_setup(exh_build* b, exh_elem* e, char* err, int n) {
  e->aux[0] = 1.0 / e->par[CK_PRANGE];
  exh_claim(b, e, 0, 1);
  return 0;
}
static void check_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[CK_IN], b = e->node[CK_OUT];
  double dp = c->pn[a] - c->pn[b], dadp;
  double A = open_area(dp, e->par[CK_PCRACK], e->aux[0], e->par[CK_AMAX], e->par[CK_LEAK],
                   0.1, &dadp);
  int k[3] = {exh_py(c, a), exh_py(c, b), -1};
  double dA[3] = {dadp, -dadp, 0};
  double q = path(c, a, b, e->par[CK_CD], A, k, dA);
  acc(c, e, 0, dp * q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[CK_S_Q] = q; s[CK_S_DP] = dp; s[CK_S_E] = accv(c, e, 0);
  }
}
const exh_type exh_type_check = {
    .name = "check",
    .doc = "Check valve: area `amax sramp((dp - pcrack)/prange) + leak` with dp = p_in - "
    "p_out (sramp: clip to [0, 1] with C1 corners of 10 % width), flow as `orifice`. A "
    "one-way flow control valve (DP1/KO1 of \"Modeling a fluid power drive of the excavator "
    "equipment\") is an `orifice` and a `check` between the "
    "same two nodes.",
    EXH_TYPE_PARAMS(CK), EXH_TYPE_SIGNALS(CK),
    .setup = check_setup,
    .eval = check_eval,
};

/* ======================================================================== */
/* relief valve                                                               */
/* a relief characteristic's full-flow pressure (parameter kf) above its cracking pressure (kc) */
static int check_relief_range(const exh_elem* e, int kc, int kf, char* err, int n) {
  if (e->par[kf] > e->par[kc]) return 0;
  return exh_elem_error(e, "pfull", err, n, "full-flow pressure %g Pa must exceed the cracking "
                        "pressure %g Pa", e->par[kf], e->par[kc]);
}
#define RELIEF_PARAMS(X)                                                                     \
  X(RV_IN, PORT("in", "protected line"))                                                     \
  X(RV_OUT, PORT("out", "tank side"))                                                        \
  X(RV_PCRACK, NUM("pcrack", "Pa", "cracking pressure p_in - p_out (valve starts to open)",  \
                   1, 0, 0, 1e9))                                                            \
  X(RV_PFULL, NUM("pfull", "Pa", "full-flow pressure: area reaches amax (spec-sheet "        \
                  "'setting' at rated flow)", 1, 0, 0, 1e9))                                 \
  X(RV_AMAX, NUM("amax", "m^2", "area fully open", 1, 0, 1e-9, 1))                           \
  X(RV_LEAK, NUM("leak", "m^2", "leakage area when closed", 0, 0, 0, 1))                     \
  X(RV_CD, NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1))                        \
  X(RV_SMOOTH, NUM("smooth", "-", "width of the smoothed corners, fraction of the "          \
                   "regulation range", 0, 0.05, 0, 0.45))                                    \
  X(RV_DYN, NUM("dynamic", "-", "1: poppet mass-spring-damper instead of the static "        \
                "characteristic", 0, 0, 0, 1))                                               \
  X(RV_MASS, NUM("mass", "kg", "poppet mass (dynamic)", 0, 0.02, 1e-5, 10))                  \
  X(RV_DAMP, NUM("damping", "N*s/m", "poppet viscous damping (dynamic)", 0, 20, 0, 1e6))     \
  X(RV_XMAX, NUM("xmax", "m", "poppet stroke where area = amax (dynamic)", 0, 2e-3, 1e-6,    \
                 0.1))                                                                       \
  X(RV_ASEAT, NUM("aseat", "m^2", "seat area the pressure acts on (dynamic)", 0, 5e-5, 1e-8, \
                  1e-2))                                                                     \
  X(RV_THETA, NUM("theta", "rad", "jet angle of the steady flow force (dynamic; 69 deg)", 0, \
                  1.204, 0, 1.571))                                                          \
  X(RV_KSTOP, NUM("kstop", "N/m", "stiffness of the poppet's stops (dynamic)", 0, 1e6, 1e2,  \
                  1e10))                                                                     \
  X(RV_CSTOP, NUM("cstop", "N*s/m", "damping of the poppet's stops while in contact "        \
                  "(dynamic)", 0, 200, 0, 1e7))
EXH_PARAMS(RV, RELIEF_PARAMS);
#define RELIEF_SIGNALS(X)                                                                    \
  X(RV_S_Q, SIG("Q", "m^3/s", "flow in -> out", EXH_SIG_FLOW))                               \
  X(RV_S_DP, SIG("dp", "Pa", "p_in - p_out", EXH_SIG_PRESSURE))                              \
  X(RV_S_A, SIG("A", "m^2", "opening area", EXH_SIG_OTHER))                                  \
  X(RV_S_X, SIG("x", "m", "poppet lift (dynamic; static: equivalent lift)", EXH_SIG_OTHER))  \
  X(RV_S_E, SIG("E", "J", "energy dissipated", EXH_SIG_LOSS))
EXH_SIGNALS(RV, RELIEF_SIGNALS);
static int relief_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (check_relief_range(e, RV_PCRACK, RV_PFULL, err, n) != 0) return -1;
  int dyn = e->par[RV_DYN] > 0.5;
  e->aux[0] = 1.0 / (e->par[RV_PFULL] - e->par[RV_PCRACK]);
  exh_claim(b, e, dyn ? 2 : 0, 1);
  return 0;
}
static void relief_init(const exh_model* m, const exh_elem* e, double* u, double* y, double* ds) {
  for (int i = 0; i < e->ny; i++) y[e->y0 + i] = 0.0;
}
/* static relief area and dA/d(dp) */
static double relief_area(const exh_elem* e, double dp, double* dadp, double* lift) {
  double A = open_area(dp, e->par[RV_PCRACK], e->aux[0], e->par[RV_AMAX], e->par[RV_LEAK],
                   e->par[RV_SMOOTH], dadp);
  *lift = (A - e->par[RV_LEAK]) / e->par[RV_AMAX] * e->par[RV_XMAX];
  return A;
}
static void relief_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[RV_IN], b = e->node[RV_OUT];
  double dp = c->pn[a] - c->pn[b], q, A, x;
  int ya = exh_py(c, a), yb = exh_py(c, b);
  if (e->ny == 0) {
    double dadp;
    A = relief_area(e, dp, &dadp, &x);
    int k[3] = {ya, yb, -1};
    double dA[3] = {dadp, -dadp, 0};
    q = path(c, a, b, e->par[RV_CD], A, k, dA);
  } else {
    /* poppet: m x'' = dp*As - F0 - k x - c x' - Fflow + Fstop,
     * F0 = pcrack As, k = (pfull - pcrack) As / xmax so that, without flow force,
     * the static lift equals the static characteristic; Fflow = 2 Cd A dp cos(theta). */
    int ix = e->y0, iv = e->y0 + 1;
    double xs = c->y[ix], v = c->y[iv];
    double As = e->par[RV_ASEAT], xm = e->par[RV_XMAX], m = e->par[RV_MASS];
    double F0 = e->par[RV_PCRACK] * As, ks = (e->par[RV_PFULL] - e->par[RV_PCRACK]) * As / xm;
    double dr;
    double r = clip01(xs / xm, &dr);
    A = e->par[RV_AMAX] * r + e->par[RV_LEAK];
    double dAdx = e->par[RV_AMAX] * dr / xm;
    int k[3] = {ix, -1, -1};
    double dA[3] = {dAdx, 0, 0};
    q = path(c, a, b, e->par[RV_CD], A, k, dA);
    double kf = 2.0 * e->par[RV_CD] * cos(e->par[RV_THETA]);
    double Ff = kf * A * dp;
    /* one-sided stops: push only, damping only while in contact and pushing */
    double Fs = 0, dFs_dx = 0, dFs_dv = 0;
    double ksp = e->par[RV_KSTOP], csp = e->par[RV_CSTOP];
    if (xs < 0) {
      double f = -ksp * xs - csp * v;
      if (f > 0) { Fs = f; dFs_dx = -ksp; dFs_dv = -csp; }
    } else if (xs > xm) {
      double f = -ksp * (xs - xm) - csp * v;
      if (f < 0) { Fs = f; dFs_dx = -ksp; dFs_dv = -csp; }
    }
    c->f[ix] = v;
    c->f[iv] = (dp * As - F0 - ks * xs - e->par[RV_DAMP] * v - Ff + Fs) / m;
    exh_jac(c, ix, iv, 1.0);
    exh_jac(c, iv, ix, (-ks - kf * dp * dAdx + dFs_dx) / m);
    exh_jac(c, iv, iv, (-e->par[RV_DAMP] + dFs_dv) / m);
    exh_jac(c, iv, ya, (As - kf * A) / m);
    exh_jac(c, iv, yb, -(As - kf * A) / m);
    x = xs;
  }
  acc(c, e, 0, dp * q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[RV_S_Q] = q; s[RV_S_DP] = dp; s[RV_S_A] = A; s[RV_S_X] = x; s[RV_S_E] = accv(c, e, 0);
  }
}
const exh_type exh_type_relief = {
    .name = "relief",
    .doc = "Relief / safety valve (eq. 4 of \"Modeling a fluid power drive of the excavator "
    "equipment\", corrected). Static: area 0 for dp <= pcrack, "
    "rising linearly to amax at dp = pfull, amax above, with C1 corners of width `smooth` "
    "(fraction of pfull - pcrack) inside the range: `A = amax sramp((dp - pcrack)/(pfull - "
    "pcrack)) + leak`, in the middle `A = amax (u - w/2)/(1 - w)`. Dynamic (`dynamic=1`, "
    "Fig. 7 of \"A simulation environment for excavator dynamics\"): poppet `m x'' = dp As - pcrack As - k x - c x' - 2 Cd A dp cos(theta) + "
    "F_stop` with `k = (pfull - pcrack) As/xmax`, `A = amax clip(x/xmax) + leak`, stops at 0 "
    "and xmax that push only.",
    EXH_TYPE_PARAMS(RV), EXH_TYPE_SIGNALS(RV),
    .setup = relief_setup,
    .init = relief_init,
    .eval = relief_eval,
    .ytol = exh_travel_ytol, /* poppet lift and velocity */
};

/* ======================================================================== */
/* overload (port) relief with anti-cavitation make-up                       */
#define OVERLOAD_PARAMS(X)                                                                   \
  X(OV_PORT, PORT("port", "protected actuator line"))                                        \
  X(OV_TANK, PORT("tank", "return line"))                                                    \
  X(OV_PCRACK, NUM("pcrack", "Pa", "relief cracking pressure p_port - p_tank", 1, 0, 0,      \
                   1e9))                                                                     \
  X(OV_PFULL, NUM("pfull", "Pa", "relief full-flow pressure", 1, 0, 0, 1e9))                 \
  X(OV_AMAX, NUM("amax", "m^2", "relief area fully open", 1, 0, 1e-9, 1))                    \
  X(OV_LEAK, NUM("leak", "m^2", "relief leakage area", 0, 0, 0, 1))                          \
  X(OV_CD, NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1))                        \
  X(OV_SMOOTH, NUM("smooth", "-", "corner width of the relief characteristic, fraction of "  \
                   "its range", 0, 0.05, 0, 0.45))                                           \
  X(OV_MPC, NUM("mk_pcrack", "Pa", "make-up check cracking pressure p_tank - p_port", 0,     \
                0.02e6, 0, 1e7))                                                             \
  X(OV_MPR, NUM("mk_prange", "Pa", "make-up check pressure to open fully", 0, 0.05e6, 1e2,   \
                1e7))                                                                        \
  X(OV_MAMAX, NUM("mk_amax", "m^2", "make-up check area fully open", 0, 2e-4, 1e-9, 1))
EXH_PARAMS(OV, OVERLOAD_PARAMS);
#define OVERLOAD_SIGNALS(X)                                                                  \
  X(OV_S_Q, SIG("Q", "m^3/s", "relief flow port -> tank", EXH_SIG_FLOW))                     \
  X(OV_S_QM, SIG("Qm", "m^3/s", "make-up flow tank -> port", EXH_SIG_FLOW))                  \
  X(OV_S_DP, SIG("dp", "Pa", "p_port - p_tank", EXH_SIG_PRESSURE))                           \
  X(OV_S_E, SIG("E", "J", "energy dissipated", EXH_SIG_LOSS))
EXH_SIGNALS(OV, OVERLOAD_SIGNALS);
static int overload_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (check_relief_range(e, OV_PCRACK, OV_PFULL, err, n) != 0) return -1;
  e->aux[0] = 1.0 / (e->par[OV_PFULL] - e->par[OV_PCRACK]);
  e->aux[1] = 1.0 / e->par[OV_MPR];
  exh_claim(b, e, 0, 1);
  return 0;
}
static void overload_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[OV_PORT], b = e->node[OV_TANK];
  int ya = exh_py(c, a), yb = exh_py(c, b);
  double dp = c->pn[a] - c->pn[b], dadp;
  double A = open_area(dp, e->par[OV_PCRACK], e->aux[0], e->par[OV_AMAX],
                   e->par[OV_LEAK], e->par[OV_SMOOTH], &dadp);
  int k[3] = {ya, yb, -1};
  double dA[3] = {dadp, -dadp, 0};
  double q = path(c, a, b, e->par[OV_CD], A, k, dA);
  double Am = open_area(-dp, e->par[OV_MPC], e->aux[1], e->par[OV_MAMAX], 0, 0.1, &dadp);
  double dAm[3] = {-dadp, dadp, 0};
  double qm = path(c, b, a, e->par[OV_CD], Am, k, dAm);
  acc(c, e, 0, dp * q - dp * qm);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[OV_S_Q] = q; s[OV_S_QM] = qm; s[OV_S_DP] = dp; s[OV_S_E] = accv(c, e, 0);
  }
}
const exh_type exh_type_overload = {
    .name = "overload",
    .doc = "Overload (port) relief valve with anti-cavitation make-up check, between an "
    "actuator line and the return line: the relief law of `relief` (static) from port to "
    "tank, and a check from tank to port that opens when the port falls `mk_pcrack` below the "
    "tank line.",
    EXH_TYPE_PARAMS(OV), EXH_TYPE_SIGNALS(OV),
    .setup = overload_setup,
    .eval = overload_eval,
};

/* ======================================================================== */
/* holding: pilot-operated check (anti-drift / load-holding valve)           */
#define HOLDING_PARAMS(X)                                                                    \
  X(HV_IN, PORT("in", "valve side (free flow in -> out lifts the load)"))                    \
  X(HV_OUT, PORT("out", "actuator side (holds the load)"))                                   \
  X(HV_PILOT, REQSENSE("pilot", "pilot line that opens the reverse path (the other work "    \
                       "line)"))                                                             \
  X(HV_PCRACK, NUM("pcrack", "Pa", "free-flow cracking pressure p_in - p_out", 0, 0.1e6, 0,  \
                   1e7))                                                                     \
  X(HV_PRANGE, NUM("prange", "Pa", "free-flow pressure to open fully", 0, 0.2e6, 1e2, 1e7))  \
  X(HV_AMAX, NUM("amax", "m^2", "area fully open", 1, 0, 1e-9, 1))                           \
  X(HV_RATIO, NUM("ratio", "-", "pilot area / seat area", 0, 4, 0.1, 100))                   \
  X(HV_PPILOT, NUM("ppilot", "Pa", "pilot pressure that starts opening with no load", 0,     \
                   0.5e6, 0, 1e8))                                                           \
  X(HV_PPRANGE, NUM("pprange", "Pa", "further pilot pressure to open fully", 0, 1.0e6, 1e2,  \
                    1e8))                                                                    \
  X(HV_LEAK, NUM("leak", "m^2", "leakage area when closed (drift)", 0, 0, 0, 1e-4))          \
  X(HV_CD, NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1))                        \
  X(HV_RELEASE, NUM("release", "-", "reverse-path release (integer): 0 (default) pilot "     \
                    "against the load (ratio), 1 by the pilot pressure alone (a separate "   \
                    "release piston: anti-drift valves released by a pilot line)", 0, 0, 0, 1))
EXH_PARAMS(HV, HOLDING_PARAMS);
#define HOLDING_SIGNALS(X)                                                                   \
  X(HV_S_Q, SIG("Q", "m^3/s", "flow in -> out", EXH_SIG_FLOW))                               \
  X(HV_S_DP, SIG("dp", "Pa", "p_in - p_out", EXH_SIG_PRESSURE))                              \
  X(HV_S_OPEN, SIG("open", "-", "reverse (pilot) opening 0..1", EXH_SIG_OTHER))              \
  X(HV_S_E, SIG("E", "J", "energy dissipated", EXH_SIG_LOSS))
EXH_SIGNALS(HV, HOLDING_SIGNALS);
static int holding_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (e->par[HV_RELEASE] != floor(e->par[HV_RELEASE]))
    return exh_elem_error(e, "release", err, n, "%g is not an integer", e->par[HV_RELEASE]);
  if (e->par[HV_RELEASE] == 1 && e->given[HV_RATIO])
    return exh_elem_error(e, "ratio", err, n, "a valve released by the pilot alone "
                          "(release=1) has no pilot ratio");
  e->aux[0] = 1.0 / e->par[HV_PRANGE];
  e->aux[1] = 1.0 / e->par[HV_PPRANGE];
  e->aux[2] = 1.0 / e->par[HV_RATIO];
  exh_claim(b, e, 0, 1);
  return 0;
}
static void holding_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[HV_IN], b = e->node[HV_OUT], pl = e->node[HV_PILOT];
  int ya = exh_py(c, a), yb = exh_py(c, b), yp = exh_py(c, pl);
  double dp = c->pn[a] - c->pn[b];
  double df, dr;
  double rf = exh_sramp((dp - e->par[HV_PCRACK]) * e->aux[0], 0.1, &df);
  df *= e->aux[0];
  /* reverse opening when ratio (p_pilot - ppilot) exceeds the load p_out - p_in, or (release
   * 1) when p_pilot exceeds ppilot */
  int alone = e->par[HV_RELEASE] == 1;
  double pi = c->pn[pl] - e->par[HV_PPILOT] + (alone ? 0.0 : dp * e->aux[2]);
  double rr = exh_sramp(pi * e->aux[1], 0.1, &dr);
  dr *= e->aux[1];
  double r = rf + rr - rf * rr; /* either path open */
  double am = e->par[HV_AMAX];
  double A = am * r + e->par[HV_LEAK];
  double drdp = df * (1 - rr) + (alone ? 0.0 : dr * (1 - rf) * e->aux[2]);
  double drdpl = dr * (1 - rf);
  int k[3] = {ya, yb, yp};
  double dA[3] = {am * drdp, -am * drdp, am * drdpl};
  if (pl == a || pl == b) { /* pilot on a port itself: fold into that column */
    dA[pl == a ? 0 : 1] += am * drdpl;
    k[2] = -1;
  }
  double q = path(c, a, b, e->par[HV_CD], A, k, dA);
  acc(c, e, 0, dp * q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[HV_S_Q] = q; s[HV_S_DP] = dp; s[HV_S_OPEN] = rr; s[HV_S_E] = accv(c, e, 0);
  }
}
const exh_type exh_type_holding = {
    .name = "holding",
    .doc = "Pilot-operated check (holding / anti-drift valve) between the valve line `in` and "
    "the actuator line `out`: free flow in -> out like `check`; the reverse path opens when "
    "`p_pilot - ppilot + (p_in - p_out)/ratio > 0`, fully after `pprange` more: `rr = "
    "sramp((p_pilot - ppilot + (p_in - p_out)/ratio)/pprange)` (corners 0.1). With "
    "`release=1` a separate release piston lifts the poppet by the pilot pressure alone, "
    "whatever the load, `rr = sramp((p_pilot - ppilot)/pprange)`, as anti-drift valves "
    "released by a pilot line (from the joystick's outlet that lowers the load) work. The "
    "area is `amax (rf + rr - rf rr) + leak`, rf the free-flow opening `sramp((p_in - p_out "
    "- pcrack)/prange)`.",
    .roles = EXH_ROLE_WORKLINE,
    EXH_TYPE_PARAMS(HV), EXH_TYPE_SIGNALS(HV),
    .setup = holding_setup,
    .eval = holding_eval,
};
