"""Measurement data: recordings of the rig, their files, units, velocities from encoder angles,
excitation signals for identification experiments, and synthetic recordings.

Everything is in SI units with radians (s, V, rad, rad/s, N m); :mod:`.units` converts from
what rigs log (degrees, revolutions, encoder counts, rpm, ...).

Modules: :mod:`.units` (unit conversion), :mod:`.recording` (:class:`Recording`),
:mod:`.files` (CSV/MAT files, validation), :mod:`.quality` (:func:`check_excitation`,
:func:`excitation_problems`), :mod:`.differentiate`
(Savitzky-Golay velocities), :mod:`.excitation` (random steps, multisine, chirp) and
:mod:`.synthetic` (the measurement model). None of them loads numba or matplotlib on import.
"""

from .differentiate import (
    default_window,
    estimate_noise_std,
    estimate_quantum,
    velocity_error_bounds,
    velocity_from_angle,
)
from .excitation import Chirp, Excitation, Multisine, RandomSteps, Staircase
from .files import load_recording, write_csv
from .noise import robust_std, second_difference_noise, two_window_noise
from .quality import ExcitationIssue, check_excitation, excitation_problems, time_scales
from .recording import (
    COLUMN_UNITS,
    RECORDING_COLUMNS,
    MeasurementWarning,
    Recording,
)
from .synthetic import synthetic_recording
from .units import (
    angle_factor,
    angle_from_rad,
    angle_to_rad,
    column_to_si,
    speed_factor,
    speed_from_rad_s,
    speed_to_rad_s,
)

__all__ = [
    "COLUMN_UNITS", "RECORDING_COLUMNS", "Chirp", "Excitation", "ExcitationIssue",
    "MeasurementWarning",
    "Multisine", "RandomSteps", "Recording", "Staircase", "angle_factor", "angle_from_rad",
    "angle_to_rad",
    "check_excitation", "column_to_si", "default_window", "estimate_noise_std",
    "estimate_quantum", "load_recording", "speed_factor", "speed_from_rad_s", "speed_to_rad_s",
    "excitation_problems", "synthetic_recording", "time_scales", "velocity_error_bounds",
    "velocity_from_angle", "write_csv",
    "robust_std", "second_difference_noise", "two_window_noise",
]
