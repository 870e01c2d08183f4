"""Stick edges of a noiseless record against the exact ones, to well under one sample.

The record: Table 1 at 1 V in steady stick-slip (eight stick phases in 60 s), the exact
lower-disc speed sampled at 200 Hz. References: the exact threshold crossings of |omega_l|
(the simulation's dense output on a 1e-5 s grid, linear between its points: far below 1e-3
of a sample) and the exact stick events of the simulation (event-located to rounding). The
tolerances (0.2 sample at the threshold, 0.5 sample for edges extrapolated to zero speed) are
what the method achieves here with margin; an edge one sample late, the most likely wrong
implementation, is off by about 1 sample. Checked by planting it in
``experiment/stick_phases.py`` in two forms: the last stuck sample taken one later fails the
first test (the second refits the edge from the slip-side samples, which hides it), a final
end time one sample later fails both; ``test_experiment_analysis.py`` passes with either.
"""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import Parameters
from stickslip.experiment.stick_phases import stick_phases
from stickslip.simulation import SolverOptions
from stickslip.simulation.flow import Flow

RATE = 200.0
THRESHOLD = 0.02  # rad/s


@pytest.fixture(scope="module")
def record():
    flow = Flow(Parameters.nominal(), 1.0, SolverOptions(rtol=1e-12, atol=1e-14))
    x = flow.evolve(np.zeros(3), 200.0).x
    t = np.arange(0.0, 60.0, 1.0 / RATE)
    run = flow.evolve(x, 60.0, t_out=t)
    fine = np.arange(0.0, 60.0, 1e-5)
    a = np.abs(flow.evolve(x, 60.0, t_out=fine).states_out[:, 2]) - THRESHOLD
    i = np.flatnonzero(np.sign(a[:-1]) != np.sign(a[1:]))
    crossings = fine[i] + a[i] / (a[i] - a[i + 1]) * 1e-5
    info = run.event_info.tolist()
    starts = run.event_times[[k for k, e in enumerate(info) if e[0] == 1 and e[2] == 0]]
    ends = run.event_times[[k for k, e in enumerate(info) if e[0] == 1 and e[1] == 0]]
    return t, run.states_out[:, 2], crossings, starts, ends


def interior(phases: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The phases not cut off by the record's ends."""
    return phases[(phases[:, 0] > t[0]) & (phases[:, 1] < t[-1])]


def test_edges_at_the_threshold_are_the_exact_crossings(record):
    t, omega, crossings, _, _ = record
    phases = interior(stick_phases(t, omega, THRESHOLD), t)
    assert len(phases) >= 6
    for edge in phases.ravel():
        error = np.min(np.abs(crossings - edge)) * RATE  # in samples
        assert error < 0.2, (edge, error)


def test_edges_extrapolated_to_zero_speed_are_the_stick_events(record):
    t, omega, _, starts, ends = record
    phases = interior(stick_phases(t, omega, THRESHOLD, edge_fit=4.0), t)
    assert len(phases) >= 6
    for t0, t1 in phases:
        assert abs(t0 - starts[np.argmin(np.abs(starts - t0))]) * RATE < 0.5
        assert abs(t1 - ends[np.argmin(np.abs(ends - t1))]) * RATE < 0.5
