/* Statements that are not flow elements: the format header, the fluid, the solver settings,
 * tanks and node declarations. Their `declare` hooks configure the model while it is built. */
#include "family.h"

/* ======================================================================== */
/* excahyd: the format header                                               */
const exh_type exh_type_header = {
    .name = "excahyd",
    .doc = "Format header, the first statement of every netlist: `excahyd 1` (format "
           "version 1).",
    .roles = EXH_ROLE_HEADER,
    .unnamed = 1,
};

/* ======================================================================== */
/* fluid                                                                      */
#define FLUID_PARAMS(X)                                                                      \
  X(FL_RHO, NUM("rho", "kg/m^3", "density", 0, 870, 500, 2000))                              \
  X(FL_BETA, NUM("beta", "Pa", "bulk modulus of the gas-free liquid (add hose compliance "  \
                 "with `node Kwall`)", 0, 1.5e9, 1e7, 1e11))                                 \
  X(FL_ALPHA, NUM("alpha", "-", "entrained gas volume / liquid volume at atmospheric "       \
                  "pressure; 0 = none (then the vapour-pressure cavitation model applies)",  \
                  0, 0.005, 0, 0.5))                                                         \
  X(FL_N, NUM("n", "-", "polytropic index of the entrained gas (1 isothermal, 1.4 "          \
              "adiabatic)", 0, 1.4, 1, 1.67))                                                \
  X(FL_NU, NUM("nu", "m^2/s", "kinematic viscosity (ISO VG 46 at 40 degC: 46e-6)", 0, 46e-6, \
               1e-7, 1e-2))                                                                  \
  X(FL_PVAP, NUM("pvap", "Pa", "vapour pressure, gauge (used with alpha = 0)", 0, -0.09e6,   \
                 -101325, 0))                                                                \
  X(FL_RE, NUM("Recrit", "-", "critical Reynolds number of the orifice laminar-turbulent "   \
               "transition", 0, 150, 1, 1e5))                                                \
  X(FL_PATM, NUM("patm", "Pa", "atmospheric pressure, absolute", 0, 101325, 5e4, 2e5))
EXH_PARAMS(FL, FLUID_PARAMS);
static int fluid_declare(exh_build* b, exh_elem* e, char* err, int n) {
  exh_fluid* fl = &b->m->fluid;
  fl->rho = e->par[FL_RHO]; fl->beta = e->par[FL_BETA]; fl->alpha = e->par[FL_ALPHA];
  fl->npoly = e->par[FL_N]; fl->nu = e->par[FL_NU]; fl->pvap = e->par[FL_PVAP];
  fl->recrit = e->par[FL_RE]; fl->patm = e->par[FL_PATM];
  return 0;
}
const exh_type exh_type_fluid = {
    .name = "fluid",
    .doc = "Hydraulic fluid (one statement at most; defaults to ISO VG 46 mineral oil).\n\n"
    "Effective bulk modulus with entrained air (MathWorks \"Hydraulic Fluid\"), gauge p:\n"
    "`E = beta [1 + alpha (pa/(pa+p))^(1/n)] / [1 + alpha pa^(1/n) beta / (n (pa+p)^((n+1)/n))]`;\n"
    "as p -> -pa, E -> n (pa+p) -> 0, so pressures stay above absolute vacuum.\n"
    "With alpha = 0 the modulus is constant above `pvap` and falls as `beta u^8`, "
    "`u = (p + patm)/(pvap + patm)`, below it (a vapour volume that grows while the node is "
    "emptied), so a cavitating node holds just below pvap and never reaches vacuum. Nodes "
    "below pvap are counted in `solver.cav`.",
    .roles = EXH_ROLE_FLUID,
    .unnamed = 1,
    EXH_TYPE_PARAMS(FL),
    .declare = fluid_declare,
};

/* ======================================================================== */
/* solver                                                                     */
#define SOLVER_PARAMS(X)                                                                     \
  X(SO_RTOL, NUM("rtol", "-", "relative tolerance of the Newton iterations (below 1e-6 it "  \
                 "scales the absolute ones, 1 Pa for pressures, down in proportion)", 0,    \
                 EXH_RTOL_DEFAULT, 1e-12, 1e-2))                                             \
  X(SO_SUBSTEPS, NUM("substeps", "-", "substeps per step at least (integer)", 0, 1, 1, 1000)) \
  X(SO_MAXSPLIT, NUM("maxsplit", "-", "times a substep may be halved when Newton fails "     \
                     "(integer)", 0, 10, 0, 20))                                             \
  X(SO_MAXITER, NUM("maxiter", "-", "Newton iterations per stage before the substep is "     \
                    "split (integer)", 0, 8, 2, 100))                                        \
  X(SO_EABS, NUM("eabs", "Pa", "overshoot test: smallest stage-1 pressure change examined "  \
                 "(a substep that would overshoot a stiff mode is redone by backward Euler)", \
                 0, 1e3, 0, 1e9))
EXH_PARAMS(SO, SOLVER_PARAMS);
static int solver_declare(exh_build* b, exh_elem* e, char* err, int n) {
  static const int integers[] = {SO_SUBSTEPS, SO_MAXSPLIT, SO_MAXITER};
  for (int i = 0; i < COUNT(integers); i++) {
    int k = integers[i];
    if (e->par[k] != floor(e->par[k]))
      return exh_stmt_error(e, err, n, "parameter '%s': %g is not an integer", SO_par[k].name,
                            e->par[k]);
  }
  exh_model* m = b->m;
  m->rtol = e->par[SO_RTOL];
  m->substeps = (int)e->par[SO_SUBSTEPS];
  m->maxsplit = (int)e->par[SO_MAXSPLIT];
  m->maxiter = (int)e->par[SO_MAXITER];
  m->eabs = e->par[SO_EABS];
  return 0;
}
const exh_type exh_type_solver = {
    .name = "solver",
    .doc = "Integrator settings (one statement at most). SDIRK2 (2nd order, L-stable) with "
           "Newton iterations on the analytic sparse Jacobian, substeps halved when Newton "
           "fails; see docs/numerics.md.",
    .roles = EXH_ROLE_SOLVER,
    .unnamed = 1,
    EXH_TYPE_PARAMS(SO),
    .declare = solver_declare,
};

/* ======================================================================== */
/* tank                                                                       */
#define TANK_PARAMS(X) X(TK_P, NUM("p", "Pa", "tank pressure, gauge", 0, 0, -1e5, 1e7))
EXH_PARAMS(TK, TANK_PARAMS);
static int tank_declare(exh_build* b, exh_elem* e, char* err, int n) {
  int ni = exh_build_node(b, e->name);
  if (ni < 0) return exh_oom(err, n);
  exh_node* nd = &b->m->node[ni]; /* declared once: names are unique */
  nd->tank = b->ielem;
  nd->ptank = e->par[TK_P];
  return 0;
}
const exh_type exh_type_tank = {
    .name = "tank",
    .doc = "Reservoir: a node held at the fixed pressure `p`. Its signals `T.Vin` and `T.E` "
           "count the oil volume returned and the energy `int p Q dt` it absorbs.",
    .roles = EXH_ROLE_TANK,
    EXH_TYPE_PARAMS(TK),
    .declare = tank_declare,
};

/* ======================================================================== */
/* node                                                                       */
#define NODE_PARAMS(X)                                                                       \
  X(ND_V, NUM("V", "m^3", "fixed oil volume: hose, pipe, gallery, valve cavities", 1, 0, 0,  \
              10))                                                                           \
  X(ND_P0, NUM("p0", "Pa", "initial pressure, gauge", 0, 0, -1e5, 1e9))                      \
  X(ND_KWALL, NUM("Kwall", "Pa", "stiffness of the hose wall, dV/V = dp/Kwall; 0 = rigid",   \
                  0, 0, 0, 1e12))
EXH_PARAMS(ND, NODE_PARAMS);
static int node_declare(exh_build* b, exh_elem* e, char* err, int n) {
  int ni = exh_build_node(b, e->name);
  if (ni < 0) return exh_oom(err, n);
  exh_node* nd = &b->m->node[ni];
  nd->decl = b->ielem;
  nd->vfix += e->par[ND_V];
  nd->p0 = e->par[ND_P0];
  nd->cwall = e->par[ND_KWALL] > 0 ? e->par[ND_V] / e->par[ND_KWALL] : 0.0;
  return 0;
}
const exh_type exh_type_node = {
    .name = "node",
    .doc = "Declares a node's fixed volume. Every node referenced by a port gets a pressure "
           "state `dp/dt = (sum Qin - dV/dt) / C`, `C = V/E(p) + V_hose/Kwall`, where V is "
           "this fixed volume plus cylinder chamber volumes. Signals for every node N "
           "(declared or not): `N.p` (Pa), `N.V` (m^3), `N.Vin` (m^3, net oil volume that "
           "flowed in), `N.E` (J, `int p (Qin - dV/dt) dt`, compression energy stored).",
    .roles = EXH_ROLE_NODE,
    EXH_TYPE_PARAMS(ND),
    .declare = node_declare,
};
