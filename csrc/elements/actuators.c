/* Actuators: the double-acting cylinder and the hydraulic motor with its parking brake.
 * Each has one formula for its output (force or joint torque), used by the evaluation's
 * signals and by the host (exh_actuator_ops.force), and says how a host binds it. */
#include <stdio.h>

#include "family.h"

/* ======================================================================== */
/* cylinder                                                                   */
#define CYLINDER_PARAMS(X)                                                                   \
  X(CY_A, PORT("A", "cap-side (head, piston) chamber: pressurising it extends"))             \
  X(CY_B, PORT("B", "rod-side (annulus) chamber"))                                           \
  X(CY_BORE, NUM("bore", "m", "piston diameter", 1, 0, 1e-3, 2))                             \
  X(CY_ROD, NUM("rod", "m", "rod diameter", 1, 0, 1e-3, 2))                                  \
  X(CY_STROKE, NUM("stroke", "m", "stroke", 1, 0, 1e-3, 20))                                 \
  X(CY_VDA, NUM("VdA", "m^3", "dead volume of the cap chamber at x = 0 (with its port)", 0,  \
                5e-5, 0, 1))                                                                 \
  X(CY_VDB, NUM("VdB", "m^3", "dead volume of the rod chamber at x = stroke", 0, 5e-5, 0,    \
                1))                                                                          \
  X(CY_LEAK, NUM("leak", "m^3/(s*Pa)", "internal leakage coefficient A <-> B", 0, 0, 0,      \
                 1e-6))                                                                      \
  X(CY_FPRE, NUM("Fpre", "N", "friction preload", 0, 20, 0, 1e7))                            \
  X(CY_FC, NUM("fc", "N/Pa", "Coulomb friction per unit of pA + pB", 0, 1e-4, 0, 1))         \
  X(CY_KBRK, NUM("Kbrk", "-", "breakaway / Coulomb friction ratio", 0, 1.2, 1, 10))          \
  X(CY_VBRK, NUM("vbrk", "m/s", "breakaway velocity", 0, 0.01, 1e-6, 10))                    \
  X(CY_VTH, NUM("vth", "m/s", "velocity threshold of the tanh sign", 0, 1e-3, 1e-7, 10))     \
  X(CY_VISC, NUM("b", "N*s/m", "viscous friction coefficient", 0, 5e3, 0, 1e8))              \
  X(CY_KSTOP, NUM("kstop", "N/m", "end-stop stiffness of a standalone circuit; 0 = none (in " \
                  "a MuJoCo model it must be 0: the stops are the tendon's limits)", 0, 0, 0, \
                  1e13))                                                                     \
  X(CY_CSTOP, NUM("cstop", "N*s/m", "end-stop damping while in contact and pushing", 0, 1e6, \
                  0, 1e10))                                                                  \
  X(CY_X0, NUM("x0", "m", "initial piston extension", 0, 0, -1, 20))                         \
  X(CY_LMIN, NUM("Lmin", "m", "pin-to-pin length when fully retracted (MuJoCo binding: x = " \
                 "tendon length - Lmin); 0 = standalone only", 0, 0, 0, 100))
EXH_PARAMS(CY, CYLINDER_PARAMS);
#define CYLINDER_SIGNALS(X)                                                                  \
  X(CY_S_PA, SIG("pA", "Pa", "cap chamber pressure", EXH_SIG_PRESSURE))                      \
  X(CY_S_PB, SIG("pB", "Pa", "rod chamber pressure", EXH_SIG_PRESSURE))                      \
  X(CY_S_X, SIG("x", "m", "piston extension, 0 = retracted", EXH_SIG_POSITION))              \
  X(CY_S_V, SIG("v", "m/s", "piston velocity", EXH_SIG_OTHER))                               \
  X(CY_S_F, SIG("F", "N", "force on the load, extending positive: Fh - Ff + Fstop",          \
                EXH_SIG_OUTPUT))                                                             \
  X(CY_S_FH, SIG("Fh", "N", "hydraulic force pA AA - pB AB", EXH_SIG_OTHER))                 \
  X(CY_S_FF, SIG("Ff", "N", "friction force", EXH_SIG_OTHER))                                \
  X(CY_S_FSTOP, SIG("Fstop", "N", "end-stop force", EXH_SIG_OTHER))                          \
  X(CY_S_W, SIG("W", "J", "hydraulic work delivered, int Fh v dt", EXH_SIG_WORK_OUT))        \
  X(CY_S_E, SIG("E", "J", "internal leakage loss", EXH_SIG_LOSS))                            \
  X(CY_S_EF, SIG("Ef", "J", "friction work, int Ff v dt", EXH_SIG_FRICTION))
EXH_SIGNALS(CY, CYLINDER_SIGNALS);
#define CYLINDER_INPUTS(X)                                                                   \
  X(CY_IN_X, SIG("x", "m", "piston extension at the start of the step (advanced by v*h)",    \
                 EXH_IN_POSITION))                                                           \
  X(CY_IN_V, SIG("v", "m/s", "piston velocity over the step", EXH_IN_VELOCITY))
EXH_INPUTS(CY, CYLINDER_INPUTS);
/* Without end stops (kstop = 0) a standalone piston must stay within its stroke: the
 * chamber volumes VdA + AA x and VdB + AB (stroke - x) mean nothing past the ends (and would
 * fall below the node's volume floor). The tolerance is the host's limit compliance: a
 * MuJoCo tendon limit is a soft constraint that the pins penetrate slightly. */
#define CY_XTOL_REL 0.01
static const char* cylinder_range(const exh_elem* e, int k, double* lo, double* hi) {
  if (k != CY_IN_X || e->par[CY_KSTOP] > 0) return NULL;
  double L = e->par[CY_STROKE], tol = CY_XTOL_REL * L;
  *lo = -tol;
  *hi = L + tol;
  return "the piston's stroke [0, stroke] within 1 % of the stroke (no end stops: kstop = 0)";
}
/* aux: [0] AA cap area, [1] AB annulus area (m^2) */
static int cylinder_setup(exh_build* b, exh_elem* e, char* err, int n) {
  if (!(e->par[CY_ROD] < e->par[CY_BORE]))
    return exh_elem_error(e, "rod", err, n, "rod diameter %g m must be below the bore %g m",
                          e->par[CY_ROD], e->par[CY_BORE]);
  if (e->node[CY_A] == e->node[CY_B])
    return exh_elem_error(e, "B", err, n, "ports A and B are the same node");
  double lo, hi;
  if (cylinder_range(e, CY_IN_X, &lo, &hi) && !(e->par[CY_X0] >= lo && e->par[CY_X0] <= hi))
    return exh_elem_error(e, "x0", err, n, "initial extension %g m is outside the stroke "
                          "0..%g m (no end stops: kstop = 0)", e->par[CY_X0],
                          e->par[CY_STROKE]);
  double AA = 0.25 * EXH_PI * e->par[CY_BORE] * e->par[CY_BORE];
  double AB = AA - 0.25 * EXH_PI * e->par[CY_ROD] * e->par[CY_ROD];
  e->aux[0] = AA;
  e->aux[1] = AB;
  b->m->node[e->node[CY_A]].vfix += e->par[CY_VDA];
  b->m->node[e->node[CY_B]].vfix += e->par[CY_VDB];
  exh_claim(b, e, 0, 3);
  return 0;
}
static void cylinder_init(const exh_model* m, const exh_elem* e, double* u, double* y,
                          double* ds) {
  u[e->u0 + CY_IN_X] = e->par[CY_X0];
  u[e->u0 + CY_IN_V] = 0.0;
}
/* friction (Simscape Cylinder Friction form); mm: [v, breakaway factor, tanh(v/vth)], the
 * velocity terms, recomputed only when v changes (the velocity is an input, constant over a
 * step, and evaluations come many a step) */
static double cyl_friction(const exh_elem* e, double pA, double pB, double v, double* mm) {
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
/* the one force formula: F = Fh - Ff + Fstop, Fh = pA AA - pB AB; the parts in fh, ff and,
 * when fs is given, fs (without it the stop force is left out: the circuit's own evaluation
 * needs it only for the signals) */
static double cyl_force(const exh_elem* e, double pA, double pB, double x, double v,
                        double* mm, double* fh, double* ff, double* fs) {
  *fh = pA * e->aux[0] - pB * e->aux[1];
  *ff = cyl_friction(e, pA, pB, v, mm);
  double stop = fs ? cyl_stop(e, x, v) : 0.0;
  if (fs) *fs = stop;
  return *fh - *ff + stop;
}
static void cylinder_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[CY_A], b = e->node[CY_B];
  double AA = e->aux[0], AB = e->aux[1];
  double v = c->u[e->u0 + CY_IN_V];
  double x = c->u[e->u0 + CY_IN_X] + v * c->s;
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
  double fh, ff, fs = 0.0;
  double F = cyl_force(e, pA, pB, x, v, c->memo + 3 * (e - c->m->elem), &fh, &ff,
                       c->sig ? &fs : NULL);
  acc(c, e, 0, fh * v);
  acc(c, e, 1, (pA - pB) * ql);
  acc(c, e, 2, ff * v);
  if (c->sig) {
    double* s = c->sig + e->s0;
    s[CY_S_PA] = pA; s[CY_S_PB] = pB; s[CY_S_X] = x; s[CY_S_V] = v; s[CY_S_F] = F;
    s[CY_S_FH] = fh; s[CY_S_FF] = ff; s[CY_S_FSTOP] = fs; s[CY_S_W] = accv(c, e, 0);
    s[CY_S_E] = accv(c, e, 1); s[CY_S_EF] = accv(c, e, 2);
  }
}
static void cylinder_advance(const exh_model* m, const exh_elem* e, double* u, double* ds,
                             double h) {
  u[e->u0 + CY_IN_X] += u[e->u0 + CY_IN_V] * h;
}
static double cylinder_force(const exh_elem* e, const double* pn, const double* u,
                             const double* ds) {
  double mm[3] = {NAN, 0, 0}, fh, ff, fs;
  return cyl_force(e, pn[e->node[CY_A]], pn[e->node[CY_B]], u[e->u0 + CY_IN_X],
                   u[e->u0 + CY_IN_V], mm, &fh, &ff, &fs);
}
static int cylinder_info(const exh_model* m, const exh_elem* e, exh_actuator_info* out,
                         char* err, int errlen) {
  double lmin = e->par[CY_LMIN], L = e->par[CY_STROKE], AA = e->aux[0], AB = e->aux[1];
  if (!(lmin > 0)) {
    snprintf(err, (size_t)errlen, "cylinder %s: give Lmin, its pin-to-pin length when "
             "retracted (m), in the netlist", e->name);
    return -1;
  }
  /* one end-stop mechanism: the tendon's limits (implicit in MuJoCo's solver) */
  if (e->par[CY_KSTOP] > 0) {
    snprintf(err, (size_t)errlen, "cylinder %s: kstop must be 0 in a MuJoCo model (its end "
             "stops are the tendon's limits; a stiff stop spring as an explicit force is "
             "unstable)", e->name);
    return -1;
  }
  out->transmission = EXH_TRN_TENDON;
  out->in_pos = e->u0 + CY_IN_X;
  out->in_vel = e->u0 + CY_IN_V;
  out->offset = lmin;
  out->lo = lmin;
  out->hi = lmin + L;
  out->port[0] = e->node[CY_A];
  out->port[1] = e->node[CY_B];
  out->dFdp[0] = AA;
  out->dFdp[1] = -AB;
  /* oil springs at mid-stroke, hoses included, beta of the gas-free oil:
   * k = beta (AA^2/VA + AB^2/VB) */
  double VA = m->node[e->node[CY_A]].vfix + AA * 0.5 * L;
  double VB = m->node[e->node[CY_B]].vfix + AB * 0.5 * L;
  out->k_oil = m->fluid.beta * (AA * AA / VA + AB * AB / VB);
  return 0;
}
static const exh_actuator_ops cylinder_ops = {.force = cylinder_force, .info = cylinder_info};
const exh_type exh_type_cylinder = {
    .name = "cylinder",
    .doc = "Double-acting cylinder (eqs. 6-8 of \"Modeling a fluid power drive of the excavator "
    "equipment\", corrected). Chambers `VA = VdA + AA x`, "
    "`VB = VdB + AB (stroke - x)` join the volumes of nodes A and B, with displacement flows "
    "AA v and -AB v. Force on the load `F = pA AA - pB AB - Ff + Fstop`, friction in the "
    "Simscape form `Ff = (Fpre + fc max(pA + pB, 0)) (1 + (Kbrk - 1) exp(-|v|/vbrk)) "
    "tanh(v/vth) + b v`, end stops that push only: `Fstop = max(0, -kstop x - cstop v)` at x "
    "< 0 and `min(0, -kstop (x - stroke) - cstop v)` at x > stroke, for standalone circuits "
    "(kstop > 0); in a MuJoCo model the end stops are the cylinder tendon's limits, which "
    "MuJoCo's constraint solver treats implicitly (a stiff stop spring passed to MuJoCo as an "
    "explicit force would be unstable), so there kstop must be 0. Without end stops (kstop = 0) the piston must stay within its "
    "stroke, to 1 % of the stroke (the host's limit compliance): a position input outside "
    "`[-0.01 stroke, 1.01 stroke]` is refused, a step that moves it outside is reported "
    "(`exh_step` returns 2; `Circuit.step` raises), and in MuJoCo a pin length past it (a too "
    "soft tendon limit) is taken at the nearest end of that range with a warning; nothing "
    "clamps the chamber volumes silently. Internal leakage `leak (pA - pB)`. Inputs `x` (at the start of the step) and `v`; within the step the piston moves "
    "at v.",
    .roles = EXH_ROLE_ACTUATOR,
    EXH_TYPE_PARAMS(CY), EXH_TYPE_SIGNALS(CY), EXH_TYPE_INPUTS(CY),
    .setup = cylinder_setup,
    .init = cylinder_init,
    .eval = cylinder_eval,
    .advance = cylinder_advance,
    .input_range = cylinder_range,
    .actuator = &cylinder_ops,
};

/* ======================================================================== */
/* hydraulic motor with the swing parking brake                               */
#define MOTOR_PARAMS(X)                                                                      \
  X(MO_A, PORT("A", "port A: pressure here turns the motor positively"))                     \
  X(MO_B, PORT("B", "port B"))                                                               \
  X(MO_C, OPTPORT("C", "case drain (leakage to tank); none: no case leakage"))               \
  X(MO_D, NUM("D", "m^3/rev", "displacement per revolution", 1, 0, 1e-8, 1e-1))              \
  X(MO_ETAHM, NUM("etahm", "-", "hydro-mechanical efficiency", 0, 0.95, 0.3, 1))             \
  X(MO_ETAV, NUM("etav", "-", "volumetric efficiency at prated and speed (internal leakage " \
                 "A <-> B)", 0, 0.97, 0.3, 1))                                               \
  X(MO_PRATED, NUM("prated", "Pa", "pressure of the rated volumetric efficiency", 0, 25e6,   \
                   1e5, 1e9))                                                                \
  X(MO_SPEED, NUM("speed", "rad/s", "motor speed of the rated volumetric efficiency", 0,     \
                  200, 1e-3, 1e4))                                                           \
  X(MO_KCASE, NUM("kcase", "m^3/(s*Pa)", "case leakage coefficient of each port to C", 0, 0, \
                  0, 1e-6))                                                                  \
  X(MO_GEAR, NUM("gear", "-", "motor speed / joint speed (reduction to the driven joint)",   \
                 0, 1, 1e-3, 1e4))                                                           \
  X(MO_WTH, NUM("wth", "rad/s", "motor speed below which the loss torque fades (tanh)", 0,   \
                0.5, 1e-6, 1e3))                                                             \
  X(MO_VPORT, NUM("Vport", "m^3", "internal volume of each port", 0, 1e-4, 0, 1))            \
  X(MO_SPOOL, REF("spool", "section", "valve section whose command releases the parking "    \
                  "brake", EXH_ROLE_SPOOL))                                                  \
  X(MO_BRAKE, NUM("brake", "N*m", "parking brake holding torque at the joint (0 = no "       \
                  "brake)", 0, 0, 0, 1e9))                                                   \
  X(MO_BDELAY, NUM("brake_delay", "s", "time in neutral (|cmd| < 0.02) after which the "     \
                   "brake engages", 0, 5, 0, 1e3))                                           \
  X(MO_BK, NUM("brake_k", "N*m/rad", "stiffness of the engaged brake at the joint "          \
               "(explicit in MuJoCo: keep h sqrt(k/I) < 0.5)", 0, 1e9, 1, 1e13))             \
  X(MO_BC, NUM("brake_c", "N*m*s/rad", "damping of the engaged brake at the joint (keep h "  \
               "c/I < 1)", 0, 1e7, 0, 1e12))
EXH_PARAMS(MO, MOTOR_PARAMS);
#define MOTOR_SIGNALS(X)                                                                     \
  X(MO_S_PA, SIG("pA", "Pa", "port A pressure", EXH_SIG_PRESSURE))                           \
  X(MO_S_PB, SIG("pB", "Pa", "port B pressure", EXH_SIG_PRESSURE))                           \
  X(MO_S_W, SIG("w", "rad/s", "joint speed", EXH_SIG_OTHER))                                 \
  X(MO_S_T, SIG("T", "N*m", "torque on the joint (hydraulic and brake)", EXH_SIG_OUTPUT))    \
  X(MO_S_Q, SIG("Q", "m^3/s", "displacement flow A -> B, D w gear/(2 pi)", EXH_SIG_FLOW))    \
  X(MO_S_BRAKE, SIG("brake", "-", "1 while the parking brake is engaged", EXH_SIG_OTHER))    \
  X(MO_S_TB, SIG("Tb", "N*m", "brake torque on the joint", EXH_SIG_OTHER))                   \
  X(MO_S_WORK, SIG("W", "J", "hydraulic work converted, int (pA - pB) Q dt",                 \
                   EXH_SIG_WORK_OUT))                                                        \
  X(MO_S_E, SIG("E", "J", "leakage loss", EXH_SIG_LOSS))                                     \
  X(MO_S_EM, SIG("Em", "J", "mechanical loss, int Tloss w_motor dt", EXH_SIG_FRICTION))
EXH_SIGNALS(MO, MOTOR_SIGNALS);
#define MOTOR_INPUTS(X)                                                                      \
  X(MO_IN_W, SIG("w", "rad/s", "joint speed over the step", EXH_IN_JOINTSPEED))              \
  X(MO_IN_ANGLE, SIG("angle", "rad", "joint angle at the start of the step (advanced by "    \
                     "w*h)", EXH_IN_POSITION))
EXH_INPUTS(MO, MOTOR_INPUTS);
enum { MD_TIMER, MD_ENGAGED, MD_LOCK, MD_COUNT }; /* discrete states: s in neutral; 0/1/2; rad */
/* aux: [0] internal leakage coefficient A <-> B, m^3/(s*Pa) */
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
  e->nd = MD_COUNT;
  return 0;
}
static void motor_init(const exh_model* m, const exh_elem* e, double* u, double* y, double* ds) {
  u[e->u0 + MO_IN_W] = 0.0;
  u[e->u0 + MO_IN_ANGLE] = 0.0;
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
  double w = u[e->u0 + MO_IN_W], th = u[e->u0 + MO_IN_ANGLE];
  double t = -e->par[MO_BC] * w;
  if (eng == 1.0) t -= e->par[MO_BK] * (th - ds[e->d0 + MD_LOCK]);
  double tm = e->par[MO_BRAKE];
  return t > tm ? tm : (t < -tm ? -tm : t);
}
/* the hydraulic torque at the motor: ideal ti = D dp/(2 pi) and the loss tl opposing the
 * motion, (1 - etahm) |ti| tanh(wm/wth): motoring gives etahm ti, driven (braking)
 * (2 - etahm) ti */
static void motor_hydraulic(const exh_elem* e, double dp, double wm, double* ti, double* tl) {
  *ti = e->par[MO_D] * dp / (2 * EXH_PI);
  *tl = (1.0 - e->par[MO_ETAHM]) * fabs(*ti) * tanh(wm / e->par[MO_WTH]);
}
/* the one torque formula at the joint: gear (ti - tl) + Tb */
static double motor_torque(const exh_elem* e, double ti, double tl, double tb) {
  return (ti - tl) * e->par[MO_GEAR] + tb;
}
static void motor_advance(const exh_model* m, const exh_elem* e, double* u, double* ds,
                          double h) {
  double* d = ds + e->d0;
  double* angle = &u[e->u0 + MO_IN_ANGLE];
  if (d[MD_ENGAGED] == 2.0) { /* take the lock angle at the start of this step */
    d[MD_ENGAGED] = 1.0;
    d[MD_LOCK] = *angle;
  }
  *angle += u[e->u0 + MO_IN_W] * h;
  if (e->par[MO_BRAKE] <= 0) return;
  /* the releasing spool's command: its first input (a spool-driven type's `cmd`) */
  const exh_elem* sp = &m->elem[e->node[MO_SPOOL]];
  double cmd = sp->u0 >= 0 ? u[sp->u0] : 0.0;
  if (fabs(cmd) >= 0.02) { /* released on command */
    d[MD_TIMER] = 0.0;
    d[MD_ENGAGED] = 0.0;
    return;
  }
  d[MD_TIMER] += h;
  if (d[MD_ENGAGED] == 0.0 && d[MD_TIMER] >= e->par[MO_BDELAY]) {
    d[MD_ENGAGED] = 1.0;
    d[MD_LOCK] = *angle;
  }
}
static void motor_eval(const exh_elem* e, exh_ctx* c) {
  int a = e->node[MO_A], b = e->node[MO_B], cc = e->node[MO_C];
  double wj = c->u[e->u0 + MO_IN_W], wm = wj * e->par[MO_GEAR], D = e->par[MO_D];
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
  double ti, tl;
  motor_hydraulic(e, dp, wm, &ti, &tl);
  acc(c, e, 0, dp * qd);
  acc(c, e, 1, loss);
  acc(c, e, 2, tl * wm);
  if (c->sig) {
    double* s = c->sig + e->s0;
    double tb = c->ds ? motor_brake(e, c->u, c->ds) : 0.0;
    s[MO_S_PA] = pA; s[MO_S_PB] = pB; s[MO_S_W] = wj; s[MO_S_T] = motor_torque(e, ti, tl, tb);
    s[MO_S_Q] = qd;
    s[MO_S_BRAKE] = c->ds && c->ds[e->d0 + MD_ENGAGED] != 0.0 ? 1.0 : 0.0; s[MO_S_TB] = tb;
    s[MO_S_WORK] = accv(c, e, 0); s[MO_S_E] = accv(c, e, 1); s[MO_S_EM] = accv(c, e, 2);
  }
}
static double motor_force(const exh_elem* e, const double* pn, const double* u,
                          const double* ds) {
  double ti, tl;
  motor_hydraulic(e, pn[e->node[MO_A]] - pn[e->node[MO_B]], u[e->u0 + MO_IN_W] * e->par[MO_GEAR],
                  &ti, &tl);
  return motor_torque(e, ti, tl, motor_brake(e, u, ds));
}
static int motor_info(const exh_model* m, const exh_elem* e, exh_actuator_info* out, char* err,
                      int errlen) {
  double g = e->par[MO_GEAR] * e->par[MO_D] / (2 * EXH_PI);
  out->transmission = EXH_TRN_JOINT;
  out->in_pos = e->u0 + MO_IN_ANGLE;
  out->in_vel = e->u0 + MO_IN_W;
  out->port[0] = e->node[MO_A];
  out->port[1] = e->node[MO_B];
  out->dFdp[0] = g;
  out->dFdp[1] = -g;
  /* the engaged brake is a spring-damper passed to the host as an explicit torque */
  if (e->par[MO_BRAKE] > 0) {
    out->k_held = e->par[MO_BK];
    out->c_held = e->par[MO_BC];
  }
  return 0;
}
static const exh_actuator_ops motor_ops = {.force = motor_force, .info = motor_info};
const exh_type exh_type_motor = {
    .name = "motor",
    .doc = "Hydraulic motor (swing drive). Displacement flow `D wm/(2 pi)` from A to B at "
    "motor speed `wm = gear w` (w the joint speed input), internal leakage `kleak (pA - pB)` "
    "with `kleak = (1/etav - 1) D speed/(2 pi)/prated`, case leakage `kcase (p - pC)` from "
    "each port. Joint torque `gear (D dp/(2 pi) - (1 - etahm) D |dp|/(2 pi) tanh(wm/wth)) + "
    "Tb`: the loss torque opposes the motion, so the efficiency reduces torque when motoring "
    "and adds braking torque when the load drives the motor. Crossover reliefs are two "
    "`relief` elements A->B and B->A. Parking brake (`brake` > 0): engages by itself once "
    "the command of section `spool` has been in neutral (|cmd| < 0.02) for `brake_delay`, and "
    "releases as soon as it is commanded; engaged, it holds the joint at the angle where it "
    "engaged with `Tb = -clip(brake_k (angle - lock) + brake_c w, -brake, brake)` (it slips "
    "above the holding torque). The machine starts parked (brake engaged at the first step's "
    "angle). Inputs `w` and `angle` (the plugin sets both from the joint).",
    .roles = EXH_ROLE_ACTUATOR,
    EXH_TYPE_PARAMS(MO), EXH_TYPE_SIGNALS(MO), EXH_TYPE_INPUTS(MO),
    .setup = motor_setup,
    .init = motor_init,
    .eval = motor_eval,
    .advance = motor_advance,
    .actuator = &motor_ops,
};
