"""Experimental bifurcation analysis: statistics of measured steady-state recordings.

:func:`analyze_record` classifies one recording at constant input with the classes of the
simulator's sweeps and computes the paper's experimental statistics; see
:mod:`stickslip.experiment.analysis`. Functions take arrays in SI units (t [s], omega
[rad/s], torque [N m]); reading files and converting units is :mod:`stickslip.measurement`'s
job.
"""

from .analysis import (
    CLASSES,
    FrictionCurve,
    OutlierReport,
    RecordAnalysis,
    RecordOptions,
    WindowStability,
    analyze_record,
    hampel,
    noise_level,
    stability_over_windows,
    stick_phases,
)

__all__ = ["CLASSES", "FrictionCurve", "OutlierReport", "RecordAnalysis", "RecordOptions",
           "WindowStability", "analyze_record", "hampel", "noise_level",
           "stability_over_windows", "stick_phases"]
