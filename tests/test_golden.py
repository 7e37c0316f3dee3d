"""Bit-identical results across refactorings: hashes of short runs of every shipped model and
circuit, stored in tests/data/golden_hashes.json.

A change that is meant to change no result (a reorganisation of the code) must keep these
hashes; a change that is meant to change results updates them on purpose with

    EXCAHYD_GOLDEN_UPDATE=1 python -m pytest tests/test_golden.py

and says so in its commit. The hashes are of the raw float64 bytes, so they hold for one
platform (compiler, libm, MuJoCo build): this machine's, the one CI runs on.

What is hashed:
- a `mujoco.rollout` (2 threads, 2 trajectories) of each shipped machine for 400 steps from
  its equilibrated initial state, every actuator's ctrl a sine of its own frequency and phase
  in [-0.9, 0.9] (sections reversing, reliefs and checks switching): the full physics state,
  plugin_state included, after every step;
- each shipped circuit standalone, every `cmd` input a sine, every cylinder moving at a
  sine velocity, 1 ms steps for 1 s: the state and every signal after every step.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path

import excahyd
import mujoco
import mujoco.rollout
import numpy as np
import pytest

GOLDEN = Path(__file__).parent / "data" / "golden_hashes.json"
UPDATE = bool(os.environ.get("EXCAHYD_GOLDEN_UPDATE"))


def _digest(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()


def _check(key: str, digest: str) -> None:
    stored = json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}
    if UPDATE:
        stored[key] = digest
        GOLDEN.write_text(json.dumps(stored, indent=1, sort_keys=True) + "\n")
        return
    assert key in stored, f"no stored hash for {key}: run with EXCAHYD_GOLDEN_UPDATE=1"
    assert stored[key] == digest, f"{key}: results changed bit for bit"


def _commands(nu: int, nstep: int, dt: float, trajectory: int) -> np.ndarray:
    """ctrl[step, actuator]: 0.9 sin(2 pi f_i t + phase), f_i = 0.7 + 0.45 i Hz."""
    t = dt * np.arange(nstep)[:, None]
    f = 0.7 + 0.45 * np.arange(nu)[None, :]
    phase = 1.3 * np.arange(nu)[None, :] + 0.5 * trajectory
    return 0.9 * np.sin(2 * math.pi * f * t + phase)


@pytest.mark.parametrize("name", ["rig_cylinder", "borex2201", "excavator20t"])
def test_machine_rollout_is_bit_identical(name):
    m = excahyd.load_model(name)
    d = mujoco.MjData(m)
    excahyd.equilibrate(m, d)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    s0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s0, spec)
    nstep, nbatch = 400, 2
    init = np.tile(s0, (nbatch, 1))
    ctrl = np.stack([_commands(m.nu, nstep, m.opt.timestep, b) for b in range(nbatch)])
    datas = [mujoco.MjData(m) for _ in range(2)]
    state, sensor = mujoco.rollout.rollout(m, datas, init, ctrl)
    _check(f"rollout/{name}", _digest(np.concatenate([state.ravel(), sensor.ravel()])))


@pytest.mark.parametrize("name", ["rig_cylinder", "borex2201", "excavator20t"])
def test_standalone_circuit_is_bit_identical(name):
    c = excahyd.Circuit.from_file(excahyd.circuit_path(name))
    inputs = c.input_names
    cmds = [i for i in inputs if i.endswith(".cmd")]
    vels = [i for i in inputs if i.endswith(".v")]
    h, n = 1e-3, 1000
    out = []
    for k in range(n):
        t = k * h
        for j, name_ in enumerate(cmds):
            c.set(name_, 0.9 * math.sin(2 * math.pi * (0.8 + 0.5 * j) * t + j))
        for j, name_ in enumerate(vels):
            c.set(name_, 0.05 * math.sin(2 * math.pi * (0.6 + 0.3 * j) * t))
        c.step(h)
        out.append(c.state.copy())
        out.append(c.read(c.signal_names))
    _check(f"circuit/{name}", _digest(np.concatenate(out)))
