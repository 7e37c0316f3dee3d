"""Conservation and bookkeeping: oil volume of every node, the energy balance of the whole
circuit, stored compression energy against its closed form, and determinism of the state.

The equations (csrc/elements.c, `node`, and csrc/solver.c): every non-tank node has
`dp/dt = (Qin - dV/dt)/C`, `C = V/E(p) + V_hose/Kwall`; its accumulators are `N.Vin = int Qin dt`
(m^3) and `N.E = int p (Qin - dV/dt) dt` (J); a tank's `T.E = int p_tank Q dt`. Elements
accumulate their losses `E = int dp Q dt`, pumps their work `W = int (p_out - p_in) Qi dt`,
cylinders `W = int (pA AA - pB AB) v dt`, motors `W = int (pA - pB) Qd dt`. SI units.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import excahyd
import numpy as np
import pytest

BETA = 1.5e9  # Pa, liquid bulk modulus of the netlists (alpha = 0: constant above pvap)
RTOL = 1e-9  # -, Newton tolerance of the transient circuit (`solver rtol=...`)
YSCALE = 1.0  # Pa, absolute Newton tolerance of a pressure (csrc/model.c yscale)

# A transient circuit with every kind of loss: pump (leakage), main relief, two open-centre
# sections in series on the bypass (one to a cylinder, one to a motor with case drain),
# a back-pressure orifice with a make-up check on the return line R, crossover overloads on
# the motor, cylinder internal leakage. The tank is at 0.2 MPa so that T.E is not zero, and
# every node starts at the tank pressure. Node P has a compliant hose (Kwall).
NET = """excahyd 1
fluid alpha=0 beta=1.5e9
solver rtol={rtol}
tank T p=0.2e6
node P V=1e-3 Kwall=5e9 p0=0.2e6
node A V=2e-4 p0=0.2e6
node B V=2e-4 p0=0.2e6
node C2 V=1e-4 p0=0.2e6
node MA V=1e-4 p0=0.2e6
node MB V=1e-4 p0=0.2e6
node R V=1e-4 p0=0.2e6
pump H1 in=T out=P D=40e-6 speed=200 etav=0.95 prated=16e6
relief KP1 in=P out=T pcrack=15e6 pfull=16.5e6 amax=2e-5
section P1 P=P T=R A=A B=B C=P D=C2
section P2 P=P T=R A=MA B=MB C=C2 D=T
orifice OR in=R out=T area=2e-4
check CK in=T out=R pcrack=0.05e6 amax=1e-4
cylinder C1 A=A B=B bore=0.1 rod=0.05 stroke=0.8 x0=0.2 leak=1e-12
motor M1 A=MA B=MB C=T D=50e-6 kcase=1e-13
overload OV1 port=MA tank=R pcrack=18e6 pfull=19e6 amax=1e-5
overload OV2 port=MB tank=R pcrack=18e6 pfull=19e6 amax=1e-5
"""
NODES = ["P", "A", "B", "C2", "MA", "MB", "R"]
# hose compliance V/Kwall of each node, m^3/Pa (only P has a wall stiffness)
CWALL = {"P": 1e-3 / 5e9}
LOSSY = ["H1", "KP1", "P1", "P2", "OR", "CK", "C1", "M1", "OV1", "OV2"]  # elements with E


@dataclass
class Run:
    """Samples of the transient at the end of every step (index 0: the initial state)."""

    dt: float
    p: dict[str, np.ndarray]  # node pressures, Pa
    vol: dict[str, np.ndarray]  # node volumes, m^3
    substeps: int  # substeps taken over the run (2 implicit stages each)
    cav: int  # worst solver.cav seen
    fails: int
    final: dict[str, float]  # all signals at the end


def drive(c: excahyd.Circuit, dt: float, record: list[np.ndarray], names: list[str]) -> None:
    """The scripted transient (0.6 s): spools open at 0.05 s; the cylinder extends at 0.05 m/s
    and the motor turns at 5 rad/s from 0.15 s; both stop dead at 0.45 s (pressures jump to
    the relief). Records `names` after every step."""
    def run(seconds: float) -> None:
        for _ in range(round(seconds / dt)):
            c.step(dt)
            record.append(c.read(names))

    record.append(c.read(names))
    run(0.05)
    c.set("P1.cmd", 0.6)
    c.set("P2.cmd", 0.5)
    run(0.1)
    c.set("C1.v", 0.05)
    c.set("M1.w", 5.0)
    run(0.3)
    c.set("C1.v", 0.0)
    c.set("M1.w", 0.0)
    run(0.15)


@functools.lru_cache(maxsize=4)
def transient(dt: float) -> Run:
    """Run the transient at step dt (s), cached per dt."""
    c = excahyd.Circuit(NET.format(rtol=RTOL))
    names = [f"{n}.p" for n in NODES] + [f"{n}.V" for n in NODES]
    names += ["solver.substeps", "solver.cav", "solver.fails"]
    rows: list[np.ndarray] = []
    drive(c, dt, rows, names)
    a = np.array(rows)
    k = len(NODES)
    return Run(dt=dt,
               p={n: a[:, i] for i, n in enumerate(NODES)},
               vol={n: a[:, k + i] for i, n in enumerate(NODES)},
               substeps=int(a[1:, 2 * k].sum()), cav=int(a[:, 2 * k + 1].max()),
               fails=int(a[-1, 2 * k + 2]), final=c.signals())


# The 1 ms run needs nested substep splits when the actuators stop dead (solver.c interval);
# 0.1 ms needs none: both must close.
DTS = [1e-4, 1e-3]


@pytest.mark.parametrize("dt", DTS)
def test_volume_balance_every_node(dt: float) -> None:
    """N.Vin = (V_end - V_start) + compressed volume, for every node.

    With alpha = 0 and no cavitation (checked: solver.cav == 0 throughout, all p > pvap) the
    modulus is the constant beta, so the compressed volume is int C dp with
    C = V(t)/beta + V_hose/Kwall. For the constant-volume nodes this is exactly C (p1 - p0);
    for the cylinder chambers A and B (V = V0 + AA x, resp. V0 + AB (stroke - x)) it is the
    trapezoid sum of C dp over the per-step samples.

    Tolerance: the pressure the Newton iteration returns differs from the one consistent with
    the accumulated flows by at most its last increment, |dy| <= 1 Pa + rtol |p| (the stopping
    test, yscale = 1 Pa; the node state is the potential phi = p/beta here, whose test is
    1 Pa/beta + rtol |phi|, the same), once per implicit stage (2 per substep). So
    |Vin - dV - int C dp| <= 2 n_substeps C_max (1 Pa + rtol p_max) + quadrature error of the
    sampled trapezoid, estimated by comparing it with the trapezoid on every second sample.
    (The accumulators take the flows of the last iterate before the final Newton update, so
    the closure is limited by the Newton tolerance, not by round-off. An rtol below 1e-6
    scales the 1 Pa absolute floor down with it (docs/numerics.md), so with RTOL = 1e-9 the
    bound, computed with the 1 Pa floor, is conservative.)
    Observed (0.1 ms): node P closure 2.0e-8 of its Vin, i.e. 0.3 Pa worth against a bound of
    1.2e4 Pa; chamber A 7.7e-10 of its Vin (0.08 Pa worth); the small stiff bypass node C2
    (h lambda ~ 30) 6 Pa worth against its bound of 1.2e4 Pa. (With the 1 Pa floor at every
    rtol, before: 28, 1 and 520 Pa worth.)
    """
    r = transient(dt)
    assert r.fails == 0
    assert r.cav == 0
    for n in NODES:
        assert r.p[n].min() > -0.09e6, n  # above pvap: beta is the constant liquid modulus
    vin = {n: r.final[f"{n}.Vin"] for n in NODES}
    # constant volume + hose: closed form
    c_p = 1e-3 / BETA + CWALL["P"]
    assert np.ptp(r.vol["P"]) == 0.0 and r.vol["P"][0] == pytest.approx(1e-3, rel=1e-15)
    dp_p = r.p["P"][-1] - r.p["P"][0]
    tol_p = 2 * r.substeps * c_p * (YSCALE + RTOL * r.p["P"].max())
    assert abs(vin["P"] - c_p * dp_p) <= tol_p
    assert abs(vin["P"] - c_p * dp_p) <= 1e-4 * abs(vin["P"])
    for n in NODES:
        p, v = r.p[n], r.vol[n]
        cc = v / BETA + CWALL.get(n, 0.0)
        comp = float(np.sum(0.5 * (cc[1:] + cc[:-1]) * np.diff(p)))
        assert len(p) % 2 == 1  # an even number of steps: every second sample spans the run
        comp2 = float(np.sum(0.5 * (cc[2::2] + cc[:-2:2]) * np.diff(p[::2])))
        quad = abs(comp - comp2)
        newton = 2 * r.substeps * cc.max() * (YSCALE + RTOL * np.abs(p).max())
        lhs = vin[n] - (v[-1] - v[0])
        assert abs(lhs - comp) <= newton + quad, (n, lhs, comp, newton, quad)
        if n == "A":  # the compressed volume of the chamber is far above the tolerance
            assert abs(comp) > 100 * (newton + quad)
    # the chambers did move (0.3 s at 0.05 m/s): the test covers a varying volume
    aa = math.pi / 4 * 0.1**2
    assert r.vol["A"][-1] - r.vol["A"][0] == pytest.approx(aa * 0.015, rel=1e-9)


@pytest.mark.parametrize("dt", DTS)
def test_energy_balance(dt: float) -> None:
    """Pump work = all losses + actuator work + stored compression energy + tank energy.

    Summing p_node (Qin - dV/dt) over all nodes (tank included) regroups, element by element,
    into (p_out - p_in) Qi of the pump less every element's dp Q loss less the displacement
    terms pA AA v - pB AB v (cylinder W) and (pA - pB) Qd (motor W): the identity holds for
    the rates of one evaluation, and the integrator applies the same linear formula to every
    accumulator, so it holds for the accumulated energies to round-off. Tolerance 1e-9
    relative (the brief asks 1e-6); observed ~1e-13 (0.1 ms) and ~5e-15 (1 ms).
    Mechanical losses (cylinder Ef, motor Em) are not hydraulic and are not in the balance.
    """
    r = transient(dt)
    s = r.final
    assert r.cav == 0 and r.fails == 0
    w_in = s["H1.W"]
    losses = sum(s[f"{e}.E"] for e in LOSSY)
    stored = sum(s[f"{n}.E"] for n in NODES) + s["T.E"]
    out = losses + s["C1.W"] + s["M1.W"] + stored
    assert w_in > 1e3  # a real transient: kJ of work
    assert abs(w_in - out) <= 1e-9 * abs(w_in), (w_in, out, (w_in - out) / w_in)
    # losses dissipate (never negative)
    for e in LOSSY:
        assert s[f"{e}.E"] >= -1e-12 * w_in, e
    # T.E = int p_tank Q dt = p_tank * T.Vin for a constant tank pressure; the tank gave more
    # than it got back (the oil now compressed in the nodes), so both are negative, not zero
    assert s["T.E"] < -1.0
    assert s["T.E"] == pytest.approx(0.2e6 * s["T.Vin"], rel=1e-12)
    # no oil is created: the tank gave what the nodes gained (volume balance of the circuit)
    # (every flow leaves one node and enters another: exact but for round-off)
    assert s["T.Vin"] < 0
    assert abs(s["T.Vin"] + sum(s[f"{n}.Vin"] for n in NODES)) <= 1e-12 * abs(s["T.Vin"])


# ---- compression energy of a constant-volume node ---------------------------------------------
SIMPLE = """excahyd 1
fluid alpha=0 beta=1.5e9
solver rtol=1e-9
tank T
node P V=1e-3 Kwall=5e9
pump H1 in=T out=P D=20e-6 speed=157.08
orifice O1 in=P out=T area=5e-6
"""


def test_stored_energy_closed_form() -> None:
    """N.E of a constant-volume node = C (p1^2 - p0^2)/2 with C = V/beta + V/Kwall.

    int p (Qin - dV/dt) dt = int p C dp = C (p1^2 - p0^2)/2 for constant C (alpha = 0).
    The pump (Qi = 5e-4 m^3/s) fills node P from 0 to ~10.1 MPa through an orifice (tau ~ 35 ms);
    after 0.1 s, p is within ~5 % of steady.
    The accumulator integrates p p' by the scheme's quadrature, so the closed form is met to
    the integration error, O(h^2). Estimate with the trapezoid error formula
    (h^2/12)[f']_0^T, f = C p p', f' = C (p'^2 + p p''): at t = 0, p = 0 and
    p' = Qi/C = 5e-4/8.67e-13 = 5.8e8 Pa/s; at the end f' ~ 0; so the error is
    ~ C h^2 p'(0)^2 / 12 = 2.4e-2 J at h = 1 ms, 5.4e-4 of E ~ 44 J. Tolerance: twice that
    estimate at every h (SDIRK2's error constant differs from the trapezoid's), and the error
    ratio between h and h/2 in [3.5, 4.5] (second order). Observed: 4.1e-4, 1.0e-4, 2.5e-5.
    """
    c_node = 1e-3 / 1.5e9 + 1e-3 / 5e9
    qi = 20e-6 * 157.08 / (2 * math.pi)
    errs = []
    for h in (1e-3, 5e-4, 2.5e-4):
        c = excahyd.Circuit(SIMPLE)
        c.step(h, round(0.1 / h))
        p1 = c["P.p"]
        exact = 0.5 * c_node * p1**2
        err = c["P.E"] - exact
        estimate = c_node * h**2 * (qi / c_node) ** 2 / 12
        assert abs(err) <= 2 * estimate, (h, err, estimate)
        errs.append(abs(err))
    for a, b in itertools.pairwise(errs):
        assert 3.5 <= a / b <= 4.5


# ---- determinism -------------------------------------------------------------------------------
def _script(c: excahyd.Circuit, k: int) -> None:
    """Input schedule for step k of the determinism runs (0.1 ms steps)."""
    if k == 100:
        c.set("P1.cmd", 0.6)
        c.set("P2.cmd", -0.5)
    if k == 500:
        c.set("C1.v", 0.05)
        c.set("M1.w", -3.0)
    if k == 1200:
        c.set("H1.speed", 150.0)


DT_DET = 1e-4
N_DET = 1500


def test_same_inputs_bit_identical() -> None:
    """Two fresh circuits, same inputs: the state arrays are bit-identical at every step."""
    a = excahyd.Circuit(NET.format(rtol=1e-7))
    b = excahyd.Circuit(NET.format(rtol=1e-7))
    for k in range(N_DET):
        _script(a, k)
        a.step(DT_DET)
    for k in range(N_DET):
        _script(b, k)
        b.step(DT_DET)
    assert a.state.tobytes() == b.state.tobytes()
    assert a.state[a.state != 0].size > 10  # a non-trivial state


def test_interleaved_circuits_identical() -> None:
    """Two Circuit objects stepped alternately (each with its own work buffer) match a third
    stepped alone, bit for bit, at every step: no hidden shared state."""
    a = excahyd.Circuit(NET.format(rtol=1e-7))
    b = excahyd.Circuit(NET.format(rtol=1e-7))
    ref = excahyd.Circuit(NET.format(rtol=1e-7))
    traj = []
    for k in range(N_DET):
        _script(ref, k)
        ref.step(DT_DET)
        traj.append(ref.state)
    for k in range(N_DET):
        _script(a, k)
        a.step(DT_DET)
        _script(b, k)
        b.step(DT_DET)
        assert a.state.tobytes() == traj[k].tobytes(), k
        assert b.state.tobytes() == traj[k].tobytes(), k


def test_state_get_set_replays_trajectory() -> None:
    """Saving the state and setting it back (into the same or a fresh Circuit) reproduces the
    continuation bit for bit: the state array holds everything (inputs, pressures, spools,
    accumulators, counters, and the stage-1 predictor's one step of history: the last step's
    change), so nothing outside it carries over."""
    a = excahyd.Circuit(NET.format(rtol=1e-7))
    for k in range(600):
        _script(a, k)
        a.step(DT_DET)
    saved = a.state
    first = []
    for k in range(600, N_DET):
        _script(a, k)
        a.step(DT_DET)
        first.append(a.state)
    a.state = saved
    fresh = excahyd.Circuit(NET.format(rtol=1e-7))
    fresh.state = saved
    for i, k in enumerate(range(600, N_DET)):
        _script(a, k)
        a.step(DT_DET)
        _script(fresh, k)
        fresh.step(DT_DET)
        assert a.state.tobytes() == first[i].tobytes(), k
        assert fresh.state.tobytes() == first[i].tobytes(), k
    # signals follow the state: the same numbers from both objects
    assert a.read(a.signal_names).tobytes() == fresh.read(fresh.signal_names).tobytes()


def test_state_parts_tile_the_state() -> None:
    """Circuit.state_part: the parts lie one after another and cover the state exactly."""
    c = excahyd.Circuit(NET.format(rtol=1e-7))
    parts = sorted((c.state_part(p) for p in c.STATE_PARTS), key=lambda s: s.start)
    assert parts[0].start == 0 and parts[-1].stop == len(c.state)
    assert all(a.stop == b.start for a, b in itertools.pairwise(parts))
    assert c.state_part("counters").stop - c.state_part("counters").start == 6


def test_an_edited_state_does_not_use_the_last_steps_trend() -> None:
    """The stage-1 predictor uses the last step's change only when the states are exactly
    those that step ended in: a pressure edited straight in the state array (not through
    set_pressure) steps the same, bit for bit, as the same state with its history wiped.
    (With the old validity flag instead of the fingerprint, the two differ by 5e-5 Pa.)"""
    a = excahyd.Circuit(NET.format(rtol=1e-7))
    for k in range(300):
        _script(a, k)
        a.step(DT_DET)
    s = a.state
    y = a.state_part("dynamic")
    # the first node's pressure +10 Pa: small, so that Newton converges at the first attempt
    # from either starting guess and the guess shows in the bits (a large jump splits the
    # substep, and split substeps never use the predictor)
    s[y.start] += 10.0
    wiped = s.copy()
    wiped[a.state_part("history")] = 0.0
    a.state = s
    b = excahyd.Circuit(NET.format(rtol=1e-7))
    b.state = wiped
    for k in range(300, 310):
        _script(a, k)
        a.step(DT_DET)
        _script(b, k)
        b.step(DT_DET)
    assert a.state.tobytes() == b.state.tobytes()
