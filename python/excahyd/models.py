"""The one registry of what the package ships: machine models (MJCF), circuits (netlists) and
scenarios (TOML), each found by name in its installed folder."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ._lib import plugin_library

_HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class Shelf:
    """One kind of shipped file: its folder, its suffix, and files of that suffix that are
    not shipped items (the models' ``*.src.xml`` sources)."""

    kind: str        # what one item is, for messages: "model", "circuit", "scenario"
    where: str       # "package" (next to the Python sources) or "library" (next to the .so)
    folder: str
    suffix: str
    exclude: str = ""  # a part of the name that marks a file as no item

    @property
    def folder_path(self) -> Path:
        # models and scenarios are installed next to the library (also in editable installs,
        # where the Python sources stay in the source tree), circuits with the package
        base = _HERE if self.where == "package" else Path(plugin_library()).parent
        return base / self.folder

    def names(self) -> list[str]:
        """The shipped items' names, sorted."""
        return sorted(p.name[: -len(self.suffix)] for p in self.folder_path.glob(f"*{self.suffix}")
                      if not (self.exclude and self.exclude in p.name))

    def path(self, name: str) -> Path:
        """Path of a shipped item by name; FileNotFoundError naming the shipped ones."""
        p = self.folder_path / f"{name}{self.suffix}"
        if p.exists() and not (self.exclude and self.exclude in p.name):
            return p
        raise FileNotFoundError(f"no shipped {self.kind} {name!r}; shipped: "
                                f"{', '.join(self.names()) or 'none'}")


MODELS = Shelf("model", "library", "mjcf", ".xml", exclude=".src")
CIRCUITS = Shelf("circuit", "package", "circuits", ".net")
SCENARIOS = Shelf("scenario", "library", "scenarios", ".toml")


def model_names() -> list[str]:
    """Names of the shipped machine models (``borex2201``, ``excavator20t``, ...)."""
    return MODELS.names()


def circuit_names() -> list[str]:
    """Names of the shipped circuit netlists."""
    return CIRCUITS.names()


def circuit_path(name: str) -> Path:
    """Path of a shipped circuit netlist by name (``rig_cylinder``, ``borex2201``,
    ``excavator20t``), or of a netlist file given by path."""
    q = Path(name)
    if q.suffix and q.exists():
        return q
    if name in CIRCUITS.names():
        return CIRCUITS.path(name)
    raise FileNotFoundError(f"no shipped circuit or netlist file {name!r}; shipped: "
                            f"{', '.join(CIRCUITS.names()) or 'none'}")
