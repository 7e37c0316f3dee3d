"""Physics tests of the gas-charged accumulator (csrc/elements/storage.c, `accumulator`).

Every expected number comes from the documented equations (the type's doc string): the
polytropic law `(pgas + pa) Vgas^n = (p0 + pa) V0^n`, the oil volume
`Voil = V0 (1 - ((p0 + pa)/(pgas + pa))^(1/n))` above the precharge, the smoothed corner
`pgas = p0 + (x + w)^2/(4 w)` for |x = p - p0| < w, w = 0.01 (p0 + pa), the content
`X(p) = Vport (p - p0)/beta + Voil(p)` (the state, `dX/dt = Q`) and the orifice law of the
inlet; the derivations sit next to the assertions. The fluid is `alpha=0 beta=1.5e9`, so the
nodes' capacitance V/beta is constant too. The oil volume that has entered the accumulator
between pressures p1 and p2 is X(p2) - X(p1).
"""

from __future__ import annotations

import math

import excahyd
import pytest
from excahyd.energy import energy_balance
from helpers import CD, RHO, bisect, circuit, orifice_q, series_area
from scipy.integrate import quad

BETA = 1.5e9  # Pa
PA = 101325.0  # Pa, fluid patm default
FLUID = f"fluid alpha=0 beta={BETA!r}"
P0, V0, VPORT = 2e6, 1e-3, 1e-5  # precharge (Pa), gas volume at precharge (m^3), port (m^3)
W = 0.01 * (P0 + PA)  # Pa, half-width of the smoothed corner


def pgas(p: float, p0: float = P0) -> float:
    """Gas pressure (gauge) at oil pressure p: the smoothed corner at p0, Pa."""
    w = 0.01 * (p0 + PA)
    x = p - p0
    if x <= -w:
        return p0
    if x >= w:
        return p
    return p0 + (x + w) ** 2 / (4 * w)


def voil(p: float, n: float, p0: float = P0, v0: float = V0) -> float:
    """Oil volume in the accumulator at oil pressure p (m^3): the polytropic law."""
    return v0 * (1.0 - ((p0 + PA) / (pgas(p, p0) + PA)) ** (1.0 / n))


def content(p: float, n: float, p0: float = P0, v0: float = V0) -> float:
    """The accumulator's oil content at oil pressure p, m^3: X = Vport (p - p0)/beta + Voil."""
    return VPORT * (p - p0) / BETA + voil(p, n, p0, v0)


def stored(p1: float, p2: float, n: float) -> float:
    """Energy stored from oil pressure p1 to p2, J: int p dX = [p X] - int X dp (by parts,
    so that only X is needed; the corner's points are passed to the quadrature)."""
    pts = [q for q in (P0 - W, P0 + W) if min(p1, p2) < q < max(p1, p2)]
    ix = quad(lambda p: content(p, n), p1, p2, points=pts or None, epsabs=0, epsrel=1e-13)[0]
    return p2 * content(p2, n) - p1 * content(p1, n) - ix


def gas_work(p: float, n: float) -> float:
    """Work done on the gas from precharge to oil pressure p, gauge, J:
    int (Pg - pa) dVoil = P0 V0 ((V0/Vg)^(n-1) - 1)/(n-1) - pa Voil (P0 V0 ln(V0/Vg), n = 1),
    from Pg Vg^n = P0 V0^n."""
    vo = voil(p, n)
    big = P0 + PA
    ratio = V0 / (V0 - vo)
    f = math.log(ratio) if n == 1.0 else (ratio ** (n - 1) - 1) / (n - 1)
    return big * V0 * f - PA * vo


# charge: 1e-3 m^3/s for 0.4 s, ramped down to 0 over 50 ms: 4.25e-4 m^3 delivered
CHARGE = "table=[0:1e-3, 0.4:1e-3, 0.45:0]"
QTOT = 1e-3 * 0.4 + 0.5 * 1e-3 * 0.05
VNODE = 1e-4  # m^3, the node between source and accumulator


def charged(n: float, h: float = 1e-3, extra: str = "") -> excahyd.Circuit:
    """Flow source -> node P -> accumulator A, stepped over 0.6 s (charge, then rest)."""
    c = circuit(FLUID, "solver rtol=1e-9", "tank T", f"node P V={VNODE!r}",
                f"flowsource S in=T out=P {CHARGE}",
                f"accumulator A port=P p0={P0!r} V0={V0!r} n={n!r} area=1e-4", extra)
    c.step(h, round(0.6 / h))
    return c


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_charged_to_the_polytropic_law(n: float) -> None:
    """Charged by a known volume, at rest, the accumulator holds the oil the gas law says.

    Hand: of the 4.25e-4 m^3 delivered (the ramp's kinks fall on step boundaries and
    SDIRK2's quadrature is exact on linear pieces: T.Vin to round-off), the node keeps
    V p/beta and the accumulator X(p) - X(0) (module doc); p solves
    QTOT = VNODE p/beta + X(p) - X(0) (bisection). Nearly all of it is in the bladder
    (the node keeps 3e-7 m^3, the port 4e-8): Voil = 4.25e-4 m^3, Vgas = 5.75e-4 m^3, so
    n = 1.4 gives p + pa = 2.101 MPa (1/0.575)^1.4 = 4.56 MPa, p = 4.45 MPa; n = 1
    (isothermal, a softer gas) 2.101/0.575 = 3.65 MPa, p = 3.55 MPa. At rest the node and the inside
    share p (no flow through the inlet). The gas law holds by construction: pgas Vgas^n
    against p0 V0^n and Voil against its closed form to round-off. The content is the
    integral of the inflow, so p is exact but for Newton's tolerance (rtol 1e-9 here, a
    1e-3 Pa floor): 1 Pa, far above what is observed (1e-6 Pa), and the same at h and h/4.
    """
    ps = []
    for h in (1e-3, 2.5e-4):
        c = charged(n, h)
        p = c["A.p"]
        assert c["P.p"] == pytest.approx(p, abs=1e-3)  # at rest: no flow through the inlet
        assert abs(c["A.Q"]) < 1e-12
        vg = c["A.Vgas"]
        assert c["A.pgas"] == p  # far above the corner
        assert (c["A.pgas"] + PA) * vg**n == pytest.approx((P0 + PA) * V0**n, rel=1e-12)
        assert c["A.Voil"] == pytest.approx(voil(p, n), rel=1e-12)
        assert c["A.Voil"] + vg == pytest.approx(V0, rel=1e-15)
        assert -c["T.Vin"] == pytest.approx(QTOT, rel=1e-12)
        assert c["A.Vin"] + c["P.Vin"] == pytest.approx(QTOT, rel=1e-12)
        # the inflow's accumulator takes the last Newton iterate's flows, the content the
        # final update: they differ by at most the increments, 2 stages a step, each within
        # the content's tolerance (Vport/beta * 1 Pa, scaled by rtol/1e-6) + rtol X
        newton = 2 * round(0.6 / h) * (VPORT / BETA * 1e-3 + 1e-9 * QTOT)
        assert abs(c["A.Vin"] - (content(p, n) - content(0.0, n))) <= newton
        ps.append(p)
    hand = bisect(lambda q: VNODE * q / BETA + content(q, n) - content(0.0, n) - QTOT, 0.0,
                  2e7, tol=1e-7)
    for p in ps:
        assert abs(p - hand) <= 1.0, (p, hand)
    if n == 1.4:
        assert hand == pytest.approx(4.45e6, rel=0.01)
        assert voil(hand, n) == pytest.approx(4.25e-4, rel=0.01)
    else:
        assert hand == pytest.approx(3.55e6, rel=0.01)


def test_no_oil_below_the_precharge() -> None:
    """Below p0 - w the bladder rests on its poppet: the accumulator takes only the port's
    oil compression, X = Vport (p - p0)/beta. Hand: 1e-4 m^3/s into node V = 1e-4 m^3 with
    the accumulator (Vport = 1e-5 m^3) raises p at Q beta/(V + Vport) = 1.3636e9 Pa/s;
    after 1 ms (h = 0.1 ms) the node is at 1.3636 MPa < p0 - w = 1.98 MPa, so Voil = 0,
    pgas = p0. Node and inside share the inflow as their capacitances, the inside's share
    Vport/(V + Vport) Q = 9.09e-6 m^3/s through 1e-4 m^2: the laminar part of the orifice
    law (pt = 423 Pa), a drop of 50 Pa (solved from the law by bisection). Tolerances:
    the node's p to 1e-5 (the inside's lag keeps 50 Pa * Vport/beta of oil in the node,
    moving its p by 5 Pa, 4e-6), the inlet's drop to 1 % (the inside's time constant C/G =
    3.7e-8 s: quasi-static at every step)."""
    c = circuit(FLUID, "tank T", "node P V=1e-4", "flowsource S in=T out=P Q=1e-4",
                f"accumulator A port=P p0={P0!r} V0={V0!r} area=1e-4")
    c.step(1e-4, 10)
    assert c["P.p"] == pytest.approx(1e-4 * BETA / 1.1e-4 * 1e-3, rel=1e-5)
    q_in = 1e-4 * VPORT / (1e-4 + VPORT)
    drop = bisect(lambda d: orifice_q(d, 1e-4) - q_in, 0.0, 1e4, tol=1e-6)
    assert drop == pytest.approx(50.0, rel=0.02)
    assert c["P.p"] - c["A.p"] == pytest.approx(drop, rel=0.01)
    assert c["A.Voil"] == 0.0 and c["A.pgas"] == P0
    # the content is linear here: the inflow is Vport/beta times the rise, to Newton's
    # tolerance: the inflow accumulator takes the last iterate's flow, whose node pressure
    # is within 1 Pa + 1e-6 p of the final one, through the inlet's conductance G (its
    # slope at the drop): 20 stages of at most 1e-4 s each
    g = (orifice_q(drop + 1.0, 1e-4) - orifice_q(drop - 1.0, 1e-4)) / 2.0
    newton = 20 * g * (1.0 + 1e-6 * c["P.p"]) * 1e-4
    assert abs(c["A.Vin"] - VPORT * c["A.p"] / BETA) <= newton


def test_discharge_time_through_the_inlet() -> None:
    """A charged accumulator empties through its small inlet and an orifice to tank.

    Circuit: node P (V = 1e-5 m^3, p0 = 10 MPa, so the accumulator starts charged at 10 MPa),
    accumulator V0 = 1e-4 m^3, p0 = 2 MPa, n = 1.4, inlet 2e-6 m^2; orifice P -> T 1e-5 m^2.
    Node P is small (C = 7e-15 m^3/Pa against the accumulator's 2e-12) and follows
    quasi-statically: both orifices in series pass Q = Cd Aeff sqrt(2 p/rho), Aeff =
    a1 a2/sqrt(a1^2 + a2^2) = 1.961e-6 m^2 (turbulent: p >> pt). The content falls at Q,
    dX = X'(p) dp, so the time from 10 MPa to 4 MPa is t = int_4^10 X'(p)/Q(p) dp
    (X' by central differences of the closed form, 1 Pa apart). The node's own content
    (p_P = (Aeff/a_out)^2 p = 4 % of p; 1e-5 * 0.24 MPa/1.5e9 = 1.6e-9 m^3 against the
    5.3e-5 m^3 released) is left out: 3e-5. Rough hand check of the magnitude: Voil falls
    from 6.7e-5 to 3.9e-5 m^3 (the law at 10 and 4 MPa) at ~1.5e-4 m^3/s (Q at 6 MPa):
    0.19 s. Tolerance 1e-3 relative: the crossing interpolated linearly within a 1 ms step
    (dp/dt changes by < 1 % over a step: 1e-5 of the time), the node's content, the
    integration error.
    """
    c = circuit(FLUID, "solver rtol=1e-9", "tank T", "node P V=1e-5 p0=10e6",
                "accumulator A port=P p0=2e6 V0=1e-4 n=1.4 area=2e-6",
                "orifice O in=P out=T area=1e-5")
    aeff = series_area(2e-6, 1e-5)

    def cap(p: float) -> float:
        def x(q: float) -> float:
            return VPORT * (q - 2e6) / BETA + voil(q, 1.4, 2e6, 1e-4)
        return (x(p + 1.0) - x(p - 1.0)) / 2.0

    hand = quad(lambda p: cap(p) / (CD * aeff * math.sqrt(2 * p / RHO)), 4e6, 10e6,
                epsrel=1e-10)[0]
    assert hand == pytest.approx(0.19, rel=0.15)
    h, t, prev = 1e-3, 0.0, c["A.p"]
    assert prev == pytest.approx(10e6, rel=1e-12)
    while True:
        c.step(h)
        t += h
        p = c["A.p"]
        if p <= 4e6:
            cross = t - h * (4e6 - p) / (prev - p)
            break
        prev = p
    assert cross == pytest.approx(hand, rel=1e-3)


def test_energy_books_close() -> None:
    """Work put in = inlet loss + energy stored (accumulator Es, node, tank) + orifice
    loss, to round-off; the stored energy is int p dX, the gas's work plus the port oil's.

    The books: the node loses p_P Q to the inlet, the inlet dissipates (p_P - p) Q, the
    accumulator stores p Q: pointwise identities, and the integrator applies one linear
    formula to every accumulator, so the balance holds to round-off (1e-9 asked).
    energy_balance counts the accumulator's Es as stored energy.
    Es = int p Q dt = int p dX from 0 to the final p (module's `stored`, quadrature of the
    closed form X): met to the quadrature error of p dX/dt, which the step where the charge
    passes the corner (X' jumps 5e4-fold within 2 w, far inside one step) dominates, so it
    falls only about as h; tolerance 1e-5 of Es (observed 3e-7 at 1 ms, 1.4e-7 at 0.5 ms).
    Above the corner p = pgas, so int p dX = Eg + Vport (p^2 - p0^2)/(2 beta) + the corner's
    share: between p0 - w and p0 + w, p differs from pgas by at most w/4 = 5.3 kPa over the
    volume Voil(p0 + w) = 1.4e-5 m^3: 0.08 J at most; and from 0 to p0 - w the port oil
    stores Vport ((p0 - w)^2 - 0)/(2 beta) less its share above. So
    |Es - Eg - Vport p^2/(2 beta)| <= 0.08 J + (Es's own error).
    """
    n = 1.4
    for h in (1e-3, 5e-4):
        c = charged(n, h, extra="orifice O in=P out=T area=1e-7")
        s = c.signals()
        w = s["S.W"]
        total = s["A.E"] + s["A.Es"] + s["P.E"] + s["T.E"] + s["O.E"]
        assert abs(w - total) <= 1e-9 * w
        b = energy_balance(s, c)
        assert b.stored == pytest.approx(s["A.Es"] + s["P.E"] + s["T.E"], rel=1e-15)
        assert abs(b.residual) <= 1e-9 * w
        assert s["A.E"] > 0 and s["O.E"] > 0
        p = s["A.p"]
        assert s["A.Eg"] == pytest.approx(gas_work(p, n), rel=1e-9)
        hand = stored(0.0, p, n)
        assert s["A.Es"] == pytest.approx(hand, rel=1e-5)
        err = abs(s["A.Es"] - hand)
        corner = W / 4 * voil(P0 + W, n)
        assert corner < 0.1
        assert abs(s["A.Es"] - s["A.Eg"] - VPORT * p**2 / (2 * BETA)) <= corner + err
