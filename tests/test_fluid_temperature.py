"""Oil properties at a temperature (`fluid T= grade= nu100= alphaT=`): the Walther viscosity law
of ASTM D341 through the grade's 40 degC and the given 100 degC viscosity, the density's
thermal expansion from 15 degC, and what they move: the orifice's laminar transition
(pt = rho/2 (Re_c nu/(Cd Dh))^2) and a clearance leak (pi d c^3/(12 rho nu L)).

The fluid's nu and rho are observed through flows between tanks (algebraic): the turbulent
orifice law Q = Cd A sqrt(2 dp/rho) gives rho alone, the laminar one (dp well below pt) rho nu.
"""

from __future__ import annotations

import math

import pytest
from excahyd import NetlistError
from helpers import algebraic, circuit, orifice_q, transition_pressure, turbulent_q

ROUND = 1e-12  # closed forms evaluated by both sides: round-off only
A_OR = 1e-5  # m^2
RHO15 = 870.0  # kg/m^3, the default rho, taken at 15 degC when T is given
ALPHA_T = 6.5e-4  # 1/K, the default alphaT
VG46 = "grade=46 nu100=6.8e-6"  # ISO VG 46 of viscosity index about 100


def rho_at(t_k: float) -> float:
    """rho15 (1 - alphaT (T - 288.15)), kg/m^3."""
    return RHO15 * (1.0 - ALPHA_T * (t_k - 288.15))


def flow(fluid: str, dp: float) -> float:
    """Flow (m^3/s) of orifice O1 (A_OR) from a tank at dp to one at 0, with this fluid."""
    c = algebraic(f"fluid {fluid}", "tank T", f"tank T1 p={dp!r}", "tank T2",
                  f"orifice O1 in=T1 out=T2 area={A_OR!r}")
    return c["O1.Q"]


@pytest.mark.parametrize(("t_k", "nu"), [(313.15, 46e-6), (373.15, 6.8e-6)])
def test_the_fit_passes_through_its_two_points(t_k: float, nu: float) -> None:
    """At 40 degC the viscosity is the grade's (46 cSt), at 100 degC nu100: the Walther line
    A - B log10(T) returns the W it was fitted through, to round-off (the double exponential
    amplifies a relative error of W by ln(10)^2 log10(Z) ~ 9: still ~1e-15).
    rho: 870 (1 - 6.5e-4 25) = 855.8625 at 313.15 K, 870 (1 - 6.5e-4 85) = 821.9325 at 373.15 K,
    seen in the turbulent flow at 5 MPa (far above pt ~ 4 kPa). nu: in the laminar flow at
    dp = 50 Pa (pt = rho/2 (150 nu/(0.62 3.568e-3))^2 = 4163 Pa at 40 degC, 87.4 Pa at 100
    degC: u = 0.012 and 0.57, both laminar)."""
    fluid = f"T={t_k!r} {VG46}"
    rho = rho_at(t_k)
    assert rho == pytest.approx({313.15: 855.8625, 373.15: 821.9325}[t_k], rel=ROUND)
    assert flow(fluid, 5e6) == pytest.approx(turbulent_q(5e6, A_OR, rho=rho), rel=ROUND)
    assert 50.0 < 0.6 * transition_pressure(A_OR, rho=rho, nu=nu)
    assert flow(fluid, 50.0) == pytest.approx(orifice_q(50.0, A_OR, rho=rho, nu=nu), rel=ROUND)


def test_walther_at_60_degc() -> None:
    """VG 46, nu100 = 6.8 cSt, at 60 degC (333.15 K), by hand (ASTM D341, Z = nu + 0.7):
    W40 = log10 log10 46.7 = log10 1.669317 = 0.2225388, W100 = log10 log10 7.5 = log10 0.875061
    = -0.0579615; B = (W40 - W100)/(log10 373.15 - log10 313.15) = 0.2805003/0.0761320 = 3.684444;
    W60 = W40 - B (log10 333.15 - log10 313.15) = 0.2225388 - 3.684444 0.0268876 = 0.1234737;
    Z = 10^(10^0.1234737) = 10^1.328843 = 21.32275; nu = 20.62275 cSt (data sheets of VG 46
    oils of VI ~100 give about 20-21 cSt at 60 degC). rho = 870 (1 - 6.5e-4 45) = 844.5525.
    At dp = 50 Pa (pt = 825 Pa) Q is laminar, nearly proportional to 1/nu: the 7 digits of the
    hand value hold it to 1e-6."""
    rho, nu = 844.5525, 20.62275e-6
    assert rho_at(333.15) == pytest.approx(rho, rel=ROUND)
    q = flow(f"T=333.15 {VG46}", 50.0)
    assert q == pytest.approx(orifice_q(50.0, A_OR, rho=rho, nu=nu), rel=1e-6)
    # and not the 40 degC viscosity: 46/20.6 more flow
    assert q > 2.0 * orifice_q(50.0, A_OR, rho=rho, nu=46e-6)


def test_the_laminar_transition_moves_with_nu() -> None:
    """pt = rho/2 (Re_c nu/(Cd Dh))^2 ~ rho nu^2: 4163 Pa at 40 degC, 87.4 Pa at 100 degC.
    dp = 1 kPa lies in the laminar cubic at 40 degC (u = 0.2402: Q = Qt u (5 - u^2)/4 against
    the turbulent law's Qt sqrt(u), a ratio sqrt(u) (5 - u^2)/4 = 0.6056) and on the turbulent
    law at 100 degC."""
    dp = 1e3
    pt40 = transition_pressure(A_OR, rho=rho_at(313.15), nu=46e-6)
    pt100 = transition_pressure(A_OR, rho=rho_at(373.15), nu=6.8e-6)
    assert pt40 == pytest.approx(4163.0, rel=1e-3) and pt100 == pytest.approx(87.4, rel=1e-3)
    q40 = flow(f"T=313.15 {VG46}", dp)
    q100 = flow(f"T=373.15 {VG46}", dp)
    assert q40 == pytest.approx(orifice_q(dp, A_OR, rho=rho_at(313.15), nu=46e-6), rel=ROUND)
    assert q40 / turbulent_q(dp, A_OR, rho=rho_at(313.15)) == pytest.approx(0.6056, rel=1e-4)
    assert q100 == pytest.approx(turbulent_q(dp, A_OR, rho=rho_at(373.15)), rel=ROUND)


def section_qa(fluid: str) -> float:
    """Spool section in neutral, P at 10 MPa, A, B, T tanks at 0: QA is the P->A land's
    clearance leak pi d c^3/(12 rho nu h0) dp (tests/test_actuators.py)."""
    c = circuit(f"fluid alpha=0 beta=1.5e9 {fluid}", "tank T", "tank P p=1e7", "tank A",
                "tank B", "section S1 P=P T=T A=A B=B C=T D=T clearance=10e-6 dspool=0.025")
    return c.signal("S1.QA")


def test_a_clearance_leak_scales_as_one_over_rho_nu() -> None:
    """The laminar gap conductance pi d c^3/(12 mu L) with mu = rho nu: against the default
    fluid (870 kg/m^3, 46 cSt, no T) the leak at 60 degC is larger by (870 46e-6)/(844.5525
    20.62275e-6) = 2.29776 (hand values as in test_walther_at_60_degc, to 1e-6); and the
    absolute value: pi 0.025 (1e-5)^3/(12 mu 1.5e-3) 1e7."""
    q0 = section_qa("")
    q60 = section_qa(f"T=333.15 {VG46}")
    mu60 = 844.5525 * 20.62275e-6
    assert q60 / q0 == pytest.approx(870.0 * 46e-6 / mu60, rel=1e-6)
    assert q60 / q0 == pytest.approx(2.29776, rel=1e-5)
    assert q60 == pytest.approx(math.pi * 0.025 * 1e-15 / (12 * mu60 * 1.5e-3) * 1e7, rel=1e-6)


def test_without_t_the_given_values_stand() -> None:
    """T = 0 (the default) is the fluid as given: the same flows as without the key, bit for
    bit, and rho is not reinterpreted as a 15 degC density."""
    for dp in (50.0, 5e6):
        assert flow("T=0 rho=900 nu=30e-6", dp) == flow("rho=900 nu=30e-6", dp)
        assert flow("rho=900 nu=30e-6", dp) == pytest.approx(
            orifice_q(dp, A_OR, rho=900.0, nu=30e-6), rel=ROUND)


def test_kelvin_unit_is_accepted() -> None:
    assert flow(f"T=333.15K {VG46}", 50.0) == flow(f"T=333.15 {VG46}", 50.0)


@pytest.mark.parametrize(("fluid", "param", "words"), [
    (f"T=333.15 {VG46} nu=46e-6", "nu", "not both"),
    ("T=333.15 grade=46", "nu100", "required with T"),
    ("T=333.15 grade=47 nu100=6.8e-6", "grade", "ISO 3448"),
    ("T=333.15 grade=46 nu100=50e-6", "nu100", "not below"),
    ("grade=46", "grade", "needs the temperature"),
    ("nu100=6.8e-6", "nu100", "needs the temperature"),
    ("alphaT=7e-4", "alphaT", "needs the temperature"),
    (f"T=60 {VG46}", "T", "below 233.15"),
    # VG 2 (nu100 1 cSt) at 150 degC: below the 2 cSt of the two-constant law
    ("T=423.15 grade=2 nu100=1e-6", "T", "valid range of the viscosity law"),
])
def test_bad_temperature_parameters(fluid: str, param: str, words: str) -> None:
    with pytest.raises(NetlistError) as ei:
        flow(fluid, 50.0)
    msg = str(ei.value)
    assert f"'{param}'" in msg and words in msg, msg

