"""Friction laws against the paper's formulas (eqs. (2)-(4)), written out independently."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import (
    AsymmetricCoulombViscousFriction,
    CoulombFriction,
    InputError,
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


# -- extended, tabulated and custom laws ---------------------------------------------------
from stickslip import Parameters  # noqa: E402
from stickslip.friction import (  # noqa: E402
    CustomFriction,
    ExtendedStribeckFriction,
    TabulatedFriction,
    friction_law_from_dict,
)


def test_extended_stribeck_slope_and_smoothness(nominal):
    law = ExtendedStribeckFriction.from_stribeck(nominal.lower_friction(), low_slope=0.05,
                                                 low_velocity=0.1, knee_slope=0.01,
                                                 knee_omega=2.0, knee_width=0.5)
    v = np.concatenate([np.linspace(0.01, 6.0, 3001)])
    h = 1e-6
    fd = (law.slip_torque(v + h) - law.slip_torque(v - h)) / (2 * h)
    np.testing.assert_allclose(law.slope(v), fd, rtol=0, atol=2e-7)
    # C2 across the knee: second differences of the slope stay bounded
    s = law.slope(np.linspace(1.9, 2.6, 7001))
    assert np.max(np.abs(np.diff(s, 2))) < 1e-7
    # the low-velocity term keeps the static level and leaves high speeds unchanged
    assert law.static_interval() == nominal.lower_friction().static_interval()
    base = ExtendedStribeckFriction.from_stribeck(nominal.lower_friction(), knee_slope=0.01,
                                                  knee_omega=2.0, knee_width=0.5)
    np.testing.assert_allclose(law.slip_torque([3.0, 5.0]), base.slip_torque([3.0, 5.0]),
                               atol=1e-15)
    assert float(law.slope(1e-9)) == pytest.approx(nominal.b_l + 0.05, rel=1e-6)


def test_extended_stribeck_rejects_non_dissipative_low_term(nominal):
    with pytest.raises(ParameterError, match="oppose the motion"):
        ExtendedStribeckFriction.from_stribeck(nominal.lower_friction(), low_slope=-20.0,
                                               low_velocity=0.1)


def test_tabulated_pchip_equals_scipy():
    from scipy.interpolate import PchipInterpolator

    x = [0.0, 0.2, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0]
    y = [0.25, 0.2, 0.15, 0.1, 0.08, 0.085, 0.1, 0.13]
    law = TabulatedFriction(tuple(x), tuple(y), static=0.3)
    v = np.linspace(1e-6, 7.99, 5000)
    reference = PchipInterpolator(x, y)
    np.testing.assert_allclose(law.slip_torque(v), reference(v), atol=1e-14)
    np.testing.assert_allclose(law.slope(v), reference.derivative()(v), atol=1e-12)
    np.testing.assert_allclose(law.slip_torque(-v), -reference(v), atol=1e-14)
    assert law.static_interval() == (-0.3, 0.3)
    # linear extension with the end slope beyond the table
    end_slope = float(reference.derivative()(8.0))
    assert float(law.slip_torque(10.0)) == pytest.approx(0.13 + 2.0 * end_slope, rel=1e-12)
    spline = TabulatedFriction(tuple(x), tuple(y), static=0.3, interpolation="spline")
    np.testing.assert_allclose(spline.slip_torque(np.array(x[1:])), y[1:], atol=1e-14)


@pytest.mark.parametrize("kwargs,match", [
    (dict(omega=(0.1, 1.0), torque=(0.2, 0.1)), "start at 0"),
    (dict(omega=(0.0, 1.0, 0.5), torque=(0.2, 0.1, 0.1)), "increase strictly"),
    (dict(omega=(0.0, 1.0), torque=(0.2, -0.1)), ">= 0"),
    (dict(omega=(0.0, 1.0), torque=(0.2, 0.1), static=0.1), "static level"),
    (dict(omega=(0.0, 1.0, 2.0), torque=(0.2, 0.3, 0.1)), "must not fall at its last"),
    (dict(omega=(0.0, 1.0), torque=(0.2, 0.1), interpolation="akima"), "interpolation"),
])
def test_tabulated_validation(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        TabulatedFriction(**kwargs)


def test_new_laws_round_trip_through_toml(tmp_path, nominal):
    for law in (ExtendedStribeckFriction.from_stribeck(nominal.lower_friction(),
                                                       low_slope=0.1, low_velocity=0.1),
                TabulatedFriction((0.0, 1.0, 2.0), (0.25, 0.1, 0.12), static=0.3)):
        p = nominal.replace(lower_law=law)
        path = tmp_path / "p.toml"
        p.to_toml(path)
        back = Parameters.from_toml(path)
        v = np.linspace(0.01, 3.0, 50)
        np.testing.assert_array_equal(back.lower_friction().slip_torque(v), law.slip_torque(v))
        assert friction_law_from_dict(law.to_dict()).to_dict() == law.to_dict()


class _PythonStribeck(CustomFriction):
    """A user-defined law: the paper's Stribeck law written out in Python."""

    def __init__(self, p):
        self.p = p

    def branch(self, v, side):
        p = self.p
        x = side * v
        e = np.exp(-abs(x / p.omega_sl) ** p.delta_sl)
        magnitude = p.T_cl + (p.T_sl - p.T_cl) * e + p.b_l * x
        r = abs(x) / p.omega_sl
        de = -p.delta_sl * r ** (p.delta_sl - 1) * e / p.omega_sl * (1 if x >= 0 else -1)
        return side * magnitude, (p.T_sl - p.T_cl) * de + p.b_l

    def static_limits(self):
        return self.p.T_sl, self.p.T_sl


def test_custom_python_law_runs_every_analysis(nominal):
    from stickslip import equilibria, equilibrium_branch, simulate

    custom = nominal.replace(lower_law=_PythonStribeck(nominal))
    a = simulate(custom, 1.0, 20.0)
    b = simulate(nominal, 1.0, 20.0)
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-9)
    assert [e.time for e in a.events] == pytest.approx([e.time for e in b.events], abs=1e-9)
    assert equilibria(custom, 2.0).points[0].omega == pytest.approx(
        equilibria(nominal, 2.0).points[0].omega, rel=1e-12)
    hopf_custom = [h.u for h in equilibrium_branch(custom, 0.0, 3.0).hopf]
    hopf_nominal = [h.u for h in equilibrium_branch(nominal, 0.0, 3.0).hopf]
    assert hopf_custom == pytest.approx(hopf_nominal, rel=1e-10)
    with pytest.raises(InputError, match="cannot be written"):
        custom.to_toml_string()


def test_breakaway_stribeck_holds_more_in_stick_than_the_curve_at_zero_plus(tmp_path):
    """The static level is T_s + breakaway, the slip curve starts at T_s (closed form of the
    law's definition); breakaway = 0 is the Stribeck law; the law reads back from its dict;
    a negative breakaway is refused."""
    from stickslip.errors import ParameterError
    from stickslip.friction import (
        BreakawayStribeckFriction,
        StribeckFriction,
        friction_law_from_dict,
    )

    law = BreakawayStribeckFriction(T_s=2.0, T_c=1.0, omega_s=3.0, delta=1.5, b=0.1,
                                    breakaway=0.5)
    assert law.static_interval() == pytest.approx((-2.5, 2.5))
    v = np.array([1e-9, 0.7, 3.0, 10.0])
    expected = 1.0 + 1.0 * np.exp(-(v / 3.0) ** 1.5) + 0.1 * v
    np.testing.assert_allclose(law.slip_torque(v), expected, rtol=1e-12)
    np.testing.assert_allclose(law.slip_torque(-v), -expected, rtol=1e-12)
    plain = BreakawayStribeckFriction(2.0, 1.0, 3.0, 1.5, 0.1)
    assert plain.compiled()[1].tolist() == StribeckFriction(2.0, 1.0, 3.0, 1.5, 0.1
                                                             ).compiled()[1].tolist()
    assert friction_law_from_dict(law.to_dict()) == law
    with pytest.raises(ParameterError, match="breakaway"):
        BreakawayStribeckFriction(2.0, 1.0, 3.0, 1.5, 0.1, breakaway=-0.1)
    from stickslip.rig import Drive, Inertia, Rig, Spring

    rig = Rig("b", (Inertia("top", 1.0), Inertia("bit", 0.1, friction=law)), (Spring(2.0),),
              Drive("speed"))
    rig.to_toml(tmp_path / "b.toml")
    assert Rig.from_toml(tmp_path / "b.toml") == rig
    assert rig.get("bit.friction.breakaway") == 0.5
