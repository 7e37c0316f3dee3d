/* The component library: one parameter table, one signal table and one
 * evaluation function per element type. The tables drive the parser, the
 * validation, the error messages and docs/netlist.md.
 *
 * Conventions: a flow Q "from a to b" is positive when oil goes from node a
 * to node b. Every element adds its flows to the nodes (exh_flow), their
 * derivatives to the Jacobian (exh_jflow / exh_jac, called unconditionally so
 * that the structure found in pattern mode is complete), its accumulator
 * rates (energy loss dE/dt = dp*Q, work) and, when asked, its signals.
 */
#include <math.h>
#include <string.h>

#include "internal.h"

#define INF HUGE_VAL
#define NUM(n, u, d, req, def, lo, hi) {n, u, d, EXH_PNUM, req, def, lo, hi}
#define TAB(n, u, d) {n, u, d, EXH_PTABLE, 0, 0, -INF, INF}
#define PORT(n, d) {n, "node", d, EXH_PPORT, 1, 0, 0, 0}
#define OPTPORT(n, d) {n, "node", d, EXH_PPORT, 0, 0, 0, 0}
#define SENSE(n, d) {n, "node", d, EXH_PSENSE, 0, 0, 0, 0}
#define ELEM(n, d) {n, "actuator", d, EXH_PELEM, 0, 0, 0, 0}   /* names a cylinder or motor */
#define SPOOLREF(n, d) {n, "section", d, EXH_PELEM, 0, 0, 0, 0}  /* names a valve section */
#define COUNT(a) ((int)(sizeof(a) / sizeof((a)[0])))

static inline double sq(double x) { return x * x; }
static inline double clip01(double u, double* d) {
  if (u <= 0.0) { *d = 0.0; return 0.0; }
  if (u >= 1.0) { *d = 0.0; return 1.0; }
  *d = 1.0;
  return u;
}

/* One orifice path from node a to node b with area A. The area may depend on
 * up to three states (cols k[i], sensitivities dA[i]); the pressures of a and
 * b enter through dp. Adds the flow and its Jacobian; returns Q. */
#define EXH_INLINE static inline __attribute__((always_inline))
EXH_INLINE double path(exh_ctx* c, int a, int b, double cd, double A, const int k[3],
                       const double dA[3]) {
  const exh_fluid* fl = &c->m->fluid;
  double dp = c->pn[a] - c->pn[b], dqdp, dqda;
  if (!c->J) { /* a residual: no derivatives */
    double q = exh_orifice_q(fl, cd, A, dp);
    exh_flow(c, a, b, q);
    return q;
  }
  double q = exh_orifice(fl, cd, A, dp, &dqdp, &dqda);
  exh_flow(c, a, b, q);
  exh_jflow(c, a, b, exh_py(c, a), dqdp);
  exh_jflow(c, a, b, exh_py(c, b), -dqdp);
  for (int i = 0; i < 3; i++) exh_jflow(c, a, b, k[i], dqda * dA[i]);
  return q;
}
static const int NOK[3] = {-1, -1, -1};
static const double NOD[3] = {0, 0, 0};

static inline void acc(exh_ctx* c, const exh_elem* e, int k, double rate) {
  if (c->arate) c->arate[e->a0 + k] = rate;
}
static inline double accv(const exh_ctx* c, const exh_elem* e, int k) {
  return c->acc ? c->acc[e->a0 + k] : 0.0;
}

/* ======================================================================== */
/* excahyd: the format header                                               */
static const exh_param_def hdr_par[] = {0};
static const exh_type t_header = {
    "excahyd",
    "Format header, the first statement of every netlist: `excahyd 1` (format version 1).",
    0, hdr_par, 0, NULL, 0, NULL, NULL, NULL, NULL, EXH_TUNNAMED};

/* ======================================================================== */
/* fluid                                                                      */
enum { FL_RHO, FL_BETA, FL_ALPHA, FL_N, FL_NU, FL_PVAP, FL_RE, FL_PATM };
static const exh_param_def fluid_par[] = {
    NUM("rho", "kg/m^3", "density", 0, 870, 500, 2000),
    NUM("beta", "Pa", "bulk modulus of the gas-free liquid (add hose compliance with `node Kwall`)",
        0, 1.5e9, 1e7, 1e11),
    NUM("alpha", "-", "entrained gas volume / liquid volume at atmospheric pressure; 0 = none "
        "(then the vapour-pressure cavitation model applies)", 0, 0.005, 0, 0.5),
    NUM("n", "-", "polytropic index of the entrained gas (1 isothermal, 1.4 adiabatic)", 0, 1.4,
        1, 1.67),
    NUM("nu", "m^2/s", "kinematic viscosity (ISO VG 46 at 40 degC: 46e-6)", 0, 46e-6, 1e-7, 1e-2),
    NUM("pvap", "Pa", "vapour pressure, gauge (used with alpha = 0)", 0, -0.09e6, -101325, 0),
    NUM("Recrit", "-", "critical Reynolds number of the orifice laminar-turbulent transition", 0,
        150, 1, 1e5),
    NUM("patm", "Pa", "atmospheric pressure, absolute", 0, 101325, 5e4, 2e5),
};
static const exh_type t_fluid = {
    "fluid",
    "Hydraulic fluid (one statement at most; defaults to ISO VG 46 mineral oil).\n\n"
    "Effective bulk modulus with entrained air (MathWorks \"Hydraulic Fluid\"), gauge p:\n"
    "`E = beta [1 + alpha (pa/(pa+p))^(1/n)] / [1 + alpha pa^(1/n) beta / (n (pa+p)^((n+1)/n))]`;\n"
    "as p -> -pa, E -> n (pa+p) -> 0, so pressures stay above absolute vacuum.\n"
    "With alpha = 0 the modulus is constant above `pvap` and falls as `beta u^8`, "
    "`u = (p + patm)/(pvap + patm)`, below it (a vapour volume that grows while the node is "
    "emptied), so a cavitating node holds just below pvap and never reaches vacuum. Nodes "
    "below pvap are counted in `solver.cav`.",
    COUNT(fluid_par), fluid_par, 0, NULL, 0, NULL, NULL, NULL, NULL, EXH_TFLUID | EXH_TUNNAMED};

/* ======================================================================== */
/* solver                                                                     */
static const exh_param_def solver_par[] = {
    NUM("rtol", "-", "relative tolerance of the Newton iterations (below 1e-6 it scales the "
        "absolute ones, 1 Pa for pressures, down in proportion)", 0, 1e-6, 1e-12, 1e-2),
    NUM("substeps", "-", "substeps per step at least (integer)", 0, 1, 1, 1000),
    NUM("maxsplit", "-", "times a substep may be halved when Newton fails (integer)", 0, 10, 0, 20),
    NUM("maxiter", "-", "Newton iterations per stage before the substep is split (integer)", 0, 8,
        2, 100),
    NUM("eabs", "Pa", "overshoot test: smallest stage-1 pressure change examined (a substep "
        "that would overshoot a stiff mode is redone by backward Euler)", 0, 1e3, 0, 1e9),
};
static const exh_type t_solver = {
    "solver",
    "Integrator settings (one statement at most). SDIRK2 (2nd order, L-stable) with Newton "
    "iterations on the analytic sparse Jacobian, substeps halved when Newton fails; see "
    "docs/numerics.md.",
    COUNT(solver_par), solver_par, 0, NULL, 0, NULL, NULL, NULL, NULL,
    EXH_TSOLVER | EXH_TUNNAMED};

/* ======================================================================== */
/* tank                                                                       */
static const exh_param_def tank_par[] = {
    NUM("p", "Pa", "tank pressure, gauge", 0, 0, -1e5, 1e7),
};
static const exh_type t_tank = {
    "tank",
    "Reservoir: a node held at the fixed pressure `p`. Its signals `T.Vin` and `T.E` count the "
    "oil volume returned and the energy `int p Q dt` it absorbs.",
    COUNT(tank_par), tank_par, 0, NULL, 0, NULL, NULL, NULL, NULL, EXH_TTANK};

/* ======================================================================== */
/* node                                                                       */
static const exh_param_def node_par[] = {
    NUM("V", "m^3", "fixed oil volume: hose, pipe, gallery, valve cavities", 1, 0, 0, 10),
    NUM("p0", "Pa", "initial pressure, gauge", 0, 0, -1e5, 1e9),
    NUM("Kwall", "Pa", "stiffness of the hose wall, dV/V = dp/Kwall; 0 = rigid", 0, 0, 0, 1e12),
};
static const exh_type t_node = {
    "node",
    "Declares a node's fixed volume. Every node referenced by a port gets a pressure state "
    "`dp/dt = (sum Qin - dV/dt) / C`, `C = V/E(p) + V_hose/Kwall`, where V is this fixed volume "
    "plus cylinder chamber volumes. Signals for every node N (declared or not): `N.p` (Pa), "
    "`N.V` (m^3), `N.Vin` (m^3, net oil volume that flowed in), `N.E` (J, `int p (Qin - dV/dt) "
    "dt`, compression energy stored).",
    COUNT(node_par), node_par, 0, NULL, 0, NULL, NULL, NULL, NULL, EXH_TNODE};

/* ======================================================================== */
/* orifice                                                                    */
enum { OR_IN, OR_OUT, OR_AREA, OR_CD };
static const exh_param_def orifice_par[] = {
    PORT("in", "upstream port (positive flow in -> out)"),
    PORT("out", "downstream port"),
    NUM("area", "m^2", "opening area", 1, 0, 0, 1),
    NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1),
};
static const exh_signal_def orifice_sig[] = {
    {"Q", "m^3/s", "flow in -> out"},
    {"dp", "Pa", "pressure drop p_in - p_out"},
    {"E", "J", "energy dissipated, int dp Q dt"},
};
static void orifice_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[OR_IN], b = e->node[OR_OUT];
  double q = path(c, a, b, e->par[OR_CD], e->par[OR_AREA], NOK, NOD);
  double dp = c->pn[a] - c->pn[b];
  acc(c, e, 0, dp * q);
  if (c->sig) {
    c->sig[e->s0] = q;
    c->sig[e->s0 + 1] = dp;
    c->sig[e->s0 + 2] = accv(c, e, 0);
  }
}
static int orifice_setup(exh_build* b, exh_elem* e, char* err, int n) {
  exh_claim(b, e, 0, 1);
  return 0;
}
static const exh_type t_orifice = {
    "orifice",
    "Fixed orifice. `Q = Cd A sqrt(2|dp|/rho) sign(dp)` above the transition pressure "
    "`pt = rho/2 (Re_c nu/(Cd Dh))^2`, `Dh = sqrt(4A/pi)`; below it the odd cubic "
    "`Q = Qt u (5 - u^2)/4`, `u = dp/pt`, which makes Q and dQ/ddp continuous at |dp| = pt "
    "and dQ/ddp finite (5/4 Qt/pt) at dp = 0.",
    COUNT(orifice_par), orifice_par, COUNT(orifice_sig), orifice_sig, 0, NULL, orifice_setup,
    NULL, orifice_eval, 0};

/* ======================================================================== */
/* spool dynamics shared by section and varorifice                           */
/* order: 0 (spool = command), 1 (time constant tau), 2 (wn, zeta).          */
static int spool_order(const exh_elem* e, int ktau, int kwn) {
  if (e->par[kwn] > 0) return 2;
  if (e->par[ktau] > 0) return 1;
  return 0;
}
/* target position from the command input; spool position and its column */
static double spool_eval(const exh_elem* e, exh_ctx* c, int order, double stroke, int ktau,
                         int kwn, int kzeta, int* col) {
  double zt = c->u[e->u0] * stroke;
  if (order == 0) {
    *col = -1;
    return zt;
  }
  int iz = e->y0;
  double z = c->y[iz];
  *col = iz;
  if (order == 1) {
    double tau = e->par[ktau];
    c->f[iz] = (zt - z) / tau;
    exh_jac(c, iz, iz, -1.0 / tau);
  } else {
    double wn = e->par[kwn], ze = e->par[kzeta];
    double zd = c->y[iz + 1];
    c->f[iz] = zd;
    c->f[iz + 1] = wn * wn * (zt - z) - 2.0 * ze * wn * zd;
    exh_jac(c, iz, iz + 1, 1.0);
    exh_jac(c, iz + 1, iz, -wn * wn);
    exh_jac(c, iz + 1, iz + 1, -2.0 * ze * wn);
  }
  return z;
}
/* Area of a metering edge for opening travel s (m, positive opens): the
 * linear law with overlap h0 (positive = overlapped) up to the full stroke,
 * or the table when given, plus a leakage area. irange = 1/(stroke - h0), from setup. */
static double edge_area(const exh_elem* e, int kmax, int kh0, int ktab, double irange, double s,
                        double leak, double* dads) {
  double a, d;
  if (e->tab[ktab].n > 0) {
    a = exh_table_eval(&e->tab[ktab], s, &d);
    if (a < 0) { a = 0; d = 0; }
  } else {
    double h0 = e->par[kh0];
    double r = clip01((s - h0) * irange, &d);
    a = e->par[kmax] * r;
    d *= e->par[kmax] * irange;
  }
  *dads = d;
  return a + leak;
}
static const exh_signal_def input_cmd[] = {
    {"cmd", "-", "spool command, -1..1 of full stroke (clamped; NaN -> 0)"}};

/* ======================================================================== */
/* varorifice                                                                 */
enum { VO_IN, VO_OUT, VO_AMAX, VO_STROKE, VO_H0, VO_TAB, VO_LEAK, VO_CD, VO_TAU, VO_WN, VO_ZETA };
static const exh_param_def varorifice_par[] = {
    PORT("in", "upstream port"),
    PORT("out", "downstream port"),
    NUM("amax", "m^2", "area at full opening (linear law)", 0, 0, 0, 1),
    NUM("stroke", "m", "spool travel at command 1", 1, 0, 1e-5, 1),
    NUM("h0", "m", "overlap: travel before the edge opens (negative = underlap)", 0, 0, -1, 1),
    TAB("table", "m:m^2", "area against spool travel; replaces amax/h0"),
    NUM("leak", "m^2", "leakage area when closed", 0, 0, 0, 1),
    NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1),
    NUM("tau", "s", "spool time constant (first order); 0 with wn = 0: no lag", 0, 0, 0, 10),
    NUM("wn", "rad/s", "spool natural frequency (second order, overrides tau)", 0, 0, 0, 1e5),
    NUM("zeta", "-", "spool damping ratio (second order)", 0, 0.7, 0, 10),
};
static const exh_signal_def varorifice_sig[] = {
    {"Q", "m^3/s", "flow in -> out"},
    {"dp", "Pa", "p_in - p_out"},
    {"spool", "m", "spool position"},
    {"A", "m^2", "opening area"},
    {"E", "J", "energy dissipated"},
};
static int varorifice_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (e->tab[VO_TAB].n == 0 && !e->given[VO_AMAX])
    return exh_elem_error(e, "amax", err, n, "give amax (linear law) or table");
  if (e->tab[VO_TAB].n == 0 && !(e->par[VO_H0] < e->par[VO_STROKE]))
    return exh_elem_error(e, "h0", err, n, "overlap %g m must be below the stroke %g m",
                          e->par[VO_H0], e->par[VO_STROKE]);
  e->aux[0] = 1.0 / (e->par[VO_STROKE] - e->par[VO_H0]); /* edge_area's 1/(stroke - h0) */
  exh_claim(b, e, spool_order(e, VO_TAU, VO_WN), 1);
  return 0;
}
static void varorifice_eval(const exh_elem* e, exh_ctx* c) {
  int order = spool_order(e, VO_TAU, VO_WN), col;
  double stroke = e->par[VO_STROKE];
  double z = spool_eval(e, c, order, stroke, VO_TAU, VO_WN, VO_ZETA, &col);
  double dads;
  double A = edge_area(e, VO_AMAX, VO_H0, VO_TAB, e->aux[0], z, e->par[VO_LEAK], &dads);
  int k[3] = {col, -1, -1};
  double dA[3] = {dads, 0, 0};
  int a = e->node[VO_IN], b = e->node[VO_OUT];
  double q = path(c, a, b, e->par[VO_CD], A, k, dA);
  double dp = c->pn[a] - c->pn[b];
  acc(c, e, 0, dp * q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[0] = q; s[1] = dp; s[2] = z; s[3] = A; s[4] = accv(c, e, 0);
  }
}
static void spool_init(const exh_model* m, const exh_elem* e, double* u, double* y, double* ds) {
  u[e->u0] = 0.0;
  for (int i = 0; i < e->ny; i++) y[e->y0 + i] = 0.0;
}
static const exh_type t_varorifice = {
    "varorifice",
    "Variable orifice (2-way valve) driven by the input `cmd`: spool travel `z = cmd*stroke` "
    "through the spool dynamics; area `A = amax clip((z - h0)/(stroke - h0), 0, 1) + leak` or "
    "from `table` (travel -> area); flow as `orifice`.",
    COUNT(varorifice_par), varorifice_par, COUNT(varorifice_sig), varorifice_sig, 1, input_cmd,
    varorifice_setup, spool_init, varorifice_eval, 0};

/* ======================================================================== */
/* section: open-centre 6-way directional valve section                      */
enum {
  SE_P, SE_T, SE_A, SE_B, SE_C, SE_D, SE_STROKE, SE_CD, SE_LEAK, SE_TAU, SE_WN, SE_ZETA,
  SE_AMAX_PA, SE_H0_PA, SE_TAB_PA, SE_AMAX_PB, SE_H0_PB, SE_TAB_PB,
  SE_AMAX_AT, SE_H0_AT, SE_TAB_AT, SE_AMAX_BT, SE_H0_BT, SE_TAB_BT,
  SE_AMAX_CD, SE_CLOSE_CD, SE_TAB_CD, SE_CHK_PC, SE_CHK_PR, SE_CHK_AMAX, SE_DRIVE
};
static const exh_param_def section_par[] = {
    PORT("P", "parallel supply from the pump gallery (through the load-check valve)"),
    PORT("T", "return to tank"),
    PORT("A", "work port A (opened from P by positive travel: extends)"),
    PORT("B", "work port B (opened from P by negative travel)"),
    PORT("C", "centre bypass inlet (from the pump or the previous section's D)"),
    PORT("D", "centre bypass outlet (to the next section's C, or to tank)"),
    NUM("stroke", "m", "spool travel at command 1", 0, 0.010, 1e-4, 0.1),
    NUM("Cd", "-", "discharge coefficient of all edges", 0, 0.62, 0.05, 1),
    NUM("leak", "m^2", "leakage area of each metering edge when closed", 0, 0, 0, 1e-4),
    NUM("tau", "s", "spool time constant (first order); 0 with wn = 0: no lag", 0, 0.02, 0, 10),
    NUM("wn", "rad/s", "spool natural frequency (second order, overrides tau)", 0, 0, 0, 1e5),
    NUM("zeta", "-", "spool damping ratio (second order)", 0, 0.7, 0, 10),
    NUM("amax_PA", "m^2", "P->A area at full travel", 0, 1.2e-4, 0, 1e-2),
    NUM("h0_PA", "m", "P->A overlap (negative = underlap)", 0, 1.5e-3, -0.05, 0.05),
    TAB("table_PA", "m:m^2", "P->A area against opening travel; replaces amax/h0"),
    NUM("amax_PB", "m^2", "P->B area at full travel", 0, 1.2e-4, 0, 1e-2),
    NUM("h0_PB", "m", "P->B overlap", 0, 1.5e-3, -0.05, 0.05),
    TAB("table_PB", "m:m^2", "P->B area against opening travel"),
    NUM("amax_AT", "m^2", "A->T area at full travel", 0, 2.0e-4, 0, 1e-2),
    NUM("h0_AT", "m", "A->T overlap", 0, 1.0e-3, -0.05, 0.05),
    TAB("table_AT", "m:m^2", "A->T area against opening travel"),
    NUM("amax_BT", "m^2", "B->T area at full travel", 0, 2.0e-4, 0, 1e-2),
    NUM("h0_BT", "m", "B->T overlap", 0, 1.0e-3, -0.05, 0.05),
    TAB("table_BT", "m:m^2", "B->T area against opening travel"),
    NUM("amax_CD", "m^2", "centre bypass area in neutral", 0, 1.5e-4, 0, 1e-2),
    NUM("close_CD", "m", "travel (either way) at which the bypass has closed", 0, 6e-3, 1e-5, 0.1),
    TAB("table_CD", "m:m^2", "bypass area against |travel|; replaces amax_CD/close_CD"),
    NUM("chk_pcrack", "Pa", "cracking pressure of the load-check valve", 0, 0.1e6, 0, 1e7),
    NUM("chk_prange", "Pa", "pressure rise from cracking to fully open", 0, 0.2e6, 1e3, 1e7),
    NUM("chk_amax", "m^2", "load-check area fully open", 0, 3e-4, 1e-7, 1e-2),
    ELEM("drive", "actuator element whose MuJoCo ctrl drives this spool (twin cylinders: one)"),
};
static const exh_signal_def section_sig[] = {
    {"spool", "m", "spool position (positive: P->A and B->T open)"},
    {"QA", "m^3/s", "flow out of port A (P->A minus A->T)"},
    {"QB", "m^3/s", "flow out of port B (P->B minus B->T)"},
    {"QP", "m^3/s", "parallel supply flow in at P"},
    {"Qbp", "m^3/s", "centre bypass flow C -> D"},
    {"E", "J", "energy dissipated in all edges"},
};
static int section_setup(exh_build* b, exh_elem* e, char* err, int n) {
  static const int edges[4][3] = {{SE_AMAX_PA, SE_H0_PA, SE_TAB_PA}, {SE_AMAX_PB, SE_H0_PB, SE_TAB_PB},
                                  {SE_AMAX_AT, SE_H0_AT, SE_TAB_AT}, {SE_AMAX_BT, SE_H0_BT, SE_TAB_BT}};
  for (int i = 0; i < 4; i++)
    if (e->tab[edges[i][2]].n == 0 && !(e->par[edges[i][1]] < e->par[SE_STROKE]))
      return exh_elem_error(e, section_par[edges[i][1]].name, err, n,
                            "overlap %g m must be below the stroke %g m", e->par[edges[i][1]],
                            e->par[SE_STROKE]);
  /* reciprocals for the evaluation: aux[0..3] 1/(stroke - h0) of the edges PA, PB, AT, BT,
   * aux[4] 1/chk_prange, aux[5] 1/close_CD */
  for (int i = 0; i < 4; i++) e->aux[i] = 1.0 / (e->par[SE_STROKE] - e->par[edges[i][1]]);
  e->aux[4] = 1.0 / e->par[SE_CHK_PR];
  e->aux[5] = 1.0 / e->par[SE_CLOSE_CD];
  exh_claim(b, e, spool_order(e, SE_TAU, SE_WN), 1);
  return 0;
}
/* series combination of a metering edge a1 and the load check a2 */
static double series_area(double a1, double a2, double* d1, double* d2, int jac) {
  double s = a1 * a1 + a2 * a2;
  if (!(a1 > 0) || !(a2 > 0)) {
    *d1 = a2 > 0 && !(a1 > 0) ? 1.0 : 0.0; /* slope at a1 = 0 is 1 (a2 > 0) */
    *d2 = a1 > 0 && !(a2 > 0) ? 1.0 : 0.0;
    return 0.0;
  }
  double r = sqrt(s);
  if (jac) {
    *d1 = a2 * a2 * a2 / (s * r);
    *d2 = a1 * a1 * a1 / (s * r);
  } else {
    *d1 = *d2 = 0.0; /* not needed without a Jacobian */
  }
  return a1 * a2 / r;
}
static void section_eval(const exh_elem* e, exh_ctx* c) {
  int order = spool_order(e, SE_TAU, SE_WN), col;
  double stroke = e->par[SE_STROKE], cd = e->par[SE_CD], leak = e->par[SE_LEAK];
  double z = spool_eval(e, c, order, stroke, SE_TAU, SE_WN, SE_ZETA, &col);
  int nP = e->node[SE_P], nT = e->node[SE_T], nA = e->node[SE_A], nB = e->node[SE_B];
  int nC = e->node[SE_C], nD = e->node[SE_D];
  double d, loss = 0;
  /* P->A, P->B through the load check (area from its own pressure drop) */
  double qpa, qpb;
  {
    double dpa;
    double a1 = edge_area(e, SE_AMAX_PA, SE_H0_PA, SE_TAB_PA, e->aux[0], z, leak, &dpa);
    double dr;
    double r = exh_sramp((c->pn[nP] - c->pn[nA] - e->par[SE_CHK_PC]) * e->aux[4], 0.1, &dr);
    double a2 = e->par[SE_CHK_AMAX] * r;
    double da2 = e->par[SE_CHK_AMAX] * dr * e->aux[4];
    double d1, d2;
    double A = series_area(a1, a2, &d1, &d2, c->J != NULL);
    int k[3] = {col, exh_py(c, nP), exh_py(c, nA)};
    double dA[3] = {d1 * dpa, d2 * da2, -d2 * da2};
    qpa = path(c, nP, nA, cd, A, k, dA);
    loss += (c->pn[nP] - c->pn[nA]) * qpa;
  }
  {
    double dpb;
    double a1 = edge_area(e, SE_AMAX_PB, SE_H0_PB, SE_TAB_PB, e->aux[1], -z, leak, &dpb);
    double dr;
    double r = exh_sramp((c->pn[nP] - c->pn[nB] - e->par[SE_CHK_PC]) * e->aux[4], 0.1, &dr);
    double a2 = e->par[SE_CHK_AMAX] * r;
    double da2 = e->par[SE_CHK_AMAX] * dr * e->aux[4];
    double d1, d2;
    double A = series_area(a1, a2, &d1, &d2, c->J != NULL);
    int k[3] = {col, exh_py(c, nP), exh_py(c, nB)};
    double dA[3] = {-d1 * dpb, d2 * da2, -d2 * da2};
    qpb = path(c, nP, nB, cd, A, k, dA);
    loss += (c->pn[nP] - c->pn[nB]) * qpb;
  }
  /* A->T opens for negative travel, B->T for positive */
  double qat, qbt;
  {
    double A = edge_area(e, SE_AMAX_AT, SE_H0_AT, SE_TAB_AT, e->aux[2], -z, leak, &d);
    int k[3] = {col, -1, -1};
    double dA[3] = {-d, 0, 0};
    qat = path(c, nA, nT, cd, A, k, dA);
    loss += (c->pn[nA] - c->pn[nT]) * qat;
  }
  {
    double A = edge_area(e, SE_AMAX_BT, SE_H0_BT, SE_TAB_BT, e->aux[3], z, leak, &d);
    int k[3] = {col, -1, -1};
    double dA[3] = {d, 0, 0};
    qbt = path(c, nB, nT, cd, A, k, dA);
    loss += (c->pn[nB] - c->pn[nT]) * qbt;
  }
  /* centre bypass: open in neutral, closed after close_CD either way */
  double qbp;
  {
    double s = fabs(z), sgn = z >= 0 ? 1.0 : -1.0, A;
    if (e->tab[SE_TAB_CD].n > 0) {
      A = exh_table_eval(&e->tab[SE_TAB_CD], s, &d);
      if (A < 0) { A = 0; d = 0; }
    } else {
      double r = clip01(s * e->aux[5], &d);
      A = e->par[SE_AMAX_CD] * (1.0 - r);
      d *= -e->par[SE_AMAX_CD] * e->aux[5];
    }
    int k[3] = {col, -1, -1};
    double dA[3] = {d * sgn, 0, 0};
    qbp = path(c, nC, nD, cd, A, k, dA);
    loss += (c->pn[nC] - c->pn[nD]) * qbp;
  }
  acc(c, e, 0, loss);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[0] = z; s[1] = qpa - qat; s[2] = qpb - qbt; s[3] = qpa + qpb; s[4] = qbp;
    s[5] = accv(c, e, 0);
  }
}
static const exh_type t_section = {
    "section",
    "Open-centre 6-way directional valve section (seed 1 P1-P3). Spool travel z (m) follows "
    "`cmd*stroke` through first-order (`tau`) or second-order (`wn`, `zeta`) dynamics. Each "
    "metering edge opens in its own direction: P->A and B->T for z > 0, P->B and A->T for "
    "z < 0, with `S = amax clip((s - h0)/(stroke - h0), 0, 1) + leak`, s = z or -z, h0 > 0 "
    "overlapped, h0 < 0 underlapped, or an area table against s. The centre bypass C->D is "
    "open at z = 0 (`amax_CD`) and closes linearly by |z| = `close_CD` (or `table_CD` against "
    "|z|). Sections chain along the bypass (D of one to C of the next, the last D to tank or "
    "to a negative-flow-control orifice) and take parallel supply at P through a load-check "
    "valve in series with the P->A / P->B edge (`1/A^2 = 1/A_edge^2 + 1/A_check^2`, check "
    "area from p_P - p_port), so the pump unloads through the bypass in neutral and oil "
    "never flows back from a loaded port to the pump.",
    COUNT(section_par), section_par, COUNT(section_sig), section_sig, 1, input_cmd,
    section_setup, spool_init, section_eval, 0};

/* ======================================================================== */
/* check valve                                                                */
enum { CK_IN, CK_OUT, CK_PCRACK, CK_PRANGE, CK_AMAX, CK_LEAK, CK_CD };
static const exh_param_def check_par[] = {
    PORT("in", "inlet: flow passes in -> out"),
    PORT("out", "outlet"),
    NUM("pcrack", "Pa", "cracking pressure p_in - p_out", 0, 0.05e6, 0, 1e8),
    NUM("prange", "Pa", "pressure rise from cracking to fully open", 0, 0.2e6, 1e2, 1e8),
    NUM("amax", "m^2", "area fully open", 1, 0, 1e-9, 1),
    NUM("leak", "m^2", "leakage area when closed", 0, 0, 0, 1),
    NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1),
};
static const exh_signal_def check_sig[] = {
    {"Q", "m^3/s", "flow in -> out"}, {"dp", "Pa", "p_in - p_out"}, {"E", "J", "energy dissipated"}};
/* area of a pressure-opened valve: amax*sramp((dp - pc)/pr) + leak; ipr = 1/pr */
static double popen(double dp, double pc, double ipr, double amax, double leak, double w,
                    double* dadp) {
  double dr;
  double r = exh_sramp((dp - pc) * ipr, w, &dr);
  *dadp = amax * dr * ipr;
  return amax * r + leak;
}
static int check_setup(exh_build* b, exh_elem* e, char* err, int n) {
  e->aux[0] = 1.0 / e->par[CK_PRANGE];
  exh_claim(b, e, 0, 1);
  return 0;
}
static void check_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[CK_IN], b = e->node[CK_OUT];
  double dp = c->pn[a] - c->pn[b], dadp;
  double A = popen(dp, e->par[CK_PCRACK], e->aux[0], e->par[CK_AMAX], e->par[CK_LEAK],
                   0.1, &dadp);
  int k[3] = {exh_py(c, a), exh_py(c, b), -1};
  double dA[3] = {dadp, -dadp, 0};
  double q = path(c, a, b, e->par[CK_CD], A, k, dA);
  acc(c, e, 0, dp * q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[0] = q; s[1] = dp; s[2] = accv(c, e, 0);
  }
}
static const exh_type t_check = {
    "check",
    "Check valve: area `amax sramp((dp - pcrack)/prange) + leak` with dp = p_in - p_out "
    "(sramp: clip to [0, 1] with C1 corners of 10 % width), flow as `orifice`. A one-way flow "
    "control valve (seed 1 DP1/KO1) is an `orifice` and a `check` between the same two nodes.",
    COUNT(check_par), check_par, COUNT(check_sig), check_sig, 0, NULL, check_setup, NULL,
    check_eval, 0};

/* ======================================================================== */
/* relief valve                                                               */
enum { RV_IN, RV_OUT, RV_PCRACK, RV_PFULL, RV_AMAX, RV_LEAK, RV_CD, RV_SMOOTH, RV_DYN,
       RV_MASS, RV_DAMP, RV_XMAX, RV_ASEAT, RV_THETA, RV_KSTOP, RV_CSTOP };
static const exh_param_def relief_par[] = {
    PORT("in", "protected line"),
    PORT("out", "tank side"),
    NUM("pcrack", "Pa", "cracking pressure p_in - p_out (valve starts to open)", 1, 0, 0, 1e9),
    NUM("pfull", "Pa", "full-flow pressure: area reaches amax (spec-sheet 'setting' at rated "
        "flow)", 1, 0, 0, 1e9),
    NUM("amax", "m^2", "area fully open", 1, 0, 1e-9, 1),
    NUM("leak", "m^2", "leakage area when closed", 0, 0, 0, 1),
    NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1),
    NUM("smooth", "-", "width of the smoothed corners, fraction of the regulation range", 0, 0.05,
        0, 0.45),
    NUM("dynamic", "-", "1: poppet mass-spring-damper instead of the static characteristic", 0, 0,
        0, 1),
    NUM("mass", "kg", "poppet mass (dynamic)", 0, 0.02, 1e-5, 10),
    NUM("damping", "N*s/m", "poppet viscous damping (dynamic)", 0, 20, 0, 1e6),
    NUM("xmax", "m", "poppet stroke where area = amax (dynamic)", 0, 2e-3, 1e-6, 0.1),
    NUM("aseat", "m^2", "seat area the pressure acts on (dynamic)", 0, 5e-5, 1e-8, 1e-2),
    NUM("theta", "rad", "jet angle of the steady flow force (dynamic; 69 deg)", 0, 1.204, 0, 1.571),
    NUM("kstop", "N/m", "stiffness of the poppet's stops (dynamic)", 0, 1e6, 1e2, 1e10),
    NUM("cstop", "N*s/m", "damping of the poppet's stops while in contact (dynamic)", 0, 200, 0,
        1e7),
};
static const exh_signal_def relief_sig[] = {
    {"Q", "m^3/s", "flow in -> out"}, {"dp", "Pa", "p_in - p_out"}, {"A", "m^2", "opening area"},
    {"x", "m", "poppet lift (dynamic; static: equivalent lift)"}, {"E", "J", "energy dissipated"}};
static int relief_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (!(e->par[RV_PFULL] > e->par[RV_PCRACK]))
    return exh_elem_error(e, "pfull", err, n, "full-flow pressure %g Pa must exceed the "
                          "cracking pressure %g Pa", e->par[RV_PFULL], e->par[RV_PCRACK]);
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
  double A = popen(dp, e->par[RV_PCRACK], e->aux[0], e->par[RV_AMAX], e->par[RV_LEAK],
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
    s[0] = q; s[1] = dp; s[2] = A; s[3] = x; s[4] = accv(c, e, 0);
  }
}
static const exh_type t_relief = {
    "relief",
    "Relief / safety valve (seed 1 eq. 4 corrected). Static: area 0 for dp <= pcrack, rising "
    "linearly to amax at dp = pfull, amax above, with C1 corners of width `smooth` (fraction "
    "of pfull - pcrack) inside the range: `A = amax sramp((dp - pcrack)/(pfull - pcrack)) + "
    "leak`, in the middle `A = amax (u - w/2)/(1 - w)`. Dynamic (`dynamic=1`, seed 2 Fig. 7): "
    "poppet `m x'' = dp As - pcrack As - k x - c x' - 2 Cd A dp cos(theta) + F_stop` with "
    "`k = (pfull - pcrack) As/xmax`, `A = amax clip(x/xmax) + leak`, stops at 0 and xmax that "
    "push only.",
    COUNT(relief_par), relief_par, COUNT(relief_sig), relief_sig, 0, NULL, relief_setup,
    relief_init, relief_eval, 0};

/* ======================================================================== */
/* overload (port) relief with anti-cavitation make-up                       */
enum { OV_PORT, OV_TANK, OV_PCRACK, OV_PFULL, OV_AMAX, OV_LEAK, OV_CD, OV_SMOOTH,
       OV_MPC, OV_MPR, OV_MAMAX };
static const exh_param_def overload_par[] = {
    PORT("port", "protected actuator line"),
    PORT("tank", "return line"),
    NUM("pcrack", "Pa", "relief cracking pressure p_port - p_tank", 1, 0, 0, 1e9),
    NUM("pfull", "Pa", "relief full-flow pressure", 1, 0, 0, 1e9),
    NUM("amax", "m^2", "relief area fully open", 1, 0, 1e-9, 1),
    NUM("leak", "m^2", "relief leakage area", 0, 0, 0, 1),
    NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1),
    NUM("smooth", "-", "corner width of the relief characteristic, fraction of its range", 0, 0.05,
        0, 0.45),
    NUM("mk_pcrack", "Pa", "make-up check cracking pressure p_tank - p_port", 0, 0.02e6, 0, 1e7),
    NUM("mk_prange", "Pa", "make-up check pressure to open fully", 0, 0.05e6, 1e2, 1e7),
    NUM("mk_amax", "m^2", "make-up check area fully open", 0, 2e-4, 1e-9, 1),
};
static const exh_signal_def overload_sig[] = {
    {"Q", "m^3/s", "relief flow port -> tank"}, {"Qm", "m^3/s", "make-up flow tank -> port"},
    {"dp", "Pa", "p_port - p_tank"}, {"E", "J", "energy dissipated"}};
static int overload_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (!(e->par[OV_PFULL] > e->par[OV_PCRACK]))
    return exh_elem_error(e, "pfull", err, n, "full-flow pressure %g Pa must exceed the "
                          "cracking pressure %g Pa", e->par[OV_PFULL], e->par[OV_PCRACK]);
  e->aux[0] = 1.0 / (e->par[OV_PFULL] - e->par[OV_PCRACK]);
  e->aux[1] = 1.0 / e->par[OV_MPR];
  exh_claim(b, e, 0, 1);
  return 0;
}
static void overload_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[OV_PORT], b = e->node[OV_TANK];
  int ya = exh_py(c, a), yb = exh_py(c, b);
  double dp = c->pn[a] - c->pn[b], dadp;
  double A = popen(dp, e->par[OV_PCRACK], e->aux[0], e->par[OV_AMAX],
                   e->par[OV_LEAK], e->par[OV_SMOOTH], &dadp);
  int k[3] = {ya, yb, -1};
  double dA[3] = {dadp, -dadp, 0};
  double q = path(c, a, b, e->par[OV_CD], A, k, dA);
  double Am = popen(-dp, e->par[OV_MPC], e->aux[1], e->par[OV_MAMAX], 0, 0.1, &dadp);
  double dAm[3] = {-dadp, dadp, 0};
  double qm = path(c, b, a, e->par[OV_CD], Am, k, dAm);
  acc(c, e, 0, dp * q - dp * qm);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[0] = q; s[1] = qm; s[2] = dp; s[3] = accv(c, e, 0);
  }
}
static const exh_type t_overload = {
    "overload",
    "Overload (port) relief valve with anti-cavitation make-up check, between an actuator line "
    "and the return line: the relief law of `relief` (static) from port to tank, and a check "
    "from tank to port that opens when the port falls `mk_pcrack` below the tank line.",
    COUNT(overload_par), overload_par, COUNT(overload_sig), overload_sig, 0, NULL,
    overload_setup, NULL, overload_eval, 0};

/* ======================================================================== */
/* holding: pilot-operated check (anti-drift / load-holding valve)           */
enum { HV_IN, HV_OUT, HV_PILOT, HV_PCRACK, HV_PRANGE, HV_AMAX, HV_RATIO, HV_PPILOT, HV_PPRANGE,
       HV_LEAK, HV_CD };
static const exh_param_def holding_par[] = {
    PORT("in", "valve side (free flow in -> out lifts the load)"),
    PORT("out", "actuator side (holds the load)"),
    {"pilot", "node", "pilot line that opens the reverse path (the other work line)", EXH_PSENSE,
     1, 0, 0, 0},
    NUM("pcrack", "Pa", "free-flow cracking pressure p_in - p_out", 0, 0.1e6, 0, 1e7),
    NUM("prange", "Pa", "free-flow pressure to open fully", 0, 0.2e6, 1e2, 1e7),
    NUM("amax", "m^2", "area fully open", 1, 0, 1e-9, 1),
    NUM("ratio", "-", "pilot area / seat area", 0, 4, 0.1, 100),
    NUM("ppilot", "Pa", "pilot pressure that starts opening with no load", 0, 0.5e6, 0, 1e8),
    NUM("pprange", "Pa", "further pilot pressure to open fully", 0, 1.0e6, 1e2, 1e8),
    NUM("leak", "m^2", "leakage area when closed (drift)", 0, 0, 0, 1e-4),
    NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1),
};
static const exh_signal_def holding_sig[] = {
    {"Q", "m^3/s", "flow in -> out"}, {"dp", "Pa", "p_in - p_out"},
    {"open", "-", "reverse (pilot) opening 0..1"}, {"E", "J", "energy dissipated"}};
static int holding_setup(exh_build* b, exh_elem* e, char* err, int n) {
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
  /* reverse opening when ratio (p_pilot - ppilot) exceeds the load p_out - p_in */
  double pi = c->pn[pl] - e->par[HV_PPILOT] + dp * e->aux[2];
  double rr = exh_sramp(pi * e->aux[1], 0.1, &dr);
  dr *= e->aux[1];
  double r = rf + rr - rf * rr; /* either path open */
  double am = e->par[HV_AMAX];
  double A = am * r + e->par[HV_LEAK];
  double drdp = df * (1 - rr) + dr * (1 - rf) * e->aux[2];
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
    s[0] = q; s[1] = dp; s[2] = rr; s[3] = accv(c, e, 0);
  }
}
static const exh_type t_holding = {
    "holding",
    "Pilot-operated check (holding / anti-drift valve) between the valve line `in` and the "
    "actuator line `out`: free flow in -> out like `check`; the reverse path opens when "
    "`p_pilot - ppilot + (p_in - p_out)/ratio > 0`, fully after `pprange` more. The area is "
    "`amax (rf + rr - rf rr) + leak`.",
    COUNT(holding_par), holding_par, COUNT(holding_sig), holding_sig, 0, NULL, holding_setup,
    NULL, holding_eval, 0};

/* ======================================================================== */
/* pumps                                                                      */
static const exh_signal_def input_speed[] = {
    {"speed", "rad/s", "shaft speed (set by the host; default the parameter `speed`)"}};
enum { PU_IN, PU_OUT, PU_D, PU_SPEED, PU_ETAV, PU_PRATED };
static const exh_param_def pump_par[] = {
    PORT("in", "suction (usually the tank)"),
    PORT("out", "delivery"),
    NUM("D", "m^3/rev", "displacement per revolution", 1, 0, 1e-8, 1e-2),
    NUM("speed", "rad/s", "rated and initial shaft speed (2000 rpm = 209.4 rad/s)", 1, 0, 0, 2e3),
    NUM("etav", "-", "volumetric efficiency at prated and speed", 0, 0.95, 0.3, 1),
    NUM("prated", "Pa", "pressure of the rated volumetric efficiency", 0, 16e6, 1e5, 1e9),
};
static const exh_signal_def pump_sig[] = {
    {"p", "Pa", "delivery pressure"}, {"Q", "m^3/s", "net delivered flow"},
    {"Qi", "m^3/s", "ideal flow D*speed/(2 pi)"}, {"speed", "rad/s", "shaft speed"},
    {"P", "W", "hydraulic shaft power (p_out - p_in) Qi"}, {"W", "J", "work put in, int P dt"},
    {"E", "J", "leakage loss"}};
static int pump_setup(exh_build* b, exh_elem* e, char* err, int n) {
  /* leakage coefficient from the volumetric efficiency at the rated point:
   * Qleak(prated) = (1 - etav) D speed/(2 pi)  ->  kleak = that / prated */
  e->aux[0] = (1.0 - e->par[PU_ETAV]) * e->par[PU_D] * e->par[PU_SPEED] / (2 * EXH_PI) /
              e->par[PU_PRATED];
  exh_claim(b, e, 0, 2);
  return 0;
}
static void pump_init(const exh_model* m, const exh_elem* e, double* u, double* y, double* ds) {
  u[e->u0] = e->par[PU_SPEED];
}
/* ideal flow qi from in to out plus leakage back; accumulators W (0), E (1) */
static void pump_flows(const exh_elem* e, exh_ctx* c, int a, int b, double qi, int col_d,
                       double dqi_dd, double kleak, double* out_q) {
  double dp = c->pn[b] - c->pn[a];
  double ql = kleak * dp;
  exh_flow(c, a, b, qi - ql);
  exh_jflow(c, a, b, col_d, dqi_dd);
  exh_jflow(c, a, b, exh_py(c, b), -kleak);
  exh_jflow(c, a, b, exh_py(c, a), kleak);
  acc(c, e, 0, dp * qi);
  acc(c, e, 1, dp * ql);
  *out_q = qi - ql;
}
static void pump_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[PU_IN], b = e->node[PU_OUT];
  double w = c->u[e->u0];
  double qi = e->par[PU_D] * w / (2 * EXH_PI), q;
  pump_flows(e, c, a, b, qi, -1, 0.0, e->aux[0], &q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    double dp = c->pn[b] - c->pn[a];
    s[0] = c->pn[b]; s[1] = q; s[2] = qi; s[3] = w; s[4] = dp * qi; s[5] = accv(c, e, 0);
    s[6] = accv(c, e, 1);
  }
}
static const exh_type t_pump = {
    "pump",
    "Fixed-displacement pump (seed 1 eq. 5 corrected): ideal flow `Qi = D w/(2 pi)` less the "
    "leakage `kleak (p_out - p_in)`, `kleak = (1 - etav) D speed/(2 pi)/prated`, so that the "
    "volumetric efficiency is etav at the rated point. Input `speed` (rad/s) may vary.",
    COUNT(pump_par), pump_par, COUNT(pump_sig), pump_sig, 1, input_speed, pump_setup, pump_init,
    pump_eval, 0};

enum { VP_IN, VP_OUT, VP_DMAX, VP_DMIN, VP_SPEED, VP_ETAV, VP_PRATED, VP_TAU, VP_PCUT,
       VP_PCUTR, VP_POWER, VP_CROSS, VP_NFC, VP_NFCTAB };
static const exh_param_def varpump_par[] = {
    PORT("in", "suction"),
    PORT("out", "delivery"),
    NUM("Dmax", "m^3/rev", "largest displacement", 1, 0, 1e-8, 1e-2),
    NUM("Dmin", "m^3/rev", "smallest displacement (standby)", 0, 0, 0, 1e-2),
    NUM("speed", "rad/s", "rated and initial shaft speed", 1, 0, 0, 2e3),
    NUM("etav", "-", "volumetric efficiency at prated, speed and Dmax", 0, 0.95, 0.3, 1),
    NUM("prated", "Pa", "pressure of the rated volumetric efficiency", 0, 30e6, 1e5, 1e9),
    NUM("tau", "s", "time constant of the displacement response", 0, 0.05, 1e-4, 10),
    NUM("pcut", "Pa", "pressure cut-off: displacement starts to fall (0 = none)", 0, 0, 0, 1e9),
    NUM("pcutrange", "Pa", "pressure rise over which the cut-off reaches Dmin", 0, 1e6, 1e3, 1e8),
    NUM("power", "W", "shaft power limit of this pump (0 = none); with `cross`: its share, "
        "(p + p_cross)/2 Qi <= power", 0, 0, 0, 1e8),
    SENSE("cross", "delivery of the other pump (power cross-sensing)"),
    SENSE("nfc", "negative-flow-control pilot node (upstream of the negacon orifice)"),
    TAB("nfc_table", "Pa:-", "displacement fraction of Dmax against the negacon pilot pressure"),
};
static const exh_signal_def varpump_sig[] = {
    {"p", "Pa", "delivery pressure"}, {"Q", "m^3/s", "net delivered flow"},
    {"Qi", "m^3/s", "ideal flow D*speed/(2 pi)"}, {"speed", "rad/s", "shaft speed"},
    {"P", "W", "hydraulic shaft power (p_out - p_in) Qi"}, {"W", "J", "work put in"},
    {"E", "J", "leakage loss"}, {"D", "m^3/rev", "displacement"},
    {"Dcmd", "m^3/rev", "regulator command (min of the limits)"}};
static const double nfc_default_x[] = {0.0, 0.8e6, 3.0e6};
static const double nfc_default_y[] = {1.0, 1.0, 0.15};
static int varpump_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (e->par[VP_DMIN] > e->par[VP_DMAX])
    return exh_elem_error(e, "Dmin", err, n, "Dmin %g must not exceed Dmax %g", e->par[VP_DMIN],
                          e->par[VP_DMAX]);
  if (e->node[VP_NFC] >= 0 && e->tab[VP_NFCTAB].n == 0) {
    /* parameters.md section 4 [E]: Qmax below 0.8 MPa, 15 % at 3 MPa */
    e->tab[VP_NFCTAB].n = 3;
    e->tab[VP_NFCTAB].x = nfc_default_x;
    e->tab[VP_NFCTAB].y = nfc_default_y;
  }
  if (e->tab[VP_NFCTAB].n > 0 && e->node[VP_NFC] < 0)
    return exh_elem_error(e, "nfc_table", err, n, "needs the pilot node `nfc`");
  for (int i = 0; i < e->tab[VP_NFCTAB].n; i++)
    if (e->tab[VP_NFCTAB].y[i] < 0 || e->tab[VP_NFCTAB].y[i] > 1)
      return exh_elem_error(e, "nfc_table", err, n, "fractions must lie in [0, 1]");
  e->aux[0] = (1.0 - e->par[VP_ETAV]) * e->par[VP_DMAX] * e->par[VP_SPEED] / (2 * EXH_PI) /
              e->par[VP_PRATED];
  exh_claim(b, e, 1, 2);
  return 0;
}
static void varpump_init(const exh_model* m, const exh_elem* e, double* u, double* y, double* ds) {
  u[e->u0] = e->par[VP_SPEED];
  y[e->y0] = e->par[VP_DMAX];
}
/* regulator command and its derivatives by p_out, p_cross, p_nfc */
static double varpump_cmd(const exh_elem* e, const exh_ctx* c, double w, double* dd) {
  double dmax = e->par[VP_DMAX], d = dmax;
  dd[0] = dd[1] = dd[2] = 0;
  double po = c->pn[e->node[VP_OUT]];
  if (e->node[VP_NFC] >= 0) {
    double s;
    double f = exh_table_eval(&e->tab[VP_NFCTAB], c->pn[e->node[VP_NFC]], &s);
    d = dmax * f;
    dd[2] = dmax * s;
  }
  if (e->par[VP_POWER] > 0 && w > 0) {
    int cr = e->node[VP_CROSS];
    double pm = cr >= 0 ? 0.5 * (po + c->pn[cr]) : po; /* mean sensed pressure */
    if (pm > 0) {
      double dp = 2 * EXH_PI * e->par[VP_POWER] / (w * pm);
      if (dp < d) {
        d = dp;
        double dpm = -dp / pm;
        dd[0] = cr >= 0 ? 0.5 * dpm : dpm;
        dd[1] = cr >= 0 ? 0.5 * dpm : 0;
        dd[2] = 0;
      }
    }
  }
  if (e->par[VP_PCUT] > 0) {
    double s;
    double r = clip01((po - e->par[VP_PCUT]) / e->par[VP_PCUTR], &s);
    double dc = dmax - (dmax - e->par[VP_DMIN]) * r;
    if (dc < d) {
      d = dc;
      dd[0] = -(dmax - e->par[VP_DMIN]) * s / e->par[VP_PCUTR];
      dd[1] = dd[2] = 0;
    }
  }
  if (d < e->par[VP_DMIN]) {
    d = e->par[VP_DMIN];
    dd[0] = dd[1] = dd[2] = 0;
  }
  return d;
}
static void varpump_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[VP_IN], b = e->node[VP_OUT];
  double w = c->u[e->u0];
  int iD = e->y0;
  double D = c->y[iD];
  double dd[3];
  double dcmd = varpump_cmd(e, c, w, dd);
  double tau = e->par[VP_TAU];
  c->f[iD] = (dcmd - D) / tau;
  exh_jac(c, iD, iD, -1.0 / tau);
  exh_jac(c, iD, exh_py(c, b), dd[0] / tau);
  if (e->node[VP_CROSS] >= 0) exh_jac(c, iD, exh_py(c, e->node[VP_CROSS]), dd[1] / tau);
  if (e->node[VP_NFC] >= 0) exh_jac(c, iD, exh_py(c, e->node[VP_NFC]), dd[2] / tau);
  double qi = D * w / (2 * EXH_PI), q;
  pump_flows(e, c, a, b, qi, iD, w / (2 * EXH_PI), e->aux[0], &q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    double dp = c->pn[b] - c->pn[a];
    s[0] = c->pn[b]; s[1] = q; s[2] = qi; s[3] = w; s[4] = dp * qi; s[5] = accv(c, e, 0);
    s[6] = accv(c, e, 1); s[7] = D; s[8] = dcmd;
  }
}
static const exh_type t_varpump = {
    "varpump",
    "Variable-displacement pump with regulator. Displacement follows the command with a first-"
    "order lag, `D' = (Dcmd - D)/tau`, `Dcmd = max(Dmin, min(D_nfc, D_power, D_cut))`: "
    "negative flow control `D_nfc = Dmax nfc_table(p_nfc)` (default table: 1 up to 0.8 MPa, "
    "0.15 at 3 MPa, parameters.md section 4); power limit `D_power = 2 pi power/(w p_m)` with "
    "p_m the delivery pressure, or with `cross` the mean of both pumps' (cross-sensing: "
    "`(p1 + p2)/2 Qi = power` on the limit, so two pumps share 2*power); pressure cut-off "
    "falling linearly from Dmax at pcut to Dmin at pcut + pcutrange. Flow and leakage as "
    "`pump` (kleak from etav at Dmax).",
    COUNT(varpump_par), varpump_par, COUNT(varpump_sig), varpump_sig, 1, input_speed,
    varpump_setup, varpump_init, varpump_eval, 0};

/* ======================================================================== */
/* cylinder                                                                   */
enum { CY_A, CY_B, CY_BORE, CY_ROD, CY_STROKE, CY_VDA, CY_VDB, CY_LEAK, CY_FPRE, CY_FC, CY_KBRK,
       CY_VBRK, CY_VTH, CY_VISC, CY_KSTOP, CY_CSTOP, CY_X0, CY_LMIN };
static const exh_param_def cylinder_par[] = {
    PORT("A", "cap-side (head, piston) chamber: pressurising it extends"),
    PORT("B", "rod-side (annulus) chamber"),
    NUM("bore", "m", "piston diameter", 1, 0, 1e-3, 2),
    NUM("rod", "m", "rod diameter", 1, 0, 1e-3, 2),
    NUM("stroke", "m", "stroke", 1, 0, 1e-3, 20),
    NUM("VdA", "m^3", "dead volume of the cap chamber at x = 0 (with its port)", 0, 5e-5, 0, 1),
    NUM("VdB", "m^3", "dead volume of the rod chamber at x = stroke", 0, 5e-5, 0, 1),
    NUM("leak", "m^3/(s*Pa)", "internal leakage coefficient A <-> B", 0, 0, 0, 1e-6),
    NUM("Fpre", "N", "friction preload", 0, 20, 0, 1e7),
    NUM("fc", "N/Pa", "Coulomb friction per unit of pA + pB", 0, 1e-4, 0, 1),
    NUM("Kbrk", "-", "breakaway / Coulomb friction ratio", 0, 1.2, 1, 10),
    NUM("vbrk", "m/s", "breakaway velocity", 0, 0.01, 1e-6, 10),
    NUM("vth", "m/s", "velocity threshold of the tanh sign", 0, 1e-3, 1e-7, 10),
    NUM("b", "N*s/m", "viscous friction coefficient", 0, 5e3, 0, 1e8),
    NUM("kstop", "N/m", "end-stop stiffness of a standalone circuit; 0 = none (in a MuJoCo model "
        "it must be 0: the stops are the tendon's limits)", 0, 0, 0, 1e13),
    NUM("cstop", "N*s/m", "end-stop damping while in contact and pushing", 0, 1e6, 0, 1e10),
    NUM("x0", "m", "initial piston extension", 0, 0, -1, 20),
    NUM("Lmin", "m", "pin-to-pin length when fully retracted (MuJoCo binding: x = tendon length "
        "- Lmin); 0 = standalone only", 0, 0, 0, 100),
};
static const exh_signal_def cylinder_sig[] = {
    {"pA", "Pa", "cap chamber pressure"}, {"pB", "Pa", "rod chamber pressure"},
    {"x", "m", "piston extension, 0 = retracted"}, {"v", "m/s", "piston velocity"},
    {"F", "N", "force on the load, extending positive: Fh - Ff + Fstop"},
    {"Fh", "N", "hydraulic force pA AA - pB AB"}, {"Ff", "N", "friction force"},
    {"Fstop", "N", "end-stop force"},
    {"W", "J", "hydraulic work delivered, int Fh v dt"}, {"E", "J", "internal leakage loss"},
    {"Ef", "J", "friction work, int Ff v dt"}};
static const exh_signal_def cylinder_in[] = {
    {"x", "m", "piston extension at the start of the step (advanced by v*h)"},
    {"v", "m/s", "piston velocity over the step"}};
static int cylinder_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (!(e->par[CY_ROD] < e->par[CY_BORE]))
    return exh_elem_error(e, "rod", err, n, "rod diameter %g m must be below the bore %g m",
                          e->par[CY_ROD], e->par[CY_BORE]);
  if (e->node[CY_A] == e->node[CY_B])
    return exh_elem_error(e, "B", err, n, "ports A and B are the same node");
  double AA = 0.25 * EXH_PI * e->par[CY_BORE] * e->par[CY_BORE];
  double AB = AA - 0.25 * EXH_PI * e->par[CY_ROD] * e->par[CY_ROD];
  e->aux[0] = AA;
  e->aux[1] = AB;
  b->m->node[e->node[CY_A]].vfix += e->par[CY_VDA];
  b->m->node[e->node[CY_B]].vfix += e->par[CY_VDB];
  /* smallest swept volume the nodes can see: for the floor only */
  exh_claim(b, e, 0, 3);
  return 0;
}
static void cylinder_init(const exh_model* m, const exh_elem* e, double* u, double* y, double* ds) {
  u[e->u0] = e->par[CY_X0];
  u[e->u0 + 1] = 0.0;
}
/* friction (Simscape Cylinder Friction form); mm: [v, breakaway factor, tanh(v/vth)], the
 * velocity terms, recomputed only when v changes (the velocity is an input, constant over a
 * step, and evaluations come many a step) */
static double cyl_friction_m(const exh_elem* e, double pA, double pB, double v, double* mm) {
  if (memcmp(&mm[0], &v, sizeof v) != 0) { /* bit for bit (-0 is not +0); NaN: empty */
    mm[0] = v;
    mm[1] = 1.0 + (e->par[CY_KBRK] - 1.0) * exp(-fabs(v) / e->par[CY_VBRK]);
    mm[2] = tanh(v / e->par[CY_VTH]);
  }
  double pc = pA + pB;
  if (pc < 0) pc = 0;
  double fc = e->par[CY_FPRE] + e->par[CY_FC] * pc;
  return fc * mm[1] * mm[2] + e->par[CY_VISC] * v;
}
static double cyl_friction(const exh_elem* e, double pA, double pB, double v) {
  double mm[3] = {NAN, 0, 0};
  return cyl_friction_m(e, pA, pB, v, mm);
}
static double cyl_stop(const exh_elem* e, double x, double v) {
  double k = e->par[CY_KSTOP], cs = e->par[CY_CSTOP], L = e->par[CY_STROKE];
  if (k <= 0) return 0;
  if (x < 0) {
    double f = -k * x - cs * v;
    return f > 0 ? f : 0;
  }
  if (x > L) {
    double f = -k * (x - L) - cs * v;
    return f < 0 ? f : 0;
  }
  return 0;
}
static void cylinder_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[CY_A], b = e->node[CY_B];
  double AA = e->aux[0], AB = e->aux[1];
  double v = c->u[e->u0 + 1];
  double x = c->u[e->u0] + v * c->s;
  c->vol[a] += AA * x;
  c->dvol[a] += AA * v;
  c->vol[b] += AB * (e->par[CY_STROKE] - x);
  c->dvol[b] -= AB * v;
  double pA = c->pn[a], pB = c->pn[b];
  double kl = e->par[CY_LEAK];
  double ql = kl * (pA - pB);
  exh_flow(c, a, b, ql);
  exh_jflow(c, a, b, exh_py(c, a), kl);
  exh_jflow(c, a, b, exh_py(c, b), -kl);
  double fh = pA * AA - pB * AB;
  double ff = cyl_friction_m(e, pA, pB, v, c->memo + 3 * (e - c->m->elem));
  acc(c, e, 0, fh * v);
  acc(c, e, 1, (pA - pB) * ql);
  acc(c, e, 2, ff * v);
  if (c->sig) {
    double* s = c->sig + e->s0;
    double fs = cyl_stop(e, x, v);
    s[0] = pA; s[1] = pB; s[2] = x; s[3] = v; s[4] = fh - ff + fs; s[5] = fh; s[6] = ff;
    s[7] = fs; s[8] = accv(c, e, 0); s[9] = accv(c, e, 1); s[10] = accv(c, e, 2);
  }
}
static void cylinder_advance(const exh_model* m, const exh_elem* e, double* u, double* ds,
                             double h) {
  u[e->u0] += u[e->u0 + 1] * h;
}
static const exh_type t_cylinder = {
    "cylinder",
    "Double-acting cylinder (seed 1 eqs. 6-8 corrected). Chambers `VA = VdA + AA x`, `VB = VdB "
    "+ AB (stroke - x)` join the volumes of nodes A and B, with displacement flows AA v and "
    "-AB v. Force on the load `F = pA AA - pB AB - Ff + Fstop`, friction in the Simscape "
    "form `Ff = (Fpre + fc max(pA + pB, 0)) (1 + (Kbrk - 1) exp(-|v|/vbrk)) tanh(v/vth) + b v`, "
    "end stops that push only: `Fstop = max(0, -kstop x - cstop v)` at x < 0 and `min(0, "
    "-kstop (x - stroke) - cstop v)` at x > stroke, for standalone circuits (kstop > 0); in a "
    "MuJoCo model the end stops are the cylinder tendon's limits, which MuJoCo's constraint "
    "solver treats implicitly (a stiff stop spring passed to MuJoCo as an explicit force would "
    "be unstable), so there kstop must be 0. Internal leakage `leak (pA - pB)`. Inputs "
    "`x` (at the start of the step) and `v`; within the step the piston moves at v.",
    COUNT(cylinder_par), cylinder_par, COUNT(cylinder_sig), cylinder_sig, 2, cylinder_in,
    cylinder_setup, cylinder_init, cylinder_eval, EXH_TACTUATOR, cylinder_advance};

/* ======================================================================== */
/* hydraulic motor with the swing parking brake                               */
enum { MO_A, MO_B, MO_C, MO_D, MO_ETAHM, MO_ETAV, MO_PRATED, MO_SPEED, MO_KCASE, MO_GEAR, MO_WTH,
       MO_VPORT, MO_SPOOL, MO_BRAKE, MO_BDELAY, MO_BK, MO_BC };
static const exh_param_def motor_par[] = {
    PORT("A", "port A: pressure here turns the motor positively"),
    PORT("B", "port B"),
    OPTPORT("C", "case drain (leakage to tank); none: no case leakage"),
    NUM("D", "m^3/rev", "displacement per revolution", 1, 0, 1e-8, 1e-1),
    NUM("etahm", "-", "hydro-mechanical efficiency", 0, 0.95, 0.3, 1),
    NUM("etav", "-", "volumetric efficiency at prated and speed (internal leakage A <-> B)", 0,
        0.97, 0.3, 1),
    NUM("prated", "Pa", "pressure of the rated volumetric efficiency", 0, 25e6, 1e5, 1e9),
    NUM("speed", "rad/s", "motor speed of the rated volumetric efficiency", 0, 200, 1e-3, 1e4),
    NUM("kcase", "m^3/(s*Pa)", "case leakage coefficient of each port to C", 0, 0, 0, 1e-6),
    NUM("gear", "-", "motor speed / joint speed (reduction to the driven joint)", 0, 1, 1e-3, 1e4),
    NUM("wth", "rad/s", "motor speed below which the loss torque fades (tanh)", 0, 0.5, 1e-6, 1e3),
    NUM("Vport", "m^3", "internal volume of each port", 0, 1e-4, 0, 1),
    SPOOLREF("spool", "valve section whose command releases the parking brake"),
    NUM("brake", "N*m", "parking brake holding torque at the joint (0 = no brake)", 0, 0, 0, 1e9),
    NUM("brake_delay", "s", "time in neutral (|cmd| < 0.02) after which the brake engages", 0, 5,
        0, 1e3),
    NUM("brake_k", "N*m/rad", "stiffness of the engaged brake at the joint (explicit in MuJoCo: "
        "keep h sqrt(k/I) < 0.5)", 0, 1e9, 1, 1e13),
    NUM("brake_c", "N*m*s/rad", "damping of the engaged brake at the joint (keep h c/I < 1)", 0,
        1e7, 0, 1e12),
};
static const exh_signal_def motor_sig[] = {
    {"pA", "Pa", "port A pressure"}, {"pB", "Pa", "port B pressure"},
    {"w", "rad/s", "joint speed"}, {"T", "N*m", "torque on the joint (hydraulic and brake)"},
    {"Q", "m^3/s", "displacement flow A -> B, D w gear/(2 pi)"},
    {"brake", "-", "1 while the parking brake is engaged"},
    {"Tb", "N*m", "brake torque on the joint"},
    {"W", "J", "hydraulic work converted, int (pA - pB) Q dt"},
    {"E", "J", "leakage loss"}, {"Em", "J", "mechanical loss, int Tloss w_motor dt"}};
static const exh_signal_def motor_in[] = {
    {"w", "rad/s", "joint speed over the step"},
    {"angle", "rad", "joint angle at the start of the step (advanced by w*h)"}};
enum { MD_TIMER, MD_ENGAGED, MD_LOCK }; /* discrete states: s in neutral; 0/1/2; rad */
static int motor_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (e->node[MO_A] == e->node[MO_B])
    return exh_elem_error(e, "B", err, n, "ports A and B are the same node");
  if (e->par[MO_BRAKE] > 0 && e->node[MO_SPOOL] < 0)
    return exh_elem_error(e, "spool", err, n, "a brake needs the section whose command "
                          "releases it (spool=SECTION)");
  /* internal leakage from etav at the rated point when motoring:
   * Q = D w/(2 pi)/etav -> Qleak = (1/etav - 1) D w/(2 pi) at prated */
  e->aux[0] = (1.0 / e->par[MO_ETAV] - 1.0) * e->par[MO_D] * e->par[MO_SPEED] / (2 * EXH_PI) /
              e->par[MO_PRATED];
  b->m->node[e->node[MO_A]].vfix += e->par[MO_VPORT];
  b->m->node[e->node[MO_B]].vfix += e->par[MO_VPORT];
  exh_claim(b, e, 0, 3);
  e->nd = 3;
  return 0;
}
static void motor_init(const exh_model* m, const exh_elem* e, double* u, double* y, double* ds) {
  u[e->u0] = 0.0;
  u[e->u0 + 1] = 0.0;
  /* parked: engaged, lock angle taken at the first step's start (state 2) */
  ds[e->d0 + MD_TIMER] = e->par[MO_BDELAY];
  ds[e->d0 + MD_ENGAGED] = e->par[MO_BRAKE] > 0 ? 2.0 : 0.0;
  ds[e->d0 + MD_LOCK] = 0.0;
}
/* brake torque on the joint: a spring-damper anchored at the lock angle, slipping at the
 * holding torque */
static double motor_brake(const exh_elem* e, const double* u, const double* ds) {
  double eng = ds[e->d0 + MD_ENGAGED];
  if (eng == 0.0) return 0.0;
  double w = u[e->u0], th = u[e->u0 + 1];
  double t = -e->par[MO_BC] * w;
  if (eng == 1.0) t -= e->par[MO_BK] * (th - ds[e->d0 + MD_LOCK]);
  double tm = e->par[MO_BRAKE];
  return t > tm ? tm : (t < -tm ? -tm : t);
}
static void motor_advance(const exh_model* m, const exh_elem* e, double* u, double* ds,
                          double h) {
  double* d = ds + e->d0;
  if (d[MD_ENGAGED] == 2.0) { /* take the lock angle at the start of this step */
    d[MD_ENGAGED] = 1.0;
    d[MD_LOCK] = u[e->u0 + 1];
  }
  u[e->u0 + 1] += u[e->u0] * h;
  if (e->par[MO_BRAKE] <= 0) return;
  double cmd = m->elem[e->node[MO_SPOOL]].u0 >= 0 ? u[m->elem[e->node[MO_SPOOL]].u0] : 0.0;
  if (fabs(cmd) >= 0.02) { /* released on command */
    d[MD_TIMER] = 0.0;
    d[MD_ENGAGED] = 0.0;
    return;
  }
  d[MD_TIMER] += h;
  if (d[MD_ENGAGED] == 0.0 && d[MD_TIMER] >= e->par[MO_BDELAY]) {
    d[MD_ENGAGED] = 1.0;
    d[MD_LOCK] = u[e->u0 + 1];
  }
}
static void motor_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[MO_A], b = e->node[MO_B], cc = e->node[MO_C];
  double wj = c->u[e->u0], wm = wj * e->par[MO_GEAR], D = e->par[MO_D];
  double pA = c->pn[a], pB = c->pn[b], dp = pA - pB;
  double qd = D * wm / (2 * EXH_PI);
  exh_flow(c, a, b, qd);
  double kl = e->aux[0];
  double ql = kl * dp;
  exh_flow(c, a, b, ql);
  exh_jflow(c, a, b, exh_py(c, a), kl);
  exh_jflow(c, a, b, exh_py(c, b), -kl);
  double loss = dp * ql;
  if (cc >= 0) {
    double kc = e->par[MO_KCASE], pC = c->pn[cc];
    double qa = kc * (pA - pC), qb = kc * (pB - pC);
    exh_flow(c, a, cc, qa);
    exh_flow(c, b, cc, qb);
    exh_jflow(c, a, cc, exh_py(c, a), kc);
    exh_jflow(c, a, cc, exh_py(c, cc), -kc);
    exh_jflow(c, b, cc, exh_py(c, b), kc);
    exh_jflow(c, b, cc, exh_py(c, cc), -kc);
    loss += (pA - pC) * qa + (pB - pC) * qb;
  }
  /* torque: ideal D dp/(2 pi) less a loss torque (1 - etahm) D |dp|/(2 pi) opposing the
   * motion: motoring gives etahm D dp/(2 pi), driven (braking) (2 - etahm) D dp/(2 pi) */
  double ti = D * dp / (2 * EXH_PI);
  double tl = (1.0 - e->par[MO_ETAHM]) * fabs(ti) * tanh(wm / e->par[MO_WTH]);
  acc(c, e, 0, dp * qd);
  acc(c, e, 1, loss);
  acc(c, e, 2, tl * wm);
  if (c->sig) {
    double* s = c->sig + e->s0;
    double tb = c->ds ? motor_brake(e, c->u, c->ds) : 0.0;
    s[0] = pA; s[1] = pB; s[2] = wj; s[3] = (ti - tl) * e->par[MO_GEAR] + tb; s[4] = qd;
    s[5] = c->ds && c->ds[e->d0 + MD_ENGAGED] != 0.0 ? 1.0 : 0.0; s[6] = tb;
    s[7] = accv(c, e, 0); s[8] = accv(c, e, 1); s[9] = accv(c, e, 2);
  }
}
static const exh_type t_motor = {
    "motor",
    "Hydraulic motor (swing drive). Displacement flow `D wm/(2 pi)` from A to B at motor "
    "speed `wm = gear w` (w the joint speed input), internal leakage `kleak (pA - pB)` with "
    "`kleak = (1/etav - 1) D speed/(2 pi)/prated`, case leakage `kcase (p - pC)` from each "
    "port. Joint torque `gear (D dp/(2 pi) - (1 - etahm) D |dp|/(2 pi) tanh(wm/wth)) + Tb`: "
    "the loss torque opposes the motion, so the efficiency reduces torque when motoring and "
    "adds braking torque when the load drives the motor. Crossover reliefs are two `relief` "
    "elements A->B and B->A. Parking brake (`brake` > 0): engages by itself once the "
    "command of section `spool` has been in neutral (|cmd| < 0.02) for `brake_delay`, and "
    "releases as soon as it is commanded; engaged, it holds the joint at the angle where it "
    "engaged with `Tb = -clip(brake_k (angle - lock) + brake_c w, -brake, brake)` (it slips "
    "above the holding torque). The machine starts parked (brake engaged at the first step's "
    "angle). Inputs `w` and `angle` (the plugin sets both from the joint).",
    COUNT(motor_par), motor_par, COUNT(motor_sig), motor_sig, 2, motor_in, motor_setup,
    motor_init, motor_eval, EXH_TACTUATOR, motor_advance};

/* ======================================================================== */
double exh_actuator_force(const exh_elem* e, const double* pn, const double* u,
                          const double* ds) {
  if (e->type == &t_cylinder) {
    double AA = e->aux[0], AB = e->aux[1];
    double pA = pn[e->node[CY_A]], pB = pn[e->node[CY_B]], x = u[e->u0], v = u[e->u0 + 1];
    return pA * AA - pB * AB - cyl_friction(e, pA, pB, v) + cyl_stop(e, x, v);
  }
  if (e->type == &t_motor) {
    double D = e->par[MO_D], dp = pn[e->node[MO_A]] - pn[e->node[MO_B]];
    double wm = u[e->u0] * e->par[MO_GEAR];
    double ti = D * dp / (2 * EXH_PI);
    double tl = (1.0 - e->par[MO_ETAHM]) * fabs(ti) * tanh(wm / e->par[MO_WTH]);
    return (ti - tl) * e->par[MO_GEAR] + motor_brake(e, u, ds);
  }
  return 0.0;
}

const exh_type* const exh_types[] = {
    &t_header, &t_fluid, &t_solver, &t_tank, &t_node, &t_orifice, &t_varorifice, &t_section,
    &t_check, &t_relief, &t_overload, &t_holding, &t_pump, &t_varpump, &t_cylinder, &t_motor,
};
const int exh_ntypes = COUNT(exh_types);
