"""A fitted speed-driven rig predicted on every window of a recording (issue 33).

A fit judged on one or two windows says little about a recording that changes along its
length (the UFRJ record's stick time per cycle varies from 0 to 0.05 s between 4-s windows).
:func:`validate_record` runs the fitted rig freely over every window (by default every
``length``-second window of a span, back to back; or the windows a user names), each run
from the state measured at the window's start with the measured top speed and weight on bit
as inputs (:func:`~stickslip.identify.speed_driven.predict_window`), and sets the
prediction's statistics (:data:`~stickslip.identify.speed_driven.STATISTICS`: period, peak
and mean bit speed, stick time per cycle, torque peak and trough) beside the measurement's
own, window by window.

**The yardstick.** A model cannot be closer to a window than the data are to themselves from
window to window: the *spread* of a statistic is the robust standard deviation (1.4826 times
the median absolute deviation) of its measured values over the windows, robust so that one
anomalous window (a long stick) does not make it meaningless. A statistic meets its target
when the mean absolute error over the validation windows is at most the larger of the
issue's relative target (:data:`TARGETS`: 5 % for period and speeds, 10 % for stick time and
torques, of the mean measured value) and the spread.

Units: SI with radians (time s, speeds rad/s, torques N m).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._result import ResultBase
from ..errors import InputError
from ..measurement.recording import Recording
from .speed_driven import STATISTICS, window_rows

#: relative targets per statistic (issue 33): period and bit speeds within 5 %, stick time
#: per cycle and torque peak and trough within 10 % of the measured value (or within the
#: measurement's own window-to-window spread, whichever is larger)
TARGETS: dict[str, float] = {"period": 0.05, "peak_speed": 0.05, "mean_speed": 0.05,
                             "stick_time": 0.10, "torque_peak": 0.10, "torque_trough": 0.10}

#: units of the statistics (table headers and figure labels)
STATISTIC_UNITS: dict[str, str] = {"period": "s", "peak_speed": "rad/s",
                                   "mean_speed": "rad/s", "stick_time": "s",
                                   "torque_peak": "N m", "torque_trough": "N m"}

#: the predictor of one window: (rig, recording, (t0, t1)) -> dict with t, bit_speed, torque
Predictor = Callable[[Any, Recording, tuple[float, float]], dict[str, NDArray[np.float64]]]


def record_windows(rec: Recording, span: tuple[float, float] | None = None,
                   length: float = 4.0, step: float | None = None
                   ) -> tuple[tuple[float, float], ...]:
    """The ``length``-second windows [s] of ``span`` = (t0, t1) of ``rec`` (default the whole
    recording), starting every ``step`` seconds (default ``length``: back to back, disjoint);
    only complete windows.

    Raises
    ------
    InputError
        For a span outside the recording or not increasing, a length or step that is not a
        positive finite number, or a span shorter than one window.
    """
    t_first, t_last = float(rec.t[0]), float(rec.t[-1])
    a, b = (t_first, t_last) if span is None else (float(span[0]), float(span[1]))
    if not (math.isfinite(a) and math.isfinite(b) and a < b):
        raise InputError(f"span ({a!r}, {b!r}) s must be finite and increasing")
    dt = float(np.median(np.diff(rec.t))) if rec.n_samples > 1 else 0.0
    if a < t_first - 1e-9 or b > t_last + dt + 1e-9:
        raise InputError(f"span [{a:g}, {b:g}] s lies outside the recording {rec.source} "
                         f"([{t_first:g}, {t_last:g}] s)")
    step = length if step is None else step
    for name, value in (("window length", length), ("window step", step)):
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"the {name} {value!r} s must be a positive number")
    # a recording at 1 kHz from 0 ends at 58.999 s: a window ending within one sample
    # interval past the span's (or the recording's) end still counts as complete
    out = []
    k = 0
    while a + k * step + length <= b + dt + 1e-9:
        start = a + k * step
        out.append((round(start, 9), round(min(start + length, t_last), 9)))
        k += 1
    if not out:
        raise InputError(f"the span [{a:g}, {b:g}] s holds no complete window of "
                         f"{length:g} s")
    return tuple(out)


def _check_windows(rec: Recording, windows: Sequence[Sequence[float]]
                   ) -> list[tuple[float, float]]:
    out = []
    dt = float(np.median(np.diff(rec.t))) if rec.n_samples > 1 else 0.0
    for w in windows:
        if len(w) != 2:
            raise InputError(f"a window is (t0, t1) [s], not {tuple(w)!r}")
        t0, t1 = float(w[0]), float(w[1])
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise InputError(f"window ({t0!r}, {t1!r}) s must be finite and increasing")
        if t0 < rec.t[0] - 1e-9 or t1 > rec.t[-1] + dt + 1e-9:
            raise InputError(f"window [{t0:g}, {t1:g}] s lies outside the recording "
                             f"{rec.source} ([{rec.t[0]:g}, {rec.t[-1]:g}] s)")
        out.append((t0, min(t1, float(rec.t[-1]))))
    if not out:
        raise InputError("no windows to validate on")
    return out


def default_stick_speed(rec: Recording, windows: Sequence[tuple[float, float]]) -> float:
    """The stick band [rad/s] when none is given: 2 % of the 99th percentile of the measured
    bit speed over the windows (the rule of
    :func:`~stickslip.identify.speed_driven.identify_speed_driven`), at least 1e-3 rad/s."""
    assert rec.omega_l is not None
    inside = np.zeros(rec.n_samples, dtype=bool)
    for t0, t1 in windows:
        inside |= (rec.t >= t0) & (rec.t <= t1)
    speed = np.abs(np.asarray(rec.omega_l, dtype=float)[inside])
    return max(0.02 * float(np.percentile(speed, 99)), 1e-3)


def robust_spread(values: NDArray[np.float64]) -> float:
    """1.4826 x the median absolute deviation of the finite ``values`` (the standard deviation
    of normal data, unmoved by a few outliers); NaN for fewer than two."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 2:
        return math.nan
    return float(1.4826 * np.median(np.abs(x - np.median(x))))


@dataclass(frozen=True, eq=False)
class WindowValidation(ResultBase):
    """A rig predicted on every window of a recording (module docstring).

    Attributes
    ----------
    rig_name, source : str
        The rig and the recording.
    stick_speed : float
        Bit speed [rad/s] below which the bit counts as stuck.
    windows : tuple of dict
        ``{window: [t0, t1], role: "fit" | "validation", measured: {...}, predicted: {...},
        fit_percent}``, the :data:`STATISTICS` in SI units (NaN where a window has no
        complete cycle or no torque).
    spread : dict
        By statistic, the measurement's robust window-to-window standard deviation over all
        windows (the yardstick).
    scores : dict
        By statistic, over the validation windows (all windows if none is marked
        validation): ``mean_measured``, ``mean_abs_error``, ``mean_rel_error`` (mean of
        |predicted - measured| / |measured|), ``bias`` (mean of predicted - measured),
        ``tolerance`` (max of target x mean |measured| and the spread), ``within`` (fraction
        of windows with |error| <= max(target |measured|, spread)), ``met`` (mean absolute
        error <= tolerance), ``ratio`` (mean absolute error / spread).
    elapsed : float
        [s].
    """

    rig_name: str
    source: str
    stick_speed: float
    windows: tuple[dict[str, Any], ...]
    spread: dict[str, float]
    scores: dict[str, dict[str, float]]
    elapsed: float

    def to_dict(self) -> dict[str, Any]:
        return {"rig": self.rig_name, "source": self.source, "stick_speed": self.stick_speed,
                "statistics": list(STATISTICS), "units": dict(STATISTIC_UNITS),
                "targets": dict(TARGETS), "windows": [dict(w) for w in self.windows],
                "spread": dict(self.spread), "scores": {k: dict(v) for k, v in
                                                         self.scores.items()},
                "elapsed": self.elapsed}

    def to_dataframe(self) -> Any:
        """One row per window: t0, t1 [s], role, fit_percent and measured_/predicted_ of every
        statistic (SI units)."""
        import pandas as pd

        rows = []
        for w in self.windows:
            row: dict[str, Any] = {"t0": w["window"][0], "t1": w["window"][1],
                                   "role": w["role"], "fit_percent": w["fit_percent"]}
            for key in STATISTICS:
                row[f"measured_{key}"] = w["measured"][key]
                row[f"predicted_{key}"] = w["predicted"][key]
            rows.append(row)
        return pd.DataFrame(rows)

    def to_csv(self, path: str | Path) -> None:
        """The per-window table (:meth:`to_dataframe`) as CSV with a ``#`` header of units,
        written atomically."""
        from .._io import atomic_write_text

        units = ", ".join(f"{k} [{u}]" for k, u in STATISTIC_UNITS.items())
        header = (f"# rig {self.rig_name} predicted on the windows of {self.source}; "
                  f"t0, t1 [s], fit_percent [%], {units}; stick speed "
                  f"{self.stick_speed:.6g} rad/s\n")
        atomic_write_text(Path(path), header + self.to_dataframe().to_csv(index=False))

    def summary(self) -> str:
        n_val = sum(w["role"] == "validation" for w in self.windows)
        lines = [f"rig {self.rig_name!r} on {len(self.windows)} windows of {self.source} "
                 f"({n_val} validation; stick below {self.stick_speed:.3g} rad/s; "
                 f"{self.elapsed:.1f} s)",
                 f"  {'statistic':<14}{'mean meas.':>11}{'spread':>10}{'mean |err|':>11}"
                 f"{'rel. err':>9}{'bias':>10}{'target':>8}{'within':>8}  met"]
        for key in STATISTICS:
            s = self.scores[key]
            lines.append(f"  {key:<14}{s['mean_measured']:>11.4g}{self.spread[key]:>10.3g}"
                         f"{s['mean_abs_error']:>11.3g}{100 * s['mean_rel_error']:>8.1f}%"
                         f"{s['bias']:>+10.3g}{100 * TARGETS[key]:>7.0f}%"
                         f"{100 * s['within']:>7.0f}%  {'yes' if s['met'] else 'no'}")
        lines += window_rows(self.windows)
        lines.append("  (measured / predicted; period, stick time [s], speeds [rad/s], torque "
                     "[N m]; spread: the measurement's robust window-to-window std)")
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None) -> Any:
        """Predicted against measured per statistic (one panel each): a point per window
        (fit windows hollow), the line of equality and the band of +- one spread about it."""
        from ..plots._common import new_figure, save_figure

        fig, axes = new_figure(2, 3, figsize=(12.0, 7.5), squeeze=False)
        for ax, key in zip(axes.ravel(), STATISTICS, strict=True):
            m = np.array([w["measured"][key] for w in self.windows], dtype=float)
            p = np.array([w["predicted"][key] for w in self.windows], dtype=float)
            fit = np.array([w["role"] == "fit" for w in self.windows])
            ok = np.isfinite(m) & np.isfinite(p)
            if not np.any(ok):
                ax.set_title(f"{key}: no data", fontsize=9)
                continue
            lo = float(min(m[ok].min(), p[ok].min()))
            hi = float(max(m[ok].max(), p[ok].max()))
            pad = 0.08 * (hi - lo) if hi > lo else 0.1 * max(abs(hi), 1e-3)
            line = np.array([lo - pad, hi + pad])
            spread = self.spread[key]
            if math.isfinite(spread):
                ax.fill_between(line, line - spread, line + spread, color="0.88",
                                label="+- measured spread")
            ax.plot(line, line, color="0.4", lw=0.8)
            val = ok & ~fit
            ax.plot(m[val], p[val], "o", color="tab:red", ms=5, label="validation window")
            if np.any(ok & fit):
                ax.plot(m[ok & fit], p[ok & fit], "o", mfc="none", color="tab:blue", ms=6,
                        label="fit window")
            s = self.scores[key]
            ax.set_title(f"{key}: mean |err| {100 * s['mean_rel_error']:.1f} %, "
                         f"spread {spread:.3g}", fontsize=9)
            unit = STATISTIC_UNITS[key]
            ax.set_xlabel(f"measured [{unit}]")
            ax.set_ylabel(f"predicted [{unit}]")
            ax.set_xlim(*line)
            ax.set_ylim(*line)
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"rig {self.rig_name} on {len(self.windows)} windows of "
                     f"{Path(self.source).name}", fontsize=10)
        fig.tight_layout()
        return save_figure(fig, path)


def score_windows(windows: Sequence[dict[str, Any]]
                  ) -> tuple[dict[str, float], dict[str, dict[str, float]]]:
    """The yardstick (spread by statistic over all ``windows``) and the scores over the
    validation windows (all of them if none is marked validation); see
    :class:`WindowValidation`."""
    spread = {key: robust_spread(np.array([w["measured"][key] for w in windows]))
              for key in STATISTICS}
    judged = [w for w in windows if w["role"] == "validation"] or list(windows)
    scores: dict[str, dict[str, float]] = {}
    for key in STATISTICS:
        m = np.array([w["measured"][key] for w in judged], dtype=float)
        p = np.array([w["predicted"][key] for w in judged], dtype=float)
        ok = np.isfinite(m) & np.isfinite(p)
        target, sp = TARGETS[key], spread[key]
        sp_or_0 = sp if math.isfinite(sp) else 0.0
        if not np.any(ok):
            scores[key] = {"mean_measured": math.nan, "mean_abs_error": math.nan,
                           "mean_rel_error": math.nan, "bias": math.nan,
                           "tolerance": math.nan, "within": math.nan, "met": False,
                           "ratio": math.nan, "n": 0}
            continue
        m, p = m[ok], p[ok]
        err = p - m
        mean_abs = float(np.mean(np.abs(err)))
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.abs(err) / np.abs(m)
        tolerance = max(target * float(np.mean(np.abs(m))), sp_or_0)
        each = np.maximum(target * np.abs(m), sp_or_0)
        scores[key] = {"mean_measured": float(np.mean(m)), "mean_abs_error": mean_abs,
                       "mean_rel_error": float(np.mean(rel[np.isfinite(rel)]))
                       if np.any(np.isfinite(rel)) else math.nan,
                       "bias": float(np.mean(err)), "tolerance": tolerance,
                       "within": float(np.mean(np.abs(err) <= each)),
                       "met": bool(mean_abs <= tolerance),
                       "ratio": mean_abs / sp if sp and math.isfinite(sp) else math.nan,
                       "n": int(m.size)}
    return spread, scores


def window_errors(result: WindowValidation) -> list[float]:
    """Per window, the mean over the statistics of |predicted - measured| in units of the
    statistic's allowance max(target x |measured|, spread): below 1, the window is predicted
    within the targets on average (statistics without a value left out)."""
    out = []
    for w in result.windows:
        terms = []
        for key in STATISTICS:
            m, p, sp = w["measured"][key], w["predicted"][key], result.spread[key]
            allowance = max(TARGETS[key] * abs(m), sp if math.isfinite(sp) else 0.0)
            if math.isfinite(m) and math.isfinite(p) and allowance > 0:
                terms.append(abs(p - m) / allowance)
        out.append(float(np.mean(terms)) if terms else math.nan)
    return out


def wins_and_losses(result: WindowValidation, baseline: WindowValidation, *,
                    tie: float = 0.01) -> dict[str, list[list[float]]]:
    """The validation windows on which ``result`` predicts better (``wins``) or worse
    (``losses``) than ``baseline`` by :func:`window_errors`, by more than ``tie`` (a
    difference of at most ``tie`` allowances is neither); the two must cover the same
    windows, and a window counts only where both mark it ``validation``."""
    if [w["window"] for w in result.windows] != [w["window"] for w in baseline.windows]:
        raise InputError("compare validations of the same windows")
    ours, theirs = window_errors(result), window_errors(baseline)
    wins, losses = [], []
    for w, v, a, b in zip(result.windows, baseline.windows, ours, theirs, strict=True):
        if w["role"] != "validation" or v["role"] != "validation":
            continue
        if a < b - tie:
            wins.append(w["window"])
        elif a > b + tie:
            losses.append(w["window"])
    return {"wins": wins, "losses": losses}


def validate_record(rec: Recording, rig: Any, windows: Sequence[Sequence[float]] | None = None,
                    *, fit_windows: Sequence[Sequence[float]] = (),
                    stick_speed: float | None = None, predict: Predictor | None = None,
                    quiet: bool = False) -> WindowValidation:
    """``rig`` (a speed-driven rig, fitted) predicted on every window of ``rec`` (module
    docstring).

    Parameters
    ----------
    rec : Recording
        With top and bit speed [rad/s], and torque on bit [N m] and weight on bit [N] when
        measured.
    rig : Rig
        The rig to predict with (a speed drive; the top follows the measured top speed).
    windows : sequence of (t0, t1), optional
        The windows [s] (default: every 4-s window of the recording, :func:`record_windows`).
    fit_windows : sequence of (t0, t1)
        Windows the fit used: marked ``fit`` and left out of the scores (a window overlapping
        one of them counts as fit).
    stick_speed : float, optional
        Stick band [rad/s] (default :func:`default_stick_speed`).
    predict : callable, optional
        The free run of one window (default
        :func:`~stickslip.identify.speed_driven.predict_window` for two inertias,
        :func:`~stickslip.identify.compliant_top.predict_compliant_window` for three: a
        compliant top); another model of the top brings its own.
    quiet : bool
        No progress display.

    Raises
    ------
    InputError
        For windows outside the recording or not increasing, or a stick speed that is not a
        positive number.
    DataError
        For a recording without top or bit speed.
    """
    import time

    from .._progress import Progress
    from ..errors import DataError
    from .response import fit_percent
    from .speed_driven import predict_window, window_statistics

    began = time.perf_counter()
    if rec.omega_u is None or rec.omega_l is None:
        raise DataError(f"{rec.source}: predicting a speed-driven rig needs the top and the bit "
                        "speed (columns omega_u and omega_l)")
    spans = _check_windows(rec, record_windows(rec) if windows is None else windows)
    fitted = _check_windows(rec, fit_windows) if len(fit_windows) else []
    if stick_speed is None:
        stick_speed = default_stick_speed(rec, spans)
    elif not (math.isfinite(stick_speed) and stick_speed > 0):
        raise InputError(f"stick speed {stick_speed!r} rad/s must be a positive number")
    run_window: Predictor
    if predict is not None:
        run_window = predict
    else:
        if rig.drive.kind != "speed" or rig.n not in (2, 3):
            raise InputError(f"rig {rig.name!r}: the windows are predicted for a speed-driven "
                             "rig of two inertias (top, bit) or three (motor, top, bit: a "
                             "compliant top); give a predictor for another")
        if rig.n == 3:
            from .compliant_top import predict_compliant_window

            run_window = predict_compliant_window
        else:
            run_window = predict_window
    records = []
    with Progress(f"predicting {len(spans)} windows", total=len(spans), quiet=quiet,
                  unit="window") as bar:
        for span in spans:
            part = rec.window(*span)
            t = np.asarray(part.t, dtype=float)
            bit = np.asarray(part.omega_l, dtype=float)
            torque = None if part.torque is None else np.asarray(part.torque, dtype=float)
            measured = window_statistics(t, bit, torque, stick_speed=stick_speed)
            run = run_window(rig, rec, span)
            predicted = window_statistics(run["t"], run["bit_speed"],
                                          None if torque is None else run["torque"],
                                          stick_speed=stick_speed)
            role = "fit" if any(a < span[1] and span[0] < b for a, b in fitted) \
                else "validation"
            records.append({"window": [span[0], span[1]], "role": role,
                            "measured": measured, "predicted": predicted,
                            "fit_percent": float(fit_percent(bit, run["bit_speed"]))})
            bar.update(1, f"[{span[0]:g}, {span[1]:g}] s")
    spread, scores = score_windows(records)
    return WindowValidation(str(rig.name), str(rec.source), float(stick_speed),
                            tuple(records), spread, scores, time.perf_counter() - began)


__all__ = ["STATISTIC_UNITS", "TARGETS", "WindowValidation", "default_stick_speed",
           "record_windows", "robust_spread", "score_windows", "validate_record",
           "window_errors", "wins_and_losses"]
