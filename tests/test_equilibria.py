"""Equilibria, equilibrium sets, stability (eigenvalues vs Routh-Hurwitz), Hopf points."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from helpers import (
    chain_jacobian_by_hand,
    paper_characteristic_coefficients,
    paper_routh_hurwitz_margin,
)
from stickslip import CoulombFriction, InputError, Parameters, equilibria, equilibrium_branch
from stickslip.analysis.chain import Chain
from stickslip.analysis.equilibria import (
    balance_torque,
    equilibrium_set,
    jacobian,
    sticking_thresholds,
)
from stickslip.model import vector_field
from stickslip.system import as_rig


@pytest.fixture(scope="module")
def branch(nominal):
    return equilibrium_branch(nominal, 0.0, 5.0)


def test_unstable_interval_is_the_papers(branch):
    """Paper, section 4.1: condition (5) fails for omega_eq in [0.0610, 2.830] rad/s.

    docs/model.md: the lower-disc values T_sl, T_cl, delta_sl, b_l are illegible in the
    paper and come from the group's other publications; with them the interval is 'about
    [0.061, 2.83]'. That is the precision available, so both ends are compared rounded to it.
    """
    low, high = branch.unstable_omega_interval
    assert round(low, 3) == 0.061
    assert round(high, 2) == 2.83
    assert len(branch.unstable_omega_intervals) == 1


def test_sticking_threshold_and_set_closed_form(nominal):
    p = nominal
    u_s = (p.T_su + p.dT_su + p.T_sl) / p.k_m  # both static limits in the driving direction
    assert sticking_thresholds(as_rig(p))[1] == pytest.approx(u_s, rel=1e-15)
    eq_set = equilibrium_set(as_rig(p), 0.1)
    # lower disc holds for k_theta |alpha| <= T_sl; upper for k_m u + k_theta alpha <= T_s+
    assert eq_set.alpha_min == pytest.approx(-p.T_sl / p.k_theta, rel=1e-15)
    assert eq_set.alpha_max == pytest.approx((p.T_su + p.dT_su - p.k_m * 0.1) / p.k_theta,
                                             rel=1e-15)
    assert equilibrium_set(as_rig(p), u_s).width == pytest.approx(0.0, abs=1e-12)  # point A
    assert equilibrium_set(as_rig(p), u_s + 1e-9) is None
    result = equilibria(p, 0.1)
    assert result.set is not None and result.points == ()


def test_closed_form_threshold_is_the_papers_eq6(nominal):
    """Eq. (6) of the paper written out (independently of the implementation)."""
    p = nominal
    c = p.b_u + p.db_u
    j_u, j_l, k = p.J_u, p.J_l, p.k_theta
    s = j_l * c ** 2 + k * j_u ** 2
    delta = (-s + math.sqrt(s ** 2 - 4 * c ** 2 * k * j_u * j_l ** 2)) / (2 * c * j_u)
    assert Chain.of(as_rig(p)).stability_threshold(c) == pytest.approx(delta, rel=1e-14)
    assert delta < 0  # a little negative damping is tolerated


def test_hopf_points_eigenvalue_crossing(nominal, branch):
    assert [sp.label for sp in branch.special_points] == ["A", "B", "C"]
    for hopf in branch.hopf:
        x = np.array([hopf.alpha, hopf.omega, hopf.omega])
        eig = np.linalg.eigvals(jacobian(nominal, x, hopf.u))
        pair = eig[np.abs(eig.imag) > 0]
        assert np.max(np.abs(pair.real)) < 1e-10  # located to 1e-10 and better
        assert hopf.frequency == pytest.approx(abs(pair.imag[0]), rel=1e-12)
        assert abs(hopf.crossing_speed) > 0.1  # transversal crossing
        # the real part of the pair changes sign across the point
        signs = []
        for dw in (-1e-4, 1e-4):
            w = hopf.omega + dw
            xe = np.array([-nominal.lower_friction().slip_torque(w) / nominal.k_theta, w, w])
            ev = np.linalg.eigvals(jacobian(nominal, xe, float(balance_torque(as_rig(nominal), w))
                                            / nominal.k_m))
            signs.append(np.sign(ev[np.abs(ev.imag) > 0].real.max()))
        assert signs[0] == -signs[1]
    b, c = branch.hopf
    assert b.criticality == c.criticality == "subcritical"  # paper: B and C subcritical
    assert b.u < c.u
    assert abs(paper_routh_hurwitz_margin(nominal, b.omega)) < 1e-14


def test_second_hopf_point_near_the_minimum_of_the_friction_curve(nominal, branch):
    """Paper: C lies approximately where T_cl(omega) has its minimum (viscous friction starts
    to dominate negative damping there)."""
    w = np.linspace(0.5, 6.0, 100001)
    w_min = w[np.argmin(nominal.lower_friction().slip_torque(w))]
    assert branch.hopf[1].omega == pytest.approx(w_min, rel=0.1)


def _normal_form_growth(p, hopf, amplitudes, t_end):
    """d ln|z|/dt = mu + l1 w0 |z|^2 from simulations started at x* + 2 r Re(q), with
    z = <p, x - x*> (the normal-form coordinate to leading order; Kuznetsov 3.5)."""
    from stickslip import simulate

    xs = np.array([hopf.alpha, hopf.omega, hopf.omega])
    a = jacobian(p, xs, hopf.u)
    vals, right = np.linalg.eig(a)
    i = int(np.argmax(vals.imag))
    q = right[:, i]
    vals_t, left = np.linalg.eig(a.T)
    pv = left[:, int(np.argmin(np.abs(vals_t + 1j * vals[i].imag)))]
    pv = pv / np.conj(np.vdot(pv, q))
    period = 2 * np.pi / vals[i].imag
    rate = 50
    points = []
    for r0 in amplitudes:
        traj = simulate(p, hopf.u, t_end, x0=xs + 2 * r0 * q.real, rtol=1e-12, atol=1e-14,
                        rate=rate)
        assert traj.events == ()  # both discs slip throughout: the smooth regime
        z = np.abs((traj.states - xs) @ np.conj(pv))
        n = int(period * rate)
        k = (z.size - 1) // n
        z_avg = z[: k * n].reshape(k, n).mean(axis=1)
        t_avg = traj.t[: k * n].reshape(k, n).mean(axis=1)
        keep = t_avg > 20.0  # after the fast real eigenvalue (-5 1/s) has decayed
        points.append((np.mean(z_avg[keep] ** 2), np.polyfit(t_avg[keep], np.log(z_avg[keep]),
                                                              1)[0]))
    (z1, g1), (z2, g2) = points
    return (g2 - g1) / (z2 - z1)


def test_lyapunov_coefficient_against_simulated_growth(nominal, branch):
    """Independent estimate: the amplitude growth of small oscillations simulated with the
    exact model at u = u_H. Measured: C 0.251924 vs 0.251920; B 0.7073 vs 0.7049 at these
    amplitudes (the estimate converges as the amplitude halves: 0.729, 0.707, 0.704)."""
    b, c = branch.hopf
    est_c = _normal_form_growth(nominal, c, (0.01, 0.02), 400.0)
    assert est_c == pytest.approx(c.lyapunov_coefficient * c.frequency, rel=1e-3)
    est_b = _normal_form_growth(nominal, b, (0.004, 0.008), 400.0)
    assert est_b == pytest.approx(b.lyapunov_coefficient * b.frequency, rel=0.02)


def test_json_keys(tmp_path, branch):
    import json

    path = tmp_path / "eq.json"
    branch.to_json(path)
    data = json.loads(path.read_text())
    assert data["sticking_threshold_u"] == pytest.approx(branch.sticking_threshold_u)
    assert len(data["unstable_omega_interval"]) == 2
    assert {"u", "omega", "frequency", "lyapunov_coefficient", "criticality"} <= set(
        data["hopf"][0])
    assert data["hopf"][0]["criticality"] in ("subcritical", "supercritical")
    row = data["branch"][-1]
    assert {"u", "omega", "alpha", "eigenvalues", "stable"} <= set(row)
    assert len(data["branch"]) == branch.u.size


def test_branch_samples_are_equilibria(nominal, branch):
    pts = ~branch.is_set
    for u, w, a in zip(branch.u[pts], branch.omega[pts], branch.alpha[pts], strict=True):
        f = vector_field(nominal, np.array([a, w, w]), u)
        assert np.max(np.abs(f)) < 1e-12 * (1 + nominal.k_m * abs(u))
    assert branch.u.min() >= 0.0 and branch.u.max() == pytest.approx(5.0)
    frame = branch.to_dataframe()
    assert set(frame["kind"]) == {"set", "point"}


def test_negative_voltages(nominal):
    result = equilibria(nominal, -1.0)
    assert len(result.points) == 1 and result.points[0].omega < 0
    b = equilibrium_branch(nominal, -5.0, 0.0)
    assert len(b.hopf) == 2 and all(h.omega < 0 for h in b.hopf)


def test_non_monotone_balance_has_several_equilibria_and_folds(nominal):
    """Little upper damping lets the Stribeck drop make F(omega) = T_fu + T_fl non-monotone:
    F rises at very low speed (slope b_u + b_l, the Stribeck slope vanishes at 0 for
    delta_sl > 1), falls, then rises again. Between the levels of its local maximum and
    minimum three equilibria coexist; at the folds a real eigenvalue crosses zero (a0 = 0)."""
    p = nominal.replace(b_u=0.01, db_u=0.0)
    w = np.geomspace(1e-9, 1e3, 800001)
    f = balance_torque(as_rig(p), w)
    i_min = int(np.argmin(f))
    i_max = int(np.argmax(f[:i_min]))
    assert 0 < i_max < i_min
    for level in (0.5 * (f[i_max] + f[0]), 0.5 * (f[0] + f[i_min])):
        u = level / p.k_m
        brute = np.flatnonzero(np.diff(np.sign(f - level)))  # independent bracketing
        result = equilibria(p, u)
        assert len(result.points) == brute.size
        np.testing.assert_allclose([e.omega for e in result.points], w[brute], rtol=1e-4)
    assert len(equilibria(p, 0.5 * (f[i_max] + f[0]) / p.k_m).points) == 3  # two below 6 rad/s
    branch = equilibrium_branch(p, 0.0, 2.0)
    folds = sorted((sp for sp in branch.special_points if sp.kind == "fold"),
                   key=lambda sp: sp.omega_l)
    assert len(folds) == 2
    assert folds[0].omega_l == pytest.approx(w[i_max], rel=1e-2)
    assert folds[1].omega_l == pytest.approx(w[i_min], rel=1e-2)
    for fold in folds:
        a2, a1, a0 = paper_characteristic_coefficients(
            p, float(p.upper_friction().slope(fold.omega_l)),
            float(p.lower_friction().slope(fold.omega_l)))
        assert abs(a0) < 1e-10


def test_coulomb_laws_give_coexisting_set_and_slip_equilibria(nominal):
    """With static above kinetic levels, slip equilibria start below the sticking threshold."""
    p = nominal.replace(lower_law=CoulombFriction(static=0.3, kinetic=0.1, viscous=0.01))
    u = 0.5 * ((p.T_su + p.dT_su + 0.1) + (p.T_su + p.dT_su + 0.3)) / p.k_m
    result = equilibria(p, u)
    assert result.set is not None and len(result.points) == 1


def test_bad_range():
    with pytest.raises(InputError, match="u_min < u_max"):
        equilibrium_branch(Parameters.nominal(), 3.0, 1.0)
    with pytest.raises(InputError, match="finite"):
        equilibria(Parameters.nominal(), math.nan)


# -- property-based: any valid parameter set -----------------------------------------------
def _flush(x: float) -> float:
    """Zero for numbers below 1e-300: subnormal parameters (and those whose products are) are
    refused by design (`_validate.finite_parameter`), not a case of these properties."""
    return x if abs(x) > 1e-300 else 0.0


def _ratio(low: float, high: float):
    """A ratio of two parameters (T_cl / T_sl, dT_su / T_su, ...), flushed like them."""
    return st.floats(low, high).map(_flush)


@st.composite
def parameter_sets(draw):
    t_su = draw(st.floats(0.05, 1.0))
    b_u = draw(st.floats(0.01, 5.0))
    t_sl = draw(st.floats(0.05, 1.0))
    return Parameters(
        J_u=draw(st.floats(0.05, 2.0)), k_m=draw(st.floats(0.5, 10.0)), T_su=t_su,
        dT_su=draw(_ratio(-0.9, 0.9)) * t_su, b_u=b_u, db_u=draw(_ratio(-0.9, 0.9)) * b_u,
        k_theta=draw(st.floats(0.01, 1.0)), J_l=draw(st.floats(0.005, 0.5)), T_sl=t_sl,
        T_cl=draw(_ratio(0.0, 1.0)) * t_sl, omega_sl=draw(st.floats(0.1, 5.0)),
        delta_sl=draw(st.floats(0.5, 3.0)), b_l=draw(st.floats(0.0, 0.1).map(_flush)))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params=parameter_sets(), u=st.floats(-8.0, 8.0))
def test_property_equilibria_solve_the_equations_and_stability_agrees(params, u):
    result = equilibria(params, u)
    for eq in result.points:
        f = vector_field(params, eq.x, u)
        scale = abs(params.k_m * u) + params.T_su + params.T_sl
        assert np.max(np.abs(f * np.array([1.0, params.J_u, params.J_l]))) < 1e-12 * scale
        a2, a1, a0 = paper_characteristic_coefficients(params, eq.slope_upper, eq.slope_lower)
        margin = min(a2, a0, a2 * a1 - a0)
        if abs(margin) > 1e-6 * (abs(a2 * a1) + abs(a0) + abs(a2)):
            assert eq.stable == eq.closed_form_stable
        if eq.slope_upper > 0 and abs(eq.slope_lower - eq.threshold) > 1e-9:
            assert eq.closed_form_stable == (eq.slope_lower > eq.threshold)
    if result.set is not None:
        lo_u, hi_u = params.upper_friction().static_interval()
        for alpha in (result.set.alpha_min, result.set.alpha_max):
            assert lo_u - 1e-12 <= params.k_m * u + params.k_theta * alpha <= hi_u + 1e-12
            assert abs(params.k_theta * alpha) <= params.T_sl + 1e-12


# -- chains of more than two inertias -----------------------------------------------------------
def _five_inertias(drive: str):
    """Five inertias, four springs whose stiffnesses and dampers all differ (so that reading
    one spring's number for another's changes the matrix), damping to ground on three,
    Stribeck friction on the middle inertia and the bottom one."""
    from stickslip.friction import StribeckFriction
    from stickslip.rig import Drive, Inertia, Rig, Spring

    mid = StribeckFriction(T_s=0.4, T_c=0.25, omega_s=0.8, delta=1.5, b=0.01)
    bit = StribeckFriction(T_s=1.2, T_c=0.6, omega_s=1.5, delta=2.0, b=0.03)
    return Rig("five", (Inertia("top", 3.0, damping=0.2), Inertia("a", 1.1),
                        Inertia("mid", 0.7, damping=0.05, friction=mid, friction_scale=1.3),
                        Inertia("b", 0.45), Inertia("bit", 0.25, damping=0.01, friction=bit)),
               (Spring(4.0, 0.35), Spring(2.5, 0.07), Spring(6.0, 0.9), Spring(1.7, 0.15)),
               Drive(drive, k_m=2.0 if drive == "voltage" else None))


@pytest.mark.parametrize("case", ["oilwell-4dof", "five-voltage", "five-speed"])
def test_batched_jacobians_of_longer_chains_are_the_compiled_ones_and_newtons(case):
    """Chain.equilibrium_jacobians (the linear structure plus friction slopes, which every
    Hopf search and map uses) against the compiled variational equations
    (Chain.equilibrium_jacobian) and against the Jacobian assembled by hand from Newton's law
    (helpers.chain_jacobian_by_hand), at several speeds, to 1e-12 of max |J|, on chains of
    four and five inertias. The mistake it catches: a spring's damper read from its
    neighbour's (the spring above an inertia for the one below it), which is invisible on two
    inertias (one spring) and moved the Hopf speeds of oilwell-4dof from 0.2428 and 2.765 to
    0.2250 and 2.851 rad/s."""
    from stickslip.rig import Rig

    rig = Rig.builtin("oilwell-4dof") if case == "oilwell-4dof" else \
        _five_inertias(case.split("-")[1])
    chain = Chain.of(rig)
    speeds = np.geomspace(0.05, 12.0, 7)
    batched = chain.equilibrium_jacobians(speeds)
    for omega, jac in zip(speeds, batched, strict=True):
        compiled = chain.equilibrium_jacobian(float(omega))
        by_hand = chain_jacobian_by_hand(rig, float(omega))
        scale = np.abs(compiled).max()
        assert jac.shape == compiled.shape == by_hand.shape
        np.testing.assert_allclose(jac, compiled, rtol=0, atol=1e-12 * scale,
                                   err_msg=f"batched vs compiled at omega = {omega:.4g}")
        np.testing.assert_allclose(jac, by_hand, rtol=0, atol=1e-12 * scale,
                                   err_msg=f"batched vs Newton's law at omega = {omega:.4g}")


def test_oilwell_hopf_speeds_are_where_newtons_jacobian_has_an_imaginary_pair():
    """The Hopf speeds of oilwell-4dof found on the batched Jacobians (hopf_velocities: the
    bialternate determinant refined by Brent's method) are where the Jacobian assembled by
    hand from Newton's law (helpers.chain_jacobian_by_hand, independent of the package's
    linearisations) has a pair of eigenvalues on the imaginary axis (real part below 1e-9 of
    its modulus), crossing it (the real part changes sign 1e-4 rad/s either side). Wrong
    structure (a spring damper read from the neighbouring spring) puts them 0.018 and
    0.086 rad/s off, where the pair's real part is far from zero."""
    from stickslip.analysis.hopf import hopf_velocities
    from stickslip.rig import Rig

    rig = Rig.builtin("oilwell-4dof")
    speeds = hopf_velocities(rig, np.geomspace(1e-2, 20.0, 2001))
    assert len(speeds) == 2  # at 9 263 and 11 339 N m (docs/rigs.md, "Equilibria in the input")

    def critical(omega):
        vals = np.linalg.eigvals(chain_jacobian_by_hand(rig, omega))
        pair = vals[vals.imag > 0]
        return pair[np.argmin(np.abs(pair.real))]

    for omega in speeds:
        lam = critical(omega)
        assert abs(lam.real) < 1e-9 * abs(lam), (omega, lam)
        assert np.sign(critical(omega - 1e-4).real) == -np.sign(critical(omega + 1e-4).real)
