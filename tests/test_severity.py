"""Stick-slip severity numbers (stickslip.analysis.severity) against closed forms.

Every expected value below is derived by hand in the comment next to it from the signal's
formula, not taken from a run of the code.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from stickslip.analysis.severity import Severity, severity
from stickslip.errors import InputError

W0, A = 10.0, 4.0  # mean and amplitude of the sine bit speed [rad/s]
F = 1.0  # its frequency [Hz]


def uniform(duration: float, step: float) -> np.ndarray:
    return np.linspace(0.0, duration, round(duration / step) + 1)


def graded(duration: float, n: int, seed: int = 1) -> np.ndarray:
    """Non-uniform times on [0, duration] with both ends: a smooth grading (steps varying by
    a factor ~5) plus random jitter, like a simulator's adaptive steps."""
    u = np.linspace(0.0, 1.0, n)
    rng = np.random.default_rng(seed)
    u[1:-1] += rng.uniform(-0.3, 0.3, n - 2) / (n - 1)
    # u + 0.1 sin(2 pi 3.3 u) / (2 pi) has derivative 1 + 0.33 cos(.) in [0.67, 1.33]:
    # increasing, with steps varying by a factor of 2 across the span
    s = u + 0.1 * np.sin(2 * np.pi * 3.3 * u) / (2 * np.pi)
    s = (s - s[0]) / (s[-1] - s[0])
    assert np.all(np.diff(s) > 0)
    return duration * s


def sine(t: np.ndarray, mean: float = W0, amp: float = A, freq: float = F) -> np.ndarray:
    return mean + amp * np.sin(2 * np.pi * freq * t)


def triangle_stick(t: np.ndarray, top: float = 10.0) -> np.ndarray:
    """Period 1 s: stuck (exactly 0) on [0, 0.3), rising linearly to ``top`` at 0.65 s and
    back to 0 at 1 s, a sawtooth-like slip phase."""
    phase = np.mod(t, 1.0)
    rise = top * (phase - 0.3) / 0.35
    fall = top * (1.0 - phase) / 0.35
    return np.where(phase < 0.3, 0.0, np.where(phase < 0.65, rise, fall))


# --- bit speed: severity and stuck fraction --------------------------------------------------

def test_sine_severity_is_amplitude_over_mean():
    # w = W0 + a sin(2 pi f t) over 10 whole periods, sampled on its peaks (step 1/400 s, the
    # peaks at t = 1/4 + k, troughs at 3/4 + k are grid points): max - min = 2a, time mean W0,
    # so (max - min) / (2 mean) = a / W0 = 0.4; it never drops below stick speed (W0 > a)
    t = uniform(10.0, 1 / 400)
    s = severity(t, sine(t))
    assert s.severity == pytest.approx(A / W0, rel=1e-12)
    assert s.mean_bit_speed == pytest.approx(W0, rel=1e-12)
    assert s.stuck_fraction == 0.0
    assert s.duration == pytest.approx(10.0, rel=1e-15)
    # nothing else given: those numbers are NaN, not 0
    assert math.isnan(s.top_speed_std)
    assert math.isnan(s.torque_peak_to_peak) and math.isnan(s.torque_band_energy)


def test_stuck_fraction_of_triangle_slips_closed_form():
    # per period: 0.3 s at exactly 0, then two linear flanks of 0.35 s each between 0 and top;
    # a flank is below the threshold s for the fraction s/top of its duration, so
    # stuck = 0.3 + 0.7 s / top per 1-s period. The corners lie on the 1-ms grid, so the
    # linear interpolant is the signal itself and the result is exact up to rounding.
    top = 10.0
    t = uniform(5.0, 1e-3)
    w = triangle_stick(t, top)
    assert severity(t, w, stick_speed=1.0).stuck_fraction == pytest.approx(
        0.3 + 0.7 * 1.0 / top, abs=1e-12)
    # default threshold 1e-3 max |w| = 0.01 rad/s
    assert severity(t, w).stuck_fraction == pytest.approx(0.3 + 0.7 * 1e-3, abs=1e-12)
    # mean: (area of the triangle 0.7 * top / 2) per 1 s; severity top / (2 * 3.5) = 10/7
    s = severity(t, w)
    assert s.mean_bit_speed == pytest.approx(0.35 * top, rel=1e-12)
    assert s.severity == pytest.approx(top / (2 * 0.35 * top), rel=1e-12)
    assert s.severity >= 0.8  # stick-slip by the Ritto-group criterion (rigs.md section 3)


def test_stuck_fraction_of_sine_reaching_below_threshold():
    # w = 2 + 4 sin(theta) is below s where sin(theta) < c = (s - 2) / 4; over a period that
    # is the arc of length pi + 2 arcsin(c), the fraction 1/2 + arcsin(c) / pi (crossings are
    # interpolated inside their intervals, error O(h^2))
    t = uniform(4.0, 1e-4)
    s_stick = 0.5
    got = severity(t, sine(t, 2.0, 4.0), stick_speed=s_stick).stuck_fraction
    c = (s_stick - 2.0) / 4.0
    assert got == pytest.approx(0.5 + math.asin(c) / math.pi, abs=1e-6)


def test_nonuniform_sampling_gives_time_weighted_answers():
    # the same signals on a uniform and on a graded, jittered grid: time integrals agree to
    # the interpolation error (1e-3 asked), whereas sample counts would not
    duration = 10.0
    tu, tn = uniform(duration, 1e-3), graded(duration, 12001)

    def torque(t: np.ndarray) -> np.ndarray:
        return 2000.0 + 300.0 * np.sin(2 * np.pi * t)

    su = severity(tu, sine(tu), top_speed=sine(tu, 8.0, 1.5, 0.5), surface_torque=torque(tu))
    sn = severity(tn, sine(tn), top_speed=sine(tn, 8.0, 1.5, 0.5), surface_torque=torque(tn))
    for name, value in su.to_dict().items():
        assert getattr(sn, name) == pytest.approx(value, rel=1e-3), name


def test_nonuniform_sampling_dense_in_stick_phase():
    # a simulator refines its steps around the stick phase: 10x denser there. Counting samples
    # would give about 0.81 stuck; the time-weighted value stays 0.3 + 0.7 * 1 / 10 = 0.37
    parts = []
    for k in range(5):
        parts.append(np.linspace(k, k + 0.3, 3001)[:-1])  # 0.1-ms steps while stuck
        parts.append(np.linspace(k + 0.3, k + 1.0, 701)[:-1])  # 1-ms steps while slipping
    t = np.append(np.concatenate(parts), 5.0)
    w = triangle_stick(t)
    assert np.mean(w < 1.0) > 0.8  # the sample count is far off ...
    s = severity(t, w, stick_speed=1.0)
    assert s.stuck_fraction == pytest.approx(0.37, abs=1e-3)  # ... the time fraction is not
    assert s.mean_bit_speed == pytest.approx(3.5, rel=1e-3)


def test_bit_at_rest_and_not_turning_forward():
    t = uniform(1.0, 0.01)
    # all zero: severity undefined (NaN); the 1e-9 rad/s floor of the default threshold makes
    # the exactly-zero simulated bit count as stuck the whole time
    rest = severity(t, np.zeros_like(t))
    assert math.isnan(rest.severity)
    assert rest.stuck_fraction == 1.0
    # varying with a zero mean (a whole period of a pure sine): inf, so severity >= 0.8
    # calls it stick-slip; never a negative severity
    assert severity(t, np.sin(2 * np.pi * t)).severity == math.inf
    assert severity(t, -1.0 + 0.1 * np.sin(2 * np.pi * t)).severity == math.inf


# --- top speed and surface torque ------------------------------------------------------------

def test_top_speed_std_of_sine():
    # std over time of b0 + b sin(2 pi f t) over whole periods is b / sqrt(2); the trapezoid
    # rule on uniform samples of whole periods integrates sin^2 exactly
    t = uniform(4.0, 1 / 256)
    s = severity(t, np.full_like(t, 5.0), top_speed=sine(t, 8.0, 1.5, 2.0))
    assert s.top_speed_std == pytest.approx(1.5 / math.sqrt(2), rel=1e-12)
    tn = graded(4.0, 4001)
    sn = severity(tn, np.full_like(tn, 5.0), top_speed=sine(tn, 8.0, 1.5, 2.0))
    assert sn.top_speed_std == pytest.approx(1.5 / math.sqrt(2), rel=1e-3)


def test_torque_band_energy_parseval_and_peak_to_peak():
    # T = T0 + b sin(2 pi 1 Hz t): variance b^2 / 2 (Parseval), all of it at 1 Hz, inside the
    # default 0.1-10 Hz band; peak-to-peak 2b (peaks on the 1-ms grid). 20 s -> 0.05-Hz bins;
    # no window, so the duplicated endpoint costs O(1/N) = 5e-5 relative.
    t0, b = 5000.0, 300.0
    t = uniform(20.0, 1e-3)
    torque = t0 + b * np.sin(2 * np.pi * t)
    s = severity(t, sine(t), surface_torque=torque)
    assert s.torque_band_energy == pytest.approx(b**2 / 2, rel=1e-3)
    assert s.torque_peak_to_peak == pytest.approx(2 * b, rel=1e-12)
    # a 50 Hz component of amplitude c adds c^2 / 2 to the variance but lies outside the band
    c = 200.0
    noisy = torque + c * np.sin(2 * np.pi * 50.0 * t)
    assert severity(t, sine(t), surface_torque=noisy).torque_band_energy == pytest.approx(
        b**2 / 2, rel=1e-3)
    whole = severity(t, sine(t), surface_torque=noisy, band=(0.0, math.inf)).torque_band_energy
    assert whole == pytest.approx(b**2 / 2 + c**2 / 2, rel=1e-3)
    # and a band that excludes 1 Hz holds (almost) none of it
    assert severity(t, sine(t), surface_torque=torque, band=(2.0, 10.0)).torque_band_energy \
        < 1e-3 * b**2 / 2


def test_torque_band_energy_periodic_one_period_is_exact():
    # exactly one 1-s period, last sample = first: with periodic=True the grid drops the
    # repeated endpoint, the 1 Hz sine sits on bin 1 and Parseval is exact: b^2 / 2 to 1e-10
    b = 300.0
    t = uniform(1.0, 1e-3)
    torque = 5000.0 + b * np.sin(2 * np.pi * t) + 40.0 * np.sin(2 * np.pi * 50.0 * t)
    s = severity(t, sine(t), surface_torque=torque, periodic=True)
    assert s.torque_band_energy == pytest.approx(b**2 / 2, rel=1e-10)
    # without periodic=True the repeated endpoint and the non-periodic grid spoil exactness
    loose = severity(t, sine(t), surface_torque=torque).torque_band_energy
    assert abs(loose - b**2 / 2) > 1e-10 * b**2 / 2


def test_to_dict_is_json_safe_with_field_names():
    t = uniform(1.0, 0.01)
    s = severity(t, np.zeros_like(t))
    data = s.to_dict()
    assert list(data) == [f for f in Severity.__dataclass_fields__]
    assert data["severity"] is None and data["top_speed_std"] is None
    assert data["stuck_fraction"] == 1.0
    json.dumps(data, allow_nan=False)  # raises on NaN or inf
    assert severity(t, np.sin(2 * np.pi * t)).to_dict()["severity"] is None


# --- bad input -------------------------------------------------------------------------------

T5 = [0.0, 1.0, 2.0, 3.0, 4.0]
W5 = [1.0, 2.0, 3.0, 2.0, 1.0]


@pytest.mark.parametrize("kwargs, name", [
    ({"t": T5, "bit_speed": W5[:4]}, "bit_speed"),
    ({"t": T5, "bit_speed": W5, "top_speed": W5[:3]}, "top_speed"),
    ({"t": T5, "bit_speed": W5, "surface_torque": W5 + [1.0]}, "surface_torque"),
    ({"t": T5[:2], "bit_speed": W5[:2]}, "t"),
    ({"t": T5, "bit_speed": [1.0, math.nan, 3.0, 2.0, 1.0]}, "bit_speed"),
    ({"t": T5, "bit_speed": W5, "surface_torque": [1.0, 2.0, math.inf, 1.0, 1.0]},
     "surface_torque"),
    ({"t": [0.0, 1.0, math.nan, 3.0, 4.0], "bit_speed": W5}, "t"),
    ({"t": [0.0, 1.0, 1.0, 3.0, 4.0], "bit_speed": W5}, "t"),
    ({"t": [0.0, 1.0, 0.5, 3.0, 4.0], "bit_speed": W5}, "t"),
    ({"t": T5, "bit_speed": W5, "band": (-0.1, 10.0)}, "band"),
    ({"t": T5, "bit_speed": W5, "band": (10.0, 10.0)}, "band"),
    ({"t": T5, "bit_speed": W5, "band": (0.1, math.nan)}, "band"),
    ({"t": T5, "bit_speed": W5, "band": (0.1,)}, "band"),
    ({"t": T5, "bit_speed": W5, "stick_speed": 0.0}, "stick_speed"),
    ({"t": T5, "bit_speed": W5, "stick_speed": math.nan}, "stick_speed"),
])
def test_bad_input_names_the_argument(kwargs, name):
    with pytest.raises(InputError, match=rf"^{name}\b") as info:
        severity(**kwargs)
    assert "\n" not in str(info.value)
