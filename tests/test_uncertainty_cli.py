"""``stickslip uncertainty``: the JSON layout the issue spells out, the figure, a fit from
``identify --json`` end to end, and bad input as one line with exit 2."""

from __future__ import annotations

import json
import warnings

import pytest

import stickslip as ss
from helpers import assert_png
from stickslip.cli import main
from stickslip.identify import FitOptions, identify
from stickslip.measurement import RandomSteps, synthetic_recording

DISTRIBUTIONS = """
[parameters.T_sl]
distribution = "normal"
mean = 0.2781
std = 0.003
[parameters.k_theta]
distribution = "uniform"
low = 0.076
high = 0.079
"""


def _run(argv):
    try:
        return main(argv)
    except SystemExit as exc:  # argparse errors exit directly with code 2
        return exc.code


@pytest.fixture(scope="module")
def fit_json(tmp_path_factory):
    """The JSON of a real identification of synthetic measurements (the reference set-up)."""
    rec = synthetic_recording(ss.Parameters.nominal(), RandomSteps(
        u_min=0.0, u_max=4.5, hold_min=2.0, hold_max=6.0, seed=3, dac_rate=200.0), 40.0,
        sample_rate=200.0, noise_std=2e-3, seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = identify(rec, free=["T_sl", "k_theta", "b_l"], initial=ss.Parameters.nominal(),
                       options=FitOptions(fit_to="angles"))
    path = tmp_path_factory.mktemp("fit") / "fit.json"
    fit.to_json(path)
    return path


def test_both_methods_json_layout_and_figure(tmp_path, capsys):
    dist = tmp_path / "d.toml"
    dist.write_text(DISTRIBUTIONS)
    out, fig = tmp_path / "u.json", tmp_path / "u.png"
    code = _run(["uncertainty", "--distributions", str(dist), "--samples", "40",
                 "--method", "both", "--seed", "4", "--workers", "1", "--grid", "11",
                 "--json", str(out), "--plot", str(fig), "--quiet"])
    assert code == 0
    data = json.loads(out.read_text())
    assert [p["label"] for p in data["special_points"]] == ["A", "D", "B", "C", "E"]
    for p in data["special_points"]:
        assert set(p) >= {"label", "kind", "value", "std", "quantiles", "sensitivities",
                          "std_linear"}
        assert list(p["quantiles"]) == ["0.025", "0.5", "0.975"]
        assert set(p["sensitivities"]) == {"T_sl", "k_theta"}
        assert p["quantiles"]["0.025"] <= p["quantiles"]["0.5"] <= p["quantiles"]["0.975"]
    assert len(data["probability"]["stick_slip"]) == 11
    assert data["method"] == "both" and data["seed"] == 4
    assert_png(fig)
    assert capsys.readouterr().out == ""


def test_a_fit_from_identify_json_end_to_end(fit_json, tmp_path, capsys):
    out = tmp_path / "u.json"
    code = _run(["uncertainty", "--fit", str(fit_json), "--method", "linear",
                 "--json", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "first order" in printed and "E " in printed
    data = json.loads(out.read_text())
    fit = json.loads(fit_json.read_text())
    assert [p["path"] for p in data["parameters"]] == ["T_sl", "k_theta", "b_l"]
    assert data["parameters"][0]["center"] == fit["estimates"]["T_sl"]
    e = next(p for p in data["special_points"] if p["label"] == "E")
    assert "std_linear" not in e and e["std"] > 0
    # the band is the normal one: value +- 1.96 std
    assert e["quantiles"]["0.975"] - e["value"] == pytest.approx(1.959964 * e["std"])


@pytest.mark.parametrize("body,args,message", [
    ("", ["--fit", "FIT"], "without standard_errors"),
    ('[parameters.T_sl]\nmean = 0.28\nstd = -0.01\n', ["--distributions", "F"], "std"),
    ('[parameters.T_sl]\nmean = 0.28\nstd = 0.01\n[parameters.k_theta]\nmean = 0.0775\n'
     'std = 0.001\n[correlation]\nmatrix = [[1.0, 1.5], [1.5, 1.0]]\n', ["--distributions", "F"],
     "correlation"),
    ('[parameters.T_slip]\nmean = 0.28\nstd = 0.01\n', ["--distributions", "F"],
     "unknown parameter path"),
    ('[parameters.T_sl]\nmean = 0.28\nstd = 0.01\n', ["--distributions", "F", "--resume"],
     "--resume needs --store"),
    ('[parameters.T_sl]\nmean = 0.28\nstd = 0.01\n', ["--distributions", "F", "--map",
                                                       "k_theta", "0.07", "0.08", "x"],
     "--map"),
    ('[parameters.T_sl]\nmean = 0.28\nstd = 0.01\n', ["--distributions", "F", "--rig",
                                                       "paper"], "--range"),
    ('[parameters.T_sl]\nmean = 0.28\nstd = 0.01\n', ["--distributions", "F", "--samples",
                                                       "1"], "--samples"),
])
def test_bad_input_one_line_exit_2(tmp_path, capsys, body, args, message):
    if args[0] == "--fit":
        path = tmp_path / "fit.json"
        path.write_text(json.dumps({"estimates": {"T_sl": 0.28}, "correlation": None}))
    else:
        path = tmp_path / "d.toml"
        path.write_text(body)
    argv = ["uncertainty", *[str(path) if a in ("FIT", "F") else a for a in args],
            "--json", str(tmp_path / "out.json")]
    code = _run(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and message in err and "Traceback" not in err
    assert not (tmp_path / "out.json").exists()
