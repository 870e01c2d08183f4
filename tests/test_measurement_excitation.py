"""Excitation signals: limits, hold times, DAC grid, spectra, sweeps, reproducibility,
validation, and use as simulator input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stickslip as ss
from stickslip.errors import InputError
from stickslip.measurement import Chirp, Excitation, Multisine, RandomSteps


def on_grid(t: np.ndarray, rate: float) -> bool:
    k = t * rate
    return bool(np.all(np.abs(k - np.round(k)) < 1e-9))


# -- random steps ---------------------------------------------------------------------------
def test_random_steps_respect_limits_holds_and_grid():
    spec = RandomSteps(u_min=0.8, u_max=3.2, hold_min=0.25, hold_max=1.5, dac_rate=200.0,
                       min_jump=0.4, seed=11)
    duration = 600.0
    t, u = spec.samples(duration)
    assert t[0] == 0.0 and t[-1] < duration
    assert np.all((u >= 0.8) & (u <= 3.2))
    holds = np.diff(t)
    assert np.all(holds >= 0.25 - 1e-12) and np.all(holds <= 1.5 + 1e-12)
    assert duration - t[-1] <= 1.5 + 1e-12  # the last hold, cut by the end of the record
    assert on_grid(t, 200.0)
    assert np.all(np.abs(np.diff(u)) >= 0.4 - 1e-12)
    # holds are uniform on the 251 whole DAC periods 50..300: mean 175 periods = 0.875 s; the
    # mean of ~690 holds has std (300 - 50) / sqrt(12 * 690) / 200 s = 0.0137 s; allow 4 sigma
    assert holds.mean() == pytest.approx(0.875, abs=4 * 0.0137)


def test_random_steps_level_distribution_without_min_jump():
    # levels uniform on [u_min, u_max]: mean (u_min + u_max)/2, std (u_max - u_min)/sqrt(12)
    spec = RandomSteps(u_min=-1.0, u_max=2.0, hold_min=0.01, hold_max=0.05, seed=3)
    _, u = spec.samples(200.0)
    n = u.size
    assert n > 5000
    assert u.mean() == pytest.approx(0.5, abs=4 * 3.0 / math.sqrt(12 * n))
    assert u.std() == pytest.approx(3.0 / math.sqrt(12), rel=0.05)


def test_random_steps_are_reproducible():
    spec = RandomSteps(u_min=0.0, u_max=1.0, hold_min=0.1, hold_max=0.3, seed=5)
    a, b = spec.samples(30.0), spec.samples(30.0)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    c = RandomSteps(u_min=0.0, u_max=1.0, hold_min=0.1, hold_max=0.3, seed=6).samples(30.0)
    assert not np.array_equal(a[1][:5], c[1][:5])
    # a longer record starts with the same steps
    longer = spec.samples(60.0)
    np.testing.assert_array_equal(longer[1][:a[1].size], a[1])


# -- multisine ------------------------------------------------------------------------------
def test_multisine_fills_the_range_with_only_its_frequencies():
    freqs = (0.1, 0.25, 0.5, 1.3, 4.0)
    spec = Multisine(frequencies=freqs, u_min=1.0, u_max=3.0, dac_rate=500.0, seed=2)
    duration = 20.0  # every frequency is a multiple of 1/20 Hz: whole periods, no leakage
    t, u = spec.samples(duration)
    np.testing.assert_array_equal(t, np.arange(10000) / 500.0)
    assert np.all((u >= 1.0) & (u <= 3.0))
    # the peak is scaled to the range: one of the limits is reached (to rounding)
    assert min(3.0 - u.max(), u.min() - 1.0) < 1e-12
    spectrum = np.abs(np.fft.rfft(u - 2.0)) ** 2
    bins = [round(f * duration) for f in freqs]
    off_lines = np.delete(spectrum, bins)
    assert off_lines.sum() / spectrum.sum() < 1e-20  # measured 1e-28: rounding only
    # equal amplitudes: equal power in each line (to rounding)
    np.testing.assert_allclose(spectrum[bins], spectrum[bins].mean(), rtol=1e-9)


def test_multisine_relative_amplitudes():
    spec = Multisine(frequencies=(0.5, 1.0), u_min=-1.0, u_max=1.0, amplitudes=(1.0, 0.25),
                     dac_rate=100.0, seed=0)
    _, u = spec.samples(10.0)
    spectrum = np.abs(np.fft.rfft(u))
    assert spectrum[10] / spectrum[5] == pytest.approx(0.25, rel=1e-9)


def test_multisine_crest_factor():
    freqs = tuple(0.1 * np.arange(1, 11))  # 10 harmonics of 0.1 Hz
    best = Multisine(freqs, 0.0, 2.0, seed=7, n_trials=20)
    first = Multisine(freqs, 0.0, 2.0, seed=7, n_trials=1)
    # the first random draw is among the 20 tried: the best is at least as good
    assert best.crest_factor(10.0) <= first.crest_factor(10.0)
    # zero phases: peak N, RMS sqrt(N/2), crest sqrt(2N) = 4.47 for N = 10; Schroeder's phases
    # are designed for low crest factors on harmonic grids (measured 1.92)
    schroeder = Multisine(freqs, 0.0, 2.0, phases="schroeder")
    assert schroeder.crest_factor(10.0) < 0.5 * math.sqrt(20)
    t, u = best.samples(10.0)
    s = u - 1.0
    assert best.crest_factor(10.0) == pytest.approx(np.max(np.abs(s)) / np.sqrt(np.mean(s ** 2)),
                                                    rel=1e-12)


def test_multisine_is_reproducible():
    spec = Multisine((0.2, 0.7, 1.1), 0.0, 1.0, seed=42)
    np.testing.assert_array_equal(spec.samples(5.0)[1], spec.samples(5.0)[1])
    other = Multisine((0.2, 0.7, 1.1), 0.0, 1.0, seed=43)
    assert not np.array_equal(spec.samples(5.0)[1], other.samples(5.0)[1])


# -- chirp ----------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["linear", "logarithmic"])
def test_chirp_sweeps_its_frequencies(method):
    f0, f1, sweep = 0.2, 5.0, 10.0
    spec = Chirp(f0=f0, f1=f1, sweep_duration=sweep, u_min=0.5, u_max=2.5, dac_rate=2000.0,
                 method=method)
    t, u = spec.samples(sweep)
    assert u[0] == pytest.approx(1.5, abs=1e-15)  # starts at the midpoint
    assert np.all((u >= 0.5 - 1e-12) & (u <= 2.5 + 1e-12))
    # the number of zero crossings of u - mid is 2 x the cycles, the integral of f(t):
    # linear (f0 + f1)/2 T = 26; logarithmic f0 T (r - 1) / ln r with r = f1/f0: 14.9
    cycles = (0.5 * (f0 + f1) * sweep if method == "linear"
              else f0 * sweep * (f1 / f0 - 1) / math.log(f1 / f0))
    signs = np.sign(u[1:] - 1.5)
    crossings = np.count_nonzero(signs[1:] != signs[:-1])
    assert abs(crossings - 2 * cycles) <= 2
    np.testing.assert_allclose(spec.frequency([0.0, sweep - 1e-12]), [f0, f1], rtol=1e-9)
    # the instantaneous frequency is the derivative of the phase / 2 pi
    tm = np.linspace(0.5, 9.5, 7)
    dphi = (spec.phase(tm + 1e-6) - spec.phase(tm - 1e-6)) / 2e-6
    np.testing.assert_allclose(dphi / (2 * math.pi), spec.frequency(tm), rtol=1e-6)


def test_chirp_repeats_after_its_sweep():
    spec = Chirp(f0=0.5, f1=2.0, sweep_duration=4.0, u_min=0.0, u_max=1.0, dac_rate=100.0)
    t, u = spec.samples(12.0)
    np.testing.assert_allclose(u[400:800], u[:400], atol=1e-12)
    np.testing.assert_allclose(u[800:], u[:400], atol=1e-12)


# -- validation -----------------------------------------------------------------------------
@pytest.mark.parametrize(("make", "match"), [
    (lambda: RandomSteps(2.0, 1.0, 0.1, 0.2), r"RandomSteps.u_max = 1.0 V must be greater"),
    (lambda: RandomSteps(0.0, 1.0, -0.1, 0.2), r"RandomSteps.hold_min = -0.1 must be > 0"),
    (lambda: RandomSteps(0.0, 1.0, 0.3, 0.2), r"RandomSteps.hold_max = 0.2 s must be >="),
    (lambda: RandomSteps(0.0, 1.0, 0.0101, 0.0109, dac_rate=100.0),
     r"RandomSteps.hold_min..hold_max .* no whole number of DAC periods"),
    (lambda: RandomSteps(0.0, 1.0, 0.1, 0.2, min_jump=0.5), r"RandomSteps.min_jump = 0.5"),
    (lambda: RandomSteps(0.0, 1.0, 0.1, 0.2, dac_rate=0.0), r"RandomSteps.dac_rate = 0.0"),
    (lambda: RandomSteps(0.0, math.nan, 0.1, 0.2), r"RandomSteps.u_max = nan must be finite"),
    (lambda: RandomSteps(0.0, 1.0, 0.1, 0.2, seed=-1), r"RandomSteps.seed = -1"),
    (lambda: Multisine((1.0, 600.0), 0.0, 1.0), r"Multisine.frequencies\[1\] = 600.0 Hz must "
                                                r"lie in \(0, dac_rate / 2\) = \(0, 500\)"),
    (lambda: Multisine((), 0.0, 1.0), r"Multisine.frequencies must hold at least one"),
    (lambda: Multisine((1.0, 1.0), 0.0, 1.0), r"Multisine.frequencies = .* must be distinct"),
    (lambda: Multisine((1.0, 2.0), 0.0, 1.0, amplitudes=(1.0,)),
     r"Multisine.amplitudes has 1 entries for 2 frequencies"),
    (lambda: Multisine((1.0,), 0.0, 1.0, amplitudes=(-1.0,)), r"Multisine.amplitudes\[0\]"),
    (lambda: Multisine((1.0,), 0.0, 1.0, phases="zero"), r"Multisine.phases = 'zero'"),
    (lambda: Multisine((1.0,), 0.0, 1.0, n_trials=0), r"Multisine.n_trials = 0"),
    (lambda: Chirp(0.1, 900.0, 10.0, 0.0, 1.0), r"Chirp.f1 = 900.0 Hz must be below"),
    (lambda: Chirp(0.0, 1.0, 10.0, 0.0, 1.0), r"Chirp.f0 = 0.0 must be > 0"),
    (lambda: Chirp(0.1, 1.0, -1.0, 0.0, 1.0), r"Chirp.sweep_duration = -1.0 must be > 0"),
    (lambda: Chirp(0.1, 1.0, 10.0, 0.0, 1.0, method="cubic"), r"Chirp.method = 'cubic'"),
])
def test_invalid_specs_name_the_field(make, match):
    with pytest.raises(InputError, match=match):
        make()


@pytest.mark.parametrize("spec", [RandomSteps(0.0, 1.0, 0.1, 0.2, seed=0),
                                  Multisine((1.0,), 0.0, 1.0, seed=0),
                                  Chirp(0.1, 1.0, 10.0, 0.0, 1.0)])
def test_invalid_duration(spec):
    for bad in (0.0, -1.0, math.inf, "ten"):
        with pytest.raises(InputError, match="duration"):
            spec.samples(bad)


def test_specs_are_frozen_and_describe_themselves():
    spec = Multisine([0.5, 1.0], 0, 2, seed=1)
    assert spec.frequencies == (0.5, 1.0) and isinstance(spec.u_min, float)
    with pytest.raises(AttributeError):
        spec.u_min = 1.0  # type: ignore[misc]
    assert spec.to_dict()["kind"] == "Multisine"
    assert isinstance(spec, Excitation)


# -- as simulator input ---------------------------------------------------------------------
@pytest.mark.parametrize("spec", [
    RandomSteps(0.5, 2.5, 0.5, 2.0, seed=9),
    Multisine((0.1, 0.3, 0.9), 0.5, 2.5, dac_rate=100.0, seed=9),
    Chirp(0.05, 1.0, 10.0, 0.5, 2.5, dac_rate=100.0),
])
def test_samples_drive_the_simulator(nominal, spec):
    t_k, u_k = spec.samples(10.0)
    traj = ss.simulate(nominal, (t_k, u_k), 10.0, rate=100.0)
    assert traj.success
    # the trajectory's input is the zero-order hold of the samples
    index = np.searchsorted(t_k, traj.t, side="right") - 1
    np.testing.assert_array_equal(traj.u, u_k[index])
    assert np.all((traj.u >= spec.u_min) & (traj.u <= spec.u_max))
