"""Bifurcations of cycles along a branch: period doubling (with branch switching) and torus.

Period doubling: the stable stick-slip cycle of ``oilwell-4dof`` in ``bit.normal_force`` at
T_m = 10 kN m (the branch through the simulated steady state at 95 kN) flips as the weight on
bit falls. Reference: an independent location, Brent's method on W of mu(W) + 1, mu the real
Floquet multiplier nearest -1 of the cycle found by plain shooting at fixed W (no arclength,
no bisection of the det(M + I) test); and simulation: from the cycle at the flip, 400 periods
of the hybrid flow just below W_PD settle on a cycle whose bit-speed maxima alternate (period
2), just above on a single maximum (period 1). The period-2 orbit found by branch switching is
checked against the simulated period-2 steady state at its W.

Torus: a smooth system with a closed-form cycle and multipliers, the cylinder
r' = r (1 - r^2), theta' = 1 with a transverse plane z' = (mu(p) I + omega J) z: the cycle
r = 1, z = 0 of period 2 pi has the multipliers 1, exp(-4 pi) and exp(2 pi (mu(p) +- i
omega)), so a complex pair crosses the unit circle at mu(p) = 0 with rotation number
omega (mod 1) for omega in rad/s. Its monodromy is integrated (scipy, variational equations)
in segments and the multipliers taken by the periodic method; the branch test functions must
find the torus point at p* = 0.3 (mu(p) = p - 0.3) to 1e-8 with rotation number 0.23.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from stickslip.analysis.branch_switching import period_two_start
from stickslip.analysis.continuation import (
    BranchPoint,
    ContinuationOptions,
    Evaluation,
    tangent_of,
)
from stickslip.analysis.cycle_branch import continue_cycles, detect_special_points
from stickslip.analysis.floquet import product_multipliers
from stickslip.analysis.periodic import PeriodicOrbit, find_periodic_orbit
from stickslip.paths import ParameterPath
from stickslip.rig import Rig
from stickslip.simulation.flow import Flow

WOB = "bit.normal_force"
TORQUE = 10000.0  # N m, the surface torque T_m
#: a cycle of the branch through the simulated steady state at 95 kN (a guess, refined here)
GUESS_W = 91630.72876088318
GUESS_X0 = [-14.3680801, -9.80811677, -8.75150521, 3.44009242, 2.43868812, 5.74244112,
            8.00513247]
GUESS_T = 7.119398162752006
LOW, HIGH = 91560.0, 91640.0


def _rig() -> Rig:
    return Rig.builtin("oilwell-4dof")


def _at(weight: float) -> tuple[Rig, float]:
    return ParameterPath.on(_rig(), WOB).set(_rig(), TORQUE, weight)


def _flip_multiplier(weight: float, x0: np.ndarray, period: float) -> tuple[float, np.ndarray,
                                                                            float]:
    system, u = _at(weight)
    orbit = find_periodic_orbit(system, u, x0, period)
    mult = orbit.nontrivial_multipliers
    real = mult[np.abs(mult.imag) < 1e-12]
    return float(real[np.argmin(np.abs(real + 1.0))].real), orbit.x0, orbit.period


def _maxima(weight: float, x0: np.ndarray, periods: float, t_period: float) -> np.ndarray:
    """Bit-speed maxima near the cycle's top over the last half of a long run [rad/s]."""
    system, u = _at(weight)
    flow = Flow(system, u)
    run = flow.evolve(x0, periods * t_period, record_extrema=True)
    t, v = run.maxima(flow.model.monitored)
    late = t > 0.5 * periods * t_period
    return v[late & (v > v[late].max() - 2.0)]


@pytest.fixture(scope="module")
def flip_branch():
    system, u = _at(GUESS_W)
    orbit = find_periodic_orbit(system, u, GUESS_X0, GUESS_T)
    orbit = dataclasses.replace(orbit, value=GUESS_W, parameter=WOB)
    scale = 5.0 / (HIGH - LOW)
    options = ContinuationOptions(ds=0.002, ds_max=0.2, weights=(1.0,) * 8 + (scale,))
    branch = continue_cycles(_rig(), orbit, -np.eye(9)[-1], parameter=WOB, u=TORQUE,
                             p_range=(LOW, HIGH), continuation=options)
    return branch, options


def test_the_4dof_flip_is_located_to_1e8(flip_branch) -> None:
    branch, _ = flip_branch
    flips = [sp for sp in branch.special_points if sp.kind == "period_doubling"]
    assert len(flips) == 1
    flip = flips[0]
    assert flip.info["smooth"] is True
    assert abs(complex(*flip.info["critical_multiplier"]) + 1.0) < 1e-6
    assert len(flip.info["multipliers"]) == 7
    # independent: Brent on mu(W) + 1 with orbits by plain shooting at fixed W
    state = {"x0": np.asarray(flip.info["x0"]), "T": flip.info["period"]}

    def mu_plus_one(weight: float) -> float:
        mu, state["x0"], state["T"] = _flip_multiplier(weight, state["x0"], state["T"])
        return mu + 1.0

    reference = brentq(mu_plus_one, flip.value - 1.0, flip.value + 1.0, xtol=1e-8,
                       rtol=1e-14)
    assert abs(flip.value - reference) < 1e-8 * reference, (flip.value, reference)
    # stable above the flip (the branch comes down from 91.6 kN), unstable below
    above = [o for o in branch.orbits if o.value > flip.value + 1.0]
    below = [o for o in branch.orbits if flip.value - 20.0 < o.value < flip.value - 1.0]
    assert above and below and all(o.stable for o in above)
    assert not any(o.stable for o in below)


def test_simulation_has_period_1_before_and_period_2_past_the_flip(flip_branch) -> None:
    branch, _ = flip_branch
    flip = next(sp for sp in branch.special_points if sp.kind == "period_doubling")
    x0, period = np.asarray(flip.info["x0"]), flip.info["period"]
    before = _maxima(flip.value + 0.4, x0, 400, period)
    past = _maxima(flip.value - 0.4, x0, 400, period)
    assert np.ptp(before[-6:]) < 1e-6  # one maximum per period: period 1
    alternation = np.abs(np.diff(past[-6:]))
    assert np.all(alternation > 1e-3)  # two maxima alternating: period 2
    assert np.allclose(past[-6:-2], past[-4:], atol=1e-6)  # and it repeats after two


def test_branch_switching_gives_the_simulated_period_2_cycle(flip_branch) -> None:
    branch, options = flip_branch
    flip = next(sp for sp in branch.special_points if sp.kind == "period_doubling")
    start = period_two_start(_rig(), flip, parameter=WOB, u=TORQUE, continuation=options)
    orbit = start.orbit
    assert orbit.value < flip.value  # the period-2 cycles exist below the flip
    assert abs(orbit.period - 2.0 * flip.info["period"]) < 1e-3 * flip.info["period"]
    assert start.separation > 1e-3  # half its period does not close it
    assert orbit.stable
    # the simulated steady state at that weight: the same two maxima
    simulated = _maxima(orbit.value, orbit.x0, 200, orbit.period)
    system, u = _at(orbit.value)
    flow = Flow(system, u)
    run = flow.evolve(orbit.x0, orbit.period, record_extrema=True)
    t, v = run.maxima(flow.model.monitored)
    peaks = np.sort(np.append(v[v > v.max() - 2.0], orbit.x0[6]))[-2:]
    assert np.allclose(np.sort(simulated[-2:]), peaks, atol=1e-6)


# -- torus: a closed-form cycle with a complex pair through the unit circle -----------------
OMEGA = 0.23  # rad/s: over the period 2 pi s the pair turns by 0.23 of a circle
P_STAR = 0.3  # mu(p) = p - P_STAR


def _field(p: float):
    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        x, y, z1, z2 = s[:4]
        r2 = x * x + y * y
        mu = p - P_STAR
        f = np.array([x * (1 - r2) - y, y * (1 - r2) + x, mu * z1 - OMEGA * z2,
                      OMEGA * z1 + mu * z2])
        jac = np.array([[1 - 3 * x * x - y * y, -2 * x * y - 1, 0, 0],
                        [-2 * x * y + 1, 1 - x * x - 3 * y * y, 0, 0],
                        [0, 0, mu, -OMEGA], [0, 0, OMEGA, mu]])
        phi = s[4:].reshape(4, 4)
        return np.concatenate([f, (jac @ phi).ravel()])
    return rhs


def _segment_monodromies(p: float, segments: int = 4) -> list[np.ndarray]:
    state = np.array([1.0, 0.0, 0.0, 0.0])
    out = []
    times = np.linspace(0.0, 2 * np.pi, segments + 1)
    for a, b in zip(times[:-1], times[1:], strict=True):
        sol = solve_ivp(_field(p), (a, b), np.concatenate([state, np.eye(4).ravel()]),
                        method="DOP853", rtol=1e-12, atol=1e-14)
        state = sol.y[:4, -1]
        out.append(sol.y[4:, -1].reshape(4, 4))
    return out


class _TorusFamily:
    """The cycle r = 1, z = 0 at every p, as a zero problem in y = (a, p) with a = 1 (its
    amplitude): continuation moves along p; the data are orbit records with the multipliers
    of the integrated segment monodromies."""

    def evaluate(self, y: np.ndarray) -> Evaluation:
        mult = product_multipliers(_segment_monodromies(float(y[1])))
        orbit = PeriodicOrbit(
            value=float(y[1]), x0=np.array([1.0, 0.0, 0.0, 0.0]), period=2 * np.pi,
            multipliers=mult, trivial_error=float(np.min(np.abs(mult - 1.0))),
            stable=bool(np.all(np.abs(np.delete(mult, np.argmin(np.abs(mult - 1)))) < 1)),
            omega_l_min=-1.0, omega_l_max=1.0, omega_u_min=-1.0, omega_u_max=1.0,
            stick_duration_lower=0.0, stick_duration_upper=0.0, n_events=0, parameter="p",
            monitor=0)
        return Evaluation(np.array([y[0] - 1.0]), np.array([[1.0, 0.0]]), orbit)

    def residual_norm(self, y: np.ndarray, residual: np.ndarray) -> float:
        return float(np.max(np.abs(residual)))


def test_torus_point_with_its_rotation_number() -> None:
    problem = _TorusFamily()
    options = ContinuationOptions(ds=0.05, ds_max=0.05)
    w = np.ones(2)
    points = []
    for p in (0.27, 0.33):
        y = np.array([1.0, p])
        ev = problem.evaluate(y)
        points.append(BranchPoint(y, tangent_of(ev.jacobian, np.array([0.0, 1.0]), w),
                                  ev.data, p, 0))
    found = detect_special_points(problem, points[0], points[1], options)  # type: ignore[arg-type]
    kinds = [sp.kind for sp, _ in found]
    assert kinds == ["torus"]
    torus = found[0][0]
    assert abs(torus.value - P_STAR) < 1e-8
    assert torus.stability_change == "stable -> unstable"
    assert math.isclose(abs(torus.info["rotation_number"]), 0.23, rel_tol=1e-8)
    critical = complex(*torus.info["critical_multiplier"])
    assert abs(abs(critical) - 1.0) < 1e-7
