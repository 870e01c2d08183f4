"""The rig data model (issue 13): TOML round trips, parameter paths, validation messages.

References: the built-in rigs are Table 1 of the paper (``Parameters.nominal``) and
``../shared/reference/rigs.md`` §1 (oilwell-4dof); a bad rig file must give one line naming the
file, the element and the field (issue 13, "Bad input").
"""

from __future__ import annotations

import math
import re
import tomllib

import pytest

from stickslip import CoulombFriction, Parameters, StribeckFriction, TabulatedFriction
from stickslip.errors import InputError, ParameterError
from stickslip.friction import BitRockFriction, ExtendedStribeckFriction
from stickslip.model import CompiledModel
from stickslip.paths import ParameterPath
from stickslip.rig import TABLE_1_PATHS, Drive, Inertia, Rig, Spring

BUILTINS = ("paper", "oilwell-4dof")


# -- built-ins ----------------------------------------------------------------------------------
def test_paper_rig_is_table_1(nominal):
    """Rig.builtin("paper") carries Table 1 exactly (Parameters.nominal) and converts back."""
    rig = Rig.builtin("paper")
    assert rig.names == ("upper", "lower") and rig.drive.kind == "voltage"
    assert rig.to_parameters() == nominal
    assert rig == Rig.from_parameters(nominal)


def test_oilwell_rig_is_the_published_parameter_set():
    """oilwell-4dof against the table of rigs.md §1 (Cheng, Wu & Chen 2018, after
    Navarro-Lopez & Cortes 2007): inertias, stiffnesses, dampers, W_ob, R_b, and the bit law
    mu_c + (mu_s - mu_c) exp(-gamma_b |omega| / v_f) as a Stribeck law with omega_s =
    v_f / gamma_b, delta = 1, b = 0, scaled by W_ob R_b."""
    rig = Rig.builtin("oilwell-4dof")
    assert rig.names == ("table", "pipe", "collar", "bit")
    assert [i.J for i in rig.inertias] == [930.0, 2782.25, 750.0, 471.9698]
    assert [s.k for s in rig.springs] == [698.063, 1080.0, 907.48]
    assert [s.c for s in rig.springs] == [139.6126, 190.0, 181.49]
    assert [i.damping for i in rig.inertias] == [425.0, 0.0, 0.0, 50.0]
    bit = rig.inertias[-1]
    assert (bit.normal_force, bit.radius) == (97347.0, 0.155575)
    assert bit.friction == StribeckFriction(T_s=0.8, T_c=0.5, omega_s=1.0 / 0.9, delta=1.0,
                                            b=0.0)
    assert bit.torque_scale == pytest.approx(97347.0 * 0.155575, rel=1e-15)
    assert rig.drive == Drive("torque") and rig.friction_indices == (3,)


def test_unknown_builtin_names_the_builtins():
    with pytest.raises(InputError, match="paper, oilwell-4dof"):
        Rig.builtin("oilwell")


# -- TOML round trips ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_toml_round_trip(tmp_path, name):
    """from_toml(to_toml(rig)) == rig for both built-ins (floats written with repr: exact),
    through a file and through to_dict/from_dict; writing the reloaded rig gives the same
    text (the format is stable)."""
    rig = Rig.builtin(name)
    path = tmp_path / f"{name}.toml"
    rig.to_toml(path)
    again = Rig.from_toml(path)
    assert again == rig
    assert again.to_toml_string() == rig.to_toml_string() == path.read_text()
    assert Rig.from_dict(rig.to_dict()) == rig
    assert Rig.from_dict(tomllib.loads(rig.to_toml_string())) == rig
    assert Rig.load(name) == rig and Rig.load(str(path)) == rig


def all_features_rig(description: str = 'a "quoted" \\ backslash, a\ttab') -> Rig:
    """Every kind of element: a speed drive, damping to ground, damped springs, friction
    laws of six kinds, normal force, radius and friction scale, floats that need all 17
    digits."""
    return Rig("all_features", (
        Inertia("top", 0.1 + 0.2),
        Inertia("m1", 1.0 / 3.0, damping=1e-17,
                friction=BitRockFriction(a=0.024, b1=1.91, b2=8.5, b3=5.47),
                normal_force=1e5, radius=0.1, friction_scale=0.7),
        Inertia("m2", 2.0, friction=TabulatedFriction((0.0, 1.0, 2.0), (0.3, 0.2, 0.25),
                                                      static=0.4)),
        Inertia("m3", 2.0, friction=CoulombFriction(static=0.3, kinetic=0.2, viscous=0.01)),
        Inertia("m4", 1.5, friction=ExtendedStribeckFriction(0.3, 0.1, 0.5, 2.0, 0.01,
                                                             low_slope=0.02)),
        Inertia("m5", 1.0, damping=0.3, friction=StribeckFriction(0.3, 0.1, 0.5, 2.0, 0.01)),
    ), (Spring(1e3, 0.5), Spring(2.0), Spring(3.0, 1e-300), Spring(4.0), Spring(5.0)),
        Drive("speed"), description=description)


def test_all_features_toml_round_trip(tmp_path):
    rig = all_features_rig()
    rig.to_toml(tmp_path / "rig.toml")
    again = Rig.from_toml(tmp_path / "rig.toml")
    assert again == rig
    assert again.description == rig.description
    assert CompiledModel.from_rig(again).rf.tolist() == CompiledModel.from_rig(rig).rf.tolist()
    assert CompiledModel.from_rig(again).lc.tolist() == CompiledModel.from_rig(rig).lc.tolist()


def test_description_with_a_line_break_round_trips(tmp_path):
    """A description of two lines must come back from the file it is written to.

    Guards a fixed bug: ``_io.toml_value`` escaped only backslashes and double quotes, so a
    newline went raw into a basic TOML string, which TOML forbids, and ``Rig.from_toml``
    rejected the file ``Rig.to_toml`` had written ("Illegal character '\\n'").
    """
    rig = all_features_rig("two lines:\nthe second one")
    rig.to_toml(tmp_path / "rig.toml")
    assert Rig.from_toml(tmp_path / "rig.toml").description == rig.description


# -- paths --------------------------------------------------------------------------------------
OILWELL_PATHS = {
    # path: (value in rigs.md §1, where it lives)
    "bit.normal_force": 97347.0,
    "bit.radius": 0.155575,
    "bit.J": 471.9698,
    "bit.damping": 50.0,
    "table.damping": 425.0,
    "bit.friction.T_s": 0.8,
    "bit.friction.T_c": 0.5,
    "bit.friction.omega_s": 1.0 / 0.9,
    "bit.friction.scale": 1.0,
    "spring2.k": 1080.0,
    "spring3.c": 181.49,
}


@pytest.mark.parametrize("path", sorted(OILWELL_PATHS))
def test_get_and_replace_every_kind_of_path(path):
    """get reads the published number; replace_path returns a new rig with that number
    changed (and nothing else), the original untouched (rigs are frozen), and the compiled
    arrays follow (e.g. normal force and friction scale enter s = W R scale)."""
    rig = Rig.builtin("oilwell-4dof")
    assert rig.get(path) == pytest.approx(OILWELL_PATHS[path], rel=1e-15)
    value = 0.75 * OILWELL_PATHS[path] if path != "bit.friction.T_c" else 0.6
    new = rig.replace_path(path, value)
    assert new.get(path) == value
    assert rig.get(path) == pytest.approx(OILWELL_PATHS[path], rel=1e-15)
    for other in rig.paths():
        if other != path and not math.isnan(rig.get(other)):
            assert new.get(other) == rig.get(other), other
    if path in ("bit.normal_force", "bit.radius", "bit.friction.scale"):
        bit = new.inertias[-1]
        expected = bit.normal_force * bit.radius * bit.friction_scale
        assert CompiledModel.from_rig(new).rf[-1] == pytest.approx(expected, rel=1e-15)


def test_drive_path_on_the_paper_rig(nominal):
    rig = Rig.builtin("paper")
    assert rig.get("drive.k_m") == nominal.k_m
    assert rig.replace_path("drive.k_m", 5.0).drive == Drive("voltage", k_m=5.0)
    assert CompiledModel.from_rig(rig.replace_path("drive.k_m", 5.0)).rf[0] == 5.0


@pytest.mark.parametrize("name", sorted(TABLE_1_PATHS))
def test_table_1_aliases_on_the_paper_rig(nominal, name):
    """Every Table 1 name is a path on the paper rig with the number of Parameters.nominal,
    and replacing it gives the rig of Parameters.replace (same Parameters back)."""
    rig = Rig.builtin("paper")
    assert name in rig.aliases()
    assert rig.get(name) == getattr(nominal, name)
    assert rig.get(TABLE_1_PATHS[name]) == getattr(nominal, name)
    value = getattr(nominal, name) * 1.1 if name not in ("dT_su", "db_u") else \
        getattr(nominal, name) * 0.9
    assert rig.replace_path(name, value).to_parameters() == nominal.replace(**{name: value})


def test_every_listed_path_can_be_read_and_written_back():
    for name in BUILTINS:
        rig = Rig.builtin(name)
        for path in rig.paths():
            value = rig.get(path)
            if math.isnan(value):  # an unset normal force or radius: set it
                assert path.endswith((".normal_force", ".radius"))
                assert rig.replace_path(path, 2.0).get(path) == 2.0
            else:
                assert rig.replace_path(path, value) == rig, path


def test_aliases_only_on_the_reference_layout():
    assert Rig.builtin("oilwell-4dof").aliases() == {}
    with pytest.raises(InputError, match="unknown parameter path 'T_sl'"):
        Rig.builtin("oilwell-4dof").get("T_sl")


def test_parameter_path_lens_on_a_rig():
    """ParameterPath sets the input or a rig number on the pair (rig, input)."""
    rig = Rig.builtin("oilwell-4dof")
    path = ParameterPath.on(rig, "bit.normal_force")
    new, u = path.set(rig, 10000.0, 5e4)
    assert u == 10000.0 and new.get("bit.normal_force") == 5e4
    assert path.get(new, u) == 5e4
    assert ParameterPath.on(rig, "input").set(rig, 10000.0, 12000.0) == (rig, 12000.0)
    assert ParameterPath.on(rig, "input").unit(rig) == "N m"
    with pytest.raises(InputError, match="bit.normal_force"):
        ParameterPath.on(rig, "bit.normal_forse")


@pytest.mark.parametrize(("path", "nearest"), [
    ("bit.frictoin.T_s", "bit.friction.T_s"),
    ("bit.Jj", "bit.J"),
    ("spring4.k", "spring3.k"),  # three springs only
    ("bit.normal_forse", "bit.normal_force"),
    ("drill.J", "pipe.J"),
    ("drive.k_m", None),  # a torque drive has no motor constant
    ("pipe.friction.T_s", None),  # the pipe has no friction element
    ("inputs", "input"),
])
def test_unknown_path_names_the_nearest_valid_paths(path, nearest):
    rig = Rig.builtin("oilwell-4dof")
    with pytest.raises(InputError) as info:
        rig.get(path)
    message = str(info.value)
    assert "\n" not in message and repr(path) in message and "oilwell-4dof" in message
    if nearest is not None:
        assert "nearest" in message and nearest in message
    with pytest.raises(InputError):
        rig.replace_path(path, 1.0)


def test_replace_path_validates_the_new_value():
    rig = Rig.builtin("oilwell-4dof")
    with pytest.raises(ParameterError, match="'bit'.J"):
        rig.replace_path("bit.J", -1.0)
    with pytest.raises(ParameterError, match="'bit'.damping"):
        rig.replace_path("bit.damping", -1.0)
    with pytest.raises(ParameterError, match="scale"):
        rig.replace_path("bit.friction.scale", -0.5)
    with pytest.raises(ParameterError, match=">= 0"):
        rig.replace_path("bit.friction.T_s", -0.3)  # a negative static level
    with pytest.raises(InputError, match="bit.J"):
        rig.replace_path("bit.J", math.nan)


# -- validation of rig files --------------------------------------------------------------------
OILWELL_TOML = Rig.builtin("oilwell-4dof").to_toml_string()


def edit(old: str, new: str, text: str = OILWELL_TOML) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


SPRING2 = "[[spring]]\nk = 1080.0  # [N m/rad]\nc = 190.0  # [N m s/rad]\n"

BAD_FILES = {
    # case: (file text, words the one-line message must contain besides the file name)
    "missing_key": (edit("J = 750.0  # [kg m^2/rad]\n", ""), ["collar", "missing", "J"]),
    "missing_drive_kind": (edit('kind = "torque"', ""), ["drive", "missing", "kind"]),
    "unknown_key": (edit('name = "collar"', 'name = "collar"\ncolour = "red"'),
                    ["collar", "unknown", "colour"]),
    "misspelt_key": (edit("damping = 50.0", "dampign = 50.0"),
                     ["bit", "dampign", "did you mean 'damping'"]),
    "misspelt_section": (edit("[drive]", "[drvie]"), ["drvie", "did you mean 'drive'"]),
    "misspelt_law_key": (edit("T_c = 0.5", "T_cc = 0.5"), ["bit", "friction", "T_cc"]),
    "unknown_law": (edit('kind = "stribeck"', 'kind = "stribek"'), ["bit", "stribek"]),
    "zero_J": (edit("J = 750.0", "J = 0.0"), ["collar", "J", "> 0"]),
    "negative_J": (edit("J = 750.0", "J = -750.0"), ["collar", "J", "> 0"]),
    "string_J": (edit("J = 750.0", 'J = "heavy"'), ["collar", "J", "number"]),
    "negative_damping": (edit("damping = 50.0", "damping = -50.0"), ["bit", "damping", ">= 0"]),
    "negative_normal_force": (edit("normal_force = 97347.0", "normal_force = -1.0"),
                              ["bit", "normal_force", "> 0"]),
    "duplicate_names": (edit('name = "collar"', 'name = "pipe"'), ["pipe", "unique"]),
    "wrong_spring_count": (edit(SPRING2, ""), ["springs", "3"]),
    "unknown_drive": (edit('kind = "torque"', 'kind = "torq"'), ["drive", "kind", "torq"]),
    "k_m_on_torque_drive": (edit('kind = "torque"', 'kind = "torque"\nk_m = 2.0'),
                            ["drive", "k_m"]),
    "no_inertia_tables": (OILWELL_TOML.split("[[inertia]]")[0], ["missing", "inertia"]),
    "empty_inertia_list": ('name = "x"\ninertia = []\n[drive]\nkind = "torque"\n',
                           ["inertia"]),
    "speed_drive_on_one_inertia": ('name = "x"\n[drive]\nkind = "speed"\n[[inertia]]\n'
                                   'name = "m"\nJ = 1.0\n', ["drive", "speed", "two"]),
    "not_toml": ('name = "x"\n[drive\n', ["not valid TOML", "line 2"]),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_rig_file_is_one_line_naming_file_element_and_field(tmp_path, case):
    text, words = BAD_FILES[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        Rig.from_toml(path)
    message = str(info.value)
    assert "\n" not in message
    assert str(path) in message
    for word in words:
        assert word in message, (word, message)


# Springs and friction laws: the element must be named too, not only the file.
BAD_ELEMENTS = {
    "zero_k": (edit("k = 1080.0", "k = 0.0"), r"spring ?2\b", "k"),
    "negative_k": (edit("k = 1080.0", "k = -1080.0"), r"spring ?2\b", "k"),
    "negative_spring_damping": (edit("c = 190.0", "c = -190.0"), r"spring ?2\b", "c"),
    "stribeck_negative_static": (edit("T_s = 0.8", "T_s = -0.8"), r"\bbit\b", "T_s"),
    "coulomb_negative_static": (edit('kind = "stribeck"\nT_s = 0.8\nT_c = 0.5\n'
                                     'omega_s = 1.1111111111111112\ndelta = 1.0\nb = 0.0',
                                     'kind = "coulomb"\nstatic = -0.5\nkinetic = 0.0'),
                                r"\bbit\b", "static"),
    "bit_rock_negative_static": (edit('kind = "stribeck"\nT_s = 0.8\nT_c = 0.5\n'
                                      'omega_s = 1.1111111111111112\ndelta = 1.0\nb = 0.0',
                                      'kind = "bit_rock"\na = 0.3\nb1 = 1.9\nb2 = 8.5\n'
                                      'b3 = 5.5\nstatic = -1.0'), r"\bbit\b", "static"),
}


@pytest.mark.parametrize("case", sorted(BAD_ELEMENTS))
def test_bad_spring_or_law_in_a_rig_file_names_the_element(tmp_path, case):
    """A non-positive k, a negative spring damping or a friction law with a negative static
    level: one line naming the file, the element (``spring 2`` / ``spring2``, or the inertia
    ``bit``) and the field.

    Guards two bugs fixed in 3eea0ce: a spring's error named only ``spring.k`` (not which of
    the springs), and a friction law's own ``ParameterError`` lost the inertia and, for the
    Stribeck family, named the internal branch array instead of ``T_s`` / ``static``.
    """
    text, element, field = BAD_ELEMENTS[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        Rig.from_toml(path)
    message = str(info.value)
    assert "\n" not in message
    assert str(path) in message
    assert re.search(element, message), f"element {element!r} not named in: {message}"
    assert re.search(rf"\b{field}\b", message), f"field {field!r} not named in: {message}"


def test_bad_elements_in_python():
    """The same rules when a rig is built in Python: ParameterError naming the field."""
    with pytest.raises(ParameterError, match="'m'.J"):
        Inertia("m", 0.0)
    with pytest.raises(ParameterError, match="'m'.damping"):
        Inertia("m", 1.0, damping=-1.0)
    with pytest.raises(ParameterError, match="name"):
        Inertia("1m", 1.0)
    with pytest.raises(ParameterError, match="k"):
        Spring(0.0)
    with pytest.raises(ParameterError, match="c"):
        Spring(1.0, c=-0.1)
    with pytest.raises(ParameterError, match="unique"):
        Rig("r", (Inertia("a", 1.0), Inertia("a", 2.0)), (Spring(1.0),), Drive("torque"))
    with pytest.raises(ParameterError, match="at least one inertia"):
        Rig("r", (), (), Drive("torque"))
    with pytest.raises(ParameterError, match="two inertias"):
        Rig("r", (Inertia("a", 1.0),), (), Drive("speed"))
    with pytest.raises(ParameterError, match="needs 1 springs"):
        Rig("r", (Inertia("a", 1.0), Inertia("b", 1.0)), (), Drive("torque"))
    with pytest.raises(ParameterError, match="k_m"):
        Drive("voltage")
    with pytest.raises(ParameterError, match="friction"):  # the kinematic top cannot slip
        Rig("r", (Inertia("a", 1.0, friction=CoulombFriction(0.3, 0.2)), Inertia("b", 1.0)),
            (Spring(1.0),), Drive("speed"))
    with pytest.raises(ParameterError, match="static"):
        BitRockFriction(a=0.3, b1=1.0, b2=1.0, b3=1.0, static=-1.0)


def test_missing_file_and_non_utf8_file(tmp_path):
    with pytest.raises(InputError, match="cannot read rig file"):
        Rig.from_toml(tmp_path / "absent.toml")
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "caf\u00e9"\n'.encode("latin-1"))
    with pytest.raises(InputError, match="not UTF-8"):
        Rig.from_toml(path)


def test_parameters_path_and_rig_path_agree_on_the_same_number(nominal):
    """ParameterPath on Parameters and on the paper rig read the same numbers (Table 1
    names and rig paths)."""
    rig = Rig.builtin("paper")
    for name in TABLE_1_PATHS:
        assert ParameterPath.on(nominal, name).get(nominal) == \
            ParameterPath.on(rig, name).get(rig)
    assert ParameterPath.on(nominal, "lower.friction.scale").get(nominal) == 1.0
    assert isinstance(Parameters.nominal(), Parameters)
