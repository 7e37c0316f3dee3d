"""MuJoCo models that use the plugin: shipped models, signals, equilibrium pressures.

Instants: ``read_signals(model, data)`` reports the circuit at ``data.plugin_state``, which
after ``mj_step`` is the end of the step (the same instant as ``data.qpos``). The plugin's
sensor (``sensordata``) is computed inside the step, before the circuit advances: it holds
the start-of-step values, one step behind ``read_signals``.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from .circuit import Circuit, InputKind, Role
from .models import MODELS

PLUGIN = "excahyd.hydraulics"


def model_path(name: str) -> Path:
    """Path of a shipped MJCF model: ``borex2201``, ``excavator20t``, ``rig_cylinder``."""
    return MODELS.path(name)


def load_model(name: str) -> mujoco.MjModel:
    """Compile a shipped model (the plugin is registered by importing excahyd)."""
    return mujoco.MjModel.from_xml_path(str(model_path(name)))


def instances(model: mujoco.MjModel) -> list[int]:
    """Ids of the plugin instances of excahyd in the model."""
    slot = _plugin_slot()
    return [i for i in range(model.nplugin) if model.plugin[i] == slot]


@lru_cache(maxsize=1)
def _plugin_slot() -> int:
    spec = mujoco.MjSpec.from_string(
        '<mujoco><extension><plugin plugin="excahyd.hydraulics"><instance name="i">'
        '<config key="netlist" value="excahyd 1; tank T; node N V=1e-3; '
        'orifice O in=N out=T area=1e-6"/></instance></plugin></extension></mujoco>')
    return int(spec.compile().plugin[0])


def netlist(model: mujoco.MjModel, instance: int | None = None) -> str:
    """The netlist in a plugin instance's config (the first excahyd instance by default)."""
    inst = _instance(model, instance)
    raw = model.plugin_attr[model.plugin_attradr[inst]:].tobytes()
    return raw.split(b"\0", 1)[0].decode()


_CIRCUITS: dict[str, Circuit] = {}  # by netlist text: one standalone copy per circuit


def circuit(model: mujoco.MjModel, instance: int | None = None) -> Circuit:
    """A standalone Circuit built from a model's netlist (for names and signal evaluation)."""
    inst = _instance(model, instance)
    text = netlist(model, inst)
    c = _CIRCUITS.get(text)
    if c is None:
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_PLUGIN, inst) or "instance"
        c = Circuit(text, f"plugin instance '{name}' netlist")
        _CIRCUITS[text] = c
    return c


def section_drives(c: Circuit) -> dict[str, str]:
    """Spool element (``Role.SPOOL``: a valve section) -> the actuator element whose
    ``ctrl`` drives it: the actuator its reference parameter (``drive=``) names, as the
    engine resolved it. Spools that name no actuator are left out."""
    return {s: target for s in c.elements_with(Role.SPOOL)
            for target in c.references(s).values() if c.roles(target) & Role.ACTUATOR}


def actuator_elements(model: mujoco.MjModel, instance: int,
                      c: Circuit) -> dict[int, str | None]:
    """MuJoCo actuator id -> the actuator element it binds (``Circuit.bind_actuator``: the
    element it is named after, or the longest one whose name it ends with, as the plugin
    binds them), for the actuators of a plugin instance."""
    out: dict[int, str | None] = {}
    for a in range(model.nu):
        if model.actuator_plugin[a] != instance:
            continue
        out[a] = c.bind_actuator(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or "")
    return out


def geom_rgba(model: mujoco.MjModel, g: int) -> np.ndarray:
    """A geom's colour (r, g, b, a in 0..1): its material's when it has one."""
    k = model.geom_matid[g]
    return model.mat_rgba[k] if k >= 0 else model.geom_rgba[g]


def _instance(model: mujoco.MjModel, instance: int | None) -> int:
    ids = instances(model)
    if not ids:
        raise ValueError(f"the model has no {PLUGIN} plugin instance")
    if instance is None:
        return ids[0]
    if instance not in ids:
        raise ValueError(f"plugin instance {instance} is not an {PLUGIN} instance ({ids})")
    return instance


def _state(model: mujoco.MjModel, data: mujoco.MjData, inst: int) -> np.ndarray:
    a, n = model.plugin_stateadr[inst], model.plugin_statenum[inst]
    return data.plugin_state[a:a + n]


def signal_names(model: mujoco.MjModel, instance: int | None = None) -> list[str]:
    """Names of the circuit's signals (``boom.pA``, ``H1.p``, ...), the sensor's order."""
    return list(circuit(model, instance).signal_names)


def read_signals(model: mujoco.MjModel, data: mujoco.MjData,
                 instance: int | None = None) -> dict[str, float]:
    """Every circuit signal (SI units) at ``data.plugin_state``: after ``mj_step``, the end
    of the step."""
    inst = _instance(model, instance)
    c = circuit(model, inst)
    c.state = _state(model, data, inst)
    return c.signals()


def _equality_rows(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The rows of the constraint Jacobian that belong to active equality constraints."""
    rows = []
    dense = None
    for r in range(data.nefc):
        if data.efc_type[r] != mujoco.mjtConstraint.mjCNSTR_EQUALITY:
            continue
        if mujoco.mj_isSparse(model):
            row = np.zeros(model.nv)
            adr, nnz = data.efc_J_rowadr[r], data.efc_J_rownnz[r]
            row[data.efc_J_colind[adr:adr + nnz]] = data.efc_J[adr:adr + nnz]
        else:
            if dense is None:
                dense = data.efc_J.reshape(data.nefc, model.nv)
            row = dense[r].copy()
        rows.append(row)
    return np.array(rows)


def _settled_supply(c: Circuit, state: np.ndarray, seconds: float) -> np.ndarray:
    """``state`` with the circuit's dynamic states (pump displacements, galleries, pilot
    and return lines, spool travels) at their steady state for the commands in it, found by
    stepping a copy for ``seconds`` with every actuator held still; inputs, energy
    accumulators, discrete states and counters stay as they were (no work is booked)."""
    if seconds <= 0:
        return state
    c.state = state
    for name in c.input_names:
        if c.input_kind(name) in (InputKind.VELOCITY, InputKind.JOINTSPEED):
            c.set(name, 0.0)
    h = 10e-3  # the steady state is what counts: long L-stable steps reach it cheaply
    c.step(h, max(1, round(seconds / h)))
    out = state.copy()
    y = c.state_part("dynamic")
    out[y] = c.state[y]
    return out


def equilibrate(model: mujoco.MjModel, data: mujoco.MjData, instance: int | None = None,
                p_low: float = 0.5e6, settle: float = 1.0) -> dict[str, float]:
    """Set the chamber pressures that hold the current pose at rest, so that the machine does
    not sag at t = 0, with the supply side (pumps, galleries, pilot and return lines) at its
    steady state for the current spool commands (found by stepping the circuit alone for
    ``settle`` s with the actuators held; 0 skips it). Returns the actuator forces (N, or
    N*m) it solved for.

    Inverse dynamics at qvel = qacc = 0 (``mj_inverse``, contacts included) gives the
    generalized force to be supplied; the actuator forces F, together with the forces of the
    active equality constraints (closed linkage loops), are its least-squares solution
    through the actuator moments and the constraint rows. A cylinder's unloaded
    chamber is set to ``p_low`` (Pa) and the loaded one so that pA AA - pB AB = F (friction
    is zero at rest); each value is spread over the nodes joined to the chamber by fixed
    orifices (hose resistances). Motors: pA - pB = 2 pi T/(D gear) on top of ``p_low``.
    """
    inst = _instance(model, instance)
    c = circuit(model, inst)
    data.qvel[:] = 0
    data.qacc[:] = 0
    mujoco.mj_forward(model, data)
    data.qacc[:] = 0
    mujoco.mj_inverse(model, data)
    tau = data.qfrc_inverse.copy()
    acts = [i for i in range(model.nu) if model.actuator_plugin[i] == inst]
    moment = np.zeros((len(acts), model.nv))
    for k, a in enumerate(acts):
        out = model.actuator_outadr[a]
        adr, nnz = data.moment_rowadr[out], data.moment_rownnz[out]
        moment[k, data.moment_colind[adr:adr + nnz]] = data.actuator_moment[adr:adr + nnz]
    # closed loops (a bucket linkage's connect) carry forces too: the active equality
    # constraints' rows join the unknowns, so the actuators supply only what the loops don't
    rows = _equality_rows(model, data)
    a_mat = np.vstack([moment, rows]).T if len(rows) else moment.T
    sol, *_ = np.linalg.lstsq(a_mat, tau, rcond=None)
    forces = sol[:len(acts)]
    state = _state(model, data, inst).copy()
    c.state = _settled_supply(c, state, settle)
    names = {}
    bound = actuator_elements(model, inst, c)
    for k, a in enumerate(acts):
        elem = bound[a]
        if elem is None:
            continue
        f = float(forces[k])
        names[elem] = f
        info = c.actuator_info(elem)
        # the force gA pA + gB pB = f with the lower chamber at p_low, (gA, gB) the output
        # per chamber pressure the engine uses (cylinder: AA, -AB m^2; motor: +-gear D/(2 pi))
        ga, gb = info.dFdp
        if f >= p_low * (ga + gb):
            pa, pb = (f - p_low * gb) / ga, p_low
        else:
            pa, pb = p_low, (f - p_low * ga) / gb
        for node, p in zip(info.ports, (pa, pb)):
            for n in c.joined_by_orifices(node):
                c.set_pressure(n, p)
    _state(model, data, inst)[:] = c.state
    mujoco.mj_forward(model, data)
    return names
