"""A fitted rig predicted on every window of a recording, fitted to several windows at once,
and the stability of its estimates across disjoint windows (issue 33), on a synthetic twin of
the UFRJ rig whose truth is known.

References: the twin is simulated with known parameters (those fitted to the UFRJ recording,
README) under a top speed and weight on bit like the recording's (a 2.75 Hz oscillation about
a mean that drifts between windows, so that the statistics differ from window to window),
sampled at 1 kHz by 2^14-count encoders (the speeds are the differenced counts: encoder
noise) with torque noise. The truth must predict its own record within the measurement's
spread; a rig with another friction level must not; the joint fit must recover the truth;
the z-scores of independent window fits must look N(0, 1).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import stickslip as ss
from stickslip.errors import InputError
from stickslip.friction import StribeckFriction
from stickslip.identify.fit import FitOptions
from stickslip.identify.speed_driven import fit_windows, identify_speed_driven, integrated
from stickslip.identify.stability import stability_scores, window_stability
from stickslip.identify.validation import (
    TARGETS,
    record_windows,
    robust_spread,
    validate_record,
)
from stickslip.measurement.recording import Recording
from stickslip.rig import Drive, Inertia, Rig, Spring

TRUTH = {"spring1.k": 1.84, "spring1.c": 0.11, "bit.friction.T_s": 0.0049,
         "bit.friction.omega_s": 24.0, "bit.friction.delta": 1.28, "bit.J": 4.7e-4}
FREE = ["spring1.k", "spring1.c", "bit.friction.T_s", "bit.friction.omega_s",
        "bit.friction.delta"]
COUNTS = 2**14  # encoder counts per revolution
STICK = 0.5  # [rad/s]


def _rig(k=1.84, c=0.11, T_s=0.0049, omega_s=24.0, delta=1.28, J=4.7e-4) -> Rig:
    law = StribeckFriction(T_s=T_s, T_c=0.0, omega_s=omega_s, delta=delta, b=0.0)
    return Rig("twin", (Inertia("top", 1.0), Inertia("bit", J, friction=law,
                                                     normal_force=554.0)),
               (Spring(k, c),), Drive("speed"))


def _encoder_speed(t: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """The speed a 1 kHz encoder reads: the counted angle differenced (central)."""
    q = 2 * math.pi / COUNTS
    return np.gradient(np.floor(theta / q) * q, t)


def twin_recording(duration: float = 24.0, seed: int = 3, encoder: bool = True) -> Recording:
    """The twin's record: speeds from 2^14-count encoders (``encoder``), or the true speeds
    with Gaussian noise of 0.02 rad/s (the noise the fit's standard errors model)."""
    truth = _rig()
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(0.0, duration, 1e-3), 9)
    mean = 8.7 + 1.2 * np.sin(2 * np.pi * t / 17.0)
    top = mean + 6.0 * np.sin(2 * np.pi * 2.75 * t) + 1.5 * np.sin(2 * np.pi * 5.5 * t + 0.4)
    wob = 554.0 * (1.0 + 0.15 * np.sin(2 * np.pi * 2.75 * t + 1.0)
                   + 0.1 * np.sin(2 * np.pi * t / 11.0))
    run = ss.simulate(truth, (t, top), float(t[-1]), x0=[-2.0 / 1.84, top[0], 0.0],
                      rate=1000.0, normal_force={"bit": (t, wob)})
    bit = np.interp(t, run.t, run.speed("bit"))
    twist = np.interp(t, run.t, run.twists[:, 0])
    torque = -(1.84 * twist + 0.11 * (bit - top))
    theta_u, theta_l = integrated(t, top), integrated(t, bit)
    if encoder:
        top_read, bit_read = _encoder_speed(t, theta_u), _encoder_speed(t, theta_l)
    else:
        top_read = top + rng.normal(0, 0.02, t.size)
        bit_read = bit + rng.normal(0, 0.02, t.size)
    return Recording(t=t, omega_u=top_read, omega_l=bit_read,
                     torque=torque + rng.normal(0, 0.01, t.size), normal_force=wob,
                     source="twin")


@pytest.fixture(scope="module")
def twin():
    return twin_recording()


def test_windows_of_a_span_and_bad_windows():
    t = np.round(np.arange(0.0, 59.0, 1e-3), 9)  # 0 ... 58.999 s, like the UFRJ record
    rec = Recording(t=t, omega_u=np.ones(t.size), omega_l=np.ones(t.size), source="r")
    spans = record_windows(rec, (20.0, 58.0), 4.0)
    assert spans[0] == (20.0, 24.0) and spans[-1] == (52.0, 56.0) and len(spans) == 9
    # the whole record: the last window may end at the last sample (58.999 s)
    assert record_windows(rec, None, 59.0 / 4)[-1][1] == pytest.approx(58.999)
    assert len(record_windows(rec, (20.0, 30.0), 4.0, 2.0)) == 4  # overlapping starts
    with pytest.raises(InputError, match="outside the recording"):
        record_windows(rec, (50.0, 70.0))
    with pytest.raises(InputError, match="no complete window"):
        record_windows(rec, (20.0, 22.0), 4.0)
    with pytest.raises(InputError, match="positive number"):
        record_windows(rec, (20.0, 30.0), float("nan"))
    with pytest.raises(InputError, match="overlap"):
        fit_windows([(1.0, 3.0), (2.0, 4.0)])
    with pytest.raises(InputError, match="finite and increasing"):
        fit_windows([(3.0, 1.0)])
    assert fit_windows((1, 2)) == [(1.0, 2.0)]
    assert robust_spread(np.array([1.0, 1.0, 1.0, 50.0])) == 0.0  # the outlier ignored
    with pytest.raises(InputError, match="outside the recording"):
        validate_record(rec, _rig(), [(50.0, 70.0)])
    with pytest.raises(InputError, match="stick speed"):
        validate_record(rec, _rig(), [(1.0, 2.0)], stick_speed=float("nan"))


def test_the_truth_predicts_its_own_record_within_the_spread(twin):
    """Every window of the twin predicted by the true rig: period, speeds, stick time per
    cycle and torques within the targets or the spread on every window (the free runs start
    from the measured state, which the encoder noise blurs); a rig whose friction level is
    40 % higher misses the period, the peak speed and the torques (the validation can
    fail)."""
    windows = record_windows(twin, (0.0, 24.0), 4.0)
    result = validate_record(twin, _rig(), windows, stick_speed=STICK, quiet=True)
    assert len(result.windows) == 6
    measured_stick = [w["measured"]["stick_time"] for w in result.windows]
    assert max(measured_stick) - min(measured_stick) > 0.005  # the windows differ
    for key in TARGETS:
        assert result.scores[key]["met"], (key, result.scores[key])
    for key in ("period", "mean_speed", "peak_speed"):
        assert result.scores[key]["within"] == 1.0, (key, result.scores[key])
    assert result.scores["stick_time"]["mean_rel_error"] < 0.10
    wrong = validate_record(twin, _rig(T_s=0.0049 * 1.4), windows, stick_speed=STICK,
                            quiet=True)
    for key in ("period", "peak_speed", "torque_peak", "torque_trough"):
        assert not wrong.scores[key]["met"], (key, wrong.scores[key])


def test_the_validate_command_writes_table_json_and_figure(twin, tmp_path):
    from helpers import assert_png
    from stickslip.cli import main

    data = tmp_path / "twin.csv"
    twin.to_csv(data)
    rig = tmp_path / "twin.toml"
    _rig().to_toml(str(rig))
    out = tmp_path / "v.json"
    table, fig = tmp_path / "v.csv", tmp_path / "v.png"
    code = main(["experiment", "validate", "--rig", str(rig), "--data", str(data),
                 "--span", "0", "16", "--length", "4", "--fit-window", "4", "8",
                 "--stick-speed", str(STICK), "--json", str(out), "--csv", str(table),
                 "--plot", str(fig), "--quiet"])
    assert code == 0
    doc = json.loads(out.read_text())
    assert [w["role"] for w in doc["windows"]] == ["validation", "fit", "validation",
                                                   "validation"]
    assert doc["scores"]["period"]["n"] == 3
    lines = table.read_text().splitlines()
    assert lines[0].startswith("# rig twin") and "stick_time [s]" in lines[0]
    assert lines[1].startswith("t0,t1,role,fit_percent,measured_period")
    assert len(lines) == 2 + 4
    assert_png(fig)


@pytest.mark.parametrize("argv, message", [
    (["--span", "0", "30"], "outside the recording"),
    (["--length", "-1"], "positive number"),
    (["--window", "2", "1"], "finite and increasing"),
    (["--window", "1", "3", "--span", "0", "4"], "leave out --span"),
    (["--stick-speed", "0"], "stick speed"),
])
def test_the_validate_command_refuses_bad_input_in_one_line(twin, tmp_path, capsys, argv,
                                                            message):
    from stickslip.cli import main

    data = tmp_path / "twin.csv"
    twin.window(0.0, 8.0).to_csv(data)
    rig = tmp_path / "twin.toml"
    _rig().to_toml(str(rig))
    code = main(["experiment", "validate", "--rig", str(rig), "--data", str(data),
                 "--quiet", *argv])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and message in err, err


def test_the_validate_command_names_a_malformed_file(tmp_path, capsys):
    from stickslip.cli import main

    bad = tmp_path / "bad.csv"
    bad.write_text("t,omega_u,omega_l\n0,1,1\n0.001,nan,1\n0.002,1\n")
    rig = tmp_path / "twin.toml"
    _rig().to_toml(str(rig))
    code = main(["experiment", "validate", "--rig", str(rig), "--data", str(bad), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "bad.csv" in err, err


@pytest.fixture(scope="module")
def gaussian_twin():
    """The twin with Gaussian speed noise, the noise the fit's standard errors model (with
    the encoders' speeds instead, one 3-s window measured within 1.5 % of the truth, up to 9
    standard errors off on the bit's inertia: the common bias of the z-score test below)."""
    return twin_recording(duration=20.0, seed=5, encoder=False)


GUESS = {"k": 1.84 * 1.2, "c": 0.13, "T_s": 0.0049 * 1.2, "omega_s": 18.0, "delta": 1.6,
         "J": 0.02}


@pytest.fixture(scope="module")
def window_fits(gaussian_twin):
    """The twin fitted on three disjoint 2-s windows, each on its own (from a start 20-30 %
    off)."""
    return window_stability(gaussian_twin, _rig(**GUESS), FREE,
                            [(1.0, 3.0), (9.0, 11.0), (17.0, 19.0)], stick_speed=STICK,
                            options=FitOptions(segment=0.5))


@pytest.mark.slow
def test_z_scores_of_disjoint_windows_look_standard_normal(window_fits):
    """About the windows' weighted mean: every |z| < 3.5, the root mean square of all of
    them between 0.3 and 2 (N(0, 1): 1), no chi2 p-value below 0.001. Against the truth the
    estimates are within 2 % (measured: 0.02-0.8 %; the bias common to all windows, up to 7
    standard errors on the bit's inertia, is the method's, not the windows' scatter)."""
    z_mean = [z for s in window_fits.scores.values() for z in s["z"]]
    assert max(abs(z) for z in z_mean) < 3.5, z_mean
    assert 0.3 < math.sqrt(np.mean(np.square(z_mean))) < 2.0, z_mean
    assert min(s["p_value"] for s in window_fits.scores.values()) > 1e-3
    assert window_fits.max_abs_z < 3.5
    for path, value in TRUTH.items():
        for estimate in window_fits.estimates[path]:
            assert abs(estimate - value) < 0.02 * value, (path, estimate, value)
    assert "chi2/dof" in window_fits.summary()


@pytest.mark.slow
def test_a_joint_fit_of_two_windows_recovers_the_truth(gaussian_twin, window_fits):
    """One parameter set fitted to two disjoint windows at once: within 3 standard errors or
    2 % of the truth (the method's common bias, see above), with standard errors smaller
    than a single window's (more data)."""
    joint = identify_speed_driven(gaussian_twin, _rig(**GUESS), FREE,
                                  window=[(1.0, 3.0), (9.0, 11.0)],
                                  stick_speed=STICK, options=FitOptions(segment=0.5))
    assert [w["role"] for w in joint.windows] == ["fit", "fit"]
    for path, value in TRUTH.items():
        error = abs(joint.estimates[path] - value)
        assert error < max(3.0 * joint.standard_errors[path], 0.02 * value), \
            (path, joint.estimates[path], value, joint.standard_errors[path])
    single = window_fits.standard_errors
    for path in FREE:
        assert joint.standard_errors[path] < max(single[path][:2]), path


def test_stability_scores_closed_form():
    """Two estimates 1 +- 1 and 3 +- 1: weighted mean 2 +- 1/sqrt(2), z = -+sqrt(2)
    ((x - mean) / sqrt(1 - 1/2)), chi2 = 2 with one degree of freedom."""
    s = stability_scores([1.0, 3.0], [1.0, 1.0])
    assert s["mean"] == pytest.approx(2.0) and s["mean_se"] == pytest.approx(2 ** -0.5)
    assert s["z"] == pytest.approx([-math.sqrt(2), math.sqrt(2)])
    assert s["chi2"] == pytest.approx(2.0) and s["dof"] == 1
    assert s["p_value"] == pytest.approx(0.157299, abs=1e-6)
    with pytest.raises(InputError, match="at least two"):
        stability_scores([1.0], [1.0])
    with pytest.raises(InputError, match="positive finite"):
        stability_scores([1.0, 2.0], [1.0, 0.0])


def test_the_truth_wins_every_window_against_a_wrong_rig(twin):
    from stickslip.identify.validation import window_errors, wins_and_losses

    windows = record_windows(twin, (0.0, 12.0), 4.0)
    truth = validate_record(twin, _rig(), windows, stick_speed=STICK, quiet=True)
    wrong = validate_record(twin, _rig(k=1.84 * 1.3), windows, stick_speed=STICK, quiet=True)
    assert max(window_errors(truth)) < 0.5
    assert all(a < b for a, b in zip(window_errors(truth), window_errors(wrong), strict=True))
    verdict = wins_and_losses(truth, wrong)
    assert verdict["wins"] == [list(w) for w in windows] and verdict["losses"] == []
    with pytest.raises(InputError, match="same windows"):
        wins_and_losses(truth, validate_record(twin, _rig(), windows[:2], stick_speed=STICK,
                                               quiet=True))


def test_the_loop_fit_moves_a_start_ten_percent_off_towards_the_truth(twin):
    """The hysteresis loop and the stick and slip durations of one 4-s window of the twin,
    by free runs, from k, T_s and omega_s 10-15 % off: the friction coefficients back within
    2 % of the truth, the stiffness nearer than it started (measured: 5 % off; the loop and
    the durations pin it weakly, see the module docstring)."""
    from stickslip.identify.loop_fit import fit_loop, loop_branches

    start = _rig(k=1.84 * 1.1, T_s=0.0049 * 0.88, omega_s=24.0 * 1.15)
    free = ["spring1.k", "bit.friction.T_s", "bit.friction.omega_s"]
    fit = fit_loop(twin, start, free, (4.0, 8.0), stick_speed=STICK)
    for path in free[1:]:
        assert fit.estimates[path] == pytest.approx(TRUTH[path], rel=0.02), \
            (path, fit.estimates[path])
    assert abs(fit.estimates["spring1.k"] - 1.84) < 0.6 * abs(1.84 * 1.1 - 1.84)
    assert all(0 < fit.standard_errors[p] < math.inf for p in free)
    assert np.nanmax(np.abs(fit.predicted_loops[0] - fit.measured_loops[0])) < 0.1
    # the loop's two branches differ (a hysteresis loop, not a curve)
    loop = loop_branches(twin.window(4.0, 8.0).omega_l, twin.window(4.0, 8.0).torque,
                         fit.edges)
    assert np.nanmax(np.abs(loop[0] - loop[1])) > 0.2
    with pytest.raises(InputError, match="bins"):
        fit_loop(twin, start, free, (4.0, 8.0), stick_speed=STICK, bins=2)


def test_a_compliant_top_predicts_its_own_record():
    """A three-inertia rig (motor at a measured speed, coupling, top, string, bit) simulated
    from the state the predictor reconstructs (the coupling carrying the string's torque, the
    top at the motor's speed): its free run over the record reproduces the
    bit speed and the torque on bit (fit > 99 %), and the two-inertia predictor, which takes
    the motor's speed for the top's, does not."""
    from stickslip.identify.compliant_top import compliant_top_rig, predict_compliant_window
    from stickslip.identify.response import fit_percent
    from stickslip.identify.speed_driven import predict_window

    rig = compliant_top_rig(_rig(), J_top=2e-3, k_coupling=30.0, c_coupling=0.05)
    assert rig.names == ("motor", "top", "bit") and rig.springs[1].k == 1.84
    t = np.round(np.arange(0.0, 6.0, 1e-3), 9)
    motor = 8.7 + 6.0 * np.sin(2 * np.pi * 2.75 * t)
    wob = np.full(t.size, 554.0)
    torque0 = 2.0 + 0.11 * motor[0]  # the string's torque at rest with the bit stuck
    x0 = [-torque0 / 30.0, -2.0 / 1.84, motor[0], motor[0], 0.0]
    run = ss.simulate(rig, (t, motor), float(t[-1]), x0=x0, rate=1000.0,
                      normal_force={"bit": (t, wob)})
    bit = np.interp(t, run.t, run.speed("bit"))
    top = np.interp(t, run.t, run.speed("top"))
    twist = np.interp(t, run.t, run.twists[:, 1])
    torque = -(1.84 * twist + 0.11 * (bit - top))
    rec = Recording(t=t, omega_u=motor, omega_l=bit, torque=torque, normal_force=wob,
                    source="compliant")
    out = predict_compliant_window(rig, rec, (0.0, 5.9))
    part = rec.window(0.0, 5.9)
    assert fit_percent(part.omega_l, out["bit_speed"]) > 99.0
    assert fit_percent(part.torque, out["torque"]) > 99.0
    # the validation picks the compliant predictor for a three-inertia rig by itself
    checked = validate_record(rec, rig, [(0.0, 5.9)], stick_speed=STICK, quiet=True)
    assert checked.windows[0]["fit_percent"] > 99.0
    stiff = predict_window(_rig(), rec, (0.0, 5.9))
    assert fit_percent(part.omega_l, stiff["bit_speed"]) < 95.0
    with pytest.raises(InputError, match="three"):
        predict_compliant_window(_rig(), rec, (0.0, 5.9))
