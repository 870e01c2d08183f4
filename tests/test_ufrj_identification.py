"""Real measured stick-slip, end to end (issue 16): the UFRJ recording identified and predicted,
and a synthetic twin of it identified back.

References: the recording's own statistics (the experimental analysis of the measured bit
speed and torque, rigs.md section 4: period 0.365 s, mean 83 rpm, peaks about 183 rpm), and for
the twin the parameters it was simulated with.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import stickslip as ss
from helpers import load_example, require_ufrj_data
from stickslip.identify.fit import FitOptions
from stickslip.identify.speed_driven import STATISTICS, identify_speed_driven
from stickslip.measurement.recording import Recording

#: the example fits eight models (the law comparison, the stability windows, the joint fit,
#: the loop, breakaway and compliant-top models): 17 min measured on a loaded shared 2-core
#: machine (the bit-rock fit alone 6-10 min there), beyond the suite's 900-s hang guard; the
#: data are not in a clean clone, so CI skips these tests
pytestmark = pytest.mark.timeout(2400)


def _example():
    return load_example("ufrj_identification")


@pytest.fixture(scope="module")
def example_output(tmp_path_factory):
    data = require_ufrj_data()
    out = tmp_path_factory.mktemp("ufrj") / "ufrj.json"
    assert _example().main(["--data", str(data.parent), "--json", str(out)]) == 0
    return json.loads(out.read_text())


def test_the_example_writes_the_issue_json(example_output):
    data = example_output
    assert set(data["parameters"]) == set(data["standard_errors"])
    roles = [w["role"] for w in data["windows"]]
    assert roles.count("fit") == 1 and roles.count("validation") >= 2
    for w in data["windows"]:
        assert len(w["window"]) == 2
        for side in ("measured", "predicted"):
            assert set(STATISTICS) <= set(w[side])


def test_predictions_match_the_recording_within_ten_percent(example_output):
    """Period, peak and mean bit speed within 10 % on the fit window and on both validation
    windows (the stick time per cycle is not: see the closing note)."""
    for w in example_output["windows"]:
        for key in ("period", "peak_speed", "mean_speed"):
            m, p = w["measured"][key], w["predicted"][key]
            assert abs(p - m) <= 0.10 * abs(m), (w["window"], key, m, p)
    fit_window = next(w for w in example_output["windows"] if w["role"] == "fit")
    # the recording's statistics of 37-41 s as rigs.md section 4 derives them
    assert fit_window["measured"]["period"] == pytest.approx(0.365, abs=0.005)
    assert fit_window["measured"]["mean_speed"] == pytest.approx(83 * math.pi / 30, rel=0.02)


def test_fitted_parameters_are_physical_and_the_law_comparison_is_reported(example_output):
    params = example_output["parameters"]
    assert all(v > 0 for v in params.values())
    assert example_output["law"] in example_output["law_comparison"]
    errors = {k: v["validation_error"] for k, v in example_output["law_comparison"].items()}
    assert example_output["law"] == min(errors, key=errors.__getitem__)
    # the stiffness is consistent with the torque's swing over the twist it measures:
    # k (theta_top - theta_bit) carries the torque on bit (0.5 to 3.3 N m) over a twist of
    # order one radian
    assert 0.5 < params["spring1.k"] < 10.0


def test_a_synthetic_twin_is_identified_back_within_its_standard_errors():
    """The rig simulated with known parameters under a top speed and weight on bit like the
    recording's (2.7 Hz oscillation, 1 kHz sampling), measured with noise and spikes on the
    top speed, identified from a start 20-30 % off: the estimates within 3 standard errors."""
    from stickslip.friction import StribeckFriction
    from stickslip.rig import Drive, Inertia, Rig, Spring

    true_law = StribeckFriction(T_s=0.0049, T_c=0.0, omega_s=24.0, delta=1.28, b=0.0)
    truth = Rig("twin", (Inertia("top", 1.0), Inertia("bit", 4.7e-4, friction=true_law,
                                                      normal_force=554.0)),
                (Spring(1.84, 0.11),), Drive("speed"))
    rng = np.random.default_rng(7)
    t = np.round(np.arange(0.0, 4.0, 1e-3), 9)
    top = 8.7 + 6.0 * np.sin(2 * np.pi * 2.75 * t) + 1.5 * np.sin(2 * np.pi * 5.5 * t + 0.4)
    wob = 554.0 * (1.0 + 0.15 * np.sin(2 * np.pi * 2.75 * t + 1.0))
    start = [-2.0 / 1.84, top[0], 0.0]
    run = ss.simulate(truth, (t, top), float(t[-1]), x0=start, rate=1000.0,
                      normal_force={"bit": (t, wob)})
    bit = np.interp(t, run.t, run.speed("bit"))
    twist = np.interp(t, run.t, run.twists[:, 0])
    torque = -(1.84 * twist + 0.11 * (bit - top))
    noisy_top = top + rng.normal(0, 0.02, t.size)
    noisy_top[rng.choice(t.size, 20, replace=False)] += 30.0  # spikes, as on the rig
    rec = Recording(t=t, omega_u=noisy_top, omega_l=bit + rng.normal(0, 0.02, t.size),
                    torque=torque + rng.normal(0, 0.01, t.size), normal_force=wob,
                    source="twin")
    guess_law = StribeckFriction(T_s=0.05 * 1.2, T_c=0.0, omega_s=18.0, delta=1.6, b=0.0)
    guess = Rig("twin", (Inertia("top", 1.0), Inertia("bit", 0.02, friction=guess_law,
                                                      normal_force=554.0)),
                (Spring(20.0 * 1.2, 1.0),), Drive("speed"))
    free = ["spring1.k", "spring1.c", "bit.friction.T_s", "bit.friction.omega_s",
            "bit.friction.delta"]
    fit = identify_speed_driven(rec, guess, free, window=(0.5, 3.5), stick_speed=0.5,
                                options=FitOptions(segment=0.5))
    expected = {"spring1.k": 1.84, "spring1.c": 0.11, "bit.friction.T_s": 0.0049,
                "bit.friction.omega_s": 24.0, "bit.friction.delta": 1.28, "bit.J": 4.7e-4}
    for path, value in expected.items():
        z = (fit.estimates[path] - value) / fit.standard_errors[path]
        assert abs(z) < 3.0, (path, fit.estimates[path], value, fit.standard_errors[path])
    # the estimates' correlation (issue 17: the uncertainty of a speed-driven fit): a valid
    # correlation matrix in which the stiffness and the bit's inertia move together (the
    # motion fixes their ratio, the torque their common scale)
    corr = fit.correlation
    names = list(fit.estimates)
    assert corr.shape == (6, 6) and np.allclose(corr, corr.T) and np.allclose(np.diag(corr), 1)
    assert np.linalg.eigvalsh(corr).min() > -1e-10
    assert corr[names.index("spring1.k"), names.index("bit.J")] > 0.99
    from stickslip.uncertainty import UncertainParameters

    uncertain = UncertainParameters.from_fit(fit.to_dict())
    assert uncertain.paths == names
    np.testing.assert_allclose(np.sqrt(np.diag(uncertain.covariance)),
                               [fit.standard_errors[p] for p in names], rtol=1e-12)


def test_every_model_is_judged_on_every_window_of_the_record(example_output):
    """Issue 33: each model predicted on the nine 4-s windows of 20-56 s, with its estimates,
    standard errors, the windows it wins and loses against the time-series fit and the
    targets met; the chosen model is the one with the lowest mean window error (measured:
    the joint fit, 0.88 allowances against 0.95 for the single-window fit)."""
    models = example_output["models"]
    assert {"time_series", "joint_time_series", "loop", "compliant_top"} <= set(models)
    for name, entry in models.items():
        windows = entry["validation"]["windows"]
        assert [w["window"][0] for w in windows] == [20.0 + 4 * k for k in range(9)]
        assert set(entry["estimates"]) == set(entry["standard_errors"])
        assert set(entry["targets_met"]) == set(STATISTICS)
        # counted on the five windows no model was fitted on (20-28 s, 44-56 s); ties are
        # neither (the breakaway law fitted by time series is the Stribeck fit again)
        judged = len(entry["wins"]) + len(entry["losses"])
        assert judged == 0 if name == "time_series" else judged <= 5, name
        assert sum(w["role"] == "validation" for w in windows) == 5
    chosen = example_output["chosen"]
    assert models[chosen]["mean_window_error"] == min(
        m["mean_window_error"] for m in models.values())
    # the period follows the measured top speed: within 5 % on every validation window,
    # for the time-series fit (measured: 0.4 % mean)
    scores = models["time_series"]["validation"]["scores"]
    assert scores["period"]["within"] == 1.0 and scores["period"]["mean_rel_error"] < 0.05


def test_the_window_stability_of_the_estimates_is_reported(example_output):
    stability = example_output["window_stability"]
    assert [tuple(w) for w in stability["windows"]] == [(30.0, 34.0), (37.0, 41.0),
                                                        (44.0, 48.0)]
    for path, score in stability["scores"].items():
        assert len(score["z"]) == 3 and score["dof"] == 2, path
        assert all(math.isfinite(z) for z in score["z"])
