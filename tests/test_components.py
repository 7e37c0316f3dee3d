"""Physics tests of the component library (csrc/elements.c, csrc/fluid.c).

Every expected number is derived by hand from the documented equations (element doc strings,
DESIGN.md Physics, reference/parameters.md); the derivation sits next to each test. Units SI.

Where flows are algebraic (every element between tanks, which are fixed-pressure nodes) the
signals are read at the initial state without stepping: the engine evaluates the same
closed-form law as the hand formula, so those tolerances are round-off level (1e-12 relative).
Steady states are reached by stepping at dt = 1 ms for many time constants tau = C/G
(C = V/E the node capacitance in m^3/Pa, G = dQ/dp the conductance of what drains it, m^3/(s Pa));
the tolerance then covers the Newton tolerance of the solver (an increment of at most
1 Pa + 1e-7 |p| per iterate, solver rtol default) and the exp(-t/tau) remainder.
"""

from __future__ import annotations

import math

import excahyd
import numpy as np
import pytest
from helpers import (
    CD,
    NU,
    RECRIT,
    RHO,
    algebraic,
    bisect,
    circuit,
    orifice_q,
    series_area,
    sramp_linear,
    transition_pressure,
    turbulent_q,
)
from scipy.integrate import quad

ROUND = 1e-12  # relative tolerance of closed-form (algebraic) comparisons: round-off only
TWO_PI = 2.0 * math.pi


# ============================================================================================
# 1. Orifice law
# ============================================================================================
A_OR = 1e-5  # m^2, orifice area of the orifice tests


def orifice_between(p_in: float, p_out: float, area: float = A_OR) -> excahyd.Circuit:
    """Orifice O1 from tank T1 (p_in, Pa) to tank T2 (p_out, Pa)."""
    return algebraic("tank T", f"tank T1 p={p_in!r}", f"tank T2 p={p_out!r}",
                     f"orifice O1 in=T1 out=T2 area={area!r}")


@pytest.mark.parametrize(
    ("p_in", "p_out"),
    [(1e5, 0.0), (1e6, 0.0), (5e6, 0.0), (9e6, 2e6), (0.0, 1e5), (0.0, 5e6), (2e6, 9e6),
     (-5e4, 5e4)],
)
def test_orifice_turbulent_law(p_in: float, p_out: float) -> None:
    """Q = Cd A sqrt(2|dp|/rho) sign(dp) well above the transition pressure, both signs.

    Hand: A = 1e-5 m^2, Dh = sqrt(4A/pi) = 3.568e-3 m, transition velocity
    Re_c nu/(Cd Dh) = 150*46e-6/(0.62*3.568e-3) = 3.12 m/s, pt = rho/2 v^2 = 4.23 kPa, so every
    |dp| >= 1e5 Pa here is turbulent. E.g. dp = 5 MPa: Q = 0.62e-5*sqrt(1e7/870) = 6.647e-4 m^3/s.
    Tolerance: closed form evaluated by both sides, round-off only.
    """
    dp = p_in - p_out
    assert abs(dp) > 10 * transition_pressure(A_OR)
    c = orifice_between(p_in, p_out)
    q = c["O1.Q"]
    assert q == pytest.approx(CD * A_OR * math.sqrt(2 * abs(dp) / RHO) * math.copysign(1, dp),
                              rel=ROUND)
    assert c["O1.dp"] == pytest.approx(dp, rel=ROUND)
    if dp == 5e6:
        assert q == pytest.approx(6.647e-4, rel=1e-4)  # the 4-digit hand number above


def _q_at(dp: float) -> float:
    """Orifice flow (m^3/s) at pressure drop dp (Pa), from the engine; tanks at +-dp/2 would
    lose digits, so the drop is put entirely on the inlet tank."""
    return orifice_between(dp, 0.0)["O1.Q"] if dp >= 0 else orifice_between(0.0, -dp)["O1.Q"]


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_orifice_transition_continuity(sign: float) -> None:
    """Q and dQ/ddp continuous at |dp| = pt = rho/2 (Re_c nu/(Cd Dh))^2, Dh = sqrt(4A/pi).

    Hand: turbulent side Q = Qt sqrt(dp/pt), dQ/ddp = Qt/(2 pt) at pt; laminar side
    Q = Qt u (5 - u^2)/4: Q(1) = Qt, dQ/du = (5 - 3u^2)/4 = 1/2 at u = 1, i.e. Qt/(2 pt) too,
    with Qt = Cd A sqrt(2 pt/rho). For A = 1e-5 m^2: pt = 4232 Pa.
    Numerics: values at pt (1 -+ 1e-9) differ by Q' * 2e-9 pt ~ 1e-9 Qt, tolerance 1e-8.
    One-sided differences with step d = 1e-4 pt, evaluated at pt -+ d and pt -+ 2d, have a
    truncation error |Q''| * 1.5 d / Q' : laminar |Q''| = 1.5 Qt/pt^2 -> 4.5e-4 relative,
    turbulent Qt/(4 pt^2) -> 7.5e-5 relative; tolerance 1e-3 against the hand slope (a kink
    would show as a jump of order 1: e.g. a plain linear laminar law has slope 2x the
    turbulent one at pt).
    """
    pt = transition_pressure(A_OR)
    dh = math.sqrt(4 * A_OR / math.pi)
    assert pt == pytest.approx(0.5 * RHO * (RECRIT * NU / (CD * dh)) ** 2, rel=ROUND)
    assert pt == pytest.approx(4232.0, rel=1e-3)  # hand number from the docstring
    qt = CD * A_OR * math.sqrt(2 * pt / RHO)
    lo, hi = _q_at(sign * pt * (1 - 1e-9)), _q_at(sign * pt * (1 + 1e-9))
    assert lo == pytest.approx(sign * qt, rel=1e-8)
    assert hi == pytest.approx(sign * qt, rel=1e-8)
    d = 1e-4 * pt
    slope_lam = (_q_at(sign * (pt - d)) - _q_at(sign * (pt - 2 * d))) / (sign * d)
    slope_turb = (_q_at(sign * (pt + 2 * d)) - _q_at(sign * (pt + d))) / (sign * d)
    assert slope_lam == pytest.approx(qt / (2 * pt), rel=1e-3)
    assert slope_turb == pytest.approx(qt / (2 * pt), rel=1e-3)
    assert slope_lam == pytest.approx(slope_turb, rel=1e-3)


def test_orifice_laminar_region() -> None:
    """Laminar cubic Q = Qt u (5 - u^2)/4 at u = dp/pt = 0.5, and the finite slope at 0.

    Hand: u = 0.5 -> Q = Qt * 0.5 * 4.75/4 = 0.59375 Qt (the turbulent law would give
    sqrt(0.5) Qt = 0.707 Qt). At dp = 0: dQ/ddp = 5/4 Qt/pt. A central difference with step
    h = 1e-3 pt errs by Q''' h^2/6 = (1.5 Qt/pt^3)(1e-6 pt^2)/6 = 2.5e-7 Qt/pt, i.e. 2e-7 of
    the slope: tolerance 1e-6 for the slope, round-off for the value.
    """
    pt = transition_pressure(A_OR)
    qt = CD * A_OR * math.sqrt(2 * pt / RHO)
    for sign in (1.0, -1.0):
        assert _q_at(sign * 0.5 * pt) == pytest.approx(sign * 0.59375 * qt, rel=ROUND)
    h = 1e-3 * pt
    slope0 = (_q_at(h) - _q_at(-h)) / (2 * h)
    assert slope0 == pytest.approx(1.25 * qt / pt, rel=1e-6)
    assert _q_at(0.0) == 0.0


# ============================================================================================
# 2. Spool metering edges of the 6-way section
# ============================================================================================
STROKE = 0.01  # m
AMAX = {"PA": 1.2e-4, "PB": 1.0e-4, "AT": 2.0e-4, "BT": 1.6e-4}  # m^2, full-stroke areas
H0 = {"PA": 1.5e-3, "PB": 2.0e-3, "AT": 1.0e-3, "BT": 0.5e-3}  # m, each edge its own overlap
CHK_AMAX = 3e-4  # m^2 (load check)
AMAX_CD, CLOSE_CD = 1.5e-4, 6e-3  # m^2, m (centre bypass)
# fixed pressures (Pa): P gallery, work ports, tank; every drop >> chk_pcrack + chk_prange
# = 0.3 MPa (check fully open) and >> the transition pressure (< 1 kPa for these areas)
PP, PA_, PB_ = 9e6, 4e6, 3e6


def section_between_tanks(h0: dict[str, float] | None = None) -> excahyd.Circuit:
    """Section P1 (no spool lag) with P, A, B, T (and C = P, D = T) all tanks."""
    h = H0 | (h0 or {})
    edges = " ".join(f"amax_{k}={AMAX[k]!r} h0_{k}={h[k]!r}" for k in AMAX)
    return algebraic(
        "tank T", f"tank P p={PP!r}", f"tank A p={PA_!r}", f"tank B p={PB_!r}",
        f"section P1 P=P T=T A=A B=B C=P D=T tau=0 stroke={STROKE!r} leak=0 {edges} "
        f"amax_CD={AMAX_CD!r} close_CD={CLOSE_CD!r} chk_amax={CHK_AMAX!r} "
        "chk_pcrack=0.1e6 chk_prange=0.2e6")


def edge_area(s: float, key: str, h0: dict[str, float]) -> float:
    """Documented linear edge law S = amax clip((s - h0)/(stroke - h0), 0, 1), m^2."""
    r = min(max((s - h0[key]) / (STROKE - h0[key]), 0.0), 1.0)
    return AMAX[key] * r


def hand_edge_flows(z: float, h0: dict[str, float]) -> dict[str, float]:
    """Hand flows (m^3/s) of the four edges at spool position z (m).

    P->A and B->T open with s = z, P->B and A->T with s = -z. P->A/P->B pass the load check in
    series: 1/A^2 = 1/A_edge^2 + 1/A_check^2, the check fully open (A_check = chk_amax) because
    pP - pA = 5 MPa, pP - pB = 6 MPa >> chk_pcrack + chk_prange = 0.3 MPa.
    """
    def through_check(a_edge: float) -> float:
        return series_area(a_edge, CHK_AMAX) if a_edge > 0 else 0.0

    return {
        "PA": turbulent_q(PP - PA_, through_check(edge_area(z, "PA", h0))),
        "PB": turbulent_q(PP - PB_, through_check(edge_area(-z, "PB", h0))),
        "AT": turbulent_q(PA_, edge_area(-z, "AT", h0)),
        "BT": turbulent_q(PB_, edge_area(z, "BT", h0)),
    }


Z_POINTS = [-0.01, -0.006, -0.0025, -0.0018, -0.0012, -0.0007, -0.0003, 0.0, 0.0003, 0.0007,
            0.0012, 0.0018, 0.0025, 0.006, 0.01]


@pytest.mark.parametrize("z", Z_POINTS)
def test_section_edges_open_in_own_direction(z: float) -> None:
    """Each edge opens only for its own direction of travel, after its own overlap.

    Signals: QP = qPA + qPB, QA = qPA - qAT, QB = qPB - qBT. With pP > pA, pB > pT every edge
    flow is >= 0, so for z > 0 (hand qPB = qAT = 0) QP = QA = hand qPA forces qPB = qAT = 0
    exactly and then QB = -qBT; for z < 0 QP = QB = hand qPB forces qPA = qBT = 0.
    Example z = 2.5 mm: P->A (2.5 - 1.5)/(10 - 1.5) = 0.1176 of 1.2e-4 = 1.412e-5 m^2, in series
    with 3e-4: 1.410e-5 m^2, Q = 0.62*1.410e-5*sqrt(2*5e6/870) = 9.37e-4 m^3/s; B->T
    (2.5 - 0.5)/9.5 * 1.6e-4 = 3.37e-5 m^2. Round-off tolerance (leak = 0: closed edges give 0).
    """
    c = section_between_tanks()
    c.set("P1.cmd", z / STROKE)
    q = hand_edge_flows(z, H0)
    if z > 0:
        assert q["PB"] == 0.0 and q["AT"] == 0.0
    if z < 0:
        assert q["PA"] == 0.0 and q["BT"] == 0.0
    if -H0["AT"] < z < H0["BT"]:  # inside every overlap: all edges shut
        assert all(v == 0.0 for v in q.values())
    assert c["P1.spool"] == pytest.approx(z, rel=ROUND, abs=1e-18)
    assert c["P1.QP"] == pytest.approx(q["PA"] + q["PB"], rel=ROUND, abs=1e-15)
    assert c["P1.QA"] == pytest.approx(q["PA"] - q["AT"], rel=ROUND, abs=1e-15)
    assert c["P1.QB"] == pytest.approx(q["PB"] - q["BT"], rel=ROUND, abs=1e-15)
    if z == 0.0025:
        assert q["PA"] == pytest.approx(9.37e-4, rel=1e-3)


def test_section_underlap_opens_at_zero() -> None:
    """Negative h0 (underlap): P->A is open at z = 0 and stays open until z = h0 < 0.

    Hand: h0_PA = -0.5 mm: at z = 0, r = 0.5/10.5 = 0.04762, edge 5.714e-6 m^2, in series with
    the check 3e-4: 5.713e-6 m^2, Q = 0.62*5.713e-6*sqrt(1e7/870) = 3.798e-4 m^3/s. At
    z = -0.3 mm, r = 0.2/10.5; at z = -0.6 mm the edge is shut. The other edges keep their
    positive overlaps and stay shut at all three points. Round-off tolerance.
    """
    h0 = H0 | {"PA": -0.5e-3}
    c = section_between_tanks({"PA": -0.5e-3})
    for z, r in ((0.0, 0.5 / 10.5), (-0.3e-3, 0.2 / 10.5), (-0.6e-3, 0.0)):
        c.set("P1.cmd", z / STROKE)
        q_hand = turbulent_q(PP - PA_, series_area(AMAX["PA"] * r, CHK_AMAX)) if r > 0 else 0.0
        assert hand_edge_flows(z, h0)["PA"] == pytest.approx(q_hand, rel=ROUND)
        assert c["P1.QA"] == pytest.approx(q_hand, rel=ROUND, abs=1e-15)
        assert c["P1.QP"] == pytest.approx(q_hand, rel=ROUND, abs=1e-15)
        assert c["P1.QB"] == 0.0
    c.set("P1.cmd", 0.0)
    assert c["P1.QA"] == pytest.approx(3.798e-4, rel=1e-3)


@pytest.mark.parametrize("z", [0.0, 0.003, -0.003, 0.0045, 0.006, -0.006, 0.008, -0.01])
def test_section_centre_bypass(z: float) -> None:
    """Bypass C->D: amax_CD at z = 0, linear to 0 at |z| = close_CD, 0 beyond, either way.

    Hand: C = P tank at 9 MPa, D = T at 0: Q = Cd amax_CD (1 - |z|/close_CD) sqrt(2*9e6/870);
    z = 0: 0.62*1.5e-4*143.8 = 1.3378e-2 m^3/s; z = +-3 mm: half of it. Round-off tolerance.
    """
    c = section_between_tanks()
    c.set("P1.cmd", z / STROKE)
    area = AMAX_CD * max(1.0 - abs(z) / CLOSE_CD, 0.0)
    assert c["P1.Qbp"] == pytest.approx(turbulent_q(PP, area), rel=ROUND, abs=1e-15)
    if z == 0.0:
        assert c["P1.Qbp"] == pytest.approx(1.3378e-2, rel=1e-3)
    if abs(z) >= CLOSE_CD:
        assert c["P1.Qbp"] == 0.0


# ============================================================================================
# 3. Closed chamber compressed by a prescribed piston
# ============================================================================================
BORE, ROD, CSTROKE, X0 = 0.1, 0.05, 0.8, 0.2  # m
AA = math.pi / 4 * BORE**2  # m^2, cap area 7.854e-3
AB = AA - math.pi / 4 * ROD**2  # m^2, annulus 5.890e-3
VD = 5e-5  # m^3, dead volumes VdA, VdB


def closed_cylinder(fluid: str, p0: float, va: float = 1e-4) -> excahyd.Circuit:
    """Cylinder C1 whose ports are closed nodes (NA with va m^3 of hose, NB with none), both
    starting at p0 Pa."""
    return circuit(fluid, f"node NA V={va!r} p0={p0!r}", f"node NB V=0 p0={p0!r}",
                   f"cylinder C1 A=NA B=NB bore={BORE!r} rod={ROD!r} stroke={CSTROKE!r} "
                   f"x0={X0!r} VdA={VD!r} VdB={VD!r}")


def test_closed_chamber_compression_alpha0() -> None:
    """dp = beta dV/V for a small compression at constant beta (alpha = 0).

    Hand: VA0 = 1e-4 + 5e-5 + AA*0.2 = 1.7208e-3 m^3, VB0 = 5e-5 + AB*0.6 = 3.584e-3 m^3. The
    piston moves at v = -0.01 m/s for 20 ms: dx = -2e-4 m, VA shrinks by AA*2e-4 = 1.5708e-6
    m^3 (strain 9.13e-4), VB grows by AB*2e-4 = 1.178e-6 m^3 (strain 3.29e-4).
    dpA = 1.5e9 * 9.13e-4 = +1.369 MPa, dpB = -1.5e9 * 3.29e-4 = -0.493 MPa.
    Tolerances: the exact solution of dp/dt = -beta/V dV/dt is beta ln(V0/V1) = beta dV/V0
    (1 + dV/(2 V0) + ...), so the linear formula omits a relative 4.6e-4 (A) / 1.6e-4 (B):
    tolerance 1e-3 against it; against the log form the error is the integrator's only (Newton
    1 Pa + 1e-7 p on 1e6 Pa changes): 1e-6 relative.
    """
    beta, p0, v, t = 1.5e9, 5e6, -0.01, 0.02
    c = closed_cylinder(f"fluid alpha=0 beta={beta!r}", p0)
    c.set("C1.v", v)
    c.step(1e-3, 20)
    va0 = 1e-4 + VD + AA * X0
    vb0 = VD + AB * (CSTROKE - X0)
    dva, dvb = AA * v * t, -AB * v * t  # m^3, volume changes
    assert c["C1.x"] == pytest.approx(X0 + v * t, rel=1e-12)
    assert c["NA.V"] == pytest.approx(va0 + dva, rel=1e-12)
    dpa, dpb = c["NA.p"] - p0, c["NB.p"] - p0
    assert dpa == pytest.approx(-beta * dva / va0, rel=1e-3)
    assert dpb == pytest.approx(-beta * dvb / vb0, rel=1e-3)
    assert dpa == pytest.approx(1.369e6, rel=2e-3)  # the hand numbers above (4 digits)
    assert dpb == pytest.approx(-0.493e6, rel=2e-3)
    assert dpa == pytest.approx(beta * math.log(va0 / (va0 + dva)), rel=1e-6)
    assert dpb == pytest.approx(beta * math.log(vb0 / (vb0 + dvb)), rel=1e-6)


PATM = 101325.0


def e_air(p: float, beta: float, alpha: float, n: float) -> float:
    """Effective bulk modulus with entrained air (parameters.md, MathWorks "Hydraulic Fluid"),
    gauge p in Pa:
    E = beta [1 + alpha (pa/(pa+p))^(1/n)] / [1 + alpha pa^(1/n) beta / (n (pa+p)^((n+1)/n))].
    """
    P = PATM + p
    num = 1.0 + alpha * (PATM / P) ** (1.0 / n)
    den = 1.0 + alpha * PATM ** (1.0 / n) * beta / (n * P ** ((n + 1.0) / n))
    return beta * num / den


@pytest.mark.parametrize("p0", [-0.05e6, 0.0, 0.3e6, 2e6, 10e6, 30e6])
def test_entrained_air_bulk_modulus(p0: float) -> None:
    """The modulus implied by a compression follows the entrained-air curve E(p).

    The chamber obeys dp/dt = -E(p)/V dV/dt, so exactly int_{p0}^{p1} dp/E(p) = ln(V0/V1):
    the secant modulus seen in the simulation, E_sim = (p1 - p0)/ln(V0/V1), must equal
    (p1 - p0)/int dp/E of the paper formula (quadrature to 1e-12); tolerance 1e-4 for the
    integrator (20 SDIRK2 steps of a smooth, nearly linear ODE) and the Newton tolerance.
    The compression is sized so that dp ~ 0.03 (pa + p0) (strain 0.03 (pa + p0)/E(p0)); then
    E_sim is also E at the mean pressure pm to second order: 1/E_sec = mean of 1/E over the
    interval = 1/E(pm) + dp^2/24 (1/E)''(pm). Where air dominates, 1/E ~ (pa + p)^-(n+1)/n
    = P^-1.714, (1/E)''/(1/E) = 1.714*2.714/P^2, so the relative error is 0.19 (dp/P)^2 =
    1.8e-4 at most: tolerance 1e-3 (at high p, E is nearly flat and the error far smaller).
    Hand anchor at p = 0 (alpha = 0.005, n = 1.4): E = 1.5e9 * 1.005/(1 + 0.005*1.5e9/(1.4 *
    101325)) = 1.5e9*1.005/53.87 = 2.798e7 Pa.
    """
    beta, alpha, n = 1.5e9, 0.005, 1.4
    c = closed_cylinder(f"fluid alpha={alpha!r} n={n!r} beta={beta!r}", p0)
    va0 = 1e-4 + VD + AA * X0
    t = 0.02  # s
    strain_target = 0.03 * (PATM + p0) / e_air(p0, beta, alpha, n)
    v = -strain_target * va0 / (AA * t)  # m/s, piston velocity (negative compresses A)
    c.set("C1.v", v)
    c.step(1e-3, 20)
    strain = math.log(va0 / (va0 + AA * v * t))
    p1 = c["NA.p"]
    e_sim = (p1 - p0) / strain
    integral, _ = quad(lambda p: 1.0 / e_air(p, beta, alpha, n), p0, p1, epsabs=0, epsrel=1e-12)
    assert e_sim == pytest.approx((p1 - p0) / integral, rel=1e-4)
    assert e_sim == pytest.approx(e_air(0.5 * (p0 + p1), beta, alpha, n), rel=1e-3)
    assert e_air(0.0, beta, alpha, n) == pytest.approx(2.798e7, rel=1e-3)


# ============================================================================================
# 4. Fixed pump dead-headed into a hose with a relief valve
# ============================================================================================
D_PUMP, W_PUMP, ETAV, PRATED = 20e-6, 157.08, 0.95, 16e6  # m^3/rev, rad/s, -, Pa
QI = D_PUMP * W_PUMP / TWO_PI  # m^3/s, ideal flow 5.000e-4 (30 L/min)
KLEAK = (1 - ETAV) * QI / PRATED  # m^3/(s Pa), 1.5625e-12
PUMP = f"pump H1 in=T out=P D={D_PUMP!r} speed={W_PUMP!r} etav={ETAV!r} prated={PRATED!r}"
PCRACK, PFULL, AMAX_RV, SMOOTH = 15e6, 16.5e6, 2e-5, 0.05  # Pa, Pa, m^2, -


def q_pump(p: float) -> float:
    """Net pump flow Qi - kleak p at delivery pressure p (suction at 0), m^3/s."""
    return QI - KLEAK * p


def test_pump_deadhead_relief_static() -> None:
    """Pressure settles where the relief passes the whole pump flow on its static curve.

    Hand: Qi = 20e-6*157.08/(2 pi) = 5.000e-4 m^3/s, kleak = 0.05*5e-4/16e6 = 1.5625e-12.
    Relief area in the linear region A = amax (u - w/2)/(1 - w), u = (p - pcrack)/(pfull -
    pcrack). Solve Qi - kleak p = Cd A(p) sqrt(2p/rho) by bisection on [pcrack, pfull]:
    p ~ 15.33 MPa, u ~ 0.22 (inside [w, 1 - w] = [0.05, 0.95], asserted by sramp_linear).
    Time to steady state: the hose node C = V (1/beta + 1/Kwall) = 1e-3*(1/1.5e9 + 1/5e8)
    = 2.67e-12 m^3/Pa fills to 15 MPa in C p/Qi = 0.08 s; then tau = C/G with G = dQ_relief/dp
    ~ Cd sqrt(2p/rho) amax/((1 - w)(pfull - pcrack)) ~ 1.6e-9 -> tau ~ 1.6 ms. 0.3 s is the
    fill plus > 100 tau. Tolerance 1e-6 relative (Newton 1e-7 p per iterate; transient gone).
    """
    c = circuit("fluid alpha=0", "tank T", "node P V=1e-3 Kwall=5e8", PUMP,
                f"relief KP1 in=P out=T pcrack={PCRACK!r} pfull={PFULL!r} amax={AMAX_RV!r} "
                f"smooth={SMOOTH!r}")

    def area(p: float) -> float:
        return AMAX_RV * sramp_linear((p - PCRACK) / (PFULL - PCRACK), SMOOTH)

    p_hand = bisect(lambda p: q_pump(p) - turbulent_q(p, area(p)), PCRACK + 0.1e6, PFULL - 0.1e6)
    c.step(1e-3, 300)
    assert c["P.p"] == pytest.approx(p_hand, rel=1e-6)
    assert c["KP1.Q"] == pytest.approx(q_pump(p_hand), rel=1e-6)
    assert c["H1.Q"] == pytest.approx(q_pump(p_hand), rel=1e-6)
    assert c["KP1.A"] == pytest.approx(area(p_hand), rel=1e-5)
    assert 15.2e6 < p_hand < 15.5e6  # the hand estimate in the docstring


def test_relief_dynamic_matches_static() -> None:
    """Dynamic poppet (dynamic=1) with theta = pi/2 (no flow force) settles on the static curve.

    Hand: at rest the poppet balances dp As = pcrack As + k x, k = (pfull - pcrack) As/xmax, so
    x/xmax = u and A = amax u: the static characteristic without corner smoothing. Flow force
    2 Cd A dp cos(pi/2) ~ 2*0.62*4e-6*1.5e7*6e-17 = 5e-15 N vs the spring's k x ~ 15 N:
    negligible. Solve Qi - kleak p = Cd amax u(p) sqrt(2p/rho). Poppet: wn = sqrt(k/m) =
    sqrt(3.75e4/0.02) = 1.37e3 rad/s, zeta = c/(2 sqrt(k m)) = 0.37, settling ~ 1/(zeta wn) =
    2 ms; the hose fills in 0.08 s (as the static test); 0.4 s is ample. Tolerance 1e-6.
    """
    c = circuit("fluid alpha=0", "tank T", "node P V=1e-3 Kwall=5e8", PUMP,
                f"relief KP1 in=P out=T pcrack={PCRACK!r} pfull={PFULL!r} amax={AMAX_RV!r} "
                f"dynamic=1 theta={math.pi / 2!r}")

    def area(p: float) -> float:
        return AMAX_RV * (p - PCRACK) / (PFULL - PCRACK)

    p_hand = bisect(lambda p: q_pump(p) - turbulent_q(p, area(p)), PCRACK + 1.0, PFULL)
    c.step(1e-3, 400)
    assert c["P.p"] == pytest.approx(p_hand, rel=1e-6)
    assert c["KP1.Q"] == pytest.approx(q_pump(p_hand), rel=1e-6)
    assert c["KP1.x"] == pytest.approx(2e-3 * (p_hand - PCRACK) / (PFULL - PCRACK), rel=1e-5)
    # the static element with smooth = 0 has the same characteristic: same pressure
    s = circuit("fluid alpha=0", "tank T", "node P V=1e-3 Kwall=5e8", PUMP,
                f"relief KP1 in=P out=T pcrack={PCRACK!r} pfull={PFULL!r} amax={AMAX_RV!r} "
                "smooth=0")
    s.step(1e-3, 300)
    assert s["P.p"] == pytest.approx(p_hand, rel=1e-6)


# ============================================================================================
# 5. Open-centre circuit: neutral bypass and full stroke
# ============================================================================================
def open_centre(pa_tank: float, amax_pa: float) -> excahyd.Circuit:
    """Pump -> gallery P -> section P1 (bypass C = P, D = T); port A a tank at pa_tank (the
    load pressure, Pa), port B the return tank; relief far above the working pressures."""
    return circuit(
        "fluid alpha=0", "tank T", f"tank L p={pa_tank!r}", "node P V=1e-3", PUMP,
        f"relief KP1 in=P out=T pcrack={PCRACK!r} pfull={PFULL!r} amax={AMAX_RV!r}",
        f"section P1 P=P T=T A=L B=T C=P D=T tau=0 amax_PA={amax_pa!r} amax_CD={AMAX_CD!r} "
        f"close_CD={CLOSE_CD!r} chk_amax={CHK_AMAX!r}")


def test_open_centre_neutral_bypass() -> None:
    """Neutral: all pump flow returns through the bypass; pump pressure = bypass drop.

    Hand: Qi - kleak p = Cd amax_CD sqrt(2p/rho): p = rho/2 (Q/(Cd amax_CD))^2 with
    Q = 5e-4 -> jet 5.376 m/s, p = 435*28.90 = 12.57 kPa (kleak p = 2e-8 m^3/s, a 4e-5 shift,
    solved exactly by bisection). Turbulent: pt = 282 Pa for 1.5e-4 m^2. P->A is overlapped
    (h0_PA = 1.5 mm > 0) and shut: QA = QP = 0 although the load tank is at 0.
    Time constant: C = 1e-3/1.5e9 = 6.7e-13, G = Q/(2p) = 2e-8, tau = 3.3e-5 s; 0.05 s is
    > 1000 tau. Tolerance 1e-6 (Newton 1 Pa on 12.6 kPa would be 8e-5 for a single iterate,
    but the steady state is approached over 50 steps, each correcting the last).
    """
    c = open_centre(0.0, 1.2e-4)
    c.step(1e-3, 50)
    p_hand = bisect(lambda p: q_pump(p) - turbulent_q(p, AMAX_CD), 1.0, 1e6)
    assert p_hand == pytest.approx(12.57e3, rel=1e-3)
    assert c["P.p"] == pytest.approx(p_hand, rel=1e-6)
    assert c["P1.Qbp"] == pytest.approx(q_pump(p_hand), rel=1e-6)
    assert c["P1.QA"] == 0.0
    assert c["P1.QP"] == 0.0
    assert c["KP1.Q"] == 0.0


def test_open_centre_full_stroke() -> None:
    """Full stroke: bypass closed, the whole pump flow goes P->A into the loaded port.

    Hand: port A a tank at pL = 5 MPa; z = stroke = 10 mm > close_CD = 6 mm so the bypass is
    shut; P->A at full area amax_PA = 1e-5 m^2 in series with the check 3e-4:
    A = 1e-5*3e-4/sqrt(1e-10 + 9e-8) = 9.9944e-6 m^2. Solve Qi - kleak p = Cd A sqrt(2(p -
    pL)/rho) by bisection: at p ~ 7.7 MPa the leakage is 1.5625e-12*7.7e6 = 1.20e-5, Q = 4.880e-4
    m^3/s, jet 78.76 m/s, p - pL = 435*6203 = 2.698 MPa, p ~ 7.70 MPa (check drop 2.7 MPa >>
    0.3 MPa: fully open, as assumed). Time: C = 6.7e-13 fills to 7.8 MPa in C p/Q = 0.01 s;
    tau = C/G, G = Q/(2 dp) = 8.8e-11 -> 7.6 ms; 0.3 s is > 35 tau. Tolerance 1e-6.
    """
    pl = 5e6
    c = open_centre(pl, 1e-5)
    c.set("P1.cmd", 1.0)
    c.step(1e-3, 300)
    a = series_area(1e-5, CHK_AMAX)
    p_hand = bisect(lambda p: q_pump(p) - turbulent_q(p - pl, a), pl + 0.31e6, PCRACK)
    assert p_hand - pl == pytest.approx(2.698e6, rel=1e-3)
    assert c["P.p"] == pytest.approx(p_hand, rel=1e-6)
    assert c["P1.QA"] == pytest.approx(q_pump(p_hand), rel=1e-6)
    assert c["P1.Qbp"] == 0.0
    assert c["KP1.Q"] == 0.0


# ============================================================================================
# 6. Prescribed cylinder extension against a meter-out orifice
# ============================================================================================
def test_cylinder_extension_meter_out() -> None:
    """Steady chamber pressures and flows at constant v: QA = AA v in, AB v out through B->T
    and a meter-out orifice DP1.

    Circuit: supply tank S at 9 MPa -> section P1 (cmd 1, full stroke) -> A; B -> P1 B->T ->
    node R (1e-4 m^3) -> orifice DP1 (2e-5 m^2) -> T. v = 0.05 m/s prescribed.
    Hand: QA = AA v = 3.927e-4, QB = AB v = 2.945e-4 m^3/s. P->A: 1e-5 in series with the
    check 3e-4 = 9.9944e-6 m^2: pS - pA = rho/2 (QA/(Cd A))^2 = 435*(63.37)^2 = 1.747 MPa (>>
    0.3 MPa, check open). Meter-out: pR = rho/2 (QB/(Cd 2e-5))^2 = 435*23.75^2 = 0.2454 MPa,
    pB - pR = rho/2 (QB/(Cd 1.6e-4))^2 = 435*2.969^2 = 3.83 kPa (pt < 300 Pa: turbulent).
    Time constants (alpha = 0): node A C = (1e-4 + VA)/beta = 1.2e-12, G = QA/(2*1.75e6) = 1.1e-10
    -> tau = 0.011 s; B: C = 2.4e-12, G ~ QB/(2*3.8e3) = 3.8e-8 -> 6e-5 s; R: 7e-14/6e-10
    = 1e-4 s. 0.25 s is > 20 tau of the slowest (exp(-22) = 3e-10). The piston moves 12.5 mm;
    the slow growth of VA does not enter the steady pressures (dp/dt = 0 needs Qin = dV/dt
    only). Tolerance 1e-6 relative (Newton tolerance; transient < 1e-9).
    """
    v = 0.05
    c = circuit(
        "fluid alpha=0", "tank T", "tank S p=9e6", "node A V=1e-4", "node B V=1e-4",
        "node R V=1e-4",
        f"section P1 P=S T=R A=A B=B C=S D=T tau=0 amax_PA=1e-5 amax_BT=1.6e-4 "
        f"chk_amax={CHK_AMAX!r}",
        f"cylinder C1 A=A B=B bore={BORE!r} rod={ROD!r} stroke={CSTROKE!r} x0={X0!r}",
        "orifice DP1 in=R out=T area=2e-5")
    c.set("P1.cmd", 1.0)
    c.set("C1.v", v)
    c.step(1e-3, 250)
    qa, qb = AA * v, AB * v
    pa = 9e6 - RHO / 2 * (qa / (CD * series_area(1e-5, CHK_AMAX))) ** 2
    pr = RHO / 2 * (qb / (CD * 2e-5)) ** 2
    pb = pr + RHO / 2 * (qb / (CD * 1.6e-4)) ** 2
    assert 9e6 - pa == pytest.approx(1.747e6, rel=1e-3)
    assert pr == pytest.approx(0.2454e6, rel=1e-3)
    assert c["A.p"] == pytest.approx(pa, rel=1e-6)
    assert c["B.p"] == pytest.approx(pb, rel=1e-6)
    assert c["R.p"] == pytest.approx(pr, rel=1e-6)
    assert c["P1.QA"] == pytest.approx(qa, rel=1e-6)
    assert c["P1.QB"] == pytest.approx(-qb, rel=1e-6)
    assert c["DP1.Q"] == pytest.approx(qb, rel=1e-6)
    assert c["C1.Fh"] == pytest.approx(pa * AA - pb * AB, rel=1e-6)


# ============================================================================================
# 7. Check, one-way throttle, overload, holding, motor, variable orifice
# ============================================================================================
@pytest.mark.parametrize(
    ("dp", "r"),
    [(0.4e6, 0.0), (0.5e6, 0.0), (0.6e6, 0.5), (0.66e6, 0.8), (2e6, 1.0), (-2e6, 0.0)],
)
def test_check_valve_cracking(dp: float, r: float) -> None:
    """Check: A = amax sramp((dp - pcrack)/prange) + leak, flow as orifice.

    Hand: pcrack = 0.5 MPa, prange = 0.2 MPa, amax = 1e-5 m^2, leak = 0. Below cracking (and
    for reverse dp) A = 0. dp = 0.6 MPa: u = 0.5, sramp linear (u - 0.05)/0.9 = 0.5;
    dp = 0.66 MPa: u = 0.8 -> 0.75/0.9 = 0.8333 (the r column is u; sramp_linear maps it);
    dp = 2 MPa: fully open. Round-off tolerance.
    """
    c = algebraic("tank T", f"tank I p={max(dp, 0.0)!r}", f"tank O p={max(-dp, 0.0)!r}",
                  "check K1 in=I out=O pcrack=0.5e6 prange=0.2e6 amax=1e-5")
    area = 1e-5 * sramp_linear(r, 0.1) if r > 0 else 0.0
    assert c["K1.Q"] == pytest.approx(turbulent_q(dp, area), rel=ROUND, abs=1e-15)


def test_one_way_throttle() -> None:
    """Orifice + check between the same nodes (seed 1 DP1/KO1): free flow one way, throttled
    the other.

    Hand: orifice 1e-6 m^2, check amax 1e-5 (pcrack 0.05 MPa, prange 0.2 MPa default). Forward
    dp = 4 MPa: check open, Q = Cd (1e-6 + 1e-5) sqrt(2*4e6/870); reverse: only the orifice,
    Q = -Cd 1e-6 sqrt(...). Round-off tolerance.
    """
    for sign in (1.0, -1.0):
        c = algebraic("tank T", f"tank I p={4e6 if sign > 0 else 0.0!r}",
                      f"tank O p={0.0 if sign > 0 else 4e6!r}",
                      "orifice DP1 in=I out=O area=1e-6", "check KO1 in=I out=O amax=1e-5")
        total = c["DP1.Q"] + c["KO1.Q"]
        expect = turbulent_q(sign * 4e6, 1e-6 + (1e-5 if sign > 0 else 0.0))
        assert total == pytest.approx(expect, rel=ROUND)


def test_overload_relief_and_makeup() -> None:
    """Overload valve: relief law port -> tank; make-up check tank -> port.

    Hand: pcrack = 8 MPa, pfull = 9 MPa, amax = 2e-5, smooth 0.05; mk_pcrack = 0.02 MPa,
    mk_prange = 0.05 MPa, mk_amax = 2e-4.
    Port 8.5 MPa, tank 0: u = 0.5 -> A = amax (0.5 - 0.025)/0.95 = amax/2, Q = Cd 1e-5
    sqrt(2*8.5e6/870); Qm = 0. Port 7.9 MPa: both 0. Port 0, return line 0.3 MPa: relief shut,
    make-up u = (0.3 - 0.02)/0.05 > 1, fully open: Qm = Cd 2e-4 sqrt(2*0.3e6/870). Return line
    0.045 MPa: u = 0.5, sramp 0.5 -> 1e-4 m^2. Round-off tolerance.
    """
    def ov(port: float, tank: float) -> excahyd.Circuit:
        return algebraic("tank T", f"tank L p={port!r}", f"tank R p={tank!r}",
                         "overload KP2 port=L tank=R pcrack=8e6 pfull=9e6 amax=2e-5")

    c = ov(8.5e6, 0.0)
    assert c["KP2.Q"] == pytest.approx(turbulent_q(8.5e6, 1e-5), rel=ROUND)
    assert c["KP2.Qm"] == 0.0
    c = ov(7.9e6, 0.0)
    assert c["KP2.Q"] == 0.0 and c["KP2.Qm"] == 0.0
    c = ov(0.0, 0.3e6)
    assert c["KP2.Q"] == 0.0
    assert c["KP2.Qm"] == pytest.approx(turbulent_q(0.3e6, 2e-4), rel=ROUND)
    c = ov(0.0, 0.045e6)
    assert c["KP2.Qm"] == pytest.approx(turbulent_q(0.045e6, 1e-4), rel=ROUND)


@pytest.mark.parametrize(
    ("p_in", "p_out", "p_pilot", "area_frac"),
    [
        (0.0, 8e6, 0.0, 0.0),  # load held, no pilot
        (0.0, 8e6, 2.4e6, 0.0),  # pilot below 0.5 + 8/4 = 2.5 MPa: still held
        (0.0, 8e6, 3.0e6, 0.5),  # pi = 3 - 0.5 - 2 = 0.5 MPa = pprange/2: half open
        (0.0, 8e6, 5e6, 1.0),  # pi > pprange: fully open, load lowers
        (2e6, 1e6, 0.0, 1.0),  # free flow in -> out (dp = 1 MPa >> pcrack + prange)
    ],
)
def test_holding_valve(p_in: float, p_out: float, p_pilot: float, area_frac: float) -> None:
    """Holding valve holds with no pilot and opens with pilot pressure.

    Hand: reverse opening rr = sramp((p_pilot - ppilot + (p_in - p_out)/ratio)/pprange) with
    ppilot = 0.5 MPa, ratio = 4, pprange = 1 MPa (defaults); free opening rf = sramp((dp -
    pcrack)/prange), pcrack 0.1 MPa, prange 0.2 MPa; A = amax (rf + rr - rf rr), amax = 1e-5.
    Holding 8 MPa: p_pilot must exceed 0.5 + 2 = 2.5 MPa; at 3 MPa rr = sramp(0.5) = 0.5 (the
    linear middle (0.5 - 0.05)/0.9). Flow reverse (out -> in, negative). Round-off tolerance.
    """
    c = algebraic("tank T", f"tank I p={p_in!r}", f"tank O p={p_out!r}",
                  f"tank X p={p_pilot!r}", "holding HV1 in=I out=O pilot=X amax=1e-5")
    q = c["HV1.Q"]
    assert q == pytest.approx(turbulent_q(p_in - p_out, 1e-5 * area_frac), rel=ROUND, abs=1e-15)
    if area_frac == 0.0:
        assert q == 0.0


MD, MSPEED, MGEAR, METAHM, METAV, MPRATED, MKCASE = 1e-4, 200.0, 3.0, 0.9, 0.95, 8e6, 1e-13


@pytest.mark.parametrize(
    ("pa", "pb", "wsign", "factor"),
    [
        (8e6, 0.0, 1.0, METAHM),  # motoring forward: T = etahm Ti
        (0.0, 8e6, -1.0, METAHM),  # motoring backward
        (8e6, 0.0, -1.0, 2.0 - METAHM),  # driven backwards against A pressure: braking
        (0.0, 8e6, 1.0, 2.0 - METAHM),  # driven forward against B pressure (swing braking)
    ],
)
def test_motor_torque_and_flow(pa: float, pb: float, wsign: float, factor: float) -> None:
    """Motor torque with efficiency both ways, displacement and leakage flows.

    Hand (element doc): Ti = D dp/(2 pi) = 1e-4*8e6/(2 pi) = 127.32 N m; loss torque
    (1 - etahm)|Ti| tanh(wm/wth) opposes the motion (wm = +-200 rad/s, wth = 0.5: tanh = 1):
    motoring T = gear etahm Ti = 3*0.9*127.32 = 343.8 N m; driven T = gear (2 - etahm) Ti.
    Joint speed w = speed/gear so that wm = the rated speed: displacement flow
    D wm/(2 pi) = 3.183e-3 m^3/s; internal leakage kleak dp with kleak = (1/etav - 1) D speed/
    (2 pi)/prated, so at the rated point, motoring, port A takes qd/etav (DESIGN.md: Q =
    D w/(2 pi)/etav), plus case leakage kcase pA. Tanks give constant flows, so the tank's Vin
    after one step is exactly rate * dt. Round-off tolerance (1e-10 for integrated volumes).
    """
    c = algebraic("tank T", f"tank A p={pa!r}", f"tank B p={pb!r}", "tank C",
                  f"motor M1 A=A B=B C=C D={MD!r} etahm={METAHM!r} etav={METAV!r} "
                  f"prated={MPRATED!r} speed={MSPEED!r} kcase={MKCASE!r} gear={MGEAR!r}")
    w = wsign * MSPEED / MGEAR
    c.set("M1.w", w)
    dp = pa - pb
    ti = MD * dp / TWO_PI
    assert abs(ti) == pytest.approx(127.32, rel=1e-4)
    assert c["M1.T"] == pytest.approx(MGEAR * factor * ti, rel=ROUND)
    assert c.actuator_output("M1") == pytest.approx(MGEAR * factor * ti, rel=ROUND)
    qd = MD * w * MGEAR / TWO_PI
    assert c["M1.Q"] == pytest.approx(qd, rel=ROUND)
    kleak = (1 / METAV - 1) * MD * MSPEED / TWO_PI / MPRATED
    dt = 1e-3
    c.step(dt, 1)
    q_out_of_a = qd + kleak * dp + MKCASE * pa  # m^3/s leaving tank A
    assert -c["A.Vin"] / dt == pytest.approx(q_out_of_a, rel=1e-10)
    assert c["C.Vin"] / dt == pytest.approx(MKCASE * (pa + pb), rel=1e-10)
    if factor == METAHM and wsign > 0:  # rated motoring point
        assert qd + kleak * dp == pytest.approx(qd / METAV, rel=1e-12)


@pytest.mark.parametrize("cmd", [-1.0, -0.3, 0.0, 0.05, 0.1, 0.5, 1.0, 1.5])
def test_varorifice_linear_law(cmd: float) -> None:
    """Variable orifice: A = amax clip((z - h0)/(stroke - h0), 0, 1) + leak, z = cmd stroke.

    Hand: stroke 10 mm, h0 1 mm, amax 5e-5, leak 1e-8 m^2, dp = 5 MPa. cmd 0.5: z = 5 mm,
    r = 4/9, A = 2.2222e-5 + 1e-8; cmd <= 0.1 (z <= h0): A = leak; cmd 1.5 is clamped to 1
    (input doc): A = amax + leak. Round-off tolerance.
    """
    c = algebraic("tank T", "tank S p=5e6",
                  "varorifice V1 in=S out=T amax=5e-5 stroke=0.01 h0=1e-3 leak=1e-8")
    c.set("V1.cmd", cmd)
    z = min(max(cmd, -1.0), 1.0) * 0.01
    area = 5e-5 * min(max((z - 1e-3) / (0.01 - 1e-3), 0.0), 1.0) + 1e-8
    assert c["V1.spool"] == pytest.approx(z, rel=ROUND, abs=1e-18)
    assert c["V1.A"] == pytest.approx(area, rel=ROUND)
    assert c["V1.Q"] == pytest.approx(orifice_q(5e6, area), rel=ROUND)


def test_varorifice_table_and_lag() -> None:
    """Area table (travel -> area, linear interpolation) and the first-order spool lag.

    Hand: table [0:0, 4 mm:1e-5, 10 mm:5e-5]; z = 7 mm -> 1e-5 + 0.5*4e-5 = 3e-5 m^2.
    With tau = 10 ms, after a step to cmd 0.7 the spool is z(t) = 7 mm (1 - exp(-t/tau)); at
    t = 0.1 s, 1 - exp(-10) = 0.99995 -> z = 6.99968 mm, area 2.99968e-5. SDIRK2 at h = 1 ms
    multiplies the remaining deviation by its stability function R(-h/tau) = R(-0.1) = 0.904800
    per step (gamma = 2 - sqrt(2)) instead of exp(-0.1) = 0.904837: after 100 steps the
    deviation (e^-10 = 4.5e-5 of z) is 0.4 % off, 2e-7 of z. Tolerance 1e-6 on z and area.
    """
    c = algebraic("tank T", "tank S p=5e6",
                  "varorifice V1 in=S out=T stroke=0.01 table=[0:0, 0.004:1e-5, 0.01:5e-5] "
                  "tau=0.01")
    c.set("V1.cmd", 0.7)
    c.step(1e-3, 100)
    z = 7e-3 * (1 - math.exp(-10.0))
    assert c["V1.spool"] == pytest.approx(z, rel=1e-6)
    area = 1e-5 + (z - 4e-3) / 6e-3 * 4e-5
    assert c["V1.A"] == pytest.approx(area, rel=1e-6)
    assert c["V1.Q"] == pytest.approx(turbulent_q(5e6, area), rel=1e-6)


def test_bulk_modulus_table_matches_the_formula() -> None:
    """The engine's modulus with entrained air is the slope dp/dphi of its tabulated pressure
    over the volume potential (docs/numerics.md: quintic segments between ends at 1/16 octave
    of absolute pressure, matching P, E and dE/dphi there). Against the formula of
    parameters.md, written here:
    E = El [1 + a (pa/P)^(1/n)] / [1 + a pa^(1/n) El / (n P^((n+1)/n))], P = pa + p, over
    -pa + 1 Pa .. 1 GPa: relative error of E below 1e-6 (the quintic Hermite's slope error is
    ~ w^5 times the sixth derivative, w = ln(1 + 1/16) = 0.06 in the log of P: ~1e-8 times a
    shape factor of order 1-10), and of dE/dp below 1e-4 (the quintic's second derivative,
    one order less accurate). Measured: 8e-9 and 2e-6 at most. Also the alpha = 0 vapour
    model: E = beta above pvap,
    beta ((p + pa)/(pvap + pa))^8 below, 0 at vacuum."""
    c = excahyd.Circuit("excahyd 1; fluid alpha=0.005 beta=1.6e9 n=1.4; tank T; "
                        "node A V=1e-3; orifice O in=A out=T area=1e-6")
    pa, a, n, el = 101325.0, 0.005, 1.4, 1.6e9

    def formula(p: float) -> float:
        big_p = pa + p
        return el * (1 + a * (pa / big_p) ** (1 / n)) / (
            1 + a * pa ** (1 / n) * el / (n * big_p ** ((n + 1) / n)))

    for p in np.concatenate([-pa + np.geomspace(1.0, pa, 400), np.geomspace(1.0, 1e9, 800)]):
        e, de = c.bulk_modulus(p)
        assert e == pytest.approx(formula(p), rel=1e-6)
        h = 1e-4 * (pa + p)
        num = (formula(p + h) - formula(p - h)) / (2 * h)
        assert de == pytest.approx(num, rel=1e-4, abs=1e-9)
    v = excahyd.Circuit("excahyd 1; fluid alpha=0 beta=1.5e9 pvap=-0.09e6; tank T; "
                        "node A V=1e-3; orifice O in=A out=T area=1e-6")
    assert v.bulk_modulus(1e6)[0] == 1.5e9
    assert v.bulk_modulus(-0.09e6)[0] == 1.5e9
    u = (-0.095e6 + pa) / (-0.09e6 + pa)
    assert v.bulk_modulus(-0.095e6)[0] == pytest.approx(1.5e9 * u**8, rel=1e-12)
    assert v.bulk_modulus(-pa)[0] == 0.0
