"""The oilwell rig's bifurcation diagram in the weight on bit: where stick-slip begins and ends
(issue 13, evidence).

Reference (independent of continuation): chained brute-force simulations of the same rig
at T_m = 10 kN m. Starting on the stick-slip cycle reached from rest at W = 95 kN, the weight
is stepped down (and up) by 250 N, each run continuing from the previous final state for
1000 s; stick-slip is present while the bit still sticks in the second half of a run. This
brackets the ends of the stick-slip branch to 250 N. The continuation from the same seed
must then (a) find stick-slip cycles across the whole bracketed range, (b) end at the upper
side in a fold of cycles inside the upper bracket (the stick-slip cycle disappears, the bit
is left sticking) and (c) reach the lower bracket (the stick phase shrinks to a grazing).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from stickslip import Rig, simulate
from stickslip.analysis.continuation import ContinuationOptions
from stickslip.analysis.cycle_branch import continue_cycles
from stickslip.analysis.periodic import periodic_orbit_from_simulation
from stickslip.vocabulary import PointKind

T_M = 10_000.0  # surface torque [N m], the published open-loop case
SEED = 95_000.0  # weight on bit [N] where the cycle is reached from rest
STEP = 250.0  # brute-force step in the weight [N]


def _sticks(rig: Rig, w: float, x0):
    traj = simulate(rig.replace_path("bit.normal_force", w), T_M, 1000.0, rate=10, x0=x0)
    late = traj.event_times("bit", "stick")
    return bool(np.any(late > 500.0)), traj.x_final


def _last_stick_slip(rig: Rig, step: float) -> tuple[float, float]:
    """(last weight with stick-slip, first without) chaining from the seed by ``step``."""
    sticks, x = _sticks(rig, SEED, None)
    assert sticks, "no stick-slip from rest at the seed"
    w = SEED
    while True:
        sticks, x_next = _sticks(rig, w + step, x)
        if not sticks:
            return w, w + step
        w, x = w + step, x_next


@pytest.mark.slow
def test_oilwell_stick_slip_begins_and_ends_where_chained_simulations_say():
    rig = Rig.builtin("oilwell-4dof")
    low_in, low_out = _last_stick_slip(rig, -STEP)
    high_in, high_out = _last_stick_slip(rig, +STEP)
    assert 85_000.0 < low_in < SEED < high_in < 105_000.0  # a finite stick-slip window

    seed_rig = rig.replace_path("bit.normal_force", SEED)
    orbit = periodic_orbit_from_simulation(seed_rig, T_M)
    assert orbit.sticks
    orbit = dataclasses.replace(orbit, value=SEED, parameter="bit.normal_force")
    lo, hi = 85_000.0, 105_000.0
    weights = (1.0,) * (orbit.x0.size + 1) + (5.0 / (hi - lo),)  # as bifurcation_diagram
    options = ContinuationOptions(ds=0.002, ds_max=0.2, max_points=3000, weights=weights)
    branches = [continue_cycles(seed_rig, orbit, sign * np.eye(orbit.x0.size + 2)[-1],
                                parameter="bit.normal_force", u=T_M, p_range=(lo, hi),
                                continuation=options)
                for sign in (1.0, -1.0)]
    stick_values = np.array([o.value for b in branches for o in b.orbits if o.sticks])
    # (a) stick-slip cycles across the range where the simulations show stick-slip, to the
    # resolution of the brute force (a run just past a fold of cycles lingers near the
    # vanished cycle for longer than 1000 s, so the last value with stick-slip is a bracket)
    assert stick_values.min() <= low_in + STEP and stick_values.max() >= high_in - STEP
    # (b) the upper end is a fold of cycles inside the upper bracket
    folds = [sp.value for b in branches for sp in b.special_points
             if sp.kind == PointKind.FOLD_CYCLE]
    assert folds, "no fold of cycles on the stick-slip branch"
    assert high_in - STEP <= max(folds) <= high_out + STEP
    # (c) the lower end: the stick phase vanishes inside the lower bracket
    assert low_out - STEP <= stick_values.min() <= low_in + STEP
