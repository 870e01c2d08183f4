"""Parameters: Table 1, validation rules, TOML round trip."""

from __future__ import annotations

import math

import pytest

from stickslip import CoulombFriction, InputError, ParameterError, Parameters
from stickslip.params import TABLE_FIELDS

# Table 1 of the paper (its provenance, value by value: docs/model.md)
TABLE_1 = dict(J_u=0.4765, k_m=4.3228, T_su=0.37975, dT_su=-0.00575, b_u=2.4245, db_u=-0.0084,
               k_theta=0.0775, J_l=0.0414, T_sl=0.2781, T_cl=0.0473, omega_sl=1.4302,
               delta_sl=2.0575, b_l=0.0105)


def test_nominal_is_table_1(nominal):
    assert TABLE_FIELDS == tuple(TABLE_1)
    for name, value in TABLE_1.items():
        assert getattr(nominal, name) == value


def test_frozen(nominal):
    with pytest.raises(AttributeError):
        nominal.J_u = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("field,value,rule", [
    ("J_u", 0.0, "> 0"), ("J_l", -1.0, "> 0"), ("k_m", 0.0, "> 0"), ("k_theta", -0.1, "> 0"),
    ("omega_sl", 0.0, "> 0"), ("delta_sl", -2.0, "> 0"),
    ("J_u", math.nan, "finite"), ("b_l", math.inf, "finite"), ("T_sl", "0.3", "real number"),
    ("T_cl", -0.01, ">= 0"), ("T_sl", 0.04, "T_cl"), ("dT_su", 0.5, "T_su"),
    ("dT_su", -0.38, "T_su"), ("db_u", 2.5, "dissipative"), ("b_l", -1e-3, "dissipative"),
])
def test_validation_names_field_value_rule(nominal, field, value, rule):
    with pytest.raises(ParameterError) as info:
        nominal.replace(**{field: value})
    err = info.value
    assert err.field == field
    assert rule in str(err)
    assert repr(value) in str(err) or str(value) in str(err)


def test_replace_unknown_field(nominal):
    with pytest.raises(ParameterError, match="unknown parameter"):
        nominal.replace(J_x=1.0)


def test_replace_changes_one_field(nominal):
    changed = nominal.replace(b_l=0.02)
    assert changed.b_l == 0.02
    assert changed.J_u == nominal.J_u
    assert nominal.b_l == 0.0105


def test_integers_are_accepted_as_floats():
    p = Parameters(**{**TABLE_1, "J_u": 1})
    assert isinstance(p.J_u, float) and p.J_u == 1.0


def test_toml_round_trip(tmp_path, nominal):
    path = tmp_path / "p.toml"
    nominal.to_toml(path)
    assert Parameters.from_toml(path) == nominal
    text = path.read_text()
    assert "[kg m^2/rad]" in text and "k_theta = 0.0775" in text


def test_toml_round_trip_with_law(tmp_path, nominal):
    p = nominal.replace(lower_law=CoulombFriction(static=0.3, kinetic=0.1, viscous=0.01))
    path = tmp_path / "p.toml"
    p.to_toml(path)
    back = Parameters.from_toml(path)
    assert back == p
    assert back.lower_friction() == CoulombFriction(0.3, 0.1, 0.01)


def test_toml_unknown_and_missing_keys(tmp_path, nominal):
    text = nominal.to_toml_string()
    bad = tmp_path / "unknown.toml"
    bad.write_text(text + "J_x = 1.0\n")
    with pytest.raises(InputError, match="unknown parameter.*J_x"):
        Parameters.from_toml(bad)
    missing = tmp_path / "missing.toml"
    missing.write_text("\n".join(line for line in text.splitlines()
                                 if not line.startswith("b_l")))
    with pytest.raises(InputError, match="missing parameter.*b_l"):
        Parameters.from_toml(missing)


def test_toml_invalid_value_names_file(tmp_path, nominal):
    path = tmp_path / "neg.toml"
    path.write_text(nominal.to_toml_string().replace("J_l = 0.0414", "J_l = -0.0414"))
    with pytest.raises(ParameterError, match=r"J_l.*neg\.toml"):
        Parameters.from_toml(path)


def test_toml_syntax_error(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("J_u = = 3\n")
    with pytest.raises(InputError, match="not valid TOML"):
        Parameters.from_toml(path)


def test_toml_unknown_law_kind(tmp_path, nominal):
    path = tmp_path / "law.toml"
    path.write_text(nominal.to_toml_string() + '\n[lower_law]\nkind = "magic"\n')
    with pytest.raises(InputError, match="unknown friction law kind 'magic'"):
        Parameters.from_toml(path)
