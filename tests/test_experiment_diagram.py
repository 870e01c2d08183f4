"""Experimental bifurcation diagram from synthetic steady-state recordings.

Truth: the exact event-driven simulation of the same staircase without quantisation or noise,
continued at each voltage from its true state at the step by the simulator's own steady-state
detection (:func:`stickslip.sweep.steady_state.settle`, exact extrema). The experimental
pipeline sees only 4000-count encoder angles with noise at 200 Hz.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from stickslip import Parameters, simulate
from stickslip.errors import DataError
from stickslip.experiment.diagram import experimental_diagram
from stickslip.measurement import Staircase, synthetic_recording
from stickslip.sweep.steady_state import settle

# the assertions below read the deprecated ``klass`` on purpose (it must keep working);
# test_points_carry_the_regime checks the warning itself
pytestmark = pytest.mark.filterwarnings("ignore:.*klass is deprecated:DeprecationWarning")

NOMINAL = Parameters.nominal()
#: transitions of the nominal diagram (continuation, test_cycles / test_equilibria): A, B/D,
#: C, E [V]; classification is not asserted within 0.15 V of them, nor below 0.6 V where the
#: stick-slip period (> 10 s, diverging at A) leaves too few cycles in a 60 s hold
TRANSITIONS = (0.1509, 0.1848, 1.6851, 3.8344)
HOLD = 60.0
STAIRS = Staircase.up_down(0.0, 5.0, 0.25, HOLD)


@pytest.fixture(scope="module")
def staircase():
    rec = synthetic_recording(NOMINAL, STAIRS, STAIRS.duration, sample_rate=200.0,
                              counts_per_rev=4000, noise_std=2e-4, seed=3)
    exact = simulate(NOMINAL, STAIRS.samples(), STAIRS.duration, rate=200.0)
    return rec, exact


def _truth(exact, k: int):
    i = int(round(k * HOLD * 200.0))
    x0 = (exact.alpha[i], exact.omega_u[i], exact.omega_l[i])
    return settle(NOMINAL, STAIRS.levels[k], x0, (int(exact.mode_u[i]), int(exact.mode_l[i])))


def _assessed(u: float) -> bool:
    return (u == 0.0 or u > 0.6) and all(abs(u - t) > 0.15 for t in TRANSITIONS)


def test_staircase_diagram_matches_the_simulated_truth(staircase):
    rec, exact = staircase
    diagram = experimental_diagram(rec, quiet=True)
    assert len(diagram.points) == len(STAIRS.levels)
    assert diagram.synthetic
    checked = {"sticking": 0, "equilibrium": 0, "stick_slip": 0}
    for k, point in enumerate(diagram.points):
        u = STAIRS.levels[k]
        assert point.u == pytest.approx(u, abs=1e-9)
        assert point.direction == ("up" if k <= len(STAIRS.levels) // 2 and k > 0 else
                                   "down" if k > 0 else "up")
        if not _assessed(u):
            continue
        truth = _truth(exact, k)
        assert point.klass == truth.klass, (u, point.direction, point.analysis.message)
        checked[truth.klass] += 1
        if truth.klass == "stick_slip":
            # extrema of the Savitzky-Golay velocity of quantised angles: within 1 %
            assert point.mean_local_max == pytest.approx(truth.mean_local_max, rel=0.01)
            assert point.mean_local_min == 0.0
            assert point.period == pytest.approx(truth.period, rel=0.005)
            assert point.stick_fraction == pytest.approx(truth.stick_fraction, abs=0.01)
            assert point.std_local_max < 0.01 * point.mean_local_max
        elif truth.klass == "equilibrium":
            assert point.omega_l_mean == pytest.approx(truth.omega_l_mean, rel=2e-3)
        else:
            assert abs(point.omega_l_mean) < 1e-3
    # both branches of the coexistence region seen: stick-slip up, constant speed down
    # up: stick-slip 0.75 .. 3.5 V but 1.75 (near C), equilibria 4 .. 5 V; down: equilibria
    # 4.75 .. 2 V but 3.75 (near E), stick-slip 1.5 .. 0.75 V; sticking at 0 V both ways
    assert checked == {"sticking": 2, "stick_slip": 15, "equilibrium": 16}
    up_3v = [p for p in diagram.at(3.0) if p.direction == "up"]
    down_3v = [p for p in diagram.at(3.0) if p.direction == "down"]
    assert up_3v[0].klass == "stick_slip" and down_3v[0].klass == "equilibrium"


def test_transient_cut_is_reported_and_decays_are_not_cycles(staircase):
    rec, _ = staircase
    diagram = experimental_diagram(rec, quiet=True)
    for point in diagram.points:
        assert 0.0 <= point.transient_cut < HOLD
        # a slowly decaying oscillation (near C on the way down, near E on the way up) is
        # never reported as a steady vibration without stick
        assert point.klass != "cycle", (point.u, point.analysis.message)


def test_folder_of_constant_voltage_files(tmp_path):
    for u in (0.05, 1.0, 4.5):
        synthetic_recording(NOMINAL, u, 80.0, sample_rate=200.0, counts_per_rev=4000,
                            noise_std=2e-4, seed=1).to_csv(tmp_path / f"u_{u:.2f}.csv")
    diagram = experimental_diagram(tmp_path, quiet=True)
    assert [p.klass for p in diagram.points] == ["sticking", "stick_slip", "equilibrium"]
    assert all(p.direction == "single" for p in diagram.points)
    out = tmp_path / "diagram.json"
    diagram.to_json(out)
    data = json.loads(out.read_text())
    keys = {"u", "class", "omega_l_mean", "mean_local_max", "mean_local_min", "period",
            "stick_fraction"}
    assert all(keys <= set(p) for p in data["points"])
    assert data["points"][0]["period"] is None        # NaN as null
    assert data["synthetic"] is True
    frame = diagram.to_dataframe()
    assert list(frame["class"]) == ["sticking", "stick_slip", "equilibrium"]
    fig = diagram.plot(tmp_path / "diagram.png")
    assert fig is not None and (tmp_path / "diagram.png").stat().st_size > 5000
    # one panel: o for the two points at rest, error bars for the maxima and minima of the
    # stick-slip point, in the orange of single-voltage recordings
    assert len(fig.axes) == 1
    ax = fig.axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("input voltage u [V]", r"$\omega_l$ [rad/s]")
    assert "SYNTHETIC" in ax.get_title()
    rest = ax.get_lines()[0]
    assert rest.get_label() == "synthetic: mean $\\omega_l$"
    still = [diagram.points[0], diagram.points[2]]
    np.testing.assert_allclose(rest.get_xdata(), [p.u for p in still])
    np.testing.assert_allclose(rest.get_ydata(), [p.omega_l_mean for p in still])
    assert len(ax.containers) == 2
    maxima, minima = (c.lines[0] for c in ax.containers)
    np.testing.assert_allclose(np.asarray(maxima.get_ydata(), dtype=float),
                               [diagram.points[1].mean_local_max])
    np.testing.assert_allclose(np.asarray(minima.get_ydata(), dtype=float),
                               [diagram.points[1].mean_local_min])
    legend = [text.get_text() for text in ax.get_legend().get_texts()]
    assert legend == ["synthetic: mean $\\omega_l$", "synthetic: mean local max",
                      "synthetic: mean local min"]


def test_points_carry_the_regime(tmp_path):
    from stickslip.vocabulary import Regime

    rec = synthetic_recording(NOMINAL, 1.0, 60.0, sample_rate=200.0, counts_per_rev=4000,
                              noise_std=2e-4, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # building the diagram uses no deprecated name
        diagram = experimental_diagram(rec, quiet=True)
        text = diagram.summary()
    point = diagram.points[0]
    assert point.regime is Regime.STICK_SLIP and point.vibrating and not point.at_rest
    assert point.regime is point.analysis.regime
    assert "stick_slip" in text
    with pytest.warns(DeprecationWarning, match="klass is deprecated; use regime"):
        assert point.klass is point.regime
    data = point.to_dict()
    assert data["class"] == data["regime"] == "stick_slip"
    assert list(data)[-1] == "regime"  # appended: the CSV columns before it keep their places
    diagram.to_csv(tmp_path / "d.csv")
    header = (tmp_path / "d.csv").read_text().splitlines()[1].split(",")
    assert header[:2] == ["u", "class"] and header[-1] == "regime"


def test_unusable_recordings_are_named(tmp_path):
    with pytest.raises(DataError, match="no recordings"):
        experimental_diagram(tmp_path)
    rec = synthetic_recording(NOMINAL, 1.0, 20.0, sample_rate=200.0)
    no_u = rec.replace(u=None)
    with pytest.raises(DataError, match="voltage column u"):
        experimental_diagram(no_u)
    no_lower = rec.replace(theta_l=None)
    with pytest.raises(DataError, match="omega_l or angle theta_l"):
        experimental_diagram(no_lower)
