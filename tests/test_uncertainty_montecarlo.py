"""Monte Carlo propagation of the special points (issue 17, items 3 and 4).

References: the special points of independently recomputed full diagrams at the sampled
parameters (the homotopy must land on the same points), the first-order standard deviations
(:mod:`stickslip.uncertainty.sensitivity`, tested against differences of recomputed diagrams
in test_uncertainty_sensitivity.py) which the Monte Carlo must reproduce within its own
standard error for small uncertainties, and the intervals of the nominal diagram (D to E for
stick-slip, outside (B, C) for stable equilibria; the paper's Figure 7).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import stickslip as ss
from stickslip.analysis.diagram import match_labels
from stickslip.errors import InputError
from stickslip.paths import ParameterPath
from stickslip.uncertainty import Marginal, UncertainParameters
from stickslip.uncertainty import montecarlo as mc_module
from stickslip.uncertainty.montecarlo import monte_carlo, point_seeds
from stickslip.uncertainty.probability import probability_line, stability_intervals
from stickslip.uncertainty.propagate import propagate

P = ss.Parameters.nominal()
PATHS = ["T_sl", "k_theta", "b_l", "T_cl"]


def relative(rel: float, paths=PATHS) -> UncertainParameters:
    return UncertainParameters(tuple(Marginal(q, "normal", getattr(P, q),
                                              rel * abs(getattr(P, q))) for q in paths))


@pytest.fixture(scope="module")
def nominal():
    diagram = ss.bifurcation_diagram(P, 0.0, 5.0)
    return diagram, point_seeds(P, diagram, PATHS)


def sampled_system(samples_row):
    q = P
    for path, value in zip(PATHS, samples_row, strict=True):
        q, _ = ParameterPath(path).set(q, None, float(value))
    return q


def test_sampled_points_equal_those_of_recomputed_diagrams(nominal):
    """10 % uncertainty on four parameters (E moves by up to 0.7 V): every point of every
    checked sample equals the point of the sample's own diagram, to the diagrams' corrector
    floor (grazing points about 2e-7 V; equilibria's points to rounding)."""
    diagram, seeds = nominal
    result = monte_carlo(P, diagram, relative(0.10), 24, seed=3, seeds=seeds, quiet=True)
    assert not any(result.reasons), result.reasons
    assert result.by_diagram() == 0
    for i in (0, 7, 15, 23):
        recomputed = ss.bifurcation_diagram(sampled_system(result.samples[i]), 0.0, 5.0)
        points = {sp.label: sp.value for sp in match_labels(
            list(recomputed.special_points), list(diagram.special_points), 5.0)}
        for j, label in enumerate(result.labels):
            assert result.values[i, j] == pytest.approx(points[label], abs=1e-6), (i, label)


def test_small_uncertainty_monte_carlo_agrees_with_first_order(nominal):
    """1 % on four parameters, 300 samples: the Monte Carlo standard deviation of every point
    lies within 3 of its own standard errors (std / sqrt(2 (n - 1))) of the first-order one,
    and the sample means within 3 standard errors of the nominal values."""
    diagram, seeds = nominal
    result = propagate(P, relative(0.01), (0.0, 5.0), method="both", n_samples=300,
                       quiet=True)
    for point in result.points:
        if point["std_linear"] == 0.0:
            continue
        assert abs(point["std"] - point["std_linear"]) <= 3 * point["std_error_of_std"], point
        assert abs(point["mean"] - point["value"]) <= 3 * point["std_error"] + 1e-9, point
    assert result.nonlinear == []
    # the points' sample correlations against the first-order ones, on Fisher's z scale
    # (standard error 1 / sqrt(n - 3)); pairs at |rho| > 0.99 (D with B) are left out, their
    # z is dominated by rounding
    mc_corr = result.monte_carlo.correlation()
    n = result.monte_carlo.samples.shape[0]
    for i in range(mc_corr.shape[0]):
        for j in range(i):
            lin = result.correlation[i, j]
            if abs(lin) < 0.99:
                gap = abs(np.arctanh(mc_corr[i, j]) - np.arctanh(lin))
                assert gap <= 3.5 / math.sqrt(n - 3), (i, j, mc_corr[i, j], lin)


#: a fit's correlation of PATHS (T_sl, k_theta, b_l, T_cl): the friction law's numbers move
#: together, as a fit of the lower disc's law leaves them (positive definite: eigenvalues
#: 0.169, 0.736, 1, 2.095)
FIT_CORRELATION = np.array([[1.0, 0.0, -0.8, 0.5],
                            [0.0, 1.0, 0.0, 0.0],
                            [-0.8, 0.0, 1.0, -0.3],
                            [0.5, 0.0, -0.3, 1.0]])


def correlated(rel: float) -> UncertainParameters:
    return dataclasses.replace(relative(rel), correlation=FIT_CORRELATION)


def test_correlated_monte_carlo_agrees_with_first_order(nominal):
    """1 % on four parameters correlated as a fit leaves them (FIT_CORRELATION), 300 samples
    drawn through the copula: the Monte Carlo standard deviation of every point lies within 3
    of its own standard errors of the first-order one (S C S^T with the full covariance), and
    the first-order one is the closed form sqrt(s C s^T) computed here from the
    sensitivities. The cross terms are large here: for E 21.6 % of the std, for B and D they
    halve it, so a first order that drops the correlations (what every diagonal-covariance test
    allows) is off by 5 and more Monte Carlo errors."""
    result = propagate(P, correlated(0.01), (0.0, 5.0), method="both", n_samples=300,
                       quiet=True)
    cov = correlated(0.01).covariance
    for point in result.points:
        s = np.array([point["sensitivities"][q] for q in PATHS])
        assert point["std_linear"] == pytest.approx(math.sqrt(s @ cov @ s), rel=1e-12)
        if point["std_linear"] == 0.0:
            continue
        assert abs(point["std"] - point["std_linear"]) <= 3 * point["std_error_of_std"], point
    e = result.point("E")
    s_e = np.array([e["sensitivities"][q] for q in PATHS])
    diagonal = math.sqrt(s_e @ np.diag(np.diag(cov)) @ s_e)
    assert e["std_linear"] - diagonal > 0.2 * e["std_linear"]  # this case sees the cross term
    assert result.nonlinear == []


def test_first_order_probability_of_correlated_parameters_is_the_normal_cdf():
    """With --method linear the probability of stick-slip near E is P(E >= u) =
    Phi((E - u) / sigma_E) (D is 3.6 V away), sigma_E^2 = s C s^T from the point's
    sensitivities and the full covariance of correlated parameters (FIT_CORRELATION), to 4
    binomial errors of its 4000 samples at each input where P is between 0.02 and 0.98
    (3.75-3.9 V on the 0.05 V grid). The mistake it
    catches: the points' covariance for the samples (a propagation of its own) taken without
    the parameters' correlations (sigma_E 22 % smaller, P off by up to 0.06)."""
    from scipy.stats import norm

    uncertain = correlated(0.01)
    n = 4000
    result = propagate(P, uncertain, (0.0, 5.0), method="linear", n_samples=n, grid=101,
                       quiet=True)
    line = result.probability
    e = result.point("E")
    s = np.array([e["sensitivities"][q] for q in PATHS])
    sigma = math.sqrt(s @ uncertain.covariance @ s)
    expected = norm.cdf((e["value"] - line.input) / sigma)
    near = (expected > 0.02) & (expected < 0.98)  # where the fraction measures sigma_E
    assert near.sum() >= 3
    for u, fraction, p in zip(line.input[near], line.fractions["stick_slip"][near],
                              expected[near], strict=True):
        assert fraction == pytest.approx(p, abs=4 * math.sqrt(p * (1 - p) / n)), u


def test_large_stiffness_uncertainty_is_nonlinear_at_the_end_of_stick_slip(nominal):
    """30 % on k_theta: E's spread is 15 % below the first-order one (measured 0.85 with 200
    samples) and it is reported; the equilibria's points (A, B, C) stay linear to within
    their Monte Carlo errors."""
    result = propagate(P, relative(0.30, ["k_theta"]), (0.0, 5.0), method="both",
                       n_samples=200, quiet=True)
    e = result.point("E")
    assert e["std"] < e["std_linear"] - 3 * e["std_error_of_std"]
    assert "E" in result.nonlinear
    assert "C" not in result.nonlinear


def test_same_seed_same_samples_and_points(nominal):
    diagram, seeds = nominal
    a = monte_carlo(P, diagram, relative(0.02), 6, seed=11, seeds=seeds, quiet=True)
    b = monte_carlo(P, diagram, relative(0.02), 6, seed=11, seeds=seeds, quiet=True)
    c = monte_carlo(P, diagram, relative(0.02), 6, seed=12, seeds=seeds, quiet=True)
    np.testing.assert_array_equal(a.values, b.values)
    assert not np.allclose(a.samples, c.samples)


def test_process_pool_and_dask_equal_in_process_bit_for_bit(nominal):
    from stickslip.sweep.executors import DaskExecutor, ProcessExecutor

    diagram, seeds = nominal
    ref = monte_carlo(P, diagram, relative(0.03), 24, seed=9, seeds=seeds, quiet=True)
    for make in (lambda: ProcessExecutor(2), lambda: DaskExecutor("local", 2)):
        executor = make()
        try:
            other = monte_carlo(P, diagram, relative(0.03), 24, seed=9, seeds=seeds,
                                quiet=True, executor=executor)
        finally:
            executor.close()
        np.testing.assert_array_equal(other.values, ref.values)
        assert other.counters["computed"] == 24


def test_an_interrupted_run_resumes_from_its_store(nominal, tmp_path):
    diagram, seeds = nominal
    store = tmp_path / "mc.jsonl"
    first = monte_carlo(P, diagram, relative(0.02), 12, seed=5, seeds=seeds, quiet=True,
                        store_path=store)
    lines = store.read_text().splitlines()
    store.write_text("\n".join(lines[:6]) + "\n" + lines[6][:20])  # cut mid-line
    resumed = monte_carlo(P, diagram, relative(0.02), 12, seed=5, seeds=seeds, quiet=True,
                          store_path=store, resume=True)
    assert resumed.counters["reused"] == 5 and resumed.counters["computed"] == 7
    np.testing.assert_array_equal(first.values, resumed.values)
    with pytest.raises(InputError, match="different sweep"):
        monte_carlo(P, diagram, relative(0.02), 12, seed=6, seeds=seeds, quiet=True,
                    store_path=store, resume=True)


def test_a_point_lost_by_the_homotopy_comes_from_the_sample_diagram(nominal, monkeypatch):
    diagram, seeds = nominal
    followed = monte_carlo(P, diagram, relative(0.03), 2, seed=8, seeds=seeds, quiet=True)

    def lose(problem, z0, tangent):
        raise ss.errors.ConvergenceError("lost on purpose")

    monkeypatch.setattr(mc_module, "follow_homotopy", lose)
    recomputed = monte_carlo(P, diagram, relative(0.03), 2, seed=8, seeds=seeds, quiet=True)
    assert all(set(m.values()) == {"diagram"} for m in recomputed.methods)
    np.testing.assert_allclose(recomputed.values, followed.values, atol=1e-6)
    off = monte_carlo(P, diagram, relative(0.03), 2, seed=8, seeds=seeds, quiet=True,
                      fallback=False)
    assert np.all(np.isnan(off.values))
    assert "lost on purpose" in off.reasons[0]["E"]
    assert len(off.statistics("E")["failed"]) == 2


def test_invalid_samples_fail_with_their_reason(nominal):
    """A uniform k_theta reaching below zero: those samples are not systems at all."""
    diagram, seeds = nominal
    unc = UncertainParameters((Marginal("k_theta", "uniform", low=-0.05, high=0.08),))
    result = monte_carlo(P, diagram, unc, 8, seed=2,
                         seeds=point_seeds(P, diagram, ["k_theta"]), quiet=True)
    bad = result.samples[:, 0] <= 0
    assert bad.any() and (~bad).any()
    for i in np.flatnonzero(bad):
        assert "invalid parameters" in result.reasons[i]["E"] and "k_theta" in \
            result.reasons[i]["E"]
    assert np.all(np.isnan(result.values[bad]))
    assert result.statistics("E")["n"] == int((~bad).sum() - np.isnan(
        result.values[~bad, result.labels.index("E")]).sum())


def test_stability_intervals_of_the_reference_diagram(nominal):
    diagram, _ = nominal
    intervals = stability_intervals(diagram)
    assert [(a.label, b.label) for a, b in intervals["stick_slip"]] == [("D", "E")]
    assert [(a.label, b.label) for a, b in intervals["equilibrium"]] == [("", "B"), ("C", "")]
    assert intervals["equilibrium"][0][0].value == 0.0
    assert intervals["equilibrium"][1][1].value == pytest.approx(5.0)


def test_probability_is_the_fraction_of_samples_between_their_points(nominal):
    """Along the input, P(stick-slip) at u is the fraction of samples with D <= u <= E and
    P(equilibrium) that with u <= B or u >= C, counted directly from the sampled points."""
    diagram, seeds = nominal
    result = monte_carlo(P, diagram, relative(0.05), 40, seed=1, seeds=seeds, quiet=True)
    grid = np.linspace(0.0, 5.0, 101)
    line = probability_line(stability_intervals(diagram), result.labels, result.values, grid)
    col = {lab: result.values[:, j] for j, lab in enumerate(result.labels)}
    for k, u in enumerate(grid):
        stick = np.mean((col["D"] <= u) & (u <= col["E"]))
        eq = np.mean((u <= col["B"]) | (u >= col["C"]))
        assert line.fractions["stick_slip"][k] == pytest.approx(stick, abs=1e-12)
        assert line.fractions["equilibrium"][k] == pytest.approx(eq, abs=1e-12)
    assert line.used == 40 and line.failed == 0
    # a zero-width distribution is the nominal diagram's yes or no
    certain = probability_line(stability_intervals(diagram), result.labels,
                               result.nominal[None, :], grid)
    e = diagram.point("E").value
    assert np.all(certain.fractions["stick_slip"][grid > e] == 0.0)
    assert np.all(certain.fractions["stick_slip"][(grid > 0.2) & (grid < e)] == 1.0)


def test_first_order_probability_and_a_map():
    """With --method linear the probability samples the points' normal distribution; a map
    computes a nominal diagram at each y: on y = lower.friction.scale, a stronger friction
    moves the end of stick-slip up."""
    result = propagate(P, relative(0.02, ["k_theta", "b_l"]), (0.0, 5.0), method="linear",
                       n_samples=400, grid=11, quiet=True)
    assert result.monte_carlo is None
    line = result.probability
    e = result.point("E")
    k = int(np.argmin(np.abs(line.input - 3.5)))
    from scipy.stats import norm

    # P(stick-slip at 3.5 V) = P(E >= 3.5) = Phi((E - 3.5) / std) (D is far away)
    expected = norm.cdf((e["value"] - line.input[k]) / e["std"])
    assert line.fractions["stick_slip"][k] == pytest.approx(expected, abs=4 * math.sqrt(
        expected * (1 - expected) / 400) + 1e-12)
    mapped = propagate(P, relative(0.02, ["k_theta"]), (0.0, 5.0), method="linear",
                       n_samples=50, grid=21, map_y=("lower.friction.scale", 0.9, 1.1, 2),
                       quiet=True)
    stick = mapped.probability.fractions("stick_slip")
    assert stick.shape == (2, 21)
    assert stick[1].sum() >= stick[0].sum()  # stick-slip over a wider input range
    data = mapped.to_dict()["probability"]
    assert data["y"] == "lower.friction.scale" and len(data["stick_slip"]) == 2


def test_bad_input_is_one_line(nominal):
    diagram, seeds = nominal
    with pytest.raises(InputError, match="samples"):
        monte_carlo(P, diagram, relative(0.01), 1, seeds=seeds)
    with pytest.raises(InputError, match="method"):
        propagate(P, relative(0.01), (0, 5), method="bayes")
    with pytest.raises(InputError, match="uncertain itself"):
        propagate(P, relative(0.01), (0, 5), method="linear", map_y=("T_sl", 0.2, 0.3, 2))
    with pytest.raises(InputError, match="unknown parameter path"):
        propagate(P, UncertainParameters((Marginal("T_slip", "normal", 0.2, 0.01),)), (0, 5))


def test_homotopy_path_sets_every_path_on_the_line():
    path = mc_module.HomotopyPath("homotopy", ("T_sl", "k_theta"), (0.2, 0.07), (0.3, 0.09))
    q, _ = path.set(P, None, 0.5)
    assert (q.T_sl, q.k_theta) == pytest.approx((0.25, 0.08))
    assert not path.is_input
    assert dataclasses.is_dataclass(path)
