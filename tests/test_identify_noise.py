"""Identification under encoder noise: honest standard errors, rate independence, long records.

Recordings are synthetic (the measurement model of stickslip.measurement.synthetic): Table 1,
random voltage steps of both signs (+-3 V, holds of 2-6 s), 4096-count encoders whose
recorded angles jitter by about one count (Gaussian, 1.5e-3 rad, on top of the floor
quantisation). The truth is known, so every reference value here is the true parameter set.
The fits free all 12 parameters that angles can identify (k_m fixed: the torque scale).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from stickslip import Parameters
from stickslip.identify import FitOptions, identify
from stickslip.measurement import RandomSteps, synthetic_recording

TRUTH = Parameters.nominal()
FREE = ["J_u", "T_su", "dT_su", "b_u", "db_u", "k_theta", "J_l", "T_sl", "T_cl", "omega_sl",
        "delta_sl", "b_l"]
COUNTS, JITTER = 4096, 1.5e-3  # one count is 1.53e-3 rad


def _steps(seed: int) -> RandomSteps:
    return RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=6.0, dac_rate=100.0,
                       min_jump=0.5, seed=seed)


def _record(seed: int, duration: float, rate: float):
    return synthetic_recording(TRUTH, _steps(seed), duration, sample_rate=rate,
                               counts_per_rev=COUNTS, noise_std=JITTER, seed=1000 + seed)


def _fit(record, initial=TRUTH, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MeasurementWarning: slow string mode vs 40 s
        return identify(record, free=FREE, initial=initial, options=FitOptions(**options))


def _z(fit) -> np.ndarray:
    return np.array([(fit.estimates[n] - getattr(TRUTH, n)) / fit.standard_errors[n]
                     for n in FREE])


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["velocities", "angles"])
def test_95_percent_intervals_cover_the_truth_over_repeated_recordings(kind):
    """20 recordings (40 s at 500 Hz, each its own excitation and noise; 2 pieces each):
    every parameter's 95 % interval holds the truth in at least 90 % of the repeats.

    Measured (this commit): all 240 intervals hold the truth for both residual kinds (largest
    |z| 1.76 for velocities, 1.73 for angles; spread of z per parameter 0.47-0.84 and
    0.52-0.80: the errors are conservative by up to a factor 2). Before (start at +|value|,
    Newey-West, one simulation per record) angle fits covered 50 %: the quantisation error,
    deterministic along the trajectory, was missing from the covariance.
    """
    zs = np.array([_z(_fit(_record(seed, 40.0, 500.0), fit_to=kind)) for seed in range(20)])
    inside = np.abs(zs) < 1.96
    assert np.all(inside.mean(axis=0) >= 0.90), dict(zip(FREE, inside.mean(axis=0), strict=True))
    assert np.abs(zs).max() < 4.0
    assert np.all(np.abs(zs.mean(axis=0)) < 0.6)  # no parameter biased across repeats


@pytest.mark.parametrize("kind", ["velocities", "angles"])
def test_200_hz_and_1_khz_give_the_same_estimates_within_their_errors(kind):
    """The same rig and excitation recorded at 200 Hz and at 1 kHz (independent noise): every
    estimate agrees within 1.96 combined standard errors (measured: at most 1.14)."""
    fits = [_fit(synthetic_recording(TRUTH, _steps(3), 40.0, sample_rate=rate,
                                     counts_per_rev=COUNTS, noise_std=JITTER,
                                     seed=int(rate)), fit_to=kind)
            for rate in (200.0, 1000.0)]
    for name in FREE:
        a, b = (fit.estimates[name] for fit in fits)
        se = np.hypot(*(fit.standard_errors[name] for fit in fits))
        assert abs(a - b) < 1.96 * se, (name, a, b, se)


@pytest.mark.slow
def test_a_200_s_record_at_500_hz_converges_from_10_percent_off():
    """The record of the issue: 200 s at 500 Hz with one-count jitter, 12 parameters from
    10 % off Table 1. One simulation over the whole record stalls at a 92 % fit of the lower
    disc (the phase of its cycles drifts); in 20-s pieces restarted from the measured state,
    after a coarse pass on 5-s pieces, the fit reaches the noise level (99.44 % and 99.63 %
    measured, the fits at the truth give the same) and the estimates lie near the truth
    (largest |z| measured 1.78 here, 0.47 to 2.77 on five other records; docs/
    identification.md)."""
    record = _record(1, 200.0, 500.0)
    off = TRUTH.replace(**{name: 1.1 * getattr(TRUTH, name) for name in FREE})
    fit = _fit(record, initial=off)
    at_truth = _fit(record)
    for channel, percent in fit.fit_percent.items():
        assert percent > at_truth.fit_percent[channel] - 0.05
    assert fit.cost < 1.001 * at_truth.cost
    assert np.all(np.abs(_z(fit)) < 3.0), dict(zip(FREE, _z(fit).round(2), strict=True))
    whole = _fit(record, initial=off, segment=None, max_evaluations=60)
    assert min(whole.fit_percent.values()) < 97.0  # one simulation: far from there
