"""A stability map assembled: the curves where stick-slip begins and ends in two
parameters, and the regions between them.

:func:`stability_map` computes one-parameter diagrams in x at a few values of y (the
system's own value of y, or the middle of the range, and both ends of the y range), follows
every codimension-one point they find as a curve in the plane
(:mod:`stickslip.maps.curves`), and names the regions between the curves
(:mod:`stickslip.maps.regions`). Optionally a brute-force map of up/down sweeps on a coarse
grid (:func:`stickslip.sweep.grid.sweep_map`) is computed too, and the cells it classifies
differently from the curves' regions are counted (cells crossed by a curve excepted).

Units: those of the two paths (the input voltage in V on the reference set-up, friction
scales 1, normal forces N, ...); speeds rad/s, periods s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._io import to_jsonable
from .._progress import Progress
from .._result import ResultBase
from .._validate import check_fields
from ..analysis.continuation import ContinuationOptions
from ..analysis.diagram import BifurcationDiagram, DiagramOptions, bifurcation_diagram
from ..analysis.periodic import ShootingOptions
from ..errors import ConvergenceError, InputError, IntegrationError
from ..simulation.flow import SolverOptions
from ..sweep.chained import SweepOptions
from ..sweep.executors import Executor
from ..sweep.steady_state import SteadyStateOptions
from ..system import SystemLike
from .curves import (
    FAMILIES,
    BoundaryCurve,
    CurveEndReason,
    CurveOptions,
    follow_curve,
    seed_problem,
)
from .plane import ParameterPlane
from .regions import RegionRaster, attractors_from_regimes, boundary_mask, find_regions, region_name

if TYPE_CHECKING:
    import pandas as pd

    from ..sweep.grid import SweepMap


@dataclass(frozen=True)
class MapOptions:
    """Settings of :func:`stability_map`.

    Attributes
    ----------
    curves : CurveOptions
        Continuation of the curves.
    diagram : DiagramOptions
        The seed diagrams: coarser steps and tolerances (1e-7, integrator rtol 1e-8) than a
        diagram's defaults, since they only supply the seeds; every seed is corrected onto
        its extended system at the curves' own tolerances before it is followed.
    seed_rows : int
        Seed diagrams: 1 (at the start value of y only) or 3 (and at both ends of the y range,
        to catch curves that do not cross the start value).
    resolution : int
        Raster cells per axis of the regions.
    steady_state : SteadyStateOptions
        The simulations that name the regions (and those of the brute-force grid).
    meet_distance : float
        A curve's end within this scaled distance of another curve meets it.
    """

    curves: CurveOptions = field(default_factory=CurveOptions)
    diagram: DiagramOptions = field(default_factory=lambda: DiagramOptions(
        continuation=ContinuationOptions(ds=0.01, ds_max=1.0, max_points=3000, tol=1e-7),
        shooting=ShootingOptions(tol=1e-7, solver=SolverOptions(rtol=1e-8, atol=1e-10)),
        equilibrium_points=100))
    seed_rows: int = 3
    resolution: int = 240
    steady_state: SteadyStateOptions = field(
        default_factory=lambda: SteadyStateOptions(t_max=1500.0))
    meet_distance: float = 0.01

    def __post_init__(self) -> None:
        check_fields(self)
        if self.resolution < 2 or self.meet_distance <= 0:
            raise InputError(f"MapOptions: resolution = {self.resolution!r} must be >= 2 and "
                             f"meet_distance = {self.meet_distance!r} > 0")
        if self.seed_rows not in (1, 3):
            raise InputError(f"seed_rows must be 1 or 3, not {self.seed_rows}")


@dataclass(frozen=True, eq=False)
class GridComparison:
    """The brute-force map on a grid and how it compares with the curves' regions.

    Attributes
    ----------
    x, y : arrays
        Grid points (cell centres) [units of the paths].
    names : list of list of str
        ``names[j][i]``: the region name the sweeps (both directions) found at (x_i, y_j).
    compared, disagree, excluded : int
        Cells compared, of which classified differently; cells left out (a curve crosses
        them, or the region raster has no name there).
    disagreements : list of dict
        ``x``, ``y``, ``curves`` (the region's name) and ``brute_force``.
    sweep : SweepMap
        The sweeps themselves.
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    names: list[list[str]]
    compared: int
    disagree: int
    excluded: int
    disagreements: list[dict[str, Any]]
    sweep: SweepMap

    def to_dict(self) -> dict[str, Any]:
        return {"x": self.x.tolist(), "y": self.y.tolist(), "names": self.names,
                "compared": self.compared, "disagree": self.disagree,
                "excluded": self.excluded, "disagreements": self.disagreements,
                "elapsed_seconds": self.sweep.counters.get("elapsed"),
                "computed": self.sweep.counters.get("computed"),
                "reused": self.sweep.counters.get("reused")}


@dataclass(frozen=True, eq=False)
class StabilityMap(ResultBase):
    """A stability map (see the module docstring).

    Attributes
    ----------
    plane : ParameterPlane
    curves : tuple of BoundaryCurve
    regions : RegionRaster
    seeds : tuple of dict
        Every special point of the seed diagrams: ``label``, ``kind``, ``x``, ``y`` and
        ``curve`` (the label of the curve through it) or ``skipped`` (why not followed).
    diagrams : tuple of BifurcationDiagram
        The seed diagrams.
    failures : tuple of str
        Curves that could not be followed, with the reason.
    grid : GridComparison or None
    elapsed : float
        [s]
    """

    plane: ParameterPlane
    curves: tuple[BoundaryCurve, ...]
    regions: RegionRaster
    seeds: tuple[dict[str, Any], ...]
    diagrams: tuple[BifurcationDiagram, ...]
    failures: tuple[str, ...] = ()
    grid: GridComparison | None = None
    elapsed: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)

    def curve(self, label: str) -> BoundaryCurve:
        """The curve with this label (e.g. ``"E"``)."""
        for c in self.curves:
            if c.label == label:
                return c
        raise KeyError(f"no curve labelled {label!r}")

    def to_dict(self) -> dict[str, Any]:
        """JSON: ``curves`` as ``{kind, label, points: [{x, y, ...}], ends: [...],
        special_points, seed}``, ``regions`` (``name``, ``attractors``, representative ``x``,
        ``y``, ``area_fraction``), ``region_grid``, ``seeds``, ``failures``, ``grid`` (with
        --grid), the plane's paths and ranges."""
        return to_jsonable({
            **self.plane.to_dict(), "curves": [c.to_dict() for c in self.curves],
            "regions": list(self.regions.regions), "region_grid": self.regions.to_dict(),
            "region_notes": list(self.regions.notes), "seeds": list(self.seeds),
            "failures": list(self.failures),
            "grid": None if self.grid is None else self.grid.to_dict(),
            "elapsed_seconds": self.elapsed, "timings": self.timings})

    def to_dataframe(self) -> pd.DataFrame:
        """One row per curve point: ``curve`` (label), ``kind``, ``x``, ``y`` and the
        point's data."""
        import pandas as pd

        return pd.DataFrame([{"curve": c.label, "kind": c.kind, **p}
                             for c in self.curves for p in c.points])

    def plot(self, path: str | Path | None = None) -> Any:
        from ..plots.maps import plot_stability_map

        return plot_stability_map(self, path)

    def summary(self) -> str:
        p = self.plane
        lines = [f"stability map over {p.x.name} in [{p.x_range[0]:g}, {p.x_range[1]:g}] x "
                 f"{p.y.name} in [{p.y_range[0]:g}, {p.y_range[1]:g}]: {len(self.curves)} "
                 f"curve(s), {len(self.regions.regions)} region(s), {self.elapsed:.1f} s"]
        for c in self.curves:
            ends = "; ".join(f"{e.reason.value} at ({e.x:.5g}, {e.y:.5g})"
                             + (f" on {e.meets}" if e.meets else "") for e in c.ends)
            extra = "".join(f", {s.kind} at ({s.x:.5g}, {s.y:.5g})" for s in c.special_points)
            lines.append(f"  {c.label:<4}{c.kind:<20}{len(c.points):>4} points; ends: "
                         f"{ends}{extra}")
        for r in self.regions.regions:
            lines.append(f"  region {r['index']}: {r['name']} ({100 * r['area_fraction']:.1f} %"
                         f" of the map), e.g. at ({r['x']:.4g}, {r['y']:.4g})")
        for f in self.failures:
            lines.append(f"  not followed: {f}")
        if self.grid is not None:
            g = self.grid
            lines.append(f"  brute-force grid {g.x.size} x {g.y.size}: {g.disagree} of "
                         f"{g.compared} cells classified differently ({g.excluded} on curves "
                         "left out)")
        return "\n".join(lines)


def _seed_diagram(plane: ParameterPlane, y: float, options: DiagramOptions
                  ) -> BifurcationDiagram:
    system, parameter, u = plane.line(y)
    lo, hi = plane.x_range
    return bifurcation_diagram(system, lo, hi, options=options, quiet=True,
                               parameter=parameter, u=u)


def _on_curve(plane: ParameterPlane, curve: BoundaryCurve, x: float, y: float,
              omega: float | None, tol: float = 5e-3) -> bool:
    """(x, y) lies on the curve's polyline (scaled distance below ``tol``) where the curve's
    speed matches ``omega`` to 5 % (for curves that record one)."""
    if FAMILIES.get(curve.kind) is None:
        return False
    s = np.array([plane.scaled(px, py) for px, py in zip(curve.x, curve.y, strict=True)])
    q = np.array(plane.scaled(x, y))
    if len(s) == 1:
        d = np.hypot(*(s[0] - q))
        nearest = 0
    else:
        a, b = s[:-1], s[1:]
        ab = b - a
        t = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.maximum(
            np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
        dist = np.hypot(*(a + t[:, None] * ab - q).T)
        nearest = int(np.argmin(dist))
        d = float(dist[nearest])
    if d > tol:
        return False
    if omega is None or "omega" not in curve.points[nearest]:
        return True
    w = float(curve.points[nearest]["omega"])
    return abs(w - omega) <= 0.05 * max(abs(w), abs(omega), 1e-9)


def _meets(plane: ParameterPlane, curves: list[BoundaryCurve], tol: float
           ) -> list[BoundaryCurve]:
    """Curves with ``meets`` filled in at the ends that lie on another curve."""
    import dataclasses

    out = []
    for c in curves:
        ends = []
        for e in c.ends:
            if e.reason in (CurveEndReason.LOST, CurveEndReason.MAX_POINTS):
                others = [o.label for o in curves if o is not c
                          and _on_curve(plane, o, e.x, e.y, None, tol)]
                e = dataclasses.replace(e, meets=", ".join(others))
            ends.append(e)
        out.append(dataclasses.replace(c, ends=tuple(ends)))
    return out


def stability_map(system: SystemLike, x: str, x_range: Any, y: str, y_range: Any, *,
                  u: float | None = None, kinds: tuple[str, ...] | None = None,
                  grid: tuple[int, int] | None = None, executor: Executor | None = None,
                  grid_store: str | Path | None = None, resume: bool = False,
                  options: MapOptions = MapOptions(), quiet: bool = False) -> StabilityMap:
    """The stability map of ``system`` over x in ``x_range`` and y in ``y_range`` (paths and
    units as in :class:`~stickslip.maps.plane.ParameterPlane`; ``u`` the fixed input when
    neither is the input).

    ``kinds`` restricts the curves to these point kinds (default: every kind the seed
    diagrams find); ``grid = (nx, ny)`` adds the brute-force comparison, run on
    ``executor``, its steady states stored in ``grid_store`` (JSON lines) as they finish so
    that an interrupted grid continues with ``resume=True``.

    Raises
    ------
    InputError
        For an invalid plane, an unknown kind, a requested kind that no seed diagram has, or
        a grid that cannot be swept.
    """
    began = time.perf_counter()
    plane = ParameterPlane.of(system, x, x_range, y, y_range, u)
    if kinds is not None:
        unknown = [k for k in kinds if k not in FAMILIES]
        if unknown:
            raise InputError(f"unknown curve kind(s) {', '.join(unknown)}; choose from "
                             f"{', '.join(FAMILIES)}")
    if grid is not None:
        _check_grid(plane, grid)
    timings: dict[str, float] = {}
    y0 = plane.start_y()
    rows = [y0] if options.seed_rows == 1 else [y0, plane.y_range[0], plane.y_range[1]]
    rows = list(dict.fromkeys(rows))
    curves: list[BoundaryCurve] = []
    seeds: list[dict[str, Any]] = []
    failures: list[str] = []
    diagrams: list[BifurcationDiagram] = []
    with Progress("stability map", quiet=quiet, unit="steps") as progress:
        for row in rows:
            t0 = time.perf_counter()
            try:
                diagram = _seed_diagram(plane, row, options.diagram)
            except (ConvergenceError, IntegrationError) as exc:
                failures.append(f"the seed diagram at {plane.y.name} = {row:g} failed: {exc}")
                continue
            timings["diagrams"] = timings.get("diagrams", 0.0) + time.perf_counter() - t0
            diagrams.append(diagram)
            progress.write(f"seed diagram at {plane.y.name} = {row:g}: "
                           + ", ".join(f"{sp.label} {sp.kind}" for sp in
                                       diagram.special_points))
            failures += [f"seed diagram at {plane.y.name} = {row:g}: {f}"
                         for f in diagram.failures]
            for sp in diagram.special_points:
                record: dict[str, Any] = {"label": sp.label, "kind": sp.kind,
                                          "x": sp.value, "y": row}
                seeds.append(record)
                if kinds is not None and sp.kind not in kinds:
                    record["skipped"] = "kind not requested"
                    continue
                if FAMILIES.get(sp.kind) is None:
                    record["skipped"] = f"curves of {sp.kind} points are not followed"
                    continue
                omega = sp.omega if sp.kind != "sticking_threshold" else None
                owner = next((c for c in curves if FAMILIES[c.kind] == FAMILIES[sp.kind]
                              and _on_curve(plane, c, sp.value, row, omega)), None)
                if owner is not None:
                    record["curve"] = owner.label
                    continue
                label = sp.label if row == y0 else f"{sp.label}@{row:g}"
                t0 = time.perf_counter()
                try:
                    problem, z0 = seed_problem(plane, diagram, sp, row,
                                               options.curves.shooting)
                    found = follow_curve(plane, problem, z0, label, options=options.curves,
                                         on_point=lambda: progress.update(1))
                except (ConvergenceError, IntegrationError, InputError) as exc:
                    failures.append(f"curve of {sp.kind} {label}: {exc}")
                    record["skipped"] = str(exc)
                    continue
                family = FAMILIES[sp.kind]
                timings[family] = timings.get(family, 0.0) + time.perf_counter() - t0
                curves += found
                record["curve"] = next((c.label for c in found if not c.label.endswith("'")),
                                       found[0].label)
                progress.write(f"curve {label} ({sp.kind}): "
                               + "; ".join(f"{c.kind} {len(c.points)} points" for c in found))
        if kinds is not None:
            missing = [k for k in kinds if not any(s["kind"] == k for s in seeds)]
            if missing and not curves:
                raise InputError(f"the seed diagrams have no point of kind "
                                 f"{', '.join(missing)} (found: "
                                 f"{', '.join(sorted({s['kind'] for s in seeds})) or 'none'})")
        curves = _meets(plane, curves, options.meet_distance)
        t0 = time.perf_counter()
        regions = find_regions(plane, curves, resolution=options.resolution,
                               options=options.steady_state,
                               on_region=lambda: progress.update(1))
        timings["regions"] = time.perf_counter() - t0
        comparison = None
        if grid is not None:
            t0 = time.perf_counter()
            comparison = compare_with_grid(plane, curves, regions, grid, executor=executor,
                                           steady_state=options.steady_state, quiet=quiet,
                                           store_path=grid_store, resume=resume)
            timings["grid"] = time.perf_counter() - t0
    return StabilityMap(plane, tuple(curves), regions, tuple(seeds), tuple(diagrams),
                        tuple(failures), comparison, time.perf_counter() - began, timings)


def _check_grid(plane: ParameterPlane, grid: tuple[int, int]) -> None:
    nx, ny = grid
    if not (isinstance(nx, int) and isinstance(ny, int) and 2 <= nx <= 2000
            and 2 <= ny <= 2000):
        raise InputError(f"--grid needs two whole numbers of cells from 2 to 2000, got "
                         f"{nx} x {ny}")
    if not (plane.x.is_input or plane.y.is_input):
        raise InputError("the brute-force grid sweeps the input: one of the map's axes must "
                         "be the input")


def grid_points(lo: float, hi: float, n: int) -> NDArray[np.float64]:
    """n cell centres of [lo, hi]."""
    return lo + (np.arange(n) + 0.5) / n * (hi - lo)


def compare_with_grid(plane: ParameterPlane, curves: list[BoundaryCurve],
                      regions: RegionRaster, grid: tuple[int, int], *,
                      executor: Executor | None = None,
                      steady_state: SteadyStateOptions = SteadyStateOptions(t_max=1500.0),
                      quiet: bool = True, store_path: str | Path | None = None,
                      resume: bool = False) -> GridComparison:
    """Up/down sweeps of the input on an nx-by-ny grid of cell centres, each cell named by
    the attractors both directions found, compared with the curves' regions (the sweeps
    stored in ``store_path`` and resumable as :func:`~stickslip.sweep.grid.sweep_map`)."""
    from ..sweep.grid import sweep_map

    _check_grid(plane, grid)
    nx, ny = grid
    xs = grid_points(*plane.x_range, nx)
    ys = grid_points(*plane.y_range, ny)
    swept, rows = (xs, ys) if plane.x.is_input else (ys, xs)
    other = plane.y if plane.x.is_input else plane.x
    sweep = sweep_map(plane.system, swept, other.name, rows, direction="both",
                      options=SweepOptions(steady_state=steady_state, refine_tol=0.0),
                      executor=executor, quiet=quiet, store_path=store_path, resume=resume)
    found: dict[tuple[int, int], list[str]] = {}
    for r, points in enumerate(sweep.rows):
        for point in points:
            c = int(np.argmin(np.abs(swept - point.value)))
            key = (c, r) if plane.x.is_input else (r, c)  # (column i, row j) of the map
            found.setdefault(key, []).append(point.state.regime)
    names = [[region_name(attractors_from_regimes(found.get((i, j), [])))
              for i in range(nx)] for j in range(ny)]
    crossed = boundary_mask(plane, curves, nx, ny)
    compared = disagree = excluded = 0
    disagreements = []
    for j in range(ny):
        for i in range(nx):
            ours = regions.name_at(float(xs[i]), float(ys[j]))
            if crossed[j, i] or ours is None:
                excluded += 1
                continue
            compared += 1
            if ours != names[j][i]:
                disagree += 1
                disagreements.append({"x": float(xs[i]), "y": float(ys[j]), "curves": ours,
                                      "brute_force": names[j][i]})
    return GridComparison(xs, ys, names, compared, disagree, excluded, disagreements, sweep)

