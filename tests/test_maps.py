"""Stability maps: two-parameter curves of special points, regions, the brute-force check.

The reference map is the input voltage 0-8 V against the lower-disc friction scale 0.6-1.4
(Table 1 otherwise). A scale s of the paper's Stribeck law equals the law with T_sl, T_cl and
b_l multiplied by s (the law is linear in the three), which gives the independent references
below: diagrams and the closed-form Hopf condition of plain :class:`Parameters`, without the
rig's scale path.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from helpers import chain_jacobian_by_hand, paper_routh_hurwitz_margin
from stickslip import Parameters
from stickslip.analysis.continuation import correct
from stickslip.analysis.diagram import bifurcation_diagram
from stickslip.cli import main
from stickslip.errors import InputError
from stickslip.maps.assemble import MapOptions, stability_map
from stickslip.maps.curves import FAMILIES, follow_curve, seed_problem
from stickslip.maps.plane import ParameterPlane
from stickslip.maps.regions import region_name
from stickslip.system import as_rig

P = Parameters.nominal()
X, X_RANGE, Y, Y_RANGE = "u", (0.0, 8.0), "lower.friction.scale", (0.6, 1.4)


def scaled(s: float) -> Parameters:
    """Table 1 with the lower friction law scaled by s, written in Table 1's own numbers."""
    return P.replace(T_sl=s * P.T_sl, T_cl=s * P.T_cl, b_l=s * P.b_l)


@pytest.fixture(scope="module")
def reference_map():
    return stability_map(P, X, X_RANGE, Y, Y_RANGE, quiet=True)


def test_reference_map_has_the_papers_curves(reference_map):
    kinds = {c.label: c.kind for c in reference_map.curves}
    assert kinds == {"A": "sticking_threshold", "B": "hopf", "C": "hopf",
                     "D": "discontinuous_fold", "E": "discontinuous_fold"}
    for curve in reference_map.curves:
        # every curve crosses the map from the bottom edge to the top edge
        assert [e.reason.value for e in curve.ends] == ["left_range", "left_range"]
        assert sorted(e.y for e in curve.ends) == pytest.approx(list(Y_RANGE), abs=1e-9)
        assert len(curve.points) >= 10


@pytest.mark.parametrize("k", [3, 9])
def test_curve_points_match_independent_one_parameter_diagrams(reference_map, k):
    """Provenance: one-parameter diagrams in u of Table 1 with T_sl, T_cl, b_l scaled (no
    scale path, no extended systems), at the curves' own ordinates. A map that mislabels
    points or solves a wrong defining condition is off by far more than 1e-6 V."""
    for curve in reference_map.curves:
        point = curve.points[k]
        diagram = bifurcation_diagram(scaled(point["y"]), 0.0, 8.0, quiet=True)
        same = [sp.value for sp in diagram.special_points
                if FAMILIES.get(sp.kind) == FAMILIES[curve.kind]]
        assert same, f"no {curve.kind} in the diagram at scale {point['y']}"
        assert min(abs(v - point["x"]) for v in same) < 1e-6, (curve.label, point)


def test_hopf_curves_satisfy_the_closed_form_hopf_condition(reference_map):
    """Provenance: the paper's Routh-Hurwitz condition a2 a1 - a0 = 0 (its (5)-(6)), solved
    for omega by Brent's method at each point's scale, and u = (T_fu + T_fl)(omega) / k_m
    there: the curve's voltage to 1e-8 V and its velocity to 1e-7 relative."""
    for label in ("B", "C"):
        for point in reference_map.curve(label).points:
            p, w = scaled(point["y"]), point["omega"]
            root = brentq(lambda v, p=p: float(paper_routh_hurwitz_margin(p, np.array([v]))[0]),
                          w * 0.99, w * 1.01, xtol=1e-15)
            torque = p.upper_friction().slip_torque(root) + p.lower_friction().slip_torque(root)
            assert point["x"] == pytest.approx(float(torque) / p.k_m, abs=1e-8)
            assert w == pytest.approx(root, rel=1e-7)
            assert point["criticality"] == "subcritical"  # the paper's B and C


def test_sticking_threshold_curve_is_the_static_capacity():
    """Provenance: u_s = (T_su + dT_su + s T_sl) / k_m, the end of the equilibrium set."""
    m = stability_map(P, X, X_RANGE, Y, Y_RANGE, kinds=("sticking_threshold",),
                      options=MapOptions(seed_rows=1), quiet=True)
    (curve,) = m.curves
    for point in curve.points:
        assert point["x"] == pytest.approx(
            (P.T_su + P.dT_su + point["y"] * P.T_sl) / P.k_m, rel=1e-10)


def test_a_curve_followed_from_either_end_is_the_same_curve():
    """E followed from a seed at scale 1.25 (so it runs down through 0.8) and from a seed at
    0.75 (running up through 1.2): corrected at the same ordinates, both give the same
    voltage to 2e-7 V, the corrector's precision on grazing orbits (the grazing condition is
    solved to 1e-8 of the amplitude, its noise floor), five times tighter than the 1e-6 V the
    map promises."""
    plane = ParameterPlane.of(P, X, X_RANGE, Y, Y_RANGE)
    curves = {}
    for s in (0.75, 1.25):
        system, _, _ = plane.line(s)
        diagram = bifurcation_diagram(system, 0.0, 8.0, quiet=True)
        (e,) = [sp for sp in diagram.special_points if sp.kind == "discontinuous_fold"
                and sp.value > 1.0]
        problem, z0 = seed_problem(plane, diagram, e, s, MapOptions().curves.shooting)
        (curve,) = follow_curve(plane, problem, z0, "E")
        curves[s] = (problem, curve)
    for y in (0.8, 1.2):
        found = []
        for problem, curve in curves.values():
            near = min(curve.points, key=lambda p: abs(p["y"] - y))
            z = np.array([*near["state"], near["x"], y])
            hold = np.zeros(z.size)
            hold[-1] = 1.0
            opts = MapOptions().curves
            from stickslip.analysis.continuation import ContinuationOptions

            z, _, _ = correct(problem, z, z, hold / problem.weights(z)[-1] ** 2, 0.0,
                              ContinuationOptions(tol=opts.tol, weights=problem.weights(z)))
            found.append(z[-2])
        assert found[0] == pytest.approx(found[1], abs=2e-7)


def test_regions_are_named_by_what_is_stable_there(reference_map):
    """At scale 1 the paper's diagram: permanent stick below A, stick-slip only between B and
    C, coexistence between C and E (its Figure 7 and the experiments' hysteresis), the stable
    equilibrium only above E."""
    raster = reference_map.regions
    assert raster.name_at(0.05, 1.0) == "permanent_stick"
    assert raster.name_at(1.0, 1.0) == "stick_slip"
    assert raster.name_at(2.8, 1.0) == "coexistence"
    assert raster.name_at(6.0, 1.0) == "stable_equilibrium"
    names = {r["name"] for r in raster.regions}
    assert names <= {"permanent_stick", "stable_equilibrium", "stick_slip", "coexistence"}


def test_lower_normal_force_moves_the_hopf_points_down_and_shrinks_coexistence(reference_map):
    """The paper's section 5 (12.2 N against 20.5 N): lower normal force, lower Hopf
    voltages; and here the coexistence interval C-E at scale 0.6 is narrower than at 1."""
    def x_at(label, y):
        points = reference_map.curve(label).points
        return min(points, key=lambda p: abs(p["y"] - y))["x"]

    for label in ("B", "C"):
        assert x_at(label, 0.6) < x_at(label, 1.0)
    assert x_at("E", 0.6) - x_at("C", 0.6) < x_at("E", 1.0) - x_at("C", 1.0)


def test_brute_force_grid_agrees_away_from_the_curves():
    """Up/down sweeps on a 40 x 4 grid name every cell that no curve crosses as the curves'
    regions do (a wrong region name or a misplaced curve shows as a disagreement). The
    sweeps step by 0.2 V: steps of 0.67 V throw the stick-slip cycle into the equilibrium's
    basin in the coexistence region, a limit of chained sweeps, not of the map."""
    m = stability_map(P, X, X_RANGE, Y, Y_RANGE, grid=(40, 4),
                      options=MapOptions(seed_rows=1), quiet=True)
    g = m.grid
    assert g.compared >= 120 and g.compared + g.excluded == 160
    assert g.disagree == 0, g.disagreements
    # the grid itself sees all three vibrating/non-vibrating behaviours
    assert {"stick_slip", "coexistence", "stable_equilibrium"} <= {n for row in g.names
                                                                  for n in row}


def test_region_names_cover_the_attractor_sets():
    assert region_name({"rest"}) == "permanent_stick"
    assert region_name({"equilibrium", "stick_slip"}) == "coexistence"
    assert region_name({"rest", "stick_slip"}) == "coexistence"
    assert region_name({"stick_slip"}) == "stick_slip"
    assert region_name({"cycle"}) == "vibration_without_stick"
    assert region_name(set()) == "no_stable_state"


@pytest.mark.parametrize("args, message", [
    (("u", (0, 8), "u", (0, 1)), "must differ"),
    (("u", (0, 8), "input", (0, 1)), "must differ"),
    (("u", (1, 1), Y, Y_RANGE), "not empty"),
    (("u", (0, float("nan")), Y, Y_RANGE), "finite"),
    (("u", (0, 8), "lower.friction.scal", Y_RANGE), "did you mean"),
    (("k_theta", (0.05, 0.1), Y, Y_RANGE), "fixed input"),
])
def test_bad_planes_are_refused(args, message):
    with pytest.raises(InputError, match=message):
        ParameterPlane.of(P, *args)


def test_cli_map_writes_curves_and_regions(tmp_path, capsys):
    out, fig = tmp_path / "m.json", tmp_path / "m.png"
    code = main(["map", "--x", "u", "--x-range", "0", "8", "--y", Y, "--y-range", "0.6",
                 "1.4", "--kinds", "hopf,sticking_threshold", "--seed-rows", "1",
                 "--json", str(out), "--plot", str(fig), "--quiet"])
    assert code == 0
    data = json.loads(out.read_text())
    assert {c["kind"] for c in data["curves"]} == {"hopf", "sticking_threshold"}
    for c in data["curves"]:
        assert {"x", "y"} <= set(c["points"][0]) and len(c["ends"]) == 2
    assert {r["name"] for r in data["regions"]} >= {"permanent_stick", "stable_equilibrium"}
    assert fig.stat().st_size > 10_000


@pytest.mark.parametrize("argv, message", [
    (["--x", "u", "--x-range", "0", "8", "--y", "u", "--y-range", "0", "1"], "must differ"),
    (["--x", "u", "--x-range", "2", "1", "--y", Y, "--y-range", "0.6", "1.4"], "increasing"),
    (["--x", "u", "--x-range", "0", "8", "--y", "nope", "--y-range", "0.6", "1.4"],
     "unknown parameter path"),
    (["--x", "u", "--x-range", "0", "8", "--y", Y, "--y-range", "0.6", "1.4", "--kinds",
      "period_doubling", "--seed-rows", "1"], "no point of kind period_doubling"),
    (["--x", "u", "--x-range", "0", "8", "--y", Y, "--y-range", "0.6", "1.4", "--grid", "1",
      "5"], "--grid"),
])
def test_cli_map_bad_input_is_one_line_and_exit_2(argv, message, capsys, tmp_path):
    out = tmp_path / "m.json"
    code = main(["map", *argv, "--json", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_map_failed_curve_is_exit_1_with_the_rest_written(tmp_path, capsys, monkeypatch):
    from stickslip.errors import ConvergenceError
    from stickslip.maps import assemble as module

    real = module.follow_curve

    def failing(plane, problem, z0, label, **kw):
        if problem.kind == "hopf":
            raise ConvergenceError("planted failure")
        return real(plane, problem, z0, label, **kw)

    monkeypatch.setattr(module, "follow_curve", failing)
    out = tmp_path / "m.json"
    code = main(["map", "--x", "u", "--x-range", "0", "8", "--y", Y, "--y-range", "0.6", "1.4",
                 "--kinds", "hopf,sticking_threshold", "--seed-rows", "1", "--json", str(out),
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 1 and "planted failure" in err
    data = json.loads(out.read_text())
    assert [c["kind"] for c in data["curves"]] == ["sticking_threshold"]
    assert any("planted failure" in f for f in data["failures"])


def test_generalised_hopf_point_where_b_turns_supercritical():
    """The paper's 4.2.1: enough positive damping at very low speed makes B supercritical.
    Along B in (u, low_slope) the first Lyapunov coefficient changes sign at a generalised
    Hopf point; there l1 vanishes (to 1e-6 of its nominal value), B is subcritical below it
    and supercritical above."""
    from stickslip.analysis.hopf import first_lyapunov_coefficient
    from stickslip.rig import Rig
    from stickslip.studies.friction_families import study_family

    member = study_family(P, "low-velocity")[1].params  # low_slope 0.1
    rig = Rig.from_parameters(member)
    m = stability_map(rig, "input", (0.0, 1.0), "lower.friction.low_slope", (0.0, 0.1),
                      kinds=("hopf",), options=MapOptions(seed_rows=1), quiet=True)
    (curve,) = m.curves
    (gh,) = curve.special_points
    assert gh.kind == "generalised_hopf" and 0.0 < gh.y < 0.1
    system, _ = m.plane.at(gh.x, gh.y)
    l1, _ = first_lyapunov_coefficient(system, gh.info["omega"])
    nominal_l1, _ = first_lyapunov_coefficient(as_rig(P), reference_omega_b())
    assert abs(l1) < 1e-6 * abs(nominal_l1)
    for point in curve.points:
        expected = "subcritical" if point["y"] < gh.y else "supercritical"
        if abs(point["y"] - gh.y) > 1e-6:
            assert point["criticality"] == expected


def reference_omega_b() -> float:
    """omega at the nominal B (the slower Hopf point of Table 1)."""
    from stickslip.analysis.hopf import hopf_velocities

    return min(hopf_velocities(as_rig(P), np.geomspace(1e-3, 10, 4001)))


def _oilwell_balance(omega: float, weight: float) -> tuple[float, float]:
    """F(omega) [N m] of oilwell-4dof at weight on bit W and its slope dF/domega, written out
    (docs/rigs.md): table and bit damping 425 + 50, the bit's Stribeck law
    W R (mu_c + (mu_s - mu_c) exp(-gamma_b omega)), R = 0.155575 m, mu_s = 0.8, mu_c = 0.5,
    gamma_b = 0.9 s/rad."""
    friction = weight * 0.155575 * 0.3 * math.exp(-0.9 * omega)
    return (475.0 * omega + weight * 0.155575 * 0.5 + friction,
            475.0 - 0.9 * friction)


def test_map_of_a_field_rig_in_weight_on_bit():
    """The 4-DOF oilwell string over surface torque x weight on bit: its threshold curve is
    the bit's static capacity W R mu_s / G (closed form), and its second Hopf curve ends
    where the equilibrium speed reaches zero, on the sticking threshold (it meets A). Every
    point of the Hopf and fold curves is checked against references independent of the
    defining systems, to their corrector's tolerance (1e-9 of the scaled residual): an
    equilibrium T_m = F(omega) of the closed form (_oilwell_balance); at a Hopf point the
    Jacobian assembled from Newton's law (helpers.chain_jacobian_by_hand) has a pair with
    |Re / Im| below 1e-9; at a fold dF/domega = 0 (to 1e-9 of the sum of its two terms)."""
    from stickslip.rig import Rig

    rig = Rig.load("oilwell-4dof")
    m = stability_map(rig, "input", (5000.0, 20000.0), "bit.normal_force", (5e4, 1.5e5),
                      kinds=("hopf", "sticking_threshold", "fold"),
                      options=MapOptions(seed_rows=1, resolution=120), quiet=True)
    threshold = [c for c in m.curves if c.kind == "sticking_threshold"]
    (a,) = threshold
    bit = rig.inertias[-1]
    for point in a.points:
        capacity = point["y"] * bit.radius * bit.friction.static_interval()[1]
        assert point["x"] == pytest.approx(capacity / rig.drive.gain, rel=1e-9)
    ends = [e for c in m.curves if c.kind == "hopf" for e in c.ends
            if e.reason.value == "lost_point"]
    assert ends and all(e.meets == a.label for e in ends)
    assert sorted(c.kind for c in m.curves) == ["fold", "hopf", "hopf", "sticking_threshold"]
    for curve in (c for c in m.curves if c.kind in ("hopf", "fold")):
        for point in curve.points:
            omega, torque, weight = point["omega"], point["x"], point["y"]
            balance, slope = _oilwell_balance(omega, weight)
            scale = torque + weight * bit.radius * 0.8  # the problem's torque scale
            assert abs(torque - balance) <= 1e-9 * scale, (curve.label, point)
            if curve.kind == "fold":
                assert abs(slope) <= 1e-9 * (475.0 + abs(slope - 475.0)), (curve.label, point)
                continue
            at = rig.replace_path("bit.normal_force", weight)
            vals = np.linalg.eigvals(chain_jacobian_by_hand(at, omega))
            pair = vals[vals.imag > 0]
            lam = pair[np.argmin(np.abs(pair.real))]
            assert abs(lam.real / lam.imag) <= 1e-9, (curve.label, point, lam)
    assert "permanent_stick" in {r["name"] for r in m.regions.regions}


def _low_velocity_rig(low_slope: float):
    """The low-velocity friction family's member of low_slope 0.1 (study_family) with its
    low_slope set: the zoomed map of B in (u, low_slope)."""
    from stickslip.rig import Rig
    from stickslip.studies.friction_families import study_family

    member = study_family(P, "low-velocity")[1].params
    return Rig.from_parameters(member).replace_path("lower.friction.low_slope", low_slope)


ZOOM = ("input", (0.17, 0.20), "lower.friction.low_slope", (0.0, 0.008))


def test_fold_of_cycles_joins_the_generalised_hopf_and_the_grazing_fold():
    """Zoomed on B in (u, low_slope): past the generalised Hopf point the small cycles born
    at B are stable and fold back (a smooth fold of cycles, F1, found by the diagram at
    low_slope 0.002); the F1 curve runs from the generalised Hopf point (where its cycles
    shrink to zero) to the point where it meets the grazing (a grazing fold), beyond which
    the D curve is a plain grazing. Every seed point is followed and nothing fails (a
    spurious seed, e.g. a period doubling reported at F1 by a test of |mu| = 1, is skipped
    with a failure). Provenance of the F1 points: independent one-parameter diagrams at their
    ordinates (to 1e-6 V)."""
    rig = _low_velocity_rig(0.002)
    m = stability_map(rig, *ZOOM, options=MapOptions(seed_rows=1), quiet=True)
    assert m.failures == ()
    assert [s for s in m.seeds if "skipped" in s] == []
    assert sorted(s["kind"] for s in m.seeds) == ["discontinuous_fold", "fold_cycle", "hopf"]
    kinds = sorted(c.kind for c in m.curves)
    assert kinds == ["discontinuous_fold", "fold_cycle", "grazing", "hopf"]
    (fold,) = [c for c in m.curves if c.kind == "fold_cycle"]
    (hopf,) = [c for c in m.curves if c.kind == "hopf"]
    (gh,) = hopf.special_points
    corners = [s for c in m.curves for s in c.special_points if s.kind == "grazing_fold"]
    assert corners and len({(s.x, s.y) for s in corners}) == 1
    corner = corners[0]
    ends = sorted(((e.x, e.y) for e in fold.ends), key=lambda p: p[1])
    assert abs(ends[0][1] - gh.y) < 1e-5 and abs(ends[0][0] - gh.x) < 1e-5
    assert abs(ends[1][1] - corner.y) < 2e-5 and abs(ends[1][0] - corner.x) < 1e-5
    (grazing,) = [c for c in m.curves if c.kind == "grazing"]
    assert min(p["y"] for p in grazing.points) == pytest.approx(corner.y, abs=1e-9)
    for point in (fold.points[len(fold.points) // 2], fold.points[-5]):
        system, _ = m.plane.at(point["x"], point["y"])
        diagram = bifurcation_diagram(system, 0.17, 0.20, quiet=True)
        folds = [sp.value for sp in diagram.special_points if sp.kind == "fold_cycle"]
        assert folds and min(abs(v - point["x"]) for v in folds) < 1e-6
    assert m.regions.name_at(0.1874, 0.0072) == "vibration_without_stick"


def _fold_of_cycles():
    """F1 of the zoomed map's seed diagram (low_slope 0.002): the plane, the diagram's
    orbit at the point and the point's unknowns z = (x0, T, u, low_slope)."""
    from stickslip.maps.curves import seed_orbit
    from stickslip.maps.plane import ParameterPlane

    rig = _low_velocity_rig(0.002)
    diagram = bifurcation_diagram(rig, *ZOOM[1], quiet=True)
    (f1,) = [sp for sp in diagram.special_points if sp.kind == "fold_cycle"]
    orbit = seed_orbit(diagram, f1)
    assert orbit.value == f1.value  # the located point is one of the branch's orbits
    plane = ParameterPlane.of(rig, *ZOOM)
    return plane, diagram, orbit, np.concatenate([orbit.x0, [orbit.period, f1.value, 0.002]])


def test_period_doublings_are_reported_only_at_a_multiplier_of_minus_one():
    """A period doubling is a real non-trivial Floquet multiplier crossing -1: at every
    period doubling the seed diagram of the zoomed map reports, the orbit at the point has a
    real multiplier within 1e-6 of -1. This diagram has a smooth fold of cycles (F1, where a
    multiplier passes +1) and no orbit with a multiplier within 0.5 of -1, so it has none;
    at F1 two multipliers sit at +1, the trivial one and the one that folds (a Jordan block:
    a rounding error delta splits it by sqrt(delta), 1e-5 here). The mistake it catches: a
    period-doubling test of |mu| = 1 instead of mu = -1, which reports one at every fold of
    cycles (on the paper's diagrams the only such crossings sit at grazing corners, bridged
    without the detector)."""
    _, diagram, orbit, _ = _fold_of_cycles()
    orbits = [o for b in diagram.cycles for o in b.orbits]
    for sp in (sp for b in diagram.cycles for sp in b.special_points
               if sp.kind == "period_doubling"):
        at = next(o for o in orbits if o.value == sp.value)
        mult = at.nontrivial_multipliers
        real = mult[np.abs(mult.imag) <= 1e-9 * np.maximum(1.0, np.abs(mult))]
        assert real.size and np.min(np.abs(real + 1.0)) < 1e-6, (sp.value, mult)
    assert min(np.min(np.abs(o.nontrivial_multipliers + 1.0)) for o in orbits) > 0.5
    assert [sp.kind for sp in diagram.special_points] == ["discontinuous_fold", "hopf",
                                                         "fold_cycle"]
    assert np.max(np.abs(orbit.multipliers - 1.0)) > 0.9  # the third: a fast decay, ~1e-10
    assert np.sort(np.abs(orbit.multipliers - 1.0))[1] < 1e-4


def test_at_a_fold_of_cycles_the_fold_condition_vanishes_and_the_period_doubling_one_not():
    """The bordered test functions of the cycle curves (maps.defining.CycleCurveProblem), at
    their seed, are g = -sigma_min of their matrix (the bordered system [[A, b], [c^T, 0]]
    with b, c A's last singular vectors solves to v = c, g = -sigma_min): at the fold of
    cycles F1 the fold condition (A = dG/d(x0, T)) vanishes to rounding and the
    period-doubling condition is -sigma_min(M + I), with M the monodromy of an independent
    run of the flow at the point: about -0.99, far from zero (F1's multipliers are 1, 1 and
    ~0). The mistake it catches: the period-doubling system built on M - I, the fold's
    singularity (M - I is singular on every periodic orbit, so its condition vanishes
    everywhere and every orbit would be a period doubling)."""
    from stickslip.analysis.periodic import ShootingOptions
    from stickslip.maps.defining import CycleCurveProblem
    from stickslip.simulation.flow import Flow
    from stickslip.vocabulary import PointKind

    plane, _, orbit, z = _fold_of_cycles()
    fold = CycleCurveProblem(plane, PointKind.FOLD_CYCLE, z)
    doubling = CycleCurveProblem(plane, PointKind.PERIOD_DOUBLING, z)
    g_fold = float(fold.evaluate(z).residual[-1])
    g_pd = float(doubling.evaluate(z).residual[-1])
    system, u = plane.at(float(z[-2]), float(z[-1]))
    run = Flow(system, u, ShootingOptions().solver).evolve_with_monodromy(orbit.x0,
                                                                           orbit.period)
    sigma = np.linalg.svd(run.monodromy + np.eye(orbit.x0.size), compute_uv=False)[-1]
    assert abs(g_fold) < 1e-9
    assert g_pd == pytest.approx(-sigma, rel=1e-9)
    assert abs(g_pd) > 0.5


def test_period_doubling_condition_vanishes_exactly_where_a_multiplier_is_minus_one():
    """The period-doubling defining system on a known monodromy (no rig of the package has a
    flip yet): M(s) = V diag(1, s, 0.3) V^-1 with a fixed well-conditioned V, the problem's
    border taken at F1. By Cramer's rule the bordered test function is
    g = det(M + I) / det([[M + I, b], [c^T, 0]]) = 2.6 (s + 1) / det(K(s)): it vanishes at
    s = -1 exactly (to 1e-12), changes sign there, and equals that closed form to 1e-10 for s
    from -1.6 to 0.5. The mistake it catches: the
    system built on M - I, whose determinant is zero for every s (the trivial multiplier),
    so g vanishes everywhere."""
    from stickslip.maps.defining import CycleCurveProblem
    from stickslip.vocabulary import PointKind

    plane, _, _, z = _fold_of_cycles()
    problem = CycleCurveProblem(plane, PointKind.PERIOD_DOUBLING, z)
    nx = problem.nx
    assert nx == 3
    rng = np.random.default_rng(5)
    v = np.eye(3) + 0.3 * rng.standard_normal((3, 3))
    assert np.linalg.cond(v) < 10.0
    b, c = problem.border

    def jacobian(s):
        m = v @ np.diag([1.0, s, 0.3]) @ np.linalg.inv(v)
        jac = np.zeros((nx + 1, nx + 2))
        jac[:nx, :nx] = m - np.eye(nx)
        jac[:nx, nx] = v[:, 0]  # the flow direction: M's eigenvector of multiplier 1
        jac[nx, :nx] = v[:, 0]
        return m, jac

    for s in np.linspace(-1.6, 0.5, 22):
        m, jac = jacobian(s)
        k = np.zeros((nx + 1, nx + 1))
        k[:nx, :nx] = m + np.eye(nx)
        k[:nx, nx] = b
        k[nx, :nx] = c
        assert problem._bordered(jac) == pytest.approx(2.6 * (s + 1.0) / np.linalg.det(k),
                                                       rel=1e-10, abs=1e-12)
    assert abs(problem._bordered(jacobian(-1.0)[1])) < 1e-12
    below, above = (problem._bordered(jacobian(s)[1]) for s in (-1.0 - 1e-3, -1.0 + 1e-3))
    assert below * above < 0
    assert abs(problem._bordered(jacobian(0.5)[1])) > 1e-3


def test_cli_map_grid_resumes_from_its_store(tmp_path, capsys):
    """The grid's steady states are stored as they finish; a second run with --resume
    recomputes none of them and names every cell alike."""
    store, first, second = tmp_path / "g.jsonl", tmp_path / "a.json", tmp_path / "b.json"
    common = ["map", "--x", "u", "--x-range", "0", "8", "--y", Y, "--y-range", "0.6", "1.4",
              "--kinds", "hopf,sticking_threshold", "--seed-rows", "1", "--grid", "10", "2",
              "--workers", "1", "--store", str(store), "--quiet"]
    assert main([*common, "--json", str(first)]) == 0
    assert main([*common, "--resume", "--json", str(second)]) == 0
    a, b = (json.loads(p.read_text())["grid"] for p in (first, second))
    assert a["computed"] == 40 and b["computed"] == 0 and b["reused"] == 40
    assert a["names"] == b["names"]
    assert main(["map", "--x", "u", "--x-range", "0", "8", "--y", Y, "--y-range", "0.6",
                 "1.4", "--resume", "--quiet"]) == 2
