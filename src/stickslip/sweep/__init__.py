"""Brute-force sweeps: steady states by simulation, chained up and down as on the rig, with
transitions refined by bisection, run serially, on a local process pool or on Dask."""

from .grid import SweepMap, sweep_map
from .steady_state import SteadyState, SteadyStateOptions, settle
from .sweep import SweepOptions, SweepResult, sweep

__all__ = ["SteadyState", "SteadyStateOptions", "SweepMap", "SweepOptions", "SweepResult",
           "settle", "sweep", "sweep_map"]
