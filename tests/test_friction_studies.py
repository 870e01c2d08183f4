"""Friction characteristics and the paper's three friction studies (section 4.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from stickslip import Parameters, bifurcation_diagram, equilibria, equilibrium_branch
from stickslip.studies.characteristics import characteristics
from stickslip.studies.friction_families import invariant_errors, study_family
from stickslip.studies.friction_study import run_study

#: the nominal diagram, long sweeps or whole reports: part of CI, skipped by -m "not slow"
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def studies(nominal):
    return {name: run_study(nominal, name, 0.0, 5.0, quiet=True)
            for name in ("low-velocity", "negative-damping", "viscous")}


def _member(result, name):
    index = [m.name for m in result.members].index(name)
    return result.members[index], result.diagrams[index], result.characteristics[index]


def _e_of(diagram):
    """u of the end of the stable stick-slip branch (the fold E): the largest discontinuous
    fold, or +inf if the branch runs out of the voltage range."""
    folds = [sp.u for sp in diagram.special_points if sp.kind == "discontinuous_fold"]
    return max(folds) if folds and max(folds) > 1.0 else math.inf


def _stick_slip_peak(diagram, u):
    orbits = [o for c in diagram.cycles for o in c.orbits if o.sticks and o.stable]
    return min(orbits, key=lambda o: abs(o.u - u)).omega_l_max


def test_characteristics_of_the_nominal_curve(nominal):
    """Against independent root finding on the paper's formula (4)."""
    p = nominal
    c = characteristics(p.lower_friction())

    def slope(w):
        r = w / p.omega_sl
        return -(p.T_sl - p.T_cl) * p.delta_sl / p.omega_sl * r ** (p.delta_sl - 1) \
            * math.exp(-r ** p.delta_sl) + p.b_l

    w_min = brentq(slope, 1.0, 10.0, xtol=1e-14)
    assert c.minimum_omega == pytest.approx(w_min, rel=1e-10)
    steepest = minimize_scalar(slope, bounds=(0.1, 3.0), method="bounded",
                               options={"xatol": 1e-12})
    assert c.max_negative_slope == pytest.approx(steepest.fun, rel=1e-8)
    assert c.low_velocity_slope == pytest.approx(p.b_l, rel=1e-12)  # Stribeck slope 0 at 0
    assert c.viscous_slope == pytest.approx(p.b_l, rel=1e-6)
    assert c.static == p.T_sl


@pytest.mark.parametrize("study", ["low-velocity", "negative-damping", "viscous"])
def test_study_invariants(nominal, study):
    members = study_family(nominal, study)
    assert len(members) >= 3 and members[0].name == "nominal"
    errors = invariant_errors(study, members)
    assert all(v < 1e-9 for v in errors.values()), errors
    changed = {"low-velocity": "low_velocity_slope", "negative-damping": "max_negative_slope",
               "viscous": "viscous_slope"}[study]
    values = [getattr(m.characteristics, changed) for m in members]
    assert len(set(np.round(values, 9))) == len(values)  # the one characteristic does change
    # one variant on each side of the nominal value
    assert min(values[1:]) < values[0] < max(values[1:])


def test_positive_low_velocity_damping_makes_b_supercritical(studies):
    """Paper 4.2.1: enough positive damping at very low speed makes B a supercritical Hopf
    point with stable cycles without stick-slip."""
    _, d, c = _member(studies["low-velocity"], "positive damping at low speed")
    assert c.low_velocity_slope > 0.05
    b = min((sp for sp in d.special_points if sp.kind == "hopf"), key=lambda sp: sp.u)
    assert b.info["criticality"] == "supercritical"
    branch = next(c for c in d.cycles if abs(c.orbits[0].u - b.u) < 1e-3)
    first = branch.orbits[:5]
    assert all(o.stable and not o.sticks for o in first)
    # the nominal B is subcritical
    _, d0, _ = _member(studies["low-velocity"], "nominal")
    assert d0.point("B").info["criticality"] == "subcritical"


def test_negative_low_velocity_damping_starts_stick_slip_at_the_sticking_threshold(
        nominal, studies):
    """Paper 4.2.1: with negative damping at very low speed, stick-slip starts right at the end
    of the sticking region (a discontinuous bifurcation): no Hopf point B, equilibria unstable
    from the threshold on, and the stick-slip branch reaches down to it."""
    member, d, c = _member(studies["low-velocity"], "negative damping at low speed")
    assert c.low_velocity_slope < 0
    u_s = d.equilibria.sticking_threshold_u
    assert all(sp.u > 1.0 for sp in d.special_points if sp.kind == "hopf")
    eq = equilibria(member.params, u_s + 1e-3).points[0]
    assert not eq.stable
    lowest = min(o.u for c_ in d.cycles for o in c_.orbits if o.sticks)
    assert lowest - u_s < 2e-3
    from stickslip.sweep.chained import sweep

    up = sweep(member.params, np.round(np.arange(0.1, 0.3, 0.05), 10), quiet=True)
    first = [t for t in up.transitions if t.from_class == "sticking"]
    assert first[0].to_class == "stick_slip" and abs(first[0].value - u_s) < 2e-3


def test_negative_damping_level_scales_amplitude_and_e(studies):
    """Paper 4.2.2: lower negative damping gives smaller amplitudes and E at lower u."""
    result = studies["negative-damping"]
    order = ["less negative damping", "nominal", "more negative damping"]
    peaks = [_stick_slip_peak(_member(result, n)[1], 1.0) for n in order]
    es = [_e_of(_member(result, n)[1]) for n in order]
    assert peaks[0] < peaks[1] < peaks[2]
    assert es[0] < es[1] < es[2]


def test_viscous_level_scales_amplitude_and_e(studies):
    """Paper 4.2.3: lower viscous friction gives larger amplitudes and E at higher u."""
    result = studies["viscous"]
    order = ["higher viscous friction", "nominal", "lower viscous friction"]
    peaks = [_stick_slip_peak(_member(result, n)[1], 2.5) for n in order]
    es = [_e_of(_member(result, n)[1]) for n in order]
    assert peaks[0] < peaks[1] < peaks[2]
    assert es[0] < es[1] < es[2]
    # curves identical up to the minimum: the Hopf point C is the same for all members
    cs = [_member(result, n)[1].point("C").u for n in order]
    assert max(cs) - min(cs) < 1e-9


def test_tabulated_stribeck_reproduces_the_stribeck_results(nominal):
    """A tabulated copy (600 knots, C2 spline) of the Stribeck law against the law itself:
    its slope error is ~4e-7 N m s/rad; the Hopf points move by that error divided by the
    slope of the Routh-Hurwitz margin (1e-10 V at B, ~1e-6 V at C where the slope curve is
    flat near its minimum), equilibria and the folds by far less."""
    law = nominal.lower_friction()
    table = law.tabulated(n=600)
    tab = nominal.replace(lower_law=table)
    w = np.linspace(0.01, 10.0, 5000)
    slope_error = float(np.max(np.abs(table.slope(w) - law.slope(w))))
    assert slope_error < 1e-6
    for u in (0.5, 1.5, 2.5, 4.0):
        assert equilibria(tab, u).points[0].omega == pytest.approx(
            equilibria(nominal, u).points[0].omega, rel=1e-6)
    hopf_tab = [h.u for h in equilibrium_branch(tab, 0.0, 5.0).hopf]
    hopf_nom = [h.u for h in equilibrium_branch(nominal, 0.0, 5.0).hopf]
    np.testing.assert_allclose(hopf_tab, hopf_nom, atol=1e-5)
    d_tab = bifurcation_diagram(tab, 0.0, 5.0, quiet=True)
    d_nom = bifurcation_diagram(nominal, 0.0, 5.0, quiet=True)
    e_nom = d_nom.point("E").u
    near_e = [sp.u for sp in d_tab.special_points
              if sp.kind in ("discontinuous_fold", "grazing") and abs(sp.u - e_nom) < 1e-3]
    assert near_e and abs(near_e[0] - e_nom) < 1e-5
    assert abs(d_tab.point("D").u - d_nom.point("D").u) < 1e-6


def test_sweep_finds_cycles_without_stick_for_a_supercritical_b(nominal):
    """With the supercritical B, stable vibrations without stick-slip exist just above B: the
    brute-force steady state there is class "cycle", not stick-slip."""
    from stickslip.sweep.steady_state import settle

    member = study_family(nominal, "low-velocity")[1]
    d = bifurcation_diagram(member.params, 0.15, 0.25, quiet=True)
    b = d.point("B")
    grazing = min(sp.u for sp in d.special_points if sp.kind == "grazing")
    u = 0.5 * (b.u + grazing)
    state = settle(member.params, u)
    assert state.regime == "cycle"
    assert state.omega_l_min > 0 and math.isfinite(state.period)


def test_study_widens_the_range_until_stick_slip_ends():
    """The viscous study's member with half the viscous friction ends stick-slip above 5 V
    (the paper: lower viscous friction moves E up); the study widens its range and finds E
    there, and says so; the other members keep the requested 5 V."""
    result = run_study(Parameters.nominal(), "viscous", quiet=True)
    by_name = dict(zip((m.name for m in result.members), result.diagrams, strict=True))
    lower = by_name["lower viscous friction"]
    assert lower.u_max > 5.0 and not lower.stick_slip_beyond_range
    assert lower.point("E").value > 5.0 > by_name["nominal"].point("E").value
    assert by_name["nominal"].u_max == 5.0
    assert "range widened" in result.summary()
    member = result.to_dict()["members"][1]
    assert member["range"] == [0.0, lower.u_max] and all(
        not e["stick_slip_beyond"] for e in member["ends"])


def test_study_labels_follow_the_nominal_points():
    """Labels are the nominal member's for the same points: the end of stick-slip is E in
    every member (the member with positive low-speed damping has no D: its stick-slip begins
    at a grazing), and the only Hopf point of the member with negative low-speed damping
    (near the nominal C, 1.685 V) is C, not B."""
    result = run_study(Parameters.nominal(), "low-velocity", quiet=True)
    for diagram in result.diagrams:
        ends = [sp for sp in diagram.special_points if sp.kind == "discontinuous_fold"
                and sp.value > 1.0]
        assert [sp.label for sp in ends] == ["E"]
    negative = result.diagrams[2]
    (hopf,) = [sp for sp in negative.special_points if sp.kind == "hopf"]
    assert hopf.label == "C" and abs(hopf.value - result.diagrams[0].point("C").value) < 0.01
    assert len({sp.label for sp in negative.special_points}) == len(negative.special_points)


def test_diagram_says_when_stick_slip_leaves_its_range():
    """E lies at 3.834 V: a diagram up to 3 V ends its stick-slip branch at the range's edge
    while sticking, and its result and summary say that the end is not in the diagram."""
    short = bifurcation_diagram(Parameters.nominal(), 0.0, 3.0, quiet=True)
    assert short.stick_slip_beyond_range
    assert any(e["stick_slip_beyond"] and e["reason"] == "left_range"
               for e in short.to_dict()["ends"])
    assert "stick-slip goes on beyond" in short.summary()
    full = bifurcation_diagram(Parameters.nominal(), 0.0, 5.0, quiet=True)
    assert not full.stick_slip_beyond_range
