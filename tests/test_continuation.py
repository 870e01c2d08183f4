"""Continuation in named parameters (equilibria and cycles), branch starts from simulation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from helpers import paper_routh_hurwitz_margin
from stickslip import (
    ContinuationOptions,
    DiagramOptions,
    InputError,
    bifurcation_diagram,
    continue_equilibria,
    equilibria,
    equilibrium_branch,
    find_periodic_orbit,
    follow_cycles,
    periodic_orbit_from_simulation,
)


def test_equilibrium_continuation_in_u_finds_the_explicit_hopf_points(nominal):
    explicit = equilibrium_branch(nominal, 0.16, 5.0)
    cont = continue_equilibria(nominal, "u", (0.16, 5.0), u=1.0)
    hopf = [sp for sp in cont.special_points if sp.kind == "hopf"]
    np.testing.assert_allclose([sp.u for sp in hopf], [h.u for h in explicit.hopf], rtol=1e-10)
    assert [sp.stability_change for sp in hopf] == ["stable -> unstable", "unstable -> stable"]


def test_equilibrium_continuation_in_b_l_against_direct_root_finding(nominal):
    """Hopf point in the viscous coefficient b_l at u = 2 V, against brentq on the
    Routh-Hurwitz margin of the equilibrium recomputed for each b_l (independent path)."""
    cont = continue_equilibria(nominal, "b_l", (0.0, 0.05), u=2.0)
    hopf = [sp for sp in cont.special_points if sp.kind == "hopf"]
    assert len(hopf) == 1

    def margin(b_l):
        p = nominal.replace(b_l=b_l)
        return paper_routh_hurwitz_margin(p, equilibria(p, 2.0).points[0].omega)

    b_star = brentq(margin, 1e-5, 0.01, xtol=1e-14)
    assert hopf[0].u == pytest.approx(b_star, rel=1e-8)
    assert hopf[0].stability_change == "unstable -> stable"  # more viscous friction stabilises
    assert np.all(np.diff(cont.values) > 0)


def test_cycle_continuation_in_a_named_parameter(nominal):
    """Follow the 1 V stick-slip cycle in T_sl; the end orbit equals a direct shooting
    solution at that T_sl (independent Newton from a simulated guess)."""
    orbit = periodic_orbit_from_simulation(nominal, 1.0)
    branch = follow_cycles(nominal, orbit, np.eye(5)[4], parameter="T_sl", u=1.0,
                           p_range=(0.27, 0.29), options=ContinuationOptions(ds=0.002,
                                                                             ds_max=0.004))
    assert branch.end.startswith("left the range") and len(branch.orbits) > 3
    last = branch.orbits[-2]
    direct = find_periodic_orbit(nominal.replace(T_sl=last.u), 1.0, last.x0 + 1e-4,
                                 last.period)
    assert direct.period == pytest.approx(last.period, rel=1e-8)
    assert direct.omega_l_max == pytest.approx(last.omega_l_max, rel=1e-8)
    assert all(o.sticks for o in branch.orbits)
    assert np.all(np.diff(branch.u) > 0)


def test_seed_on_a_known_branch_adds_no_branch(nominal):
    diagram = bifurcation_diagram(nominal, 0.0, 5.0, options=DiagramOptions(seeds=(1.0,)),
                                  quiet=True)
    assert len(diagram.cycles) == 1


def test_unknown_continuation_parameter(nominal):
    with pytest.raises(InputError, match="neither 'u' nor a parameter name"):
        continue_equilibria(nominal, "J_x", (0.0, 1.0), u=1.0)
