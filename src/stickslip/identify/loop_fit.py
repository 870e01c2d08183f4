"""A rig fitted to the torque-speed hysteresis loop and the stick and slip durations of a
recording, by free runs (issue 33; as the UFRJ group calibrates its models, Lobo et al. 2020).

The time-series fit (:func:`~stickslip.identify.speed_driven.identify_speed_driven`) matches
the bit speed sample by sample; a model that is right on average can still miss what makes
stick-slip stick-slip: how long the bit stays stuck, how low the torque falls. This fit
matches those directly. Over each window the rig runs freely from the measured start (the
window's predictor: :func:`~stickslip.identify.speed_driven.predict_window` by default), and
the residuals are

* the **loop**: the mean torque on bit in ``bins`` bit-speed bins between the stick band and
  the measured 98th percentile, separately on the accelerating and the decelerating halves of
  the cycles (the sign of the bit's acceleration, from the speed smoothed over 21 samples), in
  units of the measured torque's standard deviation; a bin the prediction never reaches
  counts as one such unit;
* the **durations**: the stick time and the slip time per cycle, relative to the measured
  period, weighted by ``duration_weight`` (default sqrt of the number of loop residuals, so
  that the durations weigh as much as the whole loop).

The free paths are found by bounded least squares with finite differences. The residuals are
rough in the parameters (a stick time counted in samples moves in steps of one sample, a
sample changes bins), so the fit refines a start close to the answer -- the time-series
fit's -- rather than finding one from afar: on a synthetic twin of the UFRJ rig, from a start
10-15 % off, the friction coefficients come back within 1 % but the stiffness stops 5 % off
(the loop and the durations pin it weakly). Their
standard errors from the Jacobian with the residual variance (the loop's residuals are
correlated along the loop, so these are indicative; the spread of estimates across disjoint
windows is the better measure, :mod:`.stability`).

Units: SI with radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._result import ResultBase
from ..errors import InputError, ParameterError, StickslipError
from ..measurement.recording import Recording

#: relative finite-difference step of the Jacobian: wide enough to step over the kinks a
#: stick phase that appears or vanishes puts in the residuals
DIFF_STEP = 1e-2

#: samples of the moving average that smooths the bit speed before its acceleration's sign
SMOOTHING = 21


def loop_branches(bit_speed: NDArray[np.float64], torque: NDArray[np.float64],
                  edges: NDArray[np.float64]) -> NDArray[np.float64]:
    """The torque-speed loop as 2 x (len(edges) - 1) mean torques [N m]: row 0 over the
    samples whose bit speed rises, row 1 where it falls, per bit-speed bin [rad/s] (NaN for an
    empty bin)."""
    from scipy.ndimage import uniform_filter1d

    w = np.asarray(bit_speed, dtype=float)
    tq = np.asarray(torque, dtype=float)
    smooth = uniform_filter1d(w, SMOOTHING, mode="nearest")
    rising = np.gradient(smooth) > 0
    index = np.digitize(w, edges) - 1
    out = np.full((2, edges.size - 1), np.nan)
    for row, mask in enumerate((rising, ~rising)):
        for k in range(edges.size - 1):
            sel = mask & (index == k)
            if np.count_nonzero(sel) >= 3:
                out[row, k] = float(np.mean(tq[sel]))
    return out


@dataclass(frozen=True, eq=False)
class LoopFit(ResultBase):
    """A rig fitted to hysteresis loops and stick and slip durations (module docstring).

    Attributes
    ----------
    rig : Rig
        The fitted rig.
    estimates, standard_errors : dict
        By path (SI units).
    windows : tuple of (t0, t1)
        The windows fitted [s].
    cost : float
        Half the sum of squared residuals at the optimum.
    n_residuals, n_evaluations : int
    measured_loops, predicted_loops : tuple of ndarray
        Per window, :func:`loop_branches` of the measurement and of the fitted rig [N m].
    edges : ndarray
        The bins' edges [rad/s].
    elapsed : float
        [s].
    """

    rig: Any
    estimates: dict[str, float]
    standard_errors: dict[str, float]
    windows: tuple[tuple[float, float], ...]
    cost: float
    n_residuals: int
    n_evaluations: int
    measured_loops: tuple[NDArray[np.float64], ...]
    predicted_loops: tuple[NDArray[np.float64], ...]
    edges: NDArray[np.float64]
    elapsed: float

    def to_dict(self) -> dict[str, Any]:
        return {"rig": self.rig.to_dict(), "estimates": dict(self.estimates),
                "standard_errors": dict(self.standard_errors),
                "windows": [list(w) for w in self.windows], "cost": self.cost,
                "n_residuals": self.n_residuals, "n_evaluations": self.n_evaluations,
                "edges": self.edges.tolist(),
                "measured_loops": [m.tolist() for m in self.measured_loops],
                "predicted_loops": [p.tolist() for p in self.predicted_loops],
                "elapsed": self.elapsed,
                "units": {p: self.rig.unit(p) for p in self.estimates}}

    def summary(self) -> str:
        lines = [f"loop and duration fit of rig {self.rig.name!r} on "
                 + ", ".join(f"[{a:g}, {b:g}] s" for a, b in self.windows)
                 + f": cost {self.cost:.4g} ({self.n_residuals} residuals, "
                 f"{self.n_evaluations} free runs, {self.elapsed:.1f} s)"]
        for path, value in self.estimates.items():
            lines.append(f"  {path:<24} = {value:12.6g} +/- "
                         f"{self.standard_errors[path]:.2g} {self.rig.unit(path)}")
        return "\n".join(lines)

    def plot(self, path: Any = None) -> Any:
        """The measured and fitted loops (rising and falling branches) per window."""
        from ..plots._common import new_figure, save_figure

        n = len(self.windows)
        fig, axes = new_figure(1, n, figsize=(4.2 * n, 3.6), squeeze=False)
        mid = 0.5 * (self.edges[1:] + self.edges[:-1])
        for ax, (a, b), m, p in zip(axes[0], self.windows, self.measured_loops,
                                    self.predicted_loops, strict=True):
            for row, style in ((0, "-"), (1, "--")):
                ax.plot(mid, m[row], style, color="0.3", label="measured" if row == 0
                        else None)
                ax.plot(mid, p[row], style, color="tab:red", label="fitted" if row == 0
                        else None)
            ax.set_title(f"[{a:g}, {b:g}] s (solid: accelerating)", fontsize=9)
            ax.set_xlabel("bit speed [rad/s]")
            ax.set_ylabel("torque on bit [N m]")
        axes[0, 0].legend(fontsize=8)
        return save_figure(fig, path)


def fit_loop(rec: Recording, rig: Any, free: Sequence[str], windows: Any, *,
             stick_speed: float, bins: int = 12, duration_weight: float | None = None,
             predict: Any = None, max_evaluations: int = 400) -> LoopFit:
    """Fit the ``free`` paths of ``rig`` (its values the start) to the hysteresis loop and the
    stick and slip durations per cycle of ``windows`` of ``rec`` (module docstring).

    Parameters
    ----------
    rec : Recording
        With bit speed [rad/s] and torque on bit [N m] (and what ``predict`` needs: top speed,
        weight on bit).
    windows : (t0, t1) or list of them
        [s], disjoint.
    stick_speed : float
        Stick band [rad/s].
    bins : int
        Bit-speed bins of each loop branch.
    predict : callable, optional
        ``(rig, rec, (t0, t1)) -> {"t", "bit_speed", "torque"}`` (default
        :func:`~stickslip.identify.speed_driven.predict_window`).
    max_evaluations : int
        Most free-run sets.

    Raises
    ------
    InputError
        Without torque, for a window without complete cycles, fewer than 4 bins, or a bad
        stick speed.
    """
    import time

    from scipy.optimize import least_squares

    from ..paths import ParameterPath
    from .problem import apply_paths
    from .speed_driven import fit_windows, predict_window, window_statistics

    began = time.perf_counter()
    if rec.torque is None or rec.omega_l is None:
        raise InputError(f"{rec.source}: the loop fit needs the bit speed and the torque on "
                         "bit")
    if not (math.isfinite(stick_speed) and stick_speed > 0):
        raise InputError(f"stick speed {stick_speed!r} rad/s must be a positive number")
    if bins < 4:
        raise InputError(f"bins {bins} must be >= 4")
    spans = fit_windows(windows)
    predict = predict or predict_window
    targets: list[dict[str, Any]] = []
    for span in spans:
        part = rec.window(*span)
        t, w = np.asarray(part.t, float), np.asarray(part.omega_l, float)
        tq = np.asarray(part.torque, float)
        stats = window_statistics(t, w, tq, stick_speed=stick_speed)
        if not (math.isfinite(stats["period"]) and math.isfinite(stats["stick_time"])):
            raise InputError(f"window [{span[0]:g}, {span[1]:g}] s holds no complete "
                             "stick-slip cycle to fit")
        edges = np.linspace(stick_speed, float(np.percentile(w, 98)), bins + 1)
        targets.append({"t": t, "loop": loop_branches(w, tq, edges), "edges": edges,
                        "stats": stats, "scale": float(np.std(tq)) or 1.0})
    n_loop = sum(int(np.count_nonzero(np.isfinite(g["loop"]))) for g in targets)
    weight = math.sqrt(max(n_loop, 1)) if duration_weight is None else float(duration_weight)
    parsed = tuple(ParameterPath.on(rig, p) for p in free)
    x0 = np.array([float(path.get(rig)) for path in parsed])
    if not np.all(x0 > 0):
        raise InputError("the loop fit starts from positive values of every free path (got "
                         + ", ".join(f"{p}={v:g}" for p, v in zip(free, x0, strict=True))
                         + ")")
    evaluations = [0]

    def run(z: NDArray[np.float64]
            ) -> tuple[list[NDArray[np.float64]], list[dict[str, float]]] | None:
        try:
            candidate = apply_paths(rig, parsed, z * x0)
            loops, stats = [], []
            for span, g in zip(spans, targets, strict=True):
                out = predict(candidate, rec, span)
                loops.append(loop_branches(out["bit_speed"], out["torque"], g["edges"]))
                stats.append(window_statistics(out["t"], out["bit_speed"], out["torque"],
                                               stick_speed=stick_speed))
        except (ParameterError, StickslipError):
            return None
        return loops, stats

    def residual(z: NDArray[np.float64]) -> NDArray[np.float64]:
        evaluations[0] += 1
        result = run(z)
        parts = []
        for k, g in enumerate(targets):
            measured = g["loop"]
            mask = np.isfinite(measured)
            if result is None:
                parts.append(np.full(int(mask.sum()) + 2, 10.0))
                continue
            loop, stats = result[0][k], result[1][k]
            diff = (loop[mask] - measured[mask]) / g["scale"]
            parts.append(np.where(np.isfinite(diff), diff, 1.0))
            m = g["stats"]
            stick = stats["stick_time"] if math.isfinite(stats["stick_time"]) else 0.0
            period = stats["period"] if math.isfinite(stats["period"]) else 2 * m["period"]
            parts.append(weight * np.array([stick - m["stick_time"],
                                            (period - stick) - (m["period"] - m["stick_time"])])
                         / m["period"])
        return np.concatenate(parts)

    sol = least_squares(residual, np.ones(x0.size), bounds=(1e-3, np.inf), method="trf",
                        x_scale="jac", diff_step=DIFF_STEP, max_nfev=max_evaluations)
    fitted = apply_paths(rig, parsed, sol.x * x0)
    dof = max(sol.fun.size - x0.size, 1)
    s2 = 2.0 * float(sol.cost) / dof
    try:
        cov = np.linalg.pinv(sol.jac.T @ sol.jac) * s2
        se = np.sqrt(np.maximum(np.diag(cov), 0.0)) * np.abs(x0)
    except np.linalg.LinAlgError:
        se = np.full(x0.size, math.inf)
    final = run(sol.x)
    predicted = tuple(final[0]) if final is not None else tuple(
        np.full_like(g["loop"], np.nan) for g in targets)
    return LoopFit(fitted, {p: float(v) for p, v in zip(free, sol.x * x0, strict=True)},
                   {p: float(e) for p, e in zip(free, se, strict=True)}, tuple(spans),
                   float(sol.cost), int(sol.fun.size), evaluations[0],
                   tuple(g["loop"] for g in targets), predicted, targets[0]["edges"],
                   time.perf_counter() - began)


__all__ = ["LoopFit", "fit_loop", "loop_branches"]
