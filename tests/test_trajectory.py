"""The Trajectory record: columns, CSV file, DataFrame, events, plot."""

from __future__ import annotations

import numpy as np
import pandas as pd

from stickslip import simulate


def test_csv_columns_units_and_modes(tmp_path, nominal):
    traj = simulate(nominal, 1.0, 20.0, rate=50)
    path = tmp_path / "traj.csv"
    traj.to_csv(path)
    lines = path.read_text().splitlines()
    assert lines[0].startswith("#") and "units" in lines[1] and "omega_l [rad/s]" in lines[1]
    frame = pd.read_csv(path, comment="#")
    assert list(frame.columns)[:8] == ["t", "alpha", "theta_u", "theta_l", "omega_u",
                                       "omega_l", "mode_u", "mode_l"]
    assert set(frame["mode_l"]) == {"stick", "slip+"}
    np.testing.assert_array_equal(frame["omega_l"].to_numpy(), traj.omega_l)
    np.testing.assert_allclose(frame["theta_l"] - frame["theta_u"], frame["alpha"], atol=1e-12)
    assert not list(tmp_path.glob(".*tmp"))  # atomic write leaves no temporary file


def test_samples_at_rate_and_t_end(nominal):
    traj = simulate(nominal, 1.0, 1.005, rate=100)
    assert traj.t[0] == 0.0 and traj.t[-1] == 1.005
    np.testing.assert_allclose(np.diff(traj.t[:-1]), 0.01, rtol=1e-9)


def test_dataframe_and_events(nominal):
    traj = simulate(nominal, 1.0, 20.0)
    frame = traj.to_dataframe()
    assert len(frame) == traj.t.size and frame["mode_u"].iloc[-1] == "slip+"
    events = traj.events_dataframe()
    assert list(events.columns) == ["time", "disc", "from_mode", "to_mode"]
    assert np.all(np.diff(events["time"]) > 0)
    assert traj.counters["events"] == len(traj.events)
    assert traj.success and "t_end" in traj.message


def test_plot_writes_png(tmp_path, nominal):
    traj = simulate(nominal, 1.0, 20.0)
    path = tmp_path / "traj.png"
    traj.plot(path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
