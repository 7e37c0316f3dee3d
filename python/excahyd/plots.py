"""PNG plots of runs (``excahyd run --plot``) and of differences (``excahyd compare --plot``).

matplotlib is imported here only, with the file-only Agg backend (no screen needed).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from .circuit import Circuit
from .record import Table


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_run(path: Path, table: Table, circuit: Circuit, title: str = "") -> None:
    """Three panels against time: actuator chamber pressures (MPa), cylinder extensions (m),
    pump flows (L/min)."""
    plt = _pyplot()
    col = {n: k for k, n in enumerate(table.names)}
    t = table.time
    acts = [e for e in circuit.element_names if circuit.element_type(e) in ("cylinder", "motor")]
    cyls = [e for e in acts if circuit.element_type(e) == "cylinder"]
    pumps = [e for e in circuit.element_names if circuit.element_type(e) in ("pump", "varpump")]
    fig, ax = plt.subplots(3, 1, figsize=(11, 9), sharex=True, constrained_layout=True)
    for e in acts:
        for side, style in (("pA", "-"), ("pB", "--")):
            k = col.get(f"{e}.{side}")
            if k is not None:
                ax[0].plot(t, table.values[:, k] / 1e6, style, lw=1, label=f"{e}.{side}")
    ax[0].set_ylabel("chamber pressure [MPa]")
    for e in cyls:
        k = col.get(f"{e}.x")
        if k is not None:
            ax[1].plot(t, table.values[:, k], lw=1.2, label=f"{e}.x")
    ax[1].set_ylabel("cylinder extension [m]")
    for e in pumps:
        k = col.get(f"{e}.Q")
        if k is not None:
            ax[2].plot(t, table.values[:, k] * 6e4, lw=1.2, label=f"{e}.Q")
    ax[2].set_ylabel("pump flow [L/min]")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
        if a.get_lines():
            a.legend(fontsize=7, ncol=4, loc="upper right")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_compare(path: Path, a: Table, b: Table, names: Sequence[str], label_a: str,
                 label_b: str) -> None:
    """One panel a series: A and B against time."""
    plt = _pyplot()
    names = list(names) or a.names[:1]
    ia = {n: k for k, n in enumerate(a.names)}
    ib = {n: k for k, n in enumerate(b.names)}
    fig, ax = plt.subplots(len(names), 1, figsize=(11, 2.2 * len(names) + 1), sharex=True,
                           squeeze=False, constrained_layout=True)
    for row, n in zip(ax[:, 0], names):
        row.plot(a.time, a.values[:, ia[n]], lw=1.2, label=label_a)
        row.plot(b.time, b.values[:, ib[n]], "--", lw=1.2, label=label_b)
        row.set_ylabel(f"{n}\n[{a.units[ia[n]]}]", fontsize=8)
        row.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=8)
    ax[-1, 0].set_xlabel("time [s]")
    fig.savefig(path, dpi=110)
    plt.close(fig)
