"""Angular velocities from sampled, quantised encoder angles: Savitzky-Golay differentiation.

At every sample a polynomial of degree ``order`` (default 2) is fitted by least squares to the
``window`` = N = 2m + 1 samples centred on it; its derivative there is the velocity. On a
uniform grid this is a zero-lag FIR filter whose error from a bounded quantisation error (one
count q) is at most ``(q/2) sum|w_k|`` = ``3q / (2 N h)`` for order <= 2, also at low speed where
that error is far from white. The default window is the smallest odd N whose worst-case
quantisation error (or, without quantisation, 3 noise standard deviations) is at most
``resolution`` (0.05 rad/s). Non-uniform grids use the same local fit at the actual times.

``docs/measurement.md`` gives the weights, the error bounds, the bias and the smearing at a
stick-slip event, why this method rather than a spline, a Kalman filter or pulse timing, and
the default windows it gives.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .noise import second_difference_noise
from .units import positive_number

#: the second-difference noise estimator, kept under its old name (it lives in .noise)
estimate_noise_std = second_difference_noise

#: default worst-case velocity error of the default window [rad/s] (docs/measurement.md)
DEFAULT_RESOLUTION = 0.05
#: steps equal to this relative tolerance count as uniform sampling (the fast FIR path)
UNIFORM_RTOL = 1e-6
#: largest polynomial order accepted
MAX_ORDER = 6
_MAX_DIVISOR = 16  # smallest step / count tried by estimate_quantum
_CHUNK = 4096  # centres per batch of the non-uniform local fits (bounded memory)
#: most weights (samples x window) a non-uniform grid keeps; beyond, each call refits in chunks
MAX_STORED_WEIGHTS = 20_000_000


def velocity_from_angle(t: ArrayLike, theta: ArrayLike, *, window: int | None = None,
                        order: int = 2, quantum: float | None = None,
                        resolution: float = DEFAULT_RESOLUTION) -> NDArray[np.float64]:
    """Angular velocity [rad/s] from sampled angles by Savitzky-Golay differentiation.

    Parameters
    ----------
    t : array (n,)
        Sample times [s], strictly increasing.
    theta : array (n,)
        Angles [rad] (encoder counts converted to rad, possibly with noise).
    window : int, optional
        Odd number of samples N of the local fit, ``order + 1 <= N <= n``. Default: chosen from
        the quantisation step (or noise level) and the sample step, see
        :func:`default_window`.
    order : int
        Degree of the local polynomial (1..6); 2 is the usual choice, 4 removes the
        theta''' bias at 2.6 times the noise gain.
    quantum : float, optional
        Encoder count q [rad] for the default window; detected from the data if omitted.
    resolution : float
        Target worst-case velocity error [rad/s] of the default window.

    Returns
    -------
    array (n,)
        omega [rad/s] at the sample times (zero lag; the bias: docs/measurement.md).

    Raises
    ------
    InputError
        For arrays of different shape, non-finite values, times not strictly increasing, or an
        invalid ``window`` / ``order`` (names the argument).
    """
    t_arr, th = _check_signal(t, theta)
    order = _check_order(order)
    if window is None:
        window = default_window(t_arr, th, order=order, quantum=quantum, resolution=resolution)
    return SavitzkyGolay(t_arr, window, order, checked=True)(th)


class SavitzkyGolay:
    """The Savitzky-Golay derivative on one time grid, prepared once and applied to many
    angle series (identification differentiates the simulated angles at every evaluation).

    Everything that depends only on the times and the window (the check of the grid, the
    filter weights, the local fits at the ends, on a non-uniform grid the weights of every
    sample) is computed here; a call costs one pass of a ``window``-tap filter over the
    samples, O(n window), linear in the number of samples.

    Parameters
    ----------
    t : array (n,)
        Sample times [s], strictly increasing.
    window : int
        Odd number of samples N of the local fits, ``order + 1 <= N <= n``.
    order : int
        Degree of the local polynomial (1..6).

    Calling the object with angles [rad] (n,) gives the velocities [rad/s] (n,); the same
    numbers as :func:`velocity_from_angle` with this window (``mode="interp"`` of
    ``scipy.signal.savgol_filter`` on a uniform grid: the first and last N // 2 samples take
    the derivative of the polynomial fitted to the first or last N samples).
    """

    def __init__(self, t: ArrayLike, window: int, order: int = 2, *,
                 checked: bool = False) -> None:
        if checked:
            t_arr = np.asarray(t, dtype=float)
        else:
            t_arr, _ = _check_signal(t, np.zeros(np.shape(t)))
            order = _check_order(order)
        self.window = _check_window(window, order, t_arr.size)
        self.order = order
        self.size = t_arr.size
        steps = np.diff(t_arr)
        h = float(np.median(steps))
        self.uniform = float(np.max(np.abs(steps - h))) <= UNIFORM_RTOL * h
        m = self.window // 2
        if self.uniform:
            # interior: one FIR filter; the ends: the derivative of the end fits at the first
            # and last m samples, linear maps of the first and last N samples
            self._taps = _interior_weights(self.window, order, h)[::-1].copy()
            local = (np.arange(self.window) - m).astype(float) * h
            self._head = _fit_derivative_weights(local, local[:m], order)
            self._tail = _fit_derivative_weights(local, local[m + 1:], order)
            self._weights = None
        elif self.size * self.window <= MAX_STORED_WEIGHTS:
            self._weights = _local_fit_weights(t_arr, self.window, order, 0, self.size)
        else:  # a very long irregular record: keep the times, refit in chunks at each call
            self._weights = None
            self._t = t_arr

    def __call__(self, theta: ArrayLike) -> NDArray[np.float64]:
        th = np.asarray(theta, dtype=float)
        if th.shape != (self.size,):
            raise InputError(f"theta has shape {th.shape}; this differentiator was prepared "
                             f"for {self.size} samples")
        n, w, m = self.size, self.window, self.window // 2
        if not self.uniform:
            if self._weights is not None:
                return _apply_local_weights(self._weights, th, w)
            out = np.empty(n)
            for lo in range(0, n, _CHUNK):
                hi = min(n, lo + _CHUNK)
                weights = _local_fit_weights(self._t, w, self.order, lo, hi)
                starts = np.clip(np.arange(lo, hi) - m, 0, n - w)
                out[lo:hi] = np.einsum("cn,cn->c", weights, _windows(th, w)[starts]) \
                    - _offset_correction(weights, th[lo:hi])
            return out
        out = np.empty(n)
        out[m:n - m] = np.convolve(th, self._taps, mode="valid") \
            - _offset_correction(self._taps, th[m:n - m])
        out[:m] = self._head @ th[:w] - _offset_correction(self._head, th[:m])
        out[n - m:] = self._tail @ th[n - w:] - _offset_correction(self._tail, th[n - m:])
        return out

    def noise_gain(self) -> float:
        """sum of the squared weights of all rows, trace(W W^T) [1/s^2]: white angle noise of
        variance s^2 gives velocities whose variances sum to s^2 times this."""
        if self.uniform:
            n, m = self.size, self.window // 2
            return float((n - 2 * m) * np.sum(self._taps ** 2) + np.sum(self._head ** 2)
                         + np.sum(self._tail ** 2))
        if self._weights is not None:
            return float(np.sum(self._weights ** 2))
        return float(sum(np.sum(_local_fit_weights(self._t, self.window, self.order, lo,
                                                   min(self.size, lo + _CHUNK)) ** 2)
                         for lo in range(0, self.size, _CHUNK)))

    def transpose(self, values: ArrayLike) -> NDArray[np.float64]:
        """W^T v for the linear map W (angles -> velocities) this object applies: how the
        velocity residuals' sensitivities look in angle space, where the measurement errors
        live (:func:`stickslip.identify.covariance.measurement_covariance`). ``values``:
        (n,) or (n, p), columns mapped one by one."""
        v = np.asarray(values, dtype=float)
        if v.shape[0] != self.size:
            raise InputError(f"values have {v.shape[0]} rows; this differentiator was prepared "
                             f"for {self.size} samples")
        if v.ndim == 2:
            return np.column_stack([self.transpose(v[:, k]) for k in range(v.shape[1])]) \
                if v.shape[1] else np.zeros((self.size, 0))
        n, w, m = self.size, self.window, self.window // 2
        out = np.zeros(n)
        if self.uniform:
            taps = self._taps[::-1]
            out += np.convolve(v[m:n - m], taps, mode="full")
            out[m:n - m] -= taps.sum() * v[m:n - m]
            out[:w] += self._head.T @ v[:m]
            out[:m] -= self._head.sum(axis=1) * v[:m]
            out[n - w:] += self._tail.T @ v[n - m:]
            out[n - m:] -= self._tail.sum(axis=1) * v[n - m:]
            return out
        for lo in range(0, n, _CHUNK):
            hi = min(n, lo + _CHUNK)
            weights = self._weights[lo:hi] if self._weights is not None \
                else _local_fit_weights(self._t, w, self.order, lo, hi)
            starts = np.clip(np.arange(lo, hi) - m, 0, n - w)
            for k in range(w):
                np.add.at(out, starts + k, weights[:, k] * v[lo:hi])
            out[lo:hi] -= weights.sum(axis=1) * v[lo:hi]
        return out


def velocity_error_bounds(window: int, dt: float, *, order: int = 2, quantum: float = 0.0,
                          noise_std: float = 0.0) -> tuple[float, float]:
    """Interior error figures of the Savitzky-Golay derivative on a uniform grid.

    Parameters
    ----------
    window : int
        Odd window length N.
    dt : float
        Sample step h [s].
    order : int
        Polynomial degree.
    quantum : float
        Encoder count q [rad] (error of each angle in an interval of width q).
    noise_std : float
        Standard deviation of white angle noise [rad].

    Returns
    -------
    (float, float)
        Worst-case velocity error from quantisation, (q/2) sum|w_k| [rad/s], and the standard
        deviation of the velocity error from noise, noise_std sqrt(sum w_k^2) [rad/s]. For
        order <= 2: 3q / (2 N h) and noise_std / (h sqrt(S_2)).
    """
    order = _check_order(order)
    window = _check_window(window, order, None)
    dt = positive_number("dt", dt)
    weights = _interior_weights(window, order, dt)
    return (0.5 * float(quantum) * float(np.sum(np.abs(weights))),
            float(noise_std) * float(np.sqrt(np.sum(weights ** 2))))


def default_window(t: ArrayLike, theta: ArrayLike, *, order: int = 2,
                   quantum: float | None = None, resolution: float = DEFAULT_RESOLUTION
                   ) -> int:
    """The default window length N of :func:`velocity_from_angle` (see the module docstring).

    Parameters
    ----------
    t, theta : arrays (n,)
        Sample times [s] and angles [rad].
    order : int
        Polynomial degree.
    quantum : float, optional
        Encoder count [rad]; detected with :func:`estimate_quantum` if omitted.
    resolution : float
        Target worst-case velocity error [rad/s].

    Returns
    -------
    int
        Odd N, at least max(order + 2, 5) and at most n (the largest odd number <= n).

    Raises
    ------
    InputError
        If there are fewer than order + 2 samples, or for invalid arguments.
    """
    t_arr, th = _check_signal(t, theta)
    order = _check_order(order)
    resolution = positive_number("resolution", resolution)
    n = t_arr.size
    n_max = n if n % 2 else n - 1
    n_min = max(order + 2, 5)
    n_min += 1 - n_min % 2
    if n_max < order + 2:
        raise InputError(f"{n} samples are too few for a velocity estimate of order {order}; "
                         f"at least {order + 2 + (order + 1) % 2} are needed")
    h = float(np.median(np.diff(t_arr)))
    q = estimate_quantum(th) if quantum is None else positive_number("quantum", quantum)
    if q is not None:
        def error(window: int) -> float:
            return 0.5 * q * float(np.sum(np.abs(_interior_weights(window, order, h))))
        # closed form for order <= 2 (3q / (2Nh)); a start for higher orders
        start = int(math.ceil(1.5 * q / (h * resolution)))
    else:
        sigma = second_difference_noise(th)

        def error(window: int) -> float:
            return 3.0 * sigma * float(np.sqrt(np.sum(_interior_weights(window, order, h) ** 2)))
        # S_2 ~ N^3 / 12 >= (3 sigma / (h r))^2 for order <= 2
        start = int(math.ceil((12.0 * (3.0 * sigma / (h * resolution)) ** 2) ** (1.0 / 3.0)))
    window = min(max(start, n_min), n_max)
    window += 1 - window % 2
    window = min(window, n_max)
    # the weights of higher orders are larger: grow until the target is met (or n is reached)
    while window < n_max and error(window) > resolution:
        window = min(n_max, window + max(2, 2 * (window // 20)))
    return max(window, min(n_min, n_max))


def estimate_quantum(theta: ArrayLike) -> float | None:
    """The encoder count q [rad] of quantised angles, or None if they are not quantised.

    q is the largest divisor smallest_step / j (j = 1..16) of the smallest positive step
    between consecutive samples of which every step is an integer multiple (to 1e-6 of q);
    noise on top of the counts, or unquantised data, give None.
    """
    th = np.asarray(theta, dtype=float).ravel()
    if th.size < 2 or not np.all(np.isfinite(th)):
        return None
    steps = np.abs(np.diff(th))
    # differences of values k q carry rounding of order eps |theta|; ignore steps below it
    floor = 1e-12 * max(1.0, float(np.max(np.abs(th))))
    steps = steps[steps > floor]
    if steps.size == 0:
        return None
    smallest = float(np.min(steps))
    # a fast disc may never move by a single count between samples (steps of 2 and 3 counts):
    # the count is then a divisor of the smallest step
    for divisor in range(1, _MAX_DIVISOR + 1):
        q = smallest / divisor
        ratio = steps / q
        if float(np.max(np.abs(ratio - np.round(ratio)))) <= 1e-6:
            return q
    return None


# -- internals ------------------------------------------------------------------------------
def _interior_weights(window: int, order: int, h: float) -> NDArray[np.float64]:
    from scipy.signal import savgol_coeffs

    weights: NDArray[np.float64] = savgol_coeffs(window, order, deriv=1, delta=h, use="dot")
    return weights


def _fit_derivative_weights(tau: NDArray[np.float64], at: NDArray[np.float64], order: int
                            ) -> NDArray[np.float64]:
    """Rows mapping samples at local times ``tau`` [s] to the derivative, at the times ``at``,
    of their least-squares polynomial of degree ``order``."""
    scale = float(np.max(np.abs(tau))) or 1.0  # conditioning: local times in [-1, 1]
    basis = np.vander(tau / scale, order + 1, increasing=True)
    coefficients = np.linalg.pinv(basis)  # (order + 1, N): samples -> coefficients
    powers = np.arange(1, order + 1)
    slope = powers * (at[:, None] / scale) ** (powers - 1) / scale  # d/dt of t^p at ``at``
    weights: NDArray[np.float64] = slope @ coefficients[1:]
    return weights


def _local_fit_weights(t: NDArray[np.float64], window: int, order: int, lo: int, hi: int
                       ) -> NDArray[np.float64]:
    """Derivative weights (hi - lo, window) of the local fits of the samples lo .. hi - 1 on
    any grid: the row of sample c applies to the ``window`` samples starting at
    ``clip(c - m, 0, n - window)``."""
    n = t.size
    m = window // 2
    scale = m * float(np.median(np.diff(t)))  # local times scaled to about [-1, 1]
    powers = np.arange(order + 1)
    offsets = np.arange(window)
    weights = np.empty((hi - lo, window))
    for c0 in range(lo, hi, _CHUNK):
        centres = np.arange(c0, min(hi, c0 + _CHUNK))
        starts = np.clip(centres - m, 0, n - window)
        tau = (t[starts[:, None] + offsets[None, :]] - t[centres][:, None]) / scale
        basis = tau[..., None] ** powers  # (c, N, order + 1)
        gram = np.einsum("cnp,cnq->cpq", basis, basis)
        # the slope at the centre (tau = 0) is the coefficient of tau^1: row 1 of
        # gram^-1 basis^T
        unit = np.zeros((centres.size, order + 1, 1))
        unit[:, 1, 0] = 1.0
        row = np.linalg.solve(gram, unit)[..., 0]  # gram is symmetric
        weights[centres - lo] = np.einsum("cp,cnp->cn", row, basis) / scale
    return weights


def _windows(theta: NDArray[np.float64], window: int) -> NDArray[np.float64]:
    """The ``window``-sample stretches of ``theta``, one per start (a view, no copy)."""
    from numpy.lib.stride_tricks import sliding_window_view

    view: NDArray[np.float64] = sliding_window_view(theta, window)
    return view


def _apply_local_weights(weights: NDArray[np.float64], theta: NDArray[np.float64],
                         window: int) -> NDArray[np.float64]:
    """sum_k weights[c, k] theta[start_c + k] for every sample c (see
    :func:`_local_fit_weights`)."""
    n = theta.size
    m = window // 2
    out = np.empty(n)
    out[m:n - m] = np.einsum("cn,cn->c", weights[m:n - m], _windows(theta, window))
    out[:m] = weights[:m] @ theta[:window]
    out[n - m:] = weights[n - m:] @ theta[n - window:]
    out -= _offset_correction(weights, theta)
    return out


def _offset_correction(weights: NDArray[np.float64], theta: NDArray[np.float64]
                       ) -> NDArray[np.float64]:
    """What the rounding of the weights makes of the angles' offset: a derivative's weights
    sum to zero in exact arithmetic, not in floating point, and angles far from zero (many
    turns) would carry that rounding times |theta| into the velocity."""
    correction: NDArray[np.float64] = weights.sum(axis=-1) * theta
    return correction


def _check_signal(t: ArrayLike, theta: ArrayLike
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    try:
        t_arr = np.asarray(t, dtype=float)
        th = np.asarray(theta, dtype=float)
    except (TypeError, ValueError):
        raise InputError("t and theta must be arrays of numbers") from None
    if t_arr.ndim != 1 or th.shape != t_arr.shape:
        raise InputError(f"t and theta must be 1-D arrays of equal length; got shapes "
                         f"{t_arr.shape} and {th.shape}")
    if t_arr.size < 2:
        raise InputError(f"t has {t_arr.size} samples; at least 2 are needed")
    for name, arr in (("t", t_arr), ("theta", th)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            k = int(bad[0])
            raise InputError(f"{name}[{k}] = {float(arr[k])!r} is not finite")
    back = np.flatnonzero(np.diff(t_arr) <= 0)
    if back.size:
        k = int(back[0]) + 1
        raise InputError(f"t must increase strictly; t[{k}] = {float(t_arr[k])!r} s follows "
                         f"t[{k - 1}] = {float(t_arr[k - 1])!r} s")
    return t_arr, th


def _check_order(order: Any) -> int:
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) \
            or not 1 <= order <= MAX_ORDER:
        raise InputError(f"order = {order!r} must be an integer in [1, {MAX_ORDER}]")
    return int(order)


def _check_window(window: Any, order: int, n: int | None) -> int:
    if isinstance(window, bool) or not isinstance(window, (int, np.integer)):
        raise InputError(f"window = {window!r} must be an odd integer number of samples")
    window = int(window)
    if window % 2 == 0:
        raise InputError(f"window = {window} must be odd (a window centred on each sample)")
    if window < order + 1:
        raise InputError(f"window = {window} must be at least order + 1 = {order + 1}")
    if n is not None and window > n:
        raise InputError(f"window = {window} is longer than the {n} samples")
    return window
