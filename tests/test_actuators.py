"""The actuators' travel limits, end cushions and leakage laws (csrc/elements/actuators.c),
against numbers derived by hand. SI units."""

from __future__ import annotations

import math

import excahyd
import mujoco
import pytest
from excahyd.simulate import capture_warnings
from helpers import circuit
from test_plugin import rig_xml

BORE, ROD, STROKE = 0.1, 0.05, 0.5
AA = math.pi / 4 * BORE**2          # 7.854e-3 m^2
AB = AA - math.pi / 4 * ROD**2      # 5.890e-3 m^2
TOL = 0.01 * STROKE                 # the travel tolerance without end stops: 1 % of stroke


def free_cylinder(extra: str = "") -> excahyd.Circuit:
    """A cylinder between two closed 1 l nodes, no end stops (kstop = 0, the default)."""
    return circuit("fluid alpha=0 beta=1.5e9", "node NA V=1e-3 p0=1e6", "node NB V=1e-3 p0=1e6",
                   f"cylinder C1 A=NA B=NB bore={BORE} rod={ROD} stroke={STROKE} {extra}")


# ---- travel past the stroke --------------------------------------------------------------
@pytest.mark.parametrize("x", [-TOL * 1.001, STROKE + TOL * 1.001, -1.0, 3.0])
def test_position_outside_the_stroke_is_refused(x: float) -> None:
    """Without end stops the piston exists only in [0, stroke] (to 1 % of the stroke, the
    host's limit compliance): a position outside is refused with the element and its range
    named, and the state keeps the old position."""
    c = free_cylinder("x0=0.25")
    lo, hi, why = c.input_range("C1.x")
    assert (lo, hi) == (-TOL, STROKE + TOL)
    assert "stroke" in why
    with pytest.raises(ValueError, match=r"'C1'.*\[-0\.005, 0\.505\] m.*stroke"):
        c.set("C1.x", x)
    assert c.get("C1.x") == 0.25


@pytest.mark.parametrize("x", [-TOL, 0.0, STROKE, STROKE + TOL])
def test_positions_within_the_tolerance_are_taken_as_given(x: float) -> None:
    c = free_cylinder()
    c.set("C1.x", x)
    assert c.get("C1.x") == x


def test_a_step_that_drives_the_piston_past_its_stroke_raises() -> None:
    """From x = 0.49 m at v = 0.1 m/s the piston passes stroke + tol = 0.505 m after
    0.015/0.1 = 0.15 s: 149 steps of 1 ms end at 0.5049 m (inside), the 151st at 0.5051 m
    (outside) raises naming the element and its range, at t = 0.151 s or 0.150 s (the
    150th ends on the bound itself, within round-off)."""
    c = free_cylinder("x0=0.49")
    c.set("C1.v", 0.1)
    c.step(1e-3, 149)
    assert c.get("C1.x") == pytest.approx(0.5049, abs=1e-9)
    with pytest.raises(RuntimeError, match=r"t = 0\.15.*'C1.x'.*'C1'.*0\.505"):
        c.step(1e-3, 2)


def test_initial_extension_outside_the_stroke_is_a_build_error() -> None:
    with pytest.raises(ValueError, match=r"C1.*x0.*outside the stroke 0\.\.0\.5 m"):
        free_cylinder("x0=0.6")


def test_end_stops_allow_travel_past_the_ends() -> None:
    """With a stop spring (kstop > 0) the stop force holds the piston: no range, and the
    stop force at x = -1 mm, v = 0 is kstop * 1 mm = 1e5 N."""
    c = free_cylinder("kstop=1e8 cstop=0")
    assert c.input_range("C1.x") is None
    c.set("C1.x", -1e-3)
    assert c.signal("C1.Fstop") == pytest.approx(1e5, rel=1e-12)


def test_motor_angle_has_no_range() -> None:
    """A motor turns without end: its angle input accepts any finite value."""
    c = circuit("node NA V=1e-3", "node NB V=1e-3", "motor M1 A=NA B=NB D=1e-4")
    assert c.input_range("M1.angle") is None
    c.set("M1.angle", 1e4)
    assert c.get("M1.angle") == 1e4


def test_plugin_takes_a_soft_limit_overrun_at_the_range_end_with_a_warning() -> None:
    """In MuJoCo the tendon's limits hold the piston; a limit soft enough to let the pins
    overrun the 1 % tolerance (solreflimit time constant 0.5 s instead of 2 ms) under full
    retraction (pump pressure on the annulus, ~15 MPa AB = 88 kN, and the 1000 kg weight)
    is reported once, naming the actuator, and the circuit takes the position at the end of
    its range, -0.01 stroke = -8 mm (rig stroke 0.8 m), plus the step's advance v h (the
    pins creep into the soft limit at well under 1 mm/s: |v h| < 1e-6 m at h = 1 ms)."""
    xml = rig_xml(mass=1000.0, x0=0.02).replace('solreflimit="0.002 1"',
                                                 'solreflimit="0.5 1"')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    excahyd.equilibrate(m, d)
    d.ctrl[0] = -1.0
    with capture_warnings() as caught:
        for _ in range(1500):
            mujoco.mj_step(m, d)
    overrun = [w for w in caught if "outside" in w]
    assert len(overrun) == 1 and "'lift'" in overrun[0] and "stroke" in overrun[0]
    assert d.actuator_length[0] - 1.0 < -0.008          # the pins are past the range
    assert excahyd.read_signals(m, d)["lift.x"] == pytest.approx(-0.008, abs=1e-6)
