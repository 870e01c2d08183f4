"""Sampled signals of a recording: validation, level crossings and integrals.

The helpers the analysis steps share. Arrays are 1-D float64; times in s, the other channels
in their SI unit (rad/s, N m).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DataError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: fewest samples of a record (or of what is left of it) worth analysing
MIN_SAMPLES = 20


def as_samples(name: str, x: ArrayLike) -> FloatArray:
    """``x`` as a finite 1-D float array; :class:`DataError` naming ``name`` otherwise."""
    if isinstance(x, (str, bytes)):
        raise DataError(f"{name} is not numeric: text")
    try:
        arr = np.asarray(x, dtype=float)
    except OverflowError:
        raise DataError(f"{name} holds a number too large for a floating-point number") \
            from None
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


def check_time(t: FloatArray) -> None:
    """Sample times [s]: at least 2, strictly increasing, no gap over 10 sample intervals."""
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


def crossing_time(t: FloatArray, a: FloatArray, i: int, level: float) -> float:
    """Time [s] at which the segment between samples i and i + 1 crosses level (linear)."""
    da = a[i + 1] - a[i]
    frac = (level - a[i]) / da if da != 0 else 0.5
    return float(t[i] + min(max(frac, 0.0), 1.0) * (t[i + 1] - t[i]))


def cumulative_trapezoid(y: FloatArray, x: FloatArray) -> FloatArray:
    """Running trapezoidal integral of y over x, 0 at the first sample."""
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))
    return out


def trapezoid(y: FloatArray, x: FloatArray) -> float:
    """Trapezoidal integral of y over x."""
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def nanmean(x: ArrayLike) -> float:
    """Mean of the finite values (NaN if there are none)."""
    arr = np.asarray(x, dtype=float)
    arr = arr[np.isfinite(arr)]
    return float(arr.mean()) if arr.size else math.nan


def nanstd(x: ArrayLike) -> float:
    """Sample standard deviation (ddof = 1) of the finite values (NaN for fewer than 2)."""
    arr = np.asarray(x, dtype=float)
    arr = arr[np.isfinite(arr)]
    return float(arr.std(ddof=1)) if arr.size > 1 else math.nan
