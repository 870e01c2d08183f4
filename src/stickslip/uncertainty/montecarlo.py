"""Monte Carlo propagation (issue 17, item 3): the special points at sampled parameters.

Each sample theta_s of the uncertain parameters moves every special point of the nominal
diagram. The point is not found by recomputing the diagram: it is followed on its own
extended system (:mod:`stickslip.maps.defining`, the systems the stability maps continue)
along the straight line theta(s) = theta_0 + s (theta_s - theta_0), s from 0 to 1, a
homotopy in all uncertain parameters at once (:class:`HomotopyPath`). The first predictor is
the first-order one (the nominal point's tangents, :func:`~.sensitivity.point_tangents`), so
a sample close to the nominal takes one Newton correction at s = 1; a step whose correction
is larger than its prediction, or that fails, is halved (down to 1/64 of the line). Newton
alone from the nominal point does not do: at 1 % change in the friction the discontinuous
fold D of the reference set-up is lost.

A point that cannot be followed (its system is singular, the orbit leaves the section's
domain, the cycles shrink to an equilibrium) is looked for in the sample's full diagram
instead, labelled like the nominal one (:func:`~stickslip.analysis.diagram.match_labels`);
where that has no point of the same role either, the sample counts as failed for that
point, with both reasons. Samples run in chunks on the sweeps' executors (in-process, a
process pool, Dask) and are stored as they finish (:class:`~stickslip.sweep.store.
ResultStore`), so an interrupted run resumes. Units: those of the diagram's input.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._progress import Progress
from ..errors import ConvergenceError, InputError, IntegrationError, StickslipError
from ..paths import ParameterPath
from ..system import as_rig, input_name, system_dict
from .parameters import UncertainParameters
from .sensitivity import PointTangent, corrected, point_tangents

#: the quantiles reported for every special point
QUANTILES: tuple[float, ...] = (0.025, 0.5, 0.975)
#: the shortest step of the homotopy (of its unit line) before a point counts as lost
_MIN_STEP = 1.0 / 64.0
#: the largest relative change of any unknown one predictor step may make
_MAX_PREDICTION = 0.25
#: the Newton tolerance of the sampled points (relative steps, as the sensitivities')
_TOL = 1e-10
#: samples per executor task (a task's overhead is a few ms; a sample's cost ~0.1 s)
_CHUNK = 10


@dataclass(frozen=True)
class HomotopyPath(ParameterPath):
    """The straight line between two sets of values of several paths, as one path whose value
    s in [0, 1] sets every path to ``start + s (end - start)`` (dimensionless)."""

    paths: tuple[str, ...] = ()
    start: tuple[float, ...] = ()
    end: tuple[float, ...] = ()

    @property
    def is_input(self) -> bool:
        return False

    def validate(self, system: Any) -> None:
        for name in self.paths:
            ParameterPath.on(system, name)

    def unit(self, system: Any = None) -> str:
        return "1"

    def get(self, params: Any, u: float | None = None) -> float:
        raise InputError("the homotopy's position is not a number of the system")

    def set(self, params: Any, u: Any, value: float) -> tuple[Any, Any]:
        for name, a, b in zip(self.paths, self.start, self.end, strict=True):
            params, u = ParameterPath(name).set(params, u, a + float(value) * (b - a))
        return params, u


@dataclass(frozen=True)
class PointSeed:
    """What a worker needs to follow one special point: its nominal unknowns and tangents
    (:class:`~.sensitivity.PointTangent`) and, for cycle points, the nominal orbit's extent
    (amplitude [rad/s], whether it sticks), against which a lost orbit is recognised."""

    tangent: PointTangent
    amplitude: float = math.nan
    sticks: bool = False


@dataclass(frozen=True)
class SampleTask:
    """A chunk of samples for one executor call (picklable)."""

    system: Any
    u_range: tuple[float, float]
    seeds: tuple[PointSeed, ...]
    paths: tuple[str, ...]
    nominal: tuple[float, ...]
    samples: tuple[tuple[int, tuple[float, ...]], ...]
    shooting: Any
    reference_points: tuple[Any, ...]
    diagram_options: Any
    fallback: bool = True


def follow_homotopy(problem: Any, z0: NDArray[np.float64], tangent: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], Any]:
    """Follow the solution of ``problem`` (an extended system whose last unknown is the
    homotopy's s) from z0 at s = 0 to s = 1 (module docstring); returns z and the last
    evaluation there.

    Raises
    ------
    ConvergenceError
        When a step shorter than 1/64 of the line fails, naming where.
    """
    z = np.asarray(z0, dtype=float).copy()
    t = np.where(np.isfinite(tangent), tangent, 0.0)
    s, ds, last = 0.0, 1.0, None
    why = ""
    while s < 1.0:
        step = min(ds, 1.0 - s)
        reach = float(np.max(np.abs(t) / (1.0 + np.abs(z[:-1]))))
        if step * reach > _MAX_PREDICTION:  # a trust region: no unknown moves more than that
            step = _MAX_PREDICTION / reach
            if step < _MIN_STEP:
                raise ConvergenceError(f"lost at {s:.3g} of the way to the sample's "
                                       f"parameters (its tangent is {reach:.3g} relative)")
        guess = z.copy()
        guess[:-1] += step * t
        guess[-1] = s + step
        try:
            z_new, ev = corrected(problem, guess, tol=_TOL)
            scale = 1.0 + np.abs(z[:-1])
            correction = float(np.max(np.abs(z_new[:-1] - guess[:-1]) / scale))
            prediction = float(np.max(np.abs(step * t) / scale))
            if correction > max(prediction, 1e-6):
                raise ConvergenceError(f"the corrector moved {correction:.2g} against a "
                                       f"predicted {prediction:.2g}")
        except (ConvergenceError, IntegrationError, np.linalg.LinAlgError, InputError) as exc:
            why = str(exc) or type(exc).__name__
            ds = step / 2.0
            if ds < _MIN_STEP:
                raise ConvergenceError(f"lost at {s:.3g} of the way to the sample's "
                                       f"parameters ({why})") from None
            continue
        z, s, last = z_new, s + step, ev
        jac = np.asarray(ev.jacobian, dtype=float)
        try:
            t = np.linalg.solve(jac[:, :-1], -jac[:, -1])
        except np.linalg.LinAlgError:
            t = np.zeros_like(t)
        ds = min(2.0 * step, 1.0)
    return z, last


def _lost(seed: PointSeed, data: Any) -> str:
    """Why a followed cycle point is not the nominal one's kind any more ("" if it is)."""
    amplitude = getattr(data, "amplitude", None)
    if amplitude is None or not math.isfinite(seed.amplitude):
        return ""
    if amplitude < 0.02 * seed.amplitude:
        return (f"its cycles shrank to an equilibrium (amplitude {amplitude:.2g} rad/s "
                f"against {seed.amplitude:.2g})")
    return ""


def solve_chunk(task: SampleTask) -> list[dict[str, Any]]:
    """The special points at each sample of ``task`` (an executor's unit of work): one
    record per sample, ``{"index", "values": {label: u or None}, "reasons": {label: why},
    "methods": {label: "homotopy" | "diagram"}}``."""
    from ..maps.curves import problem_for
    from ..maps.plane import ParameterPlane

    out = []
    rig = as_rig(task.system)
    x_path = ParameterPath(input_name(rig))
    for index, values in task.samples:
        record: dict[str, Any] = {"index": index, "values": {}, "reasons": {}, "methods": {}}
        path = HomotopyPath("homotopy", task.paths, task.nominal, values)
        try:
            sampled, _ = path.set(rig, None, 1.0)
        except InputError as exc:  # the sample is not a valid system (e.g. a negative k)
            for seed in task.seeds:
                record["values"][seed.tangent.label] = None
                record["reasons"][seed.tangent.label] = f"invalid parameters: {exc}"
            out.append(record)
            continue
        plane = ParameterPlane(rig, x_path, path, task.u_range, (0.0, 1.0))
        delta = np.asarray(values) - np.asarray(task.nominal)
        lost: dict[str, str] = {}
        for seed in task.seeds:
            tangent = seed.tangent
            z0 = np.concatenate([tangent.z, [0.0]])
            try:
                problem = problem_for(plane, tangent.kind, z0, task.shooting)
                z, ev = follow_homotopy(problem, z0, tangent.tangents @ delta)
                why = _lost(seed, getattr(ev, "data", None))
                if why:
                    raise ConvergenceError(why)
                record["values"][tangent.label] = float(z[-2])
                record["methods"][tangent.label] = "homotopy"
            except (ConvergenceError, IntegrationError, np.linalg.LinAlgError,
                    InputError) as exc:
                lost[tangent.label] = str(exc)
        if lost:
            _from_diagram(task, sampled, lost, record)
        out.append(record)
    return out


def _from_diagram(task: SampleTask, sampled: Any, lost: dict[str, str],
                  record: dict[str, Any]) -> None:
    """The points the homotopy lost, taken from the sample's full diagram (labelled like the
    nominal one) where it has them; the others fail with both reasons."""
    from ..analysis.diagram import bifurcation_diagram, match_labels

    found: dict[str, float] = {}
    why = "not recomputed (fallback off)"
    if task.fallback:
        try:
            diagram = bifurcation_diagram(sampled, *task.u_range,
                                          options=task.diagram_options, quiet=True)
            width = task.u_range[1] - task.u_range[0]
            points = match_labels(list(diagram.special_points), list(task.reference_points),
                                  width)
            kinds = {sp.label: sp.kind for sp in task.reference_points}
            found = {sp.label: float(sp.value) for sp in points
                     if sp.label in lost and sp.kind == kinds.get(sp.label)}
            why = "the sample's diagram has no such point"
        except (StickslipError, np.linalg.LinAlgError) as exc:
            why = f"the sample's diagram failed: {exc}"
    for label, reason in lost.items():
        if label in found:
            record["values"][label] = found[label]
            record["methods"][label] = "diagram"
        else:
            record["values"][label] = None
            record["reasons"][label] = f"{reason}; {why}"


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """The special points at every sample.

    Attributes
    ----------
    labels, kinds : tuple of str
        The nominal diagram's points that have a defining system.
    nominal : ndarray
        Their nominal values (input unit).
    paths : tuple of str
    samples : ndarray, shape (n, n_paths)
        The sampled parameters (units of each path).
    values : ndarray, shape (n, n_points)
        The points at each sample (NaN where failed).
    reasons : tuple of dict
        Per sample, label -> why it failed (empty where all were found).
    methods : tuple of dict
        Per sample, label -> ``"homotopy"`` or ``"diagram"`` (how the point was found).
    counters : dict
        ``elapsed`` [s], ``computed``, ``reused`` (from a store), ``executor``.
    """

    labels: tuple[str, ...]
    kinds: tuple[str, ...]
    nominal: NDArray[np.float64]
    paths: tuple[str, ...]
    samples: NDArray[np.float64]
    values: NDArray[np.float64]
    reasons: tuple[dict[str, str], ...]
    methods: tuple[dict[str, str], ...]
    counters: dict[str, Any]

    def statistics(self, label: str) -> dict[str, Any]:
        """Mean, standard deviation, quantiles and their Monte Carlo standard errors of one
        point over the samples where it was found: ``std_error`` of the mean is
        std / sqrt(n), ``std_error_of_std`` std / sqrt(2 (n - 1)) (normal theory)."""
        j = self.labels.index(label)
        found = self.values[:, j][np.isfinite(self.values[:, j])]
        n = int(found.size)
        failed = [{"sample": i, "reason": r[label]} for i, r in enumerate(self.reasons)
                  if label in r]
        if n < 2:
            return {"n": n, "mean": math.nan, "std": math.nan, "std_error": math.nan,
                    "std_error_of_std": math.nan,
                    "quantiles": {str(q): math.nan for q in QUANTILES}, "failed": failed}
        std = float(np.std(found, ddof=1))
        return {"n": n, "mean": float(np.mean(found)), "std": std,
                "std_error": std / math.sqrt(n),
                "std_error_of_std": std / math.sqrt(2.0 * (n - 1)),
                "quantiles": {str(q): float(np.quantile(found, q)) for q in QUANTILES},
                "failed": failed}

    def correlation(self) -> NDArray[np.float64]:
        """The sample correlation of the points (order of :attr:`labels`) over the samples
        in which all were found (NaN where fewer than 3 or a point does not move)."""
        rows = self.values[np.all(np.isfinite(self.values), axis=1)]
        k = len(self.labels)
        if rows.shape[0] < 3:
            return np.full((k, k), math.nan)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.atleast_2d(np.corrcoef(rows, rowvar=False))

    def by_diagram(self) -> int:
        """Samples in which at least one point came from the sample's full diagram."""
        return sum(1 for m in self.methods if "diagram" in m.values())

    def to_dict(self) -> dict[str, Any]:
        return {"paths": list(self.paths), "samples": self.samples.tolist(),
                "labels": list(self.labels),
                "values": [[None if not math.isfinite(v) else float(v) for v in row]
                           for row in self.values],
                "correlation": self.correlation().tolist(),
                "by_diagram": self.by_diagram(), "counters": dict(self.counters)}


def point_seeds(system: Any, diagram: Any, paths: list[str], *, shooting: Any = None,
                tangents: list[PointTangent] | None = None) -> tuple[PointSeed, ...]:
    """The seeds of every special point with a defining system (tangents computed here when
    not given)."""
    from ..maps.curves import FAMILIES, seed_orbit

    tangents = tangents if tangents is not None else point_tangents(
        system, diagram, paths, shooting=shooting)
    by_label = {sp.label: sp for sp in diagram.special_points}
    seeds = []
    for t in tangents:
        if FAMILIES.get(t.kind) in ("threshold", "hopf", "fold"):
            seeds.append(PointSeed(t))
        else:
            orbit = seed_orbit(diagram, by_label[t.label])
            seeds.append(PointSeed(t, float(orbit.amplitude), bool(orbit.sticks)))
    return tuple(seeds)


def monte_carlo(system: Any, diagram: Any, uncertain: UncertainParameters, n_samples: int,
                *, seed: int | None = 0, executor: Any = None,
                store_path: str | Path | None = None, resume: bool = False,
                quiet: bool = False, shooting: Any = None, diagram_options: Any = None,
                fallback: bool = True, seeds: tuple[PointSeed, ...] | None = None
                ) -> MonteCarloResult:
    """The special points of ``diagram`` (computed for ``system``) at ``n_samples`` samples
    of ``uncertain`` (module docstring).

    Parameters
    ----------
    seed : int or None
        Seed of the samples (the same seed gives the same samples and results).
    executor : optional
        :func:`stickslip.sweep.make_executor`'s executors (default in-process).
    store_path, resume
        A JSON Lines store of finished samples; a stored run resumes without recomputing.
    fallback : bool
        Look for points the homotopy lost in the sample's full diagram.

    Raises
    ------
    InputError
        For fewer than 2 samples, a path that is not a parameter of ``system``, or a store
        of another run.
    """
    from ..analysis.diagram import DiagramOptions
    from ..analysis.periodic import ShootingOptions
    from ..sweep.executors import SerialExecutor
    from ..sweep.store import ResultStore

    if not isinstance(n_samples, int | np.integer) or n_samples < 2:
        raise InputError(f"samples = {n_samples!r} must be an integer >= 2")
    system = as_rig(system)
    uncertain.check_paths(system)
    paths = uncertain.paths
    shooting = shooting or ShootingOptions()
    diagram_options = diagram_options or DiagramOptions()
    seeds = seeds if seeds is not None else point_seeds(system, diagram, paths,
                                                         shooting=shooting)
    nominal = tuple(float(ParameterPath.on(system, p).get(system)) for p in paths)
    samples = uncertain.sample(int(n_samples), seed)
    u_range = (float(diagram.u_min), float(diagram.u_max))
    config = {"kind": "uncertainty-monte-carlo", "system": system_dict(system),
              "u_range": list(u_range), "paths": paths, "samples": samples.tolist(),
              "points": [s.tangent.label for s in seeds], "fallback": fallback,
              "shooting": repr(shooting), "diagram": repr(diagram_options)}
    store = ResultStore(Path(store_path) if store_path else None, config, resume=resume)
    executor = executor or SerialExecutor()
    records: dict[int, dict[str, Any]] = {}
    began = time.perf_counter()
    try:
        todo = []
        for i in range(samples.shape[0]):
            stored = store.get(f"sample-{i}")
            if stored is not None:
                records[i] = stored
            else:
                todo.append((i, tuple(float(v) for v in samples[i])))
        base = SampleTask(system, u_range, seeds, tuple(paths), nominal, (), shooting,
                          tuple(diagram.special_points), diagram_options, fallback)
        with Progress("monte carlo", total=samples.shape[0], quiet=quiet,
                      unit="samples") as progress:
            progress.update(len(records))
            futures = {executor.submit(solve_chunk, dataclasses.replace(
                base, samples=tuple(todo[k:k + _CHUNK]))): k
                for k in range(0, len(todo), _CHUNK)}
            pending = set(futures)
            while pending:
                for future in executor.wait_any(pending):
                    pending.discard(future)
                    for record in future.result():
                        records[int(record["index"])] = record
                        store.put(f"sample-{record['index']}", record)
                        progress.update(1)
    finally:
        store.close()
    labels = tuple(s.tangent.label for s in seeds)
    values = np.full((samples.shape[0], len(labels)), math.nan)
    reasons, methods = [], []
    for i in range(samples.shape[0]):
        record = records[i]
        for j, label in enumerate(labels):
            v = record["values"].get(label)
            values[i, j] = math.nan if v is None else float(v)
        reasons.append(dict(record["reasons"]))
        methods.append(dict(record["methods"]))
    counters = {"elapsed": time.perf_counter() - began, "computed": store.computed,
                "reused": store.reused, "executor": getattr(executor, "name", "executor")}
    return MonteCarloResult(labels, tuple(s.tangent.kind for s in seeds),
                            np.array([s.tangent.value for s in seeds]), tuple(paths),
                            samples, values, tuple(reasons), tuple(methods), counters)


__all__ = ["QUANTILES", "HomotopyPath", "MonteCarloResult", "PointSeed", "follow_homotopy",
           "monte_carlo", "point_seeds", "solve_chunk"]
