"""The command line: outputs, one-line errors, exit codes."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest

from stickslip.cli import main


def test_simulate_writes_csv_and_plot(tmp_path, capsys):
    out = tmp_path / "traj.csv"
    plot = tmp_path / "traj.png"
    code = main(["simulate", "--u", "1.0", "--t-end", "30", "--out", str(out), "--plot",
                 str(plot)])
    assert code == 0
    assert "integration reached t_end" in capsys.readouterr().out
    frame = pd.read_csv(out, comment="#")
    assert frame["t"].iloc[-1] == 30.0 and plot.stat().st_size > 0


def test_params_write_and_show(tmp_path, capsys):
    path = tmp_path / "nominal.toml"
    assert main(["params", "write", str(path)]) == 0
    assert main(["params", "show", "--params", str(path)]) == 0
    out = capsys.readouterr().out
    assert "k_theta" in out and "0.0775" in out and "N m/rad" in out


@pytest.mark.parametrize("argv,match", [
    (["simulate", "--u", "nan", "--t-end", "3"], "not a finite number"),
    (["simulate", "--u", "1", "--t-end", "-3"], "t_end"),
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


def test_study_unknown_name_exit_2(capsys):
    try:
        code = main(["study", "sideways"])
    except SystemExit as exc:
        code = exc.code
    assert code == 2 and "invalid choice" in capsys.readouterr().err
