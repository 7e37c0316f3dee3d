/* Lines: the hose or pipe with wave dynamics (a segmented lumped model). */
#include "family.h"

/* ======================================================================== */
/* line                                                                       */
#define LINE_NMAX 100 /* segments at most */
#define LINE_PARAMS(X)                                                                       \
  X(LN_A, PORT("a", "one end (positive flow a -> b)"))                                       \
  X(LN_B, PORT("b", "the other end"))                                                        \
  X(LN_L, NUM("L", "m", "length", 1, 0, 1e-2, 1e3))                                          \
  X(LN_D, NUM("d", "m", "inner diameter", 1, 0, 1e-3, 0.5))                                  \
  X(LN_N, NUM("N", "-", "number of segments, a whole number (2N - 1 states; the default 10 " \
              "puts the quarter-wave frequency within 0.1 %)", 0, 10, 1, LINE_NMAX))         \
  X(LN_KWALL, NUM("Kwall", "Pa", "stiffness of the wall, dV/V = dp/Kwall (as `node Kwall`); " \
                  "0 = rigid", 0, 0, 0, 1e12))
EXH_PARAMS(LN, LINE_PARAMS);
#define LINE_SIGNALS(X)                                                                      \
  X(LN_S_QA, SIG("Qa", "m^3/s", "flow entering at a (first segment)", EXH_SIG_FLOW))         \
  X(LN_S_QB, SIG("Qb", "m^3/s", "flow leaving at b (last segment)", EXH_SIG_FLOW))           \
  X(LN_S_DP, SIG("dp", "Pa", "p_a - p_b", EXH_SIG_PRESSURE))                                 \
  X(LN_S_PM, SIG("pmid", "Pa", "pressure at the inner point nearest the middle (the mean "   \
                 "of the ends for N = 1)", EXH_SIG_PRESSURE))                                \
  X(LN_S_EK, SIG("Ek", "J", "kinetic energy of the oil, sum Lseg q^2/2", EXH_SIG_OTHER))     \
  X(LN_S_ES, SIG("Es", "J", "energy stored: kinetic and compression of the inner volumes",  \
                 EXH_SIG_STORED))                                                            \
  X(LN_S_E, SIG("E", "J", "energy dissipated by friction", EXH_SIG_LOSS))
EXH_SIGNALS(LN, LINE_SIGNALS);
/* aux: [0] N, [1] segment inertance rho l/A (kg/m^4), [2] segment resistance
 * 128 mu l/(pi d^4) (Pa s/m^3), [3] segment volume A l (m^3), [4] its wall compliance
 * A l/Kwall (m^3/Pa). States: q_1..q_N (segment flows), then p_1..p_{N-1} (inner points). */
static int line_setup(exh_build* b, exh_elem* e, char* err, int n) {
  double N = e->par[LN_N];
  if (N != floor(N))
    return exh_elem_error(e, "N", err, n, "%g is not a whole number of segments", N);
  if (e->node[LN_A] == e->node[LN_B])
    return exh_elem_error(e, "b", err, n, "ends a and b are the same node");
  const exh_fluid* fl = &b->m->fluid;
  double L = e->par[LN_L], d = e->par[LN_D], l = L / N, A = EXH_PI / 4 * d * d;
  e->aux[0] = N;
  e->aux[1] = fl->rho * l / A;
  e->aux[2] = 128.0 * fl->rho * fl->nu * l / (EXH_PI * d * d * d * d);
  e->aux[3] = A * l;
  e->aux[4] = e->par[LN_KWALL] > 0 ? A * l / e->par[LN_KWALL] : 0.0;
  /* the end halves of the first and last segments' volumes join the end nodes */
  for (int k = 0; k < 2; k++) {
    exh_node* nd = &b->m->node[e->node[k == 0 ? LN_A : LN_B]];
    nd->vfix += 0.5 * e->aux[3];
    nd->cwall += 0.5 * e->aux[4];
  }
  exh_claim(b, e, 2 * (int)N - 1, 2);
  return 0;
}
static void line_init(const exh_model* m, const exh_elem* e, double* u, double* y, double* ds) {
  int N = (int)e->aux[0];
  const exh_node* na = &m->node[e->node[LN_A]];
  const exh_node* nb = &m->node[e->node[LN_B]];
  double pa = na->tank >= 0 ? na->ptank : na->p0, pb = nb->tank >= 0 ? nb->ptank : nb->p0;
  for (int k = 0; k < N; k++) y[e->y0 + k] = 0.0;
  for (int i = 1; i < N; i++) y[e->y0 + N + i - 1] = pa + (pb - pa) * i / N;
}
/* flows: 1e-9 m^3/s (a millilitre a quarter hour); inner pressures 1 Pa, as nodes */
static double line_ytol(const exh_elem* e, int k) { return k < (int)e->aux[0] ? 1e-9 : 1.0; }
static void line_eval(const exh_elem* e, exh_ctx* c) {
  const exh_fluid* fl = &c->m->fluid;
  const int N = (int)e->aux[0], y0 = e->y0;
  const double Ls = e->aux[1], Rs = e->aux[2], Vs = e->aux[3], Cw = e->aux[4];
  const int na = e->node[LN_A], nb = e->node[LN_B];
  const double* q = c->y + y0;
  const double* pin = c->y + y0 + N; /* p_1..p_{N-1} */
  double loss = 0.0;
  /* segment k from point k-1 to point k (point 0 = a, point N = b):
   * Ls dq/dt = p_{k-1} - p_k - Rs q */
  for (int k = 0; k < N; k++) {
    int iq = y0 + k;
    double pu = k == 0 ? c->pn[na] : pin[k - 1];
    double pd = k == N - 1 ? c->pn[nb] : pin[k];
    int cu = k == 0 ? exh_py(c, na) : y0 + N + k - 1;
    int cd = k == N - 1 ? exh_py(c, nb) : y0 + N + k;
    c->f[iq] = (pu - pd - Rs * q[k]) / Ls;
    exh_jac(c, iq, iq, -Rs / Ls);
    exh_jac(c, iq, cu, 1.0 / Ls);
    exh_jac(c, iq, cd, -1.0 / Ls);
    loss += Rs * q[k] * q[k];
  }
  /* inner points: C dp/dt = q_i - q_{i+1}, C = Vs/E(p) + Cw */
  for (int i = 1; i < N; i++) {
    int ip = y0 + N + i - 1;
    double p = pin[i - 1], dE;
    double E = exh_fluid_beta(fl, p, &dE);
    double C = Vs / E + Cw, dC = -Vs * dE / (E * E);
    double net = q[i - 1] - q[i];
    c->f[ip] = net / C;
    exh_jac(c, ip, y0 + i - 1, 1.0 / C);
    exh_jac(c, ip, y0 + i, -1.0 / C);
    exh_jac(c, ip, ip, -net * dC / (C * C));
  }
  /* the ends: q_1 leaves a, q_N enters b */
  c->q[na] -= q[0];
  c->q[nb] += q[N - 1];
  exh_jac(c, exh_py(c, na), y0, -1.0);
  exh_jac(c, exh_py(c, nb), y0 + N - 1, 1.0);
  double pa = c->pn[na], pb = c->pn[nb];
  /* power in at the ends, less friction, is what the oil stores (kinetic and compression
   * of the inner volumes: sum q_k (p_{k-1} - p_k) = pa q_1 - pb q_N - sum p_i (q_i - q_i+1)) */
  acc(c, e, 0, loss);
  acc(c, e, 1, pa * q[0] - pb * q[N - 1] - loss);
  if (c->sig) {
    double* s = c->sig + e->s0;
    double ek = 0;
    for (int k = 0; k < N; k++) ek += 0.5 * Ls * q[k] * q[k];
    s[LN_S_QA] = q[0]; s[LN_S_QB] = q[N - 1]; s[LN_S_DP] = pa - pb;
    s[LN_S_PM] = N == 1 ? 0.5 * (pa + pb) : pin[N / 2 - 1];
    s[LN_S_EK] = ek; s[LN_S_ES] = accv(c, e, 1); s[LN_S_E] = accv(c, e, 0);
  }
}
const exh_type exh_type_line = {
    .name = "line",
    .doc = "Hose or pipe with wave dynamics: length L, inner diameter d, between nodes a and "
    "b, as N lumped segments of length l = L/N and area A = pi d^2/4. Segment k carries "
    "the flow q_k (a dynamic state, tolerance 1e-9 m^3/s) from point k-1 to point k "
    "(point 0 = a, point N = b): `(rho l/A) dq_k/dt = p_{k-1} - p_k - R q_k`, with the "
    "fluid's inertance and the laminar (Hagen-Poiseuille) resistance `R = 128 mu l/(pi "
    "d^4)`, `mu = rho nu`. The N-1 inner points have pressures as dynamic states "
    "(tolerance 1 Pa) with `C dp_i/dt = q_i - q_{i+1}`, `C = A l/E(p) + A l/Kwall` (fluid "
    "modulus and wall compliance, as `node`); the half volumes A l/2 at the two ends join "
    "the end nodes (their volume and wall compliance). Waves travel at "
    "`c = sqrt(K_eff/rho)`, `1/K_eff = 1/E + 1/Kwall`: a line closed at one end and fed "
    "from a stiff pressure at the other rings at the quarter-wave frequency `c/(4L)`, "
    "which the lumped chain gives as `f_N = (c N/(pi L)) sin(pi/(4N))` (mirrored about the "
    "closed end it is a chain of 2N segments between two fixed pressures), low by "
    "`1 - sin(x)/x ~ x^2/6`, x = pi/(4N): 0.1 % at N = 10, 0.026 % at N = 20. Friction is the steady laminar law at every frequency (no frequency-dependent "
    "friction: transients damp less than in a real line; and laminar at every flow, so valid "
    "for Reynolds numbers `4 Q/(pi d nu)` below about 2300; the steady drop is "
    "`128 mu L Q/(pi d^4)`). The inner points start on the "
    "straight line between the end nodes' initial pressures, the flows at 0. The highest "
    "mode of the chain has `w = 2c/l`; SDIRK2 is L-stable, so modes with h w >> 1 are "
    "damped away rather than resolved: a line resolves waves only when the step h is well "
    "below the segment's travel time l/c (ringing at the fundamental needs h w1 << 1, "
    "w1 = pi c/(2L)). Energy: friction `E = int sum R q_k^2 dt`; stored `Es = int (p_a q_1 - "
    "p_b q_N) dt - E`, the oil's kinetic energy `Ek = sum rho l q_k^2/(2A)` plus the "
    "compression energy of the inner points.",
    .roles = EXH_ROLE_LINE,
    EXH_TYPE_PARAMS(LN), EXH_TYPE_SIGNALS(LN),
    .setup = line_setup,
    .init = line_init,
    .eval = line_eval,
    .ytol = line_ytol,
};
