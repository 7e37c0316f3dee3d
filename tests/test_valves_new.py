"""Physics tests of the pressure-reducing, counterbalance and 4/3 directional valves
(csrc/elements/pressure.c, csrc/elements/directional.c).

Every expected number is derived by hand from the element's documented equations (its doc
string in docs/netlist.md); the derivation sits next to each assertion. Units SI. Between tanks
the flows are algebraic and read at the initial state: the engine evaluates the same closed
form as the hand formula, so those tolerances are round-off (1e-12 relative). Steady states
are reached by stepping for many time constants tau = C/G (node capacitance V/beta over the
conductance dQ/dp that drains it); their tolerance covers the Newton tolerance (1 Pa +
1e-6 |p| per iterate at the default rtol) and the exp(-t/tau) remainder.
"""

from __future__ import annotations

import excahyd
import pytest
from excahyd.energy import energy_balance
from helpers import RHO as RHO_
from helpers import (
    algebraic,
    bisect,
    circuit,
    series_area,
    slider_rig_xml,
    sramp_linear,
    turbulent_q,
)

ROUND = 1e-12  # relative tolerance of closed-form comparisons: round-off only


# ============================================================================================
# 1. Pressure-reducing valve
# ============================================================================================
PS = 10e6  # Pa, supply (a tank: at most 10 MPa)
PSET, PRANGE, BAND, PRANGE_T, W = 5e6, 0.5e6, 0.2e6, 0.5e6, 0.05  # Pa, Pa, Pa, Pa, -
AMAX_R = 2e-5  # m^2
REDUCING = (f"pset={PSET!r} prange={PRANGE!r} band={BAND!r} prange_T={PRANGE_T!r} "
            f"amax={AMAX_R!r} smooth={W!r}")


def area_pa(pc: float) -> float:
    """P -> A area at controlled pressure pc: amax sramp((pset - pc)/prange), m^2 (middle
    part of the ramp, asserted by sramp_linear, or exactly 0 / amax outside it)."""
    return AMAX_R * sramp_linear((PSET - pc) / PRANGE, W)


def area_at(pc: float) -> float:
    """A -> T area: amax_T sramp((pc - pset - band)/prange_T), amax_T = amax by default."""
    return AMAX_R * sramp_linear((pc - PSET - BAND) / PRANGE_T, W)


@pytest.mark.parametrize("pa", [0.0, 4.0e6, 4.5e6, 4.75e6, 4.9e6, 5.0e6, 5.1e6, 5.45e6, 8e6])
def test_reducing_area_law(pa: float) -> None:
    """Secondary A a tank at pa, supply 10 MPa, tank T at 0 (3-way).

    Hand: P -> A fully open (2e-5 m^2) for pa <= pset - prange = 4.5 MPa, half open at
    pa = 4.75 MPa (u = 0.5: sramp (0.5 - 0.025)/0.95 = 0.5), shut from 5 MPa; A -> T shut up
    to pset + band = 5.2 MPa, half open at 5.45 MPa, fully open above 5.7 MPa. Each flow by the
    orifice law (all drops >= 2 MPa: turbulent). Round-off tolerance.
    """
    c = algebraic("tank T", f"tank S p={PS!r}", f"tank A p={pa!r}",
                  f"reducing R1 P=S A=A T=T {REDUCING}")
    assert c["R1.pc"] == pa
    assert c["R1.Q"] == pytest.approx(turbulent_q(PS - pa, area_pa(pa)), rel=ROUND, abs=1e-15)
    assert c["R1.QT"] == pytest.approx(turbulent_q(pa, area_at(pa)), rel=ROUND, abs=1e-15)
    assert c["R1.open"] == pytest.approx(area_pa(pa) / AMAX_R, rel=ROUND, abs=1e-15)
    if pa >= PSET:
        assert c["R1.Q"] == 0.0
    if pa <= PSET + BAND:
        assert c["R1.QT"] == 0.0
    if pa == 4.75e6:
        assert c["R1.open"] == pytest.approx(0.5, rel=ROUND)


def test_reducing_settles_on_the_load_flow() -> None:
    """2-way valve feeding a load orifice: the secondary settles where P -> A passes what
    the load orifice drains.

    Hand: Cd A_PA(p) sqrt(2 (10e6 - p)/rho) = Cd 1e-5 sqrt(2 p/rho), i.e.
    A_PA(p) = 1e-5 sqrt(p/(10e6 - p)) ~ 9.5e-6 m^2 near 4.76 MPa: r = 0.477 of amax (linear
    middle), p ~ pset - prange (0.477*0.95 + 0.025) = 4.761 MPa. Solved by bisection on
    the linear middle [pset - 0.95 prange, pset - 0.05 prange]. Time: node A C = 1e-4/1.5e9 = 6.7e-14 m^3/Pa, G = dQ_PA/dp = Q/A_PA
    amax/(0.95 prange) = 3.7e-9 m^3/(s Pa): tau = 1.8e-5 s; filling to 5 MPa at 1.9e-3 m^3/s
    takes 2e-7 s. 50 ms is > 1000 tau. Tolerance 1e-6 relative (Newton).
    """
    c = circuit("fluid alpha=0", "tank T", f"tank S p={PS!r}", "node A V=1e-4",
                f"reducing R1 P=S A=A {REDUCING}", "orifice OL in=A out=T area=1e-5")
    p_hand = bisect(lambda p: turbulent_q(PS - p, area_pa(p)) - turbulent_q(p, 1e-5),
                    PSET - (1 - W) * PRANGE, PSET - W * PRANGE)
    assert 4.75e6 < p_hand < 4.77e6  # the estimate above
    c.step(1e-3, 50)
    assert c["A.p"] == pytest.approx(p_hand, rel=1e-6)
    assert c["R1.Q"] == pytest.approx(turbulent_q(p_hand, 1e-5), rel=1e-6)
    assert c["OL.Q"] == pytest.approx(c["R1.Q"], rel=1e-6)
    assert c["R1.QT"] == 0.0


def test_reducing_relieves_a_load_that_pushes_back() -> None:
    """3-way valve whose secondary is pushed by a 10 MPa source through a 2 mm^2 orifice: P ->
    A shuts and A -> T relieves the pushed-in flow, holding p_A inside the relieving range
    (pset + band, pset + band + prange_T) = (5.2, 5.7) MPa; the 2-way valve cannot, and its
    secondary rises to the source pressure with P -> A shut (no flow back into the supply).

    Hand (3-way): Cd 2e-6 sqrt(2 (10e6 - p)/rho) = Cd A_AT(p) sqrt(2 p/rho): A_AT ~ 2e-6
    sqrt(4.74/5.26) = 1.90e-6 m^2, r = 0.095, p ~ 5.2 + 0.5 (0.095*0.95 + 0.025) = 5.258 MPa;
    bisection on the linear middle of the ramp (5.225, 5.675) MPa. Time: C = 6.7e-14, G = dQ_AT/dp ~ Q/A_AT amax/(0.95 prange_T)
    = 4.3e-9: tau ~ 1.6e-5 s; 50 ms suffices. Tolerance 1e-6.
    2-way: the only flows into A are the push orifice and P -> A; P -> A is exactly shut above
    pset (leak = 0), so A fills to 10 MPa (C = 6.7e-14; the push orifice's conductance
    Q/(2 dp) grows as dp -> 0 until the laminar region below pt = 21 kPa (A = 2e-6) caps it at
    1.25 Qt/pt = 1.25*0.62*2e-6*6.98/21.2e3 = 5.1e-10: tau = 1.3e-4 s); 0.2 s is > 1000
    tau: p_A = 10 MPa to 1e-6.
    """
    c = circuit("fluid alpha=0", "tank T", f"tank S p={PS!r}", "tank X p=10e6",
                "node A V=1e-4", f"reducing R1 P=S A=A T=T {REDUCING}",
                "orifice OX in=X out=A area=2e-6")
    p_hand = bisect(lambda p: turbulent_q(10e6 - p, 2e-6) - turbulent_q(p, area_at(p)),
                    PSET + BAND + W * PRANGE_T, PSET + BAND + (1 - W) * PRANGE_T)
    assert 5.25e6 < p_hand < 5.27e6  # the estimate above
    c.step(1e-3, 50)
    assert c["A.p"] == pytest.approx(p_hand, rel=1e-6)
    assert PSET + BAND < c["A.p"] < PSET + BAND + PRANGE_T
    assert c["R1.Q"] == 0.0
    assert c["R1.QT"] == pytest.approx(c["OX.Q"], rel=1e-6)
    two = circuit("fluid alpha=0", "tank T", f"tank S p={PS!r}", "tank X p=10e6",
                  "node A V=1e-4", f"reducing R1 P=S A=A pset={PSET!r} amax={AMAX_R!r}",
                  "orifice OX in=X out=A area=2e-6")
    two.step(1e-3, 200)
    assert two["A.p"] == pytest.approx(10e6, rel=1e-6)
    assert two["R1.Q"] == 0.0


# ============================================================================================
# 2. Counterbalance valve
# ============================================================================================
CB_PSET, CB_PRANGE, CB_RATIO, CB_AMAX, CB_W = 8e6, 1e6, 4.5, 1e-5, 0.05  # Pa, Pa, -, m^2, -
CB_CK_AMAX = 3e-5  # m^2
CB = (f"pset={CB_PSET!r} prange={CB_PRANGE!r} ratio={CB_RATIO!r} amax={CB_AMAX!r} "
      f"ck_amax={CB_CK_AMAX!r} smooth={CB_W!r}")


def cb_between(p_load: float, p_valve: float, p_pilot: float | None) -> excahyd.Circuit:
    """Counterbalance CB1 between tanks: load L, valve side V, pilot X (or none)."""
    pilot = [] if p_pilot is None else [f"tank X p={p_pilot!r}"]
    return algebraic("tank T", f"tank L p={p_load!r}", f"tank V p={p_valve!r}", *pilot,
                     f"counterbalance CB1 load=L valve=V {'pilot=X ' if pilot else ''}{CB}")


def cb_relief_q(p_load: float, p_valve: float, po: float) -> float:
    """Hand flow valve -> load through the poppet (negative: lowering) at opening pressure po:
    -Q(p_load - p_valve, amax sramp((po - pset)/prange))."""
    return -turbulent_q(p_load - p_valve,
                        CB_AMAX * sramp_linear((po - CB_PSET) / CB_PRANGE, CB_W))


@pytest.mark.parametrize("p_load", [3e6, 7.9e6, 8e6, 8.25e6, 8.5e6, 8.75e6, 9.5e6])
def test_counterbalance_holds_up_to_pset_without_pilot(p_load: float) -> None:
    """No pilot: the load is held (Q = 0 exactly, leak 0) up to pset = 8 MPa, relieved above
    it by the relief law: half open at 8.5 MPa (u = 0.5), fully open from 9 MPa.

    Hand: po = p_load - p_valve = p_load; Q = -Cd amax sramp((po - pset)/prange) sqrt(2 p/rho).
    The same holds with a pilot port at 0 Pa. Round-off tolerance.
    """
    for pilot in (None, 0.0):
        c = cb_between(p_load, 0.0, pilot)
        q = cb_relief_q(p_load, 0.0, p_load)
        assert c["CB1.Q"] == pytest.approx(q, rel=ROUND, abs=1e-15)
        if p_load <= CB_PSET:
            assert c["CB1.Q"] == 0.0
        if p_load == 8.5e6:
            assert c["CB1.open"] == pytest.approx(0.5, rel=ROUND)


@pytest.mark.parametrize("p_pilot", [0.5e6, 1e6, 1.5e6])
def test_counterbalance_pilot_lowers_cracking_by_ratio(p_pilot: float) -> None:
    """The pilot lowers the load's cracking pressure by ratio p_pilot exactly (valve side at
    tank pressure): cracking at pset - 4.5 p_pilot (5.75, 3.5, 1.25 MPa).

    Hand: po = p_load + 4.5 p_pilot. 1 Pa below the cracking load: Q = 0 exactly; at
    cracking + prange/2: u = 0.5, half open; at cracking + 1.5 prange: fully open. Round-off.
    """
    crack = CB_PSET - CB_RATIO * p_pilot
    assert cb_between(crack - 1.0, 0.0, p_pilot)["CB1.Q"] == 0.0
    assert cb_between(crack, 0.0, p_pilot)["CB1.Q"] == 0.0  # sramp(0) = 0
    for frac in (0.5, 1.5):
        p = crack + frac * CB_PRANGE
        c = cb_between(p, 0.0, p_pilot)
        assert c["CB1.Q"] == pytest.approx(cb_relief_q(p, 0.0, p + CB_RATIO * p_pilot),
                                           rel=ROUND)
        assert c["CB1.open"] == pytest.approx(min(frac, 1.0), rel=ROUND)


def test_counterbalance_backpressure_adds_one_plus_ratio() -> None:
    """Backpressure at the valve port raises the opening by (1 + ratio) p_valve.

    Hand: p_valve = 0.5 MPa, p_pilot = 1.5 MPa: po = (p_load - 0.5) + 4.5 (1.5 - 0.5) MPa,
    cracking at p_load = 8 + 0.5 - 4.5 = 4 MPa = (pset - ratio p_pilot) + (1 + ratio) p_valve
    = 1.25 + 2.75. Half open at 4.5 MPa: Q = -Cd amax/2 sqrt(2*4e6/rho). Round-off tolerance.
    """
    assert cb_between(4e6 - 1.0, 0.5e6, 1.5e6)["CB1.Q"] == 0.0
    c = cb_between(4.5e6, 0.5e6, 1.5e6)
    assert c["CB1.open"] == pytest.approx(0.5, rel=ROUND)
    assert c["CB1.Q"] == pytest.approx(-turbulent_q(4e6, CB_AMAX / 2), rel=ROUND)


@pytest.mark.parametrize(("p_valve", "r"), [(1.1e6, 0.0), (1.17e6, 0.0), (1.27e6, 0.5),
                                             (3e6, 1.0)])
def test_counterbalance_free_flow_through_the_check(p_valve: float, r: float) -> None:
    """Free flow valve -> load through the check: ck_amax sramp((p_valve - p_load - 0.17e6)/
    0.2e6) (corner width 0.1, as `check`), the poppet shut (po = p_load - p_valve < 0).

    Hand: load 1 MPa; p_valve = 1.27 MPa: u = 0.5 -> sramp (0.5 - 0.05)/0.9 = 0.5; 3 MPa:
    fully open, Q = Cd 3e-5 sqrt(2*2e6/rho). Round-off tolerance.
    """
    c = cb_between(1e6, p_valve, 0.0)
    area = CB_CK_AMAX * sramp_linear(r, 0.1) if r > 0 else 0.0
    assert c["CB1.Q"] == pytest.approx(turbulent_q(p_valve - 1e6, area), rel=ROUND, abs=1e-15)
    assert c["CB1.open"] == 0.0


def test_counterbalance_meters_a_pushed_load_with_pilot_node() -> None:
    """A load chamber fed 1e-4 m^3/s (a load lowering onto it) settles where the poppet, with
    a pilot line at 1 MPa (a node joined to a 1 MPa tank, so its pressure is a state of the
    Jacobian), passes that flow to the tank.

    Hand: po = p + 4.5 MPa; Q = Cd amax sramp((p + 4.5e6 - 8e6)/1e6) sqrt(2p/rho) = 1e-4:
    at p ~ 3.69 MPa, sqrt(2p/rho) = 92.1, A = 1.75e-6 m^2, r = 0.175: p ~ 3.5 + 1 (0.175*0.95
    + 0.025) = 3.691 MPa; bisection on the linear middle (3.55, 4.45) MPa. The flow comes from a pump (D = 2*pi*1e-6
    m^3/rev at 100 rad/s: Qi = 1e-4, etav 1: no leakage). Time: node L C = 1e-3/1.5e9 =
    6.7e-13, G = Q/A amax/(0.95 prange) ~ 6.0e-10 (+ Q/(2p) = 1.4e-11): tau = 1.1e-3 s; filling
    to 3.7 MPa at 1e-4 m^3/s takes 0.025 s. 0.3 s leaves exp(-250). Tolerance 1e-6.
    """
    c = circuit("fluid alpha=0", "tank T", "tank S p=1e6", "node L V=1e-3", "node X V=1e-5",
                "orifice OX in=S out=X area=1e-6",
                "pump H1 in=T out=L D=6.283185307179586e-06 speed=100 etav=1",
                f"counterbalance CB1 load=L valve=T pilot=X {CB}")
    q = 6.283185307179586e-06 * 100 / (2 * 3.141592653589793)

    def area(p: float) -> float:
        return CB_AMAX * sramp_linear((p + CB_RATIO * 1e6 - CB_PSET) / CB_PRANGE, CB_W)

    p_hand = bisect(lambda p: turbulent_q(p, area(p)) - q, 3.55e6, 4.45e6)
    assert 3.68e6 < p_hand < 3.70e6
    c.step(1e-3, 300)
    assert c["X.p"] == pytest.approx(1e6, rel=1e-9)
    assert c["L.p"] == pytest.approx(p_hand, rel=1e-6)
    assert c["CB1.Q"] == pytest.approx(-q, rel=1e-6)
    b = energy_balance(c.signals(), c)
    assert b.losses["CB1"] > 0
    assert abs(b.residual) <= 1e-9 * b.pump_work


@pytest.mark.parametrize(("stmt", "message"), [
    ("reducing R1 P=S A=S pset=5e6 amax=1e-5", "parameter 'A': port 'A' is the node of port 'P'"),
    ("reducing R1 P=S A=A T=A pset=5e6 amax=1e-5", "port 'T' is the node of port 'A'"),
    ("reducing R1 P=S A=A pset=5e6 amax=1e-5 amax_T=1e-5", "2-way valve .no T port. has no"),
    ("reducing R1 P=S A=A amax=1e-5", "pset"),
    ("counterbalance CB1 load=A valve=A pset=8e6 amax=1e-5", "port 'valve' is the node of"),
    ("counterbalance CB1 load=A valve=S pset=8e6 amax=1e-5 ratio=-1", "ratio"),
    ("regen RG1 rod=A cap=A pcut=3e6 amax=1e-5", "port 'cap' is the node of port 'rod'"),
    ("regen RG1 rod=A cap=S amax=1e-5", "pcut"),
])
def test_pressure_valves_reject_bad_input(stmt: str, message: str) -> None:
    """The engine names the element and parameter of what it refuses."""
    with pytest.raises(excahyd.NetlistError, match=message):
        circuit("tank T", "tank S p=1e6", "node A V=1e-4", stmt)


# ============================================================================================
# 3. 4/3 directional valve
# ============================================================================================
PP, PA_, PB_ = 9e6, 4e6, 3e6  # Pa: supply, work ports (tanks), return T at 0
AC, CLOSE = 1.5e-4, 1.5e-3  # m^2, m: neutral-path area and closing travel (defaults)
CENTRE_PATHS = {0: (), 1: ("P", "A", "B"), 2: ("P",), 3: ("A", "B")}  # ports joined to T


def valve43_between_tanks(extra: str = "") -> excahyd.Circuit:
    """valve43 V1 (no spool lag) with P, A, B, T tanks at PP, PA_, PB_, 0."""
    return algebraic("tank T", f"tank P p={PP!r}", f"tank A p={PA_!r}", f"tank B p={PB_!r}",
                     f"valve43 V1 P=P T=T A=A B=B tau=0 {extra}")


@pytest.mark.parametrize("centre", [0, 1, 2, 3])
@pytest.mark.parametrize("z", [0.0, 0.375e-3, -0.75e-3, 1.2e-3, -1.5e-3])
def test_valve43_neutral_paths(centre: int, z: float) -> None:
    """Each centre's neutral paths to T: area amax_centre (1 - |z|/close_centre), closed from
    |z| = 1.5 mm; the metering edges stay shut for |z| < 1 mm (overlaps h0 = 1.5 mm for
    P->A/P->B, 1 mm for A->T/B->T, defaults), so at these points only neutral paths flow
    (at 1.2 mm B->T has opened too: (1.2 - 1)/9 of 2e-4 m^2 = 4.44e-6 m^2; at -1.5 mm A->T:
    0.5/9 of 2e-4 m^2).

    Hand, z = 0: tandem P->T Q = Cd 1.5e-4 sqrt(2*9e6/rho) = 0.62*1.5e-4*143.8 =
    1.3378e-2 m^3/s, QA = QB = 0; float: QP = 0 (P blocked), QA = -Cd 1.5e-4 sqrt(2*4e6/rho),
    QB = -Cd 1.5e-4 sqrt(2*3e6/rho); open: all three; closed: none. Round-off tolerance.
    """
    c = valve43_between_tanks(f"centre={centre}" + (" amax_centre=1.5e-4" if centre else ""))
    c.set("V1.cmd", z / 0.01)
    ac = AC * max(1.0 - abs(z) / CLOSE, 0.0)
    on = CENTRE_PATHS[centre]
    q = {k: turbulent_q(p, ac) if k in on else 0.0 for k, p in (("P", PP), ("A", PA_),
                                                                 ("B", PB_))}
    q_bt = turbulent_q(PB_, 2e-4 * max(z - 1e-3, 0.0) / 9e-3)
    q_at = turbulent_q(PA_, 2e-4 * max(-z - 1e-3, 0.0) / 9e-3)
    assert c["V1.QP"] == pytest.approx(q["P"], rel=ROUND, abs=1e-15)
    assert c["V1.QA"] == pytest.approx(-q["A"] - q_at, rel=ROUND, abs=1e-15)
    assert c["V1.QB"] == pytest.approx(-q["B"] - q_bt, rel=ROUND, abs=1e-15)
    assert c["V1.Qc"] == pytest.approx(q["P"] + q["A"] + q["B"], rel=ROUND, abs=1e-15)
    if centre == 3:
        assert c["V1.QP"] == 0.0
    if centre in (0, 2) and z > -1e-3:
        assert c["V1.QA"] == 0.0
    if centre == 2 and z == 0.0:
        assert c["V1.QP"] == pytest.approx(1.3378e-2, rel=1e-4)


Z43 = [-0.01, -0.006, -0.0025, -0.0015, 0.0015, 0.0018, 0.0025, 0.006, 0.01]


@pytest.mark.parametrize("z", Z43)
def test_valve43_edges_as_section(z: float) -> None:
    """Beyond the neutral paths (|z| >= close_centre) the edges are section's: with check=1
    the same series load check, so QA, QB, QP equal a section's with the same edges (C = D =
    T, bypass area 0) exactly; without a check, P->A at full travel is the bare edge.

    Hand (check=0, z = 10 mm): QA = Cd 1.2e-4 sqrt(2*5e6/rho) = 7.977e-3 m^3/s, QB =
    -Cd 2e-4 sqrt(2*3e6/rho) (B->T full), QP = QA. Round-off tolerance.
    """
    edges = "amax_PA=1.2e-4 amax_PB=1e-4 amax_AT=2e-4 amax_BT=1.6e-4 h0_PB=2e-3 h0_BT=0.5e-3"
    v = valve43_between_tanks(f"centre=1 check=1 chk_amax=3e-4 {edges}")
    s = algebraic("tank T", f"tank P p={PP!r}", f"tank A p={PA_!r}", f"tank B p={PB_!r}",
                  f"section P1 P=P T=T A=A B=B C=T D=T tau=0 amax_CD=0 chk_amax=3e-4 {edges}")
    v.set("V1.cmd", z / 0.01)
    s.set("P1.cmd", z / 0.01)
    for k in ("QA", "QB", "QP"):
        assert v[f"V1.{k}"] == s[f"P1.{k}"]
    assert v["V1.Qc"] == 0.0
    assert v["V1.spool"] == pytest.approx(z, rel=ROUND)
    if z == 0.01:
        bare = valve43_between_tanks("centre=0")
        bare.set("V1.cmd", 1.0)
        qa = turbulent_q(PP - PA_, 1.2e-4)
        assert qa == pytest.approx(7.977e-3, rel=1e-3)
        assert bare["V1.QA"] == pytest.approx(qa, rel=ROUND)
        assert bare["V1.QP"] == pytest.approx(qa, rel=ROUND)
        assert bare["V1.QB"] == pytest.approx(-turbulent_q(PB_, 2e-4), rel=ROUND)
        assert v["V1.QA"] < qa  # the load check in series takes its share


@pytest.mark.parametrize(("extra", "message"), [
    ("centre=1.5", "parameter 'centre': 1.5 is not an integer"),
    ("centre=4", "centre"),
    ("centre=0 amax_centre=1e-4", "closed centre .centre=0. has no neutral paths"),
    ("chk_amax=1e-4", "no load check .give check=1."),
    ("h0_AT=0.02", "overlap 0.02 m must be below the stroke"),
    ("drive=T", "'T' is not a cylinder or motor"),
])
def test_valve43_rejects_bad_input(extra: str, message: str) -> None:
    with pytest.raises(excahyd.NetlistError, match=message):
        valve43_between_tanks(extra)


G = 9.81
MASS = 200.0
AA = 3.141592653589793 / 4 * 0.1**2  # 7.854e-3 m^2
AB = AA - 3.141592653589793 / 4 * 0.05**2  # 5.890e-3 m^2
QI = 20e-6 * 157.08 / (2 * 3.141592653589793)  # pump flow, 5.0e-4 m^3/s
KLEAK = 0.05 * QI / 16e6  # pump leakage, m^3/(s Pa)
RIG = slider_rig_xml(
    "excahyd 1; fluid alpha=0 beta=1.5e9; tank T; node P V=1e-3; node A V=5e-4; node B V=5e-4;"
    " pump H1 in=T out=P D=20e-6 speed=157.08 etav=0.95 prated=16e6;"
    " relief KP1 in=P out=T pcrack=15e6 pfull=16.5e6 amax=2e-5;"
    " valve43 V1 P=P T=T A=A B=B centre=2 close_centre=3e-3 tau=0.02 drive=lift;"
    " cylinder lift A=A B=B bore=0.1 rod=0.05 stroke=0.8 Lmin=1.0 VdA=0 VdB=0 Fpre=0 fc=0 b=0",
    mass=200, lmin=1.0, stroke=0.8, x0=0.2, model="valve43_rig", sensor=False)


def test_valve43_spool_drives_a_cylinder_from_mujoco_ctrl() -> None:
    """drive=lift makes V1.cmd the command of lift's ctrl; in MuJoCo the tandem centre holds
    the load and ctrl 1 lifts it at the pump's flow over the cap area.

    Hand: ctrl 0 after equilibrate (rod side at tank pressure): A and B blocked, leak = 0: the
    mass holds while the pump unloads P->T. P->T closes by 3 mm of travel, after P->A opens
    at 1.5 mm, so the pump never dead-heads on the way (a closed centre would charge P to the
    relief's 15 MPa and throw the unfrictioned mass off its oil column when the spool opens).
    ctrl 1 (spool open after 20 tau of
    20 ms): P->A at full area 1.2e-4 m^2 passes the pump flow with a drop of rho/2 (Q/(Cd
    1.2e-4))^2 = 19.6 kPa, far under the relief's 15 MPa, so v = (Qi - kleak p_P)/AA with
    pB = rho/2 (AB v/(Cd 2e-4))^2 (B->T full), pA = (m g + pB AB)/AA, p_P = pA + the P->A
    drop: v = 0.06361 m/s (leakage 8e-4 of Qi). The speed is taken over 0.5 s after 1 s:
    the mass rings on its oil column after the start (w_h ~ 400 rad/s, damped by the
    integrators alone, as tests/c/throttle_checks.py's rig: qvel still varies by 1 % of v
    at 1 s), which moves it by a few um against 32 mm of travel: tolerance 1e-3 (the
    window means seen vary by 1e-4).
    """
    import mujoco

    net = RIG.split('value="')[1].split('"')[0]
    c = excahyd.Circuit(net)
    assert c.reference("V1", "drive") == "lift"
    assert c.actuator_info("lift").command_input == "V1.cmd"
    m = mujoco.MjModel.from_xml_string(RIG)
    d = mujoco.MjData(m)

    def run(ctrl: float, seconds: float) -> None:
        d.ctrl[0] = ctrl
        for _ in range(round(seconds / m.opt.timestep)):
            mujoco.mj_step(m, d)

    excahyd.equilibrate(m, d, p_low=0.0)
    x0 = d.qpos[0]
    run(0.0, 0.5)
    assert abs(d.qpos[0] - x0) < 1e-6
    run(1.0, 1.0)
    xa = d.qpos[0]
    run(1.0, 0.5)
    v = (d.qpos[0] - xa) / 0.5
    v_hand = QI / AA
    for _ in range(20):  # fixed point of the leakage correction (converges at once)
        pb = RHO_ / 2 * (AB * v_hand / (0.62 * 2e-4)) ** 2
        pa = (MASS * G + pb * AB) / AA
        pp = pa + RHO_ / 2 * (AA * v_hand / (0.62 * 1.2e-4)) ** 2
        v_hand = (QI - KLEAK * pp) / AA
    assert v_hand == pytest.approx(0.06361, rel=1e-4)
    assert v == pytest.approx(v_hand, rel=1e-3)
    assert excahyd.read_signals(m, d)["V1.spool"] == pytest.approx(0.01, rel=1e-8)


# ============================================================================================
# 4. Regeneration valve
# ============================================================================================
RG = "pcut=3e6 prange=1e6 amax=1e-4"  # ck_amax 3e-4, ck_pcrack 0.1 MPa, ck_prange 0.2 MPa


def regen_between(p_rod: float, p_cap: float, p_pilot: float | None,
                  params: str = RG) -> excahyd.Circuit:
    pilot = [] if p_pilot is None else [f"tank X p={p_pilot!r}"]
    return algebraic("tank T", f"tank R p={p_rod!r}", f"tank C p={p_cap!r}", *pilot,
                     f"regen RG1 rod=R cap=C {'pilot=X ' if pilot else ''}{params}")


@pytest.mark.parametrize(("p_pilot", "frac"), [(0.0, 1.0), (2.9e6, 1.0), (3.5e6, 0.5),
                                                (4.0e6, 0.0), (8e6, 0.0)])
def test_regen_selector_cuts_under_load(p_pilot: float, frac: float) -> None:
    """Rod 6 MPa -> cap 4 MPa (dp 2 MPa: check fully open, >> 0.3 MPa) through amax A_sel in
    series with the check's 3e-4 m^2; the selector A_sel = amax sramp((pcut + prange -
    p_pilot)/prange) is open below pcut = 3 MPa, half at 3.5 MPa, shut from 4 MPa.

    Hand, open: series(1e-4, 3e-4) = 3e-8/sqrt(1e-7) = 9.487e-5 m^2, Q = 0.62*9.487e-5
    sqrt(4e6/870) = 3.988e-3 m^3/s. Round-off tolerance; shut: Q = 0 exactly.
    """
    c = regen_between(6e6, 4e6, p_pilot)
    a_sel = 1e-4 * sramp_linear(frac, 0.05) if frac > 0 else 0.0
    q = turbulent_q(2e6, series_area(a_sel, 3e-4)) if a_sel > 0 else 0.0
    assert c["RG1.Q"] == pytest.approx(q, rel=ROUND, abs=1e-15)
    assert c["RG1.open"] == pytest.approx(frac, rel=ROUND)
    if frac == 1.0:
        assert q == pytest.approx(3.988e-3, rel=1e-3)
    if frac == 0.0:
        assert c["RG1.Q"] == 0.0


def test_regen_check_and_default_pilot() -> None:
    """The check passes rod -> cap only: cap above rod, or dp below ck_pcrack = 0.1 MPa, gives
    Q = 0 exactly; dp = 0.2 MPa opens it half (u = 0.5: sramp with corners 0.1 (0.5 - 0.05)/
    0.9 = 0.5): series(1e-4, 1.5e-4). Without pilot the selector senses the cap line: cap at
    4 MPa >= pcut + prange = 4 MPa shuts it; with pcut = 5 MPa it is open. Round-off.
    """
    assert regen_between(4e6, 6e6, 0.0)["RG1.Q"] == 0.0
    assert regen_between(4.05e6, 4e6, 0.0, RG.replace("pcut=3e6", "pcut=5e6"))["RG1.Q"] == 0.0
    c = regen_between(1.2e6, 1e6, 0.0)
    assert c["RG1.Q"] == pytest.approx(turbulent_q(0.2e6, series_area(1e-4, 1.5e-4)),
                                       rel=ROUND)
    assert regen_between(6e6, 4e6, None)["RG1.Q"] == 0.0
    c = regen_between(6e6, 4e6, None, RG.replace("pcut=3e6", "pcut=5e6"))
    assert c["RG1.Q"] == pytest.approx(turbulent_q(2e6, series_area(1e-4, 3e-4)), rel=ROUND)


def test_regen_feeds_the_rod_oil_to_the_cap() -> None:
    """A cylinder extending at v = 0.05 m/s with its rod line closed but for the regeneration
    valve: the rod's AB v = 2.945e-4 m^3/s goes to the cap, the supply (a 5 MPa tank through a
    1e-5 m^2 orifice) adds only (AA - AB) v = 9.82e-5 m^3/s, as a differential cylinder.

    Hand: p_S - p_A = rho/2 ((AA - AB) v/(Cd 1e-5))^2 = 435*15.84^2 = 0.1091 MPa; regen area
    series(1e-5, 3e-4) = 9.9944e-6 m^2 (selector open: pilot at 0; check open: the drop
    below >> 0.3 MPa): p_B - p_A = rho/2 (AB v/(Cd 9.9944e-6))^2 = 435*47.53^2 = 0.983 MPa.
    Time: node B C = VB/beta = (5e-5 + AB*0.6)/1.5e9 = 2.4e-12, G = Q/(2 dp) = 1.5e-10:
    tau = 0.016 s; node A: C = 1.1e-12, G = 4.5e-10 + 1.5e-10: 2e-3 s. 0.4 s is 25 tau of the
    slowest (exp(-25) = 1e-11). Tolerance 1e-6 (Newton). Energy: the supply tank's E (in the
    stored part) pays the losses and the cylinder's work: the books close to round-off.
    """
    aa = 3.141592653589793 / 4 * 0.1**2
    ab = aa - 3.141592653589793 / 4 * 0.05**2
    v = 0.05
    c = circuit("fluid alpha=0", "tank T", "tank S p=5e6", "tank X",
                "node A V=1e-5 p0=4.9e6", "node B V=1e-5 p0=5.9e6",
                "orifice OS in=S out=A area=1e-5",
                "cylinder C1 A=A B=B bore=0.1 rod=0.05 stroke=0.8 x0=0.2 VdA=5e-5 VdB=5e-5",
                "regen RG1 rod=B cap=A pilot=X pcut=3e6 amax=1e-5")
    c.set("C1.v", v)
    c.step(1e-3, 400)
    pa = 5e6 - RHO_ / 2 * ((aa - ab) * v / (0.62 * 1e-5)) ** 2
    pb = pa + RHO_ / 2 * (ab * v / (0.62 * series_area(1e-5, 3e-4))) ** 2
    assert 5e6 - pa == pytest.approx(0.1091e6, rel=1e-3)
    assert pb - pa == pytest.approx(0.983e6, rel=1e-3)
    assert c["A.p"] == pytest.approx(pa, rel=1e-6)
    assert c["B.p"] == pytest.approx(pb, rel=1e-6)
    assert c["RG1.Q"] == pytest.approx(ab * v, rel=1e-6)
    assert c["OS.Q"] == pytest.approx((aa - ab) * v, rel=1e-6)
    b = energy_balance(c.signals(), c)
    assert b.losses["RG1"] > 0
    assert abs(b.residual) <= 1e-9 * sum(b.losses.values())


@pytest.mark.parametrize("centre", [0, 1, 2, 3])
def test_valve43_energy_books_close(centre: int) -> None:
    """A pump feeds valve43 (each centre, load check on) driving a cylinder at a prescribed
    speed, its spool swept both ways: pump work = losses + actuator work + stored energy
    (tanks included) to round-off, as tests/test_conservation.py shows for the shipped types
    (tolerance 1e-9 of the pump work), and the valve dissipates (its E > 0)."""
    import math

    c = circuit("fluid alpha=0", "solver rtol=1e-9", "tank T", "node P V=1e-3",
                "node A V=1e-4", "node B V=1e-4",
                "pump H1 in=T out=P D=20e-6 speed=157.08",
                "relief KP1 in=P out=T pcrack=15e6 pfull=16.5e6 amax=2e-5",
                f"valve43 V1 P=P T=T A=A B=B centre={centre} check=1"
                + (" amax_centre=1e-4" if centre else ""),
                "cylinder C1 A=A B=B bore=0.1 rod=0.05 stroke=0.8 x0=0.4")
    for i in range(300):
        t = i * 1e-3
        c.set("V1.cmd", math.sin(2 * math.pi * 2 * t))
        c.set("C1.v", 0.02 * math.sin(2 * math.pi * 2 * t))
        c.step(1e-3)
    b = energy_balance(c.signals(), c)
    assert b.pump_work > 100.0
    assert b.losses["V1"] > 0
    assert abs(b.residual) <= 1e-9 * b.pump_work
