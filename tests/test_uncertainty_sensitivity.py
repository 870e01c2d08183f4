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

# T_cl: E re-solved at T_cl +- h did not converge with numpy 2.4 / scipy 1.17 before the
# event locator kept the state and the time of a step together (issue 27)
PATHS = ["T_sl", "k_theta", "T_cl"]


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


def test_every_sensitivity_is_computed_and_a_failure_is_said(nominal_sensitivities,
                                                             monkeypatch):
    """All sensitivities of A-E are finite with no failure recorded; where one cannot be
    computed (planted: the grazing points' re-solve raises), the point's entry names the path
    and the reason, the propagation warns, and the summary says so (not a bare NaN, which
    the JSON would write as null without a word)."""
    from stickslip.errors import ConvergenceError
    from stickslip.uncertainty import Marginal, UncertainParameters, propagate
    from stickslip.uncertainty import sensitivity as module

    p, _, sens = nominal_sensitivities
    assert all(np.isfinite(v) for s in sens for v in s.sensitivities.values())
    assert not any(s.failures for s in sens)

    def planted(*args, **kwargs):
        raise ConvergenceError("planted: the re-solved point did not converge")

    monkeypatch.setattr(module, "_secant_derivative", planted)
    unc = UncertainParameters((Marginal("T_cl", "normal", p.T_cl, 0.01 * p.T_cl),))
    with pytest.warns(UserWarning, match=r"2 first-order sensitivities could not be computed "
                                         r"\(D in T_cl, E in T_cl; first: planted"):
        result = propagate(p, unc, (0.0, 5.0), method="linear", n_samples=10, quiet=True)
    by_label = {point["label"]: point for point in result.points}
    for label in ("D", "E"):
        assert by_label[label]["sensitivity_failures"] == {
            "T_cl": "planted: the re-solved point did not converge"}
    assert "sensitivity_failures" not in by_label["B"]
    assert "not computed: D in T_cl, E in T_cl" in result.summary()


def test_linear_propagation_algebra(nominal_sensitivities):
    _, _, sens = nominal_sensitivities
    two = PATHS[:2]  # T_sl, k_theta
    s = np.array([[x.sensitivities[n] for n in two] for x in sens])
    std_t, _ = linear_propagation(sens, two, np.diag([1e-6, 0.0]))
    assert np.allclose(std_t, np.abs(s[:, 0]) * 1e-3, rtol=1e-12)  # k_theta: no variance
    std_k, _ = linear_propagation(sens, two, np.diag([0.0, 4e-6]))
    std_both, corr = linear_propagation(sens, two, np.diag([1e-6, 4e-6]))
    assert np.allclose(std_both ** 2, std_t ** 2 + std_k ** 2, rtol=1e-12)
    assert np.allclose(np.diag(corr)[std_both > 0], 1.0)
    with pytest.raises(InputError, match="positive semi-definite"):
        linear_propagation(sens, two, [[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(InputError, match="not symmetric"):
        linear_propagation(sens, two, [[1.0, 0.5], [0.0, 1.0]])
    with pytest.raises(InputError, match="2 x 2"):
        linear_propagation(sens, two, np.eye(3))


def test_linear_propagation_of_correlated_parameters_is_the_closed_form(nominal_sensitivities):
    """Two correlated parameters (rho = -0.8): every point's variance is the closed form
    sigma^2 = s_1^2 C_11 + 2 s_1 s_2 C_12 + s_2^2 C_22 and every pair's correlation
    (s_k1 s_l1 C_11 + (s_k1 s_l2 + s_k2 s_l1) C_12 + s_k2 s_l2 C_22) / (sigma_k sigma_l),
    written out term by term, to 1e-12; on made-up sensitivities and on the reference
    diagram's in (T_sl, T_cl) (1 % and 5 %), where the cross term moves E's standard deviation
    by a quarter. The mistake it catches: the covariance's off-diagonal terms dropped (every other
    test uses a diagonal one)."""
    from stickslip.uncertainty import PointSensitivity

    _, _, sens = nominal_sensitivities
    made_up = [PointSensitivity("P", "hopf", 1.0, {"a": 2.0, "b": -0.5}),
               PointSensitivity("Q", "hopf", 2.0, {"a": 0.3, "b": 4.0}),
               PointSensitivity("R", "hopf", 3.0, {"a": 1.0, "b": 1.0})]
    cases = [(made_up, ["a", "b"], (0.1, 0.05)),
             ([x for x in sens if x.label != "A"], ["T_sl", "T_cl"], (2.8e-3, 2.4e-3))]
    rho = -0.8
    for points, two, (sd1, sd2) in cases:
        c11, c22, c12 = sd1 ** 2, sd2 ** 2, rho * sd1 * sd2
        std, corr = linear_propagation(points, two, [[c11, c12], [c12, c22]])
        s = [(p.sensitivities[two[0]], p.sensitivities[two[1]]) for p in points]
        expected = [(a * a * c11 + 2.0 * a * b * c12 + b * b * c22) ** 0.5 for a, b in s]
        np.testing.assert_allclose(std, expected, rtol=1e-12)
        for k, (ak, bk) in enumerate(s):
            for m, (am, bm) in enumerate(s):
                cross = ak * am * c11 + (ak * bm + bk * am) * c12 + bk * bm * c22
                assert corr[k, m] == pytest.approx(cross / (expected[k] * expected[m]),
                                                   rel=1e-12, abs=1e-14)
    e = next(x for x in sens if x.label == "E")
    alone = linear_propagation([e], ["T_sl", "T_cl"], np.diag([2.8e-3 ** 2, 2.4e-3 ** 2]))[0]
    assert abs(std[-1] - alone[0]) > 0.25 * std[-1]  # this case sees the cross term


def test_bad_paths_are_one_line(nominal_sensitivities):
    p, diagram, _ = nominal_sensitivities
    with pytest.raises(InputError, match="unknown parameter"):
        special_point_sensitivities(p, diagram, ["T_sll"])
    with pytest.raises(InputError, match="own parameter"):
        special_point_sensitivities(p, diagram, ["u"])


# -- uncertain parameters (issue 17, item 1) ----------------------------------------------
def test_distributions_from_toml_sample_their_moments(tmp_path):
    """Sample moments against the distributions' closed forms (mean, variance of normal,
    uniform (b - a)^2 / 12, lognormal with the given mean and std), the correlation of the
    copula for two normals, reproducibility from the seed."""
    from stickslip.uncertainty import UncertainParameters

    f = tmp_path / "dist.toml"
    f.write_text('''
[parameters.T_sl]
distribution = "normal"
mean = 0.2781
std = 0.01
[parameters.k_theta]
distribution = "normal"
mean = 0.0775
std = 0.002
[parameters.b_l]
distribution = "uniform"
low = 0.009
high = 0.012
[parameters.J_l]
distribution = "lognormal"
mean = 0.0414
std = 0.004
[correlation]
names = ["T_sl", "k_theta", "b_l", "J_l"]
matrix = [[1.0, 0.5, 0.0, 0.0], [0.5, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
''')
    u = UncertainParameters.from_toml(f)
    u.check_paths(ss.Parameters.nominal())
    x = u.sample(200_000, seed=3)
    assert np.array_equal(x[:10], u.sample(200_000, seed=3)[:10])
    assert x[:, 0].mean() == pytest.approx(0.2781, abs=3 * 0.01 / 447)
    assert x[:, 0].std() == pytest.approx(0.01, rel=0.01)
    assert np.corrcoef(x[:, 0], x[:, 1])[0, 1] == pytest.approx(0.5, abs=0.01)
    assert x[:, 2].var() == pytest.approx(0.003 ** 2 / 12, rel=0.02)
    assert x[:, 3].mean() == pytest.approx(0.0414, rel=0.002)
    assert x[:, 3].std() == pytest.approx(0.004, rel=0.02)
    assert np.allclose(np.diag(u.covariance), [1e-4, 4e-6, 0.003 ** 2 / 12, 1.6e-5])


@pytest.mark.parametrize("body, message", [
    ('[parameters.T_sl]\ndistribution = "normal"\nmean = 0.28\nstd = -0.01\n', "std"),
    ('[parameters.T_sl]\ndistribution = "gamma"\nmean = 0.28\nstd = 0.01\n', "unknown "
     "distribution"),
    ('[parameters.T_sl]\nmean = 0.28\nstd = 0.01\n[parameters.k_theta]\nmean = 0.07\n'
     'std = 0.001\n[correlation]\nnames = ["T_sl", "k_theta"]\n'
     'matrix = [[1.0, 1.5], [1.5, 1.0]]\n', "beyond"),
    ('[parameters.T_sl]\nmean = 0.28\nstd = 0.01\n[parameters.k_theta]\nmean = 0.07\n'
     'std = 0.001\n[parameters.b_l]\nmean = 0.01\nstd = 0.001\n[correlation]\n'
     'names = ["T_sl", "k_theta", "b_l"]\n'
     'matrix = [[1.0, 0.9, -0.9], [0.9, 1.0, 0.9], [-0.9, 0.9, 1.0]]\n',
     "positive semi-definite"),
    ('[parameters.T_sl]\ndistribution = "uniform"\nlow = 0.3\nhigh = 0.2\n', "increasing"),
])
def test_bad_distributions_are_one_line(tmp_path, body, message):
    from stickslip.uncertainty import UncertainParameters

    f = tmp_path / "bad.toml"
    f.write_text(body)
    with pytest.raises(InputError, match=message) as exc:
        UncertainParameters.from_toml(f)
    assert "\n" not in str(exc.value)


def test_a_fit_gives_normal_parameters_and_a_path_must_be_a_parameter(tmp_path):
    import json

    from stickslip.uncertainty import UncertainParameters

    fit = {"estimates": {"T_sl": 0.28, "k_theta": 0.0775},
           "standard_errors": {"T_sl": 0.01, "k_theta": 0.001},
           "correlation": {"names": ["T_sl", "k_theta"], "matrix": [[1.0, -0.2], [-0.2, 1.0]]}}
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(fit))
    u = UncertainParameters.from_fit(path)
    assert u.paths == ["T_sl", "k_theta"]
    assert u.covariance[0, 1] == pytest.approx(-0.2 * 0.01 * 0.001)
    no_cov = dict(fit)
    del no_cov["correlation"]
    with pytest.raises(InputError, match="no covariance"):
        UncertainParameters.from_fit(no_cov)
    bad = UncertainParameters.from_fit({**fit, "estimates": {"T_sll": 0.28, "k_theta": 0.07},
                                        "standard_errors": {"T_sll": 0.01, "k_theta": 0.001},
                                        "correlation": {"names": ["T_sll", "k_theta"],
                                                        "matrix": [[1, 0], [0, 1]]}})
    with pytest.raises(InputError, match="unknown parameter path"):
        bad.check_paths(ss.Parameters.nominal())
