"""Cost per outer step of the circuit engine at 1 kHz, timed in C on one core.

Builds benchmarks/step_cost.c with the system C compiler against the installed package's
header (`excahyd.header_path()`) and library (`excahyd.plugin_library()`), runs it three
times per circuit pinned to one core (taskset, when available) and prints a table of the
medians of the three runs: per-step median, 99th percentile and maximum (microseconds),
Newton iterations per step and the real-time factor at 1 kHz (1 ms / median step cost).

    python benchmarks/step_cost.py                   # the shipped circuits
    python benchmarks/step_cost.py my.net other.net  # any netlists
    python benchmarks/step_cost.py --runs 5 --cpu 0 --seconds 8
    python benchmarks/step_cost.py --engine-src csrc      # a source tree, not installed
    python benchmarks/step_cost.py --profile              # + callgrind function profile

Targets: rig_cylinder <= 1 us, excavator20t <= 5 us per step (median and p99).
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import sysconfig
from pathlib import Path

import excahyd

HERE = Path(__file__).resolve().parent
CIRCUITS = ("rig_cylinder", "borex2201", "excavator20t")
TARGET_US = {"rig_cylinder": 1.0, "excavator20t": 5.0}


def build_driver(out_dir: Path | None = None, engine_src: Path | None = None) -> Path:
    """Compile step_cost.c; returns the executable's path.

    Default: against the installed package (exh.h from `excahyd.header_path()`, linked with
    `excahyd.plugin_library()`); the rpath holds the directory of libexcahyd.so and the
    mujoco package directory (libexcahyd links libmujoco.so.4.0.1, which lives in
    site-packages/mujoco). With `engine_src` (a directory of engine sources, e.g. the
    repository's csrc/ or a patched copy) the engine is compiled into the driver instead,
    with the flags of CMakeLists.txt, so a source tree can be measured without installing.
    """
    out_dir = out_dir or Path(os.environ.get("TMPDIR", "/tmp")) / "excahyd-bench"
    out_dir.mkdir(parents=True, exist_ok=True)
    import mujoco  # only for the location of libmujoco

    mjdir = Path(mujoco.__file__).resolve().parent
    cc = os.environ.get("CC") or ("cc" if shutil.which("cc") else
                                  (sysconfig.get_config_var("CC") or "cc").split()[0])
    common = ["-O2", "-std=c11", "-Wall", "-Wextra", "-Wno-unused-parameter",
              "-Wno-missing-field-initializers", "-g"]
    if engine_src is None:
        lib = Path(excahyd.plugin_library())
        inc = Path(excahyd.header_path()).parent
        exe = out_dir / "step_cost"
        cmd = [cc, *common, f"-I{inc}", str(HERE / "step_cost.c"), "-o", str(exe), str(lib),
               f"-Wl,-rpath,{lib.parent}", f"-Wl,-rpath,{mjdir}", "-lm"]
    else:
        src = sorted(str(p) for pattern in ("*.c", "elements/*.c")
                     for p in Path(engine_src).glob(pattern))
        exe = out_dir / "step_cost_src"
        mjlib = min(mjdir.glob("libmujoco.so.*"))
        cmd = [cc, *common, "-fvisibility=hidden", f"-I{engine_src}", f"-I{mjdir / 'include'}",
               str(HERE / "step_cost.c"), *src, "-o", str(exe), str(mjlib),
               f"-Wl,-rpath,{mjdir}", "-lm"]
    subprocess.run(cmd, check=True)
    return exe


def circuit_path(name: str) -> Path:
    """A shipped circuit by name: the installed package's copy, else the repository's."""
    for base in (Path(excahyd.__file__).parent / "circuits",
                 HERE.parent / "python" / "excahyd" / "circuits"):
        p = base / f"{name}.net"
        if p.exists():
            return p
    raise FileNotFoundError(f"circuit {name!r} not found")


def pin_prefix(cpu: int | None) -> list[str]:
    """`taskset -c CPU` when taskset exists (one core), else nothing."""
    if cpu is None or not shutil.which("taskset"):
        return []
    return ["taskset", "-c", str(cpu)]


def run_once(exe: Path, net: Path, seconds: float, cpu: int | None) -> dict[str, str]:
    """One run of the driver; returns its key=value output."""
    out = subprocess.run([*pin_prefix(cpu), str(exe), "-T", str(seconds), str(net)],
                         check=True, capture_output=True, text=True).stdout
    kv: dict[str, str] = {}
    for line in out.splitlines():
        if line.startswith("actuator="):
            kv.setdefault("actuators", "")
            kv["actuators"] += line + "\n"
            continue
        for tok in line.split():
            if "=" in tok:
                k, v = tok.split("=", 1)
                kv[k] = v
    return kv


def profile(exe: Path, net: Path, seconds: float, top: int = 14) -> str:
    """Function-level profile of the stepping loop with valgrind's callgrind (instruction
    counts, not time): the driver's -p pass only (no timers, no signals)."""
    if not shutil.which("valgrind"):
        return "valgrind not found"
    out = Path(os.environ.get("TMPDIR", "/tmp")) / "excahyd-bench" / f"callgrind.{net.stem}.out"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe),
                    "-p", "-T", str(seconds), str(net)], check=True, capture_output=True)
    lines = []
    per_step = 0.0
    for incl in ("no", "yes"):
        ann = subprocess.run(["callgrind_annotate", "--auto=no", f"--inclusive={incl}", str(out)],
                             check=True, capture_output=True, text=True).stdout
        rows = []
        for ln in ann.splitlines():
            mt = re.match(r"^\s*([\d,]+)\s+\(\s*([\d.]+)%\)\s+(\S+)", ln)
            if not mt or "PROGRAM TOTALS" in ln or "???" in mt.group(3):
                continue
            fn = mt.group(3)
            fn = fn.rsplit("/", 1)[-1]  # file:function
            if incl == "yes" and fn.endswith(":exh_step") and not per_step:
                per_step = int(mt.group(1).replace(",", "")) / round(seconds / 1e-3)
            if incl == "yes" and not re.search(r"exh_|_eval|newton|interval|factor_at|pow|path",
                                               fn):
                continue
            row = f"#   {float(mt.group(2)):6.2f}%  {fn}"
            if row not in rows:
                rows.append(row)
        lines.append(f"# {'inclusive' if incl == 'yes' else 'self'} instructions, {net.stem}:")
        lines.extend(rows[:top])
    tree = subprocess.run(["callgrind_annotate", "--auto=no", "--tree=caller", str(out)],
                          check=True, capture_output=True, text=True).stdout
    calls, evals = [], 0
    for ln in tree.splitlines():
        mc = re.search(r"<\s.*\(([\d,]+)x\)", ln)
        if mc:
            calls.append(int(mc.group(1).replace(",", "")))
        elif re.search(r"\*\s+\S*:exh_eval\s", ln):
            evals = sum(calls) - 1  # less the one pattern evaluation when the model is built
            break
        else:
            calls = []
    nsteps = round(seconds / 1e-3)
    lines.append(f"# {net.stem}: {per_step:.0f} instructions and {evals / nsteps:.2f} circuit "
                 "evaluations (exh_eval) per exh_step (callgrind; noise-free measures of the "
                 "cost)")
    return "\n".join(lines)


def machine() -> str:
    """CPU model and core count (lscpu), OS, compiler."""
    model, cores = platform.processor() or "?", str(os.cpu_count())
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            k, _, v = line.partition(":")
            if k.strip() == "Model name":
                model = v.strip()
            if k.strip() == "CPU(s)":
                cores = v.strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    ccv = subprocess.run(["cc", "--version"], check=False, capture_output=True,
                         text=True).stdout
    ccv = ccv.splitlines()[0] if ccv else "?"
    return (f"{model}, {cores} logical CPUs; {platform.system()} {platform.release()}; "
            f"{ccv}; excahyd {excahyd.__version__}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("netlists", nargs="*", help="netlist files (default: shipped circuits)")
    ap.add_argument("--runs", type=int, default=3, help="runs per circuit (median quoted)")
    ap.add_argument("--seconds", type=float, default=4.0, help="simulated seconds per run")
    ap.add_argument("--cpu", type=int, default=1, help="core to pin to (taskset -c)")
    ap.add_argument("--verbose", action="store_true", help="print every run")
    ap.add_argument("--engine-src", type=Path, help="compile the engine from this source "
                    "directory into the driver (e.g. csrc) instead of linking the installed one")
    ap.add_argument("--profile", action="store_true",
                    help="also profile each circuit with valgrind --tool=callgrind (the engine "
                    "compiled from --engine-src, default the repository's csrc/)")
    a = ap.parse_args(argv)

    exe = build_driver(engine_src=a.engine_src)
    nets: list[tuple[str, Path]] = []
    if a.netlists:
        nets = [(Path(n).stem, Path(n)) for n in a.netlists]
    else:
        for name in CIRCUITS:
            try:
                nets.append((name, circuit_path(name)))
            except FileNotFoundError:
                print(f"# {name}: not found, skipped", file=sys.stderr)
    print(f"# machine: {machine()}")
    print(f"# engine: {a.engine_src or excahyd.plugin_library()}")
    print(f"# date: {datetime.date.today().isoformat()}; h = 1 ms, {a.seconds:g} s simulated "
          f"per run, {a.runs} runs, pinned: {' '.join(pin_prefix(a.cpu)) or 'no'}; "
          "medians of the runs")
    hdr = (f"| {'circuit':<14} | nodes | states | median us | p99 us | max us | mean us "
           "| iter/step | RT factor | target |")
    print(hdr)
    print("|" + "|".join("-" * (len(c)) for c in hdr.split("|")[1:-1]) + "|")
    for name, net in nets:
        runs = [run_once(exe, net, a.seconds, a.cpu) for _ in range(a.runs)]
        if a.verbose:
            for r in runs:
                print("#", {k: v for k, v in r.items() if k != "actuators"}, file=sys.stderr)
            print(runs[0].get("actuators", ""), file=sys.stderr)

        def med(key: str, runs: list[dict[str, str]] = runs) -> float:
            return statistics.median(float(r[key]) for r in runs)

        r0 = runs[0]
        medus, p99us = med("median_ns") / 1e3, med("p99_ns") / 1e3
        tgt = TARGET_US.get(name)
        verdict = "-" if tgt is None else (
            f"{tgt:g} us: " + ("met" if medus <= tgt and p99us <= tgt else
                              "median met, p99 missed" if medus <= tgt else "missed"))
        fails = int(r0["fails"])
        extra = f" ({fails} failed steps)" if fails else ""
        print(f"| {name:<14} | {r0['npress']:>5} | {r0['ny']:>6} | {medus:9.2f} | {p99us:6.2f} "
              f"| {med('max_ns') / 1e3:6.1f} | {med('mean_ns') / 1e3:7.2f} "
              f"| {float(r0['iter_mean']):9.2f} | {1e3 / medus:9.0f} | {verdict}{extra} |")
    print("# nodes: pressure nodes (not tanks); states: pressures + spool, displacement and "
          "poppet states; RT factor = 1 ms / median step cost")
    if a.profile:
        # the installed library has no symbols for its static functions: profile a driver
        # with the engine compiled in from source (the repository's csrc/ by default)
        src = a.engine_src or HERE.parent / "csrc"
        pexe = exe if a.engine_src else build_driver(engine_src=src)
        print(f"# profile of the engine compiled from {src} (callgrind, instruction counts)")
        for _, net in nets:
            print(profile(pexe, net, min(a.seconds, 4.0)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
