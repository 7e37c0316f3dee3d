"""Where a circuit's pump work went: one breakdown for ``excahyd circuit`` and ``excahyd run``.

The engine accumulates, in J: every pump's work put in (``H1.W``), every element's loss
(``<element>.E``: orifice, valve and relief throttling, pump and cylinder leakage), each
actuator's hydraulic work converted (cylinder ``W = int Fh v dt``, motor ``W = int (pA - pB)
Q dt``) and each node's compression energy (``N.E``). Their balance closes:
pump work = losses + actuator work + stored compression energy. Of an actuator's work, its
friction (cylinder ``Ef``) or mechanical loss (motor ``Em``) stays in the actuator and the rest
reaches the mechanism.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class EnergyBalance:
    """Energies in J, from the accumulators at one instant."""

    pump_work: float                 # work put in by all pumps
    losses: dict[str, float]         # element -> throttling/leakage loss
    actuator_work: dict[str, float]  # cylinder/motor -> hydraulic work converted
    friction: dict[str, float]       # cylinder/motor -> friction or mechanical loss (of its work)
    stored: float                    # compression energy in the nodes (tank included)

    @property
    def mechanical_work(self) -> float:
        """Work the actuators pass to the mechanism: their work less friction, J."""
        return sum(self.actuator_work.values()) - sum(self.friction.values())

    @property
    def residual(self) -> float:
        """pump work - (losses + actuator work + stored), J: round-off only."""
        return self.pump_work - (sum(self.losses.values()) + sum(self.actuator_work.values())
                                 + self.stored)


def energy_balance(signals: Mapping[str, float], element_types: Mapping[str, str],
                   nodes: Sequence[str]) -> EnergyBalance:
    """The breakdown from a signal table (``Circuit.signals()`` or one row of a run) and the
    circuit's element types (``{name: type}``) and node names."""
    pumps = [e for e, t in element_types.items() if t in ("pump", "varpump")]
    acts = [e for e, t in element_types.items() if t in ("cylinder", "motor")]
    losses = {e: signals[e + ".E"] for e, t in element_types.items()
              if t not in ("node", "tank") and e + ".E" in signals}
    work = {e: signals[e + ".W"] for e in acts}
    fric = {}
    for e in acts:
        key = e + (".Ef" if element_types[e] == "cylinder" else ".Em")
        if key in signals:
            fric[e] = signals[key]
    stored = sum(signals[n + ".E"] for n in nodes if n + ".E" in signals)
    return EnergyBalance(sum(signals[p + ".W"] for p in pumps), losses, work, fric, stored)


def format_balance(b: EnergyBalance, indent: str = "  ") -> list[str]:
    """Report lines: pump work, then every loss, actuator work and the stored energy, kJ."""
    scale = max(abs(b.pump_work), 1.0)
    out = [f"pump work {b.pump_work / 1e3:.3f} kJ, where it went [kJ]:"]
    for k, v in sorted(b.losses.items(), key=lambda kv: -abs(kv[1])):
        if abs(v) > 1e-9 * scale:
            out.append(f"{indent}{k:14s} {v / 1e3:10.4f}  loss ({100 * v / scale:.1f} %)")
    for k, v in b.actuator_work.items():
        f = b.friction.get(k, 0.0)
        out.append(f"{indent}{k:14s} {v / 1e3:10.4f}  actuator work: {(v - f) / 1e3:.4f} to the "
                   f"mechanism, {f / 1e3:.4f} friction")
    out.append(f"{indent}{'nodes':14s} {b.stored / 1e3:10.4f}  compression energy stored")
    out.append(f"{indent}{'balance':14s} {b.residual / 1e3:10.2e}  (pump work - all of the above)")
    return out
