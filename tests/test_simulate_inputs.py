"""Input signals (constant, zero-order hold, callable), argument validation, failures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stickslip import InputError, IntegrationError, simulate


def test_zoh_step_breaks_the_upper_disc_free_exactly_at_the_step(nominal):
    # 0.05 V holds the upper disc (k_m u < T_su + dT_su); 1.0 V at t = 5 s breaks it free
    traj = simulate(nominal, ([0.0, 5.0], [0.05, 1.0]), 10.0)
    first = traj.events[0]
    assert (first.time, first.disc, first.from_mode, first.to_mode) == (
        5.0, "upper", "stick", "slip+")
    assert np.all(traj.omega_u[traj.t <= 5.0] == 0.0)
    assert np.all(traj.u[traj.t < 5.0] == 0.05) and np.all(traj.u[traj.t >= 5.0] == 1.0)


def test_zoh_samples_as_array(nominal):
    a = simulate(nominal, np.array([[0.0, 0.5], [3.0, 1.2]]), 8.0)
    b = simulate(nominal, ([0.0, 3.0], [0.5, 1.2]), 8.0)
    np.testing.assert_array_equal(a.states, b.states)


def test_callable_runs_the_same_algorithm(nominal):
    compiled = simulate(nominal, 1.0, 30.0)
    python = simulate(nominal, lambda t: 1.0, 30.0)
    np.testing.assert_array_equal(compiled.states, python.states)
    assert compiled.counters == python.counters


def test_callable_close_to_zoh_for_a_step(nominal):
    zoh = simulate(nominal, ([0.0, 2.0], [0.8, 1.0]), 20.0, rtol=1e-10, atol=1e-12)
    python = simulate(nominal, lambda t: 0.8 if t < 2.0 else 1.0, 20.0, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(python.states, zoh.states, atol=1e-6)


@pytest.mark.parametrize("kwargs,match", [
    (dict(u=math.nan), "finite"),
    (dict(t_end=-1.0), "greater than t0"),
    (dict(t_end=math.inf), "finite"),
    (dict(x0=(0.0, 1.0)), "three numbers"),
    (dict(x0=(0.0, math.nan, 0.0)), "finite"),
    (dict(rate=0.0), "rate"),
    (dict(method="rk4"), "method"),
    (dict(method="switch", eps=0.0), "eps"),
    (dict(rtol=0.0), "rtol"),
    (dict(atol=-1.0), "atol"),
    (dict(u=([0.0, 0.0], [1.0, 2.0])), "increase strictly"),
    (dict(u=([1.0, 2.0], [1.0, 2.0])), "after the simulation start"),
    (dict(u=([0.0, 1.0], [1.0, math.nan])), "not finite"),
    (dict(u=lambda t: math.nan), "returned nan"),
    (dict(u="1 V"), "input u must be"),
])
def test_bad_arguments_raise_input_error(nominal, kwargs, match):
    args = dict(u=1.0, t_end=5.0)
    args.update(kwargs)
    u = args.pop("u")
    t_end = args.pop("t_end")
    with pytest.raises(InputError, match=match):
        simulate(nominal, u, t_end, **args)


def test_step_limit_raises_or_returns_partial(nominal):
    with pytest.raises(IntegrationError, match="maximum number of steps") as info:
        simulate(nominal, 1.0, 100.0, max_steps=50)
    assert info.value.status == 1 and info.value.t < 100.0
    partial = simulate(nominal, 1.0, 100.0, max_steps=50, raise_on_failure=False)
    assert not partial.success and partial.status == 1
    assert partial.t_final < 100.0 and partial.t[-1] <= partial.t_final


# -- a normal force that varies in time (issue 16) ------------------------------------------
def test_time_varying_normal_force_equals_piecewise_runs():
    """A step of the bit's weight at t = 50 s equals two runs with the two constant weights,
    the second started from the first's final state (independent: no signal at all)."""
    import numpy as np

    import stickslip as ss
    from stickslip.rig import Rig

    rig = Rig.builtin("oilwell-4dof")
    same = ss.simulate(rig, 10_000.0, 60.0, normal_force={"bit": 97_347.0})
    plain = ss.simulate(rig, 10_000.0, 60.0)
    assert np.array_equal(same.speeds, plain.speeds)
    stepped = ss.simulate(rig, 10_000.0, 100.0,
                          normal_force={"bit": ([0.0, 50.0], [97_347.0, 80_000.0])})
    first = ss.simulate(rig, 10_000.0, 50.0)
    second = ss.simulate(rig.replace_path("bit.normal_force", 80_000.0), 10_000.0, 100.0,
                         t0=50.0, x0=first.x_final)
    assert np.max(np.abs(stepped.x_final - second.x_final)) < 1e-8
    assert len(stepped.events) == len(first.events) + len(second.events)


def test_time_varying_normal_force_bad_input_is_one_line():
    import pytest

    import stickslip as ss
    from stickslip.errors import InputError
    from stickslip.rig import Rig

    rig = Rig.builtin("oilwell-4dof")
    cases = [({"bit": ([0.0, 5.0], [97_347.0, -1.0])}, "must be > 0 N"),
             ({"pipe": 1.0}, "no friction element"),
             ({"drill": 1.0}, "no inertia 'drill'"),
             ({"bit": ([1.0, 5.0], [9e4, 9e4])}, "after the simulation start")]
    for forces, message in cases:
        with pytest.raises(InputError, match=message) as exc:
            ss.simulate(rig, 10_000.0, 10.0, normal_force=forces)
        assert "\n" not in str(exc.value)
    with pytest.raises(InputError, match="callable"):
        ss.simulate(rig, lambda t: 1e4, 10.0, normal_force={"bit": 9e4})
