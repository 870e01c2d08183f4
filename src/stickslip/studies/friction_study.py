"""The paper's friction studies (section 4.2): a family of lower-disc friction curves and the
bifurcation diagram of each member, computed with the same continuation as the nominal one."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._progress import Progress
from .._result import ResultBase
from .._validate import finite_number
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
    still goes on there says so in its diagram's ``ends``); ``requested`` the range asked
    for. Special points are labelled after the nominal member's
    (:meth:`BifurcationDiagram.relabelled_like`)."""

    study: str
    members: tuple[StudyMember, ...]
    characteristics: tuple[FrictionCharacteristics, ...]
    diagrams: tuple[BifurcationDiagram, ...]
    invariants: dict[str, float]
    elapsed: float
    ranges: tuple[tuple[float, float], ...] = ()
    u_limit: float = float("nan")
    requested: tuple[float, float] = (float("nan"), float("nan"))

    def to_dict(self) -> dict[str, Any]:
        members = []
        for m, c, d in zip(self.members, self.characteristics, self.diagrams, strict=True):
            members.append({"name": m.name, **c.to_dict(), "law": m.law.to_dict(),
                            "special_points": [sp.to_dict() for sp in d.special_points],
                            "branches": d.to_dict()["branches"],
                            "range": [d.u_min, d.u_max], "ends": d.ends})
        return {"study": self.study, "members": members, "invariants": self.invariants,
                "elapsed_seconds": self.elapsed, "u_limit": self.u_limit,
                "requested_range": list(self.requested)}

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
            if _beyond_upper_end(d):
                lines.append(f"    stick-slip goes on beyond {d.u_max:g} V (the limit): its "
                             "end is not found")
            elif d.u_max > self.requested[1]:
                lines.append(f"    range widened to {d.u_max:g} V to find the end of "
                             "stick-slip")
            if _beyond_lower_end(d):
                lines.append(f"    stick-slip goes on below {d.u_min:g} V (the range is "
                             "widened upwards only: lower --u-min to see where it ends)")
        return "\n".join(lines)


#: the most diagrams a study may compute (its members times the widenings of each);
#: STICKSLIP_WORK_LIMIT raises it with the other work limits
MAX_DIAGRAMS = 100


def study_diagrams(members: int, u_min: float, u_max: float, u_limit: float) -> int:
    """The most diagrams a study of ``members`` curves computes over [u_min, u_max] widened
    up to ``u_limit`` [V]: each member's first diagram and one per widening by the width
    ``u_max - u_min``."""
    width = u_max - u_min
    widenings = math.ceil((u_limit - u_max) / width - 1e-9) if u_limit > u_max else 0
    return members * (1 + max(widenings, 0))


def run_study(params: Parameters, study: str, u_min: float = 0.0, u_max: float = 5.0, *,
              variants: tuple[tuple[str, float], ...] | None = None,
              options: DiagramOptions = DiagramOptions(), quiet: bool = False,
              u_limit: float | None = None, max_diagrams: float = MAX_DIAGRAMS
              ) -> StudyResult:
    """Build the family of ``study`` from ``params``' Stribeck law and compute every member's
    bifurcation diagram over [u_min, u_max] [V].

    A member whose stick-slip branch leaves the range at its upper end while sticking is
    recomputed on a range widened upwards by the requested width at a time, until its end of
    stick-slip is found or ``u_limit`` [V] (default ``u_min + 4 (u_max - u_min)``; ``u_max``:
    never widen) is reached: at most :func:`study_diagrams` diagrams, refused beyond
    ``max_diagrams`` before any work. Stick-slip that leaves the range at its lower end is
    reported, not chased (widening upwards cannot end it). Labels follow the nominal member's
    points.

    Raises
    ------
    InputError
        For an empty or decreasing range, ``u_limit`` below ``u_max``, or more diagrams than
        ``max_diagrams``.
    """
    began = time.perf_counter()
    u_min = finite_number("u_min", u_min)
    u_max = finite_number("u_max", u_max)
    if not u_max > u_min:
        raise InputError(f"the voltage range [{u_min:g}, {u_max:g}] V must be increasing")
    members = study_family(params, study, variants)
    width = u_max - u_min
    limit = u_min + 4.0 * width if u_limit is None else finite_number("u_limit", u_limit)
    if not limit >= u_max:
        raise InputError(f"u_limit = {limit:g} V must not lie below u_max = {u_max:g} V")
    count = study_diagrams(len(members), u_min, u_max, limit)
    if not count <= max_diagrams:
        raise InputError(f"the study could compute {count:.3g} diagrams ({len(members)} "
                         f"curves over [{u_min:g}, {u_max:g}] V, each widened up to "
                         f"{limit:g} V), beyond the limit of {max_diagrams:.3g}: lower "
                         "u_limit or widen the range")
    diagrams: list[BifurcationDiagram] = []
    with Progress(f"study {study}", total=len(members), quiet=quiet, unit="curves") as progress:
        for m in members:
            hi = u_max
            diagram = bifurcation_diagram(m.params, u_min, hi, options=options, quiet=True)
            while _beyond_upper_end(diagram) and hi < limit:
                hi = min(limit, hi + width)
                progress.write(f"{m.name}: stick-slip goes on beyond {diagram.u_max:g} V; "
                               f"widening the range to {hi:g} V (up to {limit:g} V)")
                diagram = bifurcation_diagram(m.params, u_min, hi, options=options,
                                              quiet=True)
            diagrams.append(diagram if not diagrams else diagram.relabelled_like(diagrams[0]))
            progress.update(1, m.name)
    return StudyResult(study, tuple(members), tuple(m.characteristics for m in members),
                       tuple(diagrams), invariant_errors(study, members),
                       time.perf_counter() - began,
                       ranges=tuple((d.u_min, d.u_max) for d in diagrams), u_limit=limit,
                       requested=(u_min, u_max))


def _beyond_upper_end(diagram: BifurcationDiagram) -> bool:
    """A stick-slip branch of ``diagram`` left its range at the upper end while sticking."""
    middle = 0.5 * (diagram.u_min + diagram.u_max)
    return any(e["stick_slip_beyond"] and e["value"] > middle for e in diagram.ends)


def _beyond_lower_end(diagram: BifurcationDiagram) -> bool:
    """A stick-slip branch of ``diagram`` left its range at the lower end while sticking."""
    middle = 0.5 * (diagram.u_min + diagram.u_max)
    return any(e["stick_slip_beyond"] and e["value"] <= middle for e in diagram.ends)
