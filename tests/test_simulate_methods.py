"""Numerical evidence: model variants converge to the exact model, tolerance convergence,
and the energy balance of the set-valued model."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import trapezoid

from stickslip import simulate


@pytest.fixture(scope="module")
def reference(nominal):
    """Event-driven run at tight tolerance over two stick-slip periods at u = 1 V."""
    return simulate(nominal, 1.0, 15.0, rtol=1e-12, atol=1e-14, rate=100)


@pytest.mark.parametrize("method", ["switch", "smooth"])
def test_variants_converge_to_event_driven_as_band_shrinks(nominal, reference, method):
    errors = []
    for eps in (1e-2, 1e-3, 1e-4):
        traj = simulate(nominal, 1.0, 15.0, method=method, eps=eps, rtol=1e-10, atol=1e-12,
                        rate=100)
        errors.append(np.max(np.abs(traj.states - reference.states)))
    errors = np.array(errors)
    # first order in the band width: a decade of eps buys (close to) a decade of error
    ratios = errors[:-1] / errors[1:]
    assert np.all(ratios > 5.0), errors
    assert errors[-1] < 5e-3


def test_error_falls_linearly_with_rtol(nominal):
    """Dormand-Prince 5(4) with local extrapolation: global error proportional to the
    tolerance (step count ~ tol^(-1/5), local error ~ tol^(6/5)); events located to rounding
    must not spoil this over 60 s with 18 stick/slip events."""
    t_end = 60.0
    ref = simulate(nominal, 1.0, t_end, rtol=1e-13, atol=1e-15, rate=None)
    rtols = np.array([1e-6, 1e-7, 1e-8, 1e-9, 1e-10])
    errors = []
    for rtol in rtols:
        traj = simulate(nominal, 1.0, t_end, rtol=rtol, atol=rtol * 1e-2, rate=None)
        errors.append(np.max(np.abs(traj.x_final - ref.x_final)))
    slope = np.polyfit(np.log10(rtols), np.log10(errors), 1)[0]
    assert 0.8 < slope < 1.25, (slope, errors)
    assert errors[-1] < 1e-8


def _friction_power(law, omega):
    power = np.zeros_like(omega)
    moving = omega != 0.0
    power[moving] = law.slip_torque(omega[moving]) * omega[moving]
    return power


def _energy_imbalance(p, traj, work_in):
    """Input work minus friction work minus the change of stored energy; and the friction work."""
    work_friction = trapezoid(_friction_power(p.upper_friction(), traj.omega_u)
                              + _friction_power(p.lower_friction(), traj.omega_l), traj.t)
    energy = (0.5 * p.J_u * traj.omega_u ** 2 + 0.5 * p.J_l * traj.omega_l ** 2
              + 0.5 * p.k_theta * traj.alpha ** 2)
    return work_in - work_friction - (energy[-1] - energy[0]), work_friction


def test_energy_balance_over_many_stick_slip_cycles(nominal):
    """Input work = friction work + change of kinetic and elastic energy (from eqs. (1)):
    dE/dt = k_m u omega_u - T_fu omega_u - T_fl omega_l, E = J_u w_u^2/2 + J_l w_l^2/2 +
    k_theta alpha^2/2. Quadrature by the trapezoid rule at 2 kHz (error ~ 1e-9 relative)."""
    p = nominal
    traj = simulate(p, 1.0, 200.0, rtol=1e-11, atol=1e-13, rate=2000)
    assert traj.event_times("lower", "stick").size >= 25  # many stick-slip cycles
    work_in = trapezoid(p.k_m * traj.u * traj.omega_u, traj.t)
    imbalance, _ = _energy_imbalance(p, traj, work_in)
    assert abs(imbalance) < 1e-8 * work_in


def test_stuck_disc_velocity_is_exactly_zero(nominal):
    traj = simulate(nominal, 1.0, 60.0)
    assert np.all(traj.omega_l[traj.mode_l == 0] == 0.0)
    assert np.all(traj.omega_l[traj.mode_l == 1] > 0.0)


def test_energy_balance_with_input_steps_upper_stick_and_reversals(nominal):
    """The same balance through every kind of transition: a zero-order-hold input that stops
    the upper disc (0.05 V), restarts it, reverses it (-0.8 V) and lets it come to rest. The
    input power k_m u omega_u is integrated per constant-input segment, so that the jumps of u
    at the breakpoints are not smeared by the quadrature. Trapezoid rule at 8 kHz: its error is
    about 1.4e-9 of the friction work here (16 times larger at 2 kHz, as h^2 predicts)."""
    p = nominal
    times = np.array([0.0, 20.0, 40.0, 60.0, 80.0])
    volts = np.array([1.0, 0.05, 1.2, -0.8, 0.0])
    traj = simulate(p, (times, volts), 100.0, rtol=1e-11, atol=1e-13, rate=8000)
    kinds = {(e.disc, e.from_mode, e.to_mode) for e in traj.events}
    assert {("upper", "slip+", "stick"), ("upper", "stick", "slip+"),
            ("upper", "slip+", "slip-"), ("lower", "stick", "slip-")} <= kinds
    bounds = np.append(times, 100.0)
    work_in = 0.0
    for u_k, a, b in zip(volts, bounds[:-1], bounds[1:], strict=True):
        inside = (traj.t >= a) & (traj.t <= b)
        work_in += trapezoid(p.k_m * u_k * traj.omega_u[inside], traj.t[inside])
    imbalance, work_friction = _energy_imbalance(p, traj, work_in)
    assert abs(imbalance) < 1e-8 * work_friction
