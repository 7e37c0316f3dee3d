"""The command line: `excahyd circuit` runs, reports, writes CSV; bad input exits 2 with one
line naming what is wrong."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from excahyd.cli import main


def test_default_runs_the_rig_and_reports_energy(capsys, tmp_path):
    out_csv = tmp_path / "rig.csv"
    assert main(["circuit", "--duration", "0.5", "--csv", str(out_csv)]) == 0
    out = capsys.readouterr().out
    assert "rig_cylinder: 0.5 s simulated" in out
    assert "pump work" in out and "KP1" in out
    data = np.loadtxt(out_csv, delimiter=",", skiprows=1)
    assert data.shape[0] == 501
    header = out_csv.read_text().splitlines()[0].split(",")
    assert header[0] == "time [s]" and "P.p [Pa]" in header
    # Stall against the relief (spool fully open, piston held): the pump line ends between
    # the relief's cracking and full-flow pressures, read from the circuit itself.
    import excahyd
    from excahyd.models import circuit_path

    c = excahyd.Circuit.from_file(circuit_path("rig_cylinder"))
    p_end = data[-1, header.index("P.p [Pa]")]
    assert c.param("KP1", "pcrack") < p_end < c.param("KP1", "pfull")


def test_csv_matches_the_api(tmp_path):
    """The CSV row at step k is the signal vector after k steps of the same circuit."""
    import excahyd
    from excahyd.models import circuit_path

    out_csv = tmp_path / "o.csv"
    assert main(["circuit", "rig_cylinder", "--duration", "0.05", "--input", "P1.cmd=0.5",
                 "--csv", str(out_csv)]) == 0
    rows = np.loadtxt(out_csv, delimiter=",", skiprows=1)
    c = excahyd.Circuit.from_file(circuit_path("rig_cylinder"))
    c.set("P1.cmd", 0.5)
    c.step(1e-3, 50)
    np.testing.assert_allclose(rows[-1, 1:], c.read(c.signal_names), rtol=1e-9, atol=1e-12)


def test_set_override_changes_the_relief(capsys):
    assert main(["circuit", "--duration", "0.3", "--set", "KP1.pcrack=10e6",
                 "--set", "KP1.pfull=11e6", "--set", "KP1.amax=5e-6"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("P "))
    p_end = float(line.split()[1]) * 1e6
    assert 10e6 < p_end < 11e6


@pytest.mark.parametrize("args, message", [
    (["circuit", "nosuch"], "no shipped circuit or netlist file 'nosuch'"),
    (["circuit", "--input", "P1.cmdd=1"], "no input 'P1.cmdd' (did you mean P1.cmd?)"),
    (["circuit", "--input", "P1.cmd=abc"], "--input P1.cmd: 'abc' is not a number"),
    (["circuit", "--input", "P1.cmd"], "write NAME=VALUE"),
    (["circuit", "--set", "KP2.pcrack=1e6"], "no element 'KP2'"),
    (["circuit", "--set", "KP1.pcrak=1e6"], "unknown parameter 'pcrak' (did you mean 'pcrack'?)"),
    (["circuit", "--set", "KP1.pfull=1"], "must exceed the cracking pressure"),
    (["circuit", "--dt", "0"], "--dt and --duration must be positive"),
])
def test_bad_input_exits_2_with_one_line(capsys, args, message):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_bad_netlist_file_names_file_and_line(tmp_path, capsys):
    f = tmp_path / "bad.net"
    f.write_text("excahyd 1\ntank T\norifice O1 in=T out=T area=x\n")
    assert main(["circuit", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}:3: statement 3 (orifice O1)" in err and "'area'" in err


@pytest.mark.parametrize("args, message", [
    (["--input", "lift.x=5"],
     ("--input 'lift.x=5': input 'lift.x': 5.0 m is outside the range of element 'lift', "
      "[-0.005, 0.505] m")),
    (["--input", "lift.v=5", "--duration", "1"], "step to t = 0.101 s: input 'lift.x'"),
])
def test_cylinder_past_its_stroke_is_a_one_line_error(args, message, capsys):
    """rig_cylinder's lift (stroke 0.5 m, no end stops) set or driven past its stroke (at
    5 m/s from x0 = 0 past 0.505 m after 0.101 s): one line naming the element and its
    range, exit status 2."""
    assert main(["circuit", "rig_cylinder", *args]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_console_script_runs():
    r = subprocess.run([sys.executable, "-m", "excahyd.cli", "circuit", "--duration", "0.1"],
                       check=False, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "real-time factor" in r.stdout


def test_circuit_reports_the_engine(capsys, tmp_path):
    """A netlist with an engine: the report gives its speed, fuel and specific consumption,
    the API's numbers for the same run (deterministic: same steps, same values)."""
    import math

    import excahyd
    net = tmp_path / "engine.net"
    net.write_text("excahyd 1\ntank T\nnode P V=1e-3\n"
                   "engine E1 torque_table=[100:700, 209.44:550, 250:400] speed=209.44\n"
                   "pump P1 in=T out=P D=200e-6 speed=209.44 engine=E1\n"
                   "orifice O1 in=P out=T area=1e-4\n")
    assert main(["circuit", str(net), "--duration", "0.5", "--dt", "1e-3"]) == 0
    out = capsys.readouterr().out
    c = excahyd.Circuit(net.read_text())
    c.step(1e-3, 500)
    s = c.signals()
    w = s["E1.speed"]
    assert f"engine E1: speed at the end {w:.1f} rad/s ({w * 60 / (2 * math.pi):.0f} rpm)" in out
    lh = s["E1.Vfuel"] * 1e3 * 3600 / 0.5
    assert f"fuel {s['E1.fuel'] * 1e3:.2f} g = {s['E1.Vfuel'] * 1e3:.4f} L (mean {lh:.2f} L/h)" in out
    assert f"{s['E1.fuel'] * 1e3 / (s['E1.W'] / 3.6e6):.0f} g/kWh" in out
