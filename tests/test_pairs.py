"""The two Runge-Kutta pairs of the integrator (issue 31): Dormand-Prince 5(4) and 8(5,3).

References: closed-form solutions (a linear two-state wind-up solved by the matrix
exponential, the paper's rest-to-rest event times), the orders of the pairs (the global error
of a smooth run against the tolerance), scipy's DOP853 (an independent implementation of the
8th-order pair) for the same step, and the choice rule of ``pair="auto"``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from stickslip import InputError, Parameters, SolverOptions, simulate
from stickslip.friction import TabulatedFriction
from stickslip.model import CompiledModel
from stickslip.rig import Rig
from stickslip.simulation.options import DP8_RTOL, choose_pair
from stickslip.system import as_rig
from stickslip.vocabulary import PAIR_CODES, Pair

P = Parameters.nominal()


def test_the_pair_codes_are_the_kernels():
    from stickslip import _codes

    assert PAIR_CODES == {"dp5": _codes.PAIR_DP5, "dp8": _codes.PAIR_DP8}
    assert {p.value for p in Pair} == {"auto", "dp5", "dp8"}


def test_auto_takes_the_8th_order_at_tight_tolerances_on_smooth_rigs():
    assert choose_pair("auto", DP8_RTOL, True) == "dp8"
    assert choose_pair("auto", 1e-8, True) == "dp5"
    assert choose_pair("auto", 1e-12, False) == "dp5"  # a tabulated law loses the order
    assert choose_pair("dp8", 1e-3, False) == "dp8"  # the user's choice stands
    assert CompiledModel.of(as_rig(P)).smooth
    law = TabulatedFriction((0.0, 1.0, 2.0), (0.3, 0.2, 0.25), static=0.3)
    assert not CompiledModel.of(as_rig(P.replace(lower_law=law))).smooth
    with pytest.raises(InputError, match="pair = 'rk4' must be one of auto, dp5, dp8"):
        SolverOptions(pair="rk4")


def _wind_up(t):
    """The paper's set-up at u = 0.12 V from rest: the upper disc slips, the lower holds;
    (alpha, omega_u) by the matrix exponential of the linear dynamics (see
    test_simulate_closed_form)."""
    u = 0.12
    a_star = (P.T_su + P.dT_su - P.k_m * u) / P.k_theta
    a = np.array([[0.0, -1.0], [P.k_theta / P.J_u, -(P.b_u + P.db_u) / P.J_u]])
    z = np.array([expm(a * s) @ np.array([-a_star, 0.0]) for s in np.atleast_1d(t)])
    return z[:, 0] + a_star, z[:, 1]


@pytest.mark.parametrize("pair, order", [("dp5", 5), ("dp8", 8)])
def test_the_error_follows_the_tolerance_with_the_pairs_order(pair, order):
    """A smooth run (the wind-up over 5 s, one slip mode) at rtol 1e-6, 1e-8, 1e-10: the
    error of the final state against the matrix exponential falls with the tolerance and
    stays within 100 times it at every level (tolerance proportionality); the 8th-order pair
    takes fewer than half the 5th-order pair's steps at the tight end (its reason to exist).
    Catches a wrong coefficient (the order drops: the error stalls or the steps explode)."""
    errors, steps = [], []
    for rtol in (1e-6, 1e-8, 1e-10):
        traj = simulate(P, 0.12, 5.0, options=SolverOptions(rtol=rtol, atol=rtol * 1e-3,
                                                            pair=pair))
        alpha, omega = _wind_up(5.0)
        err = max(abs(traj.alpha[-1] - alpha[0]), abs(traj.omega_u[-1] - omega[0]))
        errors.append(err)
        steps.append(traj.counters["steps"])
        assert err < 100 * rtol, (pair, rtol, err)
    assert errors[0] > errors[1] > errors[2]
    if order == 8:
        dp5 = simulate(P, 0.12, 5.0, options=SolverOptions(rtol=1e-10, atol=1e-13,
                                                           pair="dp5"))
        assert steps[-1] < 0.5 * dp5.counters["steps"]


def test_the_8th_order_step_is_scipys_dop853_step():
    """One step of the kernel's DP8 tableau on y' = lambda y equals scipy's DOP853 step (an
    independent implementation of the same pair) to rounding, and its dense output at three
    fractions too (the order-7 continuous extension)."""
    from scipy.integrate import DOP853

    from stickslip._compiled import rk

    lam, h = -0.7, 0.8
    k = np.zeros(16)
    k[0] = lam
    for s in range(1, 16):
        k[s] = lam * (1.0 + h * sum(rk._A8[s, j] * k[j] for j in range(s)))
    y_new = 1.0 + h * sum(rk._A8[12, j] * k[j] for j in range(12))
    solver = DOP853(lambda t, y: lam * y, 0.0, np.array([1.0]), 10.0, first_step=h,
                    max_step=h, rtol=1e-3, atol=1e-3)
    solver.step()
    assert solver.t == h and y_new == pytest.approx(solver.y[0], rel=1e-15)
    dy = y_new - 1.0
    bspl = h * k[0] - dy
    rc = [1.0, dy, bspl, dy - h * k[12] - bspl] + [h * float(rk._D8[r] @ k) for r in range(4)]
    dense = solver.dense_output()
    for theta in (0.25, 0.5, 0.75):
        acc = rc[7]
        for m in range(6, -1, -1):
            acc = rc[m] + (theta if m % 2 == 0 else 1.0 - theta) * acc
        assert acc == pytest.approx(dense(theta * h)[0], rel=1e-14)


def test_the_8th_order_samples_hold_the_tolerance_where_the_step_is_stiff_limited():
    """During the slow wind-up the upper disc's viscous damping is a fast mode (-5.04 1/s)
    the steps outgrow: DOP853's order-7 interpolant then errs by 1e-8 in its direction while
    the steps' ends are exact (measured, also with scipy). The dense output's defect check
    rejects such steps: the samples are within the tolerance's reach (1e-11 against 1e-10),
    as the 5th-order pair's are."""
    for pair in ("dp5", "dp8"):
        traj = simulate(P, 0.12, 100.0, rate=10, options=SolverOptions(rtol=1e-11,
                                                                       atol=1e-13, pair=pair))
        alpha, omega = _wind_up(traj.t)
        assert np.max(np.abs(traj.alpha - alpha)) < 1e-10, pair
        assert np.max(np.abs(traj.omega_u - omega)) < 1e-10, pair


@pytest.mark.parametrize("rig_name, u, t_end", [("paper", 1.0, 60.0),
                                                ("oilwell-4dof", 10000.0, 60.0)])
def test_both_pairs_give_the_same_events_and_states(rig_name, u, t_end):
    """Stick-slip with located events on both pairs at rtol 1e-10: the same mode changes,
    their times within 1e-7 s, the final states within 1e-6 (each is within ~1e-8 of the
    exact solution; the events sharpen the comparison), and the 8th-order pair in a third
    of the steps or fewer."""
    rig = Rig.builtin(rig_name)
    runs = {pair: simulate(rig, u, t_end, options=SolverOptions(rtol=1e-10, atol=1e-13,
                                                                pair=pair))
            for pair in ("dp5", "dp8")}
    a, b = runs["dp5"], runs["dp8"]
    assert [(e.disc, e.from_mode, e.to_mode) for e in a.events] == \
        [(e.disc, e.from_mode, e.to_mode) for e in b.events]
    assert len(a.events) > 5
    np.testing.assert_allclose([e.time for e in a.events], [e.time for e in b.events],
                               rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.x_final, b.x_final, rtol=0, atol=1e-6)
    assert b.counters["steps"] < a.counters["steps"] / 3


def test_a_step_rejected_across_a_mode_change_ends_on_the_event():
    """A trial step across the kink of a friction branch at zero speed is rejected by the
    error estimate; the integrator then ends the step on the crossing (event_step from the
    trial's guards) instead of creeping towards it. The paper's stick-slip at rtol 1e-10:
    event times equal a tight reference (rtol 1e-13) to 1e-9 s with either pair, and the
    8th-order pair rejects fewer than a third of its steps."""
    ref = simulate(P, 1.0, 40.0, options=SolverOptions(rtol=1e-13, atol=1e-15, pair="dp5"))
    for pair in ("dp5", "dp8"):
        traj = simulate(P, 1.0, 40.0, options=SolverOptions(rtol=1e-10, atol=1e-13,
                                                            pair=pair))
        np.testing.assert_allclose([e.time for e in traj.events],
                                   [e.time for e in ref.events], rtol=0, atol=1e-9)
        c = traj.counters
        assert c["rejected"] < c["steps"] / 3, (pair, c)
