"""The command line on rigs (issue 13): ``rig show|write``, ``--rig``, ``--set``, ``--param``
with ``--range`` and ``--input`` on simulate, equilibria, diagram, sweep, identify and excite.

Evidence: the paper rig through the CLI gives the numbers of today's commands without
``--rig`` (the same samples, special points and steady states); a rig written by ``rig write``
and read back with ``--rig FILE`` simulates identically; the CLI's results equal the Python
API's on the same system; the oilwell's sticking threshold in the input is W R mu_s (the bit's
static friction torque, closed form) and, continued in the normal force at a fixed input, lies
where that closed form equals the input. Bad input: one line on stderr, exit 2, nothing
written.
"""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from helpers import assert_png
from stickslip import Parameters, equilibrium_branch, simulate
from stickslip.cli import main
from stickslip.rig import Rig

OILWELL = "oilwell-4dof"
#: the oilwell's bit: W_ob [N], R_b [m], mu_s (docs/rigs.md; stickslip.rig._oilwell_4dof)
W_OB, R_B, MU_S = 97347.0, 0.155575, 0.8
#: columns of the paper layout -> the same numbers in the rig layout of the paper rig
PAPER_TO_RIG = {"t": "t", "u": "input", "omega_u": "omega_upper", "omega_l": "omega_lower",
                "theta_u": "theta_upper", "theta_l": "theta_lower", "mode_u": "mode_upper",
                "mode_l": "mode_lower"}


def run(argv: list[str]) -> int:
    """``main(argv)`` with argparse's own exits turned into their code."""
    try:
        return main(argv)
    except SystemExit as exc:  # argparse errors exit directly with code 2
        return int(exc.code or 0)


def error_lines(err: str) -> list[str]:
    """stderr without the one-off notice that the kernels are being compiled."""
    return [line for line in err.splitlines()
            if line.strip() and not line.startswith("stickslip: compiling")]


def read_csv(path: Path) -> pd.DataFrame:
    return pd.read_csv(path, comment="#")


# -- rig show / write -------------------------------------------------------------------------
def test_rig_show_prints_the_chain_and_every_path_with_units(capsys):
    assert main(["rig", "show", OILWELL]) == 0
    out = capsys.readouterr().out
    rig = Rig.builtin(OILWELL)
    assert out.startswith(rig.summary())
    lines = {line.split()[0]: line for line in out.splitlines() if line.startswith("  ")
             and line.split()[0] in ["input", *rig.paths()]}
    assert set(lines) == {"input", *rig.paths()}
    assert "N m" in lines["input"]
    assert lines["bit.normal_force"].split()[1:3] == ["97347", "N"]
    assert lines["spring1.k"].split()[1:] == ["698.063", "N", "m/rad"]
    assert main(["rig", "show", "paper"]) == 0
    out = capsys.readouterr().out
    assert "Table 1: T_sl" in out and "lower.friction.T_s" in out and "drive.k_m" in out


def test_rig_commands_have_help_and_run_as_a_console_command(capsys):
    for argv in (["rig"], ["rig", "show"], ["rig", "write"]):
        with pytest.raises(SystemExit) as exc:
            main([*argv, "--help"])
        assert exc.value.code == 0
        assert capsys.readouterr().out.startswith(f"usage: stickslip {' '.join(argv)}")
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "stickslip rig show" in capsys.readouterr().out
    proc = subprocess.run([sys.executable, "-m", "stickslip.cli", "rig", "show", "paper"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "rig 'paper'" in proc.stdout


def test_rig_write_round_trip_simulates_the_same(tmp_path, capsys):
    """write a built-in rig, read it back with --rig FILE: the same rig and the same CSV."""
    path = tmp_path / "oilwell.toml"
    assert main(["rig", "write", OILWELL, str(path)]) == 0
    assert Rig.from_toml(path) == Rig.builtin(OILWELL)
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    for rig, out in ((OILWELL, a), (str(path), b)):
        assert main(["simulate", "--rig", rig, "--input", "10000", "--t-end", "20", "--out",
                     str(out), "--quiet"]) == 0
    assert a.read_text() == b.read_text()
    # rig write --set: the file holds the changed number, and rig show reads it back
    changed = tmp_path / "light.toml"
    assert main(["rig", "write", OILWELL, str(changed), "--set",
                 "bit.normal_force=50000"]) == 0
    assert Rig.load(str(changed)) == Rig.builtin(OILWELL).replace_path("bit.normal_force",
                                                                         50000.0)
    capsys.readouterr()
    assert main(["rig", "show", str(changed)]) == 0
    assert "50000" in capsys.readouterr().out


# -- simulate ---------------------------------------------------------------------------------
def test_simulate_paper_rig_gives_the_numbers_of_the_reference_command(tmp_path, capsys):
    """--rig paper --input 1 writes the rig layout with the samples of today's simulate --u 1
    (the reference set-up runs through the same kernel: identical to the last bit here)."""
    ref, rig = tmp_path / "ref.csv", tmp_path / "rig.csv"
    assert main(["simulate", "--u", "1", "--t-end", "30", "--out", str(ref), "--quiet"]) == 0
    assert main(["simulate", "--rig", "paper", "--input", "1", "--t-end", "30", "--out",
                 str(rig), "--quiet"]) == 0
    a, b = read_csv(ref), read_csv(rig)
    assert list(b.columns) == ["t", "input", "omega_upper", "theta_upper", "mode_upper",
                               "omega_lower", "theta_lower", "mode_lower"]
    for old, new in PAPER_TO_RIG.items():
        if not pd.api.types.is_numeric_dtype(a[old]):  # mode names
            assert list(a[old]) == list(b[new]), old
        else:
            np.testing.assert_allclose(b[new], a[old], rtol=1e-12, atol=1e-12, err_msg=old)
    # --u is the paper's spelling of --input, also with --rig
    again = tmp_path / "again.csv"
    assert main(["simulate", "--rig", "paper", "--u", "1", "--t-end", "30", "--out",
                 str(again), "--quiet"]) == 0
    assert again.read_text() == rig.read_text()


def test_simulate_oilwell_with_set_x0_and_plot(tmp_path, capsys):
    out, plot = tmp_path / "o.csv", tmp_path / "o.png"
    assert main(["simulate", "--rig", OILWELL, "--input", "10000", "--t-end", "40",
                 "--set", "bit.normal_force=90000", "--set", "spring1.c=100",
                 "--out", str(out), "--plot", str(plot)]) == 0
    assert "omega_bit" in capsys.readouterr().out
    frame = read_csv(out)
    names = ("table", "pipe", "collar", "bit")
    assert list(frame.columns) == ["t", "input", *[c for n in names for c in
                                                   (f"omega_{n}", f"theta_{n}")], "mode_bit"]
    rig = (Rig.builtin(OILWELL).replace_path("bit.normal_force", 90000.0)
           .replace_path("spring1.c", 100.0))
    traj = simulate(rig, 10000.0, 40.0)
    np.testing.assert_array_equal(frame["omega_bit"], traj.speed("bit"))
    assert frame["t"].iloc[-1] == 40.0 and set(frame["mode_bit"]) == {"stick", "slip+"}
    assert_png(plot)
    # --x0 takes 2N - 1 = 7 numbers: three twists, four speeds
    x0 = ["-1", "-1", "-1", "1", "1", "1", "1"]
    start = tmp_path / "x0.csv"
    assert main(["simulate", "--rig", OILWELL, "--input", "10000", "--t-end", "5", "--x0",
                 *x0, "--out", str(start), "--quiet"]) == 0
    first = read_csv(start).iloc[0]
    assert [first[f"omega_{n}"] for n in names] == [1.0, 1.0, 1.0, 1.0]
    assert [first[f"theta_{n}"] for n in names] == [0.0, -1.0, -2.0, -3.0]


def test_rig_trajectory_figure_for_chains_of_any_length(tmp_path):
    """The rig figure: one speed per inertia, one twist per spring, one row of stick phases
    per friction element (a single inertia has no twist panel; a 12-inertia chain names only
    its top and bottom in the legend); the paper layout keeps its two panels."""
    from stickslip.friction import StribeckFriction
    from stickslip.rig import Drive, Inertia, Spring

    law = StribeckFriction(T_s=1.0, T_c=0.5, omega_s=1.0, delta=1.0, b=0.01)
    one = Rig("one", (Inertia("disc", 1.0, friction=law),), (), Drive("torque"))
    chain = Rig("chain", tuple(Inertia(f"m{j}", 1.0, friction=law if j in (5, 11) else None)
                               for j in range(12)),
                tuple(Spring(50.0, 0.1) for _ in range(11)), Drive("torque"))
    for rig, panels, lines in ((one, 2, 1), (chain, 3, 12)):
        traj = simulate(rig, 1.2, 20.0)
        fig = traj.plot(tmp_path / f"{rig.name}.png")
        assert len(fig.axes) == panels and len(fig.axes[0].lines) == lines
        assert_png(tmp_path / f"{rig.name}.png")
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend == ["m0", "m11"]
    assert [t.get_text() for t in fig.axes[2].get_yticklabels()] == ["m5", "m11"]
    paper = simulate(Parameters.nominal(), 1.0, 5.0).plot()
    assert len(paper.axes) == 2 and len(paper.axes[0].lines) == 2


def test_set_on_the_reference_parameters(tmp_path):
    """--set with a Table 1 name changes the parameter set (the paper's CSV layout stays)."""
    out = tmp_path / "s.csv"
    assert main(["simulate", "--u", "1", "--t-end", "20", "--set", "T_sl=0.3", "--out",
                 str(out), "--quiet"]) == 0
    traj = simulate(Parameters.nominal().replace(T_sl=0.3), 1.0, 20.0)
    frame = read_csv(out)
    assert "alpha" in frame.columns
    np.testing.assert_array_equal(frame["omega_l"], traj.omega_l)


# -- equilibria -------------------------------------------------------------------------------
def test_equilibria_oilwell_in_the_input(tmp_path):
    """The sticking threshold in the surface torque is the bit's static friction torque
    W R mu_s (closed form: at rest every spring carries the input); --set scales it."""
    js = tmp_path / "eq.json"
    assert main(["equilibria", "--rig", OILWELL, "--range", "0", "20000", "--json",
                 str(js)]) == 0
    data = json.loads(js.read_text())
    assert data["parameter"] == "input"
    kinds = {sp["kind"]: sp for sp in data["special_points"]}
    assert {"sticking_threshold", "hopf"} <= set(kinds)
    assert all({"kind", "value", "omega"} <= set(sp) for sp in data["special_points"])
    assert kinds["sticking_threshold"]["value"] == pytest.approx(W_OB * R_B * MU_S, rel=1e-9)
    reference = equilibrium_branch(Rig.builtin(OILWELL), 0.0, 20000.0)
    assert [sp["value"] for sp in data["special_points"]] == pytest.approx(
        [sp.value for sp in reference.special_points], rel=1e-12)
    assert main(["equilibria", "--rig", OILWELL, "--range", "0", "20000", "--set",
                 "bit.normal_force=50000", "--json", str(js)]) == 0
    data = json.loads(js.read_text())
    (threshold,) = [sp for sp in data["special_points"] if sp["kind"] == "sticking_threshold"]
    assert threshold["value"] == pytest.approx(50000.0 * R_B * MU_S, rel=1e-9)


def test_equilibria_oilwell_in_the_normal_force_at_a_fixed_input(tmp_path):
    """At T_m = 10 kN m the rest set ends where W R mu_s = T_m, W = 80 347 N."""
    js, plot = tmp_path / "w.json", tmp_path / "w.png"
    assert main(["equilibria", "--rig", OILWELL, "--param", "bit.normal_force", "--range",
                 "50000", "150000", "--input", "10000", "--json", str(js), "--plot",
                 str(plot)]) == 0
    data = json.loads(js.read_text())
    assert data["parameter"] == "bit.normal_force"
    kinds = [sp["kind"] for sp in data["special_points"]]
    assert "sticking_threshold" in kinds and "hopf" in kinds
    (threshold,) = [sp for sp in data["special_points"] if sp["kind"] == "sticking_threshold"]
    assert threshold["value"] == pytest.approx(10000.0 / (R_B * MU_S), rel=1e-9)
    assert all(sp["parameter"] == "bit.normal_force" for sp in data["special_points"])
    assert_png(plot)


def test_equilibria_paper_rig_as_the_reference_command(tmp_path):
    ref, rig = tmp_path / "ref.json", tmp_path / "rig.json"
    assert main(["equilibria", "--u-min", "0", "--u-max", "5", "--json", str(ref)]) == 0
    assert main(["equilibria", "--rig", "paper", "--range", "0", "5", "--json", str(rig)]) == 0
    a, b = json.loads(ref.read_text()), json.loads(rig.read_text())
    assert a["parameter"] == "u" and b["parameter"] == "input"
    assert [(sp["kind"], sp["label"]) for sp in a["special_points"]] == \
        [(sp["kind"], sp["label"]) for sp in b["special_points"]]
    assert [sp["value"] for sp in b["special_points"]] == pytest.approx(
        [sp["value"] for sp in a["special_points"]], rel=1e-10)
    assert b["sticking_threshold_u"] == pytest.approx(a["sticking_threshold_u"], rel=1e-12)
    # a Table 1 name is a path on the paper rig, continued at a fixed input
    along = tmp_path / "along.json"
    assert main(["equilibria", "--rig", "paper", "--param", "T_sl", "--range", "0.2", "0.4",
                 "--input", "2", "--json", str(along)]) == 0
    assert json.loads(along.read_text())["parameter"] == "T_sl"


# -- diagram ----------------------------------------------------------------------------------
def test_diagram_oilwell_in_the_input_with_a_seed(tmp_path, capsys):
    """A short range of the surface torque: the equilibrium points (Hopf, fold, sticking
    threshold W R mu_s) and, seeded from the simulated stick-slip at 10 kN m, cycle
    branches with their special points."""
    js, plot = tmp_path / "d.json", tmp_path / "d.png"
    assert main(["diagram", "--rig", OILWELL, "--range", "8000", "13000", "--seed", "10000",
                 "--json", str(js), "--plot", str(plot), "--quiet"]) == 0
    data = json.loads(js.read_text())
    assert data["parameter"] == "input" and data["range"] == [8000.0, 13000.0]
    points = data["special_points"]
    assert all({"kind", "value", "omega", "label"} <= set(sp) for sp in points)
    kinds = [sp["kind"] for sp in points]
    assert {"hopf", "sticking_threshold"} <= set(kinds)
    (threshold,) = [sp for sp in points if sp["kind"] == "sticking_threshold"]
    assert threshold["value"] == pytest.approx(W_OB * R_B * MU_S, rel=1e-9)
    seeded = [b for b in data["branches"] if b["kind"] == "cycle"]
    assert seeded, data["failures"]
    assert any(k in ("fold_cycle", "grazing", "period_doubling", "torus") for k in kinds)
    assert_png(plot)


def test_diagram_paper_rig_has_the_special_points_of_the_reference_command(tmp_path):
    ref, rig = tmp_path / "ref.json", tmp_path / "rig.json"
    assert main(["diagram", "--json", str(ref), "--quiet"]) == 0
    assert main(["diagram", "--rig", "paper", "--range", "0", "5", "--json", str(rig),
                 "--quiet"]) == 0
    a, b = json.loads(ref.read_text()), json.loads(rig.read_text())
    assert [sp["label"] for sp in a["special_points"]] == ["A", "D", "B", "C", "E"]
    assert [(sp["label"], sp["kind"]) for sp in b["special_points"]] == \
        [(sp["label"], sp["kind"]) for sp in a["special_points"]]
    for key in ("value", "omega"):
        assert [sp[key] for sp in b["special_points"]] == pytest.approx(
            [sp[key] for sp in a["special_points"]], rel=1e-8, abs=1e-10)


# -- sweep ------------------------------------------------------------------------------------
def test_sweep_paper_rig_as_the_reference_command(tmp_path):
    """--rig paper --values over the input: the steady states of today's voltage sweep."""
    ref, rig = tmp_path / "ref.json", tmp_path / "rig.json"
    common = ["--workers", "1", "--refine", "0", "--quiet"]
    assert main(["sweep", "--u-min", "1.5", "--u-max", "2.1", "--step", "0.3", *common,
                 "--json", str(ref)]) == 0
    assert main(["sweep", "--rig", "paper", "--values", "1.5:2.1:0.3", *common,
                 "--json", str(rig)]) == 0
    a, b = json.loads(ref.read_text()), json.loads(rig.read_text())
    assert b["parameter"] == "input"
    assert [p["u"] for p in a["points"]] == [p["input"] for p in b["points"]]
    for key in ("direction", "class"):
        assert [p[key] for p in a["points"]] == [p[key] for p in b["points"]]
    for key in ("omega_l_mean", "omega_l_max"):
        assert [p[key] for p in b["points"]] == pytest.approx([p[key] for p in a["points"]],
                                                              rel=1e-9, abs=1e-12)


def test_sweep_oilwell_in_a_path_at_a_fixed_input(tmp_path):
    """A sweep in bit.normal_force at the fixed input T_m = 10 kN m: at W = 120 000 N the
    bit's static torque W R mu_s = 14 935 N m exceeds the input by half, and the run from rest
    settles with the bit stuck (class sticking); the point is keyed by the path."""
    out, js = tmp_path / "w.csv", tmp_path / "w.json"
    assert main(["sweep", "--rig", OILWELL, "--param", "bit.normal_force", "--values",
                 "120000", "--input", "10000", "--direction", "up", "--workers", "1",
                 "--refine", "0", "--out", str(out), "--json", str(js), "--quiet"]) == 0
    data = json.loads(js.read_text())
    assert data["parameter"] == "bit.normal_force" and data["u"] == 10000.0
    (point,) = data["points"]
    assert point["bit.normal_force"] == 120000.0 and point["class"] == "sticking"
    assert list(read_csv(out)["bit.normal_force"]) == [120000.0]


def test_sweep_reference_param_keeps_working(tmp_path):
    """Today's --param NAME --values --u on the reference set-up, with --input as its alias."""
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    common = ["--param", "b_l", "--values", "0.0105", "0.02", "--workers", "1", "--refine",
              "0", "--quiet"]
    assert main(["sweep", *common, "--u", "2", "--json", str(a)]) == 0
    assert main(["sweep", *common, "--input", "2", "--json", str(b)]) == 0
    da, db = json.loads(a.read_text()), json.loads(b.read_text())
    assert da["parameter"] == "b_l" and da["u"] == 2.0 and da["points"] == db["points"]


# -- identify and excite ---------------------------------------------------------------------
def test_excite_with_the_paper_rig_is_todays_excite(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    argv = ["excite", "--signal", "steps", "--duration", "5", "--synthetic"]
    assert main([*argv, "--out", str(a)]) == 0
    assert main([*argv, "--rig", "paper", "--out", str(b)]) == 0
    assert a.read_text() == b.read_text()
    c, d = tmp_path / "c.csv", tmp_path / "d.csv"
    assert main([*argv, "--set", "T_sl=0.3", "--out", str(c)]) == 0
    assert main([*argv, "--rig", "paper", "--set", "lower.friction.T_s=0.3", "--out",
                 str(d)]) == 0
    assert c.read_text() == d.read_text() != a.read_text()


@pytest.mark.filterwarnings("ignore:.*(never drives|shorter than)")  # a short record
def test_identify_with_the_paper_rig_gives_todays_estimates(tmp_path):
    """The same fit on the paper rig (identify(..., initial=rig)) as on Table 1; the fitted
    system is written as a rig file, usable with --rig."""
    rec = tmp_path / "rec.csv"
    assert main(["excite", "--signal", "steps", "--duration", "20", "--synthetic",
                 "--u-min", "1", "--u-max", "3", "--out", str(rec)]) == 0
    results = []
    for extra in ([], ["--rig", "paper"]):
        js, out = tmp_path / f"fit{len(results)}.json", tmp_path / f"fit{len(results)}.toml"
        assert main(["identify", "--data", str(rec), "--free", "J_l,T_sl", *extra, "--out",
                     str(out), "--json", str(js), "--quiet"]) == 0
        results.append(json.loads(js.read_text()))
    for name in ("J_l", "T_sl"):
        assert results[1]["estimates"][name] == pytest.approx(results[0]["estimates"][name],
                                                              rel=1e-10)
    fitted = Rig.from_toml(tmp_path / "fit1.toml")
    assert fitted.get("T_sl") == pytest.approx(results[0]["estimates"]["T_sl"], rel=1e-10)
    assert Parameters.from_toml(tmp_path / "fit0.toml").T_sl == results[0]["estimates"]["T_sl"]


def test_identify_oilwell_recovers_the_bit_friction(tmp_path):
    """oilwell-4dof under surface-torque steps (stick, break-away, slip of the bit), its table
    and bit angles recorded noise-free: the bit's friction levels mu_s = 0.8, mu_c = 0.5
    (docs/rigs.md) are found again from 12 % and 10 % off, as identify() finds them."""
    from stickslip.identify import identify
    from stickslip.measurement import Recording, load_recording

    rig = Rig.builtin(OILWELL)
    levels, hold = np.array([14000.0, 4000.0, 16000.0, 3000.0, 12500.0, 5000.0]), 10.0
    traj = simulate(rig, (hold * np.arange(levels.size), levels), 60.0, rate=20.0,
                    rtol=1e-10, atol=1e-12)
    u = levels[np.minimum((traj.t // hold).astype(int), levels.size - 1)]
    rec = tmp_path / "oilwell.csv"
    Recording(t=traj.t, u=u, theta_u=traj.angle("table"), theta_l=traj.angle("bit"),
              source="oilwell-4dof synthetic").to_csv(rec)
    free = "bit.friction.T_s,bit.friction.T_c"
    out, js = tmp_path / "fitted.toml", tmp_path / "fit.json"
    assert main(["identify", "--rig", OILWELL, "--set", "bit.friction.T_s=0.9", "--set",
                 "bit.friction.T_c=0.45", "--data", str(rec), "--free", free, "--out",
                 str(out), "--json", str(js), "--quiet"]) == 0
    estimates = json.loads(js.read_text())["estimates"]
    assert estimates["bit.friction.T_s"] == pytest.approx(MU_S, rel=1e-6)
    assert estimates["bit.friction.T_c"] == pytest.approx(0.5, rel=1e-6)
    start = rig.replace_path("bit.friction.T_s", 0.9).replace_path("bit.friction.T_c", 0.45)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MeasurementWarning: the string's slow time scales
        direct = identify(load_recording(rec), free=free.split(","), initial=start)
    assert estimates == pytest.approx(direct.estimates, rel=1e-12)
    fitted = Rig.from_toml(out)
    assert fitted.get("bit.friction.T_s") == pytest.approx(MU_S, rel=1e-6)
    assert fitted.get("bit.normal_force") == W_OB


@pytest.mark.parametrize("command,match", [
    (["identify", "--data", "none.csv", "--out", "fit.toml"], "--free: name the parameter"),
    (["identify", "--data", "none.csv", "--out", "fit.toml", "--free", "bit.J", "--report",
      "figures"], "not yet supported for rigs other than the reference set-up"),
    (["excite", "--out", "plan.csv"],
     "excite is not yet supported for rigs other than the reference set-up"),
])
def test_identify_and_excite_bad_rig_use(command, match, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run([*command, "--rig", OILWELL]) == 2
    (line,) = error_lines(capsys.readouterr().err)
    assert match in line
    assert list(tmp_path.iterdir()) == []


# -- bad input --------------------------------------------------------------------------------
BAD = [
    (["simulate", "--rig", "nosuch", "--input", "1", "--t-end", "3"], "neither a built-in rig"),
    (["simulate", "--rig", "missing.toml", "--input", "1", "--t-end", "3"], "cannot read"),
    (["simulate", "--rig", "{bad}", "--input", "1", "--t-end", "3"], "dampng"),
    (["simulate", "--rig", "{negative}", "--input", "1", "--t-end", "3"], "'bit'.J"),
    (["simulate", "--rig", OILWELL, "--input", "1", "--t-end", "3", "--set", "bit.mass=3"],
     "nearest: "),
    (["simulate", "--rig", OILWELL, "--input", "1", "--t-end", "3", "--set", "bit.J"],
     "PATH=VALUE"),
    (["simulate", "--rig", OILWELL, "--input", "1", "--t-end", "3", "--set", "bit.J=heavy"],
     "not a number"),
    (["simulate", "--rig", OILWELL, "--input", "1", "--t-end", "3", "--set", "bit.J=-1"],
     "must be > 0"),
    (["simulate", "--rig", OILWELL, "--input", "1", "--t-end", "3", "--set", "input=1"],
     "--input"),
    (["simulate", "--rig", OILWELL, "--input", "1", "--u", "1", "--t-end", "3"],
     "--u and --input"),
    (["simulate", "--rig", OILWELL, "--t-end", "3"], "--input"),
    (["simulate", "--rig", OILWELL, "--input", "1", "--t-end", "3", "--x0", "0", "0", "0"],
     "7 numbers"),
    (["simulate", "--rig", OILWELL, "--params", "p.toml", "--input", "1", "--t-end", "3"],
     "--rig and --params"),
    (["simulate", "--rig", OILWELL, "--input", "1", "--t-end", "3", "--plot", "x.txt"],
     ".png"),
    (["equilibria", "--rig", OILWELL, "--param", "bit.normal_force", "--range", "1", "2"],
     "--input U"),
    (["equilibria", "--rig", OILWELL, "--param", "bit.normal_forc", "--range", "1", "2",
      "--input", "1"], "bit.normal_force"),
    (["equilibria", "--rig", OILWELL], "--range A B"),
    (["equilibria", "--rig", OILWELL, "--range", "0", "1", "--u-max", "2"], "not both"),
    (["diagram", "--rig", OILWELL, "--range", "0", "1", "--input", "1"], "--input"),
    (["diagram", "--rig", OILWELL, "--param", "bit.J", "--input", "1"], "--range A B"),
    (["diagram", "--param", "T_sl", "--range", "0.2", "0.3"], "--input U"),
    (["sweep", "--rig", OILWELL, "--param", "bit.normal_force", "--values", "1", "2"],
     "--input U"),
    (["sweep", "--rig", OILWELL, "--param", "spring9.k", "--values", "1", "--input", "1"],
     "spring"),
    (["sweep", "--rig", OILWELL, "--values", "1", "2", "--input", "1"], "--values"),
    (["sweep", "--rig", OILWELL], "--values V"),
    (["sweep", "--rig", OILWELL, "--values", "2", "1"], "increase"),
    (["sweep", "--u", "1", "--input", "1", "--param", "b_l", "--values", "0.01"],
     "--u and --input"),
    (["rig", "show", "nosuch"], "neither a built-in rig"),
    (["rig", "write", "nosuch", "x.toml"], "neither a built-in rig"),
    (["rig", "write", OILWELL, "."], "directory"),
    (["rig", "write", OILWELL, "sub/x.toml"], "does not exist"),
]


@pytest.mark.parametrize("argv,match", BAD)
def test_bad_input_one_line_exit_2_nothing_written(argv, match, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    good = Rig.builtin(OILWELL).to_toml_string()
    inputs = {"{bad}": good.replace("damping = 425.0", "dampng = 425.0"),
              "{negative}": good.replace("J = 471.9698", "J = -471.9698")}
    argv = list(argv)
    for i, arg in enumerate(argv):
        if arg in inputs:
            (tmp_path / "rig.toml").write_text(inputs[arg])
            argv[i] = "rig.toml"
    before = sorted(p.name for p in tmp_path.iterdir())
    outputs = {"simulate": ["--out", "o.csv"], "equilibria": ["--json", "o.json"],
               "diagram": ["--json", "o.json"], "sweep": ["--json", "o.json"]}
    code = run(argv + outputs.get(argv[0], []))
    err = error_lines(capsys.readouterr().err)
    assert code == 2
    assert len(err) == 1 and match in err[0] and "Traceback" not in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
