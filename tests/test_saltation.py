"""Monodromy matrices where the saltation jump matters, against finite differences.

With the reference friction laws the slip torque at zero speed equals the static level, so at
break-away the vector field is continuous and the saltation jump (f- - f+) dt*/dz vanishes: a
kernel that dropped the jump (identity instead) would still pass the cycle tests. These tests
use orbits where the field jumps: a lower-disc Coulomb law whose kinetic level (0.20 N m) lies
below its static level (0.2781 N m), so the lower disc leaves stick with an acceleration
(T_s - T_k) / J_l = 1.9 rad/s^2; and a disc that reverses through zero speed without sticking
(slip+ to slip-, the friction torque jumps by 2 T_c). The most likely wrong implementation,
the jump replaced by the identity, is off by order one on both (checked by planting it in
``_compiled/model.py``: entries off by 0.89 and 1.19, while the cycle tests of
``test_cycles.py`` still pass); the real kernel agrees with central differences to 1e-6.

Provenance of the references: central differences of the flow (h = 1e-6 relative) at rtol
1e-12, and the matrix exponential of the linearisation for a run without events.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from stickslip import Parameters
from stickslip.analysis.periodic import periodic_orbit_from_simulation
from stickslip.friction import CoulombFriction
from stickslip.simulation import SolverOptions
from stickslip.simulation.flow import Flow

P = Parameters.nominal()
COULOMB = P.replace(lower_law=CoulombFriction(static=0.2781, kinetic=0.20, viscous=0.0105))
TIGHT = SolverOptions(rtol=1e-12, atol=1e-14)


def central_differences(flow: Flow, x0: np.ndarray, t: float, h: float = 1e-6) -> np.ndarray:
    cols = []
    for j in range(x0.size):
        dx = np.zeros(x0.size)
        dx[j] = h * max(1.0, abs(x0[j]))
        cols.append((flow.evolve(x0 + dx, t).x - flow.evolve(x0 - dx, t).x) / (2 * dx[j]))
    return np.column_stack(cols)


def test_monodromy_of_a_stick_slip_orbit_with_a_friction_jump():
    orbit = periodic_orbit_from_simulation(COULOMB, 0.5)
    assert orbit.sticks and orbit.stick_duration_lower > 0.1 * orbit.period
    flow = Flow(COULOMB, 0.5, TIGHT)
    monodromy = flow.evolve_with_monodromy(orbit.x0, orbit.period).monodromy
    fd = central_differences(flow, orbit.x0, orbit.period)
    scale = np.max(np.abs(monodromy))
    np.testing.assert_allclose(monodromy, fd, rtol=0, atol=1e-6 * scale)
    # the orbit is a stable stick-slip cycle: one multiplier exactly zero (the stick), one 1
    mult = np.sort(np.abs(orbit.multipliers))
    assert mult[0] < 1e-12 and abs(mult[-1] - 1.0) < 1e-6


def test_monodromy_through_a_reversal_without_stick():
    """The lower disc, twisted 5 rad (spring torque 0.39 N m above its static level), slows
    to zero and reverses at once; the upper disc keeps slipping."""
    flow = Flow(P, 0.0, TIGHT)
    x0 = np.array([5.0, 0.3, 0.5])
    t = 0.3
    run = flow.evolve(x0, t)
    lower = [info for info in run.event_info.tolist() if info[0] == 1]
    assert lower == [[1, 1, -1]]  # slip+ -> slip- of the lower disc, no stick between
    monodromy = flow.evolve_with_monodromy(x0, t).monodromy
    fd = central_differences(flow, x0, t)
    np.testing.assert_allclose(monodromy, fd, rtol=0, atol=1e-6 * np.max(np.abs(monodromy)))


@pytest.mark.parametrize("system, u", [(P, 4.0), (COULOMB, 1.0)])
def test_monodromy_at_an_equilibrium_is_the_matrix_exponential(system, u):
    """At an equilibrium the state does not move, so an error control on the state alone
    takes steps of seconds: the monodromy was off by 0.03 (Table 1, 4 V) to 0.9 (Coulomb,
    1 V, over 5 s) before the sensitivities entered the error norm."""
    flow = Flow(system, u, TIGHT)
    x = flow.evolve(np.zeros(3), 300.0).x
    modes = flow.evolve(x, 1.0).modes
    a = flow.jacobian(x, modes)
    for t in (1.0, 5.0):
        monodromy = flow.evolve_with_monodromy(x, t).monodromy
        np.testing.assert_allclose(monodromy, expm(a * t), rtol=0, atol=1e-9)
