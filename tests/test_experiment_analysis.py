"""Analysis of one experimental steady-state recording (stickslip.experiment.record and the
steps it is built from: outliers, stick_phases, cycles, friction_curve; windows).

Reference values come from three independent sources, named at each use:

* closed-form synthetic signals whose period, stick duration, peak and mean are set by
  construction (half-sine slip pulses between stick phases, a sinusoid, constants);
* a simulated stick-slip cycle (nominal parameters of the paper's Table 1, u = 1 V) whose
  event times give the exact stick and slip times;
* the measured UFRJ recording (README in the data folder), checked against its README
  (stick near 0 rpm, peaks near 200 rpm, spikes on the top-speed channel), against a plain
  count of mean-level crossings, and across analysis windows.

Noise and spikes are added with fixed seeds.
"""

from __future__ import annotations

import doctest
import functools
import json
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

from helpers import require_ufrj_data
from stickslip.errors import DataError, InputError
from stickslip.experiment import (
    CLASSES,
    RecordOptions,
    analyze_record,
    hampel,
    stability_over_windows,
)
from stickslip.experiment import record as record_module

# the assertions below read the deprecated ``klass`` on purpose (it must keep working);
# test_klass_is_a_deprecated_alias_of_regime checks the warning itself
pytestmark = pytest.mark.filterwarnings("ignore:.*klass is deprecated:DeprecationWarning")

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm


# ---------------------------------------------------------------------------------------------
# synthetic signals


def pulse_train(*, period: float = 1.0, stick: float = 0.4, peak: float = 5.0,
                n_cycles: int = 30, rate: float = 1000.0, peaks=None):
    """Stick for ``stick`` s at omega = 0, then a half-sine slip pulse of height ``peak``
    lasting ``period - stick`` s; returns t, omega, d omega/dt (all exact)."""
    t = np.arange(0.0, n_cycles * period, 1.0 / rate)
    k = np.floor(t / period).astype(int)
    s = t - k * period - stick
    slip = period - stick
    height = peak if peaks is None else np.asarray(peaks, dtype=float)[k]
    sliding = s > 0
    w = np.where(sliding, height * np.sin(np.pi * np.clip(s, 0, None) / slip), 0.0)
    dw = np.where(sliding, height * np.pi / slip * np.cos(np.pi * np.clip(s, 0, None) / slip),
                  0.0)
    return t, w, dw


def band_fraction_half_sine(threshold: float, *, period=1.0, stick=0.4, peak=5.0) -> float:
    """Fraction of a cycle the noiseless pulse train spends with omega <= threshold: the
    stick plus the two ends of the half-sine, 2 slip/pi asin(threshold/peak)."""
    slip = period - stick
    return (stick + 2.0 * slip / math.pi * math.asin(min(threshold / peak, 1.0))) / period


def add_spikes(y, rng, n=10, lo=100, hi=None):
    """Spikes of 1..3 samples, +-(2..4) rad/s, at random places; returns y, spike indices."""
    y = y.copy()
    hi = y.size - 100 if hi is None else hi
    where = np.sort(rng.choice(np.arange(lo, hi, 50), n, replace=False))
    idx = []
    for k, i in enumerate(where):
        width = 1 + k % 3
        y[i:i + width] += (2.0 + k % 3) * (1 if k % 2 else -1)
        idx.extend(range(i, i + width))
    return y, np.array(idx)


# ---------------------------------------------------------------------------------------------
# package conventions


def test_classes_are_the_vocabulary_regimes():
    """One definition of the regimes for simulated and measured steady states."""
    from stickslip.vocabulary import REGIMES

    assert CLASSES is REGIMES
    assert CLASSES == ("sticking", "equilibrium", "stick_slip", "cycle", "unsettled")


def test_import_loads_neither_numba_nor_matplotlib():
    code = ("import sys, stickslip.experiment; "
            "print('numba' in sys.modules, 'matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]


def test_docstring_example():
    result = doctest.testmod(record_module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_klass_is_a_deprecated_alias_of_regime():
    from stickslip.vocabulary import Regime

    t, w, _ = pulse_train(n_cycles=6)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the analysis itself uses no deprecated name
        r = analyze_record(t, w)
    assert r.regime is Regime.STICK_SLIP
    with pytest.warns(DeprecationWarning, match="klass is deprecated; use regime"):
        assert r.klass is r.regime
    data = r.to_dict()
    assert data["class"] == data["regime"] == "stick_slip"
    assert type(data["class"]) is str  # plain strings in files, not enum members


# ---------------------------------------------------------------------------------------------
# synthetic signals with known truth


def test_pulse_train_with_noise_and_spikes_recovers_truth():
    """Truth by construction: period 1 s, stick 0.4 s, peak 5 rad/s, mean 5 (2/pi) 0.6 rad/s;
    30 cycles give 29 complete ones (one rising crossing per cycle)."""
    rng = np.random.default_rng(1)
    sigma = 0.02  # rad/s, 0.4 % of the peak
    t, w, _ = pulse_train()
    y, spikes = add_spikes(w + rng.normal(0.0, sigma, t.size), rng)
    r = analyze_record(t, y)

    assert r.klass == "stick_slip"
    assert r.n_cycles == 29 and r.cycles_with_stick == 29
    # noise level from the second differences: the MAD of 30000 samples is within 1 %
    assert r.noise == pytest.approx(sigma, rel=0.05)
    # a mid-level crossing is shifted by noise/slope; slope there 5 pi/0.6 cos(pi/6) rad/s^2
    timing = sigma / (5.0 * math.pi / 0.6 * math.cos(math.pi / 6))
    assert abs(r.period - 1.0) < 4 * math.sqrt(2) * timing
    assert r.period_std < 4 * math.sqrt(2) * timing
    # edges extrapolated to zero speed: the true stick fraction 0.4 (the fit of a straight
    # line to the concave sine flanks ends each stick a few ms early; where the noise makes
    # the quadratic model fit better, up to 10 ms)
    assert abs(r.stick_fraction - 0.4) < 0.01
    assert np.all(np.abs(r.stick_durations - 0.4) < 0.012)
    # without the refinement the stick band |omega| <= threshold also holds the pulse's ends;
    # noise moves the effective threshold by a few sigma
    band = analyze_record(t, y, options=RecordOptions(edge_fit=0.0))
    lo = band_fraction_half_sine(band.stick_threshold - 3 * sigma)
    hi = band_fraction_half_sine(band.stick_threshold + 3 * sigma)
    assert lo <= band.stick_fraction <= hi
    assert 0.4 <= band.stick_fraction < 0.42
    assert np.all((band.stick_durations >= lo - 0.005) & (band.stick_durations <= hi + 0.005))
    assert abs(r.stick_fraction - 0.4) < abs(band.stick_fraction - 0.4)
    # extremes: the parabola fit averages the noise; the largest of 29 maxima lies within 3 sigma
    assert abs(r.peak_speed - 5.0) < 3 * sigma
    assert abs(r.mean_local_max - 5.0) < sigma
    assert r.mean_local_min == 0.0 and r.std_local_min == 0.0
    # the noise averages out (sigma / sqrt(n) = 1e-4 rad/s); the abs tolerance is loose
    assert r.omega_mean == pytest.approx(5.0 * 2.0 / math.pi * 0.6, abs=3 * sigma / 10)
    # every injected spike sample reported; Gaussian noise beyond 5 MADs on both sides has
    # probability < 6e-7 per sample, so a handful of extra flags at most (spike flanks)
    flagged = set(r.outliers.indices.tolist())
    assert set(spikes.tolist()) <= flagged
    assert len(flagged - set(spikes.tolist())) <= 3
    assert len(r.outliers.events()) == 10
    np.testing.assert_allclose(r.outliers.values, y[r.outliers.indices])
    np.testing.assert_allclose(r.outliers.replaced_by, w[r.outliers.indices], atol=5 * sigma)


def test_simulated_stick_slip_against_event_times():
    """Nominal parameters at u = 1 V stick-slip with period 6.655 s; the stick and slip
    times come from the exact event-driven simulation."""
    import stickslip

    traj = stickslip.simulate(stickslip.Parameters.nominal(), 1.0, 300.0, rate=1000)
    breakaway = traj.event_times("lower", "slip+")
    stops = traj.event_times("lower", "stick")
    true_period = float(np.mean(np.diff(breakaway[1:])))
    true_stick = float(np.mean(breakaway[2:] - stops[1:breakaway.size - 1]))
    rng = np.random.default_rng(2)
    sigma = 0.01  # rad/s
    y, spikes = add_spikes(traj.omega_l + rng.normal(0.0, sigma, traj.t.size), rng)
    r = analyze_record(traj.t, y)

    assert r.klass == "stick_slip"
    # the run starts at rest and breaks free at the first event; that first stick is no cycle
    assert r.transient_cut > breakaway[0]
    assert r.n_cycles >= 42  # 300 s / 6.655 s = 45, less the start and the end
    # timing error at the mid-level crossing: noise over the slope of the clean signal there
    level = 0.5 * (np.percentile(traj.omega_l, 2) + np.percentile(traj.omega_l, 98))
    slope = np.abs(np.gradient(traj.omega_l, traj.t))[np.abs(traj.omega_l - level) < 0.05]
    timing = sigma / float(np.median(slope))
    assert abs(r.period - true_period) < 4 * math.sqrt(2) * timing
    # edges extrapolated to zero speed (omega grows quadratically after breakaway: friction
    # is continuous there): the exact stick fraction, and every stick within 1 % (the
    # extrapolation from quadratic growth that slowly steepens ends them ~15 ms late)
    assert r.stick_fraction == pytest.approx(true_stick / true_period, abs=0.003)
    assert np.all(np.abs(r.stick_durations - true_stick) < 0.01 * true_stick)
    # without the refinement the stick band holds the true stick plus the slow departure
    # from zero, bounded by the clean signal's time in the band at threshold -+ 3 sigma
    band = analyze_record(traj.t, y, options=RecordOptions(edge_fit=0.0))
    analysed = (traj.t >= band.transient_cut) & (traj.t < band.t_end)
    clean = np.abs(traj.omega_l[analysed])
    lo = float(np.mean(clean <= band.stick_threshold - 3 * sigma))
    hi = float(np.mean(clean <= band.stick_threshold + 3 * sigma))
    assert lo <= band.stick_fraction <= hi
    assert band.stick_fraction >= true_stick / true_period
    peak = float(traj.omega_l.max())
    assert abs(r.peak_speed - peak) < 3 * sigma
    assert abs(r.mean_local_max - peak) < sigma
    assert r.mean_local_min == 0.0
    # mean speed over the analysed complete cycles: exact from the lower-disc angle
    theta = np.interp([r.transient_cut, r.t_end], traj.t, traj.theta_l)
    assert r.omega_mean == pytest.approx((theta[1] - theta[0]) / (r.t_end - r.transient_cut),
                                         abs=1e-3)
    assert set(spikes.tolist()) <= set(r.outliers.indices.tolist())


def test_constant_speed_is_equilibrium():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 20.0, 1e-3)
    r = analyze_record(t, 3.0 + rng.normal(0.0, 0.01, t.size))
    assert r.klass == "equilibrium"
    assert r.omega_mean == pytest.approx(3.0, abs=1e-3)  # sigma/sqrt(n) = 7e-5
    assert r.n_cycles == 0 and math.isnan(r.period) and math.isnan(r.mean_local_max)
    assert r.stick_fraction == 0.0
    assert r.transient_cut == 0.0


def test_spin_up_transient_is_cut_before_the_equilibrium():
    """omega = 3 (1 - exp(-t / 0.5)): the transient ends when 3 exp(-t/0.5) enters the band
    around the final level, a few noise levels (3 .. 20 sigma) wide."""
    rng = np.random.default_rng(4)
    sigma, tau = 0.01, 0.5
    t = np.arange(0.0, 20.0, 1e-3)
    r = analyze_record(t, 3.0 * (1.0 - np.exp(-t / tau)) + rng.normal(0.0, sigma, t.size))
    assert r.klass == "equilibrium"
    assert (tau * math.log(3.0 / (20 * sigma)) <= r.transient_cut
            <= tau * math.log(3.0 / (3 * sigma)))
    # what is left of the exponential after the cut is below 20 sigma tau / 18 s = 6e-3 rad/s
    assert r.omega_mean == pytest.approx(3.0, abs=0.01)


def test_rest_is_sticking_and_spikes_are_reported():
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 10.0, 1e-3)
    y, spikes = add_spikes(rng.normal(0.0, 0.01, t.size), rng, n=5)
    r = analyze_record(t, y)
    assert r.klass == "sticking"
    assert r.stick_fraction > 0.99
    assert abs(r.omega_mean) < 1e-3
    assert set(spikes.tolist()) <= set(r.outliers.indices.tolist())


def test_sinusoid_without_stick_is_cycle():
    """5 + 3 sin(2 pi t / 0.8) rad/s: period 0.8 s, maxima 8, minima 2, mean 5, no stick."""
    rng = np.random.default_rng(6)
    sigma = 0.02
    t = np.arange(0.0, 20.0, 1e-3)
    r = analyze_record(t, 5.0 + 3.0 * np.sin(2 * np.pi * t / 0.8)
                       + rng.normal(0.0, sigma, t.size))
    assert r.klass == "cycle"
    assert r.cycles_with_stick == 0 and r.stick_fraction == 0.0
    assert r.n_cycles >= 23  # 25 periods less the partial ones at both ends
    timing = sigma / (3.0 * 2 * np.pi / 0.8)  # noise over the slope at the mid level
    assert abs(r.period - 0.8) < 4 * math.sqrt(2) * timing
    # parabola fits over +-1 % of the period: centred on the noisiest sample, bias < 2 sigma
    assert abs(r.mean_local_max - 8.0) < 2 * sigma
    assert abs(r.mean_local_min - 2.0) < 2 * sigma
    assert r.omega_mean == pytest.approx(5.0, abs=0.01)


def test_growing_oscillation_transient_is_cut():
    """Peaks 5 (1 - 0.6 / 2^k) in cycle k: the reference spread of the last cycles is zero,
    so the 2 % amplitude floor (0.1 rad/s) decides: cycle 5 (peak 4.906) is the first of a
    steady run."""
    peaks = 5.0 * (1.0 - 0.6 * 0.5 ** np.arange(30))
    t, w, _ = pulse_train(peaks=peaks)
    r = analyze_record(t, w)
    assert r.klass == "stick_slip"
    # its mid-level crossing (mid level from the last half of the record, as the analysis)
    level = 0.5 * (np.percentile(w[w.size // 2:], 2) + np.percentile(w[w.size // 2:], 98))
    cycle_5 = 5.0 + 0.4 + 0.6 / math.pi * math.asin(level / peaks[5])
    assert r.transient_cut == pytest.approx(cycle_5, abs=2e-3)
    assert r.n_cycles == 24  # cycles 5 .. 28 (the 30th is cut off by the record's end)


def test_fixed_transient_and_window():
    t, w, _ = pulse_train()
    r = analyze_record(t, w, window=(10.0, 20.0))
    assert r.window == (10.0, 20.0)
    assert r.n_cycles == 9  # crossings at 10.5, ..., 19.5 s
    r = analyze_record(t, w, window=(10.0, 20.0), transient=3.2)
    assert 13.2 <= r.transient_cut < 14.2
    assert r.n_cycles == 6
    assert r.period == pytest.approx(1.0, abs=1e-6)
    assert r.message.find("fixed transient cut") >= 0


def test_drifting_period_is_unsettled():
    """A chirp (frequency 1 -> 2 Hz over 20 s) has no stationary period."""
    t = np.arange(0.0, 20.0, 1e-3)
    phase = 2 * np.pi * (t + t * t / 40.0)
    r = analyze_record(t, 5.0 + 3.0 * np.sin(phase))
    assert r.klass == "unsettled"
    assert "drifts" in r.message
    assert r.n_cycles > 0 and np.isfinite(r.period)  # statistics still reported


def test_stability_over_windows_on_a_periodic_signal():
    t, w, _ = pulse_train()
    s = stability_over_windows(t, w, 3)
    assert s.consistent_class and s.classes[0] == "stick_slip"
    assert s.relative_scatter("period") < 1e-6
    assert s.relative_scatter("stick_fraction") < 1e-3
    data = json.loads(json.dumps(s.to_dict()))
    assert set(data["period"]) == {"values", "mean", "std", "relative_scatter"}
    assert len(s.to_dataframe()) == 3
    assert data["regimes"] == data["classes"] == ["stick_slip"] * 3
    assert list(s.to_dataframe()["regime"]) == ["stick_slip"] * 3


def test_window_stability_offers_the_result_interface(tmp_path):
    from stickslip._result import Result

    t, w, _ = pulse_train()
    s = stability_over_windows(t, w, 3)
    assert isinstance(s, Result)
    s.to_json(tmp_path / "windows.json")
    assert json.loads((tmp_path / "windows.json").read_text()) == \
        json.loads(json.dumps(s.to_dict()))
    text = s.summary()
    assert text.startswith("3 windows: all stick_slip")
    assert all(name in text for name in s.QUANTITIES)
    fig = s.plot()
    assert len(fig.axes) == len(s.QUANTITIES)
    for ax, name in zip(fig.axes, s.QUANTITIES, strict=True):
        points = ax.get_lines()[0]
        np.testing.assert_array_equal(points.get_ydata(), getattr(s, name))
        assert ax.get_title().startswith(name.replace("_", " "))
    assert fig.axes[-1].get_xlabel() == "analysis window [s]"
    assert [tick.get_text() for tick in fig.axes[-1].get_xticklabels()] == \
        [f"{a:g}-{b:g}" for a, b in s.windows]


def test_friction_curve_from_slip_phases():
    """Torque on bit = f(omega) + J omega' in slip (f = 1 + 1.5 exp(-omega/2) N m, J = 0.02
    kg m^2/rad); during stick a holding torque ramps up to the breakaway value
    f(0) + J omega'(0+), where the string torque is continuous."""
    rng = np.random.default_rng(7)
    t, w, dw = pulse_train(n_cycles=20)
    J, sq = 0.02, 0.01

    def f(x):
        return 1.0 + 1.5 * np.exp(-x / 2.0)

    breakaway = float(f(0.0)) + J * 5.0 * math.pi / 0.6
    phase = t % 1.0
    torque = np.where(w > 0, f(w) + J * dw, 1.0 + (breakaway - 1.0) * phase / 0.4)
    torque = torque + rng.normal(0.0, sq, t.size)
    y = w + rng.normal(0.0, 0.005, t.size)

    r = analyze_record(t, y, torque=torque, bit_inertia=J)
    fc = r.friction
    assert fc is not None and fc.inertia_corrected
    assert fc.omega.size >= 15
    assert np.all(fc.omega > r.stick_threshold)  # no stick sample in any bin
    # f is monotonic, so the median of f over a bin is f(median omega): exact reference.
    # Below 1 rad/s the central difference for omega' straddles the stick-slip corner.
    fast = fc.omega > 1.0
    np.testing.assert_allclose(fc.torque[fast], f(fc.omega[fast]), atol=2 * sq)
    assert np.mean(fc.breakaway) == pytest.approx(breakaway, abs=4 * sq)

    raw = analyze_record(t, y, torque=torque).friction
    assert raw is not None and not raw.inertia_corrected
    # without the correction the accelerating and decelerating samples differ by
    # 2 J |omega'| = 2 J (5 pi/0.6) sqrt(1 - (omega/5)^2) at the same speed
    expected = 2 * J * 5.0 * math.pi / 0.6 * np.sqrt(1.0 - (raw.omega / 5.0) ** 2)
    mid = (raw.omega > 1.0) & (raw.omega < 4.0)
    np.testing.assert_allclose((raw.torque_accelerating - raw.torque_decelerating)[mid],
                               expected[mid], rtol=0.1)
    points = r.to_dict()["friction_curve"]
    assert {"omega", "torque"} <= set(points[0])
    assert r.friction_curve[0] == (points[0]["omega"], points[0]["torque"])


def test_to_dict_is_json_and_plot_writes_a_figure(tmp_path):
    rng = np.random.default_rng(8)
    t, w, dw = pulse_train(n_cycles=8)
    y, _ = add_spikes(w + rng.normal(0.0, 0.02, t.size), rng, n=3)
    r = analyze_record(t, y, torque=1.0 + 0.1 * w + rng.normal(0.0, 0.01, t.size))
    data = json.loads(json.dumps(r.to_dict()))
    for key in ("n_cycles", "period", "period_std", "stick_fraction", "stick_fraction_std",
                "peak_speed", "class", "mean_local_max", "std_local_max", "mean_local_min",
                "std_local_min", "omega_mean", "transient_cut", "outliers", "friction_curve"):
        assert key in data
    assert data["outliers"]["count"] == r.outliers.count >= 3
    assert len(data["outliers"]["times"]) == r.outliers.count
    assert data["class"] == "stick_slip"
    frame = r.to_dataframe()
    assert len(frame) == len(r.cycles["t_start"]) and int(frame["steady"].sum()) == r.n_cycles
    path = tmp_path / "record.png"
    fig = r.plot(path)
    assert fig is not None and path.stat().st_size > 10_000
    # speed panel and friction panel, drawing the result's own fields
    assert len(fig.axes) == 2
    speed, friction = fig.axes
    assert (speed.get_xlabel(), speed.get_ylabel()) == ("t [s]", r"$\omega$ [rad/s]")
    assert speed.get_title().startswith(f"stick_slip: {r.n_cycles} cycles")
    labels = [line.get_label() for line in speed.get_lines()]
    assert labels == [r"$\omega$ (cleaned)", "local max", "local min (stick: 0)",
                      f"outliers ({r.outliers.count})"]
    np.testing.assert_array_equal(speed.get_lines()[0].get_ydata(), r.omega)
    steady = r.cycles["steady"].astype(bool)
    np.testing.assert_array_equal(speed.get_lines()[1].get_ydata(),
                                  r.cycles["local_max"][steady])
    assert len(speed.patches) >= len(r.stick_phases)  # one shaded span per stick phase
    assert friction.get_title() == "friction curve (slip phases)"
    assert (friction.get_xlabel(), friction.get_ylabel()) == (r"$\omega$ [rad/s]",
                                                              "torque [N m]")
    assert len(friction.containers) == 1  # the binned medians with their MAD
    rest = analyze_record(t, np.zeros_like(t))
    assert rest.klass == "sticking"
    fig = rest.plot(tmp_path / "rest.svg")
    assert len(fig.axes) == 1 and fig.axes[0].get_title().startswith("sticking: 0 cycles")
    assert json.loads(json.dumps(rest.to_dict()))["period"] is None
    rest.to_json(tmp_path / "rest.json")
    assert json.loads((tmp_path / "rest.json").read_text()) == \
        json.loads(json.dumps(rest.to_dict()))


def test_hampel_keeps_real_features_and_flags_narrow_spikes():
    """Noiseless shapes wider than the window are never flagged; a spike of 3 samples is."""
    h = 25
    u = np.arange(-300, 301) / h
    shapes = {"parabola": -u * u, "corner": -np.abs(u), "cusp": -np.sqrt(np.abs(u)),
              "kink": np.maximum(u, 0.0), "step": np.tanh(5 * u), "jump": (u > 0) * 1.0,
              "peak of width h": np.exp(-(2 * u) ** 2)}
    for name, x in shapes.items():
        assert not hampel(x, h, 5.0).any(), name
    x = np.sin(u)
    x[300:303] += 3.0  # the local MAD of sin over 25 samples is about 0.25
    assert np.flatnonzero(hampel(x, h, 5.0)).tolist() == [300, 301, 302]


# ---------------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize("t, w, match", [
    (np.arange(100.0), np.zeros(99), "differ in length"),
    (np.arange(100.0), np.r_[np.zeros(50), np.nan, np.zeros(49)], "index 50"),
    (np.r_[np.arange(50.0), 48.5, np.arange(51.0, 100.0)], np.zeros(100), "strictly increasing"),
    (np.r_[np.arange(50.0), np.arange(500.0, 550.0)], np.zeros(100), "gap"),
    (np.arange(10.0), np.zeros(10), "too short"),
    (np.arange(0.0, 0.05, 1e-3), np.zeros(50), "too short"),
])
def test_bad_records_raise_data_error(t, w, match):
    with pytest.raises(DataError, match=match):
        analyze_record(t, w)


def test_bad_torque_and_options_raise():
    t = np.arange(0.0, 2.0, 1e-3)
    w = np.zeros_like(t)
    with pytest.raises(DataError, match="torque"):
        analyze_record(t, w, torque=np.zeros(5))
    with pytest.raises(DataError, match="torque"):
        analyze_record(t, w, torque=np.full(t.size, np.inf))
    for kwargs, match in [({"window": (1.0, 0.5)}, "window"), ({"window": (5.0, 6.0)},
                                                               "outside"),
                          ({"transient": "later"}, "transient"), ({"transient": -1.0},
                                                                  "transient"),
                          ({"stick_threshold": 0.0}, "stick_threshold"),
                          ({"bit_inertia": 0.1}, "torque")]:
        with pytest.raises(InputError, match=match):
            analyze_record(t, w, **kwargs)
    with pytest.raises(DataError, match="after the transient cut"):
        analyze_record(t, w, transient=1.99)
    with pytest.raises(InputError, match="release_factor"):
        RecordOptions(release_factor=0.5)
    with pytest.raises(InputError, match="outlier_sigmas"):
        RecordOptions(outlier_sigmas=0.0)
    with pytest.raises(InputError, match="windows"):
        stability_over_windows(t, w, [])


# ---------------------------------------------------------------------------------------------
# the measured UFRJ recording


def ufrj_data() -> dict[str, np.ndarray]:
    """The UFRJ channels in SI units; skips (fails under STICKSLIP_REQUIRE_DATA=1) without
    the file. Called in each test body, so that a missing file is a failed test, not a setup
    error."""
    return _load_ufrj(require_ufrj_data())


@functools.cache
def _load_ufrj(path) -> dict[str, np.ndarray]:
    from scipy.io import loadmat

    data = loadmat(path)
    return {"t": data["Time_Sample_175_complete"].ravel(),
            "bit": data["Bit_Speed_Sample_175_complete"].ravel() * RPM,
            "top": data["Top_Speed_Sample_175_complete"].ravel() * RPM,
            "torque": data["Bit_Torque_Sample_175_complete"].ravel()}


def _mean_level_up_crossings(t, w, t0, t1):
    """Plain count of upward crossings of the mean (no hysteresis): independent check."""
    s = (t >= t0) & (t <= t1)
    x = w[s] - w[s].mean()
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    return up.size, float(np.mean(np.diff(t[s][up])))


def test_ufrj_calibration_window_is_sustained_stick_slip():
    """README: the bit sticks near 0 rpm and peaks near 200 rpm; the original authors
    calibrate on t = 37 .. 41 s."""
    ufrj = ufrj_data()
    r = analyze_record(ufrj["t"], ufrj["bit"], window=(37.0, 41.0))
    assert r.klass == "stick_slip"
    assert r.cycles_with_stick == r.n_cycles >= 9  # 4 s at about 0.37 s per cycle
    assert 180 * RPM < r.peak_speed < 220 * RPM
    assert r.mean_local_min == 0.0
    assert r.outliers.count == 0  # the bit channel is smooth: a flag would be a false alarm
    n_up, period_up = _mean_level_up_crossings(ufrj["t"], ufrj["bit"], r.transient_cut,
                                               r.t_end)
    assert abs(n_up - 1 - r.n_cycles) <= 1
    assert r.period == pytest.approx(period_up, rel=0.02)
    # stick fraction = share of the analysed samples inside the band, up to the hysteresis
    # and the interpolated phase ends (a sample is 1 ms of a 364 ms cycle)
    analysed = (r.t >= r.transient_cut) & (r.t < r.t_end)
    inside = float(np.mean(np.abs(r.omega[analysed]) <= r.stick_threshold))
    assert r.stick_fraction == pytest.approx(inside, abs=0.01)


UFRJ_WINDOWS = [(30.0, 38.0), (32.0, 40.0), (34.0, 42.0), (36.0, 44.0), (38.0, 46.0),
                (40.0, 48.0), (37.0, 41.0), (30.0, 48.0)]


def test_ufrj_statistics_are_stable_across_windows():
    """Within the sustained stick-slip of 30 .. 48 s (between the long stick episodes at
    28 and 50 s) the window changes period and stick fraction by no more than twice the
    standard error that the cycle-to-cycle scatter alone gives a window's mean, and the
    cycle count per second by no more than that plus the partial cycle lost at a window's
    end (1 / n_cycles)."""
    ufrj = ufrj_data()
    s = stability_over_windows(ufrj["t"], ufrj["bit"], UFRJ_WINDOWS)
    assert s.consistent_class and s.classes[0] == "stick_slip"
    n = np.array([a.n_cycles for a in s.analyses], dtype=float)
    se_period = np.median([a.period_std / a.period for a in s.analyses] / np.sqrt(n))
    se_stick = np.median([a.stick_fraction_std / a.stick_fraction for a in s.analyses]
                         / np.sqrt(n))
    assert s.relative_scatter("period") < 2 * se_period
    assert s.relative_scatter("cycle_rate") < 2 * se_period + 1.0 / np.median(n)
    assert s.relative_scatter("stick_fraction") < 2 * se_stick
    # and in absolute terms (measured: period 2.2 %, stick fraction 3.2 %, rate 3.5 %)
    assert s.relative_scatter("period") < 0.05
    assert s.relative_scatter("stick_fraction") < 0.1
    assert s.relative_scatter("cycle_rate") < 0.1


def test_ufrj_top_speed_spikes_are_outliers():
    """The top-speed channel has spikes to about -200 rpm (README, sensor artefacts): every
    isolated one (30 .. 48 s) and nearly all (>= 95 %) of the record's runs below -100 rpm
    are flagged; the bit channel has none."""
    ufrj = ufrj_data()
    t, top = ufrj["t"], ufrj["top"]
    below = np.flatnonzero(np.diff(np.r_[0, (top < -100 * RPM).astype(int), 0]))
    runs = below.reshape(-1, 2)  # [first, one past last] of each run below -100 rpm
    r = analyze_record(t, top)
    flagged = np.zeros(t.size, dtype=bool)
    flagged[r.outliers.indices] = True
    hit = np.array([flagged[a:b].any() for a, b in runs])
    assert hit.mean() >= 0.95
    window = (t[runs[:, 0]] > 30.0) & (t[runs[:, 0]] < 48.0)
    assert window.sum() == 3 and hit[window].all()
    rw = analyze_record(t, top, window=(30.0, 48.0))
    assert rw.omega.min() > -100 * RPM
    assert rw.outliers.count < 0.01 * rw.t.size
    assert analyze_record(t, ufrj["bit"]).outliers.count == 0


def test_ufrj_friction_curve_from_bit_torque():
    """Bit torque against bit speed in the slip phases of 30 .. 48 s. A self-excited
    stick-slip needs a torque that falls with speed over part of the range; the curve shows
    it (rank correlation of the bin medians with speed below -0.8)."""
    ufrj = ufrj_data()
    from scipy.stats import spearmanr

    r = analyze_record(ufrj["t"], ufrj["bit"], torque=ufrj["torque"], window=(30.0, 48.0))
    fc = r.friction
    assert fc is not None and fc.omega.size >= 15
    assert fc.omega.min() < 2.0 and fc.omega.max() > 18.0
    q = ufrj["torque"]
    assert np.all((fc.torque > q.min()) & (fc.torque < q.max()))
    assert spearmanr(fc.omega, fc.torque).statistic < -0.8
    assert fc.breakaway.size >= 0.9 * r.n_cycles
    assert len(r.to_dict()["friction_curve"]) == fc.omega.size


def test_ufrj_whole_record_is_not_stationary():
    """Over the whole minute the peaks change level (about 16.7 rad/s in the first half of
    the cycles, 18.9 in the second) and three stick phases last over a second (at about 28,
    50 and 56 s, where the torque sits at its maximum): the verdict is unsettled, with the
    cycle statistics still reported."""
    ufrj = ufrj_data()
    r = analyze_record(ufrj["t"], ufrj["bit"])
    assert r.klass == "unsettled" and "drifts" in r.message
    long = r.stick_phases[r.stick_phases[:, 1] - r.stick_phases[:, 0] > 1.0]
    assert long.shape[0] == 3
    np.testing.assert_allclose(long[:, 0], [28.0, 50.4, 56.3], atol=0.5)
    assert r.n_cycles > 100 and np.isfinite(r.period)
