"""The flow is continuous through a grazing, with and without sensitivities.

Near a grazing the lower disc's speed comes within rounding of zero. The dense output of a
step may then dip below zero while no Runge-Kutta step end does: the crossing is the
interpolant's, not the solution's. The event locator once ended such a step where its
Newton iteration on the step length stopped, with the state of one step length put at the
time of another: the orbit lost up to 5e-7 s there, the end state of the flow jumped by
7e-5 between initial conditions 1e-13 apart, and the shooting Newton iteration for the
paper's E (re-solved at T_cl + 0.1 %, the sensitivity's central difference) cycled between
the two sides of the touch with numpy 2.4 / scipy 1.17 (issue 27). Reference: continuity
of the flow (Filippov: a grazing orbit's neighbours converge to it) and the flow without
sensitivities, whose steps differ.
"""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import Parameters
from stickslip.analysis.periodic import ShootingOptions
from stickslip.simulation.flow import Flow

#: a shooting iterate of E at T_cl = 0.04730473 N m where Newton's method cycled (issue 27):
#: x0 = (alpha [rad], omega_u, omega_l [rad/s]), the period [s] and the input [V]
X0 = np.array([-2.4617759567700483, 6.584721972285812, 13.665038728540836])
PERIOD = 4.706672466678059
U = 3.834358376763836


def _end(flow: Flow, d: float, with_var: bool) -> tuple[np.ndarray, int]:
    x = X0.copy()
    x[2] += d
    result = flow.evolve_with_monodromy(x, PERIOD) if with_var else flow.evolve(x, PERIOD)
    return result.x - x, len(result.event_times)


@pytest.mark.parametrize("with_var", [False, True])
def test_the_flow_does_not_jump_where_the_orbit_starts_to_stick(with_var):
    """Bisect the initial speed for the boundary between orbits that stick (two mode
    changes) and orbits that pass by, then scan 401 initial conditions 1e-13 apart across
    it: the end state moves by at most 1e-9 between neighbours (measured 8e-12; the old
    locator jumped by 7e-5 with sensitivities), and the two flows agree to their
    tolerance (1e-8)."""
    flow = Flow(Parameters.nominal().replace(T_cl=0.04730473), U, ShootingOptions().solver)
    lo, hi = -3e-9, 3e-9
    events_lo = _end(flow, lo, with_var)[1]
    assert events_lo != _end(flow, hi, with_var)[1]  # the boundary lies inside
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _end(flow, mid, with_var)[1] == events_lo else (lo, mid)
    scan = np.linspace(lo - 2e-11, lo + 2e-11, 401)
    ends = np.array([_end(flow, d, with_var)[0] for d in scan])
    assert np.max(np.abs(np.diff(ends, axis=0))) < 1e-9
    others = np.array([_end(flow, d, not with_var)[0] for d in scan[::40]])
    np.testing.assert_allclose(ends[::40], others, rtol=0, atol=1e-8)
