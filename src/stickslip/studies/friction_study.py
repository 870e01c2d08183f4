"""The paper's friction studies (section 4.2): a family of lower-disc friction curves and the
bifurcation diagram of each member, computed with the same continuation as the nominal one."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._progress import Progress
from .._result import ResultBase
from ..analysis.diagram import BifurcationDiagram, DiagramOptions, bifurcation_diagram
from ..params import Parameters
from .characteristics import FrictionCharacteristics
from .friction_families import StudyMember, invariant_errors, study_family

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True, eq=False)
class StudyResult(ResultBase):
    """A friction study: members (curve, characteristics, diagram) and the invariants."""

    study: str
    members: tuple[StudyMember, ...]
    characteristics: tuple[FrictionCharacteristics, ...]
    diagrams: tuple[BifurcationDiagram, ...]
    invariants: dict[str, float]
    elapsed: float

    def to_dict(self) -> dict[str, Any]:
        members = []
        for m, c, d in zip(self.members, self.characteristics, self.diagrams, strict=True):
            members.append({"name": m.name, **c.to_dict(), "law": m.law.to_dict(),
                            "special_points": [sp.to_dict() for sp in d.special_points],
                            "branches": d.to_dict()["branches"]})
        return {"study": self.study, "members": members, "invariants": self.invariants,
                "elapsed_seconds": self.elapsed}

    def to_dataframe(self) -> pd.DataFrame:
        """One row per member and special point: member, its characteristic numbers, the
        point's label, kind, value [V] and omega_l [rad/s]."""
        import pandas as pd

        rows = []
        for m, c, d in zip(self.members, self.characteristics, self.diagrams, strict=True):
            numbers = c.to_dict()
            for sp in d.special_points:
                rows.append({"member": m.name, **numbers, "label": sp.label, "kind": sp.kind,
                             "u": sp.value, "omega_l": sp.omega})
        return pd.DataFrame(rows)

    def plot(self, path: str | Path | None = None) -> Any:
        from ..plots.friction import plot_study

        return plot_study(self, path)

    def summary(self) -> str:
        lines = [f"friction study '{self.study}' ({len(self.members)} curves, "
                 f"{self.elapsed:.1f} s); invariants kept to "
                 + ", ".join(f"{k} {v:.1e}" for k, v in self.invariants.items())]
        for m, c, d in zip(self.members, self.characteristics, self.diagrams, strict=True):
            points = ", ".join(f"{sp.label} {sp.kind} {sp.value:.4f} V"
                               + (f" ({sp.info['criticality']})" if sp.kind == "hopf" else "")
                               for sp in d.special_points)
            lines.append(f"  {m.name}: min {c.minimum_torque:.4f} N m at {c.minimum_omega:.3f}"
                         f" rad/s, max negative slope {c.max_negative_slope:.4f}, slope at 0+ "
                         f"{c.low_velocity_slope:.4f}, viscous {c.viscous_slope:.4f}")
            lines.append(f"    {points}")
        return "\n".join(lines)


def run_study(params: Parameters, study: str, u_min: float = 0.0, u_max: float = 5.0, *,
              variants: tuple[tuple[str, float], ...] | None = None,
              options: DiagramOptions = DiagramOptions(), quiet: bool = False) -> StudyResult:
    """Build the family of ``study`` from ``params``' Stribeck law and compute every member's
    bifurcation diagram over [u_min, u_max] [V]."""
    began = time.perf_counter()
    members = study_family(params, study, variants)
    diagrams = []
    with Progress(f"study {study}", total=len(members), quiet=quiet, unit="curves") as progress:
        for m in members:
            diagrams.append(bifurcation_diagram(m.params, u_min, u_max, options=options,
                                                quiet=True))
            progress.update(1, m.name)
    return StudyResult(study, tuple(members), tuple(m.characteristics for m in members),
                       tuple(diagrams), invariant_errors(study, members),
                       time.perf_counter() - began)
