"""Exact references for the event-driven simulator: cases with closed-form solutions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from stickslip import CoulombFriction, SolverOptions, simulate


def test_rest_below_breakaway_stays_exactly_at_rest(nominal):
    # k_m u = 0.216 N m < T_su + dT_su = 0.374 N m: the upper disc cannot break free
    traj = simulate(nominal, 0.05, 50.0)
    assert traj.events == ()
    assert np.all(traj.omega_u == 0.0) and np.all(traj.omega_l == 0.0)
    assert np.all(traj.alpha == 0.0)
    assert np.all(traj.mode_u == 0) and np.all(traj.mode_l == 0)


def test_wind_up_below_sticking_threshold_is_the_linear_solution(nominal, pair):
    """u = 0.12 V breaks the upper disc free (k_m u > T_su + dT_su) but lies below the sticking
    threshold (T_su + dT_su + T_sl) / k_m = 0.1508 V. The lower disc holds throughout, and the
    upper disc obeys the linear ODE z' = -omega_u, J_u omega_u' = k_theta z - (b_u + db_u)
    omega_u with z = alpha - alpha*, k_m u + k_theta alpha* = T_su + dT_su: closed form by the
    matrix exponential. The approach to the equilibrium set is asymptotic (overdamped)."""
    from scipy.linalg import expm

    p = nominal
    u = 0.12
    traj = simulate(p, u, 100.0, rtol=1e-11, atol=1e-13, rate=10, options=SolverOptions(pair=pair))
    alpha_star = (p.T_su + p.dT_su - p.k_m * u) / p.k_theta
    a = np.array([[0.0, -1.0], [p.k_theta / p.J_u, -(p.b_u + p.db_u) / p.J_u]])
    z0 = np.array([-alpha_star, 0.0])
    exact = np.array([expm(a * t) @ z0 for t in traj.t])
    np.testing.assert_allclose(traj.alpha - alpha_star, exact[:, 0], rtol=1e-8, atol=1e-11)
    np.testing.assert_allclose(traj.omega_u, exact[:, 1], rtol=1e-8, atol=1e-11)
    assert np.all(traj.mode_l == 0) and np.all(traj.omega_l == 0.0)
    assert abs(p.k_theta * alpha_star) <= p.T_sl  # the limit lies in the equilibrium set


def test_coulomb_free_oscillation_half_periods_and_rest_position(nominal, pair):
    """Lower disc as a spring-mass with Coulomb friction, upper disc stuck (u = 0).

    Closed form: every slip phase is half a period pi / w of the harmonic oscillator
    (w = sqrt(k_theta / J_l)) about the offset -s T_k / k_theta, so the turning points obey
    alpha_{n+1} - a_n = -(alpha_n - a_n) with a_n = -s_n T_k / k_theta; the disc sticks at the
    first turning point where k_theta |alpha| <= T_s.
    """
    t_s, t_k = 0.12, 0.05
    p = nominal.replace(lower_law=CoulombFriction(static=t_s, kinetic=t_k))
    alpha0 = -4.5
    traj = simulate(p, 0.0, 20.0, x0=(alpha0, 0.0, 0.0), rtol=1e-11, atol=1e-13, rate=200,
                    options=SolverOptions(pair=pair))
    w = math.sqrt(p.k_theta / p.J_l)
    turning = [alpha0]
    modes = []
    while abs(p.k_theta * turning[-1]) > t_s:
        s = 1.0 if -p.k_theta * turning[-1] > 0 else -1.0
        offset = -s * t_k / p.k_theta
        turning.append(2 * offset - turning[-1])
        modes.append(s)
    expected_times = [k * math.pi / w for k in range(1, len(turning))]
    times = [e.time for e in traj.events]
    assert len(times) == len(expected_times) == 3
    np.testing.assert_allclose(times, expected_times, rtol=1e-9)
    assert [(e.from_mode, e.to_mode) for e in traj.events] == [
        ("slip+", "slip-"), ("slip-", "slip+"), ("slip+", "stick")]
    assert traj.x_final[0] == pytest.approx(turning[-1], rel=1e-9)
    assert np.all(traj.omega_u == 0.0)  # the upper disc holds throughout


def test_belt_driven_stick_slip_cycle(nominal, pair):
    """Classic stick-slip oscillator: the lower disc dragged through the string by an upper
    disc at constant speed Omega (the limit J_u -> infinity, here J_u = 1e10 kg m^2).

    Closed form (constant kinetic level T_k < static T_s): stick lasts 2 (T_s - T_k) /
    (k_theta Omega); slip is the arc of the harmonic oscillator (w = sqrt(k_theta / J_l)) about
    y = 0 with y = alpha + T_k / k_theta from (y0, -Omega), y0 = -(T_s - T_k) / k_theta, to
    (-y0, -Omega): duration (3 pi - 2 theta0) / w with theta0 = pi - asin(Omega / (w R)),
    R = hypot(y0, Omega / w). The first breakaway is at t = T_s / (k_theta Omega).
    """
    t_s, t_k, omega = 0.3, 0.1, 1.0
    p = nominal.replace(J_u=1e10, lower_law=CoulombFriction(static=t_s, kinetic=t_k))
    u = (p.T_su + p.dT_su + (p.b_u + p.db_u) * omega) / p.k_m  # balances the upper friction
    traj = simulate(p, u, 120.0, x0=(0.0, omega, 0.0), rtol=1e-11, atol=1e-13, rate=10,
                    options=SolverOptions(pair=pair))
    w = math.sqrt(p.k_theta / p.J_l)
    y0 = -(t_s - t_k) / p.k_theta
    theta0 = math.pi - math.asin(omega / (w * math.hypot(y0, omega / w)))
    t_slip = (3 * math.pi - 2 * theta0) / w
    t_stick = 2 * (t_s - t_k) / (p.k_theta * omega)
    starts = traj.event_times("lower", "slip+")
    stops = traj.event_times("lower", "stick")
    assert starts.size >= 10
    assert starts[0] == pytest.approx(t_s / (p.k_theta * omega), rel=1e-9)
    np.testing.assert_allclose(stops[: starts.size] - starts[: stops.size], t_slip, rtol=1e-8)
    np.testing.assert_allclose(starts[1:] - stops[: starts.size - 1], t_stick, rtol=1e-8)


def test_high_voltage_settles_on_the_analytical_equilibrium(nominal, pair):
    """At u = 5 V the equilibrium is stable (omega_eq > 2.83 rad/s, the paper's unstable
    interval ends there): the simulation from rest must settle on omega_u = omega_l =
    omega_eq solving k_m u = T_fu(omega) + T_fl(omega), alpha_eq = -T_fl(omega_eq) / k_theta
    (eqs. (1)-(4), solved here independently with brentq)."""
    p = nominal
    u = 5.0

    def t_fu(w):
        return p.T_su + p.dT_su + (p.b_u + p.db_u) * w

    def t_fl(w):
        return p.T_cl + (p.T_sl - p.T_cl) * math.exp(-abs(w / p.omega_sl) ** p.delta_sl) \
            + p.b_l * w

    omega_eq = brentq(lambda w: t_fu(w) + t_fl(w) - p.k_m * u, 1e-9, 100.0, xtol=1e-15)
    traj = simulate(p, u, 400.0, rtol=1e-10, atol=1e-12, options=SolverOptions(pair=pair))
    np.testing.assert_allclose(traj.x_final, [-t_fl(omega_eq) / p.k_theta, omega_eq, omega_eq],
                               rtol=1e-7)


def test_nominal_one_volt_is_a_stick_slip_limit_cycle(nominal):
    """The paper: at u = 1 V the nominal set-up shows torsional vibrations with stick-slip."""
    traj = simulate(nominal, 1.0, 300.0)
    late = traj.t > 150.0
    stick = traj.mode_l[late] == 0
    assert 0.2 < stick.mean() < 0.8  # the lower disc sticks a finite part of every period
    starts = traj.event_times("lower", "slip+")
    stops = traj.event_times("lower", "stick")
    starts = starts[starts > 150.0]
    stops = stops[stops > 150.0]
    periods = np.diff(starts)
    assert periods.size >= 10
    assert np.ptp(periods) < 1e-6 * periods.mean()  # periodic steady state
    stick_durations = starts[1:] - stops[stops < starts[-1]][-(starts.size - 1):]
    assert np.all(stick_durations > 0.5)  # finite stick phases [s]
    assert np.all(traj.omega_l[late] >= 0.0)
