"""Analysis of one experimental steady-state recording: the lower-end (bit) speed at constant
input, optionally with the torque on the bit.

The rig's counterpart of :func:`stickslip.sweep.steady_state.settle`: the same classes
(``"sticking"``, ``"equilibrium"``, ``"stick_slip"``, ``"cycle"``, ``"unsettled"``) and the
same statistics (mean omega without vibration; mean and spread of the local maxima and of the
local minima with vibration, a stick phase counting as a minimum at 0; period; stick
fraction), computed from samples instead of from an exact trajectory. The steps, in order:

1. **Validation.** Time strictly increasing without gaps, all samples finite, equal lengths
   (:class:`~stickslip.errors.DataError` otherwise). ``window=(t0, t1)`` restricts the record.
2. **Noise level** ``sigma`` [rad/s]: the robust standard deviation of the second differences
   divided by sqrt(6) (for white noise ``var(x[i+1] - 2 x[i] + x[i-1]) = 6 sigma^2``; the
   signal's own curvature contributes ``omega'' dt^2``, negligible at rig sampling rates).
   A median is insensitive to the few samples that spikes and stick/slip corners touch. On
   low-pass filtered channels this underestimates the fluctuation seen during stick (the
   UFRJ bit speed: 0.01 rpm from the differences, readings wandering by +-3 rpm at rest),
   which is why the stick threshold has a relative floor (step 4).
3. **Outliers** (two-sided Hampel filter, :func:`hampel`): a sample is an outlier when it
   lies on the same side of, and more than ``outlier_sigmas`` scaled MADs (1.4826 MAD, the
   standard deviation for Gaussian data) away from, both the median of the ``h`` samples
   before it and that of the ``h`` samples after it. The MAD is floored at ``sigma`` and at
   ``outlier_rel`` (0.2 %) of the signal's 1..99 percentile range, so that quiet stretches
   do not turn tiny real wiggles into outliers. Neighbours of an outlier that deviate by
   more than half the threshold are added (the flanks of a spike several samples wide).
   Outliers are replaced by linear interpolation between the surrounding good samples and
   reported (count, indices, times, values). The test is scale-free for features wider than
   the window (smooth extrema, corners, cusps and peaks about h wide stay below 3.5 MADs,
   against the default 5; see :func:`hampel`).
4. **Stick phases.** The disc sticks while ``|omega| <= threshold``; a stick phase ends only
   when ``|omega|`` exceeds ``release_factor * threshold`` (hysteresis, so noise at the edge
   of the band does not split a phase), and its end time is the last crossing of the
   threshold itself. Threshold default: ``max(stick_sigmas * sigma, stick_rel * P)`` with
   ``P`` the 99.5th percentile of ``|omega|`` in the reference part (a robust peak speed);
   5 sigma makes a noise crossing unlikely (p = 6e-7 per sample for Gaussian noise); the
   relative floor (2 % of the peak) covers filtered channels whose readings at rest wander
   more than their sample-to-sample noise suggests. Phases shorter than ``min_stick`` are
   ignored. Boundary times are interpolated at the threshold, so each stick duration is
   overestimated by about ``threshold / |d omega/dt|`` at each end.
5. **Vibration and cycles.** The reference part (the last half of the window when
   ``transient="auto"``, else what follows the fixed cut) vibrates if its 2..98 percentile
   range exceeds ``min_amplitude`` (default ``max(10 sigma, 0.05 |median omega|)``: Gaussian
   noise alone spans 4.1 sigma). Cycles are delimited by upward crossings of the mid level
   (middle of the 2..98 percentile range) with a Schmitt trigger of half-width
   ``crossing_band`` times that range, so that ripples and noise do not create extra cycles;
   crossing times are interpolated at the mid level. Each cycle holds one high and one low
   excursion: its local maximum and minimum are refined by a least-squares parabola through
   the samples within 1 % of the cycle's period around the extreme sample (which averages
   noise instead of picking its largest excursion); the minimum of a cycle with a stick
   phase is 0 by convention.
6. **Transient** (``"auto"``): reference values of the cycle statistics (period, local
   maximum, local minimum) are the medians over the last half of the cycles, with tolerances
   ``max(transient_sigmas * IQR / 1.349, transient_tol * scale)`` (IQR over the last half,
   not the MAD, which collapses when cycles alternate between two shapes; scale: the
   period, or the amplitude for the extremes). The transient ends at the first cycle from
   which ``n_steady`` consecutive cycles all agree with the reference: the statistics of
   successive cycles have become stationary. Cycles after that which disagree are kept (they are the
   rig's scatter) and counted in ``irregular_cycles``. Without vibration the transient ends
   when the speed enters, for good, a band of ``max(threshold, 1.5 x the 1..99 percentile
   range)`` around the median of the reference part. No such run, too few cycles (fewer than
   ``min_cycles``) or less than a quarter of the window left: ``"unsettled"``; so is a
   vibration whose analysed cycles drift (the medians of their first and second halves
   differ by more than four standard errors and ``transient_tol``).
7. **Classes**: without vibration ``"sticking"`` when the median speed is within the stick
   band or within the residual fluctuation of zero, else ``"equilibrium"``; with vibration
   ``"stick_slip"`` when at least ``stick_cycle_fraction`` (half) of the complete cycles
   contain a stick phase (the rig's "sticks every cycle", tolerant of a rare cycle that
   misses the band), else ``"cycle"``.
8. **Friction curve** (with a torque): torque against speed in slip phases only, binned by
   speed with a median (and scaled MAD, count) per bin; see :class:`FrictionCurve` for what
   the torque on bit means and why stick phases are excluded.

Spreads are sample standard deviations (ddof = 1) over the complete cycles. Units: t [s],
omega [rad/s], torque [N m], inertia [kg m^2/rad].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._io import to_jsonable
from ..errors import DataError, InputError

if TYPE_CHECKING:
    import pandas as pd

#: the classes of :mod:`stickslip.sweep.steady_state` (kept equal by a test; not imported so
#: that analysing a recording loads no simulation code)
CLASSES = ("sticking", "equilibrium", "stick_slip", "cycle", "unsettled")
VIBRATING = ("stick_slip", "cycle")

_MAD_TO_SIGMA = 1.4826  # 1 / Phi^-1(3/4): scaled MAD = standard deviation for Gaussian data
_IQR_TO_SIGMA = 1.349  # interquartile range of a standard Gaussian
_MIN_SAMPLES = 20
#: smallest stick threshold [rad/s] (see analyze_record)
STICK_FLOOR = 1e-8
_CYCLE_COLUMNS = ("t_start", "period", "local_max", "t_max", "local_min", "t_min",
                  "stick_duration", "stick_fraction", "omega_mean", "steady")

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True)
class RecordOptions:
    """Tuning of :func:`analyze_record` (the defaults are justified in the module docstring).

    Attributes
    ----------
    outlier_window : float
        Half-width of the Hampel window [s] (at least 3 samples). It must exceed the width of
        the artefacts (UFRJ top-speed spikes: 5..9 ms) and stay well below the width of real
        features (a stick-slip peak: a tenth of a period).
    outlier_sigmas : float
        Hampel threshold in scaled MADs.
    outlier_rel : float
        Floor of the Hampel scale as a fraction of the 1..99 percentile range of the signal:
        in quiet stretches (a stick phase) the local MAD is tiny and real small vibrations
        narrower than the window (UFRJ bit at rest: 0.3 rpm wiggles, 45 ms period) would
        count as outliers; deviations below ``outlier_sigmas * outlier_rel`` of the range
        (1 %) are too small to matter for the statistics.
    noise : float or None
        Noise level [rad/s]; None estimates it from the second differences.
    stick_sigmas : float
        Default stick threshold in noise levels.
    stick_rel : float
        Relative floor of the default stick threshold (fraction of the robust peak speed).
    release_factor : float
        A stick phase ends when |omega| exceeds ``release_factor`` times the threshold (> 1).
    edge_fit : float
        Stick-phase edges are refined by extrapolating the slip-side samples with
        ``threshold < |omega| <= edge_fit * threshold`` to zero speed (0: edges at the
        threshold crossings; see :func:`stick_phases`).
    min_stick : float or None
        Shortest stick phase [s]; None means three sample intervals.
    min_amplitude : float or None
        2..98 percentile range [rad/s] above which the record vibrates; None for
        ``max(10 sigma, 0.05 |median omega|)``.
    crossing_band : float
        Half-width of the Schmitt trigger around the mid level, fraction of the range.
    extremum_fit : float
        Half-width of the parabola fit around an extremum, fraction of the cycle's period.
    min_cycles : int
        Fewest complete steady cycles for a verdict on a vibration.
    n_steady : int
        Consecutive agreeing cycles that end the transient.
    transient_sigmas, transient_tol : float
        Tolerances of the stationarity test (scaled MADs; fraction of period/amplitude).
    stick_cycle_fraction : float
        Fraction of the cycles with a stick phase above which a vibration is stick-slip.
    friction_bins : int
        Speed bins of the friction curve.
    friction_min_count : int
        Fewest samples in a reported bin.
    """

    outlier_window: float = 0.025
    outlier_sigmas: float = 5.0
    outlier_rel: float = 0.002
    noise: float | None = None
    stick_sigmas: float = 5.0
    stick_rel: float = 0.02
    release_factor: float = 1.5
    edge_fit: float = 4.0
    min_stick: float | None = None
    min_amplitude: float | None = None
    crossing_band: float = 0.1
    extremum_fit: float = 0.01
    min_cycles: int = 3
    n_steady: int = 3
    transient_sigmas: float = 4.0
    transient_tol: float = 0.02
    stick_cycle_fraction: float = 0.5
    friction_bins: int = 20
    friction_min_count: int = 10

    def __post_init__(self) -> None:
        positive = {"outlier_window": self.outlier_window, "outlier_sigmas": self.outlier_sigmas,
                    "stick_sigmas": self.stick_sigmas, "transient_sigmas": self.transient_sigmas}
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"RecordOptions.{name} = {value!r} must be finite and > 0")
        fractions = {"outlier_rel": self.outlier_rel, "stick_rel": self.stick_rel,
                     "crossing_band": self.crossing_band, "extremum_fit": self.extremum_fit,
                     "transient_tol": self.transient_tol}
        for name, value in fractions.items():
            if not 0 <= value < 0.5:
                raise InputError(f"RecordOptions.{name} = {value!r} must be in [0, 0.5)")
        if not 0 < self.stick_cycle_fraction <= 1:
            raise InputError(f"RecordOptions.stick_cycle_fraction = {self.stick_cycle_fraction!r}"
                             " must be in (0, 1]")
        if not self.release_factor > 1:
            raise InputError(f"RecordOptions.release_factor = {self.release_factor!r} must be > 1")
        for name in ("noise", "min_stick", "min_amplitude"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise InputError(f"RecordOptions.{name} = {value!r} must be None or >= 0")
        if not (self.min_cycles >= 1 and self.n_steady >= 1 and self.friction_bins >= 1
                and self.friction_min_count >= 1):
            raise InputError("RecordOptions.min_cycles, n_steady, friction_bins and "
                             "friction_min_count must be >= 1")


@dataclass(frozen=True, eq=False)
class OutlierReport:
    """Samples discarded as outliers (and replaced by interpolation).

    Attributes
    ----------
    indices : int array
        Sample indices into the arrays given to :func:`analyze_record`.
    times : array
        Their times [s].
    values : array
        The discarded readings (unit of the channel: rad/s or N m).
    replaced_by : array
        The interpolated values used instead.
    n_samples : int
        Samples examined.
    """

    indices: IntArray
    times: FloatArray
    values: FloatArray
    replaced_by: FloatArray
    n_samples: int

    @property
    def count(self) -> int:
        return int(self.indices.size)

    @property
    def fraction(self) -> float:
        return self.count / self.n_samples if self.n_samples else 0.0

    def events(self) -> list[tuple[float, float]]:
        """Runs of consecutive outliers as ``(t_first, t_last)`` [s] (one per spike)."""
        if not self.count:
            return []
        breaks = np.flatnonzero(np.diff(self.indices) > 1)
        first = np.concatenate([[0], breaks + 1])
        last = np.concatenate([breaks, [self.count - 1]])
        return [(float(self.times[a]), float(self.times[b])) for a, b in zip(first, last,
                                                                             strict=True)]

    def to_dict(self) -> dict[str, Any]:
        return {"count": self.count, "fraction": self.fraction, "n_events": len(self.events()),
                "indices": self.indices.tolist(), "times": self.times.tolist(),
                "values": self.values.tolist()}


@dataclass(frozen=True, eq=False)
class FrictionCurve:
    """Torque on bit against bit speed in the slip phases, binned by speed.

    Why slip phases only: while the bit sticks its speed is zero and the contact transmits
    whatever torque holds it (static friction is set-valued at zero speed), so stick samples
    would pile up a vertical line at omega = 0 that says nothing about the friction law
    beyond its upper end. That end, the largest torque held in a stick phase before the bit
    breaks free, is reported separately as the breakaway torque (during stick omega' = 0, so
    the reading is not disturbed by inertia there).

    What the torque on bit is: a torque sensor measures what passes through it. Mounted
    between the string and the bit, it reads the torque the string applies to the bit, which
    equals the friction (cutting) torque at the rock only when the inertia below the sensor is
    not accelerated: ``T_sensor = T_friction + J_below * d omega/dt``. In stick-slip the bit
    accelerates strongly, so the binned curve mixes friction with the inertial torque; the
    accelerating and decelerating samples then give different torques at the same speed (a
    hysteresis loop, the "hysteresis cycles" the UFRJ group calibrates on). The per-bin
    medians of both are reported; their difference is ``2 J_below omega'`` on average.
    Given ``bit_inertia`` (J_below), :func:`analyze_record` subtracts ``J_below omega'``
    (omega' by a central difference over the outlier window) before binning. The sign
    convention assumed is that the torque is positive when it drives the bit in the positive
    direction of rotation. If instead the sensor sits below the bit's inertia (at the
    cutter), it reads the friction torque directly and both branches agree. The normal force
    (weight on bit) varies during the cycle too; the curve is a torque-speed relation at that
    varying load, not a friction coefficient.

    Attributes
    ----------
    omega : array
        Bin centres [rad/s] (bins with at least ``friction_min_count`` samples).
    torque : array
        Median torque per bin [N m].
    spread : array
        Scaled MAD of the torque per bin [N m].
    count : int array
        Samples per bin.
    torque_accelerating, torque_decelerating : array
        Median torque of the samples with omega' > 0 and omega' < 0 [N m] (NaN if fewer than
        ``friction_min_count``).
    edges : array
        Edges of the reported bins [rad/s], shape (n, 2).
    breakaway : array
        Largest torque in each stick phase that ended inside the analysed part [N m].
    inertia_corrected : bool
        Whether ``bit_inertia * omega'`` was subtracted.
    n_samples : int
        Slip samples used.
    """

    omega: FloatArray
    torque: FloatArray
    spread: FloatArray
    count: IntArray
    torque_accelerating: FloatArray
    torque_decelerating: FloatArray
    edges: FloatArray
    breakaway: FloatArray
    inertia_corrected: bool
    n_samples: int

    @property
    def points(self) -> list[tuple[float, float]]:
        """``(omega [rad/s], torque [N m])`` per bin."""
        return [(float(w), float(q)) for w, q in zip(self.omega, self.torque, strict=True)]

    def to_list(self) -> list[dict[str, Any]]:
        return [{"omega": float(self.omega[i]), "torque": float(self.torque[i]),
                 "spread": float(self.spread[i]), "count": int(self.count[i]),
                 "torque_accelerating": float(self.torque_accelerating[i]),
                 "torque_decelerating": float(self.torque_decelerating[i])}
                for i in range(self.omega.size)]


@dataclass(frozen=True, eq=False)
class RecordAnalysis:
    """Steady-state statistics of one recording (see the module docstring for the method).

    Attributes
    ----------
    klass : str
        One of :data:`CLASSES` (``class`` in :meth:`to_dict`).
    message : str
        How the verdict was reached (or why none was).
    window : (float, float)
        Time span examined: first and last sample of the window [s].
    transient_cut : float
        Time [s] at which the analysed part starts (end of the discarded transient).
    t_end : float
        End of the analysed part [s] (the last complete cycle with vibration).
    n_cycles : int
        Complete cycles analysed.
    cycles_with_stick, irregular_cycles : int
        Cycles with a stick phase; cycles outside the stationarity tolerance after the cut.
    period, period_std : float
        Mean and scatter of the cycle durations [s] (NaN without vibration).
    stick_fraction, stick_fraction_std : float
        Stick time over analysed time, and the scatter of the per-cycle fractions.
    stick_durations : array
        Stick time in each complete cycle [s].
    omega_mean : float
        Mean speed over the analysed part [rad/s] (complete cycles with vibration).
    mean_local_max, std_local_max, mean_local_min, std_local_min : float
        Local maxima and minima of omega over the cycles [rad/s] (a stick phase counts as a
        minimum at 0; NaN without vibration).
    peak_speed : float
        Largest local maximum (largest sample without vibration) [rad/s].
    stick_threshold, noise : float
        Stick band and noise level used [rad/s].
    outliers : OutlierReport
        Discarded speed samples.
    torque_outliers : OutlierReport or None
    friction : FrictionCurve or None
    cycles : dict of arrays
        Per complete cycle of the window, the transient included: ``t_start`` (upward
        mid-level crossing) [s], ``period`` [s], ``local_max``, ``local_min`` [rad/s] and
        their times ``t_max``, ``t_min`` [s], ``stick_duration`` [s], ``stick_fraction``,
        ``omega_mean`` [rad/s], ``steady`` (analysed).
    stick_phases : array (n, 2)
        Start and end times [s] of the stick phases in the window.
    t, omega, omega_raw, torque : arrays
        The window's samples (omega cleaned of outliers, and as given) for plotting.
    """

    klass: str
    message: str
    window: tuple[float, float]
    transient_cut: float
    t_end: float
    n_cycles: int
    cycles_with_stick: int
    irregular_cycles: int
    period: float
    period_std: float
    stick_fraction: float
    stick_fraction_std: float
    stick_durations: FloatArray
    omega_mean: float
    mean_local_max: float
    std_local_max: float
    mean_local_min: float
    std_local_min: float
    peak_speed: float
    stick_threshold: float
    noise: float
    outliers: OutlierReport
    torque_outliers: OutlierReport | None
    friction: FrictionCurve | None
    cycles: dict[str, NDArray[Any]] = field(repr=False)
    stick_phases: FloatArray = field(repr=False)
    t: FloatArray = field(repr=False)
    omega: FloatArray = field(repr=False)
    omega_raw: FloatArray = field(repr=False)
    torque: FloatArray | None = field(repr=False, default=None)

    @property
    def vibrating(self) -> bool:
        return self.klass in VIBRATING

    @property
    def friction_curve(self) -> list[tuple[float, float]]:
        """``(omega [rad/s], torque [N m])`` points (empty without a torque signal)."""
        return self.friction.points if self.friction is not None else []

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (NaN as None, arrays as lists)."""
        data: dict[str, Any] = {
            "class": self.klass, "message": self.message, "window": list(self.window),
            "transient_cut": self.transient_cut, "t_end": self.t_end,
            "n_cycles": self.n_cycles, "cycles_with_stick": self.cycles_with_stick,
            "irregular_cycles": self.irregular_cycles,
            "period": self.period, "period_std": self.period_std,
            "stick_fraction": self.stick_fraction, "stick_fraction_std": self.stick_fraction_std,
            "stick_durations": self.stick_durations, "omega_mean": self.omega_mean,
            "mean_local_max": self.mean_local_max, "std_local_max": self.std_local_max,
            "mean_local_min": self.mean_local_min, "std_local_min": self.std_local_min,
            "peak_speed": self.peak_speed, "stick_threshold": self.stick_threshold,
            "noise": self.noise, "outliers": self.outliers.to_dict(),
            "units": {"time": "s", "omega": "rad/s", "torque": "N m"},
        }
        if self.torque_outliers is not None:
            data["torque_outliers"] = self.torque_outliers.to_dict()
        if self.friction is not None:
            data["friction_curve"] = self.friction.to_list()
            data["breakaway_torque"] = self.friction.breakaway
            data["friction_inertia_corrected"] = self.friction.inertia_corrected
        return dict(to_jsonable(data))

    def to_dataframe(self) -> pd.DataFrame:
        """One row per complete cycle of the window (``steady`` marks the analysed ones)."""
        import pandas as pd

        return pd.DataFrame({name: self.cycles[name] for name in _CYCLE_COLUMNS})

    def summary(self) -> str:
        """A few readable lines."""
        lines = [f"class {self.klass}: {self.message}",
                 f"  window {self.window[0]:g} .. {self.window[1]:g} s, analysed "
                 f"{self.transient_cut:.4g} .. {self.t_end:.4g} s; {self.outliers.count} "
                 f"outlier samples ({len(self.outliers.events())} events) replaced"]
        if self.vibrating or self.n_cycles:
            lines.append(f"  {self.n_cycles} cycles ({self.cycles_with_stick} with stick), "
                         f"period {self.period:.4g} +- {self.period_std:.2g} s, stick fraction "
                         f"{self.stick_fraction:.3f} +- {self.stick_fraction_std:.3f}")
            lines.append(f"  local max {self.mean_local_max:.4g} +- {self.std_local_max:.2g} "
                         f"rad/s, local min {self.mean_local_min:.4g} +- "
                         f"{self.std_local_min:.2g} rad/s, peak {self.peak_speed:.4g} rad/s")
        lines.append(f"  mean speed {self.omega_mean:.4g} rad/s; stick band "
                     f"{self.stick_threshold:.3g} rad/s, noise {self.noise:.3g} rad/s")
        if self.friction is not None:
            lines.append(f"  friction curve: {self.friction.omega.size} bins from "
                         f"{self.friction.n_samples} slip samples; breakaway torque "
                         f"{_nanmean(self.friction.breakaway):.4g} N m")
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None) -> Any:
        """Speed against time (stick phases shaded, maxima/minima, outliers, transient cut)
        and, with a torque, the friction curve; saved to ``path`` if given. Returns the
        figure."""
        from ..plots._common import new_figure, save_figure

        with_friction = self.friction is not None and self.torque is not None
        fig, axes = new_figure(1, 2 if with_friction else 1,
                               figsize=(13, 4.5) if with_friction else (9, 4.5),
                               gridspec_kw={"width_ratios": [2, 1]} if with_friction else None,
                               squeeze=False)
        ax = axes[0, 0]
        ax.plot(self.t, self.omega, color="tab:blue", lw=0.7, label=r"$\omega$ (cleaned)")
        for i, (a, b) in enumerate(self.stick_phases):
            ax.axvspan(a, b, color="0.8", lw=0, label="stick" if i == 0 else None)
        label: str | None = "not analysed (transient, partial cycle)"
        for a, b in ((self.window[0], self.transient_cut), (self.t_end, self.window[1])):
            if b > a:
                ax.axvspan(a, b, color="tab:orange", alpha=0.12, lw=0, label=label)
                label = None
        cyc = self.cycles
        if cyc["t_start"].size:
            steady = cyc["steady"].astype(bool)
            ax.plot(cyc["t_max"][steady], cyc["local_max"][steady], "^", color="k", ms=4,
                    ls="none", label="local max")
            ax.plot(cyc["t_min"][steady], cyc["local_min"][steady], "v", color="k", ms=4,
                    mfc="none", ls="none", label="local min (stick: 0)")
        if self.outliers.count:
            ax.plot(self.outliers.times, self.outliers.values, "x", color="tab:red", ms=4,
                    ls="none", label=f"outliers ({self.outliers.count})")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(r"$\omega$ [rad/s]")
        ax.set_title(f"{self.klass}: {self.n_cycles} cycles, period {self.period:.3g} s, "
                     f"stick fraction {self.stick_fraction:.2f}", fontsize=10)
        ax.legend(fontsize=7, loc="upper right")
        if with_friction and self.friction is not None and self.torque is not None:
            axf = axes[0, 1]
            fc = self.friction
            axf.plot(self.omega, self.torque, ",", color="0.7",
                     label=r"all samples (stick: $\omega \approx 0$)")
            axf.errorbar(fc.omega, fc.torque, yerr=fc.spread, fmt="o-", ms=3, color="k",
                         lw=1, label="slip median $\\pm$ MAD")
            axf.plot(fc.omega, fc.torque_accelerating, "--", color="tab:red", lw=0.8,
                     label=r"$\dot\omega > 0$")
            axf.plot(fc.omega, fc.torque_decelerating, "--", color="tab:green", lw=0.8,
                     label=r"$\dot\omega < 0$")
            axf.set_xlabel(r"$\omega$ [rad/s]")
            axf.set_ylabel("torque [N m]")
            axf.set_title("friction curve (slip phases)", fontsize=10)
            axf.legend(fontsize=7)
        fig.tight_layout()
        return save_figure(fig, path)


@dataclass(frozen=True, eq=False)
class WindowStability:
    """Statistics of one recording over several analysis windows, with their scatter.

    Attributes
    ----------
    windows : tuple of (float, float)
        The windows [s].
    analyses : tuple of RecordAnalysis
    classes : tuple of str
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
    classes: tuple[str, ...]
    cycle_rate: FloatArray
    period: FloatArray
    stick_fraction: FloatArray
    peak_speed: FloatArray
    mean_local_max: FloatArray

    QUANTITIES = ("cycle_rate", "period", "stick_fraction", "peak_speed", "mean_local_max")

    @property
    def consistent_class(self) -> bool:
        return len(set(self.classes)) == 1

    def mean(self, name: str) -> float:
        return _nanmean(getattr(self, name))

    def std(self, name: str) -> float:
        """Sample standard deviation over the windows (ddof = 1)."""
        return _nanstd(getattr(self, name))

    def relative_scatter(self, name: str) -> float:
        """``std / |mean|`` over the windows."""
        mean = self.mean(name)
        return self.std(name) / abs(mean) if mean else math.nan

    def to_dict(self) -> dict[str, Any]:
        data: dict[str, Any] = {"windows": [list(w) for w in self.windows],
                                "classes": list(self.classes),
                                "consistent_class": self.consistent_class}
        for name in self.QUANTITIES:
            data[name] = {"values": getattr(self, name), "mean": self.mean(name),
                          "std": self.std(name), "relative_scatter": self.relative_scatter(name)}
        return dict(to_jsonable(data))

    def to_dataframe(self) -> pd.DataFrame:
        import pandas as pd

        frame = pd.DataFrame({"t0": [w[0] for w in self.windows],
                              "t1": [w[1] for w in self.windows], "class": list(self.classes)})
        for name in self.QUANTITIES:
            frame[name] = getattr(self, name)
        frame["n_cycles"] = [a.n_cycles for a in self.analyses]
        return frame


# ---------------------------------------------------------------------------------------------
# public functions


def analyze_record(t: ArrayLike, omega: ArrayLike, *, torque: ArrayLike | None = None,
                   window: tuple[float, float] | None = None,
                   transient: str | float = "auto", stick_threshold: float | None = None,
                   bit_inertia: float | None = None,
                   options: RecordOptions = RecordOptions()) -> RecordAnalysis:
    """Classify and summarise one steady-state recording at constant input.

    Parameters
    ----------
    t : array (n,)
        Sample times [s], strictly increasing, without gaps of more than 10 sample intervals.
    omega : array (n,)
        Lower-end (bit) angular speed [rad/s] (convert rpm with ``2 pi / 60``), positive in
        the driven direction (negate it otherwise: a stick phase is taken as a minimum).
    torque : array (n,), optional
        Torque on bit [N m]; gives the friction curve.
    window : (t0, t1), optional
        Restrict the analysis to ``t0 <= t <= t1`` [s].
    transient : "auto" or float
        ``"auto"`` detects the end of the initial transient (module docstring, step 6); a
        number discards that many seconds from the start of the window (0: none).
    stick_threshold : float, optional
        Stick band [rad/s]; default from the noise level (step 4).
    bit_inertia : float, optional
        Inertia below the torque sensor [kg m^2/rad]; subtracts ``bit_inertia * omega'``
        from the torque before binning (see :class:`FrictionCurve`).
    options : RecordOptions

    Returns
    -------
    RecordAnalysis

    Raises
    ------
    DataError
        Mismatched lengths, non-finite samples, time not strictly increasing or with gaps,
        too few samples (in the window).
    InputError
        Invalid window, transient, threshold or inertia.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0.0, 10.0, 1e-3)
    >>> phase = t % 1.0                     # 1 s cycles: stuck 0.4 s, then a 0.6 s pulse
    >>> w = np.where(phase < 0.4, 0.0, 5.0 * np.sin(np.pi * (phase - 0.4) / 0.6) ** 2)
    >>> r = analyze_record(t, w)
    >>> r.klass, round(r.period, 3), round(r.peak_speed, 2)
    ('stick_slip', 1.0, 5.0)
    """
    t_all, w_all = _as_samples("t", t), _as_samples("omega", omega)
    n_all = t_all.size
    if w_all.size != n_all:
        raise DataError(f"t and omega differ in length: {n_all} and {w_all.size} samples")
    q_all = None
    if torque is not None:
        q_all = _as_samples("torque", torque)
        if q_all.size != n_all:
            raise DataError(f"torque has {q_all.size} samples, t and omega {n_all}")
    _check_time(t_all)
    start, stop = _window_slice(t_all, window)
    tw, w_raw = t_all[start:stop], w_all[start:stop]
    dt = float(np.median(np.diff(tw))) if tw.size > 1 else math.nan
    h = max(3, int(round(options.outlier_window / dt))) if tw.size > 1 else 3
    if tw.size < max(_MIN_SAMPLES, 4 * h + 2):
        raise DataError(f"too short a record: {tw.size} samples in the analysis window "
                        f"{tw[0] if tw.size else math.nan:g} .. "
                        f"{tw[-1] if tw.size else math.nan:g} s, need at least "
                        f"{max(_MIN_SAMPLES, 4 * h + 2)} (four outlier windows)")
    cut_request = _transient_request(transient)
    if stick_threshold is not None and not (math.isfinite(stick_threshold)
                                            and stick_threshold > 0):
        raise InputError(f"stick_threshold = {stick_threshold!r} rad/s must be finite and > 0")
    if bit_inertia is not None:
        if not (math.isfinite(bit_inertia) and bit_inertia >= 0):
            raise InputError(f"bit_inertia = {bit_inertia!r} kg m^2/rad must be finite, >= 0")
        if q_all is None:
            raise InputError("bit_inertia needs a torque signal")

    # noise, outliers
    sigma = options.noise if options.noise is not None else noise_level(w_raw)
    mask = hampel(w_raw, h, options.outlier_sigmas, floor=_outlier_floor(w_raw, sigma, options))
    w = _replace(tw, w_raw, mask)
    outliers = _report(tw, w_raw, w, mask, start)

    # reference part: where the steady behaviour is expected
    i_ref = _ref_start(tw, cut_request)
    if tw.size - i_ref < max(_MIN_SAMPLES, 2 * h + 1):
        raise DataError(f"too short a record after the transient cut of {cut_request} s: "
                        f"{tw.size - i_ref} samples left")
    ref = w[i_ref:]
    if stick_threshold is None:
        thr = max(options.stick_sigmas * sigma,
                  options.stick_rel * float(np.percentile(np.abs(ref), 99.5)))
        # an absolute floor: a noiseless record at rest still carries the round-off of a
        # derivative of large angles (1e-10 rad/s measured at 2000 rad); nothing that turns
        # slower than 1e-8 rad/s is moving for this analysis
        thr = max(thr, STICK_FLOOR)
    else:
        thr = float(stick_threshold)
    min_stick = options.min_stick if options.min_stick is not None else 3 * dt
    phases = stick_phases(tw, w, thr, release_factor=options.release_factor,
                          min_duration=min_stick, edge_fit=options.edge_fit)

    lo, hi = (float(v) for v in np.percentile(ref, [2, 98]))
    median_ref = float(np.median(ref))
    min_amp = (options.min_amplitude if options.min_amplitude is not None
               else max(10 * sigma, 0.05 * abs(median_ref)))
    vibrating = hi - lo > min_amp
    ctx = _Context(t=tw, w=w, w_raw=w_raw, phases=phases, thr=thr, sigma=sigma,
                   outliers=outliers, options=options, i_ref=i_ref, auto=cut_request is None)
    if vibrating:
        result = _analyse_vibration(ctx, level=0.5 * (lo + hi),
                                    band=options.crossing_band * (hi - lo))
    else:
        result = _analyse_rest(ctx, median_ref=median_ref)
    if q_all is not None:
        result = _with_friction(result, q_all[start:stop], start, h, bit_inertia, options)
    return result


def stability_over_windows(t: ArrayLike, omega: ArrayLike,
                           windows: int | Sequence[tuple[float, float]],
                           **kwargs: Any) -> WindowStability:
    """Run :func:`analyze_record` on several windows of one recording.

    Issue 8 asks that cycle count, period and stick fraction be stable under the choice of
    analysis window and reported with their scatter; this gives the per-window values and
    their mean, sample standard deviation and relative scatter.

    Parameters
    ----------
    t, omega : arrays (n,)
        Times [s] and speeds [rad/s] as for :func:`analyze_record`.
    windows : int or sequence of (t0, t1)
        Windows [s], or a number of equal consecutive windows covering the record.
    **kwargs
        Passed to :func:`analyze_record` (``torque``, ``transient``, ``stick_threshold``,
        ``options``; not ``window``).

    Returns
    -------
    WindowStability
    """
    if "window" in kwargs:
        raise InputError("stability_over_windows takes windows, not window")
    t_arr = _as_samples("t", t)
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
                           classes=tuple(a.klass for a in analyses),
                           cycle_rate=rate, period=column("period"),
                           stick_fraction=column("stick_fraction"),
                           peak_speed=column("peak_speed"),
                           mean_local_max=column("mean_local_max"))


def noise_level(x: ArrayLike) -> float:
    """Robust white-noise level of a sampled signal: 1.4826 MAD of the second differences
    over sqrt(6) (same unit as x)."""
    arr = np.asarray(x, dtype=float)
    if arr.size < 3:
        return 0.0
    d2 = np.diff(arr, 2)
    return float(_MAD_TO_SIGMA * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6.0))


def hampel(x: ArrayLike, half_width: int, n_sigmas: float = 5.0, *,
           floor: float = 0.0, gap: int | None = None) -> NDArray[np.bool_]:
    """Outlier mask of a two-sided Hampel filter (module docstring, step 3).

    A sample is an outlier when it lies on the same side of, and more than ``n_sigmas``
    scaled MADs away from, both the median of the ``h`` samples before it and the median of
    the ``h`` samples after it (skipping ``gap`` samples next to it; the ends are reflected).
    Why not the classical centred window: it fails where an artefact coincides with a fast
    real change of the signal. On the UFRJ top speed at t = 34.61 s the drive speeds up from
    -5 to +70 rpm right where a -210 rpm spike sits; the centred window's MAD, inflated by
    that rise, puts the spike at 2.9 MADs, while either side alone is quiet and puts it
    above 20. Requiring the same sign on both sides keeps real steps, ramps and corners
    (which lie between the two sides' levels) from being flagged; skipping the nearest
    samples keeps a spike several samples wide out of its own reference windows.

    For noiseless shapes sampled with h = 25 (gap 3) the largest ratio is 1.8 at a smooth
    extremum or a corner (the reflected ends included), 3.4 at a square-root cusp and 3.1 at
    a Gaussian peak with a full width at half maximum of about h (0 at a step); peaks
    narrower than about h/2 are flagged: that is the resolution of the filter, so h must be
    small against the real features of the signal.

    Parameters
    ----------
    x : array (n,)
        Samples.
    half_width : int
        Samples h on each side.
    n_sigmas : float
        Threshold in scaled MADs (1.4826 MAD).
    floor : float
        Lower bound of the scaled MAD (unit of x), e.g. the noise level, so that exactly
        constant stretches do not flag rounding-level deviations.
    gap : int, optional
        Samples skipped next to each sample on either side; default ``h // 8``.

    Returns
    -------
    bool array (n,)
    """
    arr = np.asarray(x, dtype=float)
    n = arr.size
    h = int(half_width)
    skip = h // 8 if gap is None else int(gap)
    if h < 1 or skip < 0 or n < 2 * (h + skip) + 1:
        return np.zeros(n, dtype=bool)
    pad = h + skip
    padded = np.pad(arr, pad, mode="reflect")
    # median and scaled MAD of every run of h samples: padded[j:j+h], j = 0 .. n_runs - 1
    n_runs = n + 2 * pad - h + 1
    m_all = np.empty(n_runs)
    s_all = np.empty(n_runs)
    chunk = 65536  # bounds the (chunk, h) work array
    for a in range(0, n_runs, chunk):
        b = min(n_runs, a + chunk)
        view = np.lib.stride_tricks.sliding_window_view(padded[a:b + h - 1], h)
        m = np.median(view, axis=1)
        m_all[a:b] = m
        s_all[a:b] = _MAD_TO_SIGMA * np.median(np.abs(view - m[:, None]), axis=1)
    # a relative epsilon keeps exactly constant data (scale 0) from flagging rounding errors
    s_all = np.maximum(s_all, max(floor, 1e-12 * float(np.max(np.abs(arr))),
                                  np.finfo(float).tiny))
    # sample i sits at padded[i + pad]; its sides, samples i-skip-h .. i-skip-1 and
    # i+skip+1 .. i+skip+h, are the runs starting at padded index i and i + 2 skip + h + 1
    left = slice(0, n)
    right = slice(2 * skip + h + 1, 2 * skip + h + 1 + n)
    dev_l = (arr - m_all[left]) / s_all[left]
    dev_r = (arr - m_all[right]) / s_all[right]
    # same sign: outside both sides' levels (a spike), not between them (a step or a ramp)
    ratio = np.where(dev_l * dev_r > 0, np.minimum(np.abs(dev_l), np.abs(dev_r)), 0.0)
    mask = ratio > n_sigmas
    # grow each flagged run into its flanks (spikes several samples wide), up to h samples
    grow = ratio > 0.5 * n_sigmas
    for _ in range(h):
        near = np.zeros(n, dtype=bool)
        near[1:] |= mask[:-1]
        near[:-1] |= mask[1:]
        new = near & grow & ~mask
        if not new.any():
            break
        mask |= new
    return mask


def stick_phases(t: ArrayLike, omega: ArrayLike, threshold: float, *,
                 release_factor: float = 1.5, min_duration: float = 0.0,
                 edge_fit: float = 0.0) -> FloatArray:
    """Stick phases ``(t_start, t_end)`` [s] of a speed signal (module docstring, step 4).

    Edges at the threshold crossings overestimate each phase by the time the speed takes to
    cross the band, which is long where it leaves zero slowly: after break-away the string
    torque only just exceeds the static friction and the speed grows like (t - t0)^2
    (measured on the nominal rig at 0.75 V: stick fraction 0.617 at a 0.10 rad/s threshold
    against 0.571 exactly). With ``edge_fit > 1`` each edge is moved to the zero ``t0`` of the
    better (least squares in omega) of two local models through the adjacent slip-side
    samples with ``threshold < |omega| <= edge_fit * threshold``: ``|omega| = b |t - t0|``
    (a finite slope: the speed runs into the stick, or a friction law that drops at once)
    and ``|omega| = c (t - t0)^2`` (zero slope: a continuous Stribeck curve at break-away),
    each a straight-line fit to ``|omega|^(1/p)``, the second only if it lowers the squared
    error by more than 4 residual variances; used if ``t0`` lies between the crossing
    and the phase's other edge, at least 4 such samples exist and the refined phase keeps at
    least half the crossings' duration.

    Parameters
    ----------
    t, omega : arrays (n,)
        Times [s] and speeds [rad/s].
    threshold : float
        Stick band [rad/s].
    release_factor : float
        A phase ends when ``|omega| > release_factor * threshold``.
    min_duration : float
        Shorter phases are dropped [s].
    edge_fit : float
        Refine the edges (see above); 0 keeps the threshold crossings.

    Returns
    -------
    array (m, 2)
        Times interpolated at the threshold or refined (the record's ends where a phase is cut
        off).
    """
    tt = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(omega, dtype=float))
    inside = a <= threshold
    outside = a > release_factor * threshold
    # hysteresis: the state is set by the last decisive sample (inside or outside the release)
    decisive = inside | outside
    last = np.maximum.accumulate(np.where(decisive, np.arange(a.size), -1))
    state = np.where(last >= 0, inside[np.maximum(last, 0)], False)
    edges = np.diff(state.astype(np.int8), prepend=np.int8(0), append=np.int8(0))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1  # last stuck sample (may be a held one)
    out = []
    for i0, i1 in zip(starts, ends, strict=True):
        i1 = i0 + int(np.flatnonzero(inside[i0:i1 + 1])[-1])  # back to the last in-band sample
        t0 = tt[i0] if i0 == 0 else _cross(tt, a, int(i0) - 1, threshold)
        t1 = tt[i1] if i1 == a.size - 1 else _cross(tt, a, int(i1), threshold)
        if edge_fit > 1 and t1 > t0:
            f0 = _fitted_edge(tt, a, int(i0) - 1, -1, threshold, edge_fit, t0, t1) \
                if i0 > 0 else t0
            f1 = _fitted_edge(tt, a, int(i1) + 1, +1, threshold, edge_fit, t1, t0) \
                if i1 < a.size - 1 else t1
            # a short phase of a smoothed signal (a low-pass filtered tachometer approaches
            # zero tangentially) can extrapolate to nearly nothing: keep its crossings then
            if f1 - f0 >= 0.5 * (t1 - t0):
                t0, t1 = f0, f1
        if t1 - t0 >= min_duration and t1 > t0:
            out.append((t0, t1))
    return np.array(out, dtype=float).reshape(-1, 2)


def _fitted_edge(t: FloatArray, a: FloatArray, first: int, step: int, threshold: float,
                 factor: float, crossing: float, other: float) -> float:
    """Zero of a parabola through the slip-side samples next to a stick edge (see
    :func:`stick_phases`); ``first`` is the first slip sample, ``step`` the direction away
    from the phase. Returns ``crossing`` when the fit is not usable."""
    idx = []
    i = first
    while 0 <= i < a.size and threshold < a[i] <= factor * threshold:
        idx.append(i)
        i += step
    if len(idx) < 4:
        return crossing
    s = t[idx] - crossing
    y = a[idx]
    fits = {}
    for power in (1.0, 2.0):
        # |omega| = (beta (s - root))^power: a straight line through |omega|^(1/power)
        slope, intercept = np.polyfit(s, y ** (1.0 / power), 1)
        if slope == 0.0:
            return crossing
        root = -intercept / slope
        fits[power] = (root, float(np.sum((y - np.abs(slope * (s - root)) ** power) ** 2)))
    # the zero-slope model only on evidence: its squared error lower by more than 4 residual
    # variances (a 2-sigma likelihood-ratio test with one degree of freedom). On a few noisy
    # samples of a finite-slope edge it sometimes fits slightly better and puts the zero
    # 10 ms early (half-sine pulses at 1 kHz, 0.4 % noise); a 3-sigma test instead missed
    # quadratic edges of the rig at 0.75 V (stick fraction 0.589 against 0.571).
    variance = min(fits[1.0][1], fits[2.0][1]) / max(len(idx) - 2, 1)
    root = fits[2.0][0] if fits[1.0][1] - fits[2.0][1] > 4.0 * variance else fits[1.0][0]
    # on the stick side of the crossing, not beyond the phase's other edge
    if root * step > 0.0 or abs(root) >= abs(other - crossing):
        return crossing
    return crossing + root


# ---------------------------------------------------------------------------------------------
# the steps


@dataclass(frozen=True, eq=False)
class _Context:
    """What the class-specific steps share: the window's samples and the detections."""

    t: FloatArray
    w: FloatArray
    w_raw: FloatArray
    phases: FloatArray
    thr: float
    sigma: float
    outliers: OutlierReport
    options: RecordOptions
    i_ref: int
    auto: bool


def _analyse_vibration(ctx: _Context, *, level: float, band: float) -> RecordAnalysis:
    t, w, w_raw, phases = ctx.t, ctx.w, ctx.w_raw, ctx.phases
    thr, sigma, outliers, options = ctx.thr, ctx.sigma, ctx.outliers, ctx.options
    i_ref, auto = ctx.i_ref, ctx.auto
    cross_t, cross_i = _upward_crossings(t, w, level, band)
    cyc = _cycle_table(t, w, cross_t, cross_i, phases, options)
    n_all = cyc["t_start"].size
    window = (float(t[0]), float(t[-1]))
    steady = np.zeros(n_all, dtype=bool)
    first = None
    irregular = 0
    if auto:
        ok = _stationary_cycles(cyc, options) if n_all else steady
        run = np.convolve(ok.astype(int), np.ones(options.n_steady, dtype=int), mode="valid") \
            if n_all >= options.n_steady else np.zeros(0, dtype=int)
        hits = np.flatnonzero(run == options.n_steady)
        if hits.size:
            first = int(hits[0])
            irregular = int(np.sum(~ok[first:]))
    else:
        after = np.flatnonzero(cyc["t_start"] >= t[i_ref] - 1e-12 * max(1.0, abs(t[i_ref])))
        if after.size:
            first = int(after[0])
    if first is not None:
        steady[first:] = True
    n = int(steady.sum())
    drift = _drift(cyc, steady, options) if first is not None else None
    problem = None
    if drift is not None:
        problem = drift
    elif first is None and auto:
        problem = f"no run of {options.n_steady} consecutive cycles with stationary statistics"
    elif n < options.min_cycles:
        problem = f"only {n} complete cycles after the transient (need {options.min_cycles})"
    if first is None:
        # no stationary part: the statistics of every complete cycle, for what they are worth
        # (as the simulator reports maxima and minima of an unsettled run)
        steady[:] = True
        first = 0
        n = n_all
        irregular = 0
    cyc["steady"] = steady
    if n == 0:
        return _unsettled(t, w, w_raw, phases, thr, sigma, outliers, cyc, window,
                          float(t[i_ref]), f"vibration, but {problem or 'no complete cycle'}")
    sel = steady
    period = cyc["period"][sel]
    stick = cyc["stick_duration"][sel]
    frac = cyc["stick_fraction"][sel]
    maxima = cyc["local_max"][sel]
    minima = cyc["local_min"][sel]
    t0 = float(cyc["t_start"][first])
    t1 = float(cyc["t_start"][-1] + cyc["period"][-1])
    with_stick = int(np.sum(stick > 0))
    how = "auto-detected end of transient" if auto else "fixed transient cut"
    summary = (f"{n} complete cycles, {with_stick} with a stick phase ({how} at {t0:.4g} s"
               + (f"; {irregular} irregular cycles kept" if irregular else "") + ")")
    if problem is None:
        klass = "stick_slip" if with_stick >= options.stick_cycle_fraction * n else "cycle"
        message = summary
    else:
        klass = "unsettled"
        message = f"vibration, but {problem}; {summary}"
    return RecordAnalysis(
        klass=klass, message=message, window=window, transient_cut=t0, t_end=t1, n_cycles=n,
        cycles_with_stick=with_stick, irregular_cycles=irregular,
        period=float(period.mean()), period_std=_nanstd(period),
        stick_fraction=float(stick.sum() / period.sum()), stick_fraction_std=_nanstd(frac),
        stick_durations=stick, omega_mean=float(np.sum(cyc["omega_mean"][sel] * period)
                                                / period.sum()),
        mean_local_max=float(maxima.mean()), std_local_max=_nanstd(maxima),
        mean_local_min=float(minima.mean()), std_local_min=_nanstd(minima),
        peak_speed=float(maxima.max()), stick_threshold=thr, noise=sigma, outliers=outliers,
        torque_outliers=None, friction=None, cycles=cyc, stick_phases=phases, t=t, omega=w,
        omega_raw=w_raw)


def _analyse_rest(ctx: _Context, *, median_ref: float) -> RecordAnalysis:
    t, w, w_raw, phases = ctx.t, ctx.w, ctx.w_raw, ctx.phases
    thr, sigma, outliers, options = ctx.thr, ctx.sigma, ctx.outliers, ctx.options
    i_ref, auto = ctx.i_ref, ctx.auto
    window = (float(t[0]), float(t[-1]))
    cyc = _cycle_table(t, w, np.zeros(0), np.zeros(0, dtype=np.intp), phases, options)
    cyc["steady"] = np.zeros(0, dtype=bool)
    ref = w[i_ref:]
    p1, p99 = np.percentile(ref, [1, 99])
    spread = float(p99 - p1)
    i0 = i_ref
    if auto:
        band = max(thr, 1.5 * spread)
        out = np.flatnonzero(np.abs(w - median_ref) > band)
        i0 = int(out[-1]) + 1 if out.size else 0
        if i0 >= w.size or t[-1] - t[min(i0, w.size - 1)] < 0.25 * (t[-1] - t[0]):
            cut = float(t[min(i0, w.size - 1)])
            return _unsettled(t, w, w_raw, phases, thr, sigma, outliers, cyc, window, cut,
                              "no vibration, but the speed leaves the band around its final "
                              f"level ({median_ref:.4g} +- {band:.3g} rad/s) after "
                              f"{cut:.4g} s, within the last quarter of the window")
    seg_t, seg_w = t[i0:], w[i0:]
    duration = float(seg_t[-1] - seg_t[0])
    mean = float(_trapezoid(seg_w, seg_t) / duration) if duration > 0 else float(seg_w.mean())
    stuck = _overlap(phases, float(seg_t[0]), float(seg_t[-1]))
    at_rest = abs(median_ref) <= max(thr, spread)
    klass = "sticking" if at_rest else "equilibrium"
    message = (f"no vibration (2..98 percentile range below the vibration threshold); "
               f"{'at rest' if at_rest else 'constant speed'} from {seg_t[0]:.4g} s")
    return RecordAnalysis(
        klass=klass, message=message, window=window, transient_cut=float(seg_t[0]),
        t_end=float(seg_t[-1]), n_cycles=0, cycles_with_stick=0, irregular_cycles=0,
        period=math.nan, period_std=math.nan,
        stick_fraction=stuck / duration if duration > 0 else math.nan,
        stick_fraction_std=math.nan, stick_durations=np.zeros(0), omega_mean=mean,
        mean_local_max=math.nan, std_local_max=math.nan, mean_local_min=math.nan,
        std_local_min=math.nan, peak_speed=float(np.max(seg_w)), stick_threshold=thr,
        noise=sigma, outliers=outliers, torque_outliers=None, friction=None, cycles=cyc,
        stick_phases=phases, t=t, omega=w, omega_raw=w_raw)


def _unsettled(t: FloatArray, w: FloatArray, w_raw: FloatArray, phases: FloatArray, thr: float,
               sigma: float, outliers: OutlierReport, cyc: dict[str, NDArray[Any]],
               window: tuple[float, float], cut: float, message: str) -> RecordAnalysis:
    """No stationary behaviour: the whole window's raw figures, cycle statistics NaN."""
    keep = t >= cut
    seg_t, seg_w = t[keep], w[keep]
    duration = float(seg_t[-1] - seg_t[0]) if seg_t.size > 1 else 0.0
    cyc["steady"] = np.zeros(cyc["t_start"].size, dtype=bool)
    return RecordAnalysis(
        klass="unsettled", message=message, window=window, transient_cut=cut,
        t_end=float(t[-1]), n_cycles=0, cycles_with_stick=0, irregular_cycles=0,
        period=math.nan, period_std=math.nan,
        stick_fraction=(_overlap(phases, float(seg_t[0]), float(seg_t[-1])) / duration
                        if duration > 0 else math.nan),
        stick_fraction_std=math.nan, stick_durations=np.zeros(0),
        omega_mean=(float(_trapezoid(seg_w, seg_t) / duration) if duration > 0
                    else math.nan),
        mean_local_max=math.nan, std_local_max=math.nan, mean_local_min=math.nan,
        std_local_min=math.nan, peak_speed=float(np.max(seg_w)) if seg_w.size else math.nan,
        stick_threshold=thr, noise=sigma, outliers=outliers, torque_outliers=None,
        friction=None, cycles=cyc, stick_phases=phases, t=t, omega=w, omega_raw=w_raw)


def _cycle_table(t: FloatArray, w: FloatArray, cross_t: FloatArray, cross_i: IntArray,
                 phases: FloatArray, options: RecordOptions) -> dict[str, NDArray[Any]]:
    """Per complete cycle (between successive upward crossings): period, refined extremes,
    stick time, mean speed."""
    n = max(cross_t.size - 1, 0)
    table: dict[str, NDArray[Any]] = {name: np.full(n, math.nan) for name in _CYCLE_COLUMNS}
    if n == 0:
        return table
    integral = _cumulative_trapezoid(w, t)
    at_cross = np.interp(cross_t, t, integral)
    dt = float(np.median(np.diff(t)))
    for k in range(n):
        a, b = int(cross_i[k]), int(cross_i[k + 1])
        period = float(cross_t[k + 1] - cross_t[k])
        m = max(1, int(round(options.extremum_fit * period / dt)))
        seg = w[a:b]
        i_max = a + int(np.argmax(seg))
        i_min = a + int(np.argmin(seg))
        t_max, v_max = _refine(t, w, i_max, m, a, b, +1)
        t_min, v_min = _refine(t, w, i_min, m, a, b, -1)
        stuck = _overlap(phases, float(cross_t[k]), float(cross_t[k + 1]))
        if stuck > 0:
            v_min = 0.0  # the simulator's convention: a stick phase is a minimum at 0
            inside = phases[(phases[:, 1] > cross_t[k]) & (phases[:, 0] < cross_t[k + 1])]
            t_min = float(0.5 * (inside[0, 0] + inside[-1, 1]))
        table["t_start"][k] = cross_t[k]
        table["period"][k] = period
        table["local_max"][k] = v_max
        table["t_max"][k] = t_max
        table["local_min"][k] = v_min
        table["t_min"][k] = t_min
        table["stick_duration"][k] = stuck
        table["stick_fraction"][k] = stuck / period
        table["omega_mean"][k] = (at_cross[k + 1] - at_cross[k]) / period
    return table


def _stationary_cycles(cyc: dict[str, NDArray[Any]], options: RecordOptions
                       ) -> NDArray[np.bool_]:
    """Cycles whose period and extremes agree with the medians of the last half of the
    cycles (tolerance: max(transient_sigmas scaled MADs, transient_tol x scale))."""
    n = cyc["period"].size
    tail = slice(n // 2, n)
    ref = {name: float(np.median(cyc[name][tail])) for name in ("period", "local_max",
                                                               "local_min")}
    amplitude = abs(ref["local_max"] - ref["local_min"])
    scales = {"period": ref["period"], "local_max": amplitude, "local_min": amplitude}
    ok = np.ones(n, dtype=bool)
    for name, value in ref.items():
        x = cyc[name]
        # IQR, not MAD: a rig's cycles may alternate between two shapes (UFRJ 37..41 s:
        # periods 0.33 s and 0.42 s in turn), and the MAD of a two-valued sample is the
        # spread of one of its modes
        q25, q75 = np.percentile(x[tail], [25, 75])
        scatter = float(q75 - q25) / _IQR_TO_SIGMA
        tol = max(options.transient_sigmas * scatter, options.transient_tol * scales[name])
        ok &= np.abs(x - value) <= tol
    return ok


def _drift(cyc: dict[str, NDArray[Any]], steady: NDArray[np.bool_],
           options: RecordOptions) -> str | None:
    """Why the analysed cycles drift (their first and second halves disagree), or None.

    The medians of the halves must agree within ``max(4 SE, transient_tol * scale)``, SE
    being the standard error of the difference of two medians (1.2533 sigma sqrt(1/n1 +
    1/n2) for Gaussian scatter sigma, estimated from the scaled MAD of successive
    differences over sqrt 2, which a trend does not inflate). A slow sweep of the period
    passes the stationarity test of the transient (its scatter sets its own tolerance) but
    not this one. Fewer than 8 cycles: not tested.
    """
    idx = np.flatnonzero(steady)
    n = idx.size
    if n < 8:
        return _few_cycles_decay(cyc, idx, options)
    first, second = idx[: n // 2], idx[n - n // 2:]
    amplitude = abs(float(np.median(cyc["local_max"][idx]) - np.median(cyc["local_min"][idx])))
    scales = {"period": float(np.median(cyc["period"][idx])), "local_max": amplitude,
              "local_min": amplitude}
    for name, scale in scales.items():
        x = cyc[name]
        # cycle-to-cycle scatter from successive differences: a trend does not inflate it
        sigma = _MAD_TO_SIGMA * float(np.median(np.abs(np.diff(x[idx])))) / math.sqrt(2.0)
        se = 1.2533 * sigma * math.sqrt(1.0 / first.size + 1.0 / second.size)
        tol = max(4.0 * se, options.transient_tol * scale)
        diff = float(np.median(x[second]) - np.median(x[first]))
        if abs(diff) > tol:
            label = name.replace("_", " ")
            return (f"the {label} drifts: median {np.median(x[first]):.4g} over the first "
                    f"half of the cycles, {np.median(x[second]):.4g} over the second "
                    f"(tolerance {tol:.3g})")
    return None


def _few_cycles_decay(cyc: dict[str, NDArray[Any]], idx: NDArray[np.intp],
                      options: RecordOptions) -> str | None:
    """Why a handful of cycles (2 to 7) is a decaying (or growing) oscillation, or None.

    With so few cycles the medians of :func:`_drift` mean little, and the transient test's
    tolerance comes from the cycles' own spread, which a geometric decay towards a stable
    equilibrium inflates (measured: peak-to-peak 0.99, 0.54, 0.28 rad/s accepted as three
    stationary cycles near the rig's fold E). Here the peak-to-peak amplitude must not change
    monotonically by more than ``2 transient_tol`` relative from the first cycle to the last.
    """
    if idx.size < 2:
        return None
    amplitude = cyc["local_max"][idx] - cyc["local_min"][idx]
    steps = np.diff(amplitude)
    monotone = bool(np.all(steps < 0) or np.all(steps > 0))
    change = float(amplitude[-1] - amplitude[0])
    if monotone and abs(change) > 2.0 * options.transient_tol * float(np.max(amplitude)):
        kind = "decays" if change < 0 else "grows"
        return (f"the oscillation {kind}: peak-to-peak " + ", ".join(
            f"{a:.3g}" for a in amplitude) + " rad/s over the last cycles (not a steady "
            "vibration; a longer record would show where it settles)")
    return None


def _with_friction(result: RecordAnalysis, q_raw: FloatArray, offset: int, h: int,
                   inertia: float | None, options: RecordOptions) -> RecordAnalysis:
    """Add the torque's outliers and the friction curve from the analysed slip samples."""
    from dataclasses import replace

    t, w = result.t, result.omega
    sigma_q = noise_level(q_raw)
    mask = hampel(q_raw, h, options.outlier_sigmas,
                  floor=_outlier_floor(q_raw, sigma_q, options))
    q = _replace(t, q_raw, mask)
    report = _report(t, q_raw, q, mask, offset)
    # omega' by a central difference over the outlier window: smooth enough to give the sign
    # of the acceleration (and the inertial torque) without amplifying sample noise
    dw = np.empty_like(w)
    dw[h:-h] = (w[2 * h:] - w[:-2 * h]) / (t[2 * h:] - t[:-2 * h])
    dw[:h], dw[-h:] = dw[h], dw[-h - 1]
    corrected = inertia is not None and inertia > 0
    q_held = q  # during stick omega' = 0: the reading needs no inertia correction there
    if corrected and inertia is not None:
        q = q - inertia * dw
    analysed = (t >= result.transient_cut) & (t <= result.t_end)
    stuck = np.zeros(t.size, dtype=bool)
    for a, b in result.stick_phases:
        stuck |= (t >= a) & (t <= b)
    release = options.release_factor * result.stick_threshold
    slip = analysed & ~stuck & (np.abs(w) > release) & ~mask & ~_mask_of(result.outliers,
                                                                          offset, t.size)
    breakaway = []
    for a, b in result.stick_phases:
        if a >= result.transient_cut and b <= result.t_end and b < t[-1]:
            inside = (t >= a) & (t <= b)
            if inside.any():
                breakaway.append(float(np.max(q_held[inside])))
    curve = _bin_curve(w[slip], q[slip], dw[slip], options)
    curve = replace(curve, breakaway=np.array(breakaway), inertia_corrected=corrected)
    return replace(result, torque_outliers=report, friction=curve, torque=q)


def _bin_curve(w: FloatArray, q: FloatArray, dw: FloatArray,
               options: RecordOptions) -> FrictionCurve:
    empty = np.zeros(0)
    if w.size < options.friction_min_count:
        return FrictionCurve(empty, empty, empty, np.zeros(0, dtype=np.intp), empty, empty,
                             empty.reshape(0, 2), empty, False, int(w.size))
    edges = np.linspace(float(w.min()), float(w.max()), options.friction_bins + 1)
    which = np.clip(np.searchsorted(edges, w, side="right") - 1, 0, options.friction_bins - 1)
    rows = []
    for k in range(options.friction_bins):
        sel = which == k
        count = int(sel.sum())
        if count < options.friction_min_count:
            continue
        qk = q[sel]
        med = float(np.median(qk))
        acc, dec = qk[dw[sel] > 0], qk[dw[sel] < 0]
        rows.append((float(np.median(w[sel])), med,
                     _MAD_TO_SIGMA * float(np.median(np.abs(qk - med))), count,
                     float(np.median(acc)) if acc.size >= options.friction_min_count
                     else math.nan,
                     float(np.median(dec)) if dec.size >= options.friction_min_count
                     else math.nan, edges[k], edges[k + 1]))
    cols: list[Sequence[float]] = (list(zip(*rows, strict=True)) if rows
                                   else [[] for _ in range(8)])
    return FrictionCurve(omega=np.array(cols[0], dtype=float),
                         torque=np.array(cols[1], dtype=float),
                         spread=np.array(cols[2], dtype=float),
                         count=np.array(cols[3], dtype=np.intp),
                         torque_accelerating=np.array(cols[4], dtype=float),
                         torque_decelerating=np.array(cols[5], dtype=float),
                         edges=np.column_stack([np.array(cols[6], dtype=float),
                                                np.array(cols[7], dtype=float)]),
                         breakaway=empty, inertia_corrected=False, n_samples=int(w.size))


# ---------------------------------------------------------------------------------------------
# helpers


def _as_samples(name: str, x: ArrayLike) -> FloatArray:
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name} is not numeric: {exc}") from None
    if arr.ndim != 1:
        arr = arr.squeeze()
        if arr.ndim != 1:
            raise DataError(f"{name} must be one-dimensional, got shape {np.shape(x)}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise DataError(f"{name} has {bad.size} non-finite sample(s) (NaN or inf), the first at "
                        f"index {int(bad[0])}; remove or fill them before the analysis")
    return arr


def _check_time(t: FloatArray) -> None:
    if t.size < 2:
        raise DataError(f"too short a record: {t.size} sample(s)")
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        i = int(bad[0])
        raise DataError(f"t must be strictly increasing: t[{i}] = {t[i]!r} s, t[{i + 1}] = "
                        f"{t[i + 1]!r} s")
    median = float(np.median(dt))
    gaps = np.flatnonzero(dt > 10 * median)
    if gaps.size:
        i = int(gaps[0])
        raise DataError(f"t has a gap of {dt[i]:.4g} s (sample interval {median:.4g} s) after "
                        f"t = {t[i]:.6g} s; analyse the parts separately with window=")


def _window_slice(t: FloatArray, window: tuple[float, float] | None) -> tuple[int, int]:
    if window is None:
        return 0, t.size
    try:
        t0, t1 = (float(v) for v in window)
    except (TypeError, ValueError):
        raise InputError(f"window = {window!r} must be a pair (t0, t1) of times in s") from None
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
        raise InputError(f"window = {window!r} must satisfy t0 < t1 (finite, in s)")
    if t1 < t[0] or t0 > t[-1]:
        raise InputError(f"window = ({t0:g}, {t1:g}) s lies outside the record "
                         f"({t[0]:g} .. {t[-1]:g} s)")
    return int(np.searchsorted(t, t0, side="left")), int(np.searchsorted(t, t1, side="right"))


def _transient_request(transient: str | float) -> float | None:
    """None for "auto", else the fixed cut [s]."""
    if isinstance(transient, str):
        if transient == "auto":
            return None
        raise InputError(f"transient = {transient!r} must be 'auto' or a duration in s")
    try:
        value = float(transient)
    except (TypeError, ValueError):
        raise InputError(f"transient = {transient!r} must be 'auto' or a duration in s") from None
    if not (math.isfinite(value) and value >= 0):
        raise InputError(f"transient = {transient!r} s must be finite and >= 0")
    return value


def _ref_start(t: FloatArray, cut: float | None) -> int:
    if cut is None:  # auto: the last half is taken as the steady reference
        return t.size // 2
    return int(np.searchsorted(t, t[0] + cut, side="left"))


def _outlier_floor(x: FloatArray, sigma: float, options: RecordOptions) -> float:
    p1, p99 = np.percentile(x, [1, 99])
    return max(sigma, options.outlier_rel * float(p99 - p1))


def _replace(t: FloatArray, x: FloatArray, mask: NDArray[np.bool_]) -> FloatArray:
    if not mask.any():
        return x.copy()
    good = ~mask
    if good.sum() < 2:
        raise DataError("almost every sample was flagged as an outlier; give options.noise "
                        "or a larger options.outlier_window")
    out = x.copy()
    out[mask] = np.interp(t[mask], t[good], x[good])
    return out


def _report(t: FloatArray, raw: FloatArray, clean: FloatArray, mask: NDArray[np.bool_],
            offset: int) -> OutlierReport:
    idx = np.flatnonzero(mask)
    return OutlierReport(indices=(idx + offset).astype(np.intp), times=t[idx], values=raw[idx],
                         replaced_by=clean[idx], n_samples=int(raw.size))


def _mask_of(report: OutlierReport, offset: int, n: int) -> NDArray[np.bool_]:
    mask = np.zeros(n, dtype=bool)
    mask[report.indices - offset] = True
    return mask


def _cross(t: FloatArray, a: FloatArray, i: int, level: float) -> float:
    """Time at which the segment between samples i and i + 1 crosses level (linear)."""
    da = a[i + 1] - a[i]
    frac = (level - a[i]) / da if da != 0 else 0.5
    return float(t[i] + min(max(frac, 0.0), 1.0) * (t[i + 1] - t[i]))


def _upward_crossings(t: FloatArray, w: FloatArray, level: float, band: float
                      ) -> tuple[FloatArray, IntArray]:
    """Schmitt-trigger upward crossings of level: times interpolated at level, and the index
    of the first sample after each."""
    high = w > level + band
    low = w < level - band
    decisive = high | low
    last = np.maximum.accumulate(np.where(decisive, np.arange(w.size), -1))
    state = np.where(last >= 0, high[np.maximum(last, 0)].astype(np.int8), np.int8(-1))
    # a rise is a switch from the low state (0) to the high state (1)
    rises = np.flatnonzero((state[1:] == 1) & (state[:-1] == 0)) + 1
    below = np.maximum.accumulate(np.where(w <= level, np.arange(w.size), -1))
    times, index = [], []
    for j in rises:
        i = int(below[j])  # last sample at or below the level before the rise
        times.append(_cross(t, w, i, level))
        index.append(i + 1)
    return np.array(times, dtype=float), np.array(index, dtype=np.intp)


def _refine(t: FloatArray, w: FloatArray, i: int, m: int, a: int, b: int,
            sign: int) -> tuple[float, float]:
    """Extremum by a least-squares parabola over samples i-m..i+m (within a..b); the sample
    itself if the fit is not a proper extremum inside that span."""
    lo, hi = max(a, i - m), min(b, i + m + 1)
    if hi - lo < 5:
        return float(t[i]), float(w[i])
    tc = t[lo:hi] - t[i]
    c2, c1, c0 = np.polyfit(tc, w[lo:hi], 2)
    if sign * c2 >= 0:
        return float(t[i]), float(w[i])
    tv = -c1 / (2 * c2)
    if not tc[0] <= tv <= tc[-1]:
        return float(t[i]), float(w[i])
    return float(t[i] + tv), float(c0 - c1 * c1 / (4 * c2))


def _overlap(phases: FloatArray, t0: float, t1: float) -> float:
    """Total time of the phases inside [t0, t1] [s]."""
    if phases.size == 0:
        return 0.0
    return float(np.sum(np.clip(np.minimum(phases[:, 1], t1) - np.maximum(phases[:, 0], t0),
                                0.0, None)))


def _cumulative_trapezoid(y: FloatArray, x: FloatArray) -> FloatArray:
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))
    return out


def _trapezoid(y: FloatArray, x: FloatArray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def _nanmean(x: ArrayLike) -> float:
    arr = np.asarray(x, dtype=float)
    arr = arr[np.isfinite(arr)]
    return float(arr.mean()) if arr.size else math.nan


def _nanstd(x: ArrayLike) -> float:
    arr = np.asarray(x, dtype=float)
    arr = arr[np.isfinite(arr)]
    return float(arr.std(ddof=1)) if arr.size > 1 else math.nan
