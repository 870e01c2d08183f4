"""Analysis of one experimental steady-state recording: the lower-end (bit) speed at constant
input, optionally with the torque on the bit.

The rig's counterpart of :func:`stickslip.sweep.steady_state.settle`: the same regimes
(:class:`~stickslip.vocabulary.Regime`) and statistics (mean speed without vibration; mean and
spread of the local maxima and minima with vibration, a stick phase counting as a minimum at 0;
period; stick fraction), computed from samples instead of an exact trajectory. In order:
validation, noise level, outliers (:mod:`.outliers`), stick phases (:mod:`.stick_phases`),
cycles and the end of the transient (:mod:`.cycles`), the regime, and with a torque the
friction curve (:mod:`.friction_curve`). The method, step by step with the reasons for every
default, is in ``docs/experiment.md``.

Spreads are sample standard deviations (ddof = 1) over the complete cycles. Units: t [s],
omega [rad/s], torque [N m], inertia [kg m^2/rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._io import to_jsonable
from .._result import ResultBase
from .._validate import check_fields, finite_number, of_type
from ..errors import DataError, InputError
from ..measurement.noise import second_difference_noise
from ..vocabulary import Regime
from ._regime import RegimeMixin
from ._samples import MIN_SAMPLES, FloatArray, as_samples, check_time, nanmean, nanstd, trapezoid
from .cycles import CYCLE_COLUMNS, cycle_table, drift, stationary_cycles, upward_crossings
from .friction_curve import FrictionCurve, slip_friction_curve
from .outliers import OutlierReport, remove_outliers
from .stick_phases import overlap, stick_phases

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

#: smallest stick threshold [rad/s] (see analyze_record)
STICK_FLOOR = 1e-8


@dataclass(frozen=True)
class RecordOptions:
    """Tuning of :func:`analyze_record` (the defaults and their evidence: ``docs/experiment.md``).

    Attributes
    ----------
    outlier_window : float
        Half-width of the Hampel window [s] (at least 3 samples): wider than the artefacts,
        well below the width of real features (a tenth of a stick-slip period).
    outlier_sigmas : float
        Hampel threshold in scaled MADs.
    outlier_rel : float
        Floor of the Hampel scale as a fraction of the 1..99 percentile range of the signal,
        so that tiny real vibrations in quiet stretches are not outliers.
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
        threshold crossings; see :func:`~stickslip.experiment.stick_phases`).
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
        check_fields(self)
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
class RecordAnalysis(RegimeMixin, ResultBase):
    """Steady-state statistics of one recording (the method: ``docs/experiment.md``).

    Attributes
    ----------
    regime : Regime
        The steady-state regime (``"class"`` and ``"regime"`` in :meth:`to_dict`; the
        deprecated ``klass`` reads it too).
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

    regime: Regime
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
    def severity(self) -> Any:
        """The drilling engineers' numbers of the analysed part (transient cut to ``t_end``)
        of the bit speed: :func:`stickslip.analysis.severity.severity` with the stick band
        of this analysis (a :class:`~stickslip.analysis.severity.Severity`; None with fewer
        than three samples there)."""
        from ..analysis.severity import severity

        part = (self.t >= self.transient_cut) & (self.t <= self.t_end)
        if np.count_nonzero(part) < 3 or not self.stick_threshold > 0:
            return None
        return severity(self.t[part], self.omega[part], stick_speed=self.stick_threshold)

    @property
    def friction_curve(self) -> list[tuple[float, float]]:
        """``(omega [rad/s], torque [N m])`` points (empty without a torque signal)."""
        return self.friction.points if self.friction is not None else []

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (NaN as None, arrays as lists)."""
        data: dict[str, Any] = {
            "class": self.regime.value, "regime": self.regime.value, "message": self.message,
            "window": list(self.window), "transient_cut": self.transient_cut,
            "t_end": self.t_end, "n_cycles": self.n_cycles,
            "cycles_with_stick": self.cycles_with_stick,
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
        sev = self.severity
        data["severity"] = None if sev is None else sev.to_dict()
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

        return pd.DataFrame({name: self.cycles[name] for name in CYCLE_COLUMNS})

    def summary(self) -> str:
        """A few readable lines."""
        lines = [f"class {self.regime}: {self.message}",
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
                         f"{nanmean(self.friction.breakaway):.4g} N m")
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None) -> Figure:
        """Speed against time and, with a torque, the friction curve (see
        :func:`stickslip.plots.experiment.plot_record_analysis`); saved to ``path`` if
        given."""
        from ..plots.experiment import plot_record_analysis

        return plot_record_analysis(self, path)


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
        ``"auto"`` detects the end of the initial transient (``docs/experiment.md``, step 6);
        a number discards that many seconds from the start of the window (0: none).
    stick_threshold : float, optional
        Stick band [rad/s]; default ``max(stick_sigmas * noise, stick_rel * peak speed,
        1e-8 rad/s)`` (step 4).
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
    >>> str(r.regime), round(r.period, 3), round(r.peak_speed, 2)
    ('stick_slip', 1.0, 5.0)
    """
    of_type("options", options, RecordOptions)
    t_all, w_all = as_samples("t", t), as_samples("omega", omega)
    n_all = t_all.size
    if w_all.size != n_all:
        raise DataError(f"t and omega differ in length: {n_all} and {w_all.size} samples")
    q_all = None
    if torque is not None:
        q_all = as_samples("torque", torque)
        if q_all.size != n_all:
            raise DataError(f"torque has {q_all.size} samples, t and omega {n_all}")
    check_time(t_all)
    start, stop = _window_slice(t_all, window)
    tw, w_raw = t_all[start:stop], w_all[start:stop]
    dt = float(np.median(np.diff(tw))) if tw.size > 1 else math.nan
    h = max(3, int(round(options.outlier_window / dt))) if tw.size > 1 else 3
    if tw.size < max(MIN_SAMPLES, 4 * h + 2):
        raise DataError(f"too short a record: {tw.size} samples in the analysis window "
                        f"{tw[0] if tw.size else math.nan:g} .. "
                        f"{tw[-1] if tw.size else math.nan:g} s, need at least "
                        f"{max(MIN_SAMPLES, 4 * h + 2)} (four outlier windows)")
    cut_request = _transient_request(transient)
    if stick_threshold is not None:
        stick_threshold = finite_number("stick_threshold", stick_threshold)
    if bit_inertia is not None:
        bit_inertia = finite_number("bit_inertia", bit_inertia)
    if stick_threshold is not None and not (math.isfinite(stick_threshold)
                                            and stick_threshold > 0):
        raise InputError(f"stick_threshold = {stick_threshold!r} rad/s must be finite and > 0")
    if bit_inertia is not None:
        if not (math.isfinite(bit_inertia) and bit_inertia >= 0):
            raise InputError(f"bit_inertia = {bit_inertia!r} kg m^2/rad must be finite, >= 0")
        if q_all is None:
            raise InputError("bit_inertia needs a torque signal")

    # noise, outliers
    sigma = options.noise if options.noise is not None else second_difference_noise(w_raw)
    w, outliers = remove_outliers(tw, w_raw, h, options.outlier_sigmas, noise=sigma,
                                  rel_floor=options.outlier_rel, offset=start)

    # reference part: where the steady behaviour is expected
    i_ref = _ref_start(tw, cut_request)
    if tw.size - i_ref < max(MIN_SAMPLES, 2 * h + 1):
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


# ---------------------------------------------------------------------------------------------
# the steps


@dataclass(frozen=True, eq=False)
class _Context:
    """What the regime-specific steps share: the window's samples and the detections."""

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
    cross_t, cross_i = upward_crossings(t, w, level, band)
    cyc = cycle_table(t, w, cross_t, cross_i, phases, extremum_fit=options.extremum_fit)
    n_all = cyc["t_start"].size
    window = (float(t[0]), float(t[-1]))
    steady = np.zeros(n_all, dtype=bool)
    first = None
    irregular = 0
    if auto:
        ok = stationary_cycles(cyc, sigmas=options.transient_sigmas,
                               tol=options.transient_tol) if n_all else steady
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
    drifting = drift(cyc, steady, tol=options.transient_tol) if first is not None else None
    problem = None
    if drifting is not None:
        problem = drifting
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
        regime = (Regime.STICK_SLIP if with_stick >= options.stick_cycle_fraction * n
                  else Regime.CYCLE)
        message = summary
    else:
        regime = Regime.UNSETTLED
        message = f"vibration, but {problem}; {summary}"
    return RecordAnalysis(
        regime=regime, message=message, window=window, transient_cut=t0, t_end=t1, n_cycles=n,
        cycles_with_stick=with_stick, irregular_cycles=irregular,
        period=float(period.mean()), period_std=nanstd(period),
        stick_fraction=float(stick.sum() / period.sum()), stick_fraction_std=nanstd(frac),
        stick_durations=stick, omega_mean=float(np.sum(cyc["omega_mean"][sel] * period)
                                                / period.sum()),
        mean_local_max=float(maxima.mean()), std_local_max=nanstd(maxima),
        mean_local_min=float(minima.mean()), std_local_min=nanstd(minima),
        peak_speed=float(maxima.max()), stick_threshold=thr, noise=sigma, outliers=outliers,
        torque_outliers=None, friction=None, cycles=cyc, stick_phases=phases, t=t, omega=w,
        omega_raw=w_raw)


def _analyse_rest(ctx: _Context, *, median_ref: float) -> RecordAnalysis:
    t, w, w_raw, phases = ctx.t, ctx.w, ctx.w_raw, ctx.phases
    thr, sigma, outliers, options = ctx.thr, ctx.sigma, ctx.outliers, ctx.options
    i_ref, auto = ctx.i_ref, ctx.auto
    window = (float(t[0]), float(t[-1]))
    cyc = cycle_table(t, w, np.zeros(0), np.zeros(0, dtype=np.intp), phases,
                      extremum_fit=options.extremum_fit)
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
    mean = float(trapezoid(seg_w, seg_t) / duration) if duration > 0 else float(seg_w.mean())
    stuck = overlap(phases, float(seg_t[0]), float(seg_t[-1]))
    at_rest = abs(median_ref) <= max(thr, spread)
    regime = Regime.STICKING if at_rest else Regime.EQUILIBRIUM
    message = (f"no vibration (2..98 percentile range below the vibration threshold); "
               f"{'at rest' if at_rest else 'constant speed'} from {seg_t[0]:.4g} s")
    return RecordAnalysis(
        regime=regime, message=message, window=window, transient_cut=float(seg_t[0]),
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
        regime=Regime.UNSETTLED, message=message, window=window, transient_cut=cut,
        t_end=float(t[-1]), n_cycles=0, cycles_with_stick=0, irregular_cycles=0,
        period=math.nan, period_std=math.nan,
        stick_fraction=(overlap(phases, float(seg_t[0]), float(seg_t[-1])) / duration
                        if duration > 0 else math.nan),
        stick_fraction_std=math.nan, stick_durations=np.zeros(0),
        omega_mean=(float(trapezoid(seg_w, seg_t) / duration) if duration > 0
                    else math.nan),
        mean_local_max=math.nan, std_local_max=math.nan, mean_local_min=math.nan,
        std_local_min=math.nan, peak_speed=float(np.max(seg_w)) if seg_w.size else math.nan,
        stick_threshold=thr, noise=sigma, outliers=outliers, torque_outliers=None,
        friction=None, cycles=cyc, stick_phases=phases, t=t, omega=w, omega_raw=w_raw)


def _with_friction(result: RecordAnalysis, q_raw: FloatArray, offset: int, h: int,
                   inertia: float | None, options: RecordOptions) -> RecordAnalysis:
    """Add the torque's outliers and the friction curve from the analysed slip samples."""
    t = result.t
    q, report = remove_outliers(t, q_raw, h, options.outlier_sigmas,
                                noise=second_difference_noise(q_raw),
                                rel_floor=options.outlier_rel, offset=offset)
    # slip samples that were outliers in either channel say nothing reliable
    excluded = report.as_mask(t.size, offset) | result.outliers.as_mask(t.size, offset)
    curve, used = slip_friction_curve(
        t, result.omega, q, stick_phases=result.stick_phases,
        analysed=(result.transient_cut, result.t_end),
        release_speed=options.release_factor * result.stick_threshold, excluded=excluded,
        half_width=h, inertia=inertia, bins=options.friction_bins,
        min_count=options.friction_min_count)
    return replace(result, torque_outliers=report, friction=curve, torque=used)


# ---------------------------------------------------------------------------------------------
# arguments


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
    value = finite_number("transient [s]", transient)
    if not (math.isfinite(value) and value >= 0):
        raise InputError(f"transient = {transient!r} s must be finite and >= 0")
    return value


def _ref_start(t: FloatArray, cut: float | None) -> int:
    if cut is None:  # auto: the last half is taken as the steady reference
        return t.size // 2
    return int(np.searchsorted(t, t[0] + cut, side="left"))
