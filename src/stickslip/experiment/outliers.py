"""Outliers of a sampled channel: a two-sided Hampel filter, replacement by interpolation, and
the report of what was replaced.

Why two-sided, and the evidence for the thresholds: ``docs/experiment.md``, "Outliers".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DataError
from ..measurement.noise import MAD_TO_SIGMA
from ._samples import FloatArray, IntArray


@dataclass(frozen=True, eq=False)
class OutlierReport:
    """Samples discarded as outliers (and replaced by interpolation).

    Attributes
    ----------
    indices : int array
        Sample indices into the arrays given to :func:`~stickslip.experiment.analyze_record`.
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

    def as_mask(self, n: int, offset: int = 0) -> NDArray[np.bool_]:
        """Boolean mask of the outliers over ``n`` samples starting at index ``offset``."""
        mask = np.zeros(n, dtype=bool)
        mask[self.indices - offset] = True
        return mask

    def to_dict(self) -> dict[str, Any]:
        return {"count": self.count, "fraction": self.fraction, "n_events": len(self.events()),
                "indices": self.indices.tolist(), "times": self.times.tolist(),
                "values": self.values.tolist()}


def hampel(x: ArrayLike, half_width: int, n_sigmas: float = 5.0, *,
           floor: float = 0.0, gap: int | None = None) -> NDArray[np.bool_]:
    """Outlier mask of a two-sided Hampel filter.

    A sample is an outlier when it lies on the same side of, and more than ``n_sigmas``
    scaled MADs away from, both the median of the ``h`` samples before it and the median of
    the ``h`` samples after it (skipping ``gap`` samples next to it; the ends are reflected).
    Unlike a centred window, this keeps flagging a spike that sits on a fast real change of
    the signal, and it never flags a step, ramp or corner (they lie between the two sides'
    levels). Flagged runs grow into neighbours beyond half the threshold (spike flanks).
    Peaks narrower than about h/2 are flagged: h must be small against the real features.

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
        s_all[a:b] = MAD_TO_SIGMA * np.median(np.abs(view - m[:, None]), axis=1)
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


def remove_outliers(t: FloatArray, x: FloatArray, half_width: int, n_sigmas: float, *,
                    noise: float, rel_floor: float, offset: int = 0
                    ) -> tuple[FloatArray, OutlierReport]:
    """Flag the outliers of ``x`` with :func:`hampel` and replace them by linear
    interpolation between the surrounding good samples.

    Parameters
    ----------
    t : array (n,)
        Sample times [s].
    x : array (n,)
        Samples of one channel (rad/s or N m).
    half_width : int
        Hampel half-width h [samples].
    n_sigmas : float
        Hampel threshold in scaled MADs.
    noise : float
        Noise level of x (its unit): the lowest Hampel scale.
    rel_floor : float
        The Hampel scale is also at least this fraction of the 1..99 percentile range of x,
        so that quiet stretches do not turn tiny real wiggles into outliers.
    offset : int
        Index of ``x[0]`` in the caller's arrays (for the report).

    Returns
    -------
    (array (n,), OutlierReport)
        The cleaned samples and what was replaced.

    Raises
    ------
    DataError
        If fewer than two samples are left to interpolate from.
    """
    p1, p99 = np.percentile(x, [1, 99])
    mask = hampel(x, half_width, n_sigmas, floor=max(noise, rel_floor * float(p99 - p1)))
    clean = x.copy()
    if mask.any():
        good = ~mask
        if good.sum() < 2:
            raise DataError("almost every sample was flagged as an outlier; give options.noise "
                            "or a larger options.outlier_window")
        clean[mask] = np.interp(t[mask], t[good], x[good])
    idx = np.flatnonzero(mask)
    report = OutlierReport(indices=(idx + offset).astype(np.intp), times=t[idx], values=x[idx],
                           replaced_by=clean[idx], n_samples=int(x.size))
    return clean, report
