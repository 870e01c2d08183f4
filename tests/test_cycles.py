"""Limit cycles: monodromy with saltation, Floquet multipliers, shooting, continuation and
the nominal bifurcation diagram (the paper's Figure 7)."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import (
    Flow,
    SolverOptions,
    find_periodic_orbit,
    periodic_orbit_from_simulation,
    simulate,
)

#: the nominal diagram, long sweeps or whole reports: part of CI, skipped by -m "not slow"
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cycle_branch(diagram):
    assert len(diagram.cycles) == 1
    return diagram.cycles[0]


def _orbit_near(branch, u, *, sticks, stable=None):
    candidates = [o for o in branch.orbits if o.sticks == sticks
                  and (stable is None or o.stable == stable)]
    return min(candidates, key=lambda o: abs(o.u - u))


def _fd_monodromy(params, orbit, h=1e-6):
    flow = Flow(params, orbit.u, SolverOptions(rtol=1e-12, atol=1e-14))
    cols = []
    for j in range(3):
        dx = np.zeros(3)
        dx[j] = h * max(1.0, abs(orbit.x0[j]))
        plus = flow.evolve(orbit.x0 + dx, orbit.period).x
        minus = flow.evolve(orbit.x0 - dx, orbit.period).x
        cols.append((plus - minus) / (2 * dx[j]))
    return np.column_stack(cols), flow.evolve_with_monodromy(orbit.x0, orbit.period).monodromy


@pytest.mark.parametrize("u,sticks", [(1.0, True), (3.0, True), (2.5, False), (0.1848, False)])
def test_monodromy_matches_finite_differences(nominal, cycle_branch, u, sticks):
    """Variational equations with saltation jumps vs central differences of the flow, on
    orbits with stick phases (stick-slip branch) and without (branches from B and C)."""
    orbit = _orbit_near(cycle_branch, u, sticks=sticks)
    assert orbit.sticks == sticks
    fd, monodromy = _fd_monodromy(nominal, orbit)
    scale = np.max(np.abs(monodromy))
    np.testing.assert_allclose(monodromy, fd, rtol=0, atol=1e-6 * scale)


def test_stick_slip_orbits_have_an_exactly_zero_multiplier(cycle_branch):
    for orbit in cycle_branch.orbits:
        if orbit.sticks:
            assert np.min(np.abs(orbit.multipliers)) < 1e-12
        assert orbit.trivial_error < 1e-6  # the trivial multiplier 1, on every orbit


def test_newton_converges_quadratically(nominal):
    exact = periodic_orbit_from_simulation(nominal, 1.2)
    guess = exact.x0 + np.array([2e-3, -1e-3, 3e-3])
    orbit = find_periodic_orbit(nominal, 1.2, guess, exact.period * 1.001)
    history = np.array(orbit.residual_history)
    assert orbit.residual < 1e-9 and history.size >= 3
    # each residual at most a constant times the square of the previous one
    ratios = history[1:] / history[:-1] ** 2
    assert np.all(ratios[history[1:] > 1e-11] < 1e3), history
    np.testing.assert_allclose(orbit.x0, exact.x0, atol=1e-8)


def test_paper_special_points(diagram):
    """Paper, section 4.1 and Figure 7: A (sticking threshold), B and C (subcritical Hopf),
    D and E (discontinuous folds of the cycle branch)."""
    labels = {sp.label: sp for sp in diagram.special_points}
    assert ["A", "D", "B", "C", "E"] == [sp.label for sp in diagram.special_points]
    assert labels["B"].info["criticality"] == labels["C"].info["criticality"] == "subcritical"
    d, e = labels["D"], labels["E"]
    assert d.kind == e.kind == "discontinuous_fold"
    assert labels["A"].u < d.u < labels["B"].u  # D just below the first Hopf point
    assert labels["C"].u < e.u  # coexistence of stable equilibria and stick-slip on [C, E]
    assert d.stability_change == "unstable -> stable"
    assert e.stability_change == "stable -> unstable"
    # between D and E the branch consists of stable stick-slip cycles
    branch = diagram.cycles[0]
    inside = [o for o in branch.orbits if d.u + 1e-3 < o.u < e.u - 1e-3 and o.sticks]
    assert inside and all(o.stable for o in inside)


def test_stable_orbits_persist_in_long_simulations(nominal, cycle_branch):
    """Started on a stable orbit, a long simulation stays on it: maxima, minima and period
    agree to 1e-6."""
    for u in (0.3, 1.0, 2.0, 3.5):
        orbit = _orbit_near(cycle_branch, u, sticks=True, stable=True)
        flow = Flow(nominal, orbit.u, SolverOptions(rtol=1e-11, atol=1e-13))
        run = flow.evolve(orbit.x0, 30 * orbit.period, record_extrema=True)
        lower_max = (run.extrema_info[:, 0] == 1) & (run.extrema_info[:, 1] == 1)
        maxima = run.extrema_values[lower_max]
        times = run.extrema_times[lower_max]
        assert maxima.size >= 28
        np.testing.assert_allclose(maxima, orbit.omega_l_max, rtol=1e-6)
        np.testing.assert_allclose(np.diff(times), orbit.period, rtol=1e-6)
        assert np.all(np.abs(run.x - orbit.x0) < 1e-6 * (1 + np.abs(orbit.x0)))


def test_unstable_orbits_repel_at_the_rate_of_the_leading_multiplier(nominal, cycle_branch):
    """A small perturbation along the leading Floquet eigenvector grows by |mu| per period
    (from the second period on: the first also projects out the phase along the orbit)."""
    orbit = _orbit_near(cycle_branch, 2.5, sticks=False, stable=False)
    flow = Flow(nominal, orbit.u, SolverOptions(rtol=1e-12, atol=1e-14))
    monodromy = flow.evolve_with_monodromy(orbit.x0, orbit.period).monodromy
    vals, vecs = np.linalg.eig(monodromy)
    lead = int(np.argmax(np.abs(vals)))
    mu = float(vals[lead].real)
    assert mu > 1.5
    v = vecs[:, lead].real
    x = orbit.x0 + 1e-8 * v / np.linalg.norm(v)
    growth = []
    for _ in range(4):
        x_next = flow.evolve(x, orbit.period).x
        growth.append(np.linalg.norm(x_next - orbit.x0) / np.linalg.norm(x - orbit.x0))
        x = x_next
    np.testing.assert_allclose(growth[1:], mu, rtol=0.01)


def test_fold_e_and_coexistence_by_brute_force_simulation(nominal, diagram):
    """Brute force: just below E the stick-slip cycle persists, just above it the motion
    settles on the (stable) equilibrium; between C and E both attractors coexist."""
    e = diagram.point("E")
    c = diagram.point("C")
    branch = diagram.cycles[0]
    below = _orbit_near(branch, e.u - 0.01, sticks=True, stable=True)
    traj = simulate(nominal, below.u, 400.0, x0=below.x0)
    assert np.any(traj.mode_l[traj.t > 300] == 0)  # still stick-slip
    traj = simulate(nominal, e.u + 0.01, 600.0, x0=below.x0)
    late = traj.omega_l[traj.t > 500]
    assert np.ptp(late) < 1e-4 and np.all(traj.mode_l[traj.t > 500] == 1)  # equilibrium
    u_mid = 0.5 * (c.u + e.u)
    from_rest = simulate(nominal, u_mid, 300.0)
    assert np.any(from_rest.mode_l[from_rest.t > 200] == 0)  # stick-slip from rest
    eq = [p for p in diagram.equilibria.u if abs(p - u_mid) < 0.02]
    assert eq
    from stickslip import equilibria

    point = equilibria(nominal, u_mid).points[0]
    near_eq = simulate(nominal, u_mid, 300.0, x0=point.x + np.array([0.01, 0.0, 0.01]))
    assert np.max(np.abs(near_eq.omega_l[near_eq.t > 200] - point.omega)) < 1e-3


def test_diagram_json(tmp_path, diagram):
    import json

    path = tmp_path / "diagram.json"
    diagram.to_json(path)
    data = json.loads(path.read_text())
    kinds = [b["kind"] for b in data["branches"]]
    assert kinds[0] == "equilibrium" and "cycle" in kinds
    cycle = data["branches"][kinds.index("cycle")]
    assert {"u", "period", "omega_l_min", "omega_l_max", "sticks", "stick_duration",
            "multipliers", "stable"} <= set(cycle["points"][0])
    assert {"hopf", "discontinuous_fold", "sticking_threshold"} <= {
        sp["kind"] for sp in data["special_points"]}
    for sp in data["special_points"]:
        assert {"kind", "u", "omega_l"} <= set(sp)


@pytest.mark.parametrize("rtol", [1e-5, 1e-7, 1e-9])
def test_grazing_dips_inside_a_step_are_not_missed(nominal, diagram, rtol):
    """Near E the orbit touches omega_l = 0 tangentially; with long steps the dip below zero
    can lie inside one step with both ends positive. The event must still be found: the lower
    disc never moves backwards in slip+ (omega_l >= 0 at every sample, > 0 in slip+)."""
    e = diagram.point("E")
    branch = diagram.cycles[0]
    grazing = min(branch.orbits, key=lambda o: abs(o.u - e.u) + abs(o.omega_l_max - e.omega_l))
    for du in (-2e-3, -2e-4, 0.0, 2e-4):
        traj = simulate(nominal, e.u + du, 60.0, x0=grazing.x0, rtol=rtol, atol=rtol * 1e-2,
                        rate=2000)
        assert np.all(traj.omega_l >= 0.0)
        assert np.all(traj.omega_l[traj.mode_l == 1] > 0.0)
