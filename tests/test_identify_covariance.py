"""The Newey-West covariance and the optimiser's start.

The covariance is computed with running sums (Bartlett weights as a box filter convolved with
itself); the reference here is the textbook double sum over lags (Newey and West 1987,
equation (2)), written out independently."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import Parameters, simulate
from stickslip.identify import FitOptions, FitProblem
from stickslip.identify.covariance import hac_covariance
from stickslip.measurement import RandomSteps, synthetic_recording


def _newey_west_by_lags(jac, residual, channels, lag, dof):
    scores = jac * residual[:, None]
    p = jac.shape[1]
    meat = np.zeros((p, p))
    for c in channels:
        a = scores[c]
        meat += a.T @ a
        for ell in range(1, lag + 1):
            gamma = a[ell:].T @ a[:-ell]
            meat += (1.0 - ell / (lag + 1.0)) * (gamma + gamma.T)
    bread = np.linalg.inv(jac.T @ jac)
    return jac.shape[0] / dof * bread @ meat @ bread


@pytest.mark.parametrize("width", [1, 15, 120])
def test_running_sum_covariance_equals_the_sum_over_lags(width):
    rng = np.random.default_rng(width)
    n = 2500  # per channel; two recordings of two channels
    jac = rng.normal(size=(4 * n, 5)) + 3.0  # an offset: columns far from zero mean
    noise = rng.normal(size=4 * n + width)
    residual = np.convolve(noise, np.ones(width) / width, "valid")[:4 * n]
    cov, lag = hac_covariance(jac, residual, [2 * n, 2 * n], 4 * n - 5)
    channels = [slice(k * n, (k + 1) * n) for k in range(4)]
    expected = _newey_west_by_lags(jac, residual, channels, lag, 4 * n - 5)
    # a moving average of `width` samples has autocorrelation 1 - l / width, below the 0.05
    # floor from l = 0.95 width on (the sample estimate scatters around that)
    assert 0.8 * (width - 1) <= lag <= width
    np.testing.assert_allclose(cov, expected, rtol=1e-10, atol=0)


def test_a_negative_initial_value_starts_negative():
    """dT_su and db_u of Table 1 are negative: the optimiser starts at them, not at their
    magnitudes (the start was all ones, which flipped their signs)."""
    rec = synthetic_recording(Parameters.nominal(), RandomSteps(u_min=-2.0, u_max=2.0, hold_min=1.0,
                                                          hold_max=3.0, seed=1),
                              10.0, sample_rate=100.0)
    problem = FitProblem([rec], Parameters.nominal(), ("dT_su", "db_u", "J_l"), FitOptions())
    assert problem.start[:3].tolist() == [-1.0, -1.0, 1.0]
    assert not np.any(problem.start[3:])  # the nuisance offsets start at zero
    params = problem.params_of(problem.start)
    assert (params.get("dT_su"), params.get("db_u"), params.get("J_l")) == (-0.00575, -0.0084,
                                                                           0.0414)


def test_a_long_recording_is_simulated_in_pieces_that_start_in_rest_phases():
    """60 s of random steps: three pieces of about 20 s, each after the first starting where
    the lower disc rests (its speed exactly zero in the model), covering every sample once;
    the fit says so in its message."""
    rec = synthetic_recording(Parameters.nominal(),
                              RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=6.0,
                                          min_jump=0.5, seed=2), 60.0, sample_rate=200.0,
                              counts_per_rev=4096, noise_std=1e-3, seed=3)
    problem = FitProblem([rec], Parameters.nominal(), ("J_l",), FitOptions())
    pieces = problem.pieces
    assert len(pieces) == 3 and pieces[0].first and not pieces[1].first
    assert [p.rows.start for p in pieces[1:]] == [p.rows.stop for p in pieces[:-1]]
    assert pieces[-1].rows.stop == rec.t.size
    truth = simulate(Parameters.nominal(), RandomSteps(
        u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=6.0, min_jump=0.5, seed=2).samples(60.0),
        60.0, rate=200.0, rtol=1e-10, atol=1e-13)
    for piece in pieces:  # about 20 s: moved into a rest phase within half a segment
        assert 10.0 <= rec.t[piece.rows.stop - 1] - rec.t[piece.rows.start] <= 30.0
    for piece in pieces[1:]:
        assert piece.monitored_speed == 0.0
        assert truth.omega_l[piece.rows.start] == 0.0  # the lower disc is stuck there
        assert abs(piece.twist - truth.alpha[piece.rows.start]) < 3e-3
    single = FitProblem([rec], Parameters.nominal(), ("J_l",), FitOptions(segment=None))
    assert len(single.pieces) == 1
