"""Friction laws against the paper's formulas (eqs. (2)-(4)), written out independently."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import (
    AsymmetricCoulombViscousFriction,
    CoulombFriction,
    ParameterError,
    StribeckFriction,
)

V = np.concatenate([-np.logspace(1, -6, 40), np.logspace(-6, 1, 40)])


def paper_lower(p, v):
    """Eq. (4): T_cl(v) = T_cl + (T_sl - T_cl) exp(-|v/omega_sl|^delta_sl) + b_l |v|."""
    t_cl = p.T_cl + (p.T_sl - p.T_cl) * np.exp(-np.abs(v / p.omega_sl) ** p.delta_sl) \
        + p.b_l * np.abs(v)
    return t_cl * np.sign(v)


def paper_upper(p, v):
    """Eq. (3): T_cu(v) = T_su + dT_su sgn(v) + b_u |v| + db_u v."""
    return (p.T_su + p.dT_su * np.sign(v) + p.b_u * np.abs(v) + p.db_u * v) * np.sign(v)


def test_lower_law_matches_eq4(nominal):
    law = nominal.lower_friction()
    np.testing.assert_allclose(law.slip_torque(V), paper_lower(nominal, V), rtol=1e-14)
    assert law.static_interval() == (-nominal.T_sl, nominal.T_sl)


def test_upper_law_matches_eq3(nominal):
    law = nominal.upper_friction()
    np.testing.assert_allclose(law.slip_torque(V), paper_upper(nominal, V), rtol=1e-14)
    lo, hi = law.static_interval()
    assert hi == pytest.approx(nominal.T_su + nominal.dT_su, rel=1e-15)  # T_cu(0+)
    assert lo == pytest.approx(-(nominal.T_su - nominal.dT_su), rel=1e-15)  # -T_cu(0-)


@pytest.mark.parametrize("law_name", ["lower", "upper"])
def test_slope_against_central_differences(nominal, law_name):
    law = nominal.lower_friction() if law_name == "lower" else nominal.upper_friction()
    v = V[np.abs(V) > 1e-3]
    h = 1e-6 * np.maximum(1.0, np.abs(v))
    fd = (law.slip_torque(v + h) - law.slip_torque(v - h)) / (2 * h)
    np.testing.assert_allclose(law.slope(v), fd, rtol=1e-6, atol=1e-8)


def test_set_valued_at_zero(nominal):
    law = nominal.lower_friction()
    assert np.isnan(law.slip_torque(0.0))
    assert law.kinetic_limits() == pytest.approx((-nominal.T_sl, nominal.T_sl))


def test_branch_continuation_is_smooth_across_zero(nominal):
    law = nominal.lower_friction()
    v = np.array([-1e-4, 0.0, 1e-4])
    torque = law.branch_torque(v, 1)
    # the positive branch continued to v < 0 stays near T_s (even Stribeck part, odd viscous)
    assert torque == pytest.approx(nominal.T_sl + nominal.b_l * v, abs=1e-6)


def test_coulomb_static_above_kinetic():
    law = CoulombFriction(static=0.3, kinetic=0.1, viscous=0.02)
    assert law.static_interval() == (-0.3, 0.3)
    np.testing.assert_allclose(law.slip_torque([-2.0, 2.0]), [-0.14, 0.14])


@pytest.mark.parametrize("make,match", [
    (lambda: CoulombFriction(static=0.1, kinetic=0.2), "static level"),
    (lambda: CoulombFriction(static=0.3, kinetic=-0.1), ">= 0"),
    (lambda: CoulombFriction(static=0.3, kinetic=0.1, viscous=-1.0), "viscous"),
    (lambda: StribeckFriction(T_s=0.3, T_c=0.1, omega_s=0.0, delta=2.0, b=0.0), "Stribeck"),
    (lambda: AsymmetricCoulombViscousFriction(T_s=0.3, dT_s=0.4, b=1.0, db=0.0), ">= 0"),
    (lambda: StribeckFriction(T_s=float("nan"), T_c=0.1, omega_s=1.0, delta=2.0, b=0.0),
     "finite"),
])
def test_law_validation(make, match):
    with pytest.raises(ParameterError, match=match):
        make()
