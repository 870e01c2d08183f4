"""examples/physical_conditions.py runs end to end (quick mode) and its registry works with the
CLI. The two non-nominal conditions are hypothetical; only the paper's qualitative finding
(lower normal force -> fold E at a lower voltage) is checked, no numbers of the paper."""

from __future__ import annotations

import json

import pytest

from helpers import load_example
from stickslip.cli import main as cli_main

NAMES = ["nominal", "low_force", "cold"]


def _example():
    return load_example("physical_conditions")


@pytest.fixture(scope="module")
def example_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("conditions_example")
    assert _example().main(["--out", str(out), "--quick"]) == 0
    return out


def _u(entry: dict, label: str) -> float:
    return next(sp["u"] for sp in entry["special_points"] if sp["label"] == label)


def test_example_writes_everything(example_out):
    expected = ["nominal.toml", "low_force.toml", "cold.toml", "conditions.toml",
                "conditions.json", "conditions.png"]
    expected += [f"recordings/{name}/staircase.csv" for name in NAMES]
    for name in expected:
        path = example_out / name
        assert path.is_file() and path.stat().st_size > 0, name


def test_example_results(example_out):
    data = json.loads((example_out / "conditions.json").read_text())
    conditions = {c["name"]: c for c in data["conditions"]}
    assert list(conditions) == NAMES
    # the paper's qualitative finding (section 5.2): lower normal force -> E at a lower voltage
    assert _u(conditions["low_force"], "E") < _u(conditions["nominal"], "E")
    for name, entry in conditions.items():
        assert "HYPOTHETICAL" in entry["description"] or name == "nominal"
        assert "SYNTHETIC" in entry["description"]
        assert entry["experiment"]["synthetic"] is True
        classes = {p["class"] for p in entry["experiment"]["points"]}
        assert {"stick_slip", "equilibrium"} <= classes, (name, classes)


def test_registry_through_cli(example_out, tmp_path):
    out = tmp_path / "cli.json"
    code = cli_main(["experiment", "conditions", "--registry",
                     str(example_out / "conditions.toml"), "--json", str(out), "--quiet"])
    assert code == 0
    data = json.loads(out.read_text())
    assert [c["name"] for c in data["conditions"]] == NAMES
    example = json.loads((example_out / "conditions.json").read_text())
    for mine, theirs in zip(example["conditions"], data["conditions"], strict=True):
        assert [sp["label"] for sp in mine["special_points"]] == \
            [sp["label"] for sp in theirs["special_points"]]
        assert _u(mine, "E") == pytest.approx(_u(theirs, "E"), abs=1e-9)
