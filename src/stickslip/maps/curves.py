"""Two-parameter curves of codimension-one points: seeds, continuation, ends.

A curve starts at a special point of a one-parameter diagram (the seed, at a fixed y), is
corrected onto its extended system (:mod:`stickslip.maps.defining`) and followed by
pseudo-arclength continuation in both directions until it leaves the map's rectangle,
closes on itself, loses the point (its defining system has no solution any more: e.g. the
Hopf pair turns real, or the orbit leaves the section's domain), or uses up its points.
Points of codimension two found on the way are located by bisection on the arclength:

``generalised_hopf``
    the first Lyapunov coefficient changes sign on a Hopf curve (sub- to supercritical);
``grazing_fold``
    a discontinuous fold turns into a plain grazing (a smooth fold of cycles meets the
    grazing); the curve of grazing orbits is split there into runs of one kind each.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..analysis.continuation import (
    BranchPoint,
    ContinuationOptions,
    continue_branch,
    correct,
    locate_on_step,
    tangent_of,
)
from ..analysis.diagram import BifurcationDiagram
from ..analysis.periodic import PeriodicOrbit, ShootingOptions, state_at_section
from ..analysis.special_points import SpecialPoint
from ..errors import ConvergenceError, InputError, IntegrationError
from ..simulation.flow import Flow
from ..vocabulary import Ending, EndReason, PointKind
from .defining import (
    CycleCurveProblem,
    FoldProblem,
    HopfProblem,
    PlaneProblem,
    ThresholdProblem,
    grazing_turns,
)
from .plane import ParameterPlane


class CurveEndReason(StrEnum):
    """Why a curve of a map ends."""

    LEFT_RANGE = "left_range"  # it leaves the map's rectangle
    CLOSED = "closed"  # it returns to where it started
    LOST = "lost_point"  # its defining system has no solution beyond (reason in the message)
    CHANGES_KIND = "changes_kind"  # a point of codimension two: the next run is another kind
    MAX_POINTS = "max_points"  # the point budget of the curve was used up


@dataclass(frozen=True)
class CurveEnd:
    """One end of a curve at (x, y); ``meets`` names the curve it ends on, if any."""

    reason: CurveEndReason
    x: float
    y: float
    message: str
    meets: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"reason": self.reason.value, "x": self.x, "y": self.y,
                "message": self.message, "meets": self.meets}


@dataclass(frozen=True)
class CodimensionTwoPoint:
    """A point of codimension two on a curve (see the module docstring)."""

    kind: str
    x: float
    y: float
    info: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "x": self.x, "y": self.y, **self.info}


@dataclass(frozen=True, eq=False)
class BoundaryCurve:
    """A curve of one kind of special point in the plane of a map.

    Attributes
    ----------
    kind : str
        A :class:`~stickslip.vocabulary.PointKind` value.
    label : str
        The seed's label in its diagram (the paper's letters on the reference set-up).
    points : tuple of dict
        In the order of the curve: ``x``, ``y`` and kind-specific data (``omega`` [rad/s];
        Hopf: ``frequency`` [Hz], ``lyapunov_coefficient``, ``criticality``; cycles:
        ``omega_l_min`` [rad/s], ``period`` [s], ``stable``).
    ends : tuple of CurveEnd
        The first point's end, then the last point's.
    special_points : tuple of CodimensionTwoPoint
    seed : dict
        ``x``, ``y`` of the diagram's point the curve started from.
    """

    kind: str
    label: str
    points: tuple[dict[str, Any], ...]
    ends: tuple[CurveEnd, ...]
    special_points: tuple[CodimensionTwoPoint, ...] = ()
    seed: dict[str, float] = field(default_factory=dict)

    @property
    def x(self) -> NDArray[np.float64]:
        return np.array([p["x"] for p in self.points])

    @property
    def y(self) -> NDArray[np.float64]:
        return np.array([p["y"] for p in self.points])

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "label": self.label, "points": list(self.points),
                "ends": [e.to_dict() for e in self.ends],
                "special_points": [p.to_dict() for p in self.special_points],
                "seed": self.seed}


@dataclass(frozen=True)
class CurveOptions:
    """Settings of curve continuation (steps in scaled plane units: the map is the unit
    square).

    Attributes
    ----------
    ds, ds_min, ds_max : float
        Initial, smallest and largest step.
    max_points : int
        Points per direction at most.
    tol : float
        Newton tolerance on the extended system's scaled residual.
    shooting : ShootingOptions
        Integrator tolerances of the cycles' flows.
    """

    ds: float = 0.005
    ds_min: float = 1e-6
    ds_max: float = 0.05
    max_points: int = 400
    tol: float = 1e-9
    shooting: ShootingOptions = field(default_factory=ShootingOptions)

    def __post_init__(self) -> None:
        if not (0 < self.ds_min <= self.ds <= self.ds_max) or self.max_points < 2:
            raise InputError("curve steps must satisfy 0 < ds_min <= ds <= ds_max and "
                             "max_points >= 2")


# -- seeds ------------------------------------------------------------------------------
#: kinds whose curves are followed, and the family of each (points of one family lie on
#: the same kind of extended system)
FAMILIES: dict[str, str] = {
    PointKind.STICKING_THRESHOLD.value: "threshold", PointKind.HOPF.value: "hopf",
    PointKind.FOLD.value: "fold", PointKind.DISCONTINUOUS_FOLD.value: "grazing",
    PointKind.GRAZING.value: "grazing", PointKind.FOLD_CYCLE.value: "fold_cycle",
    PointKind.PERIOD_DOUBLING.value: "period_doubling"}


def seed_orbit(diagram: BifurcationDiagram, sp: SpecialPoint) -> PeriodicOrbit:
    """The diagram's orbit at a special point of a cycle branch."""
    orbits = [o for b in diagram.cycles for o in b.orbits]
    if not orbits:
        raise InputError(f"no cycle at the {sp.kind} {sp.label}")
    return min(orbits, key=lambda o: abs(o.value - sp.value) / max(1.0, abs(sp.value))
               + abs(o.omega_l_max - sp.omega) / max(1.0, abs(sp.omega)))


def seed_problem(plane: ParameterPlane, diagram: BifurcationDiagram, sp: SpecialPoint,
                 y0: float, shooting: ShootingOptions
                 ) -> tuple[PlaneProblem, NDArray[np.float64]]:
    """The extended system of a diagram's special point and its unknowns at the point."""
    family = FAMILIES.get(sp.kind)
    x0 = float(sp.value)
    if family == "threshold":
        z = np.array([x0, y0])
    elif family in ("hopf", "fold"):
        z = np.array([sp.omega, x0, y0])
    elif family is None:
        raise InputError(f"curves of {sp.kind} points are not followed")
    else:
        orbit = seed_orbit(diagram, sp)
        start = orbit.x0
        if orbit.shooting == "multiple":
            # the extended systems shoot singly, from the maximum of the monitored speed; a
            # multiple-shooting orbit starts on its phase plane, so carry it there
            system, u = plane.at(orbit.value, y0)
            start = state_at_section(Flow(system, u, shooting.solver), orbit.x0, orbit.period)
        z = np.concatenate([start, [orbit.period, x0, y0]])
    return problem_for(plane, sp.kind, z, shooting), z


def problem_for(plane: ParameterPlane, kind: str, z: NDArray[np.float64],
                shooting: ShootingOptions) -> PlaneProblem:
    """The extended system of a special point of ``kind`` in ``plane``, seeded at its
    unknowns ``z`` (``(x, y)`` for a sticking threshold, ``(omega, x, y)`` for a Hopf point
    or fold of equilibria, ``(x0, T, x, y)`` for a cycle point)."""
    family = FAMILIES.get(kind)
    z = np.asarray(z, dtype=float)
    if family == "threshold":
        return ThresholdProblem(plane, (float(z[0]), float(z[1])))
    if family in ("hopf", "fold"):
        return (HopfProblem if family == "hopf" else FoldProblem)(plane, z)
    if family is None:
        raise InputError(f"curves of {kind} points are not followed")
    cycle_kind = PointKind.GRAZING if family == "grazing" else PointKind(family)
    return CycleCurveProblem(plane, cycle_kind, z, shooting)


# -- continuation ---------------------------------------------------------------------------
def _continuation_options(problem: PlaneProblem, z: NDArray[np.float64],
                          options: CurveOptions) -> ContinuationOptions:
    return ContinuationOptions(ds=options.ds, ds_min=options.ds_min, ds_max=options.ds_max,
                               max_points=options.max_points, tol=options.tol,
                               weights=problem.weights(z))


def _scaled_distance(plane: ParameterPlane, a: tuple[float, float],
                     b: tuple[float, float]) -> float:
    sa, sb = plane.scaled(*a), plane.scaled(*b)
    return math.hypot(sa[0] - sb[0], sa[1] - sb[1])


def _half(problem: PlaneProblem, start: BranchPoint, opts: ContinuationOptions,
          plane: ParameterPlane, on_point: Callable[[], None]
          ) -> tuple[list[BranchPoint], CurveEndReason, str]:
    """One direction of a curve: its points (the start first) and how it ended."""
    origin = problem.plane_point(start.y)

    def stop(points: list[BranchPoint]) -> Ending | None:
        b = points[-1]
        x, y = problem.plane_point(b.y)
        if not plane.inside(x, y):
            return Ending(EndReason.LEFT_RANGE, f"left the map at ({x:.6g}, {y:.6g})")
        gone = problem.vanishes(b.data, start.data)
        if gone:
            return Ending(EndReason.AMPLITUDE, gone)
        if len(points) > 8 and _scaled_distance(plane, (x, y), origin) < 0.6 * opts.ds_max \
                and b.s > 10 * opts.ds_max:
            return Ending(EndReason.MAX_POINTS, "closed")
        return None

    w = np.asarray(opts.weights)

    def near(last: BranchPoint, new: BranchPoint) -> bool:
        """The corrector lands near its predictor: the arclength condition is a hyperplane, on
        which Newton can also converge to a far-away solution of the extended system."""
        return float(np.linalg.norm(w * (new.y - last.y))) <= 2.0 * (new.s - last.s)

    try:
        points, ending = continue_branch(problem, start, options=opts, stop=stop,
                                         on_point=lambda point: on_point(), accept=near)
    except (ConvergenceError, IntegrationError, InputError) as exc:
        return [start], CurveEndReason.LOST, str(exc)
    if ending.reason is EndReason.LEFT_RANGE:
        edge = _at_boundary(problem, points[-2], points[-1], plane, opts)
        if edge is None:  # the step started on the edge (a seed on it): it ends there
            points.pop()
        else:
            points[-1] = edge
        x, y = problem.plane_point(points[-1].y)
        return points, CurveEndReason.LEFT_RANGE, f"left the map at ({x:.6g}, {y:.6g})"
    if ending.message == "closed":
        return points, CurveEndReason.CLOSED, "returned to its start (a closed curve)"
    if ending.reason is EndReason.STEP_TOO_SMALL:
        return points, CurveEndReason.LOST, f"the point is lost: {ending.message}"
    if ending.reason is EndReason.AMPLITUDE:
        return points, CurveEndReason.LOST, ending.message
    return points, CurveEndReason.MAX_POINTS, ending.message


def _at_boundary(problem: PlaneProblem, a: BranchPoint, b: BranchPoint,
                 plane: ParameterPlane, opts: ContinuationOptions) -> BranchPoint | None:
    """The curve point on the map's edge that the step a -> b crosses: a corrector holding
    the crossing coordinate at the edge's value, from the chord's crossing (else bisection on
    the step); None when a itself lies on the edge."""
    sa, sb = plane.scaled(*problem.plane_point(a.y)), plane.scaled(*problem.plane_point(b.y))
    fraction, axis, edge_value = 1.0, -1, 0.0
    for i, bounds in enumerate((plane.x_range, plane.y_range)):
        for edge, value in ((0.0, bounds[0]), (1.0, bounds[1])):
            if (sa[i] - edge) * (sb[i] - edge) < 0:
                f = (edge - sa[i]) / (sb[i] - sa[i])
                if f < fraction:
                    fraction, axis, edge_value = f, i, value
    if axis < 0:
        return None
    index = problem.size - 2 + axis
    guess = a.y + fraction * (b.y - a.y)
    anchor = guess.copy()
    anchor[index] = edge_value
    hold = np.zeros(guess.size)
    hold[index] = 1.0 / np.asarray(opts.weights)[index] ** 2
    w = np.asarray(opts.weights)
    try:
        y, ev, iterations = correct(problem, guess, anchor, hold, 0.0, opts)
        moved = float(np.linalg.norm(w * (y - guess)))
        if plane.inside(*problem.plane_point(y), margin=1e-9) and moved <= b.s - a.s:
            return BranchPoint(y, tangent_of(ev.jacobian, a.tangent, w), ev.data,
                               a.s + float(np.linalg.norm(w * (y - a.y))), iterations)
    except ConvergenceError:
        pass
    # the held corrector went elsewhere (another sheet of the solutions): bisect on the step's
    # own arclength instead, to the edge within 1e-10 of the step

    def beyond(point: BranchPoint) -> float:
        sx, sy = plane.scaled(*problem.plane_point(point.y))
        return max(-sx, sx - 1.0, -sy, sy - 1.0)

    return locate_on_step(problem, a, b, beyond, options=opts, xtol=1e-10)


def follow_curve(plane: ParameterPlane, problem: PlaneProblem, z0: NDArray[np.float64],
                 label: str, *, options: CurveOptions = CurveOptions(),
                 on_point: Callable[[], None] = lambda: None) -> list[BoundaryCurve]:
    """The curve of ``problem`` through z0 (a seed at fixed y), in both directions; a curve
    of grazing orbits comes back as one curve per run of one kind (discontinuous folds,
    plain grazings).

    Raises
    ------
    ConvergenceError
        If the seed cannot be corrected onto the extended system.
    """
    opts = _continuation_options(problem, z0, options)
    w = np.asarray(opts.weights)
    hold_y = np.zeros(z0.size)
    hold_y[-1] = 1.0 / w[-1] ** 2
    try:
        z, ev, _ = correct(problem, z0, z0, hold_y, 0.0, opts)
    except ConvergenceError as exc:
        raise ConvergenceError(f"the {problem.kind} point {label} at ({z0[-2]:.6g}, "
                               f"{z0[-1]:.6g}) does not solve its extended system: {exc}"
                               ) from None
    t = tangent_of(ev.jacobian, None, w)
    halves = []
    for sign in (-1.0, 1.0):
        start = BranchPoint(z, sign * t, ev.data, 0.0, 0)
        halves.append(_half(problem, start, opts, plane, on_point))
    (back, why_back, msg_back), (ahead, why_ahead, msg_ahead) = halves
    if why_back is CurveEndReason.CLOSED or why_ahead is CurveEndReason.CLOSED:
        points = ahead if why_ahead is CurveEndReason.CLOSED else back[::-1]
        first = last = (CurveEndReason.CLOSED, "returned to its start (a closed curve)")
    else:
        # one list in the direction of +t: the backward half reversed, then the forward one
        back = [BranchPoint(p.y, -p.tangent, p.data, -p.s, p.newton_iterations)
                for p in back[::-1]]
        points = back + ahead[1:]
        first, last = (why_back, msg_back), (why_ahead, msg_ahead)
    return _curves(plane, problem, points, label, first, last, opts,
                   seed={"x": float(z[-2]), "y": float(z[-1])})


def _curves(plane: ParameterPlane, problem: PlaneProblem, points: list[BranchPoint],
            label: str, first: tuple[CurveEndReason, str], last: tuple[CurveEndReason, str],
            opts: ContinuationOptions, seed: dict[str, float]) -> list[BoundaryCurve]:
    """Records, codimension-two points and (for grazing orbits) the split into runs."""
    records = [problem.record(p.y, p.data) for p in points]
    special: list[CodimensionTwoPoint] = []
    if isinstance(problem, HopfProblem):
        for a, b, ra, rb in zip(points[:-1], points[1:], records[:-1], records[1:],
                                strict=True):
            if ra["lyapunov_coefficient"] * rb["lyapunov_coefficient"] < 0:
                def l1(point: BranchPoint) -> float:
                    return float(problem.record(point.y, point.data)["lyapunov_coefficient"])

                at = locate_on_step(problem, a, b, l1, options=opts, xtol=1e-8)
                rec = problem.record(at.y, at.data)
                special.append(CodimensionTwoPoint("generalised_hopf", rec["x"], rec["y"],
                                                   {"omega": rec["omega"]}))
    if not isinstance(problem, CycleCurveProblem) or problem.kind != PointKind.GRAZING:
        ends = (_end(first, records[0]), _end(last, records[-1]))
        return [BoundaryCurve(problem.kind, label, tuple(records), ends, tuple(special),
                              seed)]
    return _grazing_runs(problem, points, records, label, first, last, opts, seed)


def _end(why: tuple[CurveEndReason, str], record: dict[str, Any]) -> CurveEnd:
    return CurveEnd(why[0], float(record["x"]), float(record["y"]), why[1])


def _grazing_runs(problem: CycleCurveProblem, points: list[BranchPoint],
                  records: list[dict[str, Any]], label: str,
                  first: tuple[CurveEndReason, str], last: tuple[CurveEndReason, str],
                  opts: ContinuationOptions, seed: dict[str, float]) -> list[BoundaryCurve]:
    """Split a curve of grazing orbits where the discontinuous fold turns into a plain
    grazing (see :func:`~stickslip.maps.defining.grazing_turns`)."""
    turns = _turns_along(problem, points, opts)
    for r, m in zip(records, turns, strict=True):
        r["turns"] = bool(m > 0) if math.isfinite(m) else None
    kinds = [PointKind.DISCONTINUOUS_FOLD.value if m > 0 else PointKind.GRAZING.value
             for m in _fill_nearest(turns)]
    curves: list[BoundaryCurve] = []
    start_index = 0
    carry: list[dict[str, Any]] = []
    begin = _end(first, records[0])
    run = 0
    seed_x = seed["x"]
    for i in range(1, len(points) + 1):
        if i < len(points) and kinds[i] == kinds[start_index]:
            continue
        run_records = [*carry, *records[start_index:i]]
        carry = []
        special: list[CodimensionTwoPoint] = []
        if i < len(points):
            a, b = points[i - 1], points[i]
            # the corner's record: its plane point x, y and omega are always numbers; only
            # "turns" is None there (the sign of the turn changes at the corner itself)
            rec: dict[str, Any]
            try:
                at = locate_on_step(problem, a, b, lambda p: grazing_turns(problem, p.y, opts),
                                    options=opts, xtol=1e-6)
                rec = {**problem.record(at.y, at.data), "turns": None}
            except (ConvergenceError, IntegrationError, InputError):
                rec = records[i]  # not located: the first point past the corner stands in
            run_records = [*run_records, rec]
            carry = [rec]  # the next run starts at the same point
            corner = CodimensionTwoPoint("grazing_fold", float(rec["x"]), float(rec["y"]),
                                         {"omega": rec["omega"]})
            special.append(corner)
            end = CurveEnd(CurveEndReason.CHANGES_KIND, corner.x, corner.y,
                           "a smooth fold of cycles meets the grazing here (a grazing fold): "
                           "on one side the grazing is a discontinuous fold, on the other a "
                           "plain grazing")
        else:
            end = _end(last, records[-1])
        has_seed = any(abs(r["x"] - seed_x) <= 1e-12 * max(1.0, abs(seed_x))
                       and r["y"] == seed["y"] for r in run_records)
        name = label if has_seed else f"{label}'" + "'" * run
        run += 0 if has_seed else 1
        curves.append(BoundaryCurve(kinds[start_index], name, tuple(run_records),
                                    (begin, end), tuple(special), seed))
        begin = end
        start_index = i
    return curves


def _turns_along(problem: CycleCurveProblem, points: list[BranchPoint],
                 opts: ContinuationOptions, stride: int = 8) -> list[float]:
    """The fold test of :func:`~stickslip.maps.defining.grazing_turns` along a curve: at
    every ``stride``-th point and the last, and at every point between two samples whose
    signs differ (the test is costly and changes sign rarely); NaN where not evaluated or
    undecided."""
    def test(i: int) -> float:
        try:
            return grazing_turns(problem, points[i].y, opts)
        except (ConvergenceError, IntegrationError, InputError):
            return math.nan

    values = [math.nan] * len(points)
    samples = sorted({*range(0, len(points), stride), len(points) - 1})
    for i in samples:
        values[i] = test(i)
    for a, b in zip(samples[:-1], samples[1:], strict=True):
        if not (values[a] > 0) == (values[b] > 0) or math.isnan(values[a] * values[b]):
            for i in range(a + 1, b):
                values[i] = test(i)
    return values


def _fill_nearest(values: list[float]) -> list[float]:
    """NaN entries replaced by the nearest finite one (all -1 if none is finite)."""
    known = [i for i, v in enumerate(values) if math.isfinite(v)]
    if not known:
        return [-1.0] * len(values)
    return [values[min(known, key=lambda k, i=i: abs(k - i))] for i in range(len(values))]  # type: ignore[misc]
