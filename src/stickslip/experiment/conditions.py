"""Physical conditions of the rig and their diagrams (the paper's section 5.2, Figures 13-14).

The friction at the brake depends on the normal force, the temperature (through the oil's
viscosity), the lubricant and the pad material; the paper re-identifies the lower-disc friction
for each condition and compares the resulting bifurcation diagrams with experimental ones. A
*registry* names the conditions, each with its own parameter file (identified with
``stickslip identify``) and optionally a folder of steady-state recordings, in a TOML file::

    # conditions.toml: paths relative to this file
    [conditions.nominal]
    params = "nominal.toml"         # or "table1" for the paper's Table 1
    normal_force = 20.5             # [N]
    temperature = 25.0              # [degC]
    lubricant = "ondina oil 68"
    pad_material = "bronze"
    recordings = "recordings/nominal"   # optional: constant-voltage recordings
    description = "as in Table 1"

    [conditions.low_force]
    params = "low_force.toml"
    normal_force = 15.0
    ...

The numbers of a condition are the user's: the paper gives Table 1 only for the nominal
condition and shows the other friction curves only as figures, so stickslip ships no invented
values; the example (``examples/physical_conditions.py``) generates hypothetical conditions
synthetically and says so.

Units: normal force [N], temperature [degC], everything else as in Table 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._io import read_toml, to_jsonable
from .._result import ResultBase
from .._validate import finite_number, path_argument
from ..errors import InputError, ParameterError
from ..params import Parameters

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from ..analysis.diagram import Diagram, DiagramOptions
    from ..friction import FrictionLaw
    from .diagram import ExperimentalDiagram

#: descriptive keys of a condition besides ``params``, ``recordings`` and ``description``
DESCRIPTORS = {"normal_force": "N", "temperature": "degC", "lubricant": "", "pad_material": ""}


@dataclass(frozen=True, eq=False)
class Condition:
    """One physical condition of the rig.

    Attributes
    ----------
    name : str
        Key in the registry.
    params : Parameters
        Its identified parameters.
    normal_force : float or None
        Normal force at the brake [N].
    temperature : float or None
        Laboratory (oil) temperature [degC].
    lubricant, pad_material, description : str
    recordings : Path or None
        Folder (or file) of constant-voltage steady-state recordings.
    params_source : str
        Where the parameters came from.
    """

    name: str
    params: Parameters = field(repr=False)
    normal_force: float | None = None
    temperature: float | None = None
    lubricant: str = ""
    pad_material: str = ""
    description: str = ""
    recordings: Path | None = None
    params_source: str = ""

    @property
    def label(self) -> str:
        """Name with the numbers that tell the conditions apart."""
        parts = []
        if self.normal_force is not None:
            parts.append(f"{self.normal_force:g} N")
        if self.temperature is not None:
            parts.append(f"{self.temperature:g} \N{DEGREE SIGN}C")
        if self.lubricant:
            parts.append(self.lubricant)
        if self.pad_material:
            parts.append(self.pad_material)
        return self.name + (f" ({', '.join(parts)})" if parts else "")

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "normal_force": self.normal_force,
                "temperature": self.temperature, "lubricant": self.lubricant,
                "pad_material": self.pad_material, "description": self.description,
                "recordings": None if self.recordings is None else str(self.recordings),
                "params_source": self.params_source, "parameters": self.params.to_dict()}


def load_conditions(path: str | Path) -> list[Condition]:
    """Read a registry (module docstring); paths in it are relative to the file.

    Raises
    ------
    InputError
        For an unreadable file, a missing or unknown key, a wrong type, or a missing file.
    """
    path = path_argument("path", path)
    data = read_toml(path, "registry")
    table = data.get("conditions")
    if not isinstance(table, dict) or not table:
        raise InputError(f"{path}: no [conditions.NAME] tables")
    base = path.parent
    out = []
    for name, entry in table.items():
        where = f"{path}: [conditions.{name}]"
        if not isinstance(entry, dict):
            raise InputError(f"{where} must be a table")
        unknown = sorted(set(entry) - set(DESCRIPTORS) - {"params", "recordings",
                                                           "description"})
        if unknown:
            raise InputError(f"{where}: unknown key(s) {', '.join(unknown)}; known: params, "
                             f"recordings, description, {', '.join(DESCRIPTORS)}")
        source = entry.get("params")
        if not isinstance(source, str):
            raise InputError(f"{where}: 'params' (a parameter file, or \"table1\") is required")
        if source == "table1":
            params = Parameters.nominal()
        else:
            file = base / source
            if not file.is_file():
                raise InputError(f"{where}: parameter file {file} not found")
            try:
                params = Parameters.from_toml(file)
            except ParameterError as exc:
                raise InputError(f"{where}: {file}: {exc}") from None
        numbers = {}
        for key in ("normal_force", "temperature"):
            value = entry.get(key)
            numbers[key] = None if value is None else finite_number(
                f"{where}: {key} [{DESCRIPTORS[key]}]", value)
        if numbers["normal_force"] is not None and numbers["normal_force"] < 0:
            raise InputError(f"{where}: normal_force = {numbers['normal_force']} N must be >= 0")
        texts = {}
        for key in ("lubricant", "pad_material", "description"):
            value = entry.get(key, "")
            if not isinstance(value, str):
                raise InputError(f"{where}: {key} must be a string")
            texts[key] = value
        recordings = None
        if "recordings" in entry:
            if not isinstance(entry["recordings"], str):
                raise InputError(f"{where}: recordings must be a path")
            recordings = base / entry["recordings"]
            if not recordings.exists():
                raise InputError(f"{where}: recordings {recordings} not found")
        out.append(Condition(name=name, params=params, recordings=recordings,
                             params_source=source, normal_force=numbers["normal_force"],
                             temperature=numbers["temperature"], lubricant=texts["lubricant"],
                             pad_material=texts["pad_material"],
                             description=texts["description"]))
    return out


@dataclass(frozen=True, eq=False)
class ConditionResults(ResultBase):
    """Diagrams (and experimental diagrams) of several conditions.

    Attributes
    ----------
    conditions : tuple of Condition
    diagrams : dict
        Condition name -> continuation :class:`~stickslip.analysis.diagram.Diagram`.
    experiments : dict
        Condition name -> :class:`~stickslip.experiment.ExperimentalDiagram` (conditions with
        recordings only).
    """

    conditions: tuple[Condition, ...]
    diagrams: dict[str, Diagram]
    experiments: dict[str, ExperimentalDiagram]

    def to_dict(self) -> dict[str, Any]:
        out = []
        for c in self.conditions:
            entry = c.to_dict()
            diagram = self.diagrams[c.name]
            entry["special_points"] = [
                {"label": sp.label, "kind": sp.kind, "u": sp.u, "omega_l": sp.omega_l}
                for sp in diagram.special_points]
            if c.name in self.experiments:
                entry["experiment"] = self.experiments[c.name].to_dict()
            out.append(entry)
        return dict(to_jsonable({"conditions": out}))

    @property
    def friction_laws(self) -> dict[str, FrictionLaw]:
        """Condition label -> its lower-disc friction law (what the plot draws)."""
        return {c.label: c.params.lower_friction() for c in self.conditions}

    def to_dataframe(self) -> pd.DataFrame:
        """One row per special point of each condition's diagram: the condition and its
        descriptors (normal force [N], temperature [degC], ...), the point's label, kind,
        u [V] and omega_l [rad/s], and the number of experimental points of the condition."""
        import pandas as pd

        rows = []
        for c in self.conditions:
            described = {"condition": c.name, "normal_force": c.normal_force,
                         "temperature": c.temperature, "lubricant": c.lubricant,
                         "pad_material": c.pad_material}
            measured = self.experiments.get(c.name)
            n_points = len(measured.points) if measured is not None else 0
            for sp in self.diagrams[c.name].special_points:
                rows.append({**described, "label": sp.label, "kind": sp.kind, "u": sp.u,
                             "omega_l": sp.omega_l, "experimental_points": n_points})
        columns = ["condition", *DESCRIPTORS, "label", "kind", "u", "omega_l",
                   "experimental_points"]
        return pd.DataFrame(rows, columns=columns)

    def plot(self, path: str | Path | None = None) -> Figure:
        """Friction curves and overlaid diagrams of the conditions (see
        :func:`stickslip.plots.experiment.plot_conditions`)."""
        from ..plots.experiment import plot_conditions

        return plot_conditions(self, path)

    def summary(self) -> str:
        lines = []
        for c in self.conditions:
            points = ", ".join(f"{sp.label or sp.kind} {sp.u:.4g} V"
                               for sp in self.diagrams[c.name].special_points)
            lines.append(f"{c.label}: {points}")
            if c.name in self.experiments:
                e = self.experiments[c.name]
                lines.append(f"  {len(e.points)} experimental steady states"
                             + (" (SYNTHETIC)" if e.synthetic else ""))
        return "\n".join(lines)


def compare_conditions(conditions: list[Condition], *, u_min: float = 0.0, u_max: float = 5.0,
                       options: DiagramOptions | None = None,
                       quiet: bool = False) -> ConditionResults:
    """The continuation diagram of every condition over [u_min, u_max] [V], and the
    experimental diagram of those with recordings."""
    from ..analysis.diagram import DiagramOptions, bifurcation_diagram
    from .diagram import experimental_diagram

    if not conditions:
        raise InputError("no conditions given")
    names = [c.name for c in conditions]
    if len(set(names)) != len(names):
        raise InputError(f"condition names must be distinct: {names}")
    options = options or DiagramOptions()
    diagrams = {c.name: bifurcation_diagram(c.params, u_min, u_max, options=options,
                                            quiet=quiet) for c in conditions}
    experiments = {c.name: experimental_diagram(c.recordings, quiet=quiet)
                   for c in conditions if c.recordings is not None}
    return ConditionResults(conditions=tuple(conditions), diagrams=diagrams,
                            experiments=experiments)
