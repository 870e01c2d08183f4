"""``stickslip reproduce --quick``: every file, the special points, an HTML page that references
only existing files and renders in a real browser with its images loaded.

Reference values of the special points: the continuation results asserted independently in
test_equilibria.py / test_cycles.py (closed-form threshold, Hopf points from the
linearisation, folds from the cycle branches), and the paper's statements (section 4.1:
unstable equilibria for omega_eq in [0.0610, 2.830] rad/s, stick-slip up to about 3.8 V).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from helpers import require_chromium
from stickslip.report import referenced_files

#: the nominal diagram, long sweeps or whole reports: part of CI, skipped by -m "not slow"
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    from stickslip.cli import main

    out = tmp_path_factory.mktemp("reproduce")
    assert main(["reproduce", "--out", str(out), "--quick", "--quiet"]) == 0
    return out


EXPECTED = ["index.html", "data/table1.json", "data/table1.toml", "data/diagram.json",
            "data/special_points.json", "data/special_points.csv", "data/sweep.json",
            "data/sweep.csv", "data/experimental_diagram.json",
            "data/experimental_diagram.csv", "data/time_series.json", "data/summary.json",
            "data/study_low-velocity.json", "data/study_negative-damping.json",
            "data/study_viscous.json", "data/stability_map.json", "data/uncertainty.json",
            "data/uncertainty_fit.json"] + [
    f"figures/{name}.{ext}" for name in
    ("fig05_friction", "fig07_diagram", "fig08_low-velocity", "fig09_negative-damping",
     "fig10_viscous", "fig_map_scale", "fig11a_sweep", "fig11b_synthetic_experiment",
     "fig12_time_series", "fig_uncertainty")
    for ext in ("png", "svg")]


def test_every_file_is_there(quick_run: Path):
    for rel in EXPECTED:
        path = quick_run / rel
        assert path.is_file() and path.stat().st_size > 200, rel
    for rel in EXPECTED:
        if rel.endswith(".json"):
            json.loads((quick_run / rel).read_text())  # valid JSON


def test_special_points_table(quick_run: Path):
    rows = {r["label"]: r for r in json.loads(
        (quick_run / "data" / "special_points.json").read_text())}
    assert set(rows) == {"A", "B", "C", "D", "E"}
    assert rows["A"]["kind"] == "sticking_threshold"
    assert rows["A"]["u"] == pytest.approx(0.1508513, abs=1e-6)
    assert rows["B"]["kind"] == rows["C"]["kind"] == "hopf"
    assert rows["B"]["criticality"] == rows["C"]["criticality"] == "subcritical"
    assert rows["B"]["u"] == pytest.approx(0.1848766, abs=1e-6)
    assert rows["C"]["u"] == pytest.approx(1.6851288, abs=1e-6)
    assert rows["D"]["kind"] == rows["E"]["kind"] == "discontinuous_fold"
    assert rows["D"]["u"] == pytest.approx(0.18462537, abs=1e-6)
    assert rows["E"]["u"] == pytest.approx(3.834407, abs=1e-4)
    # next to the paper's statements, at the paper's precision
    assert abs(rows["B"]["difference"]) < 1e-3 and rows["B"]["paper_quantity"] == "omega_l"
    assert abs(rows["C"]["difference"]) < 1e-2
    assert abs(rows["E"]["difference"]) < 0.1 and rows["E"]["paper_quantity"] == "u"
    assert rows["A"]["paper_value"] is None  # the paper states no number for it


def test_synthetic_results_are_labelled_and_consistent(quick_run: Path):
    experiment = json.loads((quick_run / "data" / "experimental_diagram.json").read_text())
    assert experiment["synthetic"] is True
    classes = {(round(p["u"], 6), p["direction"]): p["class"] for p in experiment["points"]}
    assert classes[(3.0, "up")] == "stick_slip" and classes[(3.0, "down")] == "equilibrium"
    assert classes[(0.0, "up")] == "sticking" and classes[(5.0, "up")] == "equilibrium"
    series = json.loads((quick_run / "data" / "time_series.json").read_text())
    assert [(s["u"], s["measured"]["class"]) for s in series] == [
        (1.0, "stick_slip"), (3.0, "stick_slip"), (3.0, "equilibrium"), (4.5, "equilibrium")]
    assert all(s["same_class"] and s["distance"] < 0.02 and s["synthetic"] for s in series)
    page = (quick_run / "index.html").read_text()
    assert page.count("SYNTHETIC DATA, NOT MEASURED") >= 2


def test_report_has_the_stability_map(quick_run: Path):
    """The map of 0-8 V x friction scale 0.6-1.4 with the curves of A-E, each crossing
    from the lowest to the highest scale, and the coexistence region between C and E."""
    data = json.loads((quick_run / "data" / "stability_map.json").read_text())
    assert data["x"] == "u" and data["y"] == "lower.friction.scale"
    assert data["x_range"] == [0.0, 8.0] and data["y_range"] == [0.6, 1.4]
    assert sorted(c["label"] for c in data["curves"]) == ["A", "B", "C", "D", "E"]
    assert all([e["reason"] for e in c["ends"]] == ["left_range", "left_range"]
               for c in data["curves"])
    assert "coexistence" in {r["name"] for r in data["regions"]}
    page = (quick_run / "index.html").read_text()
    assert "Stability map" in page and "coexistence interval C-E" in page


def test_uncertainty_section_bands_the_true_points(quick_run: Path):
    """The synthetic identification's bands on A-E: every point with a first-order and a
    Monte Carlo spread that agree to within 4 Monte Carlo errors (100 samples), the true
    E (Table 1's diagram) inside its 95 % band, and the page labels the data synthetic."""
    data = json.loads((quick_run / "data" / "uncertainty.json").read_text())
    points = {p["label"]: p for p in data["special_points"]}
    assert sorted(points) == ["A", "B", "C", "D", "E"]
    truth = {r["label"]: r["u"] for r in json.loads(
        (quick_run / "data" / "special_points.json").read_text())}
    for label, p in points.items():
        assert abs(p["std"] - p["std_linear"]) <= 4 * p["std_error_of_std"], label
    e = points["E"]
    assert e["quantiles"]["0.025"] <= truth["E"] <= e["quantiles"]["0.975"]
    page = (quick_run / "index.html").read_text()
    assert "Uncertainty: bands on A-E" in page and "SYNTHETIC DATA" in page


def test_html_references_only_existing_files(quick_run: Path):
    page = (quick_run / "index.html").read_text()
    refs = referenced_files(page)
    assert refs, "the report references no files"
    missing = [r for r in refs if not (quick_run / r).is_file()]
    assert missing == []
    # every figure and data file of the run is reachable from the page
    assert {r for r in EXPECTED if r != "index.html"} <= set(refs)


def test_report_renders_in_a_browser(quick_run: Path):
    from stickslip.report.browser import check_rendering

    chromium = require_chromium()
    check = check_rendering(quick_run / "index.html", chromium=chromium)
    assert check.status == "ok", check
    assert check.images_total == 10 and check.images_loaded == 10
    assert "reproduced" in check.title


def test_out_must_be_a_directory(tmp_path, capsys):
    from stickslip.cli import main

    afile = tmp_path / "file"
    afile.write_text("x")
    assert main(["reproduce", "--out", str(afile), "--quick", "--quiet"]) == 2
    assert "it is a file, not a folder" in capsys.readouterr().err
