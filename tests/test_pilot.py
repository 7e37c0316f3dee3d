"""Physics tests of the pilot circuit: the joystick (pilot control unit,
csrc/elements/pressure.c), the hydraulically piloted section (csrc/elements/directional.c) and
the holding valve released by a pilot line (csrc/elements/valves.c).

Every expected number is derived by hand from the element's documented equations (its doc
string in docs/netlist.md); the derivation sits next to each assertion. Units SI. Steady states
are reached by stepping for many time constants; tolerances as stated at each assertion.
"""

from __future__ import annotations

import math

import excahyd
import pytest
from excahyd.energy import energy_balance
from helpers import algebraic, bisect, circuit, sramp_linear, transition_pressure, turbulent_q

ROUND = 1e-12  # relative tolerance of closed-form comparisons: round-off only

# ============================================================================================
# 1. Joystick
# ============================================================================================
PSUP = 4e6  # Pa, pilot supply (a tank)
DEAD, PSTART, PMAX = 0.1, 0.6e6, 2.5e6  # -, Pa, Pa: the defaults
JPRANGE, JBAND, JPRANGE_T, JAMAX, W = 0.2e6, 0.05e6, 0.2e6, 2e-6, 0.05  # the defaults
VENTED = -(JBAND + JPRANGE_T)  # Pa, setting of a vented outlet


def setting(cmd: float) -> float:
    """Documented characteristic: pstart + (pmax - pstart) (|cmd| - dead)/(1 - dead) beyond the
    dead band, vented inside it, Pa."""
    m = abs(cmd)
    return VENTED if m <= DEAD else PSTART + (PMAX - PSTART) * (m - DEAD) / (1 - DEAD)


def joystick_rig(cmd: float, *extra: str) -> excahyd.Circuit:
    c = circuit("fluid alpha=0", "tank T", f"tank S p={PSUP!r}", "node a V=1e-5",
                "node b V=1e-5", "joystick J P=S T=T a=a b=b", *extra)
    c.set("J.cmd", cmd)
    return c


@pytest.mark.parametrize("cmd", [0.0, 0.05, 0.1, 0.2, 0.55, 1.0, -0.3, -1.0])
def test_joystick_closed_chamber_reaches_the_setting(cmd: float) -> None:
    """Outlets into closed 10 cm^3 chambers: the active outlet fills to its setting, the other
    stays vented at 0.

    Hand (the characteristic): cmd 0.55 -> r = 0.45/0.9 = 0.5, 0.6 + 1.9*0.5 = 1.55 MPa; 0.2
    -> 0.811 MPa; 1.0 -> 2.5 MPa; inside the dead band (0, 0.05, 0.1) both vented.
    The chamber fills through P -> out until that path closes at the setting, from below; A ->
    T stays shut below setting + band, so p never exceeds the setting. The approach is slow at
    the end: the area closes quadratically in the smoothed corner (A = amax u^2/(2 w (1 - w)),
    u = (setting - p)/prange) and the flow through so small an area is laminar (Q ~ A^2 dp),
    so the remainder decays algebraically, not exponentially; after 0.1 s it is below 100 Pa
    here. Tolerance: setting - 2 kPa < p <= setting (0.1 % of the 1.9 MPa range).
    """
    c = joystick_rig(cmd)
    c.step(1e-3, 100)
    sa = setting(cmd) if cmd > 0 else VENTED
    sb = setting(cmd) if cmd < 0 else VENTED
    assert c["J.seta"] == pytest.approx(sa, rel=ROUND)
    assert c["J.setb"] == pytest.approx(sb, rel=ROUND)
    for out, s in (("a", sa), ("b", sb)):
        if s == VENTED:
            assert c[f"{out}.p"] == 0.0  # never filled: P -> out shut, out -> T open
        else:
            assert s - 2e3 < c[f"{out}.p"] <= s
    if cmd == 0.55:
        assert c["a.p"] == pytest.approx(1.55e6, abs=2e3)


def test_joystick_settles_on_a_load_orifice() -> None:
    """Outlet a (cmd 0.55, setting 1.55 MPa) drains through a 0.5 mm^2 orifice: p_a settles
    where P -> a passes the load flow.

    Hand: Cd A_Pa(p) sqrt(2 (4e6 - p)/rho) = Cd 5e-7 sqrt(2 p/rho), i.e. A_Pa = 5e-7
    sqrt(p/(4e6 - p)) = 3.89e-7 m^2 near 1.51 MPa: r = 0.1945 of amax, u = 0.1945*0.95 +
    0.025 = 0.210, p = 1.55e6 - 0.210*0.2e6 = 1.508 MPa (bisection on the ramp's linear middle).
    Both drops turbulent: pt(5e-7) = 85 kPa and pt(3.9e-7) = 109 kPa, far below 1.5 and 2.5 MPa. Time: C = 1e-5/1.5e9 =
    6.7e-15 m^3/Pa, G = Q/A_Pa amax/(0.95 prange) ~ 5e-10: tau ~ 1e-5 s. Tolerance 1e-6.
    """
    c = joystick_rig(0.55, "orifice OL in=a out=T area=5e-7")
    pset = setting(0.55)

    def area(p: float) -> float:
        return JAMAX * sramp_linear((pset - p) / JPRANGE, W)

    p_hand = bisect(lambda p: turbulent_q(PSUP - p, area(p)) - turbulent_q(p, 5e-7),
                    pset - (1 - W) * JPRANGE, pset - W * JPRANGE)
    assert 1.50e6 < p_hand < 1.515e6  # the estimate above
    assert transition_pressure(5e-7) < 0.2e6 and transition_pressure(area(p_hand)) < 0.2e6
    c.step(1e-3, 50)
    assert c["a.p"] == pytest.approx(p_hand, rel=1e-6)
    assert c["J.Qa"] == pytest.approx(turbulent_q(p_hand, 5e-7), rel=1e-6)
    assert c["J.QP"] == pytest.approx(c["OL.Q"], rel=1e-6)
    assert c["b.p"] == 0.0
    b = energy_balance(c.signals(), c)
    assert b.losses["J"] > 0


def test_joystick_vents_a_pushed_outlet_and_relieves_above_the_setting() -> None:
    """Outlet b vented (cmd 0.55 sets a only) and pushed from a 4 MPa tank through 0.2 mm^2:
    b -> T is fully open (vented setting -(band + prange_T) = -0.25 MPa, so the ramp is at 1
    for p_b >= 0), and p_b settles where 2e-7 and amax_T = 2e-6 m^2 in series pass the same
    flow: p_b = 4e6 / (1 + (2e-6/2e-7)^2) = 39.6 kPa (turbulent: Q = Cd A sqrt(2 dp/rho) on
    both: pt(2e-6) = 21 kPa and pt(2e-7) = 0.21 MPa lie below the drops 39.6 kPa and 3.96 MPa,
    asserted). Outlet a pushed the same way: P -> a shuts and a -> T relieves the pushed-in
    flow inside (setting + band, setting + band + prange_T) = (1.6, 1.8) MPa, where Cd 2e-7
    sqrt(2 (4e6 - p)/rho) = Cd A_aT(p) sqrt(2 p/rho) (bisection on the linear middle). Time: C
    = 6.7e-15 m^3/Pa against G > 1e-10 m^3/(s Pa): tau < 1e-4 s. Tolerance 1e-6 (Newton).
    """
    c = joystick_rig(0.55, "tank X p=4e6", "orifice OX in=X out=b area=2e-7",
                     "orifice OY in=X out=a area=2e-7")
    c.step(1e-3, 50)
    pb = 4e6 / (1 + (2e-6 / 2e-7) ** 2)
    assert transition_pressure(2e-6) < pb and transition_pressure(2e-7) < 4e6 - pb
    assert c["b.p"] == pytest.approx(pb, rel=1e-6)
    pset = setting(0.55)

    def area_t(p: float) -> float:
        return JAMAX * sramp_linear((p - pset - JBAND) / JPRANGE_T, W)

    p_hand = bisect(lambda p: turbulent_q(4e6 - p, 2e-7) - turbulent_q(p, area_t(p)),
                    pset + JBAND + W * JPRANGE_T, pset + JBAND + (1 - W) * JPRANGE_T)
    assert c["a.p"] == pytest.approx(p_hand, rel=1e-6)
    assert c["J.Qa"] == pytest.approx(-c["OY.Q"], rel=1e-6)  # all relieved to T


def test_joystick_table_characteristic() -> None:
    """table r -> p replaces pstart/pmax: table 0:1e6 1:3e6 at cmd -0.55 (r = 0.5) sets b to
    2 MPa (linear interpolation); tank outlets read the setting directly."""
    c = algebraic("tank T", f"tank S p={PSUP!r}", "tank a", "tank b",
                  "joystick J P=S T=T a=a b=b table=[0:1e6,1:3e6]")
    c.set("J.cmd", -0.55)
    c.step(1e-4, 1)
    assert c["J.setb"] == pytest.approx(2e6, rel=ROUND)
    assert c["J.seta"] == VENTED


@pytest.mark.parametrize(("stmt", "message"), [
    ("joystick J P=S T=T a=S b=b", "port 'a' is the node of port 'P'"),
    ("joystick J P=S T=T a=a b=a", "port 'b' is the node of port 'a'"),
    ("joystick J P=S T=T a=a b=b pstart=3e6 pmax=2e6", "parameter 'pmax'"),
    ("joystick J P=S T=T a=a b=b pmax=2e6 table=[0:1e6,1:2e6]", "not both"),
    ("joystick J P=S T=T a=a b=b table=[0:-1e6,1:2e6]", "parameter 'table'"),
    ("joystick J P=S T=T a=a b=b dead=1", "dead"),
])
def test_joystick_rejects_bad_input(stmt: str, message: str) -> None:
    """The engine names the element and parameter of what it refuses."""
    with pytest.raises(excahyd.NetlistError, match=message):
        circuit("tank T", "tank S p=4e6", "node a V=1e-5", "node b V=1e-5", stmt)


# ============================================================================================
# 2. Hydraulically piloted section / valve43
# ============================================================================================
STROKE, PS0, PS1 = 0.010, 0.5e6, 2.5e6  # m, Pa, Pa: the defaults


def spool_hand(pa: float, pb: float) -> float:
    """Documented target: stroke sgn(d) clip((|d| - pspring0)/(pspring1 - pspring0)), m."""
    d = pa - pb
    r = min(max((abs(d) - PS0) / (PS1 - PS0), 0.0), 1.0)
    return STROKE * r if d >= 0 else -STROKE * r


@pytest.mark.parametrize(("pa", "pb"), [(0.0, 0.0), (0.4e6, 0.0), (1.55e6, 0.0),
                                        (0.0, 1.55e6), (2e6, 1e6), (3e6, 0.0), (1e6, 4e6)])
@pytest.mark.parametrize("kind", ["section", "valve43"])
def test_piloted_spool_follows_the_pilot_pressures(pa: float, pb: float, kind: str) -> None:
    """Pilot ends on tanks at pa, pb; cmd = 1 is given and must be ignored.

    Hand: z = stroke clip((|pa - pb| - 0.5 MPa)/2 MPa) with the sign of pa - pb: (1.55, 0)
    MPa -> 0.525*10 mm = 5.25 mm, (0, 1.55) -> -5.25 mm, (2, 1) -> 2.5 mm, (0.4, 0) -> 0
    (below the preload), (3, 0) -> full 10 mm, (1, 4) -> -10 mm. The spool approaches it
    with tau = 0.02 s (default): after 0.5 s the remainder is e^-25 = 1.4e-11 of the target,
    below the state tolerance 1e-9 m used by the integrator: abs tolerance 1e-8 m.
    """
    ports = "P=P T=T A=A B=B C=P D=T" if kind == "section" else "P=P T=T A=A B=B"
    c = algebraic("tank T", "tank P p=5e6", "tank A p=1e6", "tank B p=1e6",
                  f"tank XA p={pa!r}", f"tank XB p={pb!r}",
                  f"{kind} V1 {ports} pilot_a=XA pilot_b=XB")
    c.set("V1.cmd", 1.0)
    c.step(1e-2, 50)
    assert c["V1.spool"] == pytest.approx(spool_hand(pa, pb), abs=1e-8)


def test_piloted_spool_single_end_and_dynamics() -> None:
    """Only pilot_a given (b end drained): 1.55 MPa gives 5.25 mm as above. First order: at t
    = tau = 0.02 s the spool has travelled 1 - 1/e = 63.2 % of it (a first-order step response
    z = zt (1 - exp(-t/tau))); the integrator's local error at 1 ms steps (tau/20) is far below
    the 1e-3 relative tolerance taken here (SDIRK2: O(h^3) per step)."""
    c = algebraic("tank T", "tank P p=5e6", "tank A p=1e6", "tank B p=1e6", "tank XA p=1.55e6",
                  "section V1 P=P T=T A=A B=B C=P D=T pilot_a=XA")
    c.step(1e-3, 20)
    assert c["V1.spool"] == pytest.approx(5.25e-3 * (1 - math.exp(-1.0)), rel=1e-3)


@pytest.mark.parametrize("kind", ["section V1 P=P T=T A=A B=B C=P D=T",
                                  "valve43 V1 P=P T=T A=A B=B"])
@pytest.mark.parametrize("dyn", ["tau=0.02", "wn=200 zeta=0.7"])
@pytest.mark.parametrize("pilot", ["pilot_a=a", "pilot_b=a"])
def test_piloted_spool_jacobian_by_the_pilot_pressure(kind: str, dyn: str, pilot: str) -> None:
    """The spool's rate depends on the pilot node's pressure: the Jacobian must hold that
    column (exact, through the solver's scaling of pressure columns by the modulus). Rig: a
    1e-9 m^3/s flow source fills pilot node a (10 cm^3, p0 = 1.5 MPa, gas-free oil of constant
    modulus: p rises 150 Pa per 1 ms step, linear in its state), the spool in the linear
    middle of its law (target linear in p_a), all ports tanks: the whole system is linear, so
    Newton with the exact Jacobian needs exactly as many iterations as with the pilot on a
    tank (no pressure dependence at all), 3 per step here. Without the pilot column (checked
    by removing it: 5, then 4 per step) or with a wrong one it needs more."""
    def iterations(pilot_stmt: str) -> list[float]:
        c = circuit("fluid alpha=0", "tank T", "tank P p=5e6", "tank A p=1e6", "tank B p=1e6",
                    "tank X p=1.5e6", "node a V=1e-5 p0=1.5e6",
                    "flowsource F in=T out=a Q=1e-9", f"{kind} {pilot_stmt} {dyn}")
        its = []
        for _ in range(5):
            c.step(1e-3, 1)
            its.append(c["solver.iter"])
        assert c["a.p"] == pytest.approx(1.5e6 + 5 * 150.0, rel=1e-12)
        return its

    assert iterations(pilot) == iterations(pilot.replace("=a", "=X"))


@pytest.mark.parametrize(("stmt", "message"), [
    ("section V1 P=P T=T A=A B=B C=P D=T pilot_a=XA drive=C1",
     "parameter 'drive': a piloted spool is moved by its pilot pressures"),
    ("section V1 P=P T=T A=A B=B C=P D=T pilot_a=XA tau=0", "needs its dynamics"),
    ("section V1 P=P T=T A=A B=B C=P D=T pilot_a=XA pilot_b=XA", "both pilot ends"),
    ("section V1 P=P T=T A=A B=B C=P D=T pilot_a=XA pspring0=2e6 pspring1=1e6",
     "parameter 'pspring1'"),
    ("section V1 P=P T=T A=A B=B C=P D=T pspring0=1e6", "not piloted"),
    ("valve43 V1 P=P T=T A=A B=B pspring1=1e6", "not piloted"),
    ("valve43 V1 P=P T=T A=A B=B pilot_b=XA wn=0 tau=0", "needs its dynamics"),
])
def test_piloted_spool_rejects_bad_input(stmt: str, message: str) -> None:
    """The engine names the element and parameter of what it refuses."""
    with pytest.raises(excahyd.NetlistError, match=message):
        circuit("tank T", "tank P p=5e6", "node A V=1e-4", "node B V=1e-4", "tank XA p=1e6",
                "cylinder C1 A=A B=B bore=0.1 rod=0.05 stroke=1", stmt)


# ============================================================================================
# 3. Holding valve released by a pilot line
# ============================================================================================
@pytest.mark.parametrize(
    ("p_out", "p_pilot", "area_frac"),
    [
        (8e6, 0.0, 0.0),  # held, no pilot
        (8e6, 0.4e6, 0.0),  # pilot below ppilot = 0.5 MPa: held whatever the load
        (8e6, 1.0e6, 0.5),  # rr = sramp((1.0 - 0.5)/1.0) = 0.5: half open
        (10e6, 1.0e6, 0.5),  # the same at 10 MPa load: independent of the load
        (2e6, 1.0e6, 0.5),  # and at 2 MPa
        (8e6, 2.0e6, 1.0),  # above ppilot + pprange = 1.5 MPa: fully open
    ],
)
def test_holding_released_by_the_pilot_alone(p_out: float, p_pilot: float,
                                             area_frac: float) -> None:
    """release=1: the reverse opening follows p_pilot only, rr = sramp((p_pilot - ppilot)/
    pprange), ppilot 0.5 MPa, pprange 1 MPa (defaults); the valve side at 0 (tank), so the
    free path is shut (rf = 0) and A = amax rr, amax 1e-5 m^2. At rr = 0.5 the linear middle
    gives (0.5 - 0.05)/0.9 = 0.5. Reverse flow out -> in by the orifice law (turbulent: pt(5e-6)
    = 8.5 kPa). The default law at (8 MPa, 1 MPa) would stay shut (1 - 0.5 - 8/4 < 0), at 10 MPa
    too. Round-off tolerance."""
    c = algebraic("tank T", "tank I", f"tank O p={p_out!r}", f"tank X p={p_pilot!r}",
                  "holding HV1 in=I out=O pilot=X amax=1e-5 release=1",
                  "holding HV2 in=I out=O pilot=X amax=1e-5")
    q = c["HV1.Q"]
    assert q == pytest.approx(turbulent_q(-p_out, 1e-5 * area_frac), rel=ROUND, abs=1e-15)
    assert c["HV1.open"] == pytest.approx(area_frac, rel=ROUND)
    if p_pilot <= 1.0e6:
        assert c["HV2.Q"] == 0.0  # the differential valve holds these loads


@pytest.mark.parametrize(("stmt", "message"), [
    ("holding HV1 in=I out=O pilot=X amax=1e-5 release=0.5", "parameter 'release'"),
    ("holding HV1 in=I out=O pilot=X amax=1e-5 release=1 ratio=3", "parameter 'ratio'"),
    ("holding HV1 in=I out=O pilot=X amax=1e-5 release=2", "release"),
])
def test_holding_release_rejects_bad_input(stmt: str, message: str) -> None:
    with pytest.raises(excahyd.NetlistError, match=message):
        circuit("tank T", "tank I", "node O V=1e-4", "tank X p=1e6", stmt)
