"""Identification on rigs: any chain, any subset of parameter paths free, through the flow.

Evidence, with the provenance of every reference value:

* the reference set-up as a rig (``Rig.from_parameters``) gives the estimates of the same fit
  on ``Parameters`` (same model, same recording: equal to 1e-10 relative, measured equal to
  the last bit), by Table 1 name and by rig path;
* ``oilwell-4dof`` (``Rig.builtin``, docs/rigs.md) simulated with known parameters under
  surface-torque steps, its table and bit angles recorded: the bit friction levels and the
  collar-bit spring are found again from 10-20 % off (noise-free: measured within 1e-9
  relative; 4000-count encoders with 1e-3 rad noise: measured |z| < 0.15);
* the default initial state shares the recorded twist like springs in series, and the
  simulated channels are the top and the monitored inertia, checked against ``simulate``;
* bad input gets one ``InputError`` naming what to fix.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from stickslip import Parameters
from stickslip.errors import IdentifiabilityError, InputError
from stickslip.friction import StribeckFriction
from stickslip.identify import FitOptions, FitProblem, identify
from stickslip.identify.identifiability import TORQUE_SCALE_GROUP
from stickslip.measurement import RandomSteps, Recording, synthetic_recording
from stickslip.rig import TABLE_1_PATHS, Drive, Inertia, Rig, Spring

#: the reference set-up about 10 % off Table 1 (the truth of tests/test_identify.py)
TRUE = Parameters.nominal().replace(
    J_u=0.5, J_l=0.046, k_theta=0.081, T_sl=0.26, T_cl=0.052, omega_sl=1.3, b_l=0.0115,
    T_su=0.36, b_u=2.5, dT_su=-0.01, db_u=-0.02, delta_sl=2.2)
#: the oilwell string as published (Rig.builtin, docs/rigs.md): the truth of test (b)
OILWELL = Rig.builtin("oilwell-4dof")
#: surface torque [N m] held for HOLD s each: above and below the bit's static torque
#: W R mu_s = 97347 N x 0.155575 m x 0.8 = 12116 N m, so that the bit sticks, breaks away and
#: slips (5 stick phases of the bit in 100 s)
LEVELS = np.array([14000.0, 4000.0, 16000.0, 3000.0, 12500.0, 5000.0, 18000.0, 2000.0,
                   15000.0, 6000.0])
HOLD = 10.0
OIL_FREE = ["bit.friction.T_s", "bit.friction.T_c", "spring3.k"]


@pytest.fixture(scope="module")
def reference_record() -> Recording:
    """40 s at 200 Hz of random reversing voltage steps, 4000-count encoders, 2e-4 rad
    noise (the measurement model of tests/test_identify.py, shorter)."""
    steps = RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=6.0, dac_rate=100.0,
                        min_jump=0.5, seed=2)
    return synthetic_recording(TRUE, steps, 40.0, sample_rate=200.0, counts_per_rev=4000,
                               noise_std=2e-4, seed=7)


def _oilwell_record(rig: Rig, *, counts_per_rev: float | None = None, noise_std: float = 0.0,
                    seed: int = 0, duration: float = 100.0, rate: float = 50.0) -> Recording:
    """The torque steps LEVELS applied to ``rig`` from rest, the angles of the top (table)
    and the monitored inertia (bit) sampled at ``rate`` and measured as in
    ``measurement/synthetic.py``: floor quantisation to 2 pi / counts_per_rev, then white
    noise. The input column u is the surface torque [N m]."""
    from stickslip.simulation import simulate

    times = HOLD * np.arange(LEVELS.size)
    traj = simulate(rig, (times, LEVELS), duration, rate=rate, rtol=1e-10, atol=1e-12)
    top, bit = traj.angle("table"), traj.angle("bit")
    if counts_per_rev is not None:
        q = 2.0 * math.pi / counts_per_rev
        top, bit = np.floor(top / q) * q, np.floor(bit / q) * q
    rng = np.random.default_rng(seed)
    if noise_std > 0:
        top = top + rng.normal(0.0, noise_std, top.size)
        bit = bit + rng.normal(0.0, noise_std, bit.size)
    u = LEVELS[np.minimum((traj.t // HOLD).astype(int), LEVELS.size - 1)]
    return Recording(t=traj.t, u=u, theta_u=top, theta_l=bit, source="oilwell-synthetic",
                     metadata={"synthetic": True, "truth": OILWELL.to_dict()})


def _start() -> Rig:
    """oilwell-4dof with the free numbers 15 % high, 12 % low and 12 % high."""
    return (OILWELL.replace_path("bit.friction.T_s", 0.8 * 1.15)
            .replace_path("bit.friction.T_c", 0.5 * 0.88)
            .replace_path("spring3.k", 907.48 * 1.12))


# -- (a) the reference set-up as a rig ------------------------------------------------------
def test_reference_rig_gives_the_estimates_of_parameters(reference_record):
    free = ["J_l", "k_theta", "T_sl", "T_cl"]
    start = TRUE.replace(J_l=0.05, k_theta=0.09, T_sl=0.28, T_cl=0.06)
    rig = Rig.from_parameters(start)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        on_params = identify(reference_record, free=free, initial=start)
        on_rig = identify(reference_record, free=free, initial=rig)
        by_path = identify(reference_record, free=[TABLE_1_PATHS[n] for n in free],
                           initial=rig)
    assert isinstance(on_params.params, Parameters) and isinstance(on_rig.params, Rig)
    for name in free:
        est = on_params.estimates[name]
        assert on_rig.estimates[name] == pytest.approx(est, rel=1e-10), name
        assert by_path.estimates[TABLE_1_PATHS[name]] == pytest.approx(est, rel=1e-10), name
        assert on_rig.standard_errors[name] == pytest.approx(on_params.standard_errors[name],
                                                             rel=1e-10), name
        assert on_rig.params.get(name) == pytest.approx(getattr(on_params.params, name),
                                                        rel=1e-10)
        # Table 1 names keep their Table 1 units on the paper rig
        assert on_rig.units[name] == on_params.units[name] == on_params.to_dict()["units"][name]
    assert on_rig.cost == pytest.approx(on_params.cost, rel=1e-10)
    assert on_rig.evaluations == on_params.evaluations
    # and the truth is recovered (the start is 5-15 % off)
    for name in free:
        z = (on_rig.estimates[name] - getattr(TRUE, name)) / on_rig.standard_errors[name]
        assert abs(z) < 3.0, (name, z)
    # channels: the paper rig's top and monitored inertias are the two discs
    assert on_rig.channels == {"upper": "upper", "lower": "lower"}
    assert on_rig.to_dict()["channels"] == on_rig.channels
    assert "channels" not in on_params.to_dict()


def test_reference_rig_angle_fit_with_offsets(reference_record):
    # angle residuals estimate the two offsets per recording; the asymmetry term may go
    # negative on the rig by its path (upper.friction.dT_s) as dT_su does on Parameters
    start = TRUE.replace(J_l=0.05, b_l=0.012, dT_su=-0.012)
    options = FitOptions(fit_to="angles")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        on_params = identify(reference_record, free=["J_l", "b_l", "dT_su"], initial=start,
                             options=options)
        on_rig = identify(reference_record, free=["lower.J", "lower.friction.b",
                                                  "upper.friction.dT_s"],
                          initial=Rig.from_parameters(start), options=options)
    for name, path in (("J_l", "lower.J"), ("b_l", "lower.friction.b"),
                       ("dT_su", "upper.friction.dT_s")):
        assert on_rig.estimates[path] == pytest.approx(on_params.estimates[name], rel=1e-10)
    assert on_rig.bounds["upper.friction.dT_s"] == (-math.inf, math.inf)
    assert on_rig.bounds["lower.J"] == (0.0, math.inf)
    assert on_params.bounds["dT_su"] == (-math.inf, math.inf)


def test_torque_scale_group_by_rig_paths(reference_record):
    # the paper rig with the whole torque-scale group free by its rig paths: the same exact
    # invariance as on Parameters (tests/test_identify.py::test_torque_scale_is_reported)
    free = [TABLE_1_PATHS[n] for n in TORQUE_SCALE_GROUP]
    with pytest.raises(IdentifiabilityError) as info:
        identify(reference_record, free=free, initial=Rig.from_parameters(TRUE),
                 options=FitOptions(check_units=False))
    assert "drive.k_m" in info.value.parameters and "spring1.k" in info.value.parameters
    assert "fix" in str(info.value)


def test_given_x0_with_angle_offsets():
    # at 35f83e5 (before identification ran on rigs) a given x0 ignored the fitted twist
    # offset, which left a dead optimiser variable: every angle fit with x0 stopped with
    # "the sensitivity matrix at the optimum is singular". The offset now corrects the twist
    # of the given x0 as it does the recorded one.
    steps = RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=6.0, dac_rate=100.0,
                        min_jump=0.5, seed=2)
    rec = synthetic_recording(TRUE, steps, 30.0, sample_rate=200.0, noise_std=1e-3, seed=4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = identify(rec, free=["J_l", "b_l"], initial=TRUE.replace(J_l=0.05),
                       x0=[0.0, 0.0, 0.0], options=FitOptions(fit_to="angles"))
    for name in ("J_l", "b_l"):
        z = (fit.estimates[name] - getattr(TRUE, name)) / fit.standard_errors[name]
        assert abs(z) < 4.0, (name, z)


# -- (b) a drill string ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def oilwell_clean() -> Recording:
    return _oilwell_record(OILWELL)


def test_oilwell_noise_free_round_trip(oilwell_clean, tmp_path):
    fit = identify(oilwell_clean, free=OIL_FREE, initial=_start())
    for name in OIL_FREE:
        # measured: within 1e-9 relative (the integrator's accuracy), asked: 1 %
        assert fit.estimates[name] == pytest.approx(OILWELL.get(name), rel=1e-2), name
    assert min(fit.fit_percent.values()) > 99.99
    # the fitted system is the rig, with the other numbers as started
    assert isinstance(fit.params, Rig) and fit.params.name == "oilwell-4dof"
    for path in OILWELL.paths():
        if path not in OIL_FREE:
            assert fit.params.get(path) == _start().get(path) or math.isnan(
                fit.params.get(path)), path
    assert fit.channels == {"upper": "table", "lower": "bit"}
    # paths and units in every output: bit friction levels are coefficients (the law is
    # scaled by the normal force and radius), k in N m/rad
    assert fit.units == {"bit.friction.T_s": "-", "bit.friction.T_c": "-",
                         "spring3.k": "N m/rad"}
    data = fit.to_dict()
    assert data["units"] == fit.units and data["channels"] == fit.channels
    assert set(data["estimates"]) == set(OIL_FREE)
    assert data["parameters"]["name"] == "oilwell-4dof"
    frame = fit.to_dataframe().set_index("parameter")
    assert frame.loc["spring3.k", "unit"] == "N m/rad"
    assert frame.loc["spring3.k", "initial"] == pytest.approx(907.48 * 1.12)
    text = fit.summary()
    assert "bit.friction.T_s =" in text and "N m/rad" in text and "'bit'" in text
    # the TOML of the fitted rig reads back with the estimates
    fit.params.to_toml(tmp_path / "fitted.toml")
    back = Rig.from_toml(tmp_path / "fitted.toml")
    for name in OIL_FREE:
        assert back.get(name) == pytest.approx(fit.estimates[name], rel=1e-12)
    # the response figure draws from the stored responses; the friction report figure is
    # the reference set-up's and refuses this rig with a clear message
    assert len(fit.plot().axes) == 3
    with pytest.raises(InputError, match="reference set-up"):
        fit.save_figures(tmp_path / "report")


def test_oilwell_quantised_noisy_round_trip():
    rec = _oilwell_record(OILWELL, counts_per_rev=4000, noise_std=1e-3, seed=3)
    fit = identify(rec, free=OIL_FREE, initial=_start())
    for name in OIL_FREE:
        z = (fit.estimates[name] - OILWELL.get(name)) / fit.standard_errors[name]
        # measured |z| < 0.15 (velocity residuals give conservative errors, see
        # docs/identification.md); the intervals are informative: below 0.1 % of the value
        assert abs(z) < 3.0, (name, z)
        assert fit.standard_errors[name] < 1e-3 * OILWELL.get(name), name
    assert min(fit.fit_percent.values()) > 99.0


def test_default_state_shares_the_twist_like_springs_in_series():
    # five inertias, friction on the middle one (the monitored inertia, m = 2): the recorded
    # twist is held by springs 1 and 2 in series (one torque: k_1 alpha_1 = k_2 alpha_2,
    # alpha_1 + alpha_2 = total), springs 3 and 4 below it are untwisted
    law = StribeckFriction(T_s=2.0, T_c=1.0, omega_s=1.0, delta=2.0, b=0.1)
    rig = Rig(name="five", inertias=(Inertia("a", 1.0), Inertia("b", 0.5),
                                     Inertia("c", 0.2, friction=law), Inertia("d", 0.3),
                                     Inertia("e", 0.4)),
              springs=(Spring(2.0, 0.1), Spring(3.0, 0.1), Spring(5.0, 0.1), Spring(7.0, 0.1)),
              drive=Drive("torque"))
    t = np.linspace(0.0, 5.0, 501)
    u = np.where(t < 2.0, 3.0, 0.5)
    rec = Recording(t=t, u=u, theta_u=0.01 * t, theta_l=0.5 + 0.02 * t)
    problem = FitProblem([rec], rig, ("c.friction.T_s",), FitOptions())
    assert problem.channels == ("a", "c")
    twists = problem.twists(rig, 0.5)
    np.testing.assert_allclose(twists, [0.3, 0.2, 0.0, 0.0], rtol=1e-15)
    assert 2.0 * twists[0] == pytest.approx(3.0 * twists[1], rel=1e-15)
    # the simulated channels are the top angle and theta_top + alpha_1 + alpha_2, the same
    # as simulate() from that state (its angles count from theta_top = 0 at t0)
    from stickslip.simulation import simulate

    theta_u, theta_l, omega_u, omega_l = problem.simulate(rig, rec)
    x0 = np.concatenate([twists, np.zeros(5)])
    from stickslip.simulation.options import SolverOptions

    traj = simulate(rig, (t[[0, 200]], u[[0, 200]]), 5.0, x0=x0, rate=100.0, rtol=1e-9,
                    atol=1e-12, options=SolverOptions(pair=problem.options.pair))
    np.testing.assert_allclose(theta_u, traj.angle("a"), rtol=0, atol=1e-12)
    np.testing.assert_allclose(theta_l, traj.angle("c"), rtol=0, atol=1e-12)
    np.testing.assert_allclose(omega_l, traj.speed("c"), rtol=0, atol=1e-12)
    np.testing.assert_allclose(omega_u, traj.speed("a"), rtol=0, atol=1e-12)


# -- (c) bad input ------------------------------------------------------------------------
def _one_line(info: pytest.ExceptionInfo[InputError]) -> str:
    text = str(info.value)
    assert "\n" not in text and "Traceback" not in text
    return text


def test_unknown_path_names_the_nearest(oilwell_clean):
    with pytest.raises(InputError) as info:
        identify(oilwell_clean, free=["bit.friction.Ts"], initial=OILWELL)
    text = _one_line(info)
    assert "bit.friction.Ts" in text and "bit.friction.T_s" in text
    with pytest.raises(InputError) as info:   # a Table 1 name on a rig without them
        identify(oilwell_clean, free=["T_sl"], initial=OILWELL)
    assert "T_sl" in _one_line(info)
    with pytest.raises(InputError, match="is the input"):
        identify(oilwell_clean, free=["input"], initial=OILWELL)
    with pytest.raises(InputError, match="same number"):
        identify(oilwell_clean, free=["k_theta", "spring1.k"])


def test_x0_of_the_wrong_size(oilwell_clean, reference_record):
    with pytest.raises(InputError) as info:
        identify(oilwell_clean, free=["spring3.k"], initial=OILWELL, x0=[0.0, 0.0, 0.0])
    text = _one_line(info)
    assert "7" in text and "twists" in text
    with pytest.raises(InputError, match="must hold 3"):
        identify(reference_record, free=["J_l"], x0=np.zeros(7))


def test_recording_without_angles(oilwell_clean):
    speeds = Recording(t=oilwell_clean.t, u=oilwell_clean.u,
                       omega_u=np.gradient(oilwell_clean.theta_u, oilwell_clean.t),
                       omega_l=np.gradient(oilwell_clean.theta_l, oilwell_clean.t),
                       source="speeds.csv")
    with pytest.raises(InputError) as info:
        identify(speeds, free=["spring3.k"], initial=OILWELL)
    text = _one_line(info)
    assert text.startswith("speeds.csv:") and "theta_u, theta_l" in text
    assert "'table'" in text and "'bit'" in text


def test_two_stage_refuses_other_layouts(oilwell_clean):
    with pytest.raises(InputError) as info:
        identify(oilwell_clean, free=["bit.friction.T_c"], initial=OILWELL,
                 steady_states=[oilwell_clean])
    assert "two-stage steady-state friction fits the reference set-up only" in _one_line(info)


def test_monitored_inertia_must_lie_below_the_top(oilwell_clean):
    law = StribeckFriction(T_s=2.0, T_c=1.0, omega_s=1.0, delta=2.0, b=0.1)
    rig = Rig(name="top-only", inertias=(Inertia("a", 1.0, friction=law), Inertia("b", 1.0)),
              springs=(Spring(2.0),), drive=Drive("torque"))
    with pytest.raises(InputError, match="below the top"):
        FitProblem([oilwell_clean], rig, ("a.J",), FitOptions())
