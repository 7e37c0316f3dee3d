"""Cavitating chambers: the node state is the liquid-volume potential phi(p) = int_0^p dp/E
(docs/numerics.md, "The node state"), so that oil volume is conserved when a chamber crosses
the vapour pressure.

Rig (all tests): a 2 t mass on a vertical cylinder, bore 120 mm, rod 85 mm, alpha = 0,
beta = 1.6 GPa, pvap = 0 (gauge, as is the tank), friction off unless said. The mechanics
are stepped here in Python exactly as the MuJoCo plugin couples them (symplectic Euler: the
force from the start-of-step pressures, the circuit advanced at the end-of-step velocity).

For alpha = 0 the potential is, by hand (the modulus of docs/numerics.md: beta above pvap,
beta u^8 below, u = (p + pa)/(pvap + pa)):
  phi(p) = p/beta                                  (p >= pvap = 0)
  phi(p) = (pvap + pa)/(7 beta) (1 - u^-7)          (p < pvap),
and for a closed chamber phi + ln V is constant: its oil, expressed as the volume it would
fill at 0 gauge, L = V exp(phi(p)), does not change.
"""
import math

import excahyd
import numpy as np
import pytest
from scipy.integrate import solve_ivp

PA = 101325.0
BETA = 1.6e9
BORE, ROD = 0.12, 0.085
AA = math.pi / 4 * BORE**2                  # 1.131e-2 m^2
AB = AA - math.pi / 4 * ROD**2              # 5.635e-3 m^2
M, G = 2000.0, 9.81
X0, STROKE, VCH = 0.15, 0.45, 2.1e-3        # both chambers 2.1 L at x0 (dead volumes below)
VDA, VDB = VCH - AA * X0, VCH - AB * (STROKE - X0)
PB0 = 0.3e6                                  # rod chamber precharge, Pa
PA0 = (M * G + PB0 * AB) / AA                # cap pressure holding the mass: 1.884 MPa


def phi(p):
    """The volume potential of gauge pressure p (alpha = 0, pvap = 0), by hand."""
    p = np.asarray(p, float)
    u = (p + PA) / PA
    return np.where(p >= 0, p / BETA, PA / (7 * BETA) * (1 - u ** -7.0))


def pressure(ph):
    """Its inverse: p = beta phi above vapour, u = (1 - 7 beta phi/pa)^(-1/7) below."""
    ph = np.asarray(ph, float)
    return np.where(ph >= 0, BETA * ph, PA * np.abs(1 - 7 * BETA * ph / PA) ** (-1 / 7) - PA)


def closed_rig(solver: str = "") -> excahyd.Circuit:
    """The cylinder with both ports closed (a closed-centre valve shut, no leakage)."""
    c = excahyd.Circuit(
        f"excahyd 1; fluid alpha=0 beta={BETA} pvap=0; {solver} tank T; "
        f"cylinder C A=A B=B bore={BORE} rod={ROD} stroke={STROKE} x0={X0} VdA={VDA} "
        f"VdB={VDB} Fpre=0 fc=0 b=0")
    c.set_pressure("A", PA0)
    c.set_pressure("B", PB0)
    return c


def test_closed_chamber_through_vapour_conserves_its_oil():
    """A prescribed piston (x = x0 + 4 mm sin(2 pi 18 Hz t), piecewise linear within each
    step as the engine moves it) drives the closed rod chamber through the vapour pressure:
    from 0.3 MPa it needs AB dx/VB = 0.3e6/1.6e9 = 1.9e-4 of strain (0.07 mm) to reach
    pvap, and the 4 mm stroke takes it 1 % into vapour (phi = -0.0107, p = -64 kPa).
    The oil L = V exp(phi(p)) (phi by hand, above) must not drift: with the potential as the
    state, the rate of a closed chamber is -V'/V whatever its pressure, and SDIRK2 integrates
    ln V with a local error ~(h v AB/V)^3 = (1e-3 * 0.45 * 2.7)^3 ~ 2e-9 relative, which
    is periodic and cancels over a cycle. Requirement: drift below 1e-9 m^3 per cycle at
    h = 1 ms. Measured: 6e-15 m^3 per cycle (the peak-to-peak of L within the run 9e-13 m^3);
    integrating the pressure instead (before) drifted by 6e-7 m^3 per cycle at 1 ms and
    -1e-7 at 0.1 ms."""
    h, f, amp, ncyc = 1e-3, 18.0, 4e-3, 10
    c = closed_rig()
    w = 2 * math.pi * f
    x = X0
    oil, pmin, cav = [], np.inf, 0
    for k in range(round(ncyc / f / h) + 1):
        oil.append(c["B.V"] * math.exp(float(phi(c["B.p"]))))
        pmin = min(pmin, c["B.p"])
        cav = max(cav, c["solver.cav"])
        x1 = X0 + amp * math.sin(w * (k + 1) * h)
        c.set("C.v", (x1 - x) / h)
        x = x1
        c.step(h)
    assert c["solver.fails"] == 0
    assert cav == 1 and pmin < -50e3  # the chamber went deep into vapour
    oil = np.array(oil)
    assert abs(oil[-1] - oil[0]) / ncyc < 1e-9
    assert np.ptp(oil) < 1e-10


def ring(h: float, v0: float = -0.15, t_end: float = 0.5, solver: str = ""):
    """The mass on the closed cylinder, moving down at v0 when the valve shut (t = 0): its
    ringing frequency (Hz, from the downward zero crossings of v) and the fraction of time
    the rod chamber is below vapour (crossings of phi_B = 0, interpolated linearly in phi,
    which is smooth in time, unlike p, which kinks at pvap)."""
    c = closed_rig(solver)
    v = v0
    n = round(t_end / h)
    vs, ph = np.empty(n), np.empty(n)
    for k in range(n):
        v += h * (c["C.F"] - M * G) / M
        c.set("C.v", v)
        c.step(h)
        vs[k], ph[k] = v, float(phi(c["B.p"]))
    assert c["solver.fails"] == 0
    t = (np.arange(n) + 1) * h
    cross = [t[i] - vs[i] * h / (vs[i + 1] - vs[i]) for i in range(n - 1)
             if vs[i] > 0 >= vs[i + 1]]
    t0, t1 = cross[0], cross[-1]
    return (len(cross) - 1) / (t1 - t0), time_below(t, ph, t0, t1) / (t1 - t0)


def time_below(t: np.ndarray, ph: np.ndarray, t0: float, t1: float) -> float:
    """Time within [t0, t1] with the potential samples ph (at times t) below 0 (vapour),
    the crossings interpolated linearly in phi."""
    below = 0.0
    for i in range(len(t) - 1):
        lo, hi = max(t[i], t0), min(t[i + 1], t1)
        if hi <= lo:
            continue
        a, b = ph[i], ph[i + 1]
        if (a < 0) == (b < 0):
            below += (hi - lo) * (a < 0)
            continue
        tc = t[i] + a * (t[i + 1] - t[i]) / (a - b)
        below += max(0.0, min(hi, tc) - lo) if a < 0 else max(0.0, hi - max(lo, tc))
    return below


def reference_ring(v0: float = -0.15):
    """The same oscillation from the mechanics alone, without the circuit: each closed
    chamber's pressure at extension x from its invariant, phi(p) = phi(p0) - ln(V(x)/V0),
    inverted by hand, and m x'' = pA AA - pB AB - m g integrated by scipy to rtol 1e-12.
    Returns the frequency (Hz) and the fraction of the period with pB below vapour."""
    pha, phb = float(phi(PA0)), float(phi(PB0))

    def phib(x):
        return phb - math.log((VDB + AB * (STROKE - x)) / VCH)

    def rhs(_t, s):
        x, v = s
        pa = pressure(pha - math.log((VDA + AA * x) / VCH))
        return [v, (pa * AA - pressure(phib(x)) * AB) / M - G]

    def vzero(_t, s):
        return s[1]
    vzero.direction = -1

    def vap(_t, s):
        return phib(s[0])
    sol = solve_ivp(rhs, (0, 0.2), [X0, v0], method="DOP853", rtol=1e-12, atol=1e-15,
                    events=[vzero, vap])
    tz = sol.t_events[0]
    period = tz[1] - tz[0]
    tv = [t for t in sol.t_events[1] if tz[0] <= t <= tz[1]]
    assert len(tv) == 2  # one visit to vapour per cycle
    return 1.0 / period, (tv[1] - tv[0]) / period


def test_ringing_with_a_chamber_clipping_at_vapour():
    """After a sudden stop from 0.15 m/s the mass rings on the closed chambers and the rod
    chamber (0.3 MPa at rest) spends part of each cycle at vapour: the oil springs alone
    would give sqrt(beta (AA^2/VA + AB^2/VB)/m)/(2 pi) = 39.3 Hz, the cap chamber alone 35.1
    Hz, and while B is at vapour the mass also loses B's 1.7 kN of pull and swings about a
    lower rest point, so the cycle is longer still. The reference (the mechanics alone with
    each chamber's pressure from its invariant, above): 30.9 Hz, 40 % of each cycle at
    vapour. Requirements: at h = 1 ms the frequency within 1 % of the 0.1 ms result and the
    vapour fraction within 2 percentage points; both runs also agree with the reference
    (1 %: the coupling's shift (h w)^2/24 = 0.16 % at 1 ms; 2 points). Measured: 30.917 Hz
    and 40.19 % at 1 ms, 30.927 Hz and 40.26 % at 0.1 ms; integrating the pressure (before)
    gave 33.06 Hz and 36.1 % at 1 ms against 30.59 Hz and 41.1 % at 0.1 ms.
    What is left at 1 ms is the mechanics' coupling, not the circuit: the circuit with 10
    substeps a step, or with Newton rtol = 1e-9, rings at the same frequency within 1e-6
    (measured: 6e-9 and 0; the closed chambers' rates do not depend on their states, so
    Newton is exact at once and SDIRK2 only integrates ln V(t) over a step in which the
    piston moves at a constant velocity)."""
    f_ref, frac_ref = reference_ring()
    assert 30.0 < f_ref < 32.0 and 0.35 < frac_ref < 0.45
    f1, frac1 = ring(1e-3)
    f2, frac2 = ring(1e-4)
    assert f1 == pytest.approx(f2, rel=0.01)
    assert abs(frac1 - frac2) < 0.02
    for f, frac in ((f1, frac1), (f2, frac2)):
        assert f == pytest.approx(f_ref, rel=0.01)
        assert abs(frac - frac_ref) < 0.02
    for solver in ("solver substeps=10;", "solver rtol=1e-9;"):
        f3, frac3 = ring(1e-3, solver=solver)
        assert f3 == pytest.approx(f1, rel=1e-6)
        assert frac3 == pytest.approx(frac1, abs=1e-6)


def stop_rig() -> excahyd.Circuit:
    """The rig with its supply: a 60 cm^3/rev pump at 157 rad/s (1.5e-3 m^3/s) and an 18 MPa
    relief, a section with its centre bypass closed (closed centre) and small metering edges
    (A->T, B->T 6e-5 m^2) whose spool closes in a few tau = 5 ms, 1 L hoses to each port,
    no cylinder friction (the ringing then lasts, and with it the visits to vapour)."""
    c = excahyd.Circuit(
        f"excahyd 1; fluid alpha=0 beta={BETA} pvap=0; tank T; node P V=1e-3; node A V=1e-3; "
        "node B V=1e-3; pump H1 in=T out=P D=60e-6 speed=157.08 etav=0.95 prated=16e6; "
        "relief KP1 in=P out=T pcrack=18e6 pfull=20e6 amax=2e-5; "
        "section V1 P=P T=T A=A B=B C=P D=T amax_CD=0 amax_AT=6e-5 amax_BT=6e-5 tau=0.005; "
        f"cylinder C A=A B=B bore={BORE} rod={ROD} stroke=0.6 x0=0.45 VdA=1e-4 VdB=1e-4 "
        "Fpre=0 fc=0 b=0")
    c.set_pressure("A", (M * G + 0.5e6 * AB) / AA)
    c.set_pressure("B", 0.5e6)
    return c


def retract_and_stop(h: float, t_stop: float = 0.25, t_end: float = 0.6):
    c = stop_rig()
    c.set("V1.cmd", -1.0)
    v, pa, pb = 0.0, [], []
    for k in range(round(t_end / h)):
        if k == round(t_stop / h):
            c.set("V1.cmd", 0.0)
        v += h * (c["C.F"] - M * G) / M
        c.set("C.v", v)
        c.step(h)
        if k >= round(t_stop / h):
            pa.append(c["A.p"])
            pb.append(c["B.p"])
    assert c["solver.fails"] == 0
    pa, pb = np.array(pa), np.array(pb)
    peaks = [pa[i] for i in range(1, len(pa) - 1) if pa[i - 1] <= pa[i] > pa[i + 1]
             and pa[i] > 2.5e6]
    # time at vapour from 50 ms after the stop (the spool is shut: B is a closed chamber,
    # whose potential is smooth in time) to the end
    t = t_stop + h * (np.arange(len(pb)) + 1)
    frac = time_below(t, phi(pb), t_stop + 0.05, t[-1]) / (t[-1] - t_stop - 0.05)
    return np.array(peaks[:4]), frac


def test_retract_and_stop_peak_pressures():
    """Retracting at full command the mass runs down at 0.26 m/s (pump-limited: 1.5e-3/AB
    = 0.27 m/s), and at t = 0.25 s (x = 0.39 m) the spool closes: the cap chamber stops the
    mass against its oil spring while the rod chamber, expanding, falls to vapour. By hand:
    VA = 1e-4 + AA 0.39 + 1e-3 (hose) = 5.5e-3 m^3, k_A = beta AA^2/VA = 3.7e7 N/m, and the
    2 t at 0.26 m/s (70 J) raise pA by sqrt(2 E k_A)/AA = 6.4 MPa over the 1.7 MPa that
    holds the load: 8.1 MPa. The mass then rings on the chambers, its rod chamber at vapour
    for a quarter of each cycle. Requirements: the first four cap-pressure peaks at h = 1 ms
    within 2 % of those at 0.1 ms, and the time at vapour within 2 points. Measured: peaks
    8.02, 8.04, 8.03, 8.04 MPa, at most 0.11 % from 0.1 ms; at vapour 25.1 % at both steps
    (integrating the pressure: peaks up to 2.0 % off, 33.2 % at vapour against 25.8 %)."""
    p1, frac1 = retract_and_stop(1e-3)
    p2, frac2 = retract_and_stop(1e-4)
    assert len(p1) == len(p2) == 4
    assert 7.5e6 < p1[0] < 8.5e6
    np.testing.assert_allclose(p1, p2, rtol=0.02)
    assert 0.15 < frac2 < 0.35
    assert abs(frac1 - frac2) < 0.02


def test_closed_chamber_with_entrained_air_conserves_its_oil():
    """The same prescribed piston on the shipped fluid (alpha = 0.005 of air at atmospheric
    pressure, n = 1.4): the rod chamber falls from 0.3 MPa to about -70 kPa as its air
    expands (by hand: the air, a (pa/P)^(1/n) = 0.2 % of the oil at 0.4 MPa absolute, takes
    up the 1 % of volume the piston adds at P = pa (0.005/0.012)^1.4 = 0.29 pa). The
    potential is then the engine's table of the entrained-air formula, and the oil is
    L = V exp(phi(p)) with phi(p) = int_0^p dp/E(p) of the formula, by quadrature here (the
    table's modulus is within 1e-8 of the formula, test_components.py, which moves L by
    1e-8 of phi V ~ 2e-13 m^3). Requirement as for alpha = 0: drift below 1e-9 m^3 per cycle
    at h = 1 ms. Measured: 1.4e-15 m^3 per cycle, p down to -73 kPa (integrating the
    pressure: 8e-8 m^3 per cycle)."""
    from scipy.integrate import quad

    n_, a_ = 1.4, 0.005

    def e_air(p: float) -> float:
        big_p = PA + p
        return BETA * (1 + a_ * (PA / big_p) ** (1 / n_)) / (
            1 + a_ * PA ** (1 / n_) * BETA / (n_ * big_p ** ((n_ + 1) / n_)))

    def phi_air(p: float) -> float:
        return quad(lambda s: 1.0 / e_air(s), 0.0, p, epsabs=1e-16, epsrel=1e-13, limit=200)[0]

    c = excahyd.Circuit(
        f"excahyd 1; fluid alpha={a_} n={n_} beta={BETA}; tank T; "
        f"cylinder C A=A B=B bore={BORE} rod={ROD} stroke={STROKE} x0={X0} VdA={VDA} "
        f"VdB={VDB} Fpre=0 fc=0 b=0")
    c.set_pressure("A", PA0)
    c.set_pressure("B", PB0)
    h, f, amp, ncyc = 1e-3, 18.0, 4e-3, 4
    w = 2 * math.pi * f
    x = X0
    oil, pmin = [], np.inf
    for k in range(round(ncyc / f / h) + 1):
        oil.append(c["B.V"] * math.exp(phi_air(c["B.p"])))
        pmin = min(pmin, c["B.p"])
        x1 = X0 + amp * math.sin(w * (k + 1) * h)
        c.set("C.v", (x1 - x) / h)
        x = x1
        c.step(h)
    assert c["solver.fails"] == 0
    assert -80e3 < pmin < -60e3
    oil = np.array(oil)
    assert abs(oil[-1] - oil[0]) / ncyc < 1e-9
    assert np.ptp(oil) < 1e-10
