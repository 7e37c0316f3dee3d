"""The default scenario end to end, as a user runs it: `excahyd run` in an empty folder,
from process start to the recording written (target under 5 s).

Each run is a fresh process (`excahyd run -o OUT`), timed from outside; the command itself
prints its setup, stepping and recording times and how long importing rerun took; start-up
is the interpreter and all imports, rerun's included. A second series times `python -c "import excahyd"` alone. Medians of --runs.

    python benchmarks/cli_run.py [SCENARIO] [--runs 5]
"""

from __future__ import annotations

import argparse
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def exe() -> list[str]:
    found = shutil.which("excahyd", path=str(Path(sys.executable).parent))
    return [found] if found else [sys.executable, "-m", "excahyd.cli"]


def one(scenario: list[str], folder: Path) -> dict[str, float]:
    out = folder / "excahyd-run.rrd"
    out.unlink(missing_ok=True)
    t0 = time.perf_counter()
    r = subprocess.run(exe() + ["run", *scenario, "-o", str(out)], cwd=folder,
                       capture_output=True, text=True, check=False)
    total = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"excahyd run failed: {r.stderr}")
    head = r.stdout.splitlines()[0]
    m = re.search(r"wall time ([0-9.]+) s: importing rerun ([0-9.]+) s, setup ([0-9.]+) s, "
                  r"stepping ([0-9.]+) s, recording ([0-9.]+) s", r.stdout)
    sim = float(re.search(r": ([0-9.]+) s simulated", head).group(1))
    inner, imp, setup, step, rec = (float(x) for x in m.groups())
    return {"total": total, "startup": total - inner + imp, "setup": setup, "stepping": step,
            "recording": rec, "other": inner - imp - setup - step - rec, "simulated": sim,
            "size": out.stat().st_size / 1e6}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario", nargs="*", default=[])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()}, "
          f"Python {platform.python_version()}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        runs = [one(args.scenario, folder) for _ in range(args.runs)]
        imp = []
        for _ in range(args.runs):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", "import excahyd"], check=True)
            imp.append(time.perf_counter() - t0)
    med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    name = " ".join(args.scenario) or "dig_and_dump (default)"
    print(f"\nexcahyd run {name}: {med['simulated']:g} s simulated, recording "
          f"{med['size']:.1f} MB; medians of {args.runs} runs [s]\n")
    print("| phase | wall time | share |")
    print("|---|---:|---:|")
    for k in ("startup", "setup", "stepping", "recording", "other"):
        print(f"| {k} | {med[k]:.2f} | {100 * med[k] / med['total']:.0f} % |")
    print(f"| **total** (process start to file written) | **{med['total']:.2f}** | |")
    print(f"\nreal-time factor: {med['simulated'] / med['total']:.1f}x end to end, "
          f"{med['simulated'] / med['stepping']:.1f}x of the stepping alone")
    print(f"recording / stepping: {med['recording'] / med['stepping']:.2f} (target < 1)")
    print(f"`python -c 'import excahyd'` alone: {statistics.median(imp):.2f} s")
    print(f"target: total under 5 s: {'met' if med['total'] < 5 else 'NOT met'}")


if __name__ == "__main__":
    main()
