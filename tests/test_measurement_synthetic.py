"""The measurement model: agreement with the simulator, encoder quantisation, noise statistics,
the input-to-angle delay, metadata, and argument validation.

References are independent runs of :func:`stickslip.simulate` on grids that contain the
shifted sample times, and the definitions of quantisation (floor to counts) and of Gaussian
noise (chi-square interval of the sample standard deviation).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import stickslip as ss
from stickslip.errors import InputError
from stickslip.measurement import RandomSteps, load_recording, synthetic_recording

STEPS = RandomSteps(u_min=0.5, u_max=2.5, hold_min=1.0, hold_max=3.0, min_jump=0.5, seed=21)
DURATION = 12.0


def test_without_sensor_effects_equals_the_simulation(nominal):
    rec = synthetic_recording(nominal, STEPS, DURATION, sample_rate=500.0, with_velocities=True)
    traj = ss.simulate(nominal, STEPS.samples(DURATION), DURATION, rate=500.0)
    np.testing.assert_array_equal(rec.t, np.arange(6001) / 500.0)
    np.testing.assert_allclose(rec.t, traj.t, rtol=0, atol=1e-12)
    for name in ("u", "theta_u", "theta_l", "omega_u", "omega_l"):
        np.testing.assert_array_equal(getattr(rec, name), getattr(traj, name))
    assert rec.is_uniform and rec.source == "synthetic"


def test_quantisation_floors_to_counts(nominal):
    cpr = 2000
    q = 2 * math.pi / cpr
    exact = synthetic_recording(nominal, STEPS, DURATION)
    rec = synthetic_recording(nominal, STEPS, DURATION, counts_per_rev=cpr)
    for name in ("theta_u", "theta_l"):
        counts = getattr(rec, name) / q
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)  # whole counts
        error = getattr(exact, name) - getattr(rec, name)
        # floor: the recorded angle is in (theta - q, theta] ...
        assert np.all(error >= -1e-12) and np.all(error < q)
        # ... so within half a count of theta - q/2
        assert np.max(np.abs(error - q / 2)) <= q / 2 + 1e-12
        # and the error really spans the count (floor, not rounding): measured 2e-7 q to
        # 0.9998 q
        moving = np.abs(np.diff(getattr(exact, name))) > 0
        assert error[1:][moving].max() > 0.95 * q and error[1:][moving].min() < 0.05 * q
    assert rec.metadata["truth"]["quantum"] == pytest.approx(q, rel=1e-15)


def test_noise_statistics_and_reproducibility(nominal):
    sigma = 1e-3
    exact = synthetic_recording(nominal, STEPS, DURATION)
    rec = synthetic_recording(nominal, STEPS, DURATION, noise_std=sigma, seed=8)
    n = rec.n_samples  # 12 001 per channel
    for name in ("theta_u", "theta_l"):
        residual = getattr(rec, name) - getattr(exact, name)
        # sample std of n Gaussian values: relative std 1/sqrt(2n) = 0.65 %; allow 5 sigma
        assert residual.std() == pytest.approx(sigma, rel=5 / math.sqrt(2 * n))
        assert abs(residual.mean()) < 5 * sigma / math.sqrt(n)
    again = synthetic_recording(nominal, STEPS, DURATION, noise_std=sigma, seed=8)
    np.testing.assert_array_equal(rec.theta_l, again.theta_l)
    other = synthetic_recording(nominal, STEPS, DURATION, noise_std=sigma, seed=9)
    assert not np.array_equal(rec.theta_l, other.theta_l)
    np.testing.assert_array_equal(rec.u, exact.u)  # the input column carries no noise


def test_delay_of_whole_samples_shifts_the_angles(nominal):
    rate, shift = 500.0, 25
    base = synthetic_recording(nominal, STEPS, DURATION, sample_rate=rate)
    late = synthetic_recording(nominal, STEPS, DURATION, sample_rate=rate, delay=shift / rate)
    for name in ("theta_u", "theta_l"):
        # the same integration on the same times, run to a different end (measured 1.3e-10 rad)
        np.testing.assert_allclose(getattr(late, name)[shift:], getattr(base, name)[:-shift],
                                   rtol=0, atol=1e-9)
        np.testing.assert_array_equal(getattr(late, name)[:shift], 0.0)  # rest before t = d
    np.testing.assert_array_equal(late.u, base.u)  # the input is not delayed


def test_delay_between_samples_is_exact(nominal):
    # delay 12.5 ms at 1 kHz: the angles at t_i are those at t_i - 0.0125 = (i - 13 + 0.5) ms,
    # the odd samples of a 2 kHz simulation
    rate, delay = 1000.0, 0.0125
    rec = synthetic_recording(nominal, STEPS, DURATION, sample_rate=rate, delay=delay,
                              rtol=1e-10, atol=1e-12)
    ref = ss.simulate(nominal, STEPS.samples(DURATION), DURATION, rate=2 * rate, rtol=1e-10,
                      atol=1e-12)
    i = np.arange(13, rec.n_samples)
    j = 2 * (i - 13) + 1
    np.testing.assert_allclose(ref.t[j], rec.t[i] - delay, rtol=0, atol=1e-12)
    for name in ("theta_u", "theta_l"):
        mismatch = np.max(np.abs(getattr(rec, name)[i] - getattr(ref, name)[j]))
        # half a sample of motion is omega * 0.5 ms, up to 4.4e-3 rad here (checked below);
        # agreement is at the integrator's tolerance (measured 3e-11 rad)
        assert mismatch < 1e-7
    half_step = np.max(np.abs(ref.theta_l[j] - ref.theta_l[j - 1]))
    assert half_step > 1e-4


def test_initial_state_and_delay_fill(nominal):
    x0 = (0.3, 0.0, 0.0)
    rec = synthetic_recording(nominal, STEPS, 5.0, x0=x0, delay=0.1, with_velocities=True)
    assert rec.theta_l[0] == 0.3 and rec.theta_u[0] == 0.0
    np.testing.assert_array_equal(rec.theta_l[:100], 0.3)  # the sensors see the rest state
    np.testing.assert_array_equal(rec.omega_l[:100], 0.0)
    assert rec.metadata["truth"]["x0"] == [0.3, 0.0, 0.0]


def test_input_column_is_the_applied_input(nominal):
    rec = synthetic_recording(nominal, STEPS, DURATION, sample_rate=300.0)
    t_k, u_k = STEPS.samples(DURATION)
    np.testing.assert_array_equal(rec.u, u_k[np.searchsorted(t_k, rec.t, side="right") - 1])
    constant = synthetic_recording(nominal, 1.2, 2.0)
    np.testing.assert_array_equal(constant.u, 1.2)
    assert constant.metadata["truth"]["excitation"] == {"kind": "constant", "u": 1.2}


def test_metadata_records_the_truth_and_survives_csv(nominal, tmp_path):
    params = nominal.replace(b_l=0.02)
    rec = synthetic_recording(params, STEPS, 6.0, counts_per_rev=4000, noise_std=1e-4,
                              delay=0.01, seed=3)
    truth = rec.metadata["truth"]
    assert rec.metadata["synthetic"] is True
    assert truth["params"] == params.to_dict()
    assert truth["excitation"] == STEPS.to_dict()
    assert (truth["counts_per_rev"], truth["noise_std"], truth["delay"], truth["seed"]) == (
        4000, 1e-4, 0.01, 3)
    assert truth["simulation"]["method"] == "event" and truth["simulation"]["events"] > 0
    path = tmp_path / "synthetic.csv"
    rec.to_csv(path)
    back = load_recording(path)
    assert ss.Parameters.from_dict(back.metadata["truth"]["params"]) == params
    assert back.metadata["truth"]["delay"] == 0.01
    np.testing.assert_array_equal(back.theta_l, rec.theta_l)


def test_velocity_noise(nominal):
    clean = synthetic_recording(nominal, STEPS, DURATION, with_velocities=True)
    noisy = synthetic_recording(nominal, STEPS, DURATION, with_velocities=True,
                                speed_noise_std=0.01, seed=1)
    residual = noisy.omega_l - clean.omega_l
    assert residual.std() == pytest.approx(0.01, rel=5 / math.sqrt(2 * residual.size))
    assert synthetic_recording(nominal, STEPS, 2.0).omega_l is None


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"delay": -0.1}, "delay"),
    ({"delay": 12.0}, "delay = 12.0 s leaves fewer than 2"),
    ({"noise_std": -1.0}, "noise_std"),
    ({"counts_per_rev": 0}, "counts_per_rev = 0"),
    ({"sample_rate": 0.0}, "sample_rate"),
    ({"seed": 1.5}, "seed"),
    ({"x0": (1.0, 2.0)}, "x0"),
])
def test_invalid_arguments(nominal, kwargs, match):
    with pytest.raises(InputError, match=match):
        synthetic_recording(nominal, STEPS, DURATION, **kwargs)


def test_invalid_params_and_excitation(nominal):
    with pytest.raises(InputError, match="params must be a stickslip.Parameters"):
        synthetic_recording({"J_u": 1.0}, STEPS, 1.0)
    with pytest.raises(InputError, match="not a callable"):
        synthetic_recording(nominal, lambda t: 1.0, 1.0)
    with pytest.raises(InputError, match="duration"):
        synthetic_recording(nominal, STEPS, -1.0)
