"""Physics tests of the hydraulic line with wave dynamics (csrc/elements/lines.c, `line`).

The expected numbers come from the type's documented equations: N segments of length
l = L/N, inertance Ls = rho l/A, laminar resistance R = 128 mu l/(pi d^4), inner
capacitances C = A l/beta (alpha = 0: constant modulus, rigid wall), the end halves A l/2 in
the end nodes; derivations next to the assertions. SI units.
"""

from __future__ import annotations

import math

import excahyd
import numpy as np
import pytest
from excahyd.circuit import NetlistError
from excahyd.energy import energy_balance
from helpers import NU, RHO, circuit

BETA = 1.5e9  # Pa
FLUID = f"fluid alpha=0 beta={BETA!r}"
C0 = math.sqrt(BETA / RHO)  # m/s, wave speed of the rigid line: 1313 m/s


def ringing(n_seg: int, length: float, d: float, h: float, t_end: float) -> np.ndarray:
    """Pressure at the closed end B of a line fed by tank T at 5 MPa, B starting at 6 MPa
    (the inner points on the straight line between), sampled after every step of h."""
    c = circuit(FLUID, "tank T p=5e6", "node B V=1e-12 p0=6e6",
                f"line H a=T b=B L={length!r} d={d!r} N={n_seg}")
    out = np.empty(round(t_end / h))
    for k in range(len(out)):
        c.step(h)
        out[k] = c["B.p"]
    assert c["solver.fails"] == 0
    return out


def peak_frequency(v: np.ndarray, h: float) -> float:
    """Frequency (Hz) of the strongest spectral line of v: Hann window, 64x zero padding,
    parabolic interpolation of the peak's magnitude (bias far below 1e-6 of the frequency
    for a tone whose neighbours lie at 3x its frequency)."""
    n = len(v)
    spec = np.abs(np.fft.rfft((v - v.mean()) * np.hanning(n), 64 * n))
    k = int(np.argmax(spec))
    a, b, c = spec[k - 1], spec[k], spec[k + 1]
    return (k + 0.5 * (a - c) / (a - 2 * b + c)) / (64 * n * h)


def test_quarter_wave_resonance() -> None:
    """A line closed at one end and fed by a fixed pressure rings at c/(4L).

    Hand: L = 5 m, d = 20 mm, c = sqrt(1.5e9/870) = 1313 m/s: c/(4L) = 65.65 Hz. The lumped
    chain (mirrored about the closed end: 2N segments between fixed pressures, whose
    lowest mode is w = (2/sqrt(Ls C)) sin(pi/(4N)), 1/sqrt(Ls C) = c/l) rings at
    f_N = (c N/(pi L)) sin(pi/(4N)): low by 1 - sin(x)/x, x = pi/(4N): 1.03e-3 at N = 10,
    2.57e-4 at N = 20, so both are within 1 % of c/(4L) and the error falls as 1/N^2
    (ratio 4.0). Friction damps the mode at a = R/(2 Ls) = 16 nu/d^2 = 1.84 1/s and lowers
    the frequency to sqrt(w^2 - a^2) (1e-5 relative). Measured: the spectral peak of the
    closed end's pressure over 0.3 s (20 periods) at h = 10 us (h w1 = 4e-3: SDIRK2's
    phase error ~(h w)^2/12 ~ 1e-6; the highest mode of N = 20, 2c/l = 1.05e4 rad/s, has
    h w = 0.1: resolved). Tolerance 1e-5 on f_N (the peak estimate and the integrator),
    observed 9e-7.
    """
    length, d, h = 5.0, 0.02, 1e-5
    alpha = 16 * NU / d**2
    f0 = C0 / (4 * length)
    assert f0 == pytest.approx(65.65, rel=1e-4)
    errs = {}
    for n_seg in (10, 20):
        w = 2 * C0 * n_seg / length * math.sin(math.pi / (4 * n_seg))
        f_n = math.sqrt(w**2 - alpha**2) / (2 * math.pi)
        fm = peak_frequency(ringing(n_seg, length, d, h, 0.3), h)
        assert fm == pytest.approx(f_n, rel=1e-5), n_seg
        errs[n_seg] = f0 - fm
        assert 0 < errs[n_seg] < 0.01 * f0
    assert errs[10] / f0 == pytest.approx(1.03e-3, rel=0.02)
    assert errs[20] / f0 == pytest.approx(2.57e-4, rel=0.05)
    assert 3.8 <= errs[10] / errs[20] <= 4.1


def test_large_steps_damp_the_waves() -> None:
    """SDIRK2 is L-stable: at h far above the segments' travel time the waves are damped,
    not resolved. Hand: friction alone decays the ringing as exp(-a t), a = 1.84 1/s
    (test above): over 0.1 s to 83 % of its amplitude. At h = 2 ms (h w1 = 0.8, h w_max =
    2c/l h = 10 for N = 10, l = 0.5 m) the swing of the closed end's pressure in the last
    20 ms of 0.2 s is below 10 % of the first swing (observed 1.8 %); at h = 10 us more than
    half is left (exp(-1.84 * 0.18) = 72 % for the fundamental; the swing also holds the
    higher modes, whose peaks add up less once they drift apart in phase, their lumped
    frequencies not being exact odd multiples of the fundamental's: observed 62 %)."""
    def swing(v: np.ndarray, h: float) -> float:
        k = round(0.02 / h)
        return float(np.ptp(v[-k:]) / np.ptp(v[:k]))

    assert swing(ringing(10, 5.0, 0.02, 2e-3, 0.2), 2e-3) < 0.1
    assert swing(ringing(10, 5.0, 0.02, 1e-5, 0.2), 1e-5) > 0.5


def test_steady_laminar_pressure_drop() -> None:
    """Steady flow: dp = 128 mu L Q/(pi d^4), the inner points on a straight line.

    Hand: Q = 1e-5 m^3/s from a flow source through L = 5 m of d = 5 mm to the tank;
    mu = rho nu = 0.04002 Pa s: dp = 128 * 0.04002 * 5 * 1e-5/(pi * 6.25e-10) = 1.3044e5 Pa.
    Laminar: v = Q/A = 0.51 m/s, Re = v d/nu = 55. Settling: the flow's oscillation decays at
    16 nu/d^2 = 29 1/s, node A's RC (C = 6.7e-14 m^3/Pa, R_total = 1.3e10 Pa s/m^3) is 1 ms:
    after 1 s the remainder is exp(-29) (and L-stable steps of 1 ms damp the waves). The
    middle point (N = 10: point 5, x = L/2) carries dp/2. Tolerance 1e-5: Newton's (1 Pa +
    1e-6 p).
    """
    q, length, d = 1e-5, 5.0, 5e-3
    dp = 128 * RHO * NU * length * q / (math.pi * d**4)
    assert dp == pytest.approx(1.3044e5, rel=1e-4)
    c = circuit(FLUID, "tank T", "node A V=1e-4", f"flowsource S in=T out=A Q={q!r}",
                f"line H a=A b=T L={length!r} d={d!r} N=10")
    c.step(1e-3, 1000)
    assert c["A.p"] == pytest.approx(dp, rel=1e-5)
    assert c["H.dp"] == pytest.approx(dp, rel=1e-5)
    assert c["H.pmid"] == pytest.approx(dp / 2, rel=1e-5)
    assert c["H.Qa"] == pytest.approx(q, rel=1e-5)
    assert c["H.Qb"] == pytest.approx(q, rel=1e-5)


def test_energy_books_close() -> None:
    """Work put in = line friction + line storage + nodes + orifice + tank, to round-off;
    at steady flow the line stores its kinetic energy and its inner points' compression.

    The line's books: sum q_k (p_{k-1} - p_k) = p_a q_1 - p_b q_N - sum p_i (q_i - q_{i+1})
    (summation by parts), so the power entering at the ends less friction is the kinetic
    energy's rate plus the inner points' compression: pointwise, hence to round-off in the
    accumulators (1e-9 asked). At steady flow Q: Ek = N Ls Q^2/2 (the signal), and the
    compression energy of the inner points, int p C dp = C p_i^2/2 with
    p_i = p_A - (p_A - p_B) i/N. Steady: the slowest mode is the circuit's RC (the line's
    and the nodes' 1.4e-13 m^3/Pa against the orifice's G = Q/(2 dp) = 1.8e-12 m^3/(s Pa)
    at dp = 2.8 MPa): 0.08 s, so after 2 s exp(-25). The accumulated Es meets the state's
    energy to the scheme's quadrature error of p dp/dt and q dq/dt, which is not small
    where the steps (1 ms) do not resolve the waves (h w1 = 0.4, h w_max = 5: the ramp's
    waves are damped, not followed): observed 2.6e-6 of Es at 1 ms, 2.1e-6 at 0.5 ms,
    5e-7 at 0.25 ms; tolerance 1e-5.
    """
    q, length, d, n_seg = 1e-5, 5.0, 5e-3, 10
    c = circuit(FLUID, "tank T", "node A V=1e-4", "node B V=1e-5",
                f"flowsource S in=T out=A table=[0:0, 0.05:{q!r}]",
                f"line H a=A b=B L={length!r} d={d!r} N={n_seg}",
                "orifice O in=B out=T area=2e-7")
    c.step(1e-3, 2000)
    s = c.signals()
    w = s["S.W"]
    total = s["H.E"] + s["H.Es"] + s["A.E"] + s["B.E"] + s["O.E"] + s["T.E"]
    assert w > 0.1
    assert abs(w - total) <= 1e-9 * w
    assert abs(energy_balance(s, c).residual) <= 1e-9 * w
    area = math.pi / 4 * d**2
    l_seg = length / n_seg
    ls = RHO * l_seg / area
    assert s["H.Ek"] == pytest.approx(n_seg * ls * q**2 / 2, rel=1e-5)
    cap = area * l_seg / BETA
    pa, pb = s["A.p"], s["B.p"]
    comp = sum(cap * (pa - (pa - pb) * i / n_seg) ** 2 / 2 for i in range(1, n_seg))
    assert s["H.Es"] == pytest.approx(s["H.Ek"] + comp, rel=1e-5)


@pytest.mark.parametrize(
    ("stmt", "param", "text"),
    [("line H a=A b=T L=5 d=0.01 N=2.5", "N", "whole number"),
     ("line H a=A b=A L=5 d=0.01", "b", "same node"),
     ("line H a=A b=T L=5 d=0.01 N=101", "N", "outside the valid range")],
)
def test_bad_parameters(stmt: str, param: str, text: str) -> None:
    """Invalid lines are refused with a message naming the element and the parameter."""
    with pytest.raises(NetlistError) as ei:
        excahyd.Circuit(f"excahyd 1\ntank T\nnode A V=1e-4\n{stmt}\n")
    msg = str(ei.value)
    assert "H" in msg and f"'{param}'" in msg and text in msg, msg
