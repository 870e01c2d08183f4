"""Compiled (numba) kernels: the hot loop and what it calls. Private; cached on disk.

Three decorators, chosen per function for speed *and* compile time (measured on the nominal
300 s simulation, see ``bench/bench_simulate.py``):

``kernel``
    An ordinary cached numba function.
``inlined``
    Inlined at numba-IR level into its callers. Calls between compiled functions pay atomic
    reference counting on every array argument, which was more than half of the run time;
    inlining everything removed it but made the first compilation take minutes, so only
    small leaves (friction branches, torques) and the vector field inside the Runge-Kutta
    step are inlined.
``leaf``
    Compiled without the numba runtime (``_nrt=False``): no reference counting at all. For
    functions that never allocate arrays (they only read and write arrays they are given).
    ``_nrt`` is a private numba option; the test suite exercises every such function.
"""

from __future__ import annotations

from typing import Any

from numba import njit as _njit

_numba_jit: Any = _njit

kernel: Any = _numba_jit(cache=True)
inlined: Any = _numba_jit(cache=True, inline="always")
leaf: Any = _numba_jit(cache=True, _nrt=False)
