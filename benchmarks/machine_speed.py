"""Speed of whole machines (MuJoCo + the hydraulics plugin), issue 3's measurements.

For each model (shipped name or MJCF path), driven by a motion cycle (every plugin actuator
with a spool gets a slow sinusoidal command with its own phase and period, 20 s):

1. real-time factor at its timestep on one core, stepping inside mujoco.rollout (no Python
   in the loop), median of 5 runs, and the share of the step spent in the plugin's
   callbacks, measured directly (EXCAHYD_PROFILE timing inside compute and advance);
2. the accuracy-speed curve: timesteps 0.25 .. 4 ms against a 0.1 ms reference: the largest
   deviation of every cylinder extension (m) and chamber pressure (Pa) over the cycle,
   normalised by that signal's range in the reference run, and the real-time factor;
3. mujoco.rollout throughput with 2 threads against 1 (16 trajectories of 2 s, 1 and 2
   threads alternating 3 times, median of the ratios), next to the same measurement for a
   plugin-free MuJoCo model of similar cost (what this machine's two cores give at that
   moment: on a shared VM it varies).

The rollouts write into output arrays allocated once and reused (as a user doing many
rollouts would): a fresh 50 MB array per run would add the first-touch page faults of its
memory to the step cost (0.2-4 us a step on this VM, depending on whether the host has to
provide the pages), which is not the simulator's cost.

    python benchmarks/machine_speed.py [MODEL ...] [--seconds 20]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

os.environ.setdefault("EXCAHYD_PROFILE", "1")  # before any MjData is made

import excahyd
import mujoco
import mujoco.rollout
import numpy as np
from excahyd._lib import load


def load_any(name: str) -> mujoco.MjModel:
    if name.endswith(".xml"):
        return mujoco.MjModel.from_xml_path(name)
    return excahyd.load_model(name)


def cycle(m: mujoco.MjModel, seconds: float, h: float) -> np.ndarray:
    """Open-loop controls (nstep x nu): a sinusoidal command per actuator, own phase/period."""
    t = np.arange(round(seconds / h)) * h
    ctrl = np.zeros((len(t), m.nu))
    for a in range(m.nu):
        period = 4.0 + 1.3 * a
        ctrl[:, a] = 0.8 * np.sin(2 * np.pi * t / period + 0.7 * a)
    return ctrl


def initial_state(m: mujoco.MjModel) -> np.ndarray:
    d = mujoco.MjData(m)
    if m.nkey:
        mujoco.mj_resetDataKeyframe(m, d, 0)
    excahyd.equilibrate(m, d)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    s = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s, spec)
    return s


def timed_rollout(m, datas, init, ctrl, out=None):
    """Wall time of mujoco.rollout and its states; out: (state, sensordata) arrays to reuse."""
    state, sens = out if out is not None else (None, None)
    t0 = time.perf_counter()
    state, _ = mujoco.rollout.rollout(m, datas, init, ctrl, state=state, sensordata=sens)
    return time.perf_counter() - t0, state


def outputs(m: mujoco.MjModel, nbatch: int, nstep: int) -> tuple[np.ndarray, np.ndarray]:
    """Rollout output arrays, touched once (so that timing does not count page faults)."""
    nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state = np.empty((nbatch, nstep, nstate))
    sens = np.empty((nbatch, nstep, m.nsensordata))
    state.fill(0.0)  # touch the pages now (np.zeros would leave them to the first rollout)
    sens.fill(0.0)
    return state, sens


# A plugin-free model for the thread-scaling control: a 14-DOF chain (free base, 8 hinges)
# on the ground with contacts, about as costly a step as MuJoCo's part of excavator20t.
CONTROL_XML = (
    '<mujoco><option timestep="0.001"/><worldbody><geom type="plane" size="0 0 1"/>'
    '<body pos="0 0 0.3"><freejoint/><geom type="box" size="1 0.6 0.2" mass="1000"/>'
    + "".join(f'<body pos="0.5 0 0.1"><joint axis="0 1 0" damping="50"/><geom type="capsule" '
              f'fromto="0 0 0 0.5 0 0" size="0.05" mass="{20 - i}"/>' for i in range(8))
    + "</body>" * 9 + "</worldbody></mujoco>")


def thread_scaling(m: mujoco.MjModel, init: np.ndarray, ctl: np.ndarray, nb: int = 16,
                   reps: int = 3) -> tuple[float, float, float]:
    """(seconds with 1 thread, with 2 threads, median ratio) of nb rollouts, alternating."""
    inits = np.tile(init, (nb, 1))
    ctls = np.tile(ctl, (nb, 1, 1))
    out = outputs(m, nb, len(ctl))
    d1, d2 = mujoco.MjData(m), [mujoco.MjData(m) for _ in range(2)]
    w1, w2 = [], []
    for _ in range(reps):
        w1.append(timed_rollout(m, d1, inits, ctls, out)[0])
        w2.append(timed_rollout(m, d2, inits, ctls, out)[0])
    r = [a / b for a, b in zip(w1, w2)]
    return float(np.median(w1)), float(np.median(w2)), float(np.median(r))


def plugin_share(m: mujoco.MjModel, d: mujoco.MjData, wall: float) -> float:
    ffi, lib = load()
    c, a, n = ffi.new("double*"), ffi.new("double*"), ffi.new("long*")
    total = 0.0
    for inst in excahyd.machine.instances(m):
        if lib.exh_plugin_timing(ffi.cast("void*", d._address), inst, c, a, n) == 0:
            total += c[0] + a[0]
    return total / wall


def bench(name: str, seconds: float) -> None:
    m = load_any(name)
    h0 = m.opt.timestep
    print(f"\n## {name}: nq {m.nq}, nv {m.nv}, nu {m.nu}, timestep {h0 * 1e3:g} ms, "
          f"{seconds:g} s cycle")
    init = initial_state(m)
    ctrl = cycle(m, seconds, h0)
    walls, shares = [], []
    out = outputs(m, 1, len(ctrl))
    for _ in range(5):
        d = mujoco.MjData(m)
        wall, _ = timed_rollout(m, d, init[None], ctrl[None], out)
        walls.append(wall)
        shares.append(plugin_share(m, d, wall))
    wall = float(np.median(walls))
    print(f"real-time factor (1 core, median of 5): {seconds / wall:.0f}x "
          f"({wall / len(ctrl) * 1e6:.1f} us/step); plugin callbacks: "
          f"{100 * float(np.median(shares)):.0f} % of the step")

    # accuracy-speed: deviation from a 0.1 ms reference, sampled every 4 ms
    c = excahyd.machine.circuit(m)
    cyl = [e for e in c.element_names if c.element_type(e) == "cylinder"]
    names = [f"{e}.x" for e in cyl] + [f"{e}.{q}" for e in cyl for q in ("pA", "pB")]
    dur = min(seconds, 4.0)

    def run(h: float) -> np.ndarray:
        mm = load_any(name)
        mm.opt.timestep = h
        every = max(1, round(4e-3 / h))
        ctl = cycle(mm, dur, h)
        wl, st = timed_rollout(mm, mujoco.MjData(mm), init[None], ctl[None],
                               outputs(mm, 1, len(ctl)))
        dd = mujoco.MjData(mm)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        out = []
        for s in st[0][every - 1::every]:
            mujoco.mj_setState(mm, dd, s, spec)
            sig = excahyd.read_signals(mm, dd)
            out.append([sig[n] for n in names])
        return np.array(out), dur / wl

    ref, _ = run(1e-4)
    span = np.ptp(ref, axis=0)
    span[span == 0] = 1.0
    print("\n| timestep ms | max deviation, extensions (of range) | max deviation, pressures "
          "(of range) | real-time factor |\n|---:|---:|---:|---:|")
    for h in (0.25e-3, 0.5e-3, 1e-3, 2e-3, 4e-3):
        try:
            got, rtf = run(h)
        except Exception as e:  # noqa: BLE001  (a diverging timestep is a result too)
            print(f"| {h * 1e3:g} | failed: {e} | | |")
            continue
        n = min(len(got), len(ref))
        dev = np.max(np.abs(got[:n] - ref[:n]), axis=0) / span
        k = len(cyl)
        print(f"| {h * 1e3:g} | {dev[:k].max():.2e} | {dev[k:].max():.2e} | {rtf:.0f} |")

    # rollout threads, and the same for a plugin-free model (what the machine gives now)
    nb = 16
    w1, w2, ratio = thread_scaling(m, init, cycle(m, 2.0, h0), nb)
    mc = mujoco.MjModel.from_xml_string(CONTROL_XML)
    dc = mujoco.MjData(mc)
    sc = np.empty(mujoco.mj_stateSize(mc, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(mc, dc, sc, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    _, _, cratio = thread_scaling(mc, sc, np.zeros((round(2.0 / mc.opt.timestep), 0)), nb)
    print(f"\nmujoco.rollout, {nb} x 2 s, 1 and 2 threads alternating 3 times: 1 thread "
          f"{w1:.2f} s, 2 threads {w2:.2f} s: {ratio:.2f}x throughput (median ratio); "
          f"plugin-free control model: {cratio:.2f}x")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("models", nargs="*", default=["rig_cylinder", "borex2201", "excavator20t"])
    p.add_argument("--seconds", type=float, default=20.0)
    a = p.parse_args()
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"MuJoCo {mujoco.__version__}, excahyd {excahyd.__version__}")
    for name in a.models:
        bench(name, a.seconds)


if __name__ == "__main__":
    main()
