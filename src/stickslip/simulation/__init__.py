"""Simulation of the drill-string model (exact event-driven, switch, smoothed).

:class:`Flow` is the one way into the compiled integrator; :func:`simulate` builds a sampled
:class:`Trajectory` on it.
"""

from .engine import METHODS, simulate
from .flow import Flow, FlowResult
from .inputs import InputSignal, as_input
from .options import SolverOptions
from .trajectory import Event, ModeChange, Trajectory

__all__ = ["METHODS", "Event", "Flow", "FlowResult", "InputSignal", "ModeChange",
           "SolverOptions", "Trajectory", "as_input", "simulate"]
