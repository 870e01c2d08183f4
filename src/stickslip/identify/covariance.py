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

import functools
from typing import Any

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
                   segment_sizes: list[int], dof: int) -> tuple[NDArray[np.float64], int]:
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
        Residual entries per recording. Rows after them are residuals of known unit variance
        (the measured starts of the pieces), counted as such.
    dof : int
        Residual degrees of freedom n - p (the small-sample factor n / dof).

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
    known = jac[start:]  # rows after the recordings': errors of unit variance (measured starts)
    meat += known.T @ known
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


#: Fourier terms of the quantisation covariance (the tail beyond K holds 6 / (pi^2 K) of it)
QUANTISATION_TERMS = 64


def quantisation_meat(g: NDArray[np.float64], theta: NDArray[np.float64],
                      quantum: float, terms: int = QUANTISATION_TERMS) -> NDArray[np.float64]:
    """G^T C G for the quantisation error of one encoder.

    A recorded angle is floor((theta + c) / q) q: its error, less its mean -q/2, is
    -q s((theta + c) / q) with the sawtooth s(x) = frac(x) - 1/2, a deterministic function of
    the true angle. Over the encoder's unknown phase c (uniform in one count) the errors of
    two samples have the covariance q^2 B_2(frac((theta_i - theta_j) / q)) / 2, B_2(t) =
    t^2 - t + 1/6 (for a disc at rest, q^2 / 12 between all its samples; between samples a
    fraction of a count apart, less, or negative), whose Fourier series is
    q^2 / (2 pi^2) sum_k cos(2 pi k (theta_i - theta_j) / q) / k^2. So

        G^T C G = q^2 / (2 pi^2) sum_k Re(S_k S_k^H) / k^2,
        S_k = sum_i G_i e^{2 pi i k theta_i / q},

    linear in the number of samples. Left out (the white-noise or Newey-West covariance alone),
    this long-range, deterministic part made standard errors several times too small when the
    quantisation dominates the noise (docs/identification.md).

    Parameters
    ----------
    g : array (n, p)
        Sensitivities in angle space (J for angle residuals, W^T J for filtered velocities).
    theta : array (n,)
        The true angle of every sample [rad] (the fitted model's).
    quantum : float
        Encoder count q [rad].
    terms : int
        Fourier terms K.

    Returns
    -------
    array (p, p)
    """
    k = np.arange(1, terms + 1)
    phases = np.exp(2j * np.pi * np.outer(theta / quantum, k))  # (n, K)
    sums = g.T @ phases  # (p, K): S_k as columns
    weighted = sums / k  # S_k / k
    meat: NDArray[np.float64] = quantum ** 2 / (2 * np.pi ** 2) * np.real(
        weighted @ weighted.conj().T)
    return meat


def quantisation_power(operator: Any, theta: NDArray[np.float64], quantum: float,
                       terms: int = QUANTISATION_TERMS) -> float:
    """Expected sum over the samples of the squared quantisation error after the filter
    ``operator`` (identity if None): trace(W C W^T) with C of :func:`quantisation_meat`
    [rad^2, or (rad/s)^2 for velocities]."""
    total = 0.0
    for k in range(1, terms + 1):
        wave = np.exp(2j * np.pi * k * theta / quantum)
        if operator is not None:
            wave = operator(wave.real) + 1j * operator(wave.imag)
        total += float(np.sum(np.abs(wave) ** 2)) / k ** 2
    return quantum ** 2 / (2 * np.pi ** 2) * total


def measurement_covariance(jac: NDArray[np.float64], residual: NDArray[np.float64],
                           blocks: list[ErrorBlock], dof: int) -> NDArray[np.float64]:
    """Covariance of least-squares estimates from the structure of the measurement errors.

    The recorded angles carry white noise (variance s^2, estimated per channel from the
    residuals) and the quantisation error of their encoder (:func:`quantisation_meat`); a
    velocity residual is a known linear filter W of the angle errors (Savitzky-Golay), so its
    errors have covariance W Sigma W^T. The sandwich is then exact for that error model:
    J^T W Sigma W^T J = G^T Sigma G with G = W^T J, the sensitivities taken back to angle
    space. Newey-West cannot do this for velocities: the derivative filter makes the errors'
    long-run variance nearly zero (a high-pass has no power at frequency 0), which a
    truncated positive lag window does not see, and it gave standard errors about five times
    the actual spread (docs/identification.md).

    Parameters
    ----------
    jac : array (n, p)
        Jacobian of the residuals.
    residual : array (n,)
        Residuals at the optimum.
    blocks : list of ErrorBlock
        One per channel of every piece, covering the residual rows.
    dof : int
        Residual degrees of freedom (small-sample factor n / dof).

    Returns
    -------
    array (p, p)
    """
    n, p = jac.shape
    bread = np.linalg.inv(jac.T @ jac)
    mapped = [block.to_angles(jac[block.rows]) for block in blocks]
    # white-noise variance per channel: the residual power less the expected power of the
    # quantisation error, over the filters' noise gain
    variance = {block.channel: block.variance for block in blocks
                if block.variance is not None}
    for channel in {block.channel for block in blocks if block.variance is None}:
        mine = [block for block in blocks if block.channel == channel]
        power = sum(float(np.sum(residual[block.rows] ** 2)) - block.quantisation_power()
                    for block in mine)
        gain = sum(block.gain for block in mine)
        variance[channel] = max(power / gain, 0.0) if gain > 0 else 0.0
    meat = np.zeros((p, p))
    for block, g in zip(blocks, mapped, strict=True):
        meat += variance[block.channel] * (g.T @ g)
        if block.quantum is not None and block.theta is not None:
            meat += quantisation_meat(g, block.theta, block.quantum)
    result: NDArray[np.float64] = n / dof * bread @ meat @ bread
    return result


#: residual power above this multiple of what the measurement noise explains: model misfit
MISFIT_LIMIT = 4.0


def misfit_ratio(residual: NDArray[np.float64], blocks: list[ErrorBlock]) -> float:
    """Residual power over the power the measurement errors alone would give (white angle
    noise of the variance found in the recorded angles themselves, plus the quantisation),
    over the recordings' rows. About 1 when the model fits to the noise; well above
    :data:`MISFIT_LIMIT` the residuals are model error (a wrong law, a parameter held at a
    wrong value), correlated in ways no error model foresees, and the measurement
    covariance would be far too small: the fit falls back to Newey-West."""
    actual = expected = 0.0
    for block in blocks:
        if block.data_noise is None:
            continue
        actual += float(np.sum(residual[block.rows] ** 2))
        expected += block.data_noise * block.gain + block.quantisation_power()
    return actual / expected if expected > 0 else 1.0


class ErrorBlock:
    """The residual rows of one channel of one piece and how its errors arise.

    Attributes
    ----------
    rows : slice
        Rows of the residual vector.
    channel : int
        0 top, 1 monitored inertia (noise is estimated per channel); another number for rows
        of known ``variance`` (the measured starts of the pieces).
    operator : object or None
        The filter from angles to the residual (``transpose(J)``, ``noise_gain()`` and a
        call, a :class:`~stickslip.measurement.differentiate.SavitzkyGolay`), None for
        angles.
    theta : array or None
        The true angle of every sample [rad] (the fitted model's), for the quantisation.
    quantum : float or None
        Encoder count [rad]; None: no quantisation term.
    weight : float
        The residual weight of the channel.
    variance : float or None
        The error variance of rows whose errors are known (not estimated from them).
    data_noise : float or None
        The white-noise variance of the recorded angles [rad^2], from the data alone (for
        :func:`misfit_ratio`).
    """

    def __init__(self, rows: slice, channel: int, operator: Any, theta: Any,
                 quantum: float | None, weight: float = 1.0,
                 variance: float | None = None, data_noise: float | None = None) -> None:
        self.rows, self.channel, self.operator = rows, channel, operator
        self.theta, self.quantum, self.weight = theta, quantum, weight
        #: variance of the white angle noise [rad^2] found in the recorded angles themselves
        self.data_noise = data_noise
        #: a known error variance (rows already divided by their standard deviation: 1)
        self.variance = variance
        size = rows.stop - rows.start
        self.gain = weight ** 2 * (operator.noise_gain() if operator is not None else size)

    def to_angles(self, jac: NDArray[np.float64]) -> NDArray[np.float64]:
        """W^T J of the block's rows (J itself for angle residuals), times the weight."""
        mapped = self.operator.transpose(jac) if self.operator is not None else jac
        return np.asarray(mapped, dtype=float) * self.weight

    @functools.cached_property
    def _quantisation_power(self) -> float:
        if self.quantum is None or self.theta is None:
            return 0.0
        return self.weight ** 2 * quantisation_power(self.operator, self.theta, self.quantum)

    def quantisation_power(self) -> float:
        """Expected squared quantisation error summed over the rows, weighted (computed
        once: 64 filtered waves)."""
        return self._quantisation_power
