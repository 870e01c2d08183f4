"""The stability of estimates across disjoint windows of one recording, as z-scores (issue 33).

A model that describes a recording gives estimates that agree from one window to the next
within their standard errors; estimates that drift by several standard errors say the model
misses something the windows differ in (or that the errors are too small). Given the
estimates x_i and standard errors s_i of one parameter from n disjoint windows (independent
fits), the weighted mean x_bar = sum(x_i / s_i^2) / sum(1 / s_i^2) and

    z_i = (x_i - x_bar) / sqrt(s_i^2 - 1 / sum(1 / s_j^2))

(the variance of x_i - x_bar when every x_i is an unbiased estimate of one value with its
stated error) are N(0, 1), and chi2 = sum((x_i - x_bar)^2 / s_i^2) has n - 1 degrees of
freedom. :func:`window_stability` fits the windows and reports both.

Units: those of the parameters (SI with radians).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._result import ResultBase
from ..errors import InputError


def stability_scores(estimates: Sequence[float], errors: Sequence[float]) -> dict[str, Any]:
    """The z-scores of independent estimates of one value about their weighted mean (module
    docstring): ``mean``, ``mean_se``, ``z`` (one per estimate), ``chi2``, ``dof`` and
    ``p_value`` (of chi2 with n - 1 degrees of freedom).

    Raises
    ------
    InputError
        For fewer than two estimates, lengths that differ, or an error that is not a positive
        finite number.
    """
    from scipy.stats import chi2 as chi2_dist

    x = np.asarray(estimates, dtype=float)
    s = np.asarray(errors, dtype=float)
    if x.shape != s.shape or x.ndim != 1 or x.size < 2:
        raise InputError("the stability across windows needs at least two estimates, each "
                         "with its standard error")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(s)) and np.all(s > 0)):
        raise InputError("every estimate must be finite and every standard error a positive "
                         f"finite number (errors {s.tolist()})")
    w = 1.0 / s**2
    mean = float(np.sum(w * x) / np.sum(w))
    mean_var = 1.0 / float(np.sum(w))
    z = (x - mean) / np.sqrt(np.maximum(s**2 - mean_var, 1e-300))
    chi2 = float(np.sum(w * (x - mean) ** 2))
    dof = x.size - 1
    return {"mean": mean, "mean_se": math.sqrt(mean_var), "z": z.tolist(), "chi2": chi2,
            "dof": dof, "p_value": float(chi2_dist.sf(chi2, dof))}


@dataclass(frozen=True, eq=False)
class WindowStability(ResultBase):
    """Independent fits of one model to disjoint windows, and the z-scores of their estimates
    (module docstring).

    Attributes
    ----------
    windows : tuple of (t0, t1)
        [s].
    estimates, standard_errors : dict
        By parameter path, one value per window (SI units).
    scores : dict
        By parameter path, :func:`stability_scores`.
    fits : tuple
        The fits (:class:`~stickslip.identify.speed_driven.SpeedDrivenFit`), in window order.
    """

    windows: tuple[tuple[float, float], ...]
    estimates: dict[str, list[float]]
    standard_errors: dict[str, list[float]]
    scores: dict[str, dict[str, Any]]
    fits: tuple[Any, ...] = ()

    @property
    def max_abs_z(self) -> float:
        """The largest |z| over parameters and windows."""
        return max(max(abs(v) for v in s["z"]) for s in self.scores.values())

    def to_dict(self) -> dict[str, Any]:
        return {"windows": [list(w) for w in self.windows],
                "estimates": {k: list(v) for k, v in self.estimates.items()},
                "standard_errors": {k: list(v) for k, v in self.standard_errors.items()},
                "scores": {k: dict(v) for k, v in self.scores.items()}}

    def summary(self) -> str:
        head = "".join(f"{f'[{a:g}, {b:g}]':>12}" for a, b in self.windows)
        lines = [f"estimates on {len(self.windows)} disjoint windows, z about their weighted "
                 "mean", f"  {'parameter':<24}{'mean':>12}{'chi2/dof':>10}{'p':>8}  z:" + head]
        for path, s in self.scores.items():
            zs = "".join(f"{v:>+12.2f}" for v in s["z"])
            lines.append(f"  {path:<24}{s['mean']:>12.5g}{s['chi2'] / s['dof']:>10.2f}"
                         f"{s['p_value']:>8.3f}    {zs}")
        return "\n".join(lines)

    def plot(self, path: Any = None) -> Any:
        """z-score of every parameter (one row each) per window, with the +-2 band."""
        from ..plots._common import new_figure, save_figure

        fig, ax = new_figure(figsize=(7.0, 0.5 + 0.45 * len(self.scores)))
        ax.axvspan(-2, 2, color="0.9")
        for row, s in enumerate(self.scores.values()):
            ax.plot(s["z"], [row] * len(s["z"]), "o", color="tab:red", ms=4)
        ax.set_yticks(range(len(self.scores)), list(self.scores), fontsize=8)
        ax.set_xlabel("z about the weighted mean of the windows")
        fig.tight_layout()
        return save_figure(fig, path)


def window_stability(rec: Any, rig: Any, free: Sequence[str],
                     windows: Sequence[Sequence[float]], *, known: dict[Any, Any] | None = None,
                     **fit_options: Any) -> WindowStability:
    """Fit ``rig`` (its ``free`` paths) to each of ``windows`` of ``rec`` on its own
    (:func:`~stickslip.identify.speed_driven.identify_speed_driven`, with ``fit_options``:
    ``stick_speed``, ``options``, ``friction_from_torque``, ``fixed``) and score the estimates'
    stability (module docstring). The windows must be disjoint: the z-scores assume
    independent estimates. ``known`` maps windows (t0, t1) already fitted (with the same
    model and options) to their fits, which are used instead of fitting again.

    Raises
    ------
    InputError
        For fewer than two windows or windows that overlap.
    """
    from .speed_driven import fit_windows, identify_speed_driven

    spans = fit_windows(list(windows))  # checks that they are disjoint
    if len(spans) < 2:
        raise InputError("the stability across windows needs at least two disjoint windows")
    known = {(float(a), float(b)): f for (a, b), f in (known or {}).items()}
    fits = tuple(known[w] if w in known else
                 identify_speed_driven(rec, rig, list(free), window=w, **fit_options)
                 for w in spans)
    paths = list(fits[0].estimates)
    estimates = {p: [float(f.estimates[p]) for f in fits] for p in paths}
    errors = {p: [float(f.standard_errors[p]) for f in fits] for p in paths}
    scores = {p: stability_scores(estimates[p], errors[p]) for p in paths}
    return WindowStability(tuple(spans), estimates, errors, scores, fits)


__all__ = ["WindowStability", "stability_scores", "window_stability"]
