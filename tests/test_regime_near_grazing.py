"""The regime of a steady cycle near grazing: stick-slip if and only if the disc rests for a
positive time, however close to zero its speed comes.

The rig: the low-velocity study's member with positive damping at very low speed (B is a
supercritical Hopf point at 0.190839 V); its stable cycles without stick grow until they graze
omega_l = 0 at G1, 0.194312 V (the continuation diagram). Just below G1 the minimum speed is
1e-3 and 2e-4 rad/s with no stick at all; just above, the disc sticks for 6 % of the period. The
most likely wrong implementation, a speed threshold (any cycle reaching below 1e-3 rad/s called
stick-slip), calls the cycle at 0.19429 V (minimum 2.3e-4 rad/s) stick-slip (checked by
planting it in ``sweep/steady_state.py``: this test fails, ``test_sweep.py`` passes).
"""

from __future__ import annotations

import pytest

from stickslip import Parameters
from stickslip.studies.friction_families import study_family
from stickslip.sweep.steady_state import settle

MEMBER = study_family(Parameters.nominal(), "low-velocity")[1].params


@pytest.mark.parametrize("u, regime", [(0.19421, "cycle"), (0.19429, "cycle"),
                                       (0.1950, "stick_slip")])
def test_regime_follows_the_stick_time_not_the_speed(u, regime):
    state = settle(MEMBER, u)
    assert state.converged and state.regime == regime
    assert (state.regime == "stick_slip") == (state.stick_fraction > 0)
    if regime == "cycle":
        # a genuine near-grazing cycle: it comes within 1.1e-3 rad/s of zero, never to it
        assert 0.0 < state.omega_l_min < 1.1e-3 and state.stick_fraction == 0.0
    else:
        assert state.omega_l_min == 0.0 and 0.03 < state.stick_fraction < 0.1
