"""Drill strings from the well (issue 30, items 1, 2 and 4): the description, its units, its
discretisation into a rig, the string-level parameter paths, and bad input.

Evidence:

* the nodes' static friction levels add up to int_0^L F_c dx of the survey to 1e-9 relative,
  against an independent adaptive quadrature of F_c = mu sin(inc) rho g A r_o written here
  from strings.md section 1 (the likely wrong codes: the contact radius ID/2, the area
  pi OD^2/4, the inclination read as radians, a share lost where the top's and the bit's
  shares move to their neighbours, an element straddling a section boundary);
* every node's law is the project's Stribeck law with static level its share, kinetic f_rat
  times it, exponent 1, no viscous term, and its damping k_t times its string inertia;
* Well A (strings.md section 2): tau_bar(0) = 16 720 N m from the closed form of its survey,
  written out here by hand;
* a file with units ("8000 ft", "5.5 in", "61 GPa", "60 rpm") gives the same rig as the same
  numbers in SI; "5 1/2 in" is refused (pint would read 2.5 in);
* string-level paths rebuild every node they feed; a node's path makes a plain rig;
* bad input: one line naming the file, the row and the field, exit 2, nothing written.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from scipy.integrate import quad

from stickslip import ParameterPath
from stickslip.cli import main
from stickslip.drillstring import DrillString, read_survey_csv, well_a
from stickslip.errors import InputError
from stickslip.friction import StribeckFriction
from stickslip.rig import Rig

#: Well A, strings.md section 2
L_PIPE, L_BHA = 2270.0, 230.0
PIPE = (0.146529, 0.123024, 61e9)
BHA = (0.17815, 0.10919, 67e9)
RHO, G_ACC, MU = 7850.0, 9.81, 0.5

#: a test well with units in the file, a three-station build and a Coulomb contact law
WELL_TOML = """
name = "test-well"
[string]
elements = 40
k_t = "0.2 1/s"
[[string.section]]
name = "dp"
length = "6500 ft"
OD = "5.5 in"
ID = "4.778 in"
material = "steel"
[[string.section]]
name = "hwdp"
length = "{hw_length}"
OD = "5 in"
ID = "{hw_id}"
G = "79.3 GPa"
density = "7850 kg/m^3"
[string.survey]
md = [0, "600 m", "1500 m", "{depth}"]
inclination = [0, 0, 45, "{last_inc}"]
[string.friction]
mu = 0.3
law = "stribeck"
f_rat = 0.6
omega_s = "{omega_s}"
[string.top_drive]
J = "2000 kg m^2"
controller = "pi"
K_p = 30000
K_i = 80000
tau_max = "60 kN m"
"""
GOOD = {"hw_length": "400 m", "hw_id": "3 in", "depth": "2381.2 m", "last_inc": 80,
        "omega_s": "9.549296585513721 rpm"}


def well_text(**changes: str) -> str:
    return WELL_TOML.format(**{**GOOD, **changes})


def reference_integral(string: DrillString) -> float:
    """int_0^L mu sin(inc(x)) rho g A(x) r_o(x) dx by adaptive quadrature, split at the
    section boundaries and survey stations (written from strings.md section 1, independent of
    the package's exact piecewise integral)."""
    total, top = 0.0, 0.0
    md = np.array(string.survey.md)
    inc = np.array(string.survey.inclination)
    for s in string.sections:
        bottom = top + s.length
        area = math.pi / 4.0 * (s.OD ** 2 - s.ID ** 2)
        level = string.friction.mu * s.density * string.g * area * s.OD / 2.0
        cuts = [top, *[m for m in md if top < m < bottom], bottom]
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            value, _ = quad(lambda x, c=level: c * math.sin(np.interp(x, md, inc)), a, b,
                            epsabs=0.0, epsrel=1e-13, limit=200)
            total += value
        top = bottom
    return total


# -- Well A and the discretisation ---------------------------------------------------------
def test_well_a_break_off_torque_is_the_closed_form_of_its_survey():
    """tau_bar(0) of Well A by hand: the pipe's level mu rho g A r_o times int sin(inc) over
    the build (600 m of a linear rise to 60 deg: 600 (1 - cos 60) / (pi/3)) and the 170 m of
    pipe at 60 deg, plus the BHA's level over its 230 m at 60 deg."""
    def level(od, id_):
        return MU * RHO * G_ACC * math.pi / 4 * (od ** 2 - id_ ** 2) * od / 2

    build = 600.0 * (1 - math.cos(math.pi / 3)) / (math.pi / 3)
    by_hand = (level(*PIPE[:2]) * (build + 170.0 * math.sin(math.pi / 3))
               + level(*BHA[:2]) * 230.0 * math.sin(math.pi / 3))
    string = well_a()
    assert string.break_off_torque() == pytest.approx(by_hand, rel=1e-12)
    assert by_hand == pytest.approx(16720.0, abs=1.0)  # the number docs/strings.md quotes
    rig = Rig.builtin("well-a")
    assert rig.string == string and rig.n == 101 and rig.drive.controlled


@pytest.mark.parametrize("elements", [1, 7, 100, 333])
def test_node_shares_add_up_to_the_integral_of_the_contact_friction(elements):
    """The nodes' static levels (their laws' T_s) add up to int F_c of Well A's survey to
    1e-9 relative, at any refinement (7 and 333 elements put nodes off the survey stations);
    the section boundary at 2270 m is a node; no node but the top carries a share that is not
    its own half elements' (the top's goes to the node below)."""
    string = dataclasses.replace(well_a(), elements=elements)
    rig = string.discretise()
    levels = [i.friction.T_s for i in rig.inertias if i.friction is not None]
    reference = reference_integral(string)
    assert sum(levels) == pytest.approx(reference, rel=1e-9)
    d = string.discretisation
    assert np.isin(L_PIPE, d.x) or elements == 1 and d.x.size == 3
    assert d.x[0] == 0.0 and d.x[-1] == L_PIPE + L_BHA
    assert np.all(np.diff(d.x) > 0)
    expected = d.cell_shares.copy()
    expected[1] += expected[0]
    expected[0] = 0.0
    np.testing.assert_array_equal(d.shares, expected)
    # each node's half elements, integrated independently
    for j in (1, d.x.size // 2, d.x.size - 1):
        lo = 0.5 * (d.x[j - 1] + d.x[j])
        hi = 0.5 * (d.x[j] + d.x[j + 1]) if j + 1 < d.x.size else d.x[j]
        own = string.friction_integral(lo, min(hi, L_PIPE)) if lo < L_PIPE else 0.0
        own += string.friction_integral(max(lo, L_PIPE), hi) if hi > L_PIPE else 0.0
        assert d.cell_shares[j] == pytest.approx(own, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("on_bottom", [False, True])
def test_shares_of_a_string_inclined_at_its_top_and_bottom(on_bottom):
    """A string inclined everywhere (30 to 75 degrees): the top's share, which the top drive
    cannot carry, moves to the node below, and with a bit law the bottom's to the node above;
    the contact levels still add up to int F_c (a share dropped instead of moved fails)."""
    from stickslip.drillstring import Bit, ContactFriction, Section, Survey, TopDrive
    from stickslip.friction import BitRockFriction
    from stickslip.rig import Drive

    bit = Bit(BitRockFriction(0.024, 1.91, 8.5, 5.47), 5e4, 0.1) if on_bottom else Bit()
    string = DrillString("inclined", (Section("a", 700.0, 0.14, 0.12, 79e9, 7850.0),
                                      Section("b", 300.0, 0.17, 0.07, 79e9, 7850.0)),
                         Survey((0.0, 1000.0), (math.radians(30), math.radians(75))),
                         ContactFriction(0.4, "stribeck", 0.7, 2.0),
                         TopDrive(Drive("torque"), J=10.0), elements=13, bit=bit)
    rig = string.discretise()
    d = string.discretisation
    assert d.cell_shares[0] > 0 and d.cell_shares[-1] > 0
    contact = sum(i.friction.T_s for i in (rig.inertias[:-1] if on_bottom else rig.inertias)
                  if i.friction is not None)
    assert contact == pytest.approx(reference_integral(string), rel=1e-9)
    assert rig.inertias[0].friction is None


def test_shares_of_a_file_with_units_and_a_survey_of_several_stations(tmp_path):
    """The test well (units everywhere, a build to 45 deg, then to 80 deg at the bottom, two
    sections whose boundary is not a survey station): shares add up to the quadrature to
    1e-9, and the bottom section's 400 m are cut into elements of their own."""
    path = tmp_path / "well.toml"
    path.write_text(well_text())
    rig = Rig.load(path)
    string = rig.string
    assert string is not None
    assert string.sections[0].length == pytest.approx(6500 * 0.3048, rel=1e-15)
    assert string.sections[0].OD == pytest.approx(5.5 * 0.0254, rel=1e-15)
    assert string.sections[0].G == 79.3e9 and string.sections[1].ID == pytest.approx(0.0762)
    assert string.friction.omega_s == pytest.approx(1.0, rel=1e-14)  # 9.5493 rpm = 1 rad/s
    assert string.k_t == 0.2 and string.top_drive.J == 2000.0
    assert rig.drive.tau_max == 60000.0
    total = sum(i.friction.T_s for i in rig.inertias if i.friction is not None)
    assert total == pytest.approx(reference_integral(string), rel=1e-9)
    assert sum(string.section_elements()) == 40


def test_every_node_carries_the_contact_law_and_the_distributed_damping():
    """Node j: StribeckFriction(T_s = share_j, T_c = f_rat share_j, omega_s, delta 1, b 0),
    damping k_t times its string inertia rho J_p (h_above + h_below) / 2; the top is I_TD plus
    half the first element, without friction and without k_t on I_TD; nodes in the vertical
    part carry no friction element; springs G J_p / h."""
    string = well_a()
    rig = string.discretise()
    d = string.discretisation
    f = string.friction
    pipe_jp = math.pi * (PIPE[0] ** 4 - PIPE[1] ** 4) / 32
    h = L_PIPE / 91
    top = rig.inertias[0]
    assert top.friction is None
    assert top.J == pytest.approx(2900.0 + RHO * pipe_jp * h / 2, rel=1e-14)
    assert top.damping == pytest.approx(0.1 * RHO * pipe_jp * h / 2, rel=1e-14)
    assert rig.springs[0].k == pytest.approx(PIPE[2] * pipe_jp / h, rel=1e-14)
    for j, inertia in enumerate(rig.inertias[1:], start=1):
        assert inertia.damping == pytest.approx(0.1 * d.string_inertia[j], rel=1e-14)
        if d.x[j] + 0.5 * (d.x[min(j + 1, d.x.size - 1)] - d.x[j]) <= 1500.0:
            assert inertia.friction is None, inertia.name  # vertical: F_c = 0
            continue
        law = inertia.friction
        assert isinstance(law, StribeckFriction)
        assert (law.T_s, law.T_c, law.omega_s, law.delta, law.b) == pytest.approx(
            (d.shares[j], f.f_rat * d.shares[j], 1.0, 1.0, 0.0), rel=1e-15)
        assert inertia.torque_scale == 1.0
    assert rig.names[0] == "top_drive" and rig.names[-1] == "bit"
    assert rig.names[91] == "pipe_91" and rig.names[92] == "bha_1"


def test_a_bit_on_bottom_takes_the_bottom_node_and_its_share_moves_up(tmp_path):
    """With a bit-rock law the bottom node carries it, scaled by W R; the bottom node's
    contact share goes to the node above, so the contact levels still add up to int F_c."""
    text = well_text() + """
[string.bit]
kind = "on_bottom"
weight_on_bit = "50 kN"
radius = "4.25 in"
[string.bit.friction]
kind = "bit_rock"
a = 0.024
b1 = 1.91
b2 = 8.5
b3 = 5.47
"""
    path = tmp_path / "bit.toml"
    path.write_text(text)
    rig = Rig.load(path)
    string = rig.string
    assert string is not None
    bit = rig.inertias[-1]
    assert bit.friction.kind == "bit_rock" and bit.normal_force == 50000.0
    assert bit.radius == pytest.approx(4.25 * 0.0254)
    contact = sum(i.friction.T_s for i in rig.inertias[:-1] if i.friction is not None)
    assert contact == pytest.approx(reference_integral(string), rel=1e-9)
    d = string.discretisation
    assert d.shares[-1] == 0.0 and d.shares[-2] == pytest.approx(
        d.cell_shares[-2] + d.cell_shares[-1], rel=1e-15)
    assert "string.bit.weight_on_bit" in rig.paths()
    heavier = rig.replace_path("string.bit.weight_on_bit", 8e4)
    assert heavier.inertias[-1].normal_force == 8e4 and heavier.string is not None


# -- files and units --------------------------------------------------------------------------
def test_units_give_the_rig_of_the_same_numbers_in_si(tmp_path):
    """The test well with units and the same well in SI numbers are the same rig."""
    si = well_text(hw_length="400", hw_id="0.0762", depth="2381.2", omega_s="1.0")
    si = (si.replace('"6500 ft"', repr(6500 * 0.3048)).replace('"5.5 in"', "0.1397")
          .replace('"4.778 in"', repr(4.778 * 0.0254)).replace('"5 in"', "0.127")
          .replace('"79.3 GPa"', "79.3e9").replace('"7850 kg/m^3"', "7850")
          .replace('"600 m"', "600").replace('"1500 m"', "1500").replace('"0.2 1/s"', "0.2")
          .replace('"2000 kg m^2"', "2000").replace('"60 kN m"', "60000"))
    si = re.sub(r'"([-+0-9.e]+)"', r"\1", si)  # numbers without units: plain numbers
    assert '"' not in si.split("[string]")[1].replace('"dp"', "").replace('"hwdp"', "") \
        .replace('"stribeck"', "").replace('"steel"', "").replace('"pi"', "")
    (tmp_path / "a.toml").write_text(well_text())
    (tmp_path / "b.toml").write_text(si)
    a, b = Rig.load(tmp_path / "a.toml"), Rig.load(tmp_path / "b.toml")
    assert a.n == b.n
    for x, y in zip(a.inertias, b.inertias, strict=True):
        assert x.J == pytest.approx(y.J, rel=1e-13)
        if x.friction is not None:
            assert x.friction.T_s == pytest.approx(y.friction.T_s, rel=1e-12)
    for x, y in zip(a.springs, b.springs, strict=True):
        assert x.k == pytest.approx(y.k, rel=1e-13)


def test_write_read_round_trip_and_a_string_in_its_own_file(tmp_path):
    """rig write well-a gives a [string] file that reads back as the same string; a rig file
    naming a string file (string = "...", relative to it) and a survey CSV give the same."""
    path = tmp_path / "wa.toml"
    assert main(["rig", "write", "well-a", str(path)]) == 0
    again = Rig.load(path)
    assert again == Rig.builtin("well-a") and again.string == well_a()
    # the string in a file of its own, its survey in a CSV with units in the header
    text = path.read_text()
    head, body = text.split("[string]", 1)
    (tmp_path / "sub").mkdir()
    body = body.replace("md = [0.0, 1500.0, 2100.0, 2500.0]\ninclination = [0.0, 0.0, 60.0, "
                        "60.0]", 'file = "survey.csv"')
    (tmp_path / "sub" / "string.toml").write_text("[string]" + body)
    (tmp_path / "sub" / "survey.csv").write_text(
        "# Well A, strings.md section 2\nmd [ft],inclination [deg],azimuth\n0,0,0\n"
        f"{1500 / 0.3048!r},0,10\n{2100 / 0.3048!r},60,10\n{2500 / 0.3048!r},60,10\n")
    (tmp_path / "rig.toml").write_text(head + 'string = "sub/string.toml"\n')
    other = Rig.load(tmp_path / "rig.toml")
    assert other.string is not None
    np.testing.assert_allclose(other.string.survey.md, well_a().survey.md, rtol=1e-14)
    assert other.string.break_off_torque() == pytest.approx(well_a().break_off_torque(),
                                                            rel=1e-12)
    survey = read_survey_csv(tmp_path / "sub" / "survey.csv")
    assert survey.inclination[2] == pytest.approx(math.pi / 3, rel=1e-15)


def test_a_mixed_fraction_is_refused():
    """pint reads "5 1/2 in" as 5 * 1/2 in = 2.5 in; the parser refuses it."""
    from stickslip.drillstring import quantity

    with pytest.raises(InputError, match="mixed fraction"):
        quantity("5 1/2 in", "OD", "f.toml: section 1")
    assert quantity("5.5 in", "OD", "w") == pytest.approx(0.1397, rel=1e-15)
    assert quantity("60 rpm", "omega_s", "w") == pytest.approx(2 * math.pi, rel=1e-15)
    assert quantity(60, "inclination", "w") == pytest.approx(math.pi / 3, rel=1e-15)


# -- parameter paths ---------------------------------------------------------------------------
def test_string_paths_rebuild_every_node_they_feed():
    """string.mu scales every contact level; string.f_rat every kinetic level; a section's
    OD changes that section's springs, inertias and levels only; string.k_t every node's
    damping; a node's own path makes a plain rig; a drive gain keeps the string; the paths
    are listed with their units and work through ParameterPath (continuation's lens)."""
    rig = Rig.builtin("well-a")
    paths = rig.paths()
    for path in ("string.mu", "string.f_rat", "string.omega_s", "string.k_t",
                 "string.pipe.OD", "string.bha.ID", "string.elements", "bit.friction.T_s",
                 "spring1.k", "drive.K_p"):
        assert path in paths, path
    assert rig.unit("string.pipe.OD") == "m" and rig.unit("string.k_t") == "1/s"
    lighter = rig.replace_path("string.mu", 0.3)
    for a, b in zip(rig.inertias, lighter.inertias, strict=True):
        if a.friction is not None:
            assert b.friction.T_s == pytest.approx(0.6 * a.friction.T_s, rel=1e-13)
    assert lighter.string is not None and lighter.get("string.mu") == 0.3
    assert lighter.springs == rig.springs
    softer = rig.replace_path("string.f_rat", 0.8)
    assert all(b.friction.T_c == pytest.approx(0.8 * b.friction.T_s, rel=1e-15)
               for b in softer.inertias if b.friction is not None)
    wider = rig.replace_path("string.bha.OD", 0.2)
    assert wider.springs[:91] == rig.springs[:91] and wider.springs[91].k > rig.springs[91].k
    assert wider.inertias[:91] == rig.inertias[:91]
    assert wider.inertias[-1].friction.T_s > rig.inertias[-1].friction.T_s
    damped = rig.replace_path("string.k_t", 0.2)
    assert damped.inertias[50].damping == pytest.approx(2 * rig.inertias[50].damping)
    plain = rig.replace_path("bit.friction.T_s", 1000.0)
    assert plain.string is None and plain.inertias[-1].friction.T_s == 1000.0
    gained = rig.replace_path("drive.K_p", 20000.0)
    assert gained.string is not None and gained.get("drive.K_p") == 20000.0
    assert gained.replace_path("string.mu", 0.3).get("drive.K_p") == 20000.0
    path = ParameterPath.on(rig, "string.f_rat")
    moved, u = path.set(rig, 6.0, 0.7)
    assert path.get(moved, u) == 0.7 and moved.inertias[-1].friction.T_c == pytest.approx(
        0.7 * moved.inertias[-1].friction.T_s)
    refined = rig.replace_path("string.elements", 200)
    assert refined.n == 201 and refined.get("string.elements") == 200
    with pytest.raises(InputError, match="nearest: string.mu"):
        rig.validate_path("string.muu")
    with pytest.raises(InputError, match="survey"):
        rig.replace_path("string.pipe.length", 2000.0)
    with pytest.raises(InputError, match="ID"):
        rig.replace_path("string.pipe.ID", 0.2)
    # a rig changed by hand is a plain rig
    assert dataclasses.replace(rig, springs=plain.springs[:-1] + (
        dataclasses.replace(rig.springs[-1], c=1.0),)).string is None


def test_rig_show_prints_the_string_its_discretisation_and_modes(capsys):
    assert main(["rig", "show", "well-a"]) == 0
    out = capsys.readouterr().out
    for text in ("91 element(s) of 24.9451 m", "9 element(s) of 25.5556 m",
                 "break-off torque tau_bar(0) = int F_c = 16720 N m",
                 "first modes, top held: 0.22613 Hz", "string.pipe.OD", "string.f_rat",
                 "--nodes lists them"):
        assert text in out, text
    assert "bit.friction.T_s" not in out
    assert main(["rig", "show", "well-a", "--nodes"]) == 0
    assert "bit.friction.T_s" in capsys.readouterr().out


# -- bad input -----------------------------------------------------------------------------
BAD_FILES = [
    ({"hw_id": "5.5 in"}, "section 2 (hwdp): ID = 0.1397 m must be below OD = 0.127 m"),
    ({"hw_length": "400 kg"}, "section 2 (hwdp): length = '400 kg' is not a length"),
    ({"hw_length": "500 m"}, "section lengths: the sections add up to 2481.2 m"),
    ({"depth": "1400 m"}, "[string.survey] row 4: md = 1400 m is not deeper than the row "
                          "above (1500 m)"),
    ({"last_inc": 190}, "[string.survey] row 4: inclination = 190 deg is outside [0, 180]"),
    ({"last_inc": "-5 deg"}, "row 4: inclination = -5 deg is outside"),
    ({"omega_s": "3 m"}, "omega_s = '3 m' is not a speed"),
    ({"hw_id": "3 psi"}, "section 2 (hwdp): ID = '3 psi' is not a length"),
    ({"hw_id": "3 wobbles"}, "section 2 (hwdp): ID = '3 wobbles' is not a number with a unit"),
]


def _run(argv):
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


@pytest.mark.parametrize("changes,match", BAD_FILES)
def test_bad_string_file_one_line_exit_2_nothing_written(changes, match, tmp_path, capsys,
                                                         monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "well.toml").write_text(well_text(**changes))
    before = sorted(p.name for p in tmp_path.iterdir())
    for argv in (["rig", "show", "well.toml"], ["rig", "modes", "well.toml", "--json", "m.json"],
                 ["startup", "--rig", "well.toml", "--rpm", "60", "--json", "s.json"],
                 ["rig", "write", "well.toml", "copy.toml"]):
        assert _run(argv) == 2, argv
        err = [line for line in capsys.readouterr().err.splitlines() if line.strip()
               and not line.startswith("stickslip: compiling")]
        assert len(err) == 1 and match in err[0] and "well.toml" in err[0], err
        assert "Traceback" not in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_bad_survey_csv_names_the_file_and_the_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    survey = 'md = [0, "600 m", "1500 m", "2381.2 m"]\ninclination = [0, 0, 45, "80"]'
    assert survey in well_text()
    body = well_text().replace(survey, 'file = "s.csv"')
    (tmp_path / "well.toml").write_text(body)
    cases = [("md,inclination\n0,0\n600,0\n500,45\n", "s.csv: line 4: md = 500 m is not deeper"),
             ("md,inclination\n0,0\n600,0\n2381.2,200\n", "s.csv: line 4: inclination = 200"),
             ("md [kg],inclination\n0,0\n2381.2,10\n", "s.csv: line 2: md = '0.0 kg' is not a "
                                                       "length"),
             ("depth,inclination\n0,0\n", "s.csv: line 1: the header must name the columns")]
    for text, match in cases:
        (tmp_path / "s.csv").write_text(text)
        assert _run(["rig", "show", "well.toml"]) == 2
        err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
        assert len(err) == 1 and match in err[0], err
