"""Velocities from quantised, noisy encoder angles: exactness, bias, and error bounds.

The reference bounds are derived here from the least-squares weights, independently of the
implementation (which calls scipy's Savitzky-Golay filter on uniform grids): at each sample the
estimate is a linear combination sum_k w_k theta(t_k) whose weights are row 1 of the
pseudo-inverse of the local Vandermonde matrix, so for theta_meas = theta + e + n, with e the
quantisation error (in an interval of width q) and n white Gaussian noise of std sigma,

    |omega_hat - omega| <= (q/2) sum|w_k|                    (sum w_k = 0 removes e's offset)
                           + Z sigma sqrt(sum w_k^2)          (Gaussian, Z standard deviations)
                           + max|theta'''| / 6 sum |w_k| |tau_k|^3   (Taylor, Lagrange remainder;
                                                                    fits of order 2 are exact
                                                                    for quadratics)

with tau_k = t_k - t the local times.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from stickslip.errors import InputError
from stickslip.measurement import (
    default_window,
    differentiate,
    estimate_noise_std,
    estimate_quantum,
    velocity_error_bounds,
    velocity_from_angle,
)
from stickslip.measurement.differentiate import SavitzkyGolay


def reference_weights(n: int, window: int, order: int, h: float) -> np.ndarray:
    """(n, window) derivative weights of the local fits and the window start of every sample.

    Interior samples use the centred window; the first/last m samples the first/last window.
    """
    m = window // 2
    weights = np.empty((n, window))
    for i in range(n):
        start = min(max(i - m, 0), n - window)
        tau = (np.arange(start, start + window) - i) * h
        vander = tau[:, None] ** np.arange(order + 1)
        weights[i] = np.linalg.pinv(vander)[1]
    return weights


def windows_of(n: int, window: int) -> np.ndarray:
    m = window // 2
    starts = np.clip(np.arange(n) - m, 0, n - window)
    return starts[:, None] + np.arange(window)


def test_quadratic_is_exact_everywhere():
    # a fit of degree 2 reproduces a quadratic, so its derivative is exact up to rounding
    t = np.arange(0, 2.0, 1e-3)
    theta = 0.3 + 2.0 * t - 1.5 * t ** 2
    omega = velocity_from_angle(t, theta, window=31)
    np.testing.assert_allclose(omega, 2.0 - 3.0 * t, atol=1e-9)


def test_quadratic_is_exact_on_a_jittered_grid():
    rng = np.random.default_rng(0)
    t = np.arange(0, 1.0, 1e-3) + rng.uniform(-3e-4, 3e-4, 1000)
    theta = 1.0 - 0.5 * t + 4.0 * t ** 2
    omega = velocity_from_angle(t, theta, window=21)
    np.testing.assert_allclose(omega, -0.5 + 8.0 * t, atol=1e-9)


def test_cubic_bias_matches_the_docstring_formula():
    # theta = c t^3: omega_hat - omega = c h^2 sum k^4 / S_2 = c h^2 (3 m^2 + 3 m - 1) / 5,
    # i.e. theta''' h^2 (3 m^2 + 3 m - 1) / 30 with theta''' = 6 c (docs/measurement.md)
    h, c, window = 1e-3, 7.0, 41
    m = window // 2
    t = np.arange(0, 1.0, h)
    omega = velocity_from_angle(t, c * t ** 3, window=window)
    bias = (omega - 3 * c * t ** 2)[m:-m]
    expected = c * h ** 2 * (3 * m ** 2 + 3 * m - 1) / 5
    np.testing.assert_allclose(bias, expected, rtol=1e-6)


def test_quantised_noisy_angle_error_is_bounded():
    """The measured error of a quantised, noisy angle of known velocity obeys the bound of the
    method (docs/measurement.md) at every sample, and a plain difference does not come close."""
    h = 1e-3                              # 1 kHz
    q = 2 * math.pi / 2000                # 2000 counts/rev encoder
    sigma = q / 4                         # noise after quantisation
    v0, amp, freq = 3.0, 0.5, 0.5         # theta = v0 t + A sin(2 pi f t)
    t = np.arange(0, 20.0, h)
    w = 2 * math.pi * freq
    theta = v0 * t + amp * np.sin(w * t)
    omega_true = v0 + amp * w * np.cos(w * t)
    d3_max = amp * w ** 3                 # max |theta'''|
    rng = np.random.default_rng(1)
    measured = np.floor(theta / q) * q + rng.normal(0.0, sigma, t.size)
    window, order = 51, 2
    omega = velocity_from_angle(t, measured, window=window, order=order)
    error = np.abs(omega - omega_true)

    weights = reference_weights(t.size, window, order, h)
    tau = (windows_of(t.size, window) - np.arange(t.size)[:, None]) * h
    z = 6.0  # P(|N(0,1)| > 6) = 2e-9 per sample: about 4e-5 over the 20 000 samples
    bound = (0.5 * q * np.sum(np.abs(weights), axis=1)
             + z * sigma * np.sqrt(np.sum(weights ** 2, axis=1))
             + d3_max / 6 * np.sum(np.abs(weights) * np.abs(tau) ** 3, axis=1))
    assert np.all(error <= bound)
    m = window // 2
    # interior: the closed forms 3q/(2Nh) and sigma / (h sqrt(S_2)) of the docstring
    s2 = m * (m + 1) * (2 * m + 1) / 3
    np.testing.assert_allclose(0.5 * q * np.sum(np.abs(weights[m])), 1.5 * q / (window * h),
                               rtol=1e-9)
    np.testing.assert_allclose(np.sqrt(np.sum(weights[m] ** 2)), 1 / (h * math.sqrt(s2)),
                               rtol=1e-9)
    # measured (seed 1): interior max error 0.057 rad/s, RMS 0.011 rad/s, against the interior
    # bound 0.138 rad/s (quantisation 0.092, noise 0.045, bias 0.001)
    # a plain difference has errors of order q/h = 3.1 rad/s
    plain = np.abs(np.diff(measured) / h - 0.5 * (omega_true[1:] + omega_true[:-1]))
    assert plain.max() > 10 * bound.max()


def test_default_window_meets_its_resolution_on_quantised_data():
    h, cpr = 1e-3, 2000
    q = 2 * math.pi / cpr
    t = np.arange(0, 5.0, h)
    theta = np.floor((2.0 * t + 0.2 * np.sin(3 * t)) / q) * q
    window = default_window(t, theta)
    # 3 q / (2 N h) <= 0.05 rad/s: N >= 94.25, the smallest odd is 95 (docs/measurement.md)
    assert window == 95
    assert default_window(t, np.floor(2.0 * t / (q / 4)) * (q / 4)) == 25  # 8000 counts/rev
    quant, _ = velocity_error_bounds(window, h, quantum=q)
    assert quant <= 0.05 < velocity_error_bounds(window - 2, h, quantum=q)[0]
    omega = velocity_from_angle(t, theta)
    np.testing.assert_array_equal(omega, velocity_from_angle(t, theta, window=95))


def test_default_window_from_noise_when_not_quantised():
    h, sigma = 1e-3, 2e-4
    rng = np.random.default_rng(2)
    t = np.arange(0, 10.0, h)
    theta = 1.5 * t + rng.normal(0.0, sigma, t.size)
    window = default_window(t, theta, resolution=0.02)
    sigma_hat = estimate_noise_std(theta)
    assert sigma_hat == pytest.approx(sigma, rel=0.05)
    # the rule: the smallest odd N with 3 sigma_hat sqrt(sum w^2) <= resolution
    assert velocity_error_bounds(window, h, noise_std=3 * sigma_hat)[1] <= 0.02
    assert velocity_error_bounds(window - 2, h, noise_std=3 * sigma_hat)[1] > 0.02


def test_noise_only_rms_matches_the_closed_form():
    # white noise sigma: the error has std sigma / (h sqrt(S_2)); 200 000 samples, correlated
    # over N = 51, give about 8000 independent ones: the sample RMS is within 1 % (1 sigma)
    h, sigma, window = 1e-3, 1e-3, 51
    m = window // 2
    rng = np.random.default_rng(3)
    t = np.arange(0, 200.0, h)
    omega = velocity_from_angle(t, 0.7 * t + rng.normal(0.0, sigma, t.size), window=window)
    rms = math.sqrt(np.mean((omega[m:-m] - 0.7) ** 2))
    s2 = m * (m + 1) * (2 * m + 1) / 3
    assert rms == pytest.approx(sigma / (h * math.sqrt(s2)), rel=0.05)


def test_error_bounds_closed_forms_and_higher_orders():
    h, q, sigma = 1e-3, 1e-3, 1e-4
    for window in (11, 51, 101):
        m = window // 2
        quant, noise = velocity_error_bounds(window, h, quantum=q, noise_std=sigma)
        assert quant == pytest.approx(1.5 * q / (window * h), rel=1e-9)
        assert noise == pytest.approx(sigma / (h * math.sqrt(m * (m + 1) * (2 * m + 1) / 3)),
                                      rel=1e-9)
        quant4, noise4 = velocity_error_bounds(window, h, order=4, quantum=q, noise_std=sigma)
        assert 2.4 < quant4 / quant < 2.8 and 2.4 < noise4 / noise < 2.6  # about 2.6 x


def test_order_four_removes_the_cubic_bias():
    t = np.arange(0, 1.0, 1e-3)
    omega = velocity_from_angle(t, 5.0 * t ** 3 - t ** 4, window=41, order=4)
    np.testing.assert_allclose(omega, 15.0 * t ** 2 - 4 * t ** 3, atol=1e-8)


def test_nonuniform_path_equals_the_filter_on_a_uniform_grid():
    """The per-sample local fits (the path of irregular grids), forced onto a uniform grid,
    against scipy's savgol_filter (mode "interp"), an independent implementation."""
    from scipy.signal import savgol_filter

    rng = np.random.default_rng(4)
    t = np.arange(0, 3.0, 1e-3)
    theta = np.cumsum(rng.normal(0.0, 1e-3, t.size))
    for window, order in ((21, 2), (35, 3), (9, 4)):
        weights = differentiate._local_fit_weights(t, window, order, 0, t.size)
        np.testing.assert_allclose(differentiate._apply_local_weights(weights, theta, window),
                                   savgol_filter(theta, window, order, deriv=1, delta=1e-3,
                                                 mode="interp"),
                                   rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("window,order", [(5, 1), (31, 2), (101, 2), (41, 3), (61, 4)])
def test_prepared_filter_equals_savgol_filter_far_from_zero(window, order):
    """The prepared uniform filter against scipy's savgol_filter, on angles 1000 rad from zero
    (many turns: the rounding of the weights' sum must not reach the velocity)."""
    from scipy.signal import savgol_filter

    rng = np.random.default_rng(7)
    t = np.arange(0, 4.0, 2e-3)
    theta = 1000.0 + np.sin(3.0 * t) + rng.normal(0.0, 1e-3, t.size)
    prepared = SavitzkyGolay(t, window, order)
    assert prepared.uniform
    expected = savgol_filter(theta - 1000.0, window, order, deriv=1, delta=2e-3, mode="interp")
    np.testing.assert_allclose(prepared(theta), expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(prepared(theta - 1000.0), expected, rtol=0, atol=1e-10)


def test_local_fits_on_an_irregular_grid_differentiate_a_quadratic_exactly():
    """On any grid a least-squares quadratic reproduces a quadratic: omega = b + 2 c t at every
    sample, ends included (closed form)."""
    rng = np.random.default_rng(8)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 3000))
    theta = 700.0 + 2.5 * t - 0.8 * t ** 2
    prepared = SavitzkyGolay(t, 25, 2)
    assert not prepared.uniform
    np.testing.assert_allclose(prepared(theta), 2.5 - 1.6 * t, rtol=0, atol=1e-8)


def test_long_irregular_records_refit_in_chunks_with_the_same_result(monkeypatch):
    rng = np.random.default_rng(9)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 10_000))
    theta = np.sin(2.0 * t) + rng.normal(0.0, 1e-3, t.size)
    stored = SavitzkyGolay(t, 31, 2)(theta)
    monkeypatch.setattr(differentiate, "MAX_STORED_WEIGHTS", 100)
    chunked = SavitzkyGolay(t, 31, 2)
    assert chunked._weights is None
    np.testing.assert_allclose(chunked(theta), stored, rtol=0, atol=1e-10)
    with pytest.raises(InputError, match="prepared for 10000 samples"):
        chunked(theta[:-1])


def test_estimate_quantum():
    q = 2 * math.pi / 4096
    t = np.arange(0, 2.0, 1e-3)
    theta = np.floor((5.0 * t - 3.0 * t ** 2) / q) * q
    assert estimate_quantum(theta) == pytest.approx(q, rel=1e-9)
    rng = np.random.default_rng(5)
    assert estimate_quantum(theta + rng.normal(0.0, q / 10, t.size)) is None
    assert estimate_quantum(np.ones(10)) is None
    assert estimate_quantum(np.sin(t)) is None


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"window": 20}, "window = 20 must be odd"),
    ({"window": 2001}, "longer than the 100 samples"),
    ({"window": 3, "order": 3}, "at least order"),
    ({"window": 2.5}, "odd integer"),
    ({"order": 0}, "order = 0"),
    ({"order": 7}, "order = 7"),
    ({"resolution": -1.0}, "resolution"),
    ({"quantum": 0.0}, "quantum"),
])
def test_invalid_arguments(kwargs, match):
    t = np.arange(100) * 1e-3
    with pytest.raises(InputError, match=match):
        velocity_from_angle(t, t, **kwargs)


def test_invalid_signals():
    t = np.arange(100) * 1e-3
    with pytest.raises(InputError, match="equal length"):
        velocity_from_angle(t, t[:-1])
    theta = t.copy()
    theta[7] = math.nan
    with pytest.raises(InputError, match=r"theta\[7\]"):
        velocity_from_angle(t, theta)
    t_back = t.copy()
    t_back[40] = t_back[39]
    with pytest.raises(InputError, match=r"t\[40\]"):
        velocity_from_angle(t_back, t)
    with pytest.raises(InputError, match="too few"):
        velocity_from_angle(t[:3], t[:3])


# -- noise levels (stickslip.measurement.noise) ----------------------------------------------
def test_noise_estimators_have_one_home():
    from stickslip import experiment, measurement
    from stickslip.measurement import differentiate, noise

    assert estimate_noise_std is noise.second_difference_noise
    assert differentiate.estimate_noise_std is noise.second_difference_noise
    assert experiment.noise_level is noise.second_difference_noise
    assert measurement.two_window_noise is noise.two_window_noise


def test_two_window_noise_measures_the_error_of_a_quantised_derivative():
    """A 4000-count encoder at 200 Hz with 2e-4 rad noise on a slow motion (theta''' <= 0.5
    rad/s^3, so the bias of either window, theta''' T_w^2 / 40 <= 3.4e-4 rad/s, is negligible):
    the error of the derivative is filtered quantisation, not white noise. Its spread (the
    reference: against the exact speed) is met by the two-window estimate to 15 %, while the
    second differences of the velocity miss more than half of it (measured: 0.0035 against
    0.0096 rad/s)."""
    from stickslip.measurement.noise import robust_std, second_difference_noise, two_window_noise

    h, q = 1 / 200, 2 * math.pi / 4000
    rng = np.random.default_rng(4)
    t = np.arange(0, 60.0, h)
    theta = np.floor((2.0 * t + 0.5 * np.sin(t) + rng.normal(0.0, 2e-4, t.size)) / q) * q
    window = default_window(t, theta)
    omega = velocity_from_angle(t, theta, window=window)
    m = window // 2
    actual = robust_std((omega - (2.0 + 0.5 * np.cos(t)))[m:-m])
    estimate = two_window_noise(t, theta, window, omega=omega)
    assert estimate == pytest.approx(actual, rel=0.15)
    assert two_window_noise(t, theta, window) == estimate  # computing omega itself
    assert second_difference_noise(omega) < 0.5 * actual
    # no estimate from a record of no more than two long windows (2 x 33 samples), nor from
    # a noiseless encoder at rest (both derivatives exactly 0)
    assert two_window_noise(t[:66], theta[:66], window) is None
    assert two_window_noise(t, np.zeros_like(t), window) is None
