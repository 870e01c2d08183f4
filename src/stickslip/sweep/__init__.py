"""Brute-force sweeps: steady states by simulation, chained up and down as on the rig, with
transitions refined by bisection, run serially, on a local process pool or on Dask.

The chained and fixed-start sweeps live in :mod:`stickslip.sweep.chained` (the function
:func:`sweep` no longer shares its name with a module), 2-D maps in :mod:`.grid`.
"""

from .chained import SweepOptions, SweepPoint, SweepResult, Transition, sweep
from .grid import SweepMap, sweep_map
from .steady_state import SteadyState, SteadyStateOptions, settle

__all__ = ["SteadyState", "SteadyStateOptions", "SweepMap", "SweepOptions", "SweepPoint",
           "SweepResult", "Transition", "settle", "sweep", "sweep_map"]
