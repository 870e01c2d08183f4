"""The command line: outputs, one-line errors, exit codes."""

from __future__ import annotations

import argparse
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from helpers import assert_png
from stickslip.cli import build_parser, main

#: the subcommands of ``stickslip``, in the order of the README's command list
DOCUMENTED = ("simulate", "params", "equilibria", "diagram", "sweep", "study", "map",
              "control", "startup", "uncertainty", "identify", "excite", "experiment",
              "reproduce")
#: the commands that have subcommands of their own
NESTED = {"params": ("show", "write"), "control": ("compare",),
          "experiment": ("diagram", "compare", "analyze", "conditions", "validate")}


def assert_svg(path: Path) -> None:
    """Well-formed SVG (an <svg> root) that draws something (paths)."""
    root = ET.parse(path).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert len(root.findall(".//{http://www.w3.org/2000/svg}path")) > 5


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The subcommands of ``parser`` by name, in order ({} for a leaf command)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def test_the_documented_commands_and_each_help_exits_0(capsys):
    top = _subcommands(build_parser())
    assert tuple(top) == DOCUMENTED
    assert {name: tuple(_subcommands(p)) for name, p in top.items() if _subcommands(p)} == NESTED
    paths = [[name] for name in DOCUMENTED] + [[name, sub] for name, subs in NESTED.items()
                                               for sub in subs]
    for path in paths:
        with pytest.raises(SystemExit) as exc:
            main([*path, "--help"])
        assert exc.value.code == 0, path
        assert capsys.readouterr().out.startswith(f"usage: stickslip {' '.join(path)}")


def test_module_and_console_script_list_the_commands():
    from importlib.metadata import entry_points

    proc = subprocess.run([sys.executable, "-m", "stickslip.cli", "--help"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "{" + ",".join(DOCUMENTED) + "}" in proc.stdout
    (script,) = [e for e in entry_points(group="console_scripts") if e.name == "stickslip"]
    assert script.value == "stickslip.cli:main" and script.load() is main


def test_simulate_writes_csv_and_plot(tmp_path, capsys):
    out = tmp_path / "traj.csv"
    plot = tmp_path / "traj.png"
    code = main(["simulate", "--u", "1.0", "--t-end", "30", "--out", str(out), "--plot",
                 str(plot)])
    assert code == 0
    assert "integration reached t_end" in capsys.readouterr().out
    frame = pd.read_csv(out, comment="#")
    assert frame["t"].iloc[-1] == 30.0 and plot.stat().st_size > 0
    assert_png(plot)


def test_params_write_and_show(tmp_path, capsys):
    path = tmp_path / "nominal.toml"
    assert main(["params", "write", str(path)]) == 0
    assert main(["params", "show", "--params", str(path)]) == 0
    out = capsys.readouterr().out
    assert "k_theta" in out and "0.0775" in out and "N m/rad" in out


@pytest.mark.parametrize("argv,match", [
    (["simulate", "--u", "nan", "--t-end", "3"], "not a finite number"),
    (["simulate", "--u", "1", "--t-end", "-3"], "--t-end: -3 must be > 0"),
    (["simulate", "--u", "1", "--t-end", "3", "--method", "rk4"], "invalid choice"),
    (["simulate", "--u", "1", "--t-end", "3", "--params", "/nonexistent.toml"], "cannot read"),
    (["simulate", "--t-end", "3"], "--u"),
])
def test_bad_input_one_line_exit_2(argv, match, capsys):
    code = _run(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and match in err and "Traceback" not in err


def test_invalid_parameter_file_names_field(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    assert main(["params", "write", str(path)]) == 0
    path.write_text(path.read_text().replace("k_theta = 0.0775", "k_theta = -0.0775"))
    code = main(["params", "show", "--params", str(path)])
    err = capsys.readouterr().err
    assert code == 2 and "k_theta" in err and "-0.0775" in err


def test_console_script_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("J_u = 'heavy'\n")
    proc = subprocess.run([sys.executable, "-m", "stickslip.cli", "params", "show", "--params",
                           str(bad)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1


def _run(argv):
    try:
        return main(argv)
    except SystemExit as exc:  # argparse errors exit directly with code 2
        return exc.code


def test_equilibria_table_json_and_plot(tmp_path, capsys):
    import json

    assert main(["equilibria"]) == 0
    out = capsys.readouterr().out
    assert "sticking threshold" in out and "subcritical" in out and "hopf" in out
    path, plot = tmp_path / "eq.json", tmp_path / "eq.svg"
    assert main(["equilibria", "--u-min", "0", "--u-max", "5", "--json", str(path),
                 "--plot", str(plot)]) == 0
    data = json.loads(path.read_text())
    assert {"sticking_threshold_u", "unstable_omega_interval", "hopf", "branch"} <= set(data)
    assert plot.read_text().lstrip().startswith("<?xml")
    assert_svg(plot)


def test_equilibria_bad_range_exit_2(capsys):
    assert main(["equilibria", "--u-min", "3", "--u-max", "1"]) == 2
    assert "u_min < u_max" in capsys.readouterr().err


def test_diagram_json_and_plot(tmp_path, capsys):
    import json

    path, plot = tmp_path / "d.json", tmp_path / "d.png"
    assert main(["diagram", "--json", str(path), "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    assert "discontinuous_fold" in out and " E " in out
    data = json.loads(path.read_text())
    assert [sp["label"] for sp in data["special_points"]] == ["A", "D", "B", "C", "E"]
    assert plot.stat().st_size > 10_000
    assert_png(plot)


def test_sweep_outputs_and_resume(tmp_path, capsys):
    import json

    out, js, plot = tmp_path / "s.csv", tmp_path / "s.json", tmp_path / "s.png"
    argv = ["sweep", "--u-min", "1.5", "--u-max", "4.2", "--step", "0.3", "--workers", "1",
            "--out", str(out), "--json", str(js), "--plot", str(plot)]
    assert main(argv) == 0
    data = json.loads(js.read_text())
    point_keys = {"u", "direction", "class", "omega_l_min", "omega_l_max", "omega_l_mean",
                  "mean_local_max", "mean_local_min", "period", "stick_fraction", "converged"}
    assert point_keys <= set(data["points"][0])
    assert {"direction", "u", "from", "to"} <= set(data["transitions"][0])
    assert (tmp_path / "s.csv.store.jsonl").exists() and plot.stat().st_size > 0
    assert_png(plot)
    capsys.readouterr()
    assert main(argv + ["--resume"]) == 0
    assert "0 computed" in capsys.readouterr().out


def test_sweep_map_cli(tmp_path):
    import json

    js = tmp_path / "m.json"
    assert main(["sweep", "--u-min", "2", "--u-max", "4", "--step", "0.5", "--param", "b_l",
                 "--values", "0.0105", "0.02", "--workers", "1", "--refine", "0",
                 "--json", str(js), "--quiet"]) == 0
    data = json.loads(js.read_text())
    assert len(data["classes"]) == 2 and len(data["classes"][0]) == 5


def test_sweep_map_cli_writes_csv_json_plot_and_summary(tmp_path, capsys):
    import json

    out, js, plot = tmp_path / "m.csv", tmp_path / "m.json", tmp_path / "m.svg"
    assert main(["sweep", "--u-min", "2", "--u-max", "3", "--step", "0.5", "--param", "b_l",
                 "--values", "0.0105", "0.02", "--workers", "1", "--refine", "0",
                 "--out", str(out), "--json", str(js), "--plot", str(plot)]) == 0
    assert capsys.readouterr().out.startswith("map over u x b_l: 6 steady states, ")
    data, frame = json.loads(js.read_text()), pd.read_csv(out)
    assert list(frame.columns) == list(data["points"][0]) and len(frame) == 6
    assert list(frame["class"]) == [c for row in data["classes"] for c in row]
    assert_svg(plot)


def _made_up_map():
    """A 2 x 3 SweepMap of made-up steady states (no simulation): statistic k of the cell
    (i, j) is 100 i + 10 j + k, NaN period at rest; the points of row 1 stored in reverse."""
    from stickslip.sweep import SteadyState, SweepMap, SweepPoint, Transition

    regimes = [["sticking", "stick_slip", "equilibrium"], ["stick_slip", "stick_slip", "cycle"]]
    values, u = np.array([0.0105, 0.02]), np.array([1.0, 2.0, 3.0])
    rows = []
    for i in range(2):
        row = []
        for j in range(3):
            stats = {name: 100.0 * i + 10 * j + k for k, name in enumerate(STATISTICS)}
            stats["converged"] = True
            if regimes[i][j] in ("sticking", "equilibrium"):
                stats["period"] = None
            state = SteadyState.from_dict({"u": u[j], "class": regimes[i][j], "x": [0.0] * 3,
                                           "modes": [1, 1], **stats})
            row.append(SweepPoint(float(u[j]), "up", j, state))
        rows.append(tuple(row if i == 0 else row[::-1]))
    transitions = ((0.0105, Transition("up", 1.5, "sticking", "stick_slip", (1.0, 2.0))),)
    return SweepMap("b_l", values, u, "up", np.array(regimes), tuple(rows), transitions,
                    {"computed": 6, "reused": 0, "elapsed": 0.25, "executor": "serial"})


STATISTICS = ("omega_l_min", "omega_l_max", "omega_l_mean", "mean_local_max", "mean_local_min",
              "std_local_max", "std_local_min", "omega_u_min", "omega_u_max", "omega_u_mean",
              "period", "stick_fraction", "converged", "t_simulated")


def test_sweep_map_result_interface(tmp_path):
    """The map the sweep command writes: CSV byte-identical to the frame the CLI built inline
    before SweepMap.to_csv (the JSON points as rows), a frame of one row per cell, the JSON,
    the summary line the CLI printed, and a figure."""
    import json

    from stickslip._result import Result
    from stickslip.sweep.grid import CLASS_CODES
    from stickslip.vocabulary import REGIME_CODES

    m = _made_up_map()
    assert isinstance(m, Result) and CLASS_CODES is REGIME_CODES
    m.to_csv(tmp_path / "m.csv")
    inline = pd.DataFrame([dict(p.to_dict("u"), b_l=v)
                           for v, row in zip(m.values, m.rows, strict=True) for p in row])
    assert (tmp_path / "m.csv").read_text() == inline.to_csv(index=False)

    frame = m.to_dataframe()
    assert list(frame.columns) == ["b_l", "u", "regime", "regime_code", *STATISTICS]
    assert list(frame["b_l"]) == [0.0105] * 3 + [0.02] * 3
    assert list(frame["u"]) == [1.0, 2.0, 3.0] * 2
    assert list(frame["regime"]) == list(m.classes.ravel())
    assert list(frame["regime_code"]) == [REGIME_CODES[r] for r in m.classes.ravel()]
    assert frame["omega_u_max"].tolist() == [100.0 * i + 10 * j + 8 for i in range(2)
                                             for j in range(3)]
    assert frame["period"].isna().tolist() == [True, False, True, False, False, False]

    m.to_json(tmp_path / "m.json")
    data = json.loads((tmp_path / "m.json").read_text())
    assert data == m.to_dict() and data["classes"] == m.classes.tolist()
    assert data["points"][0]["period"] is None and data["transitions"][0]["b_l"] == 0.0105
    assert m.summary() == "map over u x b_l: 6 steady states, 1 transitions, 0.25 s"
    assert m.plot(tmp_path / "m.svg") is not None
    assert_svg(tmp_path / "m.svg")


@pytest.mark.parametrize("argv,match", [
    (["sweep", "--resume"], "--out"),
    (["sweep", "--param", "b_l"], "go together"),
    (["sweep", "--step", "0"], "step"),
    (["sweep", "--u", "1", "--param", "J_x", "--values", "1", "2", "--workers", "1"],
     "J_x"),
])
def test_sweep_bad_input(argv, match, capsys):
    assert main(argv) == 2
    assert match in capsys.readouterr().err


def test_study_json(tmp_path, capsys):
    import json

    js, plot = tmp_path / "s.json", tmp_path / "s.png"
    assert main(["study", "viscous", "--json", str(js), "--plot", str(plot), "--quiet"]) == 0
    data = json.loads(js.read_text())
    assert len(data["members"]) >= 3
    member = data["members"][0]
    assert {"name", "static", "minimum_omega", "minimum_torque", "max_negative_slope",
            "low_velocity_slope", "viscous_slope", "special_points"} <= set(member)
    assert {"kind", "u", "omega_l"} <= set(member["special_points"][0])
    assert plot.stat().st_size > 10_000
    assert_png(plot)


def test_excite_plan_file_format(tmp_path, capsys):
    """The plan is the comment line, ``t,u`` and one repr'd row per level, exactly as the CLI
    wrote it inline before measurement.excitation.write_plan (a chirp: one row per DAC tick)."""
    from stickslip.errors import InputError
    from stickslip.measurement import Chirp
    from stickslip.measurement.excitation import write_plan

    plan = tmp_path / "plan.csv"
    assert main(["excite", "--out", str(plan), "--signal", "chirp", "--duration", "2"]) == 0
    assert capsys.readouterr().out == f"wrote excitation plan {plan} (200 levels over 2 s)\n"
    t_k, u_k = Chirp(f0=0.02, f1=2.0, sweep_duration=2.0, u_min=0.0, u_max=3.0,
                     dac_rate=100.0).samples(2.0)
    assert plan.read_text() == (
        "# stickslip excitation plan: chirp, seed 0; zero-order hold: u [V] from t [s] until "
        "the next row\nt,u\n" + "".join(f"{float(t)!r},{float(u)!r}\n" for t, u in
                                        zip(t_k, u_k, strict=True)))
    # plain numbers that read back to the same doubles (numpy 2 once wrote "np.float64(...)")
    back = np.loadtxt(plan, delimiter=",", skiprows=2)
    assert np.array_equal(back[:, 0], t_k) and np.array_equal(back[:, 1], u_k)
    with pytest.raises(InputError, match="2 times but 1 voltages"):
        write_plan(tmp_path / "bad.csv", (t_k[:2], u_k[:1]), label="x")


def test_study_unknown_name_exit_2(capsys):
    try:
        code = main(["study", "sideways"])
    except SystemExit as exc:
        code = exc.code
    assert code == 2 and "invalid choice" in capsys.readouterr().err
