"""Multiple shooting of hybrid orbits against single shooting and against simulation.

References: single shooting (:func:`find_periodic_orbit`, an independent Newton on
phi_T(x0) = x0 with the phase condition at the maximum of omega_l); multiple shooting is
given the phase plane through single shooting's x0, so its x_1 must be that point. For the
strongly unstable Hopf-born cycles of ``oilwell-4dof`` (one multiplier of about 1500): direct
simulation of the hybrid flow over one period from x_1 returns to x_1, and a perturbation
along the unstable eigenvector grows over one period by the largest multiplier.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from stickslip import Parameters
from stickslip.analysis.continuation import ContinuationOptions
from stickslip.analysis.cycle_branch import continue_cycles
from stickslip.analysis.multiple_shooting import (
    MultipleShootingProblem,
    find_periodic_orbit_multiple,
    segment_fractions,
    segments_for,
)
from stickslip.analysis.periodic import find_periodic_orbit, periodic_orbit_from_simulation
from stickslip.paths import ParameterPath
from stickslip.rig import Rig
from stickslip.simulation.flow import Flow

WOB = "bit.normal_force"
TORQUE = 10000.0
#: a stick-slip cycle of oilwell-4dof at 10 kN m (the branch through the simulated steady
#: state at 95 kN; a guess, refined by single shooting here)
GUESS_W = 91630.72876088318
GUESS_X0 = [-14.3680801, -9.80811677, -8.75150521, 3.44009242, 2.43868812, 5.74244112,
            8.00513247]
GUESS_T = 7.119398162752006


def _oilwell_at(weight: float) -> tuple[Rig, float]:
    rig = Rig.builtin("oilwell-4dof")
    return ParameterPath.on(rig, WOB).set(rig, TORQUE, weight)


@pytest.mark.parametrize("segments", [2, 4, 8])
def test_multiple_agrees_with_single_on_the_reference_setup(segments: int) -> None:
    p = Parameters.nominal()
    single = periodic_orbit_from_simulation(p, 1.0)  # a stick-slip cycle
    guess = single.x0 + 1e-3 * np.array([1.0, -1.0, 0.5])
    multiple = find_periodic_orbit_multiple(p, 1.0, guess, 1.001 * single.period,
                                            segments=segments, reference=single.x0)
    assert multiple.shooting == "multiple" and multiple.segments >= 2
    assert multiple.newton_iterations >= 2  # it did solve from the perturbed guess
    assert np.max(np.abs(multiple.x0 - single.x0)) < 1e-10
    assert abs(multiple.period - single.period) < 1e-10 * single.period
    assert np.max(np.abs(multiple.multipliers - single.multipliers)) < 1e-10
    assert multiple.sticks and abs(multiple.stick_duration_lower
                                   - single.stick_duration_lower) < 1e-9


def test_multiple_agrees_with_single_on_the_four_inertia_string() -> None:
    system, u = _oilwell_at(GUESS_W)
    single = find_periodic_orbit(system, u, GUESS_X0, GUESS_T)
    for segments in (3, 6):
        multiple = find_periodic_orbit_multiple(system, u, single.x0 + 1e-4, single.period,
                                                segments=segments, reference=single.x0)
        assert np.max(np.abs(multiple.x0 - single.x0)) < 1e-10
        assert abs(multiple.period - single.period) < 1e-10 * single.period
        # both sets of multipliers from the same monodromy within the solve's tolerance
        assert np.max(np.abs(multiple.multipliers - single.multipliers)) < 1e-9


def test_segment_boundaries_lie_where_every_inertia_slips() -> None:
    system, u = _oilwell_at(GUESS_W)
    single = find_periodic_orbit(system, u, GUESS_X0, GUESS_T)
    flow = Flow(system, u)
    run = flow.evolve(single.x0, single.period)
    for count in (2, 5, 12):
        fractions = segment_fractions(run, flow.model.n, single.period, count)
        assert abs(sum(fractions) - 1.0) < 1e-12 and len(fractions) >= 2
        problem = MultipleShootingProblem(system, "input", None, fractions, single.x0, u)
        y = problem.y_from_orbit(single.x0, single.period, u)
        for x in problem.states(y):
            modes = flow.model.initial_modes(x, u)
            assert all(mode != 0 for mode in modes[1:])  # no friction element stuck
    assert segments_for(np.array([1500.0, 1.0])) == 5  # 1500 < 10^4: growth <= 10 each


def test_a_hopf_born_cycle_of_the_four_inertia_string_by_multiple_shooting() -> None:
    """From the Hopf point at 106 kN towards lower weight on bit the unstable cycles grow a
    multiplier of about 1500, where single shooting crept for 3000 points; ``auto`` carries
    the branch over to multiple shooting."""
    from stickslip.analysis.cycle_branch import hopf_cycle
    from stickslip.analysis.equilibrium_continuation import equilibria_along
    from stickslip.analysis.hopf import hopf_point

    rig = Rig.builtin("oilwell-4dof")
    eq = equilibria_along(rig, WOB, (100000.0, 110000.0), u=TORQUE, n_grid=40)
    hopf = next(sp for sp in eq.special_points if sp.kind == "hopf")
    system = ParameterPath.on(rig, WOB).set(rig, TORQUE, hopf.value)[0]
    orbit, direction = hopf_cycle(rig, hopf_point(system, hopf.omega), parameter=WOB,
                                  u=TORQUE, value=hopf.value)
    scale = 5.0 / 80000.0
    options = ContinuationOptions(ds=0.002, ds_max=0.2, max_points=400,
                                  weights=(1.0,) * 8 + (scale,))
    branch = continue_cycles(rig, orbit, direction, parameter=WOB, u=TORQUE,
                             p_range=(93000.0, 110000.0), continuation=options)
    multiple = [o for o in branch.orbits if o.shooting == "multiple"]
    assert multiple, branch.end
    strong = max(multiple, key=lambda o: float(np.max(np.abs(o.multipliers))))
    mu = float(np.max(np.abs(strong.multipliers)))
    assert mu > 1000.0
    system, u = _oilwell_at(strong.value)
    flow = Flow(system, u)
    # direct simulation over one period returns to the start: the segments' continuity
    # residuals (1e-9 relative) grow by up to mu over one unbroken period, so the return is
    # within 1e-9 mu relative, where an orbit off the cycle would miss by order one
    back = flow.evolve(strong.x0, strong.period).x
    assert np.max(np.abs(back - strong.x0)) < 1e-9 * mu * (1 + np.max(np.abs(strong.x0)))
    # a small push along the unstable direction grows by the largest multiplier
    run = flow.evolve_with_monodromy(strong.x0, strong.period)
    values, vectors = np.linalg.eig(run.monodromy)
    k = int(np.argmax(np.abs(values)))
    v = vectors[:, k].real / np.linalg.norm(vectors[:, k].real)
    h = 1e-7
    grown = np.linalg.norm(flow.evolve(strong.x0 + h * v, strong.period).x - back) / h
    assert abs(grown - mu) < 1e-3 * mu, (grown, mu)
    assert not dataclasses.asdict(strong)["stable"]
