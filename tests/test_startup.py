"""Break-off and start-up of drill strings (issue 30, items 2 and 5).

Evidence:

* a slow quasi-static wind-up (Well A's geometry, Coulomb contact with static = kinetic so
  that creeping nodes keep the static level; a surface torque rising at R): the bottom breaks
  free at tau_bar(0) = int F_c and the top has wound phi_bar(0) = int tau_bar / (G J_p),
  strings.md section 3, up to a lag proportional to R (measured at two rates: the errors halve
  with R, their zero-rate extrapolation is within 1.5e-4; the discrete chain's own closed form
  of the twist differs from phi_bar(0) by 8.6e-6 at 100 elements, second order). The likely
  wrong codes (shares placed at the elements' tops, a section's J_p taken for the other,
  shares of the half elements lost) shift the twist at first order in h (1e-2) or the torque;
* the front of a string stuck everywhere (uniform, friction on every node): under a slowly
  rising surface torque it runs at the quasi-static speed R / F_c (every node above it
  slipping at its static level); under a sudden surface torque (a step above tau_bar(0) on a
  top without inertia) at the wave speed sqrt(G / rho), within 0.2 % over the middle of the
  string at 50-200 elements;
* the start-up study of Well A (30, 60, 180 rpm from rest, 80 s): the regimes, the break-off,
  the settled cycle next to the paper's closed forms, the JSON layout of the issue; a
  refinement from 100 to 200 elements changes the period and the break-off by < 1 %.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from stickslip import simulate, startup_study
from stickslip.cli import main
from stickslip.drillstring import ContactFriction, DrillString, Section, Survey, TopDrive, well_a
from stickslip.rig import Drive, Rig
from stickslip.studies.startup import autocorrelation_period, surface_torque

PIPE = Section("pipe", 2500.0, 0.146529, 0.123024, 61e9, 7850.0)


def first_breaks(traj, names):
    """The first stick -> slip time of every inertia (NaN if it never broke free)."""
    first = {}
    for e in traj.events:
        if e.from_mode == "stick" and e.disc not in first:
            first[e.disc] = e.time
    return np.array([first.get(name, np.nan) for name in names])


def wind_up(rate: float):
    """Well A under a surface torque rising at ``rate`` [N m/s] (a torque-driven top drive
    of I_TD = 2900 kg m^2, Coulomb contact, no k_t): the relative errors of the surface
    torque and of the twist at the bottom's break-off against tau_bar(0) and phi_bar(0)."""
    string = dataclasses.replace(well_a(), top_drive=TopDrive(Drive("torque"), J=2900.0),
                                 k_t=0.0, friction=ContactFriction(0.5, "coulomb", 1.0, None))
    rig = string.discretise()
    tau, phi = string.break_off_torque(), string.break_off_twist()
    t_end = 1.2 * tau / rate
    times = np.arange(0.0, t_end, 0.01)
    u = (times, rate * times)  # a staircase of 10 ms steps
    traj = simulate(rig, u, t_end, rate=None)
    t_b = first_breaks(traj, rig.names)[-1]
    x = simulate(rig, u, t_b, rate=None).x_final
    n = rig.n
    surface = float(surface_torque(rig, x[None, :n - 1], x[None, n - 1:2 * n - 1])[0])
    return surface / tau - 1.0, -float(np.sum(x[:n - 1])) / phi - 1.0, string


@pytest.mark.slow
def test_quasi_static_wind_up_breaks_free_at_tau_bar_with_the_twist_phi_bar():
    """Measured (100 elements): at 400 N m/s the torque is 2.06e-3 and the twist 8.2e-4
    above the closed forms, at 200 N m/s 1.07e-3 and 3.8e-4 (a lag linear in the rate); the
    extrapolation to zero rate 7.5e-5 and -5.6e-5."""
    torque_fast, twist_fast, string = wind_up(400.0)
    torque_slow, twist_slow, _ = wind_up(200.0)
    assert 0 < torque_slow < 1.5e-3 and 0 < twist_slow < 6e-4
    assert torque_fast / torque_slow == pytest.approx(2.0, rel=0.15)  # linear in the rate
    assert twist_fast / twist_slow == pytest.approx(2.0, rel=0.2)
    assert abs(2 * torque_slow - torque_fast) < 1.5e-4
    assert abs(2 * twist_slow - twist_fast) < 1.5e-4
    # the chain's own closed form of the twist: the static levels below each spring over k
    d = string.discretisation
    rig = string.discretise()
    below = np.cumsum(d.shares[::-1])[::-1]
    discrete = sum(below[i + 1] / rig.springs[i].k for i in range(rig.n - 1))
    assert abs(discrete / string.break_off_twist() - 1) < 1.2e-5


def uniform(elements: int, top_inertia: float) -> DrillString:
    """2500 m of Well A's pipe at 60 degrees throughout: stuck everywhere at rest, Coulomb."""
    return DrillString("uniform", (PIPE,), Survey((0.0, 2500.0), (math.pi / 3, math.pi / 3)),
                       ContactFriction(0.5, "coulomb", 1.0, None),
                       TopDrive(Drive("torque"), J=top_inertia), k_t=0.0, elements=elements)


def front_speed(string: DrillString, u, t_end: float) -> tuple[float, np.ndarray]:
    rig = string.discretise()
    breaks = first_breaks(simulate(rig, u, t_end, rate=None), rig.names)
    x = string.discretisation.x
    middle = slice(x.size // 5, 4 * x.size // 5)
    assert np.all(np.isfinite(breaks[1:]))
    return 1.0 / float(np.polyfit(x[middle], breaks[middle], 1)[0]), breaks


def test_break_off_front_quasi_static_under_a_slow_torque_and_at_the_wave_speed_suddenly():
    """Slow (1 kN m/s, I_TD 2900): the front runs at R / F_c (82.3 m/s) to 0.5 %, the bottom
    breaks free when the applied torque reaches tau_bar(0) (1 % later: the top drive's lag).
    Sudden (a step to 1.5 tau_bar(0), no top inertia): the front runs at c = sqrt(G / rho)
    within 0.2 % (measured 2785.2, 2787.9, 2789.7 m/s at 50, 100, 200 elements against
    2787.6); the precursor of the discrete chain breaks the bottom free before L / c
    (0.846, 0.861, 0.871 s against 0.897 s, approaching it as the elements are refined)."""
    string = uniform(100, 2900.0)
    tau = string.break_off_torque()
    level = tau / PIPE.length
    rate = 1000.0
    t_end = 1.1 * tau / rate
    times = np.arange(0.0, t_end, 0.01)
    speed, breaks = front_speed(string, (times, rate * times), t_end)
    assert speed == pytest.approx(rate / level, rel=5e-3)
    assert breaks[-1] == pytest.approx(tau / rate, rel=1.5e-2) and breaks[-1] > tau / rate
    c = PIPE.wave_speed
    arrival = []
    for n in (50, 100, 200):
        string = uniform(n, 0.0)
        speed, breaks = front_speed(string, 1.5 * string.break_off_torque(),
                                    3 * PIPE.length / c)
        assert speed == pytest.approx(c, rel=2e-3), n
        arrival.append(breaks[-1])
    assert arrival[0] < arrival[1] < arrival[2] < PIPE.length / c


def test_autocorrelation_period_and_stuck_time():
    """The period of a sampled periodic signal with harmonics (exact 2.37 s) to 1/20 of a sample
    (the parabola through samples half a step off the peak) and its
    periodicity 1; the stuck time from event times exactly."""
    from stickslip.simulation.trajectory import ModeChange
    from stickslip.studies.startup import _stuck_time

    t = np.arange(0.0, 40.0, 0.02)
    y = np.sin(2 * np.pi * t / 2.37) + 0.4 * np.sin(4 * np.pi * t / 2.37 + 1.0)
    period, periodicity = autocorrelation_period(t, y)
    assert period == pytest.approx(2.37, abs=0.05 * 0.02)
    assert periodicity == pytest.approx(1.0, abs=2e-3)
    assert autocorrelation_period(t, t) == (None, None)
    events = [ModeChange(1.0, "bit", "stick", "slip+"), ModeChange(3.0, "bit", "slip+", "stick"),
              ModeChange(4.5, "bit", "stick", "slip+"), ModeChange(9.0, "bit", "slip+", "stick")]
    assert _stuck_time(events, True, 0.0, 10.0) == pytest.approx(1.0 + 1.5 + 1.0)
    assert _stuck_time(events, True, 2.0, 10.0) == pytest.approx(1.5 + 1.0)


@pytest.fixture(scope="module")
def well_a_study():
    return startup_study(Rig.builtin("well-a"), [30, 60, 180])


@pytest.mark.slow
def test_well_a_start_up_next_to_the_closed_forms(well_a_study, tmp_path):
    """Well A from rest (strings.md sections 2-3; measured here at 100 elements): stick-slip
    at 30 and 60 rpm, steady rotation at 180 rpm. At 60 rpm the bit breaks free at 2.66 s
    with 10.5 kN m at the surface, below tau_bar(0) = 16.72 kN m (the string above the bit
    already turns at kinetic friction), the settled cycle's surface torque peaks at
    tau_bar(0) + 1.4 % and bottoms near the closed-form minimum tau_bar (1 - 2 (1 - f_rat))
    = 0 (191 N m); its period 5.61 s is shorter than the guideline 2 (1 - f_rat) phi_bar(0) /
    omega + t_fp = 8.61 s (the paper: "slightly lower"); the bit is stuck about half the
    time."""
    study = well_a_study
    cf = study.closed_forms
    tau = cf["break_off_torque"]
    assert tau == pytest.approx(16720.0, abs=1.0) and cf["source"] == "continuous string"
    assert cf["t_fp"] == pytest.approx(1 / 0.226135, rel=1e-5)
    slow, mid, fast = study.runs
    assert [r.regime for r in study.runs] == ["stick_slip", "stick_slip", "steady"]
    assert fast.period is None and fast.stuck_fraction == 0.0 and fast.bit_speed[0] > 15
    for run in (slow, mid):
        assert 0.3 < run.stuck_fraction < 0.8 and run.bit_speed[0] == 0.0
        assert run.period < run.closed_form["period"]
        assert run.periodicity > 0.7
        assert run.break_off_torque < tau  # dynamic break-off, below the static closed form
        assert run.surface_torque[1] < 1.05 * tau
    assert mid.period == pytest.approx(5.61, abs=0.05)
    assert mid.surface_torque[1] == pytest.approx(tau, rel=0.03)
    assert abs(mid.surface_torque[0] - mid.closed_form["tau_min"]) < 0.03 * tau
    assert mid.break_off_time == pytest.approx(2.66, abs=0.02)
    # the break-off in time order of the set-points: faster top, earlier break-off
    assert slow.break_off_time > mid.break_off_time > fast.break_off_time
    data = study.to_dict()
    assert set(data) >= {"rig", "closed_forms", "runs"}
    assert set(data["closed_forms"]) >= {"break_off_torque", "twist", "t_fp"}
    run = data["runs"][1]
    assert set(run) >= {"rpm", "break_off_time", "break_off_torque", "regime", "period",
                        "surface_torque", "bit_speed", "stuck_fraction", "closed_form"}
    assert set(run["surface_torque"]) == {"min", "max"} == set(run["bit_speed"])
    assert set(run["closed_form"]) == {"tau_min", "period"}
    assert run["regime"] == "stick_slip" and data["runs"][2]["regime"] == "steady"
    study.plot(tmp_path / "s.png")
    assert (tmp_path / "s.png").stat().st_size > 0
    assert "60 rpm: break-off at 2.66" in study.summary()


@pytest.mark.slow
def test_refinement_changes_the_period_and_the_break_off_by_less_than_one_percent(
        well_a_study):
    """From the default 100 to 200 elements (measured): periods 7.235 -> 7.256 s at 30 rpm
    (0.3 %) and 5.616 -> 5.613 s at 60 rpm (0.07 %); break-off times within 0.1 % and
    torques within 0.4 %. Not met: the surface-torque range over 40-80 s changes by 6.5 %
    at 30 rpm and 1.6 % at 60 rpm (docs/strings.md: at 80 s the cycle has not settled, and
    its extremes converge at first order in h with the element damping)."""
    fine = startup_study(Rig.builtin("well-a").replace_path("string.elements", 200),
                         [30, 60, 180])
    for coarse, refined in zip(well_a_study.runs, fine.runs, strict=True):
        assert refined.regime == coarse.regime
        assert refined.break_off_time == pytest.approx(coarse.break_off_time, rel=1e-2)
        assert refined.break_off_torque == pytest.approx(coarse.break_off_torque, rel=1e-2)
        if coarse.period is not None:
            assert refined.period == pytest.approx(coarse.period, rel=1e-2)


def test_startup_command_writes_the_issue_layout(tmp_path, capsys):
    out, fig = tmp_path / "s.json", tmp_path / "s.png"
    assert main(["startup", "--rig", "well-a", "--rpm", "60", "--ramp", "5", "--t-end", "20",
                 "--set", "string.elements=40", "--json", str(out), "--plot", str(fig)]) == 0
    data = json.loads(out.read_text())
    assert data["rig"] == "well-a" and data["ramp"] == 5.0 and len(data["runs"]) == 1
    run = data["runs"][0]
    assert run["rpm"] == 60.0 and run["break_off_time"] > 2.66  # later than the step's
    assert run["regime"] in ("stick_slip", "steady")
    assert fig.stat().st_size > 0
    assert "60 rpm: break-off at" in capsys.readouterr().out


@pytest.mark.parametrize("argv,match", [
    (["startup", "--rig", "oilwell-4dof", "--rpm", "60"], "sets a speed"),
    (["startup", "--rig", "well-a", "--rpm", "0"], "must be > 0"),
    (["startup", "--rig", "well-a", "--rpm", "60", "--ramp", "90"], "below --t-end"),
    (["startup", "--rig", "well-a", "--rpm", "60", "--set", "input=3"], "--rpm"),
    (["startup", "--rig", "well-a", "--rpm", "60", "--set", "string.mu=-1"], "string.mu"),
    (["startup", "--rig", "well-a", "--rpm", "60", "--plot", "x.txt"], ".png"),
    (["startup", "--rpm", "60"], "--rig"),
])
def test_startup_bad_input_one_line_exit_2_nothing_written(argv, match, tmp_path, capsys,
                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = main([*argv, "--json", "s.json"])
    except SystemExit as exc:
        code = int(exc.code or 0)
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(err) == 1 and match in err[0], err
    assert list(tmp_path.iterdir()) == []
