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
from ..errors import InputError
from ..params import Parameters
from .characteristics import FrictionCharacteristics
from .friction_families import StudyMember, invariant_errors, study_family

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True, eq=False)
class StudyResult(ResultBase):
    """A friction study: members (curve, characteristics, diagram) and the invariants.

    ``ranges`` holds each member's voltage range [V]: the requested one, widened for a
    member whose stick-slip went on beyond it (up to ``u_limit``; a member whose stick-slip
    still goes on there says so in its diagram's ``ends``). Special points are labelled after
    the nominal member's (:meth:`BifurcationDiagram.relabelled_like`)."""

    study: str
    members: tuple[StudyMember, ...]
    characteristics: tuple[FrictionCharacteristics, ...]
    diagrams: tuple[BifurcationDiagram, ...]
    invariants: dict[str, float]
    elapsed: float
    ranges: tuple[tuple[float, float], ...] = ()
    u_limit: float = float("nan")

    def to_dict(self) -> dict[str, Any]:
        members = []
        for m, c, d in zip(self.members, self.characteristics, self.diagrams, strict=True):
            members.append({"name": m.name, **c.to_dict(), "law": m.law.to_dict(),
                            "special_points": [sp.to_dict() for sp in d.special_points],
                            "branches": d.to_dict()["branches"],
                            "range": [d.u_min, d.u_max], "ends": d.ends})
        return {"study": self.study, "members": members, "invariants": self.invariants,
                "elapsed_seconds": self.elapsed, "u_limit": self.u_limit}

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
            if d.stick_slip_beyond_range:
                lines.append(f"    stick-slip goes on beyond {d.u_max:g} V (the limit): its "
                             "end is not found")
            elif d.u_max > self.diagrams[0].u_max:
                lines.append(f"    range widened to {d.u_max:g} V to find the end of "
                             "stick-slip")
        return "\n".join(lines)


def run_study(params: Parameters, study: str, u_min: float = 0.0, u_max: float = 5.0, *,
              variants: tuple[tuple[str, float], ...] | None = None,
              options: DiagramOptions = DiagramOptions(), quiet: bool = False,
              u_limit: float | None = None) -> StudyResult:
    """Build the family of ``study`` from ``params``' Stribeck law and compute every member's
    bifurcation diagram over [u_min, u_max] [V].

    A member whose stick-slip branch leaves the range while sticking is recomputed on a range
    widened by the requested width at a time, until its end of stick-slip is found or
    ``u_limit`` [V] (default ``u_min + 4 (u_max - u_min)``) is reached. Labels follow the
    nominal member's points.
    """
    began = time.perf_counter()
    members = study_family(params, study, variants)
    width = u_max - u_min
    limit = u_min + 4.0 * width if u_limit is None else float(u_limit)
    if not limit >= u_max:
        raise InputError(f"u_limit = {limit:g} V must not lie below u_max = {u_max:g} V")
    diagrams: list[BifurcationDiagram] = []
    with Progress(f"study {study}", total=len(members), quiet=quiet, unit="curves") as progress:
        for m in members:
            hi = u_max
            diagram = bifurcation_diagram(m.params, u_min, hi, options=options, quiet=True)
            while diagram.stick_slip_beyond_range and hi < limit:
                hi = min(limit, hi + width)
                progress.write(f"{m.name}: stick-slip goes on beyond {diagram.u_max:g} V; "
                               f"widening the range to {hi:g} V")
                diagram = bifurcation_diagram(m.params, u_min, hi, options=options,
                                              quiet=True)
            diagrams.append(diagram if not diagrams else diagram.relabelled_like(diagrams[0]))
            progress.update(1, m.name)
    return StudyResult(study, tuple(members), tuple(m.characteristics for m in members),
                       tuple(diagrams), invariant_errors(study, members),
                       time.perf_counter() - began,
                       ranges=tuple((d.u_min, d.u_max) for d in diagrams), u_limit=limit)
