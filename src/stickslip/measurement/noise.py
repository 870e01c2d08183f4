"""Noise level of a sampled signal, estimated from the signal itself.

Two estimators, for two kinds of noise (the evidence is in ``docs/measurement.md``):

* :func:`second_difference_noise`, for white noise on samples: the robust standard deviation
  of the second differences over sqrt(6);
* :func:`two_window_noise`, for the error of a velocity differentiated from encoder angles,
  which is filtered and quantised, not white: the robust spread of the difference between the
  Savitzky-Golay derivative and one over a three times longer window.

Both are robust (a scaled median absolute deviation), so the few samples that spikes and
stick/slip corners touch do not inflate them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

#: 1 / Phi^-1(3/4): the scaled MAD, MAD_TO_SIGMA * MAD, is the standard deviation of
#: Gaussian data
MAD_TO_SIGMA = 1.4826


def robust_std(x: ArrayLike) -> float:
    """Scaled median absolute deviation ``1.4826 median |x - median x|`` (unit of x).

    Equal to the standard deviation for Gaussian data, insensitive to a minority of outliers.
    """
    arr = np.asarray(x, dtype=float).ravel()
    return MAD_TO_SIGMA * float(np.median(np.abs(arr - np.median(arr))))


def second_difference_noise(x: ArrayLike) -> float:
    """Robust standard deviation of white noise on a sampled signal (unit of x).

    For white noise of standard deviation sigma, ``x[k+1] - 2 x[k] + x[k-1]`` has standard
    deviation ``sigma sqrt(6)``; a smooth signal adds only ``x'' dt^2`` per sample, negligible
    at the sampling rates of a rig.

    Parameters
    ----------
    x : array (n,)
        Samples (angles [rad], speeds [rad/s], torques [N m], ...), uniformly spaced.

    Returns
    -------
    float
        sigma, in the unit of x; 0 for fewer than 3 samples.
    """
    arr = np.asarray(x, dtype=float).ravel()
    if arr.size < 3:
        return 0.0
    d2 = np.diff(arr, 2)
    mad = float(np.median(np.abs(d2 - np.median(d2))))
    return MAD_TO_SIGMA * mad / math.sqrt(6.0)


def two_window_noise(t: ArrayLike, theta: ArrayLike, window: int, *,
                     omega: ArrayLike | None = None) -> float | None:
    """Noise level [rad/s] of the Savitzky-Golay velocity of encoder angles.

    The robust spread (:func:`robust_std`) of the difference between the derivative over
    ``window`` samples and the derivative over about three times as many (the next odd number
    from ``3 window``), which carries much less of the filtered quantisation error.

    Parameters
    ----------
    t : array (n,)
        Sample times [s].
    theta : array (n,)
        Angles [rad].
    window : int
        Odd window of the velocity whose noise is wanted [samples].
    omega : array (n,), optional
        That velocity [rad/s] if already computed (saves one differentiation).

    Returns
    -------
    float or None
        The noise level [rad/s]; None when the record holds no more than two long windows, or
        the difference is exactly zero (nothing to estimate from).
    """
    # imported here: differentiate itself uses second_difference_noise for its default window
    from .differentiate import velocity_from_angle

    t_arr = np.asarray(t, dtype=float)
    wide = 3 * window if (3 * window) % 2 else 3 * window + 1
    if t_arr.size <= 2 * wide:
        return None
    fine = velocity_from_angle(t_arr, theta, window=window) if omega is None \
        else np.asarray(omega, dtype=float)
    coarse = velocity_from_angle(t_arr, theta, window=wide)
    noise = robust_std(fine - coarse)
    return noise if noise else None
