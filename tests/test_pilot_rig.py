"""The pilot circuit on a MuJoCo rig: lever (MuJoCo ctrl) -> joystick -> pilot pressure ->
piloted section spool -> flow -> cylinder speed, against numbers derived by hand at steady
state. The rig: a mass on a vertical slide lifted by a cylinder (as tests/test_plugin.py's),
a pilot pump (a flow source of 3e-4 m^3/s = 18 L/min) with its pilot relief, a joystick J
driven by the cylinder's ctrl (drive=lift) whose outlets a and b pilot section P1, which is
fed from a 5 MPa supply tank. SI units."""

from __future__ import annotations

import math

import excahyd
import mujoco
import pytest
from excahyd.energy import energy_balance
from helpers import bisect, circuit, series_area, slider_rig_xml, transition_pressure, turbulent_q

G, RHO = 9.81, 870.0
BORE, ROD, STROKE, LMIN, X0, MASS = 0.1, 0.05, 0.8, 1.0, 0.2, 500.0
AA = math.pi / 4 * BORE**2          # 7.854e-3 m^2
AB = AA - math.pi / 4 * ROD**2      # 5.890e-3 m^2
PS = 5e6                            # Pa, main supply (a tank)
QPIL, PCRACK, PFULL = 3e-4, 3.5e6, 4e6  # m^3/s, Pa, Pa: pilot pump and pilot relief
AMAX_R = QPIL / (0.62 * math.sqrt(2 * PFULL / RHO))  # relief passes QPIL at pfull: 5.05e-6
# section P1: defaults but for the inlet and return edges (a small valve: slow, steady lift)
AMAX_PA, H0_PA, AMAX_BT, H0_BT, SSTROKE, CHK_AMAX = 2e-5, 1.5e-3, 4e-5, 1.0e-3, 0.010, 3e-4

NETLIST = (
    "excahyd 1; fluid alpha=0 beta=1.5e9; tank T; tank S p={ps!r}; node A V=5e-4; "
    "node B V=5e-4; node PP V=1e-4; node a V=1e-5; node b V=1e-5; "
    "flowsource HP in=T out=PP Q={q!r}; "
    "relief KPP in=PP out=T pcrack={pc!r} pfull={pf!r} amax={am!r}; "
    "joystick J P=PP T=T a=a b=b {drive}; "
    "section P1 P=S T=T A=A B=B C=S D=T pilot_a=a pilot_b=b amax_PA={apa!r} amax_BT={abt!r}; "
    "cylinder lift A={cap} B=B bore={bore} rod={rod} stroke={stroke} Lmin={lmin} VdA=0 VdB=0 "
    "Fpre=0 fc=0 b=0{extra}")
# anti-drift valve in the cap line, released by the lowering pilot line b
HOLDING = "; node AC V=1e-4; holding HV in=A out=AC pilot=b amax={ahv!r} release=1"
AHV = 5e-5  # m^2, holding valve fully open


def netlist(drive: str = "drive=lift", holding: bool = False) -> str:
    return NETLIST.format(ps=PS, q=QPIL, pc=PCRACK, pf=PFULL, am=AMAX_R, drive=drive,
                          apa=AMAX_PA, abt=AMAX_BT, bore=BORE, rod=ROD, stroke=STROKE,
                          lmin=LMIN, cap="AC" if holding else "A",
                          extra=HOLDING.format(ahv=AHV) if holding else "")


def rig_xml(holding: bool = False) -> str:
    return slider_rig_xml(netlist(holding=holding), mass=MASS, lmin=LMIN, stroke=STROKE,
                          x0=X0, model="pilot_rig")


def spool_hand(cmd: float) -> float:
    """Lever -> setting (joystick defaults: dead 0.1, 0.6 -> 2.5 MPa) -> spool (section
    defaults: pspring0 0.5 MPa, pspring1 2.5 MPa, stroke 10 mm), m."""
    p = 0.6e6 + 1.9e6 * (abs(cmd) - 0.1) / 0.9
    return math.copysign(SSTROKE * min(max((p - 0.5e6) / 2e6, 0.0), 1.0), cmd)


def test_lever_to_pilot_pressure_to_spool_to_cylinder_speed() -> None:
    """ctrl 0.55 on the cylinder's actuator is J's lever; after 1 s, steady:

    Pilot supply: the joystick draws nothing at steady state (the spool's pilot ends are
    sensors, closed chambers), so the relief passes the whole pilot flow; its amax was chosen
    to pass QPIL at pfull: p_PP = pfull = 4.0 MPa (Newton tolerance: 1e-6).
    Pilot pressure: r = (0.55 - 0.1)/0.9 = 0.5, setting 0.6 + 1.9*0.5 = 1.55 MPa; the closed
    chamber a fills to it from below (within 100 Pa after 1 s: test_pilot.py), b stays
    vented at 0. Spool: z = 10 mm (1.55 - 0.5)/2.0 = 5.25 mm, low by at most 10 mm * 100/2e6
    = 5e-7 m (abs tolerance). Edges: P->A 2e-5 (5.25 - 1.5)/8.5 = 8.82e-6 m^2 in series with
    the load check fully open (3e-4 m^2; its drop p_S - p_A = 4 MPa >> 0.3 MPa): 8.82e-6 m^2;
    B->T 4e-5 (5.25 - 1)/9 = 1.889e-5 m^2. Steady lift at v with no friction: AA v = Cd A_PA
    sqrt(2 (p_S - p_A)/rho), AB v = Cd A_BT sqrt(2 p_B/rho), p_A AA - p_B AB = m g = 4905 N:
    by bisection v = 0.0668 m/s, p_B = 0.49 MPa, p_A = 0.99 MPa (all turbulent: pt < 10 kPa
    for these areas). Tolerance 2e-4 relative: the spool's deficit of at most 5e-7 m is 1.3e-4
    of the P->A edge's 3.75 mm opening (the flow is nearly proportional to it).
    """
    m = mujoco.MjModel.from_xml_string(rig_xml())
    d = mujoco.MjData(m)
    excahyd.equilibrate(m, d)
    d.ctrl[0] = 0.55
    for _ in range(1000):
        mujoco.mj_step(m, d)
    s = excahyd.read_signals(m, d)
    assert s["PP.p"] == pytest.approx(PFULL, rel=1e-6)
    assert 1.55e6 - 100 < s["a.p"] <= 1.55e6
    assert s["b.p"] == 0.0
    z = spool_hand(0.55)
    assert z == pytest.approx(5.25e-3, rel=1e-12)
    assert s["P1.spool"] == pytest.approx(z, abs=5e-7)
    apa = series_area(AMAX_PA * (z - H0_PA) / (SSTROKE - H0_PA), CHK_AMAX)
    abt = AMAX_BT * (z - H0_BT) / (SSTROKE - H0_BT)
    assert max(transition_pressure(apa), transition_pressure(abt)) < 10e3

    def pressures(v: float) -> tuple[float, float]:
        pb = RHO / 2 * (AB * v / (0.62 * abt)) ** 2
        return (MASS * G + pb * AB) / AA, pb

    v = bisect(lambda v: turbulent_q(PS - pressures(v)[0], apa) - AA * v, 0.0, 0.5)
    assert 0.066 < v < 0.068  # the estimate above
    assert d.qvel[0] == pytest.approx(v, rel=2e-4)
    assert s["P1.QA"] == pytest.approx(AA * v, rel=2e-4)
    assert s["A.p"] == pytest.approx(pressures(v)[0], rel=2e-4)


def test_standalone_lever_the_other_way() -> None:
    """The same circuit without MuJoCo, J.cmd set directly (no drive): cmd -0.82 -> r = 0.8,
    setting 0.6 + 1.9*0.8 = 2.12 MPa on b, spool -10 mm (2.12 - 0.5)/2.0 = -8.1 mm; a stays
    vented. The cylinder's velocity input is 0 (held): its chambers are closed. Pilot supply at
    4.0 MPa as above. Tolerances: 2 kPa on the pilot pressure after 0.5 s (test_pilot.py), so
    1e-5 m on the spool (10 mm * 2e3/2e6). The energy balance closes (flow source work =
    losses + stored) to 1e-6 of the work."""
    c = circuit(*netlist(drive="").split("; ")[1:])
    c.set("J.cmd", -0.82)
    c.step(1e-3, 500)
    assert c["PP.p"] == pytest.approx(PFULL, rel=1e-6)
    assert 2.12e6 - 2e3 < c["b.p"] <= 2.12e6
    assert c["a.p"] == 0.0
    assert spool_hand(-0.82) == pytest.approx(-8.1e-3, rel=1e-12)
    assert c["P1.spool"] == pytest.approx(-8.1e-3, abs=1e-5)
    b = energy_balance(c.signals(), c)
    assert b.losses["J"] > 0 and b.losses["KPP"] > 0
    assert abs(b.residual) <= 1e-6 * b.pump_work


def test_lowering_through_the_holding_valve_released_by_the_pilot_line() -> None:
    """The cap line passes an anti-drift valve HV (release=1) piloted by J's outlet b. In
    neutral it holds the load (no leakage anywhere in the cap line: the mass does not move,
    drift < 1 um in 0.5 s). ctrl -0.82 sets b to 2.12 MPa (r = 0.8), above ppilot + pprange =
    1.5 MPa, so HV is fully open (5e-5 m^2) and the spool at -8.1 mm: P->B 1.2e-4 (8.1 -
    1.5)/8.5 = 9.32e-5 m^2 (the default amax_PB) in series with the load check (3e-4 m^2,
    fully open at a drop >> 0.3 MPa): 8.90e-5 m^2; A->T 2e-4 (8.1 - 1)/9 = 1.578e-4 m^2 (the
    default amax_AT) in series with HV: 4.76e-5 m^2. Steady lowering at speed u = -v: AA u =
    Cd A_cap sqrt(2 p_cap/rho), AB u = Cd A_PB sqrt(2 (p_S - p_B)/rho), p_cap AA - p_B AB =
    m g (no friction): bisection, u = 0.356 m/s, p_cap = 3.90 MPa (the rod side's
    4.37 MPa pushes the load down through the meter-out edge). Tolerance 2e-4 relative as in the lifting test (the spool
    within 5e-7 m of its target, 7.6e-5 of the 6.6 mm P->B opening)."""
    m = mujoco.MjModel.from_xml_string(rig_xml(holding=True))
    d = mujoco.MjData(m)
    excahyd.equilibrate(m, d)
    z0 = d.qpos[0]
    for _ in range(500):
        mujoco.mj_step(m, d)
    assert abs(d.qpos[0] - z0) < 1e-6
    d.ctrl[0] = -0.82
    for _ in range(300):  # 0.3 s at 0.36 m/s: 0.11 m of the 0.2 m left above the stop
        mujoco.mj_step(m, d)
    s = excahyd.read_signals(m, d)
    assert 2.12e6 - 100 < s["b.p"] <= 2.12e6
    assert s["HV.open"] == 1.0
    z = spool_hand(-0.82)
    assert s["P1.spool"] == pytest.approx(z, abs=5e-7)
    apb = series_area(1.2e-4 * (-z - 1.5e-3) / 8.5e-3, CHK_AMAX)
    acap = series_area(2e-4 * (-z - 1.0e-3) / 9e-3, AHV)
    assert max(transition_pressure(apb), transition_pressure(acap)) < 10e3

    def pressures(u: float) -> tuple[float, float]:
        pb = PS - RHO / 2 * (AB * u / (0.62 * apb)) ** 2
        return (MASS * G + pb * AB) / AA, pb

    u = bisect(lambda u: turbulent_q(pressures(u)[0], acap) - AA * u, 0.0, 2.0)
    assert d.qvel[0] == pytest.approx(-u, rel=2e-4)
    assert s["AC.p"] == pytest.approx(pressures(u)[0], rel=2e-4)
