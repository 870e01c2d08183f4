"""One system type (issue 29): the reference set-up is a rig like any other.

References: the paper's closed forms written out in tests/helpers.py (section 4.1) and the
eigenvalues of the compiled Jacobian (an independent method) for the chain's structural closed
forms; the CLI's ``--input`` for ``--set input``; the source itself for the boundary rule.
"""

from __future__ import annotations

import json
import pickle
import re
from pathlib import Path

import numpy as np
import pytest

from helpers import paper_characteristic_coefficients, paper_routh_hurwitz_margin
from stickslip import Parameters, bifurcation_diagram, equilibria
from stickslip.analysis.chain import Chain
from stickslip.cli import main
from stickslip.friction import StribeckFriction
from stickslip.model import CompiledModel
from stickslip.paths import ParameterPath
from stickslip.rig import Drive, Inertia, Rig, Spring
from stickslip.system import as_rig, public_system, table_names

SRC = Path(__file__).resolve().parent.parent / "src" / "stickslip"
P = Parameters.nominal()


def test_no_function_below_the_boundary_takes_both_types():
    """``Parameters | Rig`` appears nowhere in the package, and ``isinstance(..,
    Parameters)`` only in the boundary and naming module (system.py) and in the conversion
    Rig.from_parameters checks itself. The most likely regression: a new feature that
    branches on the type again."""
    union = re.compile(r"Parameters\s*\|\s*Rig|Rig\s*\|\s*Parameters")
    branch = re.compile(r"isinstance\([^)]*\bParameters\b")
    found = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if union.search(line) and rel != "system.py":
                found.append(f"{rel}:{number}: {line.strip()}")
            if branch.search(line) and rel not in ("system.py", "rig.py"):
                found.append(f"{rel}:{number}: {line.strip()}")
    rig_checks = [line for line in (SRC / "rig.py").read_text().splitlines()
                  if branch.search(line)]
    assert found == [] and len(rig_checks) == 1, found + rig_checks


def test_parameters_become_the_paper_rig_named_by_table_1():
    rig = as_rig(P)
    assert isinstance(rig, Rig) and table_names(rig) and rig.parameters is P
    assert rig == Rig.builtin("paper") and not table_names(Rig.builtin("paper"))
    assert public_system(rig) is P and as_rig(rig) is rig
    # a Table 1 path is Parameters.replace; a rig path makes a plain rig
    moved, _ = ParameterPath("T_sl").set(rig, None, 0.3)
    assert table_names(moved) and moved.parameters == P.replace(T_sl=0.3)
    scaled, _ = ParameterPath("lower.friction.scale").set(rig, None, 1.2)
    assert not table_names(scaled) and scaled.get("lower.friction.scale") == 1.2
    # and the public paths give the user's type back while they can
    assert ParameterPath("T_sl").set(P, None, 0.3)[0] == P.replace(T_sl=0.3)
    assert isinstance(ParameterPath("lower.friction.scale").set(P, None, 1.2)[0], Rig)


def test_a_rig_builds_its_chain_and_compiled_model_once():
    rig = as_rig(P)
    assert Chain.of(rig) is Chain.of(rig)
    assert CompiledModel.of(rig) is Chain.of(rig).model
    copy = pickle.loads(pickle.dumps(rig))  # the caches stay in their process
    assert "_chain" not in copy.__dict__ and "_compiled_model" not in copy.__dict__
    assert copy == rig and copy.parameters == P


def test_results_keep_the_papers_names_and_type():
    d = bifurcation_diagram(P, 0.0, 0.5, quiet=True)
    assert d.params is P and d.to_dict()["parameters"] == P.to_dict()
    assert d.axis_label == "input voltage u [V]"
    r = bifurcation_diagram(Rig.builtin("paper"), 0.0, 0.5, parameter="input", quiet=True)
    assert isinstance(r.params, Rig) and r.axis_label == "input [V]"
    assert r.to_dict()["parameters"]["name"] == "paper"


def _cubic_rig(c_top: float = 0.8, drive: str = "torque") -> Rig:
    """Two inertias, an undamped spring, damping to ground on both and Stribeck friction at
    the bottom: the reference structure, not the reference set-up."""
    law = StribeckFriction(T_s=2.0, T_c=1.0, omega_s=0.7, delta=1.3, b=0.05)
    return Rig("cubic", (Inertia("top", 1.7, damping=c_top),
                         Inertia("bottom", 0.3, damping=0.02, friction=law)),
               (Spring(0.9),), Drive(drive, k_m=2.0 if drive == "voltage" else None))


@pytest.mark.parametrize("drive", ["torque", "voltage"])
def test_the_cubic_closed_forms_are_those_of_the_eigenvalues(drive):
    """On any two-inertia chain with an undamped spring the Routh-Hurwitz verdict and the
    threshold delta agree with the eigenvalues of the compiled Jacobian at every equilibrium
    of a scan (the wrong code: slopes of friction alone, without the damping to ground)."""
    rig = _cubic_rig(drive=drive)
    chain = Chain.of(rig)
    assert chain.is_cubic
    for omega in np.geomspace(0.02, 20.0, 60):
        eq = equilibria(rig, chain.input_at(omega))
        (point,) = [e for e in eq.points if abs(e.omega - omega) < 1e-9 * omega]
        assert point.stable == point.closed_form_stable
        if abs(point.slope_lower - point.threshold) > 1e-6:
            assert point.stable == (point.slope_lower > point.threshold)
        a2, a1, a0 = chain.characteristic_coefficients(point.slope_upper, point.slope_lower)
        poly = np.poly(chain.equilibrium_jacobian(omega))  # independent: the eigenvalues
        np.testing.assert_allclose(poly[1:], [a2, a1, a0], rtol=1e-10,
                                   atol=1e-12 * max(abs(a1), 1.0))
    assert not Chain.of(Rig.builtin("oilwell-4dof")).is_cubic
    assert np.isnan(Chain.of(Rig.builtin("oilwell-4dof")).stability_threshold(1.0))


def test_the_papers_closed_forms_are_the_chains_on_the_reference_set_up():
    chain = Chain.of(as_rig(P))
    w = np.geomspace(1e-3, 10.0, 50)
    slopes = chain.load_slopes(w)
    np.testing.assert_allclose(chain.characteristic_coefficients(slopes[0], slopes[1]),
                               paper_characteristic_coefficients(P, slopes[0], slopes[1]),
                               rtol=1e-15)
    np.testing.assert_allclose(chain.routh_hurwitz_margin(w), paper_routh_hurwitz_margin(P, w),
                               rtol=1e-13, atol=1e-15)


def _run(argv):
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


def test_set_input_is_the_fixed_input_on_every_command(tmp_path, capsys):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert _run(["simulate", "--u", "1", "--t-end", "20", "--out", str(a), "--quiet"]) == 0
    assert _run(["simulate", "--set", "input=1", "--t-end", "20", "--out", str(b),
                 "--quiet"]) == 0
    assert a.read_text() == b.read_text()
    j1, j2 = tmp_path / "1.json", tmp_path / "2.json"
    common = ["equilibria", "--param", "T_sl", "--range", "0.2", "0.4", "--quiet"]
    assert _run([*common, "--input", "2", "--json", str(j1)]) == 0
    assert _run([*common, "--set", "u=2", "--json", str(j2)]) == 0
    assert json.loads(j1.read_text())["branch"] == json.loads(j2.read_text())["branch"]
    capsys.readouterr()
    # the input twice, or a fixed input where the command has none: one line, exit 2
    for argv, message in (
            (["simulate", "--u", "1", "--set", "input=2", "--t-end", "1"], "name the same input"),
            (["rig", "show", "oilwell-4dof", "--set", "input=1"], "holds no input"),
            (["diagram", "--set", "input=1", "--quiet"], "fixed input of a --param"),
            (["identify", "--data", str(a), "--out", str(tmp_path / "f.toml"),
              "--set", "input=1"], "from the recording")):
        assert _run(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], (argv, err)
