"""Experimental bifurcation analysis: statistics of measured steady-state recordings.

:func:`analyze_record` classifies one recording at constant input with the regimes of the
simulator's sweeps (:class:`~stickslip.vocabulary.Regime`) and computes the paper's
experimental statistics (:mod:`.record`, built from :mod:`.outliers`, :mod:`.stick_phases`,
:mod:`.cycles` and :mod:`.friction_curve`; the method is in ``docs/experiment.md``);
:func:`stability_over_windows` (:mod:`.windows`) repeats it over several windows.
:func:`experimental_diagram` does it for every constant-voltage recording of an experiment
(Figure 11), :func:`compare_steady_state` sets a recording against the model's steady state
(Figure 12), and :mod:`.conditions` holds the registry of physical conditions (Figures 13-14).
Functions take arrays in SI units (t [s], omega [rad/s], torque [N m]); reading files and
converting units is :mod:`stickslip.measurement`'s job.
"""

from ..measurement.noise import second_difference_noise as noise_level
from ..vocabulary import REGIMES as CLASSES
from .compare import SteadyStateComparison, compare_steady_state
from .conditions import Condition, ConditionResults, compare_conditions, load_conditions
from .diagram import (
    ExperimentalDiagram,
    ExperimentalPoint,
    constant_voltage_segments,
    experimental_diagram,
    load_recordings,
    lower_speed,
)
from .friction_curve import FrictionCurve
from .outliers import OutlierReport, hampel
from .record import RecordAnalysis, RecordOptions, analyze_record
from .stick_phases import stick_phases
from .windows import WindowStability, stability_over_windows

__all__ = ["CLASSES", "Condition", "ConditionResults", "ExperimentalDiagram",
           "ExperimentalPoint", "FrictionCurve", "OutlierReport", "RecordAnalysis",
           "RecordOptions", "SteadyStateComparison", "WindowStability", "analyze_record",
           "compare_conditions", "compare_steady_state", "constant_voltage_segments",
           "experimental_diagram", "hampel", "load_conditions", "load_recordings",
           "lower_speed", "noise_level", "stability_over_windows", "stick_phases"]
