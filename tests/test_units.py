"""Units of parameter values (docs/netlist.md, Units): every accepted spelling converts to its
SI value exactly as documented, values of the wrong quantity and unknown units are errors that
name the parameter and both units, overrides take units too, and a netlist written with units
runs bit for bit like the same netlist in SI."""

from __future__ import annotations

import math
from decimal import Decimal

import numpy as np
import pytest
from excahyd import Circuit, NetlistError
from excahyd._lib import load
from excahyd.cli import main
from excahyd.models import circuit_path
from excahyd.netlistdoc import element_types, units

PI = math.pi
# every spelling: (text, the SI unit it is given for, its SI value written by hand). Decimal
# units shift the decimal exponent (the value is the double nearest to the decimal number, as
# if written in SI); the others are the number times mul, then divided by div, left to right,
# as Python evaluates the expressions below.
EXPECTED = {
    "Pa": ("1.5e9Pa", "Pa", 1.5e9),
    "kPa": ("101.325kPa", "Pa", 101325.0),
    "MPa": ("32.3MPa", "Pa", 32.3e6),
    "GPa": ("1.6GPa", "Pa", 1.6e9),
    "bar": ("330bar", "Pa", 33e6),
    "mbar": ("-900mbar", "Pa", -90000.0),
    "psi": ("3000psi", "Pa", 3000 * 6894.757293168361),
    "m^3/s": ("1e-3m^3/s", "m^3/s", 1e-3),
    "m3/s": ("2.5e-3m3/s", "m^3/s", 2.5e-3),
    "L/min": ("224L/min", "m^3/s", 224e-3 / 60),
    "L/s": ("2L/s", "m^3/s", 2e-3),
    "m^3/rev": ("1.3e-4m^3/rev", "m^3/rev", 1.3e-4),
    "m3/rev": ("8e-6m3/rev", "m^3/rev", 8e-6),
    "cc": ("130cc", "m^3/rev", 130e-6),
    "cc/rev": ("112cc/rev", "m^3/rev", 112e-6),
    "cm^3/rev": ("45.6cm^3/rev", "m^3/rev", 45.6e-6),
    "cm3/rev": ("8cm3/rev", "m^3/rev", 8e-6),
    "m^3": ("1.5e-3m^3", "m^3", 1.5e-3),
    "m3": ("0.2m3", "m^3", 0.2),
    "L": ("2.5L", "m^3", 2.5e-3),
    "mL": ("50mL", "m^3", 50e-6),
    "cm^3": ("500cm^3", "m^3", 500e-6),
    "cm3": ("110cm3", "m^3", 110e-6),
    "rad/s": ("209.4rad/s", "rad/s", 209.4),
    "rpm": ("2000rpm", "rad/s", 2000 * 2 * PI / 60),
    "Hz": ("50Hz", "rad/s", 50 * 2 * PI),
    "m": ("0.120m", "m", 0.120),
    "cm": ("12cm", "m", 0.12),
    "mm": ("120mm", "m", 0.120),
    "m^2": ("2.2e-5m^2", "m^2", 2.2e-5),
    "m2": ("1e-6m2", "m^2", 1e-6),
    "cm^2": ("1.2cm^2", "m^2", 1.2e-4),
    "cm2": ("3cm2", "m^2", 3e-4),
    "mm^2": ("22mm^2", "m^2", 22e-6),
    "mm2": ("1.7mm2", "m^2", 1.7e-6),
    "m/s": ("0.01m/s", "m/s", 0.01),
    "mm/s": ("5mm/s", "m/s", 5e-3),
    "N": ("20N", "N", 20.0),
    "kN": ("2kN", "N", 2000.0),
    "N*m": ("500N*m", "N*m", 500.0),
    "kN*m": ("20kN*m", "N*m", 20e3),
    "W": ("1500W", "W", 1500.0),
    "kW": ("110kW", "W", 110e3),
    "kg": ("0.05kg", "kg", 0.05),
    "g": ("25g", "kg", 25e-3),
    "s": ("0.02s", "s", 0.02),
    "ms": ("20ms", "s", 0.02),
    "min": ("2min", "s", 120.0),
    "h": ("1.5h", "s", 5400.0),
    "rad": ("1.2rad", "rad", 1.2),
    "deg": ("69deg", "rad", 69 * PI / 180),
    "kg/m^3": ("870kg/m^3", "kg/m^3", 870.0),
    "kg/m3": ("850kg/m3", "kg/m^3", 850.0),
    "m^2/s": ("46e-6m^2/s", "m^2/s", 46e-6),
    "m2/s": ("32e-6m2/s", "m^2/s", 32e-6),
    "cSt": ("46cSt", "m^2/s", 46e-6),
    "mm^2/s": ("32mm^2/s", "m^2/s", 32e-6),
    "mm2/s": ("68mm2/s", "m^2/s", 68e-6),
    "N*s/m": ("5e3N*s/m", "N*s/m", 5e3),
    "N/m": ("1e8N/m", "N/m", 1e8),
    "N/Pa": ("1e-4N/Pa", "N/Pa", 1e-4),
    "N*m/rad": ("2e7N*m/rad", "N*m/rad", 2e7),
    "N*m*s/rad": ("4e5N*m*s/rad", "N*m*s/rad", 4e5),
    "m^3/(s*Pa)": ("1e-13m^3/(s*Pa)", "m^3/(s*Pa)", 1e-13),
    "K": ("333.15K", "K", 333.15),
    "K^-1": ("6.5e-4K^-1", "K^-1", 6.5e-4),
    "kg*m^2": ("2.5kg*m^2", "kg*m^2", 2.5),
    "J/kg": ("4.26e7J/kg", "J/kg", 4.26e7),
    "MJ/kg": ("42.5MJ/kg", "J/kg", 42.5e6),
}


def si(text: str, unit: str) -> float:
    """``text`` in SI unit ``unit`` as the netlist parser reads it (exh_value_si)."""
    ffi, lib = load()
    out, err = ffi.new("double*"), ffi.new("char[]", 512)
    if lib.exh_value_si(text.encode(), unit.encode(), out, err, 512) != 0:
        raise ValueError(ffi.string(err).decode())
    return out[0]


# ---- the table -------------------------------------------------------------------------------
def test_every_spelling_converts_exactly():
    table = {u.spelling: u for u in units()}
    assert set(table) == set(EXPECTED), "a unit without a test, or a test without its unit"
    assert len(table) == len(units()), "a spelling listed twice"
    for spelling, (text, unit, value) in EXPECTED.items():
        assert table[spelling].si == unit, spelling
        got = si(text, unit)
        assert got == value, (text, got, value)  # to the last bit
        # the documented factor: 1 of the unit (within a rounding of the product)
        assert si("1" + spelling, unit) == pytest.approx(table[spelling].factor, rel=1e-15)


def test_factors_as_defined():
    """The non-decimal factors against their definitions: 1 psi = 1 lbf/in^2 =
    0.45359237 kg x 9.80665 m/s^2 / (0.0254 m)^2; 1 rpm = 2 pi / 60 rad/s; 1 deg = pi / 180."""
    assert si("1psi", "Pa") == pytest.approx(0.45359237 * 9.80665 / 0.0254**2, rel=1e-15)
    assert si("1rpm", "rad/s") == 2 * PI / 60
    # 60 * 2 pi rounds once, / 60 once more: one ulp from 2 pi, as documented (not 2 pi)
    assert si("60rpm", "rad/s") == 60 * 2 * PI / 60 == pytest.approx(2 * PI, rel=3e-16)
    assert si("1Hz", "rad/s") == 2 * PI
    assert si("180deg", "rad") == PI
    assert si("1L/min", "m^3/s") == 1e-3 / 60


@pytest.mark.parametrize("number", ["32.3", "0.1", "7.77", "123.456e-2", "-4.2E+3", "1e-300",
                                    ".5", "3.", "+16.5"])
def test_decimal_units_are_the_decimal_number(number):
    """A decimal unit moves the decimal exponent: the result is the double nearest to the
    decimal value (Python's float of the exact Decimal), as if written in SI."""
    for u in units():
        if u.mul == 1 and u.div == 1:
            want = float(Decimal(number).scaleb(u.pow10))
            assert si(number + u.spelling, u.si) == want, (number, u.spelling)


def test_every_parameter_unit_is_named_and_spelled():
    """Each SI unit the element library declares (tables: each column) is a spelling of its
    own, and messages name what it measures."""
    declared = set()
    for t in element_types():
        for p in t.params:
            if p.kind in ("number", "table"):
                declared.update(p.unit.split(":"))
    spellings = {u.spelling for u in units()}
    for unit in declared - {"-"}:
        assert unit in spellings, unit
        assert si("1" + unit, unit) == 1.0
    for unit in declared:
        other = "1L/min" if unit != "m^3/s" else "1bar"
        with pytest.raises(ValueError, match=r"but the value is (an? \w|dimensionless)"):
            si(other, unit)


def test_plain_numbers_unchanged():
    """A number without a unit is read as before (strtod, SI): every rejection stays."""
    assert si("16.5e6", "Pa") == 16.5e6 and si("-0", "Pa") == 0.0
    for bad in ("1e", "0x1p3", "-0x10", "nan", "inf", "bar", "1..2", "1e5e", "", "0.7%", "1 bar"):
        with pytest.raises(ValueError, match="is not a finite number"):
            si(bad, "Pa")
    with pytest.raises(ValueError, match="not a finite number in Pa"):
        si("1e308GPa", "Pa")


# ---- errors ------------------------------------------------------------------------------------
RELIEF = ("excahyd 1\ntank T\nnode P V=1e-3\norifice O1 in=P out=T area={area} Cd={cd}\n"
          "relief KP1 in=P out=T pcrack={pcrack} pfull=35e6 amax=1e-5\n"
          "node A V=1e-4\nsection P1 P=P T=T A=A B=T C=P D=T table_PA={table}\n")


def build(**kw) -> Circuit:
    args = {"area": "1e-6", "cd": "0.7", "pcrack": "33e6", "table": "[1.5e-3:0,10e-3:1.2e-4]"}
    args.update(kw)
    return Circuit(RELIEF.format(**args))


@pytest.mark.parametrize(("kw", "message"), [
    ({"pcrack": "3L/min"}, ("statement 5 (relief KP1): parameter 'pcrack': 3 L/min is a flow "
     "(m^3/s), but pcrack is a pressure (Pa); write it in Pa, kPa, MPa, GPa, bar, mbar or psi")),
    ({"cd": "0.7bar"}, ("statement 4 (orifice O1): parameter 'Cd': 0.7 bar is a pressure (Pa), "
     "but Cd is dimensionless (-); write a plain number")),
    ({"area": "1.2cm3"}, ("parameter 'area': 1.2 cm3 is a volume (m^3), but area is an area "
     "(m^2); write it in m^2, m2, cm^2, cm2, mm^2 or mm2")),
    ({"pcrack": "330Bar"}, ("parameter 'pcrack': unknown unit 'Bar' in '330Bar' (did you mean "
     "'bar'?)")),
    ({"pcrack": "33mpa"}, "unknown unit 'mpa' in '33mpa' (did you mean 'MPa'?)"),
    ({"area": "1.7mm"}, "1.7 mm is a length (m), but area is an area (m^2)"),
    ({"area": "1.7mmm2"}, "unknown unit 'mmm2' in '1.7mmm2' (did you mean 'mm^2'?)"),
    ({"pcrack": "330zork"}, ("unknown unit 'zork' in '330zork' (a pressure takes Pa, kPa, MPa, "
     "GPa, bar, mbar or psi)")),
    ({"cd": "0.7x"}, ("parameter 'Cd': unknown unit 'x' in '0.7x': Cd is dimensionless (-), a "
     "plain number")),
    ({"area": "5m2"}, "parameter 'area': 5 m^2 (given as 5m2) is outside the valid range [0, 1]"),
    ({"area": "5"}, "parameter 'area': 5 m^2 is outside the valid range [0, 1]"),
    ({"pcrack": "330 bar"}, ("parameter 'pcrack': 'bar' is not key=value: a unit follows its "
     "number without a space (330bar)")),
    ({"table": "[1.5mm:0,10mm:1.2bar]"}, ("parameter 'table_PA': table point 2: 1.2 bar is a "
     "pressure (Pa), but the table's y is an area (m^2)")),
    ({"table": "[1.5mm:0,10mmm:1.2cm2]"}, ("parameter 'table_PA': table point 2: unknown unit "
     "'mmm' in '10mmm' (did you mean 'mm'?)")),
    ({"table": "[1.5mm:0,1mm:1.2cm2]"}, "table x values must increase strictly"),
    ({"table": "[1.5mm:0,1e:1.2cm2]"}, "a table point is not a finite number"),
])
def test_unit_errors(kw, message):
    with pytest.raises(NetlistError) as ei:
        build(**kw)
    assert message in str(ei.value)


def test_parameters_read_with_units():
    c = build(area="1.7mm2", cd="0.62", pcrack="330bar", table="[1.5 mm : 0, 10mm:1.2cm2]")
    assert c.param("O1", "area") == 1.7e-6
    assert c.param("KP1", "pcrack") == 33e6
    assert c.given("KP1")["pcrack"] == "330bar"  # the netlist keeps the text as written
    assert "pcrack=330bar" in c.netlist
    assert "table_PA=[1.5mm:0,10mm:1.2cm2]" in c.netlist  # spaces squeezed, units kept
    # the table in SI: the same circuit
    d = build(area="1.7e-6", cd="0.62", pcrack="33e6", table="[1.5e-3:0,10e-3:1.2e-4]")
    for c_ in (c, d):
        c_.set("P1.cmd", 0.5)
        c_.step(1e-3, 5)
    assert list(c.read(c.signal_names)) == list(d.read(d.signal_names))


# ---- overrides -------------------------------------------------------------------------------
def test_overrides_take_units():
    c = build()
    o = c.override("KP1.pcrack", "330bar")
    assert o.param("KP1", "pcrack") == 33e6
    o = c.overrides([("KP1.pcrack", "32.3MPa"), ("KP1.pfull", "343 bar"),  # spaces removed
                     ("P1.table_PA", "[1.5mm:0, 10mm:1.2cm2]"), ("fluid.nu", "46cSt")])
    assert o.param("KP1", "pcrack") == 32.3e6 and o.param("KP1", "pfull") == 34.3e6
    assert o.param("fluid", "nu") == 46e-6
    assert o.given("P1")["table_PA"] == "[1.5mm:0,10mm:1.2cm2]"
    with pytest.raises(NetlistError, match=r"statement 5 \(relief KP1\): parameter 'pcrack': "
                       r"3 L/min is a flow \(m\^3/s\), but pcrack is a pressure \(Pa\)"):
        c.override("KP1.pcrack", "3L/min")
    with pytest.raises(NetlistError, match=r"unknown unit 'bra' in '330bra' \(did you mean "
                       r"'bar'\?\)"):
        c.override("KP1.pcrack", "330bra")


def test_cli_set_takes_units(capsys):
    assert main(["circuit", "--duration", "0.3", "--set", "KP1.pcrack=100bar",
                 "--set", "KP1.pfull=11MPa", "--set", "KP1.amax=5mm2"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("P "))
    p_end = float(line.split()[1]) * 1e6
    assert 10e6 < p_end < 11e6  # as with --set KP1.pcrack=10e6 ... (tests/test_cli.py)
    assert main(["circuit", "--set", "KP1.pcrack=10L/min"]) == 2
    err = capsys.readouterr().err
    assert "10 L/min is a flow (m^3/s), but pcrack is a pressure (Pa)" in err


# ---- a shipped circuit written with units runs bit for bit as in SI -----------------------------
# rig_cylinder's values in engineering units: all decimal units, hence the same doubles
RIG_UNITS = {"beta=1.6e9": "beta=1.6GPa", "nu=32e-6": "nu=32cSt", "V=1.4e-4": "V=0.14L",
             "V=1.1e-4": "V=110mL", "Kwall=3e9": "Kwall=3GPa", "D=8e-6": "D=8cc",
             "prated=16e6": "prated=160bar", "pcrack=14.5e6": "pcrack=14.5MPa",
             "pfull=16e6": "pfull=160bar", "amax=1.7e-6": "amax=1.7mm2",
             "stroke=8e-3": "stroke=8mm", "tau=0.02": "tau=20ms", "amax_PA=20e-6":
             "amax_PA=20mm^2", "h0_PA=1.2e-3": "h0_PA=1.2mm", "close_CD=5e-3": "close_CD=0.5cm",
             "bore=0.05": "bore=50mm", "rod=0.028": "rod=28mm", "VdA=2e-5": "VdA=20cm3",
             "Fpre=20": "Fpre=0.02kN", "vbrk=0.01": "vbrk=10mm/s", "b=5e3": "b=5e3N*s/m",
             "Lmin=0.72": "Lmin=720mm", "rho=870": "rho=870kg/m^3"}


def test_shipped_circuit_with_units_is_bit_identical():
    si_net = Circuit.from_file(circuit_path("rig_cylinder")).netlist
    text = si_net
    for a, b in RIG_UNITS.items():
        assert f" {a} " in text or text.count(f" {a}\n"), a
        text = text.replace(f" {a} ", f" {b} ").replace(f" {a}\n", f" {b}\n")
    assert text != si_net
    runs = []
    for net in (si_net, text):
        c = Circuit(net)
        c.set("P1.cmd", 1.0)
        sig = []
        for _ in range(40):
            c.step(1e-3, 5)
            sig.append(c.read(c.signal_names))
        runs.append(np.array(sig))
    assert np.array_equal(runs[0], runs[1])


def test_plugin_reads_units_bit_for_bit():
    """The MuJoCo plugin reads its netlist with the same parser: the slider rig of
    tests/test_plugin.py written with units moves exactly as written in SI."""
    import mujoco
    from test_plugin import rig_xml

    xml = rig_xml()
    swaps = {"D=20e-6": "D=20cc", "pcrack=15e6": "pcrack=150bar", "pfull=16.5e6":
             "pfull=16.5MPa", "amax=2e-5": "amax=20mm2", "bore=0.1 ": "bore=100mm ",
             "rod=0.05 ": "rod=5cm ", "V=0.0005": "V=0.5L", "beta=1.5e9": "beta=1.5GPa"}
    xml_units = xml
    for a, b in swaps.items():
        assert a in xml_units, a
        xml_units = xml_units.replace(a, b)
    out = []
    for text in (xml, xml_units):
        m = mujoco.MjModel.from_xml_string(text)
        d = mujoco.MjData(m)
        d.ctrl[0] = 0.5
        rows = []
        for _ in range(300):
            mujoco.mj_step(m, d)
            rows.append(np.concatenate([d.qpos, d.qvel, d.sensordata]))
        out.append(np.array(rows))
    assert np.array_equal(out[0], out[1])
    assert out[0][-1, 0] != out[0][0, 0]  # it moved


def test_scenario_set_strings_take_units(tmp_path):
    """A scenario's [set] string is netlist text: it may carry a unit; a mistake names the
    scenario key and both units."""
    from excahyd.scenario import load_scenario
    from excahyd.simulate import RunError, override_parameters

    f = tmp_path / "s.toml"
    f.write_text('model = "rig_cylinder"\nduration = 0.1\n[set]\n"KP1.pcrack" = "120bar"\n'
                 '"KP1.amax" = 2e-6\n')
    sc = load_scenario(f)
    assert dict(sc.overrides) == {"KP1.pcrack": "120bar", "KP1.amax": 2e-6}
    base = Circuit.from_file(circuit_path("rig_cylinder"))
    c = override_parameters(base, [(k, v, f"{f}: set.{k}") for k, v in sc.overrides])
    assert c.param("KP1", "pcrack") == 12e6 and c.param("KP1", "amax") == 2e-6
    with pytest.raises(RunError, match=r"s\.toml: set\.KP1\.pcrack: statement \d+ \(relief "
                       r"KP1\): parameter 'pcrack': 12 L/min is a flow"):
        override_parameters(base, [("KP1.pcrack", "12L/min", f"{f}: set.KP1.pcrack")])
