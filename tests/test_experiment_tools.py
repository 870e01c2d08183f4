"""Measured-vs-simulated comparison, physical-condition registry and the experiment CLI.

Recordings are synthetic (the measurement model on Table 1, 4000-count encoders); the truth is
the model itself, so a comparison with the true parameters must agree to the measurement's
noise level and one with wrong parameters must not.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from helpers import require_ufrj_data
from stickslip import Parameters
from stickslip.errors import DataError, InputError
from stickslip.experiment import (
    compare_conditions,
    compare_steady_state,
    constant_voltage_segments,
    load_conditions,
)
from stickslip.measurement import Staircase, synthetic_recording

# the assertions below read the deprecated ``klass`` on purpose (it must keep working)
pytestmark = pytest.mark.filterwarnings("ignore:.*klass is deprecated:DeprecationWarning")

NOMINAL = Parameters.nominal()
#: 3 V after 1 V (stick-slip branch) and after 4.5 V (constant-speed branch): coexistence
STAIRS = Staircase((1.0, 3.0, 4.5, 3.0), 60.0)


@pytest.fixture(scope="module")
def stepped():
    return synthetic_recording(NOMINAL, STAIRS, STAIRS.duration - 0.005, sample_rate=200.0,
                               counts_per_rev=4000, noise_std=2e-4, seed=1)


def test_comparison_follows_the_measured_attractor(stepped):
    pieces = constant_voltage_segments(stepped)
    assert [d for _, d in pieces] == ["up", "up", "up", "down"]
    results = [compare_steady_state(piece, NOMINAL) for piece, _ in pieces]
    classes = [(r.measured_class, r.simulated_class) for r in results]
    assert classes == [("stick_slip", "stick_slip"), ("stick_slip", "stick_slip"),
                       ("equilibrium", "equilibrium"), ("equilibrium", "equilibrium")]
    for r in results:
        # the true model: the distance is the velocity noise of the quantised encoder (a
        # Savitzky-Golay derivative of 1.6 mrad counts, ~0.05 rad/s rms) over the range
        assert r.distance < 0.015, r.summary()
        assert r.same_class
    stick = results[0]
    assert stick.simulated_analysis.period == pytest.approx(stick.measured_analysis.period,
                                                            rel=2e-3)
    assert 0.0 <= stick.shift < stick.simulated_analysis.period + 0.01


def test_comparison_offers_the_result_interface(stepped, tmp_path):
    from stickslip._result import Result

    piece = constant_voltage_segments(stepped)[0][0]
    r = compare_steady_state(piece, NOMINAL)
    assert isinstance(r, Result)
    frame = r.to_dataframe()
    assert list(frame.index) == ["measured", "simulated"]
    assert list(frame["class"]) == list(frame["regime"]) == ["stick_slip", "stick_slip"]
    assert frame.loc["measured", "period"] == r.measured_analysis.period
    assert frame.loc["simulated", "mean_local_max"] == r.simulated_analysis.mean_local_max
    r.to_json(tmp_path / "c.json")
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["measured"]["class"] == data["measured"]["regime"] == "stick_slip"
    fig = r.plot()
    assert len(fig.axes) == 1
    ax = fig.axes[0]
    assert [line.get_label() for line in ax.get_lines()] == ["measured (synthetic)",
                                                           "model, aligned in phase"]
    np.testing.assert_array_equal(ax.get_lines()[0].get_ydata(), r.measured)
    np.testing.assert_array_equal(ax.get_lines()[1].get_ydata(), r.simulated)
    assert ax.get_title().startswith(f"u = {r.u:.3g} V: measured stick_slip, model stick_slip")
    assert ax.get_xlabel() == "time in the analysed part [s]"


def test_comparison_tells_a_wrong_model(stepped):
    piece = constant_voltage_segments(stepped)[0][0]
    right = compare_steady_state(piece, NOMINAL)
    wrong = compare_steady_state(piece, NOMINAL.replace(T_sl=1.05 * NOMINAL.T_sl))
    assert wrong.distance > 10 * right.distance
    assert abs(wrong.simulated_analysis.period - right.measured_analysis.period) > 0.1


def test_comparison_refuses_unusable_records(stepped):
    with pytest.raises(DataError, match="constant-voltage segment"):
        compare_steady_state(stepped, NOMINAL)
    piece = constant_voltage_segments(stepped)[0][0]
    with pytest.raises(DataError, match="theta_u and theta_l"):
        compare_steady_state(piece.replace(theta_u=None), NOMINAL)
    with pytest.raises(InputError, match="start"):
        compare_steady_state(piece, NOMINAL, start="elsewhere")


def _registry(tmp_path: Path, with_recordings: bool = True) -> Path:
    low = NOMINAL.replace(T_sl=0.8 * NOMINAL.T_sl, T_cl=0.9 * NOMINAL.T_cl)
    low.to_toml(tmp_path / "low.toml")
    lines = ['[conditions.nominal]', 'params = "table1"', "normal_force = 20.5",
             'lubricant = "ondina oil 68"', "",
             "[conditions.low_force]", 'params = "low.toml"', "normal_force = 15.0",
             'description = "hypothetical: synthetic test condition"']
    if with_recordings:
        folder = tmp_path / "low_rec"
        folder.mkdir()
        for u in (1.0, 4.5):
            synthetic_recording(low, u, 60.0, sample_rate=200.0, counts_per_rev=4000,
                                noise_std=2e-4, seed=2).to_csv(folder / f"u{u}.csv")
        lines.append('recordings = "low_rec"')
    path = tmp_path / "conditions.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_conditions_registry_and_overlay(tmp_path):
    conditions = load_conditions(_registry(tmp_path))
    assert [c.name for c in conditions] == ["nominal", "low_force"]
    assert conditions[0].params.to_dict() == NOMINAL.to_dict()
    assert conditions[1].label == "low_force (15 N)"
    results = compare_conditions(conditions, quiet=True)
    nominal_e = results.diagrams["nominal"].point("E").u
    low_e = results.diagrams["low_force"].point("E").u
    # the paper's section 5.2.1: less static friction (lower normal force) shrinks the
    # coexistence region: E at a lower voltage
    assert low_e < nominal_e - 0.2
    assert nominal_e == pytest.approx(3.8344, abs=1e-3)
    experiment = results.experiments["low_force"]
    assert [p.klass for p in experiment.points] == ["stick_slip", "equilibrium"]
    data = results.to_dict()
    assert {sp["label"] for sp in data["conditions"][0]["special_points"]} >= {"A", "C", "E"}
    assert "experiment" in data["conditions"][1] and "experiment" not in data["conditions"][0]
    fig = results.plot(tmp_path / "conditions.png")
    assert (tmp_path / "conditions.png").stat().st_size > 10_000
    # (a) one friction curve per condition, (b) the overlaid diagrams with one legend entry
    # per condition
    assert len(fig.axes) == 2
    ax_f, ax_d = fig.axes
    assert ax_f.get_title() == "(a) lower-disc friction of each condition"
    assert ax_d.get_title() == "(b) bifurcation diagrams (points: SYNTHETIC recordings)"
    assert (ax_d.get_xlabel(), ax_d.get_ylabel()) == ("input voltage u [V]",
                                                      r"$\omega_l$ [rad/s]")
    legend = [text.get_text() for text in ax_d.get_legend().get_texts()]
    assert [t for t in legend if t.startswith(("nominal", "low_force"))] == \
        ["nominal: model", "low_force: model and points"]
    frame = results.to_dataframe()
    assert set(frame["condition"]) == {"nominal", "low_force"}
    e_rows = frame[frame["label"] == "E"].set_index("condition")
    assert e_rows.loc["low_force", "u"] == low_e and e_rows.loc["nominal", "u"] == nominal_e
    assert e_rows.loc["low_force", "experimental_points"] == 2
    assert e_rows.loc["nominal", "normal_force"] == 20.5


def test_registry_errors_are_named(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[conditions.x]\nparams = "missing.toml"\n')
    with pytest.raises(InputError, match=r"\[conditions.x\].*missing.toml"):
        load_conditions(bad)
    bad.write_text('[conditions.x]\nparams = "table1"\nforce = 3\n')
    with pytest.raises(InputError, match="unknown key"):
        load_conditions(bad)
    bad.write_text('[conditions.x]\nparams = "table1"\ntemperature = "warm"\n')
    with pytest.raises(InputError, match="temperature"):
        load_conditions(bad)
    bad.write_text("nothing = 1\n")
    with pytest.raises(InputError, match="no \\[conditions"):
        load_conditions(bad)


# -- CLI ------------------------------------------------------------------------------------
def test_cli_experiment_diagram_and_compare(tmp_path, stepped, capsys, monkeypatch):
    from stickslip.cli import main
    from stickslip.plots import experiment as experiment_plots

    # keep the figure the CLI draws, to check what is in it, not only that a file exists
    figures = []
    draw = experiment_plots.plot_experimental_diagram

    def keep(*args, **kwargs):
        figures.append(draw(*args, **kwargs))
        return figures[-1]

    monkeypatch.setattr(experiment_plots, "plot_experimental_diagram", keep)

    folder = tmp_path / "rec"
    folder.mkdir()
    stepped.to_csv(folder / "stairs.csv")
    js, png = tmp_path / "d.json", tmp_path / "d.png"
    assert main(["experiment", "diagram", "--data", str(folder), "--params", "/dev/null",
                 "--quiet"]) == 2            # a broken parameter file is a clear error
    capsys.readouterr()
    table1 = tmp_path / "table1.toml"
    NOMINAL.to_toml(table1)
    assert main(["experiment", "diagram", "--data", str(folder), "--params", str(table1),
                 "--json", str(js), "--plot", str(png), "--quiet"]) == 0
    points = json.loads(js.read_text())["points"]
    assert [p["class"] for p in points] == ["stick_slip", "stick_slip", "equilibrium",
                                            "equilibrium"]
    assert [round(p["u"], 6) for p in points] == [1.0, 3.0, 4.5, 3.0]
    assert all(set(p) >= {"u", "class", "omega_l_mean", "mean_local_max", "mean_local_min",
                          "period", "stick_fraction"} for p in points)
    assert png.stat().st_size > 10_000
    assert len(figures) == 1 and len(figures[0].axes) == 1
    ax = figures[0].axes[0]
    assert ax.get_xlabel() == "input voltage u [V]" and "SYNTHETIC" in ax.get_title()
    legend = [text.get_text() for text in ax.get_legend().get_texts()]
    # the model's continuation (--params) under the points of both sweep directions
    assert any(text.startswith("model: continuation") for text in legend)
    assert {"synthetic, up: mean local max", "synthetic, down: mean $\\omega_l$"} <= set(legend)
    cj = tmp_path / "c.json"
    assert main(["experiment", "compare", "--data", str(folder / "stairs.csv"), "--params",
                 str(table1), "--segment", "3", "--json", str(cj), "--quiet"]) == 0
    result = json.loads(cj.read_text())
    assert result["measured"]["class"] == result["simulated"]["class"] == "equilibrium"
    assert result["distance"] < 0.015
    assert main(["experiment", "compare", "--data", str(folder / "stairs.csv"), "--params",
                 str(table1), "--segment", "9"]) == 2
    assert "4 constant-voltage segment" in capsys.readouterr().err


def test_cli_experiment_analyze_with_column_names_and_rpm(tmp_path, capsys):
    from stickslip.cli import main

    # a speed-only record with its own column names, speed in rpm, and a torque column
    t = np.arange(0.0, 20.0, 1e-3)
    phase = t % 1.0
    w = np.where(phase < 0.4, 0.0, 5.0 * np.sin(np.pi * (phase - 0.4) / 0.6))  # rad/s
    torque = 0.1 + 0.02 * w
    rpm = w * 60.0 / (2.0 * math.pi)
    path = tmp_path / "bit.csv"
    path.write_text("time,bit_speed,bit_torque\n" + "".join(
        f"{a:.17g},{b:.17g},{c:.17g}\n" for a, b, c in zip(t, rpm, torque, strict=True)))
    js = tmp_path / "a.json"
    assert main(["experiment", "analyze", "--data", str(path), "--time", "time", "--speed",
                 "bit_speed", "--speed-unit", "rpm", "--torque", "bit_torque", "--window",
                 "2", "20", "--json", str(js), "--plot", str(tmp_path / "a.png"),
                 "--quiet"]) == 0
    data = json.loads(js.read_text())
    assert data["class"] == "stick_slip"
    assert data["n_cycles"] >= 16
    assert data["period"] == pytest.approx(1.0, abs=1e-3)
    assert data["stick_fraction"] == pytest.approx(0.4, abs=0.01)
    assert data["peak_speed"] == pytest.approx(5.0, rel=1e-3)       # rad/s, not rpm
    curve = data["friction_curve"]
    assert curve and all(set(p) >= {"omega", "torque"} for p in curve)
    for p in curve:  # the torque is 0.1 + 0.02 omega on the slip phases
        assert p["torque"] == pytest.approx(0.1 + 0.02 * p["omega"], abs=2e-3)
    assert main(["experiment", "analyze", "--data", str(path), "--speed", "nope"]) == 2
    assert "nope" in capsys.readouterr().err


def test_cli_analyze_on_the_ufrj_recording(tmp_path):
    from stickslip.cli import main

    ufrj_file = require_ufrj_data()
    js = tmp_path / "ufrj.json"
    assert main(["experiment", "analyze", "--data", str(ufrj_file),
                 "--time", "Time_Sample_175_complete", "--speed",
                 "Bit_Speed_Sample_175_complete", "--speed-unit", "rpm", "--torque",
                 "Bit_Torque_Sample_175_complete", "--window", "37", "41", "--json", str(js),
                 "--quiet"]) == 0
    data = json.loads(js.read_text())
    # the README's description: sustained stick-slip, ~0.37 s cycles, peaks near 200 rpm
    assert data["class"] == "stick_slip"
    assert data["n_cycles"] >= 9
    assert data["period"] == pytest.approx(0.37, abs=0.02)
    assert 150 < data["peak_speed"] * 60 / (2 * math.pi) < 260
    assert len(data["friction_curve"]) >= 5
