"""Controllers compared (issue 15): the stick-slip-free envelope, ``control compare``, the
reference's observer-based LQR, Python controllers and the severity numbers.

References: independent simulations to a steady state on both sides of every boundary, the
bialternate-product Hopf test of the closed loop (a different function from the envelope's
eigenvalue test), the separation principle of an observer-based state feedback (the closed
loop's spectrum is the design's poles), the published run of Cheng, Wu & Chen (2018) read from
their figure (``../shared/reference/rigs.md`` section 1), closed forms of small chains.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from stickslip import Rig, simulate
from stickslip.analysis.chain import Chain
from stickslip.cli import main
from stickslip.control import (
    Controller,
    controller_rig,
    first_torsional_frequency,
    lqr_controller,
    observer_lqr,
    stick_slip_envelope,
)
from stickslip.control.envelope import BOUNDARY_KINDS, ENVELOPE_STEADY_STATE, hopf_values
from stickslip.errors import InputError
from stickslip.paths import ParameterPath
from stickslip.rig import Drive, Inertia, Spring
from stickslip.simulation.flow import Flow
from stickslip.sweep.steady_state import settle
from stickslip.vocabulary import Regime

TOPDRIVE = "oilwell-4dof-topdrive"
WOB = "bit.normal_force"


@pytest.fixture(scope="module")
def envelope():
    rig = Rig.builtin(TOPDRIVE)
    return stick_slip_envelope(rig, ["stiff", "soft"], [5.0, 6.5], value_range=(40e3, 140e3),
                               n_values=6, quiet=True)


def test_envelope_boundaries_separate_smooth_drilling_from_stick_slip(envelope):
    """Just above each located boundary a stick-slip steady state exists (reached from the
    stick-slip state at the range's top, as the down sweep does); just below, the same start
    ends without stick-slip. Independent runs of settle(), not the sweep's."""
    rig = Rig.builtin(TOPDRIVE)
    path = ParameterPath.on(rig, WOB)
    checked = 0
    for item in envelope.controllers:
        for point in item.boundary:
            assert point.kind in BOUNDARY_KINDS
            if point.bracket is None:
                continue
            lo, hi = point.bracket
            assert lo <= point.value <= hi and hi - lo <= 0.005 * 100e3 + 1e-6
            system = controller_rig(rig, item.name)
            top, u = path.set(system, point.speed, 140e3)
            start = settle(top, u, options=ENVELOPE_STEADY_STATE)
            assert start.regime == Regime.STICK_SLIP.value
            x, modes = start.x, start.modes
            steps = max(2, int(math.ceil((140e3 - hi) / 4000.0)) + 1)
            for value in np.linspace(140e3, hi + 1000.0, steps):  # a slow ramp down to it
                s = settle(*path.set(system, point.speed, value), x, modes,
                           options=ENVELOPE_STEADY_STATE)
                x, modes = s.x, s.modes
            assert s.regime == Regime.STICK_SLIP.value, (item.name, point)
            below = settle(*path.set(system, point.speed, lo - 1000.0), x, modes,
                           options=ENVELOPE_STEADY_STATE)
            assert below.regime != Regime.STICK_SLIP.value
            checked += 1
    assert checked >= 3


def test_soft_torque_widens_the_envelope_here(envelope):
    """The field's claim (Dwars 2015), on this rig: at each speed SoftTorque needs a higher
    weight on bit than the stiff PI before stick-slip can exist."""
    stiff, soft = envelope.controller("stiff"), envelope.controller("soft")
    for a, b in zip(stiff.boundary, soft.boundary, strict=True):
        assert a.value is not None
        assert b.value is None or b.value > 1.1 * a.value


def test_envelope_json_has_the_issue_keys(envelope, tmp_path):
    path = tmp_path / "env.json"
    envelope.to_json(path)
    data = json.loads(path.read_text())
    assert [c["name"] for c in data["controllers"]] == ["stiff", "soft"]
    for c in data["controllers"]:
        assert len(c["boundary"]) == 2
        for b in c["boundary"]:
            assert {"speed", "value", "kind"} <= set(b)
            assert b["value"] is None or 40e3 <= b["value"] <= 140e3


@pytest.mark.parametrize("name", ["stiff", "soft", "ztorque"])
def test_hopf_values_are_roots_of_the_bialternate_test(name):
    """The envelope's Hopf points (largest real part of the eigenvalues) against the roots of
    det(2A (.) I), Govaerts' bialternate product of the closed loop's Jacobian."""
    rig = controller_rig(Rig.builtin(TOPDRIVE), name)
    speed = 3.0
    found = hopf_values(rig, speed, WOB, 40e3, 200e3)
    assert found, "the closed loop's equilibrium at 3 rad/s changes stability in range"
    path = ParameterPath.on(rig, WOB)

    def bialternate(value: float) -> float:
        system, u = path.set(rig, speed, value)
        return float(Chain(system).hopf_determinant(u))

    for value, how in found:
        h = 2e3
        root = brentq(bialternate, value - h, value + h, xtol=1e-6)
        assert root == pytest.approx(value, rel=1e-7)
        system, u = path.set(rig, speed, value + 1.0)
        growing = np.max(Chain(system).eigenvalues(u).real) > 0
        assert growing == (how == "loses")


def test_control_compare_cli_writes_json_and_refuses_bad_input(tmp_path, capsys):
    js, png = tmp_path / "env.json", tmp_path / "env.png"
    argv = ["control", "compare", "--rig", TOPDRIVE, "--controllers", "stiff,ztorque",
            "--speed", "6", "7", "--speeds", "2", "--param", WOB, "--range", "60000",
            "120000", "--values", "4", "--workers", "1", "--json", str(js), "--plot",
            str(png), "--quiet"]
    assert main(argv) == 0
    data = json.loads(js.read_text())
    assert [c["name"] for c in data["controllers"]] == ["stiff", "ztorque"]
    assert [b["speed"] for b in data["controllers"][0]["boundary"]] == [6.0, 7.0]
    assert png.stat().st_size > 10_000
    bad = [(["--controllers", "stiff,fuzzy"], "unknown controller 'fuzzy'"),
           (["--rig", "oilwell-4dof"], "controlled drive"),
           (["--range", "120000", "60000"], "must be increasing"),
           (["--speed", "-1", "5"], "positive set-points"),
           (["--param", "bit.normal_forc"], "unknown parameter path")]
    for change, message in bad:
        args = list(argv)
        for option, value in zip(change[::2], change[1::2], strict=True):
            i = args.index(option)
            args[i + 1] = value
            if option in ("--range", "--speed"):
                args[i + 2] = change[2]
                break
        js.unlink(missing_ok=True)
        assert main(args) == 2, change
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
        assert not js.exists()


# -- the observer-based LQR of Cheng, Wu & Chen (2018) ------------------------------------
@pytest.fixture(scope="module")
def lqr_rig():
    return controller_rig(Rig.builtin(TOPDRIVE), "lqr")


def test_lqr_closed_loop_spectrum_is_the_designed_poles(lqr_rig):
    """Separation principle: the linearised closed loop at the 12 rad/s equilibrium has the
    LQR poles and the observer poles (the bit friction's slope there, 3e-5 of the bit's
    damping, moves them by less than 1e-3)."""
    design = observer_lqr(Rig.builtin(TOPDRIVE))["design"]
    expected = np.array([complex(*p) for p in design["state_feedback_poles"]]
                        + [complex(*p) for p in design["observer_poles"]])
    found = Chain(lqr_rig).eigenvalues(12.0)
    assert found.size == expected.size
    for value in expected:
        assert np.min(np.abs(found - value)) < 1e-3 * max(1.0, abs(value))


def test_lqr_reproduces_the_published_run(lqr_rig):
    """From rest at 12 rad/s, W_ob = 97 347 N, then 110 000 N at t = 50 s (rigs.md section 1):
    published, the bit breaks free at about 5.8 s, sticks no more, settles at 12 rad/s within
    about 30 s and dips to about 10.7 rad/s after the step before recovering."""
    path = ParameterPath.on(lqr_rig, WOB)
    before, u = path.set(lqr_rig, 12.0, 97_347.0)
    after, _ = path.set(lqr_rig, 12.0, 110_000.0)
    first = simulate(before, u, 50.0, rate=50)
    second = simulate(after, u, 100.0, t0=50.0, x0=first.x_final, rate=50)
    breakaway = [e.time for e in first.events if e.disc == "bit" and e.to_mode == "slip+"]
    assert breakaway[0] == pytest.approx(5.8, abs=0.1)
    sticks = [e for e in (*first.events, *second.events) if e.disc == "bit"
              and e.to_mode == "stick"]
    assert not sticks
    bit1, bit2 = first.speed("bit"), second.speed("bit")
    assert np.all(np.abs(bit1[first.t >= 35.0] - 12.0) <= 0.02 * 12.0)
    assert bit2.min() == pytest.approx(10.7, abs=0.1)
    assert np.all(np.abs(bit2[second.t >= 70.0] - 12.0) <= 0.02 * 12.0)
    assert max(first.motor_torque.max(), second.motor_torque.max()) < lqr_rig.drive.tau_max
    assert not [e for e in first.events if e.to_mode.startswith("clip")]


def test_lqr_controller_is_linear_on_setpoint_and_top_speed():
    c = lqr_controller(Rig.builtin(TOPDRIVE))
    assert c.kind == "linear" and c.inputs == ("setpoint", "top_speed")
    assert len(c.A) == 8 and np.allclose(np.array(c.D), 0.0)


# -- Python controllers (the slow path) ----------------------------------------------------
def _python_pi(rig: Rig) -> Rig:
    k_p, k_i = rig.get("drive.K_p"), rig.get("drive.K_i")

    def pi(z, m):
        e = m[0] - m[1]
        return np.array([e]), k_p * e + k_i * z[0]

    return dataclasses.replace(rig, drive=dataclasses.replace(
        rig.drive, controller=Controller("python", function=pi, n_states=1)))


def test_python_controller_reproduces_the_compiled_pi():
    rig = Rig.builtin(TOPDRIVE)
    slow = _python_pi(rig)
    a = simulate(rig, 4.0, 40.0, rate=10)
    b = simulate(slow, 4.0, 40.0, rate=10)
    assert [(e.disc, e.to_mode) for e in a.events] == [(e.disc, e.to_mode) for e in b.events]
    assert np.max(np.abs(a.speeds - b.speeds)) < 1e-8
    assert np.max(np.abs(a.motor_torque - b.motor_torque)) < 1e-4
    x = a.states[-1]
    ma = Flow(rig, 4.0).evolve_with_monodromy(x, 10.0).monodromy
    mb = Flow(slow, 4.0).evolve_with_monodromy(x, 10.0).monodromy
    assert np.max(np.abs(ma - mb)) < 1e-7 * np.max(np.abs(ma))


def test_python_controller_errors_are_clear():
    rig = Rig.builtin(TOPDRIVE)
    with pytest.raises(InputError, match="callable"):
        Controller("python", function=None, n_states=1)
    with pytest.raises(InputError, match="n_states"):
        Controller("python", function=lambda z, m: (z, 0.0), n_states=-1)
    bad = dataclasses.replace(rig, drive=dataclasses.replace(
        rig.drive, controller=Controller("python", function=lambda z, m: (np.zeros(3), 0.0),
                                         n_states=1)))
    with pytest.raises(InputError, match="must return"):
        simulate(bad, 4.0, 1.0)
    with pytest.raises(InputError, match="cannot be written"):
        bad.to_toml_string()


# -- tuning and severity -------------------------------------------------------------------
def test_first_torsional_frequency_closed_forms():
    """Top held: one spring and one inertia below it, f = sqrt(k / J) / 2 pi; two of each,
    the smaller root of J1 J2 w^4 - (J1 (k1 + k2) ... ) of the 2-DOF chain."""
    drive = Drive("controlled", controller=Controller("stiff"), tau_max=1e4, impedance=100.0)
    two = Rig("two", (Inertia("top", 5.0), Inertia("bit", 2.0)), (Spring(8.0),), drive)
    assert first_torsional_frequency(two) == pytest.approx(math.sqrt(8.0 / 2.0) / (2 * math.pi),
                                                           rel=1e-12)
    k1, k2, j1, j2 = 3.0, 5.0, 2.0, 7.0
    three = Rig("three", (Inertia("top", 5.0), Inertia("a", j1), Inertia("b", j2)),
                (Spring(k1), Spring(k2)), drive)
    # det([[k1 + k2 - j1 w2, -k2], [-k2, k2 - j2 w2]]) = 0
    a, b, c = j1 * j2, -(j1 * k2 + j2 * (k1 + k2)), k1 * k2
    w2 = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert first_torsional_frequency(three) == pytest.approx(math.sqrt(w2) / (2 * math.pi),
                                                             rel=1e-12)


def test_severity_of_sweep_points_and_orbits():
    """A settled stick-slip cycle: its severity (omega_max - omega_min) / (2 omega_mean)
    with the mean speed from the top's angle advance equals the same numbers computed from
    an independent dense simulation over one period (trapezoid mean)."""
    from stickslip.analysis.periodic import periodic_orbit_from_simulation

    rig = Rig.builtin(TOPDRIVE)
    orbit = periodic_orbit_from_simulation(rig, 2.0, t_transient=400.0)
    tr = simulate(rig, 2.0, orbit.period, x0=orbit.x0, rate=2000)
    bit = tr.speed("bit")
    mean = np.trapezoid(bit, tr.t) / orbit.period
    assert orbit.omega_mean == pytest.approx(mean, rel=1e-5)
    assert orbit.severity == pytest.approx((bit.max() - bit.min()) / (2 * mean), rel=1e-4)
    assert orbit.to_dict()["severity"] == orbit.severity
    s = settle(rig, 2.0, orbit.x0, options=ENVELOPE_STEADY_STATE)
    assert s.severity == pytest.approx((s.omega_l_max - s.omega_l_min)
                                       / (2 * s.omega_l_mean), rel=1e-12)
    assert s.severity > 0.8  # stick-slip by the Ritto-group criterion (rigs.md section 3)
