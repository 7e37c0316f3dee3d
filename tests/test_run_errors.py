"""Bad input to `excahyd run`: every mistake is one line on stderr naming the file and the
key (or the option), exit status 2, never a traceback, and no recording is written."""

from __future__ import annotations

import pytest
from excahyd.cli import main

GOOD = '''model = "rig_cylinder"
duration = 0.1
[inputs.P1]
kind = "step"
at = 0.0
value = 1.0
'''


def _run(tmp_path, capsys, text: str | None, *extra: str) -> tuple[int, str, str]:
    f = tmp_path / "s.toml"
    if text is not None:
        f.write_text(text)
    rc = main(["run", str(f), "-o", str(tmp_path / "o.rrd"), *extra])
    err = capsys.readouterr().err
    assert not (tmp_path / "o.rrd").exists() or rc == 0
    return rc, err, str(f)


@pytest.mark.parametrize("text, key, message", [
    ('model = "rig_cylinder"\nduration = \n', "", "not valid TOML"),
    ('durration = 3\n' + GOOD, "durration", "unknown key (did you mean duration"),
    (GOOD.replace("duration = 0.1", "duration = -1"), "duration", "out of range"),
    (GOOD.replace('model = "rig_cylinder"\n', ""), "model", "missing"),
    (GOOD.replace("value = 1.0", "value = 2.0"), "inputs.P1.value", "2 is out of range [-1, 1]"),
    (GOOD.replace("value = 1.0", "valu = 1.0"), "inputs.P1.valu",
     "unknown key (did you mean value?)"),
    (GOOD.replace('kind = "step"', 'kind = "square"'), "inputs.P1.kind", "use one of step"),
    ('timestep = 1.0\n' + GOOD, "timestep", "out of range"),
    ('integrator = "RK4"\n' + GOOD, "integrator", "the plugin refuses RK4"),
    (GOOD + '[initial]\nkeyframe = "nosuch"\n', "initial.keyframe",
     "no keyframe 'nosuch' in the model; it has: bottom, mid"),
    (GOOD + '[initial]\njoints = { nosuch = 0.1 }\n', "initial.joints.nosuch",
     "no hinge or slide joint"),
    (GOOD.replace("[inputs.P1]", "[inputs.P2]"), "inputs.P2", "no valve section 'P2'"),
    (GOOD + '[set]\n"KP1.pcrak" = 1e6\n', "set.KP1.pcrak", "unknown parameter 'pcrak'"),
    (GOOD + '[set]\n"KPX.pcrack" = 1e6\n', "set.KPX.pcrack", "no element 'KPX'"),
    (GOOD + '[set]\npcrack = 1e6\n', "set.pcrack", "element.parameter"),
    (GOOD + '[payload]\nbody = "nosuch"\nmass = 10\n', "payload.body", "no body 'nosuch'"),
    (GOOD.replace('"rig_cylinder"', '"nosuch.xml"'), "model", "no such MJCF file"),
    (GOOD.replace('kind = "step"\nat = 0.0\nvalue = 1.0',
                  'kind = "table"\npoints = [[0, 0], [0.2, 1], [0.1, 0]]'),
     "inputs.P1.points[2]", "does not increase"),
])
def test_scenario_mistakes_name_file_and_key(tmp_path, capsys, text, key, message):
    rc, err, f = _run(tmp_path, capsys, text)
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"excahyd: {f}: {key + ': ' if key else ''}"), err
    assert message in err, err


def test_missing_scenario_file(tmp_path, capsys):
    rc, err, f = _run(tmp_path, capsys, None)
    assert rc == 2 and f"{f}: no such scenario file" in err and err.count("\n") == 1


def test_unknown_shipped_scenario_lists_them(capsys):
    assert main(["run", "nosuch"]) == 2
    err = capsys.readouterr().err
    assert "no shipped scenario 'nosuch'" in err and "dig_and_dump" in err


@pytest.mark.parametrize("csv, message", [
    ("time [s],command [-]\n0,0\n0.2,1\n0.1,0\n", ":4: time 0.1 s does not increase"),
    ("time [s],command\n0,0\n", ":1: header 'time [s],command'"),
    ("time,command [-]\n0,0\n", "the unit is required"),
    ("time [s],command [-]\n0,0\n0.1,1.5\n", ":3: command 1.5 is out of range"),
    ("time [s],command [-]\n0,zero\n", ":2: '0,zero' is not two numbers"),
    ("time [s],spool [m]\n0,0\n0.1,0.02\n", "exceeds the section's stroke 0.008 m"),
])
def test_csv_input_mistakes(tmp_path, capsys, csv, message):
    (tmp_path / "in.csv").write_text(csv)
    text = GOOD.replace('kind = "step"\nat = 0.0\nvalue = 1.0', 'kind = "csv"\nfile = "in.csv"')
    rc, err, _ = _run(tmp_path, capsys, text)
    assert rc == 2 and err.count("\n") == 1, err
    assert str(tmp_path / "in.csv") in err or "inputs.P1" in err
    assert message in err, err


@pytest.mark.parametrize("args, message", [
    (["--set", "KP1.pcrak=1e6"], "--set KP1.pcrak=1e6: statement"),
    (["--set", "KP1.pcrak=1e6"], "(did you mean 'pcrack'?)"),
    (["--set", "KPl.pcrack=1e6"], "no element 'KPl' in the circuit (did you mean KP1?)"),
    (["--set", "KP1.pcrack"], "write NAME=VALUE"),
    (["--set", "KP1.pcrack=abc"], "is not a finite number"),
    (["--set", "H1.D=[0:1]"], "H1.D"),
    (["--duration", "0"], "--duration 0: must be positive"),
    (["--rate", "-5"], "--rate -5: must be positive"),
    (["--csv", "/nonexistent/dir/x.csv"], "no such folder"),
])
def test_command_line_mistakes(tmp_path, capsys, args, message):
    rc, err, _ = _run(tmp_path, capsys, GOOD, *args)
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert message in err, err


def test_set_accepts_tables(tmp_path, capsys):
    rc, err, _ = _run(tmp_path, capsys, GOOD, "--set", "P1.table_PA=[0:0,2e-3:0,8e-3:20e-6]")
    assert rc == 0, err


@pytest.mark.parametrize("args, message", [
    (["export", "nosuch.rrd", "--csv", "x.csv"], "nosuch.rrd: no such file"),
    (["compare", "nosuch.rrd", "b.rrd"], "nosuch.rrd: no such file"),
])
def test_recording_mistakes(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_file_that_is_not_a_recording(tmp_path, capsys):
    f = tmp_path / "x.rrd"
    f.write_text("hello")
    assert main(["export", str(f), "--csv", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert f"{f}: not a readable rerun recording" in err and err.count("\n") == 1
