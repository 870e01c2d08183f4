"""Simulation of the drill-string model (exact event-driven, switch, smoothed)."""

from .engine import METHODS, SolverOptions, simulate
from .inputs import InputSignal, as_input
from .trajectory import Event, Trajectory

__all__ = ["METHODS", "Event", "InputSignal", "SolverOptions", "Trajectory", "as_input",
           "simulate"]
