"""Stability of a recording's statistics under the choice of the analysis window.

Cycle count, period and stick fraction should not depend on which stretch of a steady record
is analysed (issue 8); :func:`stability_over_windows` analyses several windows and reports the
per-window values with their mean, sample standard deviation and relative scatter.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._io import to_jsonable
from .._result import ResultBase
from ..errors import InputError
from ..vocabulary import Regime
from ._samples import FloatArray, as_samples, nanmean, nanstd
from .record import RecordAnalysis, analyze_record

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure


@dataclass(frozen=True, eq=False)
class WindowStability(ResultBase):
    """Statistics of one recording over several analysis windows, with their scatter.

    Attributes
    ----------
    windows : tuple of (float, float)
        The windows [s].
    analyses : tuple of RecordAnalysis
    classes : tuple of Regime
        The regime found in each window.
    cycle_rate : array
        Per window: complete cycles per second of the window after its transient cut,
        ``n_cycles / (t1 - transient_cut)`` [1/s]. It differs from 1 / period by the partial
        cycle at the end of the window, so its scatter shows whether the count, not only
        the period, is stable.
    period, stick_fraction, peak_speed, mean_local_max : array
        Per window: period [s], stick fraction, peak speed and mean local maximum [rad/s].
    """

    windows: tuple[tuple[float, float], ...]
    analyses: tuple[RecordAnalysis, ...]
    classes: tuple[Regime, ...]
    cycle_rate: FloatArray
    period: FloatArray
    stick_fraction: FloatArray
    peak_speed: FloatArray
    mean_local_max: FloatArray

    QUANTITIES = ("cycle_rate", "period", "stick_fraction", "peak_speed", "mean_local_max")
    #: unit of each quantity ("" for a fraction)
    UNITS = {"cycle_rate": "1/s", "period": "s", "stick_fraction": "", "peak_speed": "rad/s",
             "mean_local_max": "rad/s"}

    @property
    def consistent_class(self) -> bool:
        """The same regime in every window."""
        return len(set(self.classes)) == 1

    def mean(self, name: str) -> float:
        """Mean of a quantity over the windows (NaN values left out)."""
        return nanmean(getattr(self, name))

    def std(self, name: str) -> float:
        """Sample standard deviation over the windows (ddof = 1)."""
        return nanstd(getattr(self, name))

    def relative_scatter(self, name: str) -> float:
        """``std / |mean|`` over the windows."""
        mean = self.mean(name)
        return self.std(name) / abs(mean) if mean else math.nan

    def to_dict(self) -> dict[str, Any]:
        regimes = [r.value for r in self.classes]
        data: dict[str, Any] = {"windows": [list(w) for w in self.windows],
                                "classes": regimes, "regimes": regimes,
                                "consistent_class": self.consistent_class}
        for name in self.QUANTITIES:
            data[name] = {"values": getattr(self, name), "mean": self.mean(name),
                          "std": self.std(name), "relative_scatter": self.relative_scatter(name)}
        return dict(to_jsonable(data))

    def to_dataframe(self) -> pd.DataFrame:
        """One row per window: its span [s], regime, the quantities and the cycle count."""
        import pandas as pd

        frame = pd.DataFrame({"t0": [w[0] for w in self.windows],
                              "t1": [w[1] for w in self.windows],
                              "class": [r.value for r in self.classes]})
        for name in self.QUANTITIES:
            frame[name] = getattr(self, name)
        frame["n_cycles"] = [a.n_cycles for a in self.analyses]
        frame["regime"] = frame["class"]
        return frame

    def summary(self) -> str:
        """A few readable lines: the regimes, and each quantity's mean and scatter."""
        regimes = sorted(set(r.value for r in self.classes))
        lines = [f"{len(self.windows)} windows: " + (f"all {regimes[0]}" if
                 self.consistent_class else "regimes " + ", ".join(regimes))]
        for name in self.QUANTITIES:
            unit = f" {self.UNITS[name]}" if self.UNITS[name] else ""
            lines.append(f"  {name:15s} {self.mean(name):.4g} +- {self.std(name):.2g}{unit} "
                         f"({100 * self.relative_scatter(name):.1f} %)")
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None) -> Figure:
        """Per-window values of each quantity with their mean and spread (see
        :func:`stickslip.plots.experiment.plot_window_stability`)."""
        from ..plots.experiment import plot_window_stability

        return plot_window_stability(self, path)


def stability_over_windows(t: ArrayLike, omega: ArrayLike,
                           windows: int | Sequence[tuple[float, float]],
                           **kwargs: Any) -> WindowStability:
    """Run :func:`~stickslip.experiment.analyze_record` on several windows of one recording.

    Parameters
    ----------
    t, omega : arrays (n,)
        Times [s] and speeds [rad/s] as for :func:`~stickslip.experiment.analyze_record`.
    windows : int or sequence of (t0, t1)
        Windows [s], or a number of equal consecutive windows covering the record.
    **kwargs
        Passed to :func:`~stickslip.experiment.analyze_record` (``torque``, ``transient``,
        ``stick_threshold``, ``options``; not ``window``).

    Returns
    -------
    WindowStability
    """
    if "window" in kwargs:
        raise InputError("stability_over_windows takes windows, not window")
    t_arr = as_samples("t", t)
    if isinstance(windows, int | np.integer):
        if windows < 1 or t_arr.size < 2:
            raise InputError(f"windows = {windows!r} must be a positive number of windows")
        edges = np.linspace(t_arr[0], t_arr[-1], int(windows) + 1)
        spans = tuple((float(a), float(b)) for a, b in zip(edges[:-1], edges[1:], strict=True))
    else:
        spans = tuple((float(a), float(b)) for a, b in windows)
        if not spans:
            raise InputError("windows is empty")
    analyses = tuple(analyze_record(t_arr, omega, window=span, **kwargs) for span in spans)

    def column(name: str) -> FloatArray:
        return np.array([getattr(a, name) for a in analyses], dtype=float)

    rate = np.array([a.n_cycles / (a.window[1] - a.transient_cut)
                     if a.window[1] > a.transient_cut else math.nan for a in analyses])
    return WindowStability(windows=spans, analyses=analyses,
                           classes=tuple(a.regime for a in analyses),
                           cycle_rate=rate, period=column("period"),
                           stick_fraction=column("stick_fraction"),
                           peak_speed=column("peak_speed"),
                           mean_local_max=column("mean_local_max"))
