"""Confidence bands on where stick-slip begins and ends: the whole propagation in one call
(issue 17; what ``stickslip uncertainty`` runs).

:func:`propagate` puts the system at the centres of the uncertain parameters (the estimates
of a fit), computes its bifurcation diagram, and propagates the parameters' distribution to
every special point of it: to first order (:mod:`.sensitivity`), by Monte Carlo
(:mod:`.montecarlo`), or both; and, where a grid is asked, to the probability of stick-slip
and of a stable equilibrium along the input or over a map in the input and one more path
(:mod:`.probability`). Units: the input's (V on the reference set-up) for the points, each
path's own for the parameters.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._result import ResultBase
from .._validate import finite_number
from ..errors import InputError, WrongTypeError
from ..paths import ParameterPath
from ..rig import Rig
from ..system import public_system, system_dict
from .montecarlo import QUANTILES, MonteCarloResult, monte_carlo, point_seeds
from .parameters import UncertainParameters
from .probability import (
    REGIMES,
    ProbabilityLine,
    linear_samples,
    probability_line,
    stability_intervals,
)
from .sensitivity import PointTangent, linear_propagation, point_tangents, sensitivities_of

if TYPE_CHECKING:
    import pandas as pd

METHODS: tuple[str, ...] = ("linear", "monte-carlo", "both")
#: the standard normal's 97.5 % point (the first-order 95 % band is value +- Z95 std)
Z95 = 1.959963984540054
#: how many Monte Carlo standard errors apart the two standard deviations must be before
#: the point is reported as one where the map from parameters to point is nonlinear
_NONLINEAR_ERRORS = 3.0


@dataclass(frozen=True)
class ProbabilityMap:
    """The probability along the input at each value of a second path ``y``."""

    y: str
    y_unit: str
    y_values: NDArray[np.float64]
    lines: tuple[ProbabilityLine, ...]

    @property
    def input(self) -> NDArray[np.float64]:
        return self.lines[0].input

    def fractions(self, regime: str) -> NDArray[np.float64]:
        """(len(y_values), len(input)) fractions of ``regime``."""
        return np.vstack([line.fractions[regime] for line in self.lines])

    def to_dict(self) -> dict[str, Any]:
        return {"y": self.y, "y_unit": self.y_unit, "y_values": self.y_values.tolist(),
                "input": self.input.tolist(),
                **{k: self.fractions(k).tolist() for k in REGIMES},
                "samples_used": [line.used for line in self.lines],
                "samples_failed": [line.failed for line in self.lines]}


@dataclass(frozen=True, eq=False)
class UncertaintyResult(ResultBase):
    """Special points with their uncertainty, and the probability of stick-slip.

    Attributes
    ----------
    rig : Rig
        The system at the centres of the uncertain parameters (:attr:`system` as the user
        gave it: :class:`~stickslip.Parameters` or the rig).
    uncertain : UncertainParameters
    method : str
        ``linear``, ``monte-carlo`` or ``both``.
    diagram : BifurcationDiagram
        The nominal diagram.
    points : list of dict
        Per special point with a defining system: ``label``, ``kind``, ``value``, ``std``
        (the Monte Carlo one with ``both``), ``quantiles`` {"0.025", "0.5", "0.975"} (of the
        samples; of the normal approximation with ``linear``), ``sensitivities`` {path: d},
        ``std_linear`` (with ``both``), and with Monte Carlo ``mean``, ``std_error``,
        ``std_error_of_std``, ``n`` and ``failed`` [{sample, reason}].
    correlation : ndarray or None
        First-order correlation of the points (order of ``points``).
    monte_carlo : MonteCarloResult or None
    probability : ProbabilityLine, ProbabilityMap or None
    seed : int or None
    nonlinear : list of str
        Points whose Monte Carlo and first-order standard deviations differ by more than
        3 Monte Carlo standard errors (with ``both``).
    elapsed : dict
        Seconds spent on the diagram, the sensitivities, the Monte Carlo and the
        probability.
    """

    rig: Rig
    uncertain: UncertainParameters
    method: str
    diagram: Any
    points: list[dict[str, Any]]
    correlation: NDArray[np.float64] | None
    monte_carlo: MonteCarloResult | None
    probability: ProbabilityLine | ProbabilityMap | None
    seed: int | None
    nonlinear: list[str] = field(default_factory=list)
    elapsed: dict[str, float] = field(default_factory=dict)

    @property
    def system(self) -> Any:
        """The system as given: :class:`~stickslip.Parameters` or the rig."""
        return public_system(self.rig)

    def point(self, label: str) -> dict[str, Any]:
        """The entry of the special point ``label``."""
        for p in self.points:
            if p["label"] == label:
                return p
        raise InputError(f"no special point {label!r}; the points are "
                         f"{', '.join(p['label'] for p in self.points)}")

    def to_dict(self) -> dict[str, Any]:
        from .._io import to_jsonable

        labels = [p["label"] for p in self.points]
        out: dict[str, Any] = {
            "kind": "uncertainty", "method": self.method, "seed": self.seed,
            "parameter": "u" if self.diagram.parameter == "u" else self.diagram.parameter,
            "unit": ParameterPath("input").unit(self.rig),
            "range": [self.diagram.u_min, self.diagram.u_max],
            "parameters": [{"path": m.path, "distribution": m.kind, "center": m.center,
                            "std": math.sqrt(m.variance)} for m in self.uncertain.marginals],
            "parameter_correlation": self.uncertain.correlation.tolist(),
            "special_points": self.points,
            "nonlinear": list(self.nonlinear), "elapsed": dict(self.elapsed),
            "diagram_failures": list(self.diagram.failures),
            "system": system_dict(self.rig)}
        if self.correlation is not None:
            out["correlation"] = {"labels": labels, "matrix": self.correlation.tolist()}
        if self.monte_carlo is not None:
            out["monte_carlo"] = self.monte_carlo.to_dict()
        if self.probability is not None:
            out["probability"] = self.probability.to_dict()
        return to_jsonable(out)

    def to_dataframe(self) -> pd.DataFrame:
        import pandas as pd

        rows = [{"label": p["label"], "kind": p["kind"], "value": p["value"], "std": p["std"],
                 **{f"q{q}": p["quantiles"][str(q)] for q in QUANTILES},
                 **({"std_linear": p["std_linear"]} if "std_linear" in p else {})}
                for p in self.points]
        return pd.DataFrame(rows)

    def summary(self) -> str:
        unit = ParameterPath("input").unit(self.rig)
        n = self.monte_carlo.samples.shape[0] if self.monte_carlo is not None else 0
        how = {"linear": "first order", "monte-carlo": f"Monte Carlo, {n} samples",
               "both": f"first order and Monte Carlo, {n} samples"}[self.method]
        lines = [f"uncertainty of the special points ({how}; "
                 f"{len(self.uncertain.marginals)} uncertain parameters: "
                 f"{', '.join(self.uncertain.paths)})",
                 f"  {'point':<6}{'kind':<20}{'value':>12}{'std':>12}"
                 f"{'2.5 %':>12}{'97.5 %':>12}" + ("  std (1st order)" if self.method == "both"
                                                   else "")]
        for p in self.points:
            q = p["quantiles"]
            line = (f"  {p['label']:<6}{p['kind']:<20}{p['value']:>12.6g}{p['std']:>12.3g}"
                    f"{q['0.025']:>12.6g}{q['0.975']:>12.6g}")
            if "std_linear" in p:
                line += f"  {p['std_linear']:.3g}"
            if p.get("failed"):
                line += f"  ({len(p['failed'])} samples failed)"
            lines.append(line)
        if not self.points:
            lines.append(f"  the diagram has no special points in [{self.diagram.u_min:g}, "
                         f"{self.diagram.u_max:g}] {unit}: nothing to band")
        lines.append(f"  values in {unit}")
        if self.nonlinear:
            lines.append("  nonlinear (Monte Carlo and first-order std differ by > 3 Monte "
                         f"Carlo errors): {', '.join(self.nonlinear)}")
        if self.diagram.failures:
            lines.append(f"  the nominal diagram is incomplete ({len(self.diagram.failures)} "
                         "cycle branches failed): points and probabilities cover only what "
                         "it has")
        failed = [f"{p['label']} in {path}" for p in self.points
                  for path in p.get("sensitivity_failures", {})]
        if failed:
            lines.append(f"  first-order sensitivities not computed: {', '.join(failed)} "
                         "(their first-order std is unknown; see sensitivity_failures)")
        if self.monte_carlo is not None and self.monte_carlo.by_diagram():
            lines.append(f"  {self.monte_carlo.by_diagram()} samples needed their full "
                         "diagram (a point was lost on its extended system)")
        if isinstance(self.probability, ProbabilityLine):
            lines.append(_probability_summary(self.probability, unit))
        elif isinstance(self.probability, ProbabilityMap):
            lines.append(f"  probability map over {len(self.probability.y_values)} values of "
                         f"{self.probability.y} x {self.probability.input.size} inputs")
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None) -> Any:
        from ..plots.uncertainty import plot_uncertainty

        return plot_uncertainty(self, path)


def _probability_summary(line: ProbabilityLine, unit: str) -> str:
    p = line.fractions["stick_slip"]
    certain = line.input[p >= 0.95]
    possible = line.input[p > 0.05]
    text = f"  probability of stick-slip over {line.input.size} inputs ({line.used} samples)"
    if possible.size:
        text += (f": above 5 % in [{possible.min():.4g}, {possible.max():.4g}] {unit}")
    if certain.size:
        text += f", above 95 % in [{certain.min():.4g}, {certain.max():.4g}] {unit}"
    return text


def at_centres(system: Any, uncertain: UncertainParameters) -> Any:
    """``system`` with every uncertain path at the centre of its distribution."""
    uncertain.check_paths(system)
    for marginal in uncertain.marginals:
        system, _ = ParameterPath.on(system, marginal.path).set(system, None, marginal.center)
    return system


def _point_entries(tangents: list[PointTangent], paths: list[str], cov: NDArray[np.float64],
                   mc: MonteCarloResult | None, method: str
                   ) -> tuple[list[dict[str, Any]], NDArray[np.float64], list[str]]:
    sens = sensitivities_of(tangents, paths)
    std_lin, corr = linear_propagation(sens, paths, cov) if sens else (np.zeros(0),
                                                                      np.zeros((0, 0)))
    entries, nonlinear = [], []
    for k, s in enumerate(sens):
        entry: dict[str, Any] = {"label": s.label, "kind": s.kind, "value": s.value,
                                 "sensitivities": dict(s.sensitivities)}
        if s.failures:  # NaN sensitivities (null in the JSON) carry their reason
            entry["sensitivity_failures"] = dict(s.failures)
        if mc is None:
            sd = float(std_lin[k])
            entry["std"] = sd
            entry["quantiles"] = {"0.025": s.value - Z95 * sd, "0.5": s.value,
                                  "0.975": s.value + Z95 * sd}
            entry["quantiles_from"] = "normal approximation (first order)"
        else:
            stats = mc.statistics(s.label)
            entry.update({"std": stats["std"], "quantiles": stats["quantiles"],
                          "quantiles_from": "samples", "mean": stats["mean"],
                          "std_error": stats["std_error"],
                          "std_error_of_std": stats["std_error_of_std"], "n": stats["n"],
                          "failed": stats["failed"]})
            if method == "both":
                entry["std_linear"] = float(std_lin[k])
                gap = abs(stats["std"] - float(std_lin[k]))
                # the floor: a point that does not move (A in the friction's shape) has a
                # sample spread of rounding errors, and so does its standard error
                floor = max(_NONLINEAR_ERRORS * stats["std_error_of_std"],
                            1e-9 * (abs(s.value) + 1.0))
                if math.isfinite(gap) and gap > floor:
                    nonlinear.append(s.label)
        entries.append(entry)
    return entries, corr, nonlinear


def _line_probability(diagram: Any, uncertain: UncertainParameters,
                      tangents: list[PointTangent], mc: MonteCarloResult | None,
                      grid: NDArray[np.float64], n_samples: int, seed: int | None
                      ) -> ProbabilityLine:
    intervals = stability_intervals(diagram)
    labels = [t.label for t in tangents]
    if mc is not None:
        return probability_line(intervals, mc.labels, mc.values, grid)
    s = np.column_stack([t.tangents[-1] for t in tangents]).T if tangents else \
        np.zeros((0, len(uncertain.paths)))
    cov = s @ uncertain.covariance @ s.T
    values = np.array([t.value for t in tangents])
    return probability_line(intervals, labels, linear_samples(values, cov, n_samples, seed),
                            grid)


def propagate(system: Any, uncertain: UncertainParameters, u_range: Any, *,
              method: str = "both", n_samples: int = 500, seed: int | None = 0,
              grid: int | None = None, map_y: tuple[str, float, float, int] | None = None,
              executor: Any = None, store_path: str | Path | None = None,
              resume: bool = False, quiet: bool = False, diagram_options: Any = None
              ) -> UncertaintyResult:
    """The special points of ``system``'s diagram over ``u_range`` with their uncertainty
    under ``uncertain`` (module docstring).

    Parameters
    ----------
    system : Parameters, Rig or None
        The system; None: the one ``uncertain`` belongs to (a fit's fitted system,
        :attr:`UncertainParameters.system`). Given together with a fit, it must be the fitted
        system in every number the fit did not estimate.
    method : str
        ``linear`` (first order), ``monte-carlo`` or ``both``.
    n_samples : int
        Monte Carlo samples (with ``linear``: draws of the points' normal distribution for
        the probability).
    grid : int or None
        Input values (evenly spaced over ``u_range``) at which to report the probability of
        stick-slip and of a stable equilibrium.
    map_y : (path, low, high, n) or None
        A map: the probability along the input (``grid`` values, 21 by default) at ``n``
        values of ``path`` in [low, high] (a nominal diagram at each).
    executor, store_path, resume
        For the Monte Carlo (see :func:`~.montecarlo.monte_carlo`); a map stores its lines'
        samples in ``store_path`` with a suffix per line.

    Raises
    ------
    InputError
        For an unknown method, a bad range or grid, a path that is not a parameter, a map
        path that is uncertain itself, or a system that is not the fitted one.
    """
    from ..analysis.diagram import DiagramOptions, bifurcation_diagram

    if not isinstance(uncertain, UncertainParameters):
        raise WrongTypeError(f"uncertain must be UncertainParameters (from_fit, from_toml), "
                             f"not {type(uncertain).__name__}")
    if not isinstance(method, str) or method not in METHODS:
        raise InputError(f"method {method!r} must be one of {', '.join(METHODS)}")
    lo, hi = (finite_number("range", v) for v in u_range)
    if not lo < hi:
        raise InputError(f"the input range [{lo:g}, {hi:g}] must be increasing")
    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) \
            or n_samples < 2:
        raise InputError(f"samples = {n_samples!r} must be an integer >= 2")
    if grid is not None and (isinstance(grid, bool) or grid < 2):
        raise InputError(f"grid = {grid!r} must be an integer >= 2")
    system = at_centres(uncertain.system_for(system), uncertain)
    paths = uncertain.paths
    options = diagram_options or DiagramOptions()
    elapsed: dict[str, float] = {}
    began = time.perf_counter()
    diagram = bifurcation_diagram(system, lo, hi, options=options, quiet=True)
    elapsed["diagram"] = time.perf_counter() - began
    if diagram.failures:
        # the probability of stick-slip would read 0 where the diagram lost its cycles
        warnings.warn(f"the nominal diagram is incomplete ({len(diagram.failures)} cycle "
                      f"branches failed; first: {diagram.failures[0]}): its missing points "
                      "have no bands and its missing cycles no probability", UserWarning,
                      stacklevel=2)
    began = time.perf_counter()
    tangents = point_tangents(system, diagram, paths, shooting=options.shooting)
    elapsed["sensitivities"] = time.perf_counter() - began
    lost = [(t.label, path, why) for t in tangents for path, why in t.failures.items()]
    if lost:
        # a NaN sensitivity makes the point's first-order std NaN (null in the JSON)
        names = ", ".join(f"{label} in {path}" for label, path, _ in lost[:4])
        warnings.warn(f"{len(lost)} first-order sensitivities could not be computed ({names}"
                      f"{', ...' if len(lost) > 4 else ''}; first: {lost[0][2]}): those "
                      "points' first-order bands are unknown", UserWarning, stacklevel=2)
    mc = None
    if method != "linear":
        began = time.perf_counter()
        seeds = point_seeds(system, diagram, paths, tangents=tangents)
        mc = monte_carlo(system, diagram, uncertain, int(n_samples), seed=seed,
                         executor=executor, store_path=store_path, resume=resume,
                         quiet=quiet, shooting=options.shooting, diagram_options=options,
                         seeds=seeds)
        elapsed["monte_carlo"] = time.perf_counter() - began
    points, corr, nonlinear = _point_entries(tangents, paths, uncertain.covariance, mc,
                                             method)
    probability: ProbabilityLine | ProbabilityMap | None = None
    began = time.perf_counter()
    if map_y is not None:
        probability = _probability_map(system, uncertain, (lo, hi), map_y, grid or 21,
                                       method, int(n_samples), seed, executor, store_path,
                                       resume, quiet, options)
    elif grid is not None:
        probability = _line_probability(diagram, uncertain, tangents, mc,
                                        np.linspace(lo, hi, int(grid)), int(n_samples), seed)
    if probability is not None:
        elapsed["probability"] = time.perf_counter() - began
    return UncertaintyResult(system, uncertain, method, diagram, points, corr, mc,
                             probability, seed, nonlinear, elapsed)


def _probability_map(system: Any, uncertain: UncertainParameters, u_range: tuple[float, float],
                     map_y: tuple[str, float, float, int], n_grid: int, method: str,
                     n_samples: int, seed: int | None, executor: Any,
                     store_path: str | Path | None, resume: bool, quiet: bool,
                     options: Any) -> ProbabilityMap:
    from ..analysis.diagram import bifurcation_diagram

    name, y_lo, y_hi, n_y = map_y
    path = ParameterPath.on(system, name)
    if path.is_input:
        raise InputError("the map's y is a parameter path; the input is its x axis")
    if name in uncertain.paths:
        raise InputError(f"the map's y path {name!r} is uncertain itself; map another path")
    y_lo, y_hi = finite_number("map y low", y_lo), finite_number("map y high", y_hi)
    if not y_lo < y_hi or int(n_y) < 2:
        raise InputError(f"the map's y range [{y_lo:g}, {y_hi:g}] must be increasing with "
                         f">= 2 values, not {n_y}")
    y_values = np.linspace(y_lo, y_hi, int(n_y))
    grid = np.linspace(u_range[0], u_range[1], int(n_grid))
    lines = []
    for k, y in enumerate(y_values):
        line_system, _ = path.set(system, None, float(y))
        diagram = bifurcation_diagram(line_system, *u_range, options=options, quiet=True)
        tangents = point_tangents(line_system, diagram, uncertain.paths,
                                  shooting=options.shooting)
        mc = None
        if method != "linear":
            store = None if store_path is None else f"{store_path}.y{k}"
            mc = monte_carlo(line_system, diagram, uncertain, n_samples, seed=seed,
                             executor=executor, store_path=store, resume=resume,
                             quiet=quiet, shooting=options.shooting,
                             diagram_options=options,
                             seeds=point_seeds(line_system, diagram, uncertain.paths,
                                               tangents=tangents))
        lines.append(_line_probability(diagram, uncertain, tangents, mc, grid,
                                       n_samples, seed))
    return ProbabilityMap(name, path.unit(system), y_values, tuple(lines))


__all__ = ["METHODS", "ProbabilityMap", "UncertaintyResult", "at_centres", "propagate"]
