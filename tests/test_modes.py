"""Natural modes of rigs and their convergence to the continuous string (issue 30, item 3).

References (continuous torsional shaft, c = sqrt(G / rho), length L):

* uniform, fixed-free (top held, bit free): f_k = (2k - 1) c / (4 L);
* uniform, free-free: f_k = k c / (2 L), k >= 1 (the rigid rotation left out);
* two sections (lengths L1, L2, wave speeds c1, c2, impedances Z = J_p sqrt(G rho)), with
  a = omega L1 / c1, b = omega L2 / c2: fixed-free Z1 cos a cos b - Z2 sin a sin b = 0,
  free-free Z1 sin a cos b + Z2 cos a sin b = 0 (continuity of angle and torque at the
  boundary; solved here by Brent's method, independently of the package's transfer matrix).

The lumped chain's frequencies converge at second order in the element length (the lumped
mass matrix: omega_h = (2 c / h) sin(kappa h / 2) on a uniform shaft); the order is measured
over 25, 50, 100 and 200 elements. The likely wrong codes: a consistent-mass or a full-mass
end node (first order, or a shifted limit), the top's inertia counted in a held top, the
rigid mode returned as the first free mode, the damping ratio from the damped frequency.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from stickslip import natural_modes
from stickslip.cli import main
from stickslip.control import first_torsional_frequency
from stickslip.drillstring import ContactFriction, DrillString, Section, Survey, TopDrive, well_a
from stickslip.rig import Drive, Rig

COUNTS = (25, 50, 100, 200)


def shaft(sections, elements, *, top_inertia=0.0, k_t=0.0, element_damping=0.0):
    """A vertical string without friction (mu = 0) of the given sections, top torque-driven."""
    length = sum(s.length for s in sections)
    return DrillString(name="shaft", sections=tuple(sections),
                       survey=Survey((0.0, length), (0.0, 0.0)),
                       friction=ContactFriction(mu=0.0), k_t=k_t,
                       top_drive=TopDrive(Drive("torque"), J=top_inertia), elements=elements,
                       element_damping=element_damping).discretise()


PIPE = Section("pipe", 2500.0, 0.146529, 0.123024, 61e9, 7850.0)


def order(errors) -> float:
    """Least-squares slope of log |error| against log h (h ~ 1 / elements)."""
    return float(-np.polyfit(np.log(COUNTS), np.log(np.abs(errors)), 1)[0])


@pytest.mark.parametrize("top", ["held", "free"])
def test_uniform_shaft_converges_at_second_order_to_the_closed_form(top):
    c = math.sqrt(PIPE.G / PIPE.density)
    k = np.arange(1, 5)
    exact = (2 * k - 1) * c / (4 * PIPE.length) if top == "held" else k * c / (2 * PIPE.length)
    errors = []
    for n in COUNTS:
        modes = natural_modes(shaft([PIPE], n), top=top, count=4)
        errors.append(modes.frequencies / exact - 1)
        if n == 100:  # the default refinement
            assert np.all(np.abs(modes.frequencies / exact - 1) < 1e-3), modes.frequencies
            np.testing.assert_allclose(modes.continuous, exact, rtol=1e-12)
            np.testing.assert_array_equal(modes.damping_ratios, 0.0)
    errors = np.array(errors)
    for m in range(4):
        assert order(errors[:, m]) == pytest.approx(2.0, abs=0.02), (m, errors[:, m])
    # the lumped chain's own closed form on a uniform shaft: (2 c / h) sin(kappa h / 2)
    h = PIPE.length / 200
    lumped = (2 * c / h) * np.sin(2 * math.pi * exact * h / (2 * c)) / (2 * math.pi)
    np.testing.assert_allclose(natural_modes(shaft([PIPE], 200), top=top, count=4).frequencies,
                               lumped, rtol=1e-10)


def two_section_roots(a_sec, b_sec, top, count):
    """The lowest roots [Hz] of the two-section frequency equation (module docstring)."""
    def z(s):
        return math.pi * (s.OD ** 4 - s.ID ** 4) / 32 * math.sqrt(s.G * s.density)

    def c(s):
        return math.sqrt(s.G / s.density)

    def f(w):
        a, b = w * a_sec.length / c(a_sec), w * b_sec.length / c(b_sec)
        if top == "held":
            return z(a_sec) * math.cos(a) * math.cos(b) - z(b_sec) * math.sin(a) * math.sin(b)
        return z(a_sec) * math.sin(a) * math.cos(b) + z(b_sec) * math.cos(a) * math.sin(b)

    roots, w, step = [], 1e-3, 0.01
    while len(roots) < count:
        if f(w) * f(w + step) < 0:
            roots.append(brentq(f, w, w + step, xtol=1e-14))
        w += step
    return np.array(roots) / (2 * math.pi)


@pytest.mark.parametrize("top", ["held", "free"])
def test_two_section_shaft_converges_to_its_transcendental_equation(top):
    """Well A's pipe over its BHA (two wave speeds and impedances): the package's continuous
    frequencies are the roots of the two-section equation, and the chain converges to them
    at second order, within 1e-3 at 100 elements."""
    pipe, bha = well_a().sections
    exact = two_section_roots(pipe, bha, top, 4)
    errors = []
    for n in COUNTS:
        modes = natural_modes(shaft([pipe, bha], n), top=top, count=4)
        np.testing.assert_allclose(modes.continuous, exact, rtol=1e-11)
        errors.append(modes.frequencies / exact - 1)
        if n == 100:
            assert np.all(np.abs(errors[-1]) < 1e-3), errors[-1]
    errors = np.array(errors)
    for m in range(4):
        assert order(errors[:, m]) == pytest.approx(2.0, abs=0.1), (m, errors[:, m])


def test_well_a_first_modes_are_those_of_the_paper():
    """The resonance peaks of the paper's Fig. 8 (top held): near 0.22, 0.72, 1.29, 1.87 Hz
    (strings.md section 3, read off a figure to about 0.01 Hz)."""
    modes = natural_modes(Rig.builtin("well-a"), top="held", count=4)
    np.testing.assert_allclose(modes.frequencies, [0.22, 0.72, 1.29, 1.87], atol=0.012)
    assert modes.frequencies[0] == pytest.approx(modes.continuous[0], rel=1e-5)
    # the held top does not see the top drive's inertia; the free top does
    heavy = Rig.builtin("well-a").replace_path("string.top_drive.J", 1e5)
    assert natural_modes(heavy, top="held").frequencies == pytest.approx(modes.frequencies,
                                                                         rel=1e-14)
    free = natural_modes(heavy, top="free", count=1).frequencies[0]
    assert modes.frequencies[0] < free < natural_modes(Rig.builtin("well-a"), top="free",
                                                       count=1).frequencies[0]


def test_damping_ratio_of_mass_proportional_damping_is_k_t_over_two_omega():
    """With the top held, the damping k_t J_node of every node is proportional to the mass
    matrix: every mode keeps its shape and zeta_k = k_t / (2 omega_k) exactly (the wrong
    code taking zeta from the damped frequency, or forgetting a factor 2, fails it); the
    element damping zeta_h Z adds zeta_h omega_k h / (2 c) at low frequencies."""
    rig = shaft([PIPE], 100, k_t=0.3)
    modes = natural_modes(rig, top="held", count=5)
    omega = 2 * math.pi * modes.frequencies
    np.testing.assert_allclose(modes.damping_ratios, 0.3 / (2 * omega), rtol=1e-9)
    undamped = natural_modes(shaft([PIPE], 100), top="held", count=5)
    np.testing.assert_allclose(modes.frequencies, undamped.frequencies, rtol=1e-14)
    np.testing.assert_allclose(modes.shapes, undamped.shapes, atol=1e-12)
    c = math.sqrt(PIPE.G / PIPE.density)
    h = PIPE.length / 100
    viscous = natural_modes(shaft([PIPE], 100, element_damping=0.2), top="held", count=2)
    expected = 0.2 * 2 * math.pi * viscous.frequencies * h / (2 * c)
    np.testing.assert_allclose(viscous.damping_ratios, expected, rtol=1e-3)


def test_mode_shapes_and_any_rig():
    """Shapes: the held top is 0, the bottom positive, the largest magnitude 1, mode k has
    k - 1 nodes (sign changes) along a uniform shaft; on oilwell-4dof the first held mode
    is the frequency SoftTorque tunes to (first_torsional_frequency)."""
    modes = natural_modes(shaft([PIPE], 100), top="held", count=4)
    for k, shape in enumerate(modes.shapes):
        assert shape[0] == 0.0 and shape[-1] > 0 and np.max(np.abs(shape)) == 1.0
        assert np.count_nonzero(np.diff(np.sign(shape[1:])) != 0) == k
        # fixed-free: sin((2k + 1) pi x / (2 L)) sampled at the nodes (exactly the lumped
        # chain's shape, its half node at the free end meeting the free condition)
        x = np.linspace(0.0, PIPE.length, 101)
        exact = np.sin((2 * k + 1) * math.pi * x / (2 * PIPE.length))
        exact = exact / np.max(np.abs(exact)) * np.sign(exact[-1])
        np.testing.assert_allclose(shape, exact, atol=1e-10)
    oil = Rig.builtin("oilwell-4dof")
    assert natural_modes(oil, count=1).frequencies[0] == pytest.approx(
        first_torsional_frequency(oil), rel=1e-12)
    free = natural_modes(oil, top="free", count=3)
    assert free.frequencies.size == 3 and free.frequencies[0] > 0 and free.continuous is None
    assert np.all(free.damping_ratios > 0)


def test_rig_modes_command_writes_the_issue_layout(tmp_path, capsys):
    out, fig = tmp_path / "m.json", tmp_path / "m.png"
    assert main(["rig", "modes", "well-a", "--top", "held", "--count", "3", "--json", str(out),
                 "--plot", str(fig)]) == 0
    data = json.loads(out.read_text())
    assert data["rig"] == "well-a" and data["top"] == "held" and len(data["modes"]) == 3
    first = data["modes"][0]
    assert set(first) == {"frequency_hz", "period_s", "damping_ratio", "shape"}
    assert first["period_s"] == pytest.approx(1 / first["frequency_hz"], rel=1e-15)
    assert len(first["shape"]) == 101 and first["shape"][0] == 0.0
    assert first["frequency_hz"] == pytest.approx(0.2261, abs=1e-4)
    assert fig.stat().st_size > 0
    assert "continuous string 0.226135 Hz" in capsys.readouterr().out
    refined = tmp_path / "r.json"
    assert main(["rig", "modes", "well-a", "--set", "string.elements=200", "--json",
                 str(refined), "--quiet"]) == 0
    assert len(json.loads(refined.read_text())["modes"][0]["shape"]) == 201
    assert main(["rig", "modes", "paper", "--top", "free", "--count", "9", "--quiet"]) == 0
    for argv, match in ((["rig", "modes", "well-a", "--top", "loose"], "invalid choice"),
                        (["rig", "modes", "well-a", "--count", "0"], "must be >= 1")):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2 and match in capsys.readouterr().err


def test_a_single_inertia_has_no_mode():
    from stickslip.errors import InputError
    from stickslip.rig import Inertia

    one = Rig("one", (Inertia("a", 1.0),), (), Drive("torque"))
    with pytest.raises(InputError, match="no torsional mode"):
        natural_modes(one, top="held")
    with pytest.raises(InputError, match="held or free"):
        natural_modes(Rig.builtin("paper"), top="fixed")
    paper = natural_modes(Rig.builtin("paper"), top="free")
    assert dataclasses.is_dataclass(paper) and paper.frequencies.size == 1
