/* Pressure-controlled valves that hold a pressure or meter a load: the pressure-reducing
 * valve, the counterbalance (over-centre) valve and the regeneration valve. */
#include "family.h"

/* two flow ports of e must be different nodes */
static int distinct_ports(const exh_elem* e, const exh_param_def* par, int k1, int k2,
                          char* err, int n) {
  if (e->node[k1] < 0 || e->node[k2] < 0 || e->node[k1] != e->node[k2]) return 0;
  return exh_elem_error(e, par[k2].name, err, n, "port '%s' is the node of port '%s'",
                        par[k2].name, par[k1].name);
}

/* ======================================================================== */
/* reducing: direct-acting pressure-reducing (-relieving) valve               */
#define REDUCING_PARAMS(X)                                                                   \
  X(PR_P, PORT("P", "supply (inlet)"))                                                       \
  X(PR_A, PORT("A", "reduced-pressure outlet (secondary line)"))                             \
  X(PR_T, OPTPORT("T", "tank line: makes the valve 3-way (relieving path A -> T) and drains "\
                  "its spring chamber; without it a 2-way valve drained to tank at 0 Pa"))   \
  X(PR_PSET, NUM("pset", "Pa", "setting: controlled pressure p_A - p_T at which P -> A has " \
                 "closed", 1, 0, 0, 1e9))                                                    \
  X(PR_PRANGE, NUM("prange", "Pa", "controlled-pressure range over which P -> A closes (fully "\
                   "open at pset - prange; default an estimate)", 0, 0.5e6, 1e2, 1e8))       \
  X(PR_BAND, NUM("band", "Pa", "dead band above pset before A -> T opens (3-way; default an " \
                 "estimate)", 0, 0.2e6, 0, 1e8))                                             \
  X(PR_PRANGE_T, NUM("prange_T", "Pa", "pressure rise from pset + band to A -> T fully open " \
                     "(3-way; default an estimate)", 0, 0.5e6, 1e2, 1e8))                    \
  X(PR_AMAX, NUM("amax", "m^2", "P -> A area fully open", 1, 0, 1e-9, 1))                    \
  X(PR_AMAX_T, NUM("amax_T", "m^2", "A -> T area fully open (3-way); 0 (default): amax", 0,  \
                   0, 0, 1))                                                                 \
  X(PR_LEAK, NUM("leak", "m^2", "leakage area of each path when closed", 0, 0, 0, 1))        \
  X(PR_CD, NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1))                        \
  X(PR_SMOOTH, NUM("smooth", "-", "width of the smoothed corners, fraction of each range "   \
                   "(default as relief)", 0, 0.05, 0, 0.45))
EXH_PARAMS(PR, REDUCING_PARAMS);
#define REDUCING_SIGNALS(X)                                                                  \
  X(PR_S_Q, SIG("Q", "m^3/s", "flow P -> A", EXH_SIG_FLOW))                                  \
  X(PR_S_QT, SIG("QT", "m^3/s", "relieving flow A -> T (3-way)", EXH_SIG_FLOW))              \
  X(PR_S_PC, SIG("pc", "Pa", "controlled pressure p_A - p_T (2-way: p_A)", EXH_SIG_PRESSURE)) \
  X(PR_S_OPEN, SIG("open", "-", "P -> A opening 0..1", EXH_SIG_OTHER))                       \
  X(PR_S_E, SIG("E", "J", "energy dissipated in both paths", EXH_SIG_LOSS))
EXH_SIGNALS(PR, REDUCING_SIGNALS);
static int reducing_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (distinct_ports(e, PR_par, PR_P, PR_A, err, n) ||
      distinct_ports(e, PR_par, PR_P, PR_T, err, n) ||
      distinct_ports(e, PR_par, PR_A, PR_T, err, n))
    return -1;
  if (e->given[PR_AMAX_T] && e->node[PR_T] < 0)
    return exh_elem_error(e, "amax_T", err, n, "a 2-way valve (no T port) has no A -> T path");
  /* aux[0] 1/prange, aux[1] 1/prange_T, aux[2] the A -> T area fully open */
  e->aux[0] = 1.0 / e->par[PR_PRANGE];
  e->aux[1] = 1.0 / e->par[PR_PRANGE_T];
  e->aux[2] = e->par[PR_AMAX_T] > 0 ? e->par[PR_AMAX_T] : e->par[PR_AMAX];
  exh_claim(b, e, 0, 1);
  return 0;
}
static void reducing_eval(const exh_elem* e, exh_ctx* c) {
  int nP = e->node[PR_P], nA = e->node[PR_A], nT = e->node[PR_T];
  int yA = exh_py(c, nA), yT = nT >= 0 ? exh_py(c, nT) : -1;
  double cd = e->par[PR_CD], leak = e->par[PR_LEAK], w = e->par[PR_SMOOTH];
  double pc = c->pn[nA] - (nT >= 0 ? c->pn[nT] : 0.0), dadp;
  /* P -> A: open_area used the other way, fully open below pset - prange, shut at pset */
  double A = open_area(e->par[PR_PSET] - pc, 0.0, e->aux[0], e->par[PR_AMAX], leak, w, &dadp);
  int k[3] = {yA, yT, -1};
  double dA[3] = {-dadp, dadp, 0};
  double q = path(c, nP, nA, cd, A, k, dA);
  double loss = (c->pn[nP] - c->pn[nA]) * q, qt = 0.0;
  if (nT >= 0) { /* A -> T opens above pset + band */
    double At = open_area(pc, e->par[PR_PSET] + e->par[PR_BAND], e->aux[1], e->aux[2], leak, w,
                          &dadp);
    double dAt[3] = {dadp, -dadp, 0};
    qt = path(c, nA, nT, cd, At, k, dAt);
    loss += pc * qt;
  }
  acc(c, e, 0, loss);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[PR_S_Q] = q; s[PR_S_QT] = qt; s[PR_S_PC] = pc;
    s[PR_S_OPEN] = (A - leak) / e->par[PR_AMAX]; s[PR_S_E] = accv(c, e, 0);
  }
}
const exh_type exh_type_reducing = {
    .name = "reducing",
    .doc = "Direct-acting pressure-reducing valve, 2-way (P, A) or 3-way reducing/relieving "
    "(P, A, T). The spool senses the controlled pressure `pc = p_A - p_T` (2-way: `p_A`, its "
    "spring chamber drained to tank) against the setting. P -> A is open below the setting "
    "and closes over `pset - prange .. pset`: `A_PA = amax sramp((pset - pc)/prange) + "
    "leak` (the relief ramp used the other way; sramp clips to [0, 1] with C1 corners of "
    "width `smooth`), so the secondary settles where that area passes the load's flow. A "
    "3-way valve relieves a secondary pushed above its setting: `A_AT = amax_T sramp((pc - "
    "pset - band)/prange_T) + leak`. Both paths follow the orifice law; the loss is "
    "`(p_P - p_A) Q + (p_A - p_T) QT`. The operator's joystick valve of a pilot circuit is "
    "one of these (pilot supply 3.9-4.9 MPa on 20 t excavators: CAT 320D3, Kobelco SK200-6 "
    "specifications).",
    EXH_TYPE_PARAMS(PR), EXH_TYPE_SIGNALS(PR),
    .setup = reducing_setup,
    .eval = reducing_eval,
};

/* ======================================================================== */
/* counterbalance (over-centre) valve                                         */
#define COUNTERBALANCE_PARAMS(X)                                                             \
  X(CB_LOAD, PORT("load", "actuator side (the load-holding chamber)"))                       \
  X(CB_VALVE, PORT("valve", "directional-valve side"))                                       \
  X(CB_PILOT, SENSE("pilot", "pilot line that assists opening (the other work line); "       \
                    "without it the valve is a load-holding relief with a check"))           \
  X(CB_PSET, NUM("pset", "Pa", "setting: load-induced pressure p_load - p_valve at which "   \
                 "load -> valve cracks without pilot (set at least 1.3 times the highest "   \
                 "load-induced pressure: Sun Hydraulics counterbalance cartridges)", 1, 0, 0, \
                 1e9))                                                                       \
  X(CB_PRANGE, NUM("prange", "Pa", "rise of the opening pressure from cracking to fully "    \
                   "open (default an estimate)", 0, 2e6, 1e2, 1e8))                          \
  X(CB_RATIO, NUM("ratio", "-", "pilot ratio: pilot area / load area of the poppet (Sun "   \
                  "Hydraulics' counterbalance cartridges: 3:1 and 4.5:1 among others)", 0,   \
                  4.5, 0, 100))                                                              \
  X(CB_AMAX, NUM("amax", "m^2", "load -> valve area fully open", 1, 0, 1e-9, 1))             \
  X(CB_CK_PC, NUM("ck_pcrack", "Pa", "check cracking pressure p_valve - p_load (Sun "        \
                  "Hydraulics' recommended check: 1.7 bar)", 0, 0.17e6, 0, 1e7))                \
  X(CB_CK_PR, NUM("ck_prange", "Pa", "check pressure rise to fully open (default as check)", \
                  0, 0.2e6, 1e2, 1e7))                                                       \
  X(CB_CK_AMAX, NUM("ck_amax", "m^2", "check area fully open; 0 (default): amax", 0, 0, 0,   \
                    1))                                                                      \
  X(CB_LEAK, NUM("leak", "m^2", "leakage area when closed (drift)", 0, 0, 0, 1e-4))          \
  X(CB_CD, NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1))                        \
  X(CB_SMOOTH, NUM("smooth", "-", "width of the smoothed corners of the opening, fraction "  \
                   "of prange (default as relief)", 0, 0.05, 0, 0.45))
EXH_PARAMS(CB, COUNTERBALANCE_PARAMS);
#define COUNTERBALANCE_SIGNALS(X)                                                            \
  X(CB_S_Q, SIG("Q", "m^3/s", "flow valve -> load (negative: the load lowers)",              \
                EXH_SIG_FLOW))                                                               \
  X(CB_S_DP, SIG("dp", "Pa", "p_load - p_valve", EXH_SIG_PRESSURE))                          \
  X(CB_S_OPEN, SIG("open", "-", "opening of the piloted relief path load -> valve 0..1",     \
                   EXH_SIG_OTHER))                                                           \
  X(CB_S_E, SIG("E", "J", "energy dissipated", EXH_SIG_LOSS))
EXH_SIGNALS(CB, COUNTERBALANCE_SIGNALS);
static int counterbalance_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (distinct_ports(e, CB_par, CB_LOAD, CB_VALVE, err, n)) return -1;
  /* aux[0] 1/prange, aux[1] 1/ck_prange, aux[2] the check area fully open */
  e->aux[0] = 1.0 / e->par[CB_PRANGE];
  e->aux[1] = 1.0 / e->par[CB_CK_PR];
  e->aux[2] = e->par[CB_CK_AMAX] > 0 ? e->par[CB_CK_AMAX] : e->par[CB_AMAX];
  exh_claim(b, e, 0, 1);
  return 0;
}
static void counterbalance_eval(const exh_elem* e, exh_ctx* c) {
  int nL = e->node[CB_LOAD], nV = e->node[CB_VALVE], nX = e->node[CB_PILOT];
  int yL = exh_py(c, nL), yV = exh_py(c, nV), yX = nX >= 0 ? exh_py(c, nX) : -1;
  double ratio = e->par[CB_RATIO];
  double dp = c->pn[nL] - c->pn[nV];
  /* opening pressure of the poppet, spring chamber vented to the valve port */
  double po = dp + (nX >= 0 ? ratio * (c->pn[nX] - c->pn[nV]) : 0.0), dro, drf;
  double ro = exh_sramp((po - e->par[CB_PSET]) * e->aux[0], e->par[CB_SMOOTH], &dro);
  double rf = exh_sramp((-dp - e->par[CB_CK_PC]) * e->aux[1], 0.1, &drf);
  double am = e->par[CB_AMAX], ak = e->aux[2];
  double A = am * ro + ak * rf + e->par[CB_LEAK];
  double go = am * dro * e->aux[0], gf = ak * drf * e->aux[1]; /* dA/dpo, dA/d(-dp) */
  /* columns: valve, load, pilot (path runs valve -> load) */
  int k[3] = {yV, yL, yX};
  double dA[3] = {-go - (nX >= 0 ? ratio * go : 0.0) + gf, go - gf, ratio * go};
  double q = path(c, nV, nL, e->par[CB_CD], A, k, dA);
  acc(c, e, 0, -dp * q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[CB_S_Q] = q; s[CB_S_DP] = dp; s[CB_S_OPEN] = ro; s[CB_S_E] = accv(c, e, 0);
  }
}
const exh_type exh_type_counterbalance = {
    .name = "counterbalance",
    .doc = "Counterbalance (over-centre, motion-control) valve in an actuator's work line, "
    "between the load-holding chamber `load` and the directional valve's line `valve`: a "
    "check gives free flow valve -> load (`rf = sramp((p_valve - p_load - ck_pcrack)/"
    "ck_prange)`), and a differential-area relief poppet, its spring chamber vented to the "
    "valve port, meters the reverse flow. Pilot pressure on the pilot area assists the load "
    "pressure, so the poppet opens when `po = (p_load - p_valve) + ratio (p_pilot - p_valve) "
    ">= pset` and is fully open at `pset + prange`: `ro = sramp((po - pset)/prange)` with "
    "corners of width `smooth`. With the valve port at tank pressure this is `p_load + ratio "
    "p_pilot >= pset`: the pilot lowers the load's cracking pressure by `ratio p_pilot`, and "
    "backpressure at the valve port raises it by `(1 + ratio) p_valve` (as Sun Hydraulics "
    "states for its cartridges). Area `A = amax ro + ck_amax rf + leak`, flow as `orifice`, "
    "loss `(p_valve - p_load) Q`. Without pilot it holds the load up to `pset` and relieves "
    "above it (thermal and shock relief).",
    .roles = EXH_ROLE_WORKLINE,
    EXH_TYPE_PARAMS(CB), EXH_TYPE_SIGNALS(CB),
    .setup = counterbalance_setup,
    .eval = counterbalance_eval,
};

/* ======================================================================== */
/* regen: regeneration valve (rod -> cap) with a pressure-piloted cut-off    */
#define REGEN_PARAMS(X)                                                                      \
  X(RG_ROD, PORT("rod", "rod-side line (regeneration flow leaves it)"))                       \
  X(RG_CAP, PORT("cap", "cap-side line (regeneration flow joins the supply to it)"))         \
  X(RG_PILOT, SENSE("pilot", "pilot of the selector (e.g. the pump line); without it the "   \
                    "selector senses the cap line"))                                         \
  X(RG_PCUT, NUM("pcut", "Pa", "selector pilot pressure at which the regeneration path "     \
                 "starts to close (regeneration off under load)", 1, 0, 0, 1e9))             \
  X(RG_PRANGE, NUM("prange", "Pa", "further pilot pressure until it has closed (default an " \
                   "estimate)", 0, 1e6, 1e2, 1e8))                                           \
  X(RG_AMAX, NUM("amax", "m^2", "regeneration metering area with the selector open", 1, 0,   \
                 1e-9, 1))                                                                   \
  X(RG_CK_PC, NUM("ck_pcrack", "Pa", "check cracking pressure p_rod - p_cap (default as "    \
                  "section's load check)", 0, 0.1e6, 0, 1e7))                                \
  X(RG_CK_PR, NUM("ck_prange", "Pa", "check pressure rise to fully open (default as "        \
                  "check)", 0, 0.2e6, 1e2, 1e7))                                             \
  X(RG_CK_AMAX, NUM("ck_amax", "m^2", "check area fully open (default as section's load "    \
                    "check)", 0, 3e-4, 1e-9, 1))                                             \
  X(RG_LEAK, NUM("leak", "m^2", "leakage area when closed", 0, 0, 0, 1e-4))                  \
  X(RG_CD, NUM("Cd", "-", "discharge coefficient", 0, 0.62, 0.05, 1))                        \
  X(RG_SMOOTH, NUM("smooth", "-", "width of the smoothed corners of the selector, fraction " \
                   "of prange (default as relief)", 0, 0.05, 0, 0.45))
EXH_PARAMS(RG, REGEN_PARAMS);
#define REGEN_SIGNALS(X)                                                                     \
  X(RG_S_Q, SIG("Q", "m^3/s", "regeneration flow rod -> cap", EXH_SIG_FLOW))                 \
  X(RG_S_DP, SIG("dp", "Pa", "p_rod - p_cap", EXH_SIG_PRESSURE))                             \
  X(RG_S_OPEN, SIG("open", "-", "selector opening 0..1", EXH_SIG_OTHER))                     \
  X(RG_S_E, SIG("E", "J", "energy dissipated", EXH_SIG_LOSS))
EXH_SIGNALS(RG, REGEN_SIGNALS);
static int regen_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (distinct_ports(e, RG_par, RG_ROD, RG_CAP, err, n)) return -1;
  /* aux[0] 1/prange, aux[1] 1/ck_prange */
  e->aux[0] = 1.0 / e->par[RG_PRANGE];
  e->aux[1] = 1.0 / e->par[RG_CK_PR];
  exh_claim(b, e, 0, 1);
  return 0;
}
static void regen_eval(const exh_elem* e, exh_ctx* c) {
  int nR = e->node[RG_ROD], nC = e->node[RG_CAP];
  int nX = e->node[RG_PILOT] >= 0 ? e->node[RG_PILOT] : nC;
  double dp = c->pn[nR] - c->pn[nC], dm, dr, d1, d2;
  /* selector: open below pcut, shut from pcut + prange (open_area used the other way) */
  double am = open_area(e->par[RG_PCUT] + e->par[RG_PRANGE] - c->pn[nX], 0.0, e->aux[0],
                        e->par[RG_AMAX], 0.0, e->par[RG_SMOOTH], &dm);
  double r = exh_sramp((dp - e->par[RG_CK_PC]) * e->aux[1], 0.1, &dr);
  double ak = e->par[RG_CK_AMAX] * r, dak = e->par[RG_CK_AMAX] * dr * e->aux[1];
  double A = series_area(am, ak, &d1, &d2, c->J != NULL) + e->par[RG_LEAK];
  int k[3] = {exh_py(c, nR), exh_py(c, nC), exh_py(c, nX)};
  double dA[3] = {d2 * dak, -d2 * dak, -d1 * dm};
  double q = path(c, nR, nC, e->par[RG_CD], A, k, dA);
  acc(c, e, 0, dp * q);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[RG_S_Q] = q; s[RG_S_DP] = dp; s[RG_S_OPEN] = am / e->par[RG_AMAX];
    s[RG_S_E] = accv(c, e, 0);
  }
}
const exh_type exh_type_regen = {
    .name = "regen",
    .doc = "Regeneration valve between a cylinder's rod line and its cap line: the rod side's "
    "oil joins the supply to the cap side (faster extension, e.g. arm-in) through a metering "
    "area and a check in series, `1/A^2 = 1/A_m^2 + 1/A_check^2`, `A = that + leak`, flow "
    "rod -> cap as `orifice`. The check opens with `p_rod - p_cap`: `A_check = ck_amax "
    "sramp((p_rod - p_cap - ck_pcrack)/ck_prange)` (corners 0.1), so oil never flows cap -> "
    "rod. A selector piloted by `pilot` (the cap line when not given) cuts regeneration "
    "under load: `A_m = amax sramp((pcut + prange - p_pilot)/prange)` with corners of width "
    "`smooth`, open below `pcut`, shut from `pcut + prange`. Loss `(p_rod - p_cap) Q`.",
    .roles = EXH_ROLE_WORKLINE,
    EXH_TYPE_PARAMS(RG), EXH_TYPE_SIGNALS(RG),
    .setup = regen_setup,
    .eval = regen_eval,
};
