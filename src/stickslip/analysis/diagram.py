"""The bifurcation diagram: equilibrium branch, all cycle branches, their special points.

Cycle branches start at every Hopf point of the equilibrium branch (from the critical
eigenvector) and, optionally, at steady states simulated at seed voltages; each is followed
through the onset and end of stick-slip until it leaves the voltage range or returns to a
Hopf point. Special points are labelled in the paper's style: A the sticking threshold, B, C
the Hopf points, then D, E, ... the discontinuous folds in increasing u; smooth folds F1..,
grazings G1.., period doublings PD1.., Neimark-Sacker points NS1...
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._progress import Progress
from .._result import ResultBase
from .._validate import check_fields, finite_number, of_type
from ..errors import ConvergenceError, InputError, IntegrationError
from ..model import CompiledModel
from ..paths import ParameterPath
from ..rig import Rig
from ..system import SystemLike, as_rig, parameter_name, public_system, system_dict
from ..system import axis_label as _axis_label
from ..vocabulary import EndReason, PointKind
from .branch_switching import period_two_start
from .continuation import ContinuationOptions
from .cycle_branch import CycleBranch, continue_cycles, hopf_cycle
from .equilibrium_branch import EquilibriumBranch, equilibrium_branch
from .equilibrium_continuation import equilibria_along
from .hopf import HopfPoint, hopf_point
from .periodic import PeriodicOrbit, ShootingOptions, periodic_orbit_from_simulation
from .special_points import SpecialPoint

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True)
class DiagramOptions:
    """Settings of :func:`bifurcation_diagram`.

    Attributes
    ----------
    hopf_amplitude : float
        omega_l amplitude [rad/s] of the first cycle computed at each Hopf point.
    seeds : tuple of float
        Voltages [V] at which a simulated steady cycle seeds a branch if it is not on a branch
        found from the Hopf points (branches not connected to any Hopf point).
    continuation, shooting : options of the two layers.
    equilibrium_points : int
        Samples of the equilibrium branch.
    period_doubling_depth : int
        Levels of branch switching at smooth period doublings: 1 follows the period-2 branch
        born at every flip of a cycle branch, 2 also the period-4 branches born on those, 0
        none.
    """

    hopf_amplitude: float = 1e-3
    seeds: tuple[float, ...] = ()
    continuation: ContinuationOptions = field(default_factory=lambda: ContinuationOptions(
        ds=0.002, ds_max=0.2, max_points=3000))
    shooting: ShootingOptions = field(default_factory=ShootingOptions)
    equilibrium_points: int = 400
    period_doubling_depth: int = 1

    def __post_init__(self) -> None:
        check_fields(self)  # seeds: finite numbers; the nested options: their types
        if self.hopf_amplitude <= 0:
            raise InputError(f"DiagramOptions.hopf_amplitude = {self.hopf_amplitude!r} must be "
                             "> 0 [rad/s]")
        if self.equilibrium_points < 2:
            raise InputError(f"DiagramOptions.equilibrium_points = {self.equilibrium_points!r} "
                             "must be >= 2")


@dataclass(frozen=True, eq=False)
class BifurcationDiagram(ResultBase):
    """A bifurcation diagram in the input u (voltage [V] on the reference set-up) or in any
    parameter path at a fixed input.

    Attributes
    ----------
    rig : Rig
        The system (:attr:`params` as the user gave it).
    u_min, u_max : float
        The range of the parameter.
    equilibria : EquilibriumBranch
    cycles : tuple of CycleBranch
    special_points : tuple of SpecialPoint
        All special points, labelled, sorted by u.
    elapsed : float
        Computation time [s].
    failures : tuple of str
        Cycle branches that could not be started or followed, with the reason (the diagram
        is then incomplete there; empty when every branch was computed).
    parameter : str
        The parameter path (``"u"`` for the input).
    u : float or None
        The fixed input of a diagram in another parameter.
    """

    rig: Rig
    u_min: float
    u_max: float
    equilibria: EquilibriumBranch
    cycles: tuple[CycleBranch, ...]
    special_points: tuple[SpecialPoint, ...]
    elapsed: float = 0.0
    failures: tuple[str, ...] = ()
    parameter: str = "u"
    u: float | None = None

    @property
    def params(self) -> Any:
        """The system as given: :class:`~stickslip.Parameters` or the rig."""
        return public_system(self.rig)

    @property
    def axis_label(self) -> str:
        """Label of the parameter axis: ``"input voltage u [V]"`` on the reference set-up,
        else the path and its unit (e.g. ``"bit.normal_force [N]"``)."""
        return _axis_label(self.rig, self.parameter)

    @property
    def ends(self) -> list[dict[str, Any]]:
        """How every cycle branch ended: ``branch`` (1-based), ``reason`` (an
        :class:`~stickslip.vocabulary.EndReason` value), ``message``, ``value`` (the parameter
        at its last orbit), ``sticks`` (that orbit's lower disc sticks) and
        ``stick_slip_beyond``: the branch left the range while its cycles stick, so stick-slip
        goes on beyond the range and its end is not in this diagram."""
        out = []
        for i, branch in enumerate(self.cycles, start=1):
            last = branch.orbits[-1]
            out.append({"branch": i, "reason": branch.end_reason.value, "message": branch.end,
                        "value": last.value, "sticks": bool(last.sticks),
                        "stick_slip_beyond": bool(branch.end_reason is EndReason.LEFT_RANGE
                                                  and last.sticks)})
        return out

    @property
    def stick_slip_beyond_range(self) -> bool:
        """True if a stick-slip branch leaves the range (see :attr:`ends`)."""
        return any(e["stick_slip_beyond"] for e in self.ends)

    def relabelled_like(self, reference: BifurcationDiagram) -> BifurcationDiagram:
        """This diagram with its special points labelled after ``reference``'s (a diagram of
        a neighbouring system, e.g. the nominal member of a study): see
        :func:`match_labels`."""
        width = max(self.u_max - self.u_min, 1e-300)
        special = match_labels(list(self.special_points), list(reference.special_points),
                               width)
        return _with_points(self, special)

    def point(self, label: str) -> SpecialPoint:
        """The special point with this label (e.g. ``"E"``)."""
        for sp in self.special_points:
            if sp.label == label:
                return sp
        raise KeyError(f"no special point labelled {label!r}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``branches`` (``kind`` equilibrium/cycle with ``points``) and
        ``special_points``."""
        eq = self.equilibria.to_dict()
        branches: list[dict[str, Any]] = [{"kind": "equilibrium", "points": eq["branch"],
                                           "unstable_omega_intervals":
                                               eq["unstable_omega_intervals"]}]
        branches += [c.to_dict() for c in self.cycles]
        return {"u_range": [self.u_min, self.u_max], "branches": branches,
                "special_points": [sp.to_dict() for sp in self.special_points],
                "sticking_threshold_u": eq["sticking_threshold_u"],
                "hopf": eq["hopf"], "parameters": system_dict(self.rig),
                "elapsed_seconds": self.elapsed, "failures": list(self.failures),
                "parameter": self.parameter, "range": [self.u_min, self.u_max],
                "input": self.u, "ends": self.ends}

    def to_dataframe(self) -> pd.DataFrame:
        """Long table: one row per branch point (branch index, kind, u, omega_l min/max,
        stable, sticks, period)."""
        import pandas as pd

        eq = self.equilibria
        rows: list[dict[str, Any]] = [
            {"branch": 0, "kind": "equilibrium", "u": u, "omega_l_min": w, "omega_l_max": w,
             "stable": s, "sticks": bool(z), "period": np.nan}
            for u, w, s, z in zip(eq.u, eq.omega, eq.stable, eq.is_set, strict=True)]
        for i, c in enumerate(self.cycles, start=1):
            rows += [{"branch": i, "kind": "cycle", "u": o.value, "omega_l_min": o.omega_l_min,
                      "omega_l_max": o.omega_l_max, "stable": o.stable, "sticks": o.sticks,
                      "period": o.period} for o in c.orbits]
        return pd.DataFrame(rows)

    def special_points_dataframe(self) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame([{"label": sp.label, "kind": sp.kind, "u": sp.value,
                              "omega_l": sp.omega_l, "stability_change": sp.stability_change}
                             for sp in self.special_points])

    def plot(self, path: str | Path | None = None) -> Any:
        """The paper's Figure 7: (a) the full range, (b) a zoom on small u."""
        from ..plots.bifurcation import plot_diagram

        return plot_diagram(self, path)

    def summary(self) -> str:
        path = ParameterPath(self.parameter)
        name = parameter_name(self.rig, path)
        unit = path.unit(self.rig)
        at = "" if self.u is None else f" at input {self.u:g}"
        lines = [f"bifurcation diagram for {name} in [{self.u_min:g}, {self.u_max:g}] {unit}"
                 f"{at}, {len(self.cycles)} cycle branch(es), computed in {self.elapsed:.2f} s"]
        for i, c in enumerate(self.cycles, start=1):
            lines.append(f"  cycle branch {i}: {len(c.orbits)} orbits, from {c.start}; "
                         f"ended: {c.end}")
        for failure in self.failures:
            lines.append(f"  not computed: {failure}")
        for end in self.ends:
            if end["stick_slip_beyond"]:
                lines.append(f"  stick-slip goes on beyond {name} = {end['value']:.6g} {unit}: "
                             f"cycle branch {end['branch']} left the range while sticking, "
                             "so the end of stick-slip is not in this diagram (widen the "
                             "range)")
        head = f"{name} [{unit}]"
        lines.append(f"  {'label':<6}{'kind':<20}{head:>14}{'omega_l [rad/s]':>17}  "
                     "stability change")
        for sp in self.special_points:
            lines.append(f"  {sp.label:<6}{sp.kind:<20}{sp.value:>14.8g}{sp.omega:>17.8g}  "
                         f"{sp.stability_change}")
        return "\n".join(lines)


def bifurcation_diagram(params: SystemLike, u_min: float = 0.0, u_max: float = 5.0, *,
                        options: DiagramOptions = DiagramOptions(), quiet: bool = False,
                        parameter: str = "u", u: float | None = None) -> BifurcationDiagram:
    """Equilibria and limit cycles of a system for the input u in [u_min, u_max] (voltage [V]
    on the reference set-up), or for the path ``parameter`` in [u_min, u_max] at the fixed
    input ``u``.

    Raises
    ------
    InputError
        For an invalid range or path, or a diagram in a parameter without the input u.
    """
    started = time.perf_counter()
    rig = as_rig(params)
    options = of_type("options", options, DiagramOptions)
    if u is not None:
        u = finite_number("u", u)
    path = ParameterPath.on(rig, parameter)
    cycle_options = options.continuation
    if not (path.is_input and rig.drive.kind == "voltage"):
        # continuation steps are in the units of the parameter, tuned for volts: scale the
        # axis of any other parameter so that the range looks like the 5 V of the reference
        # diagram (newtons or newton metres would otherwise take steps of a fraction of a
        # unit across a range of thousands)
        scale = 5.0 / (float(u_max) - float(u_min)) if u_max > u_min else 1.0
        size = CompiledModel.of(rig).n_x + 2
        cycle_options = dataclasses.replace(cycle_options,
                                            weights=(1.0,) * (size - 1) + (scale,))
        eq_options = dataclasses.replace(options.continuation, weights=(1.0, scale))
    if path.is_input:
        eq = equilibrium_branch(rig, u_min, u_max, n_points=options.equilibrium_points)
    else:
        if u is None:
            raise InputError(f"a diagram in {parameter} needs the fixed input u")
        u = finite_number("u", u)
        eq = equilibria_along(rig, parameter, (u_min, u_max), u=u,
                              n_grid=max(40, options.equilibrium_points // 4),
                              options=eq_options)
    hopf_points = _hopf_points(rig, eq, path, u)
    branches: list[CycleBranch] = []
    visited: set[int] = set()
    failures: list[str] = []
    unit = path.unit(rig)
    name = parameter_name(rig, path)
    with Progress("bifurcation diagram", quiet=quiet, unit="orbits") as progress:
        def on_orbit(orbit: PeriodicOrbit) -> None:
            progress.update(1, f"{name} = {orbit.value:.4f} {unit}, max omega = "
                            f"{orbit.omega_l_max:.3f}{' stick-slip' if orbit.sticks else ''}")

        for index, (value, hopf, label) in enumerate(hopf_points):
            if index in visited:
                continue
            visited.add(index)
            try:
                orbit, direction = hopf_cycle(rig, hopf, amplitude=options.hopf_amplitude,
                                              options=options.shooting, parameter=parameter,
                                              u=u, value=value)
                branch = continue_cycles(rig, orbit, direction, parameter=parameter, u=u,
                                         p_range=(u_min, u_max),
                                         start=f"Hopf point {label} ({name} = {value:.6g} "
                                               f"{unit})",
                                         continuation=cycle_options,
                                         shooting=options.shooting, on_orbit=on_orbit)
            except (ConvergenceError, IntegrationError) as exc:
                failures.append(f"cycle branch from Hopf point {label} ({name} = {value:.6g} "
                                f"{unit}): {exc}")
                progress.write(f"cycle branch from Hopf point {label} failed: {exc}")
                continue
            branches.append(branch)
            if branch.end_reason.at_equilibrium:
                end = branch.orbits[-1].value
                nearest = int(np.argmin([abs(v - end) for v, _, _ in hopf_points]))
                visited.add(nearest)
        for seed in options.seeds:
            try:
                system, at_u = path.set(rig, u, seed)
                orbit = periodic_orbit_from_simulation(system, at_u, options=options.shooting)
            except (ConvergenceError, IntegrationError, InputError) as exc:
                failures.append(f"no cycle seeded at {name} = {seed:g} {unit}: {exc}")
                continue
            if not path.is_input:
                orbit = dataclasses.replace(orbit, value=float(seed), parameter=parameter)
            if any(_on_branch(orbit, b) for b in branches):
                continue
            for sign in (1.0, -1.0):
                try:
                    branches.append(continue_cycles(
                        system, orbit, sign * np.eye(orbit.x0.size + 2)[-1],
                        parameter=parameter, u=None if path.is_input else at_u,
                        p_range=(u_min, u_max),
                        start=f"simulated steady state at {name} = {seed:g} {unit}",
                        continuation=cycle_options, shooting=options.shooting,
                        on_orbit=on_orbit))
                except (ConvergenceError, IntegrationError) as exc:
                    failures.append(f"cycle branch seeded at {name} = {seed:g} {unit}: {exc}")
        level = list(branches)
        for _ in range(options.period_doubling_depth):
            level = _switch_at_period_doublings(
                rig, level, parameter=parameter, u=u, p_range=(u_min, u_max),
                cycle_options=cycle_options, options=options, on_orbit=on_orbit,
                failures=failures, name=name, unit=unit)
            branches += level
    diagram = BifurcationDiagram(rig, float(u_min), float(u_max), eq, tuple(branches),
                                 (), elapsed=time.perf_counter() - started,
                                 failures=tuple(failures), parameter=parameter,
                                 u=None if u is None else float(u))
    return _with_points(diagram, label_special_points(
        list(eq.special_points) + _distinct([sp for b in branches for sp in b.special_points],
                                            1e-7 * (float(u_max) - float(u_min)))))


def _distinct(points: list[SpecialPoint], tol: float) -> list[SpecialPoint]:
    """The points without repeats: two branches that run along the same cycles (the branch
    from a Hopf point and one from a seed, met at a discontinuous fold) find the same points;
    the first of each kind within ``tol`` of another is kept."""
    out: list[SpecialPoint] = []
    for sp in points:
        if not any(sp.kind == q.kind and abs(sp.value - q.value) <= tol for q in out):
            out.append(sp)
    return out


def _switch_at_period_doublings(rig: Rig, parents: list[CycleBranch], *, parameter: str,
                                u: float | None, p_range: tuple[float, float],
                                cycle_options: ContinuationOptions, options: DiagramOptions,
                                on_orbit: Callable[[PeriodicOrbit], None], failures: list[str],
                                name: str, unit: str) -> list[CycleBranch]:
    """The branches of twice the period born at the smooth period doublings of ``parents``
    (each flip once, though two parents may pass through it), followed away from the flip
    to their ends; a flip that gives no period-2 orbit is a failure of the diagram."""
    out: list[CycleBranch] = []
    seen: list[float] = []
    width = max(p_range[1] - p_range[0], 1e-300)
    for parent in parents:
        for sp in parent.special_points:
            if sp.kind != PointKind.PERIOD_DOUBLING or not sp.info.get("smooth"):
                continue
            if any(abs(sp.value - v) < 1e-6 * width for v in seen):
                continue
            seen.append(sp.value)
            where = f"the period doubling at {name} = {sp.value:.10g} {unit}"
            try:
                start = period_two_start(rig, sp, parameter=parameter, u=u,
                                         shooting=options.shooting,
                                         continuation=cycle_options)
                branch = continue_cycles(rig, start.orbit, start.direction,
                                         parameter=parameter, u=u, p_range=p_range,
                                         start=f"period-{2 * parent.period_multiple} "
                                               f"branch switched onto at {where}",
                                         continuation=cycle_options,
                                         shooting=options.shooting, on_orbit=on_orbit,
                                         period_multiple=2 * parent.period_multiple)
            except (ConvergenceError, IntegrationError) as exc:
                failures.append(f"period-{2 * parent.period_multiple} branch at {where}: "
                                f"{exc}")
                continue
            out.append(dataclasses.replace(branch,
                                           period_multiple=2 * parent.period_multiple))
            if branch.end_reason is EndReason.PERIOD_DOUBLING:
                # it ended at another flip of the parents (the one nearest its end):
                # switching there would follow the same branch back
                end = branch.orbits[-1].value
                flips = [q.value for b in parents for q in b.special_points
                         if q.kind == PointKind.PERIOD_DOUBLING and q.info.get("smooth")
                         and abs(q.value - sp.value) > 1e-6 * width]
                if flips:
                    nearest = min(flips, key=lambda v: abs(v - end))
                    if abs(nearest - end) < 1e-2 * width:
                        seen.append(nearest)
    return out


def _with_points(diagram: BifurcationDiagram, special: list[SpecialPoint]
                 ) -> BifurcationDiagram:
    """The diagram with these (labelled) special points, also on its cycle branches."""
    special = sorted(special, key=lambda sp: sp.value)
    labelled = {(sp.kind, sp.value): sp for sp in special}
    branches = [dataclasses.replace(b, special_points=tuple(
        labelled.get((sp.kind, sp.value), sp) for sp in b.special_points))
        for b in diagram.cycles]
    return dataclasses.replace(diagram, cycles=tuple(branches), special_points=tuple(special))


def _role(sp: SpecialPoint) -> tuple[str, str]:
    """What a point is, whatever its value: its kind and, for grazings and discontinuous
    folds, whether stick-slip begins or ends there (in increasing value)."""
    return sp.kind, str(sp.info.get("stick_slip", ""))


def match_labels(points: list[SpecialPoint], reference: list[SpecialPoint], width: float
                 ) -> list[SpecialPoint]:
    """``points`` labelled after ``reference``: each takes the label of the nearest
    reference point of the same role (kind, and onset or end of stick-slip), one to one,
    nearest pairs first (then the same kind when no role matches); the rest get fresh labels
    that no reference point uses. So the end of stick-slip is E in every member of a study
    even where the member has no D, and a study member's only Hopf point near the nominal C
    is C, not B. ``width`` scales the distances (the parameter range)."""
    assigned: dict[int, str] = {}
    used: set[int] = set()
    for key in (_role, lambda sp: sp.kind):
        pairs = sorted((abs(p.value - r.value) / width, i, j)
                       for i, p in enumerate(points) for j, r in enumerate(reference)
                       if r.label and key(p) == key(r))
        for _, i, j in pairs:
            if i not in assigned and j not in used:
                assigned[i] = reference[j].label
                used.add(j)
    cleared = [dataclasses.replace(p, label=assigned.get(i, "")) for i, p in enumerate(points)]
    return label_special_points(cleared, reserved={r.label for r in reference if r.label})


def _hopf_points(rig: Rig, eq: EquilibriumBranch, path: ParameterPath,
                 u: float | None) -> list[tuple[float, HopfPoint, str]]:
    """(parameter value, Hopf point record, label) of every Hopf point of the equilibria."""
    if path.is_input:
        labels = {round(sp.value, 12): sp.label for sp in eq.special_points
                  if sp.kind == PointKind.HOPF}
        return [(h.u, h, labels.get(round(h.u, 12), "")) for h in eq.hopf]
    out = []
    for sp in eq.special_points:
        if sp.kind == PointKind.HOPF:
            system = path.set(rig, u, sp.value)[0]
            out.append((sp.value, hopf_point(system, sp.omega), sp.label))
    return out


def label_special_points(points: list[SpecialPoint], reserved: set[str] | frozenset[str] = (
        frozenset())) -> list[SpecialPoint]:
    """Labels in the paper's style (see the module docstring), sorted by u; points that have
    a label keep it, and no new label is one of ``reserved``."""
    points = sorted(points, key=lambda sp: sp.value)
    used = {sp.label for sp in points if sp.label} | set(reserved)
    taken = set(used)
    letters = [c for c in "DEFGHIJKLMNOPQRSTUVWXYZ" if c not in used]
    counters: dict[str, int] = {}
    prefixes: dict[str, str] = {PointKind.FOLD: "F", PointKind.FOLD_CYCLE: "F",
                                PointKind.GRAZING: "G", PointKind.PERIOD_DOUBLING: "PD",
                                PointKind.TORUS: "NS", PointKind.NEIMARK_SACKER: "NS"}
    out = []
    for sp in points:
        if sp.label:
            out.append(sp)
            continue
        if sp.kind == PointKind.DISCONTINUOUS_FOLD and letters:
            label = letters.pop(0)
        elif sp.kind in (PointKind.HOPF, PointKind.STICKING_THRESHOLD):
            label = _next_label("H" if sp.kind == PointKind.HOPF else "A", counters, taken)
        else:
            prefix = prefixes.get(sp.kind, "X")
            label = _next_label(prefix, counters, taken)
        out.append(dataclasses.replace(sp, label=label))
    return out


def _next_label(prefix: str, counters: dict[str, int], taken: set[str]) -> str:
    """The next free label ``<prefix><k>`` (labels given before are skipped)."""
    while True:
        counters[prefix] = counters.get(prefix, 0) + 1
        label = f"{prefix}{counters[prefix]}"
        if label not in taken:
            taken.add(label)
            return label


def _on_branch(orbit: PeriodicOrbit, branch: CycleBranch, tol: float = 1e-3) -> bool:
    """The orbit lies on the branch: between two consecutive branch orbits of the same kind
    (stick-slip or not) that bracket its u, the interpolated maximum of omega_l matches."""
    orbits = branch.orbits
    for a, b in zip(orbits[:-1], orbits[1:], strict=True):
        if a.sticks != orbit.sticks or b.sticks != orbit.sticks:
            continue
        lo, hi = sorted((a.value, b.value))
        if not lo <= orbit.value <= hi:
            continue
        frac = 0.0 if hi == lo else (orbit.value - a.value) / (b.value - a.value)
        peak = a.omega_l_max + frac * (b.omega_l_max - a.omega_l_max)
        if abs(peak - orbit.omega_l_max) < tol * max(1.0, abs(orbit.omega_l_max)):
            return True
    return False


#: deprecated name of :class:`BifurcationDiagram` (kept for one release)
Diagram = BifurcationDiagram
