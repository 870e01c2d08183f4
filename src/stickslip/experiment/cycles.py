"""Cycles of a vibrating record: mid-level crossings, the per-cycle table, and the tests that
its statistics are stationary (the end of the transient) and do not drift.

Method and evidence: ``docs/experiment.md``, "Vibration and cycles" and "Transient".
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..measurement.noise import MAD_TO_SIGMA
from ._samples import FloatArray, IntArray, crossing_time, cumulative_trapezoid
from .stick_phases import overlap

#: columns of the cycle table (:attr:`~stickslip.experiment.RecordAnalysis.cycles`)
CYCLE_COLUMNS = ("t_start", "period", "local_max", "t_max", "local_min", "t_min",
                 "stick_duration", "stick_fraction", "omega_mean", "steady")

_IQR_TO_SIGMA = 1.349  # interquartile range of a standard Gaussian

CycleTable = dict[str, NDArray[Any]]


def upward_crossings(t: FloatArray, w: FloatArray, level: float, band: float
                     ) -> tuple[FloatArray, IntArray]:
    """Schmitt-trigger upward crossings of ``level`` with half-width ``band`` [rad/s].

    Returns the crossing times interpolated at the level [s] and the index of the first
    sample after each.
    """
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
        times.append(crossing_time(t, w, i, level))
        index.append(i + 1)
    return np.array(times, dtype=float), np.array(index, dtype=np.intp)


def cycle_table(t: FloatArray, w: FloatArray, cross_t: FloatArray, cross_i: IntArray,
                phases: FloatArray, *, extremum_fit: float) -> CycleTable:
    """Per complete cycle (between successive upward crossings): period [s], extremes refined
    by a parabola over ``extremum_fit`` of the period [rad/s], stick time [s] and mean speed
    [rad/s]; columns :data:`CYCLE_COLUMNS` (``steady`` left NaN for the caller)."""
    n = max(cross_t.size - 1, 0)
    table: CycleTable = {name: np.full(n, math.nan) for name in CYCLE_COLUMNS}
    if n == 0:
        return table
    integral = cumulative_trapezoid(w, t)
    at_cross = np.interp(cross_t, t, integral)
    dt = float(np.median(np.diff(t)))
    for k in range(n):
        a, b = int(cross_i[k]), int(cross_i[k + 1])
        period = float(cross_t[k + 1] - cross_t[k])
        m = max(1, int(round(extremum_fit * period / dt)))
        seg = w[a:b]
        i_max = a + int(np.argmax(seg))
        i_min = a + int(np.argmin(seg))
        t_max, v_max = _refine(t, w, i_max, m, a, b, +1)
        t_min, v_min = _refine(t, w, i_min, m, a, b, -1)
        stuck = overlap(phases, float(cross_t[k]), float(cross_t[k + 1]))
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


def stationary_cycles(cyc: CycleTable, *, sigmas: float, tol: float) -> NDArray[np.bool_]:
    """Cycles whose period and extremes agree with the medians of the last half of the
    cycles, within ``max(sigmas * IQR / 1.349, tol * scale)`` (scale: the period, or the
    amplitude for the extremes)."""
    n = cyc["period"].size
    tail = slice(n // 2, n)
    ref = {name: float(np.median(cyc[name][tail])) for name in ("period", "local_max",
                                                               "local_min")}
    amplitude = abs(ref["local_max"] - ref["local_min"])
    scales = {"period": ref["period"], "local_max": amplitude, "local_min": amplitude}
    ok = np.ones(n, dtype=bool)
    for name, value in ref.items():
        x = cyc[name]
        # IQR, not MAD: a rig's cycles may alternate between two shapes, and the MAD of a
        # two-valued sample is the spread of one of its modes
        q25, q75 = np.percentile(x[tail], [25, 75])
        scatter = float(q75 - q25) / _IQR_TO_SIGMA
        limit = max(sigmas * scatter, tol * scales[name])
        ok &= np.abs(x - value) <= limit
    return ok


def drift(cyc: CycleTable, steady: NDArray[np.bool_], *, tol: float) -> str | None:
    """Why the analysed (``steady``) cycles drift, or None.

    The medians of their first and second halves must agree within ``max(4 SE, tol *
    scale)``, SE being the standard error of the difference of two medians (1.2533 sigma
    sqrt(1/n1 + 1/n2), sigma from successive differences, which a trend does not inflate). A
    slow sweep of the period passes the transient test but not this one. With fewer than 8
    cycles, :func:`few_cycles_decay` decides instead.
    """
    idx = np.flatnonzero(steady)
    n = idx.size
    if n < 8:
        return few_cycles_decay(cyc, idx, tol=tol)
    first, second = idx[: n // 2], idx[n - n // 2:]
    amplitude = abs(float(np.median(cyc["local_max"][idx]) - np.median(cyc["local_min"][idx])))
    scales = {"period": float(np.median(cyc["period"][idx])), "local_max": amplitude,
              "local_min": amplitude}
    for name, scale in scales.items():
        x = cyc[name]
        # cycle-to-cycle scatter from successive differences: a trend does not inflate it
        sigma = MAD_TO_SIGMA * float(np.median(np.abs(np.diff(x[idx])))) / math.sqrt(2.0)
        se = 1.2533 * sigma * math.sqrt(1.0 / first.size + 1.0 / second.size)
        limit = max(4.0 * se, tol * scale)
        diff = float(np.median(x[second]) - np.median(x[first]))
        if abs(diff) > limit:
            label = name.replace("_", " ")
            return (f"the {label} drifts: median {np.median(x[first]):.4g} over the first "
                    f"half of the cycles, {np.median(x[second]):.4g} over the second "
                    f"(tolerance {limit:.3g})")
    return None


def few_cycles_decay(cyc: CycleTable, idx: NDArray[np.intp], *, tol: float) -> str | None:
    """Why a handful of cycles (2 to 7) is a decaying (or growing) oscillation, or None.

    With so few cycles the medians of :func:`drift` mean little, and a geometric decay
    inflates the spread that sets the transient test's tolerance. Here the peak-to-peak
    amplitude must not change monotonically by more than ``2 tol`` (relative) from the first
    cycle to the last.
    """
    if idx.size < 2:
        return None
    amplitude = cyc["local_max"][idx] - cyc["local_min"][idx]
    steps = np.diff(amplitude)
    monotone = bool(np.all(steps < 0) or np.all(steps > 0))
    change = float(amplitude[-1] - amplitude[0])
    if monotone and abs(change) > 2.0 * tol * float(np.max(amplitude)):
        kind = "decays" if change < 0 else "grows"
        return (f"the oscillation {kind}: peak-to-peak " + ", ".join(
            f"{a:.3g}" for a in amplitude) + " rad/s over the last cycles (not a steady "
            "vibration; a longer record would show where it settles)")
    return None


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
