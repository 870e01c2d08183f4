"""First-order sensitivities of the special points (issue 17, item 2) and their propagation.

References: central differences of special points recomputed by independent diagrams at
theta +- h, the closed form of the sticking threshold (u_A = (T_su + dT_su + T_sl) / k_m, the
paper), and the algebra of variances (zero variance contributes nothing, independent
contributions add).
"""

from __future__ import annotations

import numpy as np
import pytest

import stickslip as ss
from stickslip.errors import InputError
from stickslip.uncertainty import linear_propagation, special_point_sensitivities

PATHS = ["T_sl", "k_theta"]


@pytest.fixture(scope="module")
def nominal_sensitivities():
    p = ss.Parameters.nominal()
    diagram = ss.bifurcation_diagram(p, 0.0, 5.0)
    return p, diagram, special_point_sensitivities(p, diagram, PATHS)


def test_the_special_points_of_the_reference_diagram_are_all_there(nominal_sensitivities):
    _, _, sens = nominal_sensitivities
    assert [s.label for s in sens] == ["A", "D", "B", "C", "E"]


def test_sticking_threshold_sensitivity_is_the_closed_form(nominal_sensitivities):
    p, _, sens = nominal_sensitivities
    a = next(s for s in sens if s.label == "A")
    assert a.sensitivities["T_sl"] == pytest.approx(1.0 / p.k_m, rel=1e-9)
    assert a.sensitivities["k_theta"] == 0.0


@pytest.mark.parametrize("name", PATHS)
def test_sensitivities_match_differences_of_recomputed_diagrams(nominal_sensitivities, name):
    """Central differences of independently recomputed diagrams (h = 1e-3 relative; the
    quotient changes by < 1e-6 relative between h = 1e-2 and 1e-3, measured for E in
    k_theta). The tolerance of each point is the difference quotient's own error: the
    equilibria's points (A, B, C) are exact to 1e-12, the grazing points (D, E) to the
    diagram's corrector floor of about 2e-7 V, i.e. 2e-7 / h absolute."""
    p, _, sens = nominal_sensitivities
    value = getattr(p, name)
    h = 1e-3 * value
    up = ss.bifurcation_diagram(p.replace(**{name: value + h}), 0.0, 5.0)
    down = ss.bifurcation_diagram(p.replace(**{name: value - h}), 0.0, 5.0)
    for s in sens:
        fd = (up.point(s.label).value - down.point(s.label).value) / (2 * h)
        tol = 1e-5 * max(abs(fd), 1e-3) if s.kind in ("hopf", "sticking_threshold") \
            else 2e-7 / h
        assert s.sensitivities[name] == pytest.approx(fd, abs=tol), (s.label, name)


def test_linear_propagation_algebra(nominal_sensitivities):
    _, _, sens = nominal_sensitivities
    s = np.array([[x.sensitivities[n] for n in PATHS] for x in sens])
    std_t, _ = linear_propagation(sens, PATHS, np.diag([1e-6, 0.0]))
    assert np.allclose(std_t, np.abs(s[:, 0]) * 1e-3, rtol=1e-12)  # k_theta: no variance
    std_k, _ = linear_propagation(sens, PATHS, np.diag([0.0, 4e-6]))
    std_both, corr = linear_propagation(sens, PATHS, np.diag([1e-6, 4e-6]))
    assert np.allclose(std_both ** 2, std_t ** 2 + std_k ** 2, rtol=1e-12)
    assert np.allclose(np.diag(corr)[std_both > 0], 1.0)
    with pytest.raises(InputError, match="positive semi-definite"):
        linear_propagation(sens, PATHS, [[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(InputError, match="not symmetric"):
        linear_propagation(sens, PATHS, [[1.0, 0.5], [0.0, 1.0]])
    with pytest.raises(InputError, match="2 x 2"):
        linear_propagation(sens, PATHS, np.eye(3))


def test_bad_paths_are_one_line(nominal_sensitivities):
    p, diagram, _ = nominal_sensitivities
    with pytest.raises(InputError, match="unknown parameter"):
        special_point_sensitivities(p, diagram, ["T_sll"])
    with pytest.raises(InputError, match="own parameter"):
        special_point_sensitivities(p, diagram, ["u"])
