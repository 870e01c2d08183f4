"""A disc that reverses through zero speed with its torque a hair above the static level.

Found while generating identification records (Table 1, random steps of seed 10, 40 s,
rtol 1e-8): at t = 31.0063 s the lower disc comes to rest from negative speed while the string
pulls it forwards with -k alpha = T_sl + 1.8e-5 N m. It must slip forwards for the short
time the excess takes to vanish (the upper disc keeps winding the string back) and then stick.
The excursion lasts about 2e-4 s, shorter than a sixteenth of the integrator's step, and the
event search saw no positive speed: the mode ended at once, the transition re-entered it at
the same state, and the run stopped with "chattering" after 50 zero-duration events.

Closed form of the excursion (reference): with the lower speed w >= 0 tiny, the Stribeck
torque is T_sl + O(w), and the applied torque falls at the rate r = -k omega_u, so
J_l dw/dt = eps - r t, w(t) = (eps t - r t^2 / 2) / J_l, back at zero at t = 2 eps / r.
"""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import Parameters, simulate
from stickslip.measurement import RandomSteps

SIGNAL = RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=6.0, dac_rate=100.0,
                     min_jump=0.5, seed=10).samples(40.0)


@pytest.mark.parametrize("rtol", [1e-7, 1e-8, 1e-10])
def test_reversal_a_hair_above_the_static_level_slips_then_sticks(rtol):
    p = Parameters.nominal()
    traj = simulate(p, SIGNAL, 40.0, rate=100.0, rtol=rtol, atol=rtol * 1e-2)
    changes = [e for e in traj.events if e.disc == "lower" and 31.0 < e.time < 31.01]
    assert [(e.from_mode, e.to_mode) for e in changes] == [("slip-", "slip+"),
                                                           ("slip+", "stick")]
    t_reverse, t_stick = changes[0].time, changes[1].time
    at = simulate(p, SIGNAL, t_reverse, rate=None, rtol=1e-10, atol=1e-13).x_final
    alpha, omega_u = at[0], at[1]
    excess = -p.k_theta * alpha - p.T_sl
    rate = -p.k_theta * omega_u
    assert 0 < excess < 1e-4 and rate > 0  # the marginal case described above
    assert t_stick - t_reverse == pytest.approx(2 * excess / rate, rel=0.02)
    assert traj.counters["zero_duration_events"] == 0


def test_the_rest_of_the_run_agrees_with_a_tight_tolerance():
    p = Parameters.nominal()
    loose = simulate(p, SIGNAL, 40.0, rate=100.0, rtol=1e-8, atol=1e-10)
    tight = simulate(p, SIGNAL, 40.0, rate=100.0, rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(loose.omega_l, tight.omega_l, rtol=0, atol=1e-5)
    assert len(loose.events) == len(tight.events)
