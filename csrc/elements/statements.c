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
  X(FL_RHO, NUM("rho", "kg/m^3", "density (at 15 degC when T is given)", 0, 870, 500, 2000))  \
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
  X(FL_PATM, NUM("patm", "Pa", "atmospheric pressure, absolute", 0, 101325, 5e4, 2e5))     \
  X(FL_T, NUM("T", "K", "oil temperature in kelvin (not degC), 233.15 .. 423.15 (-40 .. 150 "  \
              "degC); then nu and rho follow from it, grade, nu100 and alphaT, and `rho` is "  \
              "the density at 15 degC. 0 (default): no temperature model, nu and rho as "      \
              "given", 0, 0, 0, 423.15))                                                     \
  X(FL_GRADE, NUM("grade", "-", "ISO 3448 viscosity grade (with T): the kinematic viscosity " \
                  "at 40 degC in cSt, one of 2 3 5 7 10 15 22 32 46 68 100 150 220 320 460 "  \
                  "680 1000 1500 2200 3200", 0, 46, 2, 3200))                                \
  X(FL_NU100, NUM("nu100", "m^2/s", "kinematic viscosity at 100 degC (required with T; "     \
                  "from the oil's data sheet; an estimate for a VG 46 mineral oil of "      \
                  "viscosity index ~100: 6.8e-6)", 0, 0, 0, 1e-3))                           \
  X(FL_ALPHAT, NUM("alphaT", "K^-1", "volumetric thermal expansion coefficient (with T); the " \
                   "default is typical of mineral hydraulic oils (6-7e-4 /K), an estimate", 0, \
                   6.5e-4, 0, 2e-3))
EXH_PARAMS(FL, FLUID_PARAMS);
/* ASTM D341 (Walther): log10(log10(nu + 0.7)) = A - B log10(T), nu in cSt, T in K, through
 * (313.15 K, nu40) and (373.15 K, nu100); nu40, nu100 and the result in m^2/s */
static double walther_nu(double nu40, double nu100, double T) {
  const double t1 = log10(313.15), t2 = log10(373.15);
  double w1 = log10(log10(nu40 * 1e6 + 0.7)), w2 = log10(log10(nu100 * 1e6 + 0.7));
  double B = (w1 - w2) / (t2 - t1), A = w1 + B * t1;
  return (pow(10.0, pow(10.0, A - B * log10(T))) - 0.7) * 1e-6;
}
static int fluid_declare(exh_build* b, exh_elem* e, char* err, int n) {
  static const int with_t[] = {FL_GRADE, FL_NU100, FL_ALPHAT};
  static const double grades[] = {2, 3, 5, 7, 10, 15, 22, 32, 46, 68, 100, 150, 220, 320, 460,
                                  680, 1000, 1500, 2200, 3200};
  exh_fluid* fl = &b->m->fluid;
  fl->rho = e->par[FL_RHO]; fl->beta = e->par[FL_BETA]; fl->alpha = e->par[FL_ALPHA];
  fl->npoly = e->par[FL_N]; fl->nu = e->par[FL_NU]; fl->pvap = e->par[FL_PVAP];
  fl->recrit = e->par[FL_RE]; fl->patm = e->par[FL_PATM];
  double T = e->par[FL_T], grade = e->par[FL_GRADE], nu100 = e->par[FL_NU100];
  if (T == 0.0) {
    for (int i = 0; i < COUNT(with_t); i++)
      if (e->given[with_t[i]])
        return exh_stmt_error(e, err, n, "parameter '%s': needs the temperature T",
                              FL_par[with_t[i]].name);
    return 0;
  }
  if (T < 233.15)
    return exh_stmt_error(e, err, n, "parameter 'T': %g K is below 233.15 K (-40 degC), the "
                          "lowest temperature of the viscosity law (0: no temperature model)",
                          T);
  if (e->given[FL_NU])
    return exh_stmt_error(e, err, n, "parameter 'nu': give either nu or T (with grade and "
                          "nu100), not both");
  if (!(nu100 > 0.0))
    return exh_stmt_error(e, err, n, "parameter 'nu100': required with T");
  int iso = 0;
  for (int i = 0; i < COUNT(grades); i++) iso |= grade == grades[i];
  if (!iso)
    return exh_stmt_error(e, err, n, "parameter 'grade': %g is no ISO 3448 viscosity grade",
                          grade);
  if (!(nu100 < grade * 1e-6))
    return exh_stmt_error(e, err, n, "parameter 'nu100': %g m^2/s is not below the viscosity "
                          "at 40 degC of grade %g (%g m^2/s)", nu100, grade, grade * 1e-6);
  fl->nu = walther_nu(grade * 1e-6, nu100, T);
  fl->rho = e->par[FL_RHO] * (1.0 - e->par[FL_ALPHAT] * (T - 288.15));
  /* the two-constant Walther form holds down to 2 cSt (ASTM D341) */
  const double nulo = 2e-6, nuhi = FL_par[FL_NU].hi;
  if (!(fl->nu >= nulo && fl->nu <= nuhi))
    return exh_stmt_error(e, err, n, "parameter 'T': the viscosity at %g K, %g m^2/s, is "
                          "outside the valid range of the viscosity law [%g, %g]", T, fl->nu,
                          nulo, nuhi);
  const exh_param_def* prho = &FL_par[FL_RHO];
  if (!(fl->rho >= prho->lo && fl->rho <= prho->hi))
    return exh_stmt_error(e, err, n, "parameter 'T': the density at %g K, %g kg/m^3, is "
                          "outside rho's valid range [%g, %g]", T, fl->rho, prho->lo, prho->hi);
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
    "below pvap are counted in `solver.cav`.\n\n"
    "Oil temperature: with `T` (kelvin) the kinematic viscosity follows the Walther equation "
    "of ASTM D341, `log10(log10(nu + 0.7)) = A - B log10(T)` (nu in cSt, T in K), A and B "
    "fitted through the grade's viscosity at 40 degC (313.15 K, `grade` cSt) and `nu100` at "
    "100 degC (373.15 K); D341 gives this two-constant form for nu >= 2 cSt, and a T whose "
    "viscosity falls outside 2 cSt .. 1e-2 m^2/s is an error. The density is "
    "`rho (1 - alphaT (T - 288.15))`, `rho` taken at 15 degC. Giving `nu` as well as `T` is "
    "an error, and so are grade, nu100 or alphaT without `T`. The bulk modulus `beta` does not "
    "follow T: that of gas-free mineral oil falls with temperature (of the order of 0.5 %/K), "
    "but how depends on the oil and on pressure, so give `beta` at the temperature from the "
    "oil's data. Without `T` nu, rho and beta are used as given.",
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
