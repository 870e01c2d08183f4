"""How the compiled integrator reads its input: the one place, so that it can be replaced.

Inputs are piecewise constant (zero-order hold): ``u = u_values[k]`` on
``[u_times[k], u_times[k+1])`` [s, V], and every change of u is a time breakpoint that no step
crosses. :func:`input_at` is the only function that reads the input;
:mod:`stickslip._compiled.python_mode` replaces it (by its global name ``input_at`` in every
module that calls it) with an arbitrary Python callable u(t).
"""

from __future__ import annotations

from . import inlined


@inlined
def input_at(t, u_times, u_values, segment):
    """Input voltage [V] at time t [s], known to lie in zero-order-hold segment ``segment``."""
    return u_values[segment]
