"""Parameter identification: round trips, identifiability, honest errors, bad data, CLI.

The "truth" in every test is a parameter set that differs from Table 1 (about 10 %), the data
are generated from it by the synthetic measurement model (encoder quantisation and noise), and
the fit starts from Table 1. Reference values are therefore the known true parameters.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from stickslip import Parameters
from stickslip.errors import IdentifiabilityError, InputError, IntegrationError
from stickslip.identify import FitOptions, FitProblem, FitResponse, identify
from stickslip.identify.steady_friction import lower_friction_points
from stickslip.measurement import (
    RandomSteps,
    Recording,
    synthetic_recording,
)
from stickslip.params import TABLE_FIELDS

#: a rig about 10 % off Table 1 in every parameter that the tests free
TRUE = Parameters.nominal().replace(
    J_u=0.5, J_l=0.046, k_theta=0.081, T_sl=0.26, T_cl=0.052, omega_sl=1.3, b_l=0.0115,
    T_su=0.36, b_u=2.5, dT_su=-0.01, db_u=-0.02, delta_sl=2.2)
#: random steps that reverse direction (both friction branches, stick and slip)
REVERSING = RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=6.0, dac_rate=100.0,
                        min_jump=0.5, seed=2)
LOWER = ["J_l", "k_theta", "T_sl", "T_cl", "omega_sl", "b_l"]


@pytest.fixture(scope="module")
def quantised_record() -> Recording:
    """80 s at 200 Hz, 4000-count encoders, 2e-4 rad noise."""
    return synthetic_recording(TRUE, REVERSING, 80.0, sample_rate=200.0, counts_per_rev=4000,
                               noise_std=2e-4, seed=7)


def _z(fit, truth: Parameters) -> np.ndarray:
    return np.array([(fit.estimates[n] - getattr(truth, n)) / fit.standard_errors[n]
                     for n in fit.free])


def test_round_trip_all_identifiable_parameters(quantised_record):
    # k_m fixed (the torque scale, see test_torque_scale_is_reported); the other 12 free
    free = [n for n in TABLE_FIELDS if n != "k_m"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = identify(quantised_record, free=free, options=FitOptions(max_evaluations=1500))
    z = _z(fit, TRUE)
    assert np.all(np.abs(z) < 3.0), dict(zip(free, z.round(2), strict=True))
    for name in free:
        lo, hi = fit.confidence_interval(name, z=3.0)
        assert lo <= getattr(TRUE, name) <= hi, name
        # the intervals are informative, not just wide: better than 10 % of the value; for
        # the asymmetry terms (small differences between the two directions, dT_su = -0.01
        # of T_su = 0.36 N m) of the level they modify: with the record simulated in pieces
        # restarted from measured states (80 s: four), dT_su is known to about 40 % of itself
        level = {"dT_su": "T_su", "db_u": "b_u"}.get(name, name)
        assert fit.standard_errors[name] < 0.1 * abs(getattr(TRUE, level)), name
    assert min(fit.fit_percent.values()) > 99.0
    assert fit.correlation.shape == (12, 12)
    np.testing.assert_allclose(np.diag(fit.correlation), 1.0, atol=1e-12)
    assert fit.params.k_m == Parameters.nominal().k_m


def test_round_trip_subset_and_validation(quantised_record):
    validation = synthetic_recording(TRUE, RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0,
                                                       hold_max=6.0, dac_rate=100.0,
                                                       min_jump=0.5, seed=5),
                                     40.0, sample_rate=200.0, counts_per_rev=4000,
                                     noise_std=2e-4, seed=8)
    # the upper disc at its true values, only the lower disc and the string free
    initial = Parameters.nominal().replace(
        **{n: getattr(TRUE, n) for n in ("J_u", "T_su", "b_u", "dT_su", "db_u", "delta_sl")})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = identify(quantised_record, free=LOWER, initial=initial, validate=validation)
    assert np.all(np.abs(_z(fit, TRUE)) < 3.0)
    assert fit.validation is not None
    assert min(fit.validation["fit_percent"].values()) > 98.0
    # the responses were stored once, for the fitted and the validation recording
    assert [r.role for r in fit.responses] == ["fit", "validation"]
    checked = fit.responses[1]
    assert checked.measured.shape == (2, validation.t.size)
    for disc in ("upper", "lower"):  # one recording per role: its fit is the role's fit
        assert checked.fit_percent[disc] == pytest.approx(fit.validation["fit_percent"][disc],
                                                          rel=1e-12)
    # one figure: a column per role, rows upper disc, lower disc, residuals
    fig = fit.plot()
    assert len(fig.axes) == 6
    assert fig.axes[1].get_title().startswith("validation data: fit upper")
    # parameters outside the free set are untouched
    for name in set(TABLE_FIELDS) - set(LOWER):
        assert getattr(fit.params, name) == getattr(initial, name)
    # the fit is better than the starting point by far (Table 1 is 10 % off the truth)
    before = identify(quantised_record, free=["k_theta"], initial=initial,
                      options=FitOptions(max_evaluations=10))
    assert fit.cost < before.cost


def test_torque_scale_is_reported(quantised_record):
    # every torque-like parameter and both inertias free: the angles cannot fix the scale
    with pytest.raises(IdentifiabilityError) as info:
        identify(quantised_record, free=list(TABLE_FIELDS))
    err = info.value
    assert "k_m" in err.parameters and "J_l" in err.parameters and "k_theta" in err.parameters
    assert "fix" in str(err)


def test_standard_errors_are_honest_for_white_noise():
    # angle residuals with white noise: z-scores over repeated noise realisations must have
    # unit spread (48 values: the sample standard deviation of a unit normal is 1 +/- 0.1)
    truth = Parameters.nominal().replace(J_l=0.05, b_l=0.012, T_sl=0.3, k_theta=0.08)
    excitation = RandomSteps(u_min=0.0, u_max=3.0, hold_min=2.0, hold_max=6.0, dac_rate=100.0,
                             seed=1)
    free = ["J_l", "b_l", "T_sl", "k_theta", "T_cl", "omega_sl"]
    zs = []
    for seed in range(8):
        rec = synthetic_recording(truth, excitation, 60.0, sample_rate=200.0, noise_std=1e-3,
                                  seed=100 + seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = identify(rec, free=free, options=FitOptions(fit_to="angles"))
        zs.append(_z(fit, truth))
    zs = np.array(zs)
    assert 0.6 < zs.std() < 1.4, zs.round(2)
    assert abs(zs.mean()) < 0.5
    # and a plain (J^T J)^-1 s^2 would have been the same here: no autocorrelation to fix
    assert np.all(np.abs(zs) < 4.0)


def test_standard_errors_cover_the_truth_for_quantised_angles():
    """Velocity residuals from quantised encoders: the errors are conservative, never too
    small (95 % intervals must hold the truth at least 95 % of the time). A plain
    (J^T J)^-1 s^2 covariance fails this test (planted: the quantisation's correlated error
    is then missing). Here the errors overestimate the scatter about fivefold (z spread 0.17
    over these five recordings), so halved errors would still pass: the 20-recording test of
    ``test_identify_noise.py``, which asks 90 % coverage of every parameter, is the one that
    catches them (planted: both its kinds fail)."""
    excitation = RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=6.0,
                             dac_rate=100.0, min_jump=0.5, seed=2)
    zs = []
    for seed in range(5):
        rec = synthetic_recording(TRUE, excitation, 60.0, sample_rate=200.0,
                                  counts_per_rev=4000, noise_std=2e-4, seed=200 + seed)
        initial = Parameters.nominal().replace(
            **{n: getattr(TRUE, n) for n in ("J_u", "T_su", "b_u", "dT_su", "db_u", "delta_sl")})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = identify(rec, free=LOWER, initial=initial)
        zs.append(_z(fit, TRUE))
    zs = np.array(zs)
    assert np.mean(np.abs(zs) < 1.96) >= 0.95, zs.round(2)
    assert zs.std() < 1.2


def _steady(params: Parameters, u: float) -> Recording:
    # 200 s: the string mode decays at ~b_l / (2 J_l) = 0.13 /s, so the second half is steady
    return synthetic_recording(params, u, 200.0, sample_rate=100.0, counts_per_rev=4000,
                               seed=0)


def test_two_stage_friction_from_steady_states(quantised_record):
    # constant voltages on the constant-speed branch (above E ~ 3.8 V for Table 1 and for
    # this rig): the twist holds the friction, T_fl = k_theta |alpha|
    steady = [_steady(TRUE, u) for u in (4.0, 4.5, 5.0, 5.5, 6.0, 7.0)]
    omega, torque = lower_friction_points(steady, TRUE.k_theta)
    np.testing.assert_allclose(torque, TRUE.lower_friction().slip_torque(omega), rtol=1e-3)
    initial = Parameters.nominal().replace(
        **{n: getattr(TRUE, n) for n in ("J_u", "T_su", "b_u", "dT_su", "db_u", "delta_sl",
                                         "k_theta")})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = identify(quantised_record, free=["J_l", "T_cl", "b_l"], initial=initial,
                       steady_states=steady)
    assert "stage 1" in fit.message
    assert fit.free == ("J_l",)
    assert fit.params.T_cl == pytest.approx(TRUE.T_cl, rel=0.05)
    assert fit.params.b_l == pytest.approx(TRUE.b_l, rel=0.05)
    assert abs(_z(fit, TRUE)[0]) < 3.0


def test_steady_state_that_is_not_steady_is_refused():
    from stickslip.errors import DataError

    with pytest.raises(DataError, match="not a constant-velocity steady state"):
        lower_friction_points([_steady(TRUE, 1.0)], TRUE.k_theta)   # stick-slip at 1 V


def test_constant_input_cannot_identify():
    rec = synthetic_recording(TRUE, 1.0, 20.0, sample_rate=200.0, counts_per_rev=4000, seed=1)
    with pytest.raises(InputError, match="constant"):
        identify(rec, free=["J_l"])


def test_angles_in_the_wrong_unit_are_refused(quantised_record):
    import dataclasses

    in_degrees = dataclasses.replace(quantised_record,
                                     theta_u=np.degrees(quantised_record.theta_u),
                                     theta_l=np.degrees(quantised_record.theta_l))
    with pytest.raises(InputError, match="in deg rather than rad"):
        identify(in_degrees, free=["J_l"])


def test_bad_names_and_bounds(quantised_record):
    with pytest.raises(InputError, match="unknown"):
        identify(quantised_record, free=["J_lower"])
    with pytest.raises(InputError, match="not free"):
        identify(quantised_record, free=["J_l"], bounds={"b_l": (0.0, 1.0)})
    with pytest.raises(InputError, match="outside its bounds"):
        identify(quantised_record, free=["J_l"], bounds={"J_l": (1.0, 2.0)})
    with pytest.raises(InputError, match="fit_to"):
        FitOptions(fit_to="torques")


def test_fit_result_json_and_plots(quantised_record, tmp_path):
    initial = TRUE.replace(J_l=0.05)
    fit = identify(quantised_record, free=["J_l"], initial=initial)
    fit.to_json(tmp_path / "fit.json")
    data = json.loads((tmp_path / "fit.json").read_text())
    assert set(data["estimates"]) == {"J_l"} and set(data["standard_errors"]) == {"J_l"}
    assert data["estimates"]["J_l"] == pytest.approx(TRUE.J_l, rel=1e-2)
    files = fit.save_figures(tmp_path / "report")
    assert files and all(f.exists() and f.stat().st_size > 1000 for f in files)
    # the file names of the report figures, as `identify --report DIR` has written them
    assert [f.name for f in files] == ["response.png", "residuals.png", "friction.png"]
    # the old call with a directory still works, deprecated
    with pytest.warns(DeprecationWarning, match="save_figures"):
        old = fit.plot(tmp_path / "old")
    assert [f.name for f in old] == [f.name for f in files]
    assert all(f.exists() and f.stat().st_size > 1000 for f in old)
    # plot() draws one figure from the stored responses: no validation data, so one column
    # of three axes (upper disc, lower disc, residuals of both), measured and simulated
    fig = fit.plot()
    assert len(fig.axes) == 3
    upper, lower, residuals = fig.axes
    assert [line.get_label() for line in upper.get_lines()] == ["measured",
                                                                "simulated, fitted model"]
    assert len(lower.get_lines()) == 2 and len(residuals.get_lines()) == 2
    assert upper.get_ylabel() == r"$\omega_u$ [rad/s]"
    assert lower.get_ylabel() == r"$\omega_l$ [rad/s]"
    assert residuals.get_ylabel() == "residual [rad/s]"
    assert residuals.get_xlabel() == "time [s]"
    assert upper.get_title().startswith("fit data: fit upper")
    response = fit.responses[0]
    np.testing.assert_array_equal(upper.get_lines()[0].get_ydata(), response.measured[0])
    np.testing.assert_array_equal(lower.get_lines()[1].get_ydata(), response.simulated[1])
    assert fit.plot(tmp_path / "fit.png") is not None
    assert (tmp_path / "fit.png").stat().st_size > 1000


def test_fit_result_interface(quantised_record):
    fit = identify(quantised_record, free=["J_l", "b_l"], initial=TRUE.replace(J_l=0.05),
                   bounds={"b_l": (0.0, 1.0)})
    # the result records the residuals it used (the default of FitOptions: velocities)
    assert fit.fit_to == FitOptions().fit_to == "velocities"
    (response,) = fit.responses
    assert isinstance(response, FitResponse)
    assert (response.role, response.quantity, response.unit) == ("fit", "velocities", "rad/s")
    n = quantised_record.t.size
    for name in ("measured", "simulated", "angles_measured", "angles_simulated",
                 "speeds_measured", "speeds_simulated", "residuals", "angle_residuals"):
        assert getattr(response, name).shape == (2, n), name
    np.testing.assert_array_equal(response.angles_measured[1], quantised_record.theta_l)
    # one recording: its fit and rms are the result's
    for j, disc in enumerate(("upper", "lower")):
        assert response.fit_percent[disc] == pytest.approx(fit.fit_percent[disc], rel=1e-12)
        rms = np.sqrt(np.mean(response.residuals[j] ** 2))
        assert rms == pytest.approx(fit.residual_rms[disc], rel=1e-12)
    frame = fit.to_dataframe()
    assert list(frame.columns) == ["parameter", "unit", "estimate", "standard_error",
                                   "initial", "lower", "upper"]
    assert list(frame["parameter"]) == ["J_l", "b_l"]
    row = frame.set_index("parameter").loc["b_l"]
    assert (row["lower"], row["upper"]) == (0.0, 1.0)
    assert row["estimate"] == fit.estimates["b_l"]
    assert row["standard_error"] == fit.standard_errors["b_l"]
    assert frame.set_index("parameter").loc["J_l", "initial"] == 0.05
    assert frame.set_index("parameter").loc["J_l", "upper"] == np.inf
    data = fit.to_dict()
    assert data["fit_to"] == "velocities" and data["initial"] == {"J_l": 0.05, "b_l": TRUE.b_l}
    assert data["responses"][0]["role"] == "fit"
    assert fit.summary().startswith("identification (velocities): ")
    # the figure's friction marks are stored, of the fitted laws (Stribeck minimum > 0)
    lower = fit.friction_characteristics["lower"]
    assert lower.minimum_omega > 0 and lower.static == fit.params.T_sl
    assert data["friction_characteristics"]["lower"]["minimum_omega"] == lower.minimum_omega


def test_failed_simulation_is_an_integration_error(quantised_record, monkeypatch):
    # the real integrator with a budget of 10 steps fails (MAX_STEPS) long before t_end: the
    # simulation raises IntegrationError, and inside the residual the failure is the same flat
    # penalty as parameters outside the valid set. The fit reaches the kernel through the flow
    # front end (simulation/flow.py), so the budget is cut there.
    import dataclasses

    from stickslip.simulation import flow
    from stickslip.vocabulary import Status

    real = flow.run_kernel

    def starved(*args, options, **kwargs):
        return real(*args, options=dataclasses.replace(options, max_steps=10), **kwargs)

    monkeypatch.setattr(flow, "run_kernel", starved)
    problem = FitProblem([quantised_record], TRUE, ("J_l",), FitOptions())
    with pytest.raises(IntegrationError) as info:
        problem.simulate(TRUE, quantised_record)
    assert "parameter simulation" not in str(info.value)
    assert str(info.value).startswith(f"{quantised_record.source}: the simulation")
    assert str(info.value).endswith(Status.MAX_STEPS.message)
    assert info.value.status == Status.MAX_STEPS and info.value.t < quantised_record.t[-1]
    # the optimiser's variables: the free value (scaled), then the pieces' nuisance offsets;
    # the residual: both channels at every sample, then one row per measured piece start
    rows = 2 * quantised_record.t.size + problem.prior_index.size
    np.testing.assert_array_equal(problem.residual(problem.start), np.full(rows, 1e3))
    monkeypatch.undo()
    outside = FitProblem([quantised_record], TRUE, ("T_cl",), FitOptions())
    too_large = 2.0 * TRUE.T_sl / TRUE.T_cl  # T_cl > T_sl is refused by Parameters
    z = outside.start.copy()
    z[0] = too_large
    np.testing.assert_array_equal(outside.residual(z), np.full(rows, 1e3))


def test_cli_excite_and_identify(tmp_path, capsys):
    from stickslip.cli import main

    truth = tmp_path / "truth.toml"
    TRUE.to_toml(truth)
    data = tmp_path / "data.csv"
    assert main(["excite", "--params", str(truth), "--out", str(data), "--synthetic",
                 "--u-min", "-3", "--u-max", "3", "--duration", "60", "--seed", "2"]) == 0
    assert "SYNTHETIC" in capsys.readouterr().out
    initial = tmp_path / "initial.toml"
    TRUE.replace(J_l=0.05, k_theta=0.09).to_toml(initial)
    out, js = tmp_path / "fitted.toml", tmp_path / "fit.json"
    assert main(["identify", "--data", str(data), "--free", "J_l,k_theta", "--initial",
                 str(initial), "--out", str(out), "--json", str(js), "--quiet"]) == 0
    fitted = Parameters.from_toml(out)
    assert fitted.J_l == pytest.approx(TRUE.J_l, rel=0.02)
    assert fitted.k_theta == pytest.approx(TRUE.k_theta, rel=0.02)
    result = json.loads(js.read_text())
    assert set(result["estimates"]) == {"J_l", "k_theta"}
    assert all(v > 0 for v in result["standard_errors"].values())
    plan = tmp_path / "plan.csv"
    assert main(["excite", "--out", str(plan), "--signal", "multisine"]) == 0
    assert plan.read_text().splitlines()[1] == "t,u"


def test_cli_identify_errors(tmp_path, capsys):
    from stickslip.cli import main

    bad = tmp_path / "bad.csv"
    bad.write_text("t,u,theta_u\n" + "".join(f"{0.01 * i},1,0\n" for i in range(20)))
    # the constant theta_u warns, but a failed command says one line, its error: the CLI
    # keeps the warning to itself (issue 18)
    with warnings.catch_warnings(record=True) as escaped:
        warnings.simplefilter("always")
        code = main(["identify", "--data", str(bad), "--out", str(tmp_path / "x.toml")])
    err = capsys.readouterr().err
    assert code == 2 and "theta_l" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and not escaped
    good = tmp_path / "good.csv"
    assert main(["excite", "--out", str(good), "--synthetic", "--duration", "20"]) == 0
    code = main(["identify", "--data", str(good), "--free", "J_l,nonsense",
                 "--out", str(tmp_path / "x.toml")])
    assert code == 2 and "nonsense" in capsys.readouterr().err
    for bad_segment in ("0", "-3", "nan", "soon"):
        with pytest.raises(SystemExit) as info:
            main(["identify", "--data", str(good), "--segment", bad_segment,
                  "--out", str(tmp_path / "x.toml")])
        assert info.value.code == 2
        assert "--segment" in capsys.readouterr().err
    assert not (tmp_path / "x.toml").exists()
