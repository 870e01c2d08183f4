"""Standard errors of least-squares estimates when the residuals are autocorrelated.

Encoder quantisation is not white noise: while a disc sticks or turns slowly its angle stays
on one count for many samples, and the classical covariance s^2 (J^T J)^-1 comes out too
small. :func:`hac_covariance` is the Newey-West heteroscedasticity- and
autocorrelation-consistent sandwich (Newey and West, Econometrica 55, 1987)::

    (J^T J)^-1 S (J^T J)^-1,
    S = sum_{l=0..L} w_l sum_t r_t r_(t-l) (J_t J_(t-l)^T + J_(t-l) J_t^T),  w_l = 1 - l/(L+1)

(the l = 0 term counted once), with L the lag at which the residual autocorrelation has fallen
below 0.05 (:func:`correlation_lag`). For white errors it reduces to the classical estimate.
The Bartlett weights are those of a box filter convolved with itself, so S is computed as
B^T B / (L + 1) with B_t the sums of L + 1 consecutive scores (zero beyond the ends): the same
number in O(n p^2) instead of O(n p^2 L) (L reaches thousands of samples at 1 kHz).
How it performs on velocity and angle residuals is in ``docs/identification.md``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: autocorrelation below which residuals count as uncorrelated (sets the lag L)
CORRELATION_FLOOR = 0.05


def correlation_lag(series: NDArray[np.float64], limit: int) -> int:
    """First lag (in samples, at most ``limit``) at which the autocorrelation of ``series``
    falls below :data:`CORRELATION_FLOOR`; 0 for a constant series."""
    x = series - series.mean()
    n = x.size
    # autocorrelation by FFT, zero-padded to 2n so that it is not circular
    spectrum = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spectrum * np.conj(spectrum))[:n]
    if acf[0] <= 0:
        return 0
    acf /= acf[0]
    below = np.flatnonzero(acf[1:limit + 1] < CORRELATION_FLOOR)
    return int(below[0]) + 1 if below.size else limit


def hac_covariance(jac: NDArray[np.float64], residual: NDArray[np.float64],
                   segment_sizes: list[int], dof: int,
                   extra_meat: NDArray[np.float64] | None = None
                   ) -> tuple[NDArray[np.float64], int]:
    """Newey-West covariance of least-squares estimates for autocorrelated residuals.

    Parameters
    ----------
    jac : array (n, p)
        Jacobian of the residuals in the optimiser's variables.
    residual : array (n,)
        Residuals at the optimum; they stack time series, each recording's upper-disc then
        lower-disc channel (``segment_sizes`` entries per recording, two equal halves). Lags
        never cross a channel boundary.
    segment_sizes : list of int
        Residual entries per recording.
    dof : int
        Residual degrees of freedom n - p (the small-sample factor n / dof).
    extra_meat : array (p, p), optional
        A known part of the error covariance, J^T Sigma J, added to the estimated one (the
        encoder quantisation of angle residuals, :func:`quantisation_meat`).

    Returns
    -------
    (array (p, p), int)
        The covariance (in the optimiser's variables) and the lag L used.

    Raises
    ------
    numpy.linalg.LinAlgError
        If J^T J is singular.
    """
    n, p = jac.shape
    bread = np.linalg.inv(jac.T @ jac)
    channels: list[slice] = []
    start = 0
    for size in segment_sizes:
        half = size // 2
        channels += [slice(start, start + half), slice(start + half, start + size)]
        start += size
    lag = max(correlation_lag(residual[c], max((c.stop - c.start) // 4, 1)) for c in channels)
    scores = jac * residual[:, None]
    meat = np.zeros((p, p))
    for c in channels:
        sums = _running_sums(scores[c], lag + 1)
        meat += sums.T @ sums
    meat /= lag + 1.0
    if extra_meat is not None:
        meat = meat + extra_meat
    scale = n / dof  # small-sample correction, as s^2 uses n - p
    return scale * bread @ meat @ bread, lag


def _running_sums(scores: NDArray[np.float64], width: int) -> NDArray[np.float64]:
    """Sums of ``width`` consecutive rows of ``scores`` (n, p), one per end position
    t = 0 .. n + width - 2, the rows outside 0 .. n - 1 counted as zero: (n + width - 1, p).

    Every pair of rows (t, t - l) with |l| < width then meets in exactly width - |l| of the
    sums, so sum_t B_t B_t^T = sum_l (width - |l|) Gamma_l, the Bartlett-weighted sum."""
    n, p = scores.shape
    padded = np.zeros((n + 2 * width - 1, p))
    padded[width:width + n] = scores
    cumulative = np.cumsum(padded, axis=0)
    sums: NDArray[np.float64] = cumulative[width:] - cumulative[:-width]
    return sums


def quantisation_meat(jac: NDArray[np.float64], dwell: NDArray[np.int64],
                      quantum: NDArray[np.float64]) -> NDArray[np.float64]:
    """J^T Sigma_q J of the quantisation error of angle residuals.

    A recorded angle is floor(theta / q) q: its error is the same for every sample in which
    the true angle stays on one count (a ``dwell``: thousands of samples while a disc
    sticks), with variance q^2 / 12, and independent from one dwell to the next. The
    Newey-West lag, chosen where the autocorrelation of all residuals falls below 0.05, misses
    this long-range part when white noise dominates the autocorrelation; left out, it made
    the standard errors of angle fits several times too small (docs/identification.md).

    Parameters
    ----------
    jac : array (n, p)
        Jacobian of the residuals.
    dwell : array (n,) of int
        Label of the dwell of every residual row, equal for consecutive rows on one count;
        -1 for rows without quantisation.
    quantum : array (n,)
        Encoder count q [rad] of every row.

    Returns
    -------
    array (p, p)
        sum over dwells of (q^2 / 12) g g^T, g the sum of the dwell's Jacobian rows.
    """
    rows = np.flatnonzero(dwell >= 0)
    if rows.size == 0:
        return np.zeros((jac.shape[1], jac.shape[1]))
    labels = dwell[rows]
    # a new dwell wherever the label or the row sequence breaks
    starts = np.flatnonzero(np.concatenate([[True], (np.diff(labels) != 0)
                                            | (np.diff(rows) != 1)]))
    sums = np.add.reduceat(jac[rows], starts, axis=0)
    weights = quantum[rows[starts]] ** 2 / 12.0
    meat: NDArray[np.float64] = (sums * weights[:, None]).T @ sums
    return meat
