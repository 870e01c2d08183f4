"""Brute-force sweeps: steady states, classification, transitions, coexistence, executors
(in-process, process pool, a real Dask LocalCluster), interrupt and resume."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from stickslip import InputError, equilibria, periodic_orbit_from_simulation
from stickslip._io import to_jsonable
from stickslip.sweep.chained import SweepOptions, sweep
from stickslip.sweep.executors import DaskExecutor, ProcessExecutor, SerialExecutor
from stickslip.sweep.grid import sweep_map
from stickslip.sweep.steady_state import settle

#: the nominal diagram, long sweeps or whole reports: part of CI, skipped by -m "not slow"
pytestmark = pytest.mark.slow

U_GRID = np.round(np.arange(0.0, 5.0 + 1e-9, 0.05), 10)


@pytest.fixture(scope="module")
def nominal_sweep(nominal):
    return sweep(nominal, U_GRID, direction="both", quiet=True)


def _runs(classes):
    """Classes in order with repeats (and isolated unsettled points) collapsed."""
    out = []
    for c in classes:
        if c != "unsettled" and (not out or out[-1] != c):
            out.append(c)
    return out


def test_steady_states_against_independent_references(nominal):
    rest = settle(nominal, 0.05)
    assert rest.regime == "sticking" and rest.converged
    cycle = settle(nominal, 1.0)
    orbit = periodic_orbit_from_simulation(nominal, 1.0)  # shooting: an independent method
    assert cycle.regime == "stick_slip"
    assert cycle.period == pytest.approx(orbit.period, rel=1e-6)
    assert cycle.omega_l_max == pytest.approx(orbit.omega_l_max, rel=1e-6)
    assert cycle.mean_local_max == pytest.approx(orbit.omega_l_max, rel=1e-6)
    assert cycle.mean_local_min == 0.0  # the stick phases
    assert cycle.stick_fraction == pytest.approx(orbit.stick_duration_lower / orbit.period,
                                                 rel=1e-6)
    # the mean velocity over whole periods equals that of the upper disc (no net twist)
    assert cycle.omega_l_mean == pytest.approx(cycle.omega_u_mean, rel=1e-8)
    eq = settle(nominal, 4.5)
    assert eq.regime == "equilibrium"
    # settled to atol = 1e-7 rad/s^2, i.e. about 1e-6 rad/s (atol / |Re lambda|)
    assert eq.omega_l_mean == pytest.approx(equilibria(nominal, 4.5).points[0].omega, rel=2e-6)
    assert math.isnan(eq.mean_local_max) and math.isnan(eq.period)


def _regimes(result, direction):
    """Regimes crossed in the sweep's direction, from its refined transitions (which also
    find regimes narrower than the grid step), with passages through unsettled points
    collapsed."""
    trans = sorted((t for t in result.transitions if t.direction == direction),
                   key=lambda t: t.value, reverse=direction == "down")
    first = (result.select(direction)[0].state.regime)
    return _runs([first] + [t.to_class for t in trans])


def test_nominal_sweep_regimes_in_order(nominal_sweep):
    """Paper, sections 4.1 and 5: sticking at low u, then (after a narrow window of slow stable
    equilibria between A and B) stick-slip only, coexistence of stable equilibria (down) and
    stick-slip (up), and constant velocity at high u."""
    assert _regimes(nominal_sweep, "up") == ["sticking", "equilibrium", "stick_slip",
                                             "equilibrium"]
    assert _regimes(nominal_sweep, "down") == ["equilibrium", "stick_slip", "equilibrium",
                                               "sticking"]
    up = [p.state.regime for p in nominal_sweep.select("up")]
    assert _runs(up) == ["sticking", "stick_slip", "equilibrium"]  # on the 0.05 V grid
    assert all(p.state.converged for p in nominal_sweep.points)
    assert len(nominal_sweep.coexistence) == 1
    co = nominal_sweep.coexistence[0]
    assert (co["up"], co["down"]) == ("stick_slip", "equilibrium")


def test_sweep_agrees_with_continuation(nominal, nominal_sweep, diagram):
    """The fold E and the coexistence range [C, E] against the continuation diagram, to within
    the sweep's voltage step (here they agree to ~1e-3 V, the refinement width)."""
    co = nominal_sweep.coexistence[0]
    c, e, a = diagram.point("C"), diagram.point("E"), diagram.point("A")
    assert abs(co["low"] - c.u) < 0.05 and abs(co["high"] - e.u) < 0.05
    assert abs(co["low"] - c.u) < 2e-3 and abs(co["high"] - e.u) < 2e-3
    up_e = [t for t in nominal_sweep.transitions if t.direction == "up"
            and (t.from_class, t.to_class) == ("stick_slip", "equilibrium")]
    assert len(up_e) == 1 and abs(up_e[0].value - e.u) < 2e-3
    stick = [t for t in nominal_sweep.transitions if t.from_class == "sticking"]
    assert stick and abs(stick[0].value - a.u) < 2e-3
    # consistent with equilibrium stability: stable equilibria wherever the sweeps settle on one
    for p in nominal_sweep.points:
        if p.state.regime == "equilibrium" and p.value > 0.2:
            assert equilibria(nominal, p.value).points[0].stable


def test_statistics_match_the_diagram(nominal_sweep, diagram):
    branch = diagram.cycles[0]
    for p in nominal_sweep.select("up"):
        if p.state.regime == "stick_slip" and 0.5 < p.value < 3.5:
            near = min((o for o in branch.orbits if o.stable and o.sticks),
                       key=lambda o: abs(o.u - p.value))
            if abs(near.u - p.value) < 0.03:
                assert p.state.mean_local_max == pytest.approx(near.omega_l_max, rel=0.05)


def test_process_pool_and_dask_equal_in_process_bit_for_bit(nominal):
    grid = np.round(np.arange(1.5, 4.2, 0.1), 10)
    ref = sweep(nominal, grid, direction="both", quiet=True, executor=SerialExecutor())
    text = json.dumps(to_jsonable(ref.to_dict()["points"]))
    trans = json.dumps(to_jsonable(ref.to_dict()["transitions"]))
    for make in (lambda: ProcessExecutor(2), lambda: DaskExecutor("local", 2)):
        executor = make()
        try:
            other = sweep(nominal, grid, direction="both", quiet=True, executor=executor)
        finally:
            executor.close()
        assert json.dumps(to_jsonable(other.to_dict()["points"])) == text
        assert json.dumps(to_jsonable(other.to_dict()["transitions"])) == trans


class _Interrupting(SerialExecutor):
    """Raises KeyboardInterrupt (like Ctrl-C) at the n-th submitted run."""

    def __init__(self, n):
        self.left = n

    def submit(self, func, arg):
        self.left -= 1
        if self.left < 0:
            raise KeyboardInterrupt
        return super().submit(func, arg)


def test_interrupt_and_resume_recomputes_nothing(tmp_path, nominal):
    grid = np.round(np.arange(0.1, 4.5, 0.2), 10)
    full = sweep(nominal, grid, direction="both", quiet=True)
    store = tmp_path / "s.store.jsonl"
    with pytest.raises(KeyboardInterrupt):
        sweep(nominal, grid, direction="both", quiet=True, store_path=store,
              executor=_Interrupting(30))
    finished = len(store.read_text().splitlines()) - 1  # after the header
    assert finished >= 25
    with store.open("a") as handle:  # and a line cut off by a hard kill
        handle.write('{"key": "up/9", "res')
    resumed = sweep(nominal, grid, direction="both", quiet=True, store_path=store, resume=True)
    assert resumed.counters["reused"] == finished
    assert resumed.counters["computed"] == full.counters["computed"] - finished
    assert json.dumps(to_jsonable(resumed.to_dict()["points"])) == json.dumps(
        to_jsonable(full.to_dict()["points"]))
    assert json.dumps(to_jsonable(resumed.to_dict()["transitions"])) == json.dumps(
        to_jsonable(full.to_dict()["transitions"]))
    again = sweep(nominal, grid, direction="both", quiet=True, store_path=store, resume=True)
    assert again.counters["computed"] == 0


def test_resume_refuses_a_store_of_another_sweep(tmp_path, nominal):
    store = tmp_path / "s.store.jsonl"
    sweep(nominal, [1.0, 2.0], quiet=True, store_path=store)
    with pytest.raises(InputError, match="different sweep"):
        sweep(nominal, [1.0, 2.5], quiet=True, store_path=store, resume=True)


def test_fixed_starts_map_coexisting_attractors(nominal):
    u = 2.5
    eq = equilibria(nominal, u).points[0]
    result = sweep(nominal, [2.0, 2.5, 3.0], mode="fixed",
                   initial_states=[(0.0, 0.0, 0.0), tuple(eq.x + [0.0, 0.0, 1e-3])],
                   options=SweepOptions(refine_tol=0), quiet=True)
    from_rest = [p.state.regime for p in result.points if p.start == 0]
    near_eq = [p.state.regime for p in result.points if p.start == 1]
    assert from_rest == ["stick_slip"] * 3
    assert near_eq == ["equilibrium"] * 3


def test_parameter_sweep_and_map_follow_the_viscous_trend(nominal):
    """Paper 4.2.3: lower viscous friction gives E at higher u. A map over (u, b_l) and a 1-D
    sweep of b_l at fixed u (whose transition must sit between the rows that bracket it)."""
    values = [0.008, 0.0105, 0.015, 0.02]
    m = sweep_map(nominal, np.round(np.arange(1.0, 5.01, 0.25), 10), "b_l", values,
                  quiet=True)
    e_of = {}
    for value, t in m.transitions:
        if (t.from_class, t.to_class) == ("stick_slip", "equilibrium"):
            e_of[value] = t.value
    es = [e_of.get(v, math.inf) for v in values]
    assert all(a > b for a, b in zip(es[:-1], es[1:], strict=True))  # E falls as b_l grows
    one = sweep(nominal, np.linspace(0.0105, 0.02, 6), parameter="b_l", u=3.0, quiet=True)
    trans = [t for t in one.transitions if (t.from_class, t.to_class) == ("stick_slip",
                                                                           "equilibrium")]
    assert len(trans) == 1
    b_star = trans[0].value
    assert e_of[0.0105] > 3.0 > e_of[0.02] and 0.0105 < b_star < 0.02


@pytest.mark.parametrize("kwargs,match", [
    (dict(values=[2.0, 1.0]), "increase strictly"),
    (dict(values=[1.0, math.nan]), "finite"),
    (dict(values=[1.0], direction="sideways"), "direction"),
    (dict(values=[0.01, 0.02], parameter="b_x", u=1.0), "neither"),
    (dict(values=[0.01, 0.02], parameter="b_l"), "fixed"),
    (dict(values=[-0.01, 0.02], parameter="b_l", u=1.0), "b_l"),
])
def test_bad_sweep_input(nominal, kwargs, match):
    values = kwargs.pop("values")
    with pytest.raises(InputError, match=match):
        sweep(nominal, values, quiet=True, **kwargs)
