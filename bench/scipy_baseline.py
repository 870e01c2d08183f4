"""The scipy baseline on the reference set-up (the paper's two discs).

A thin layer over the generic baseline :mod:`scipy_rig` (the model is written once, there):
``scipy_flow`` is the call the diagram benchmark makes, ``ScipyFlow`` the Flow stand-in of
the sweep benchmark, and ``lower_acceleration`` the Poincare section of the shooting
residual. ``solve_ivp(method="RK45")`` by default (the Dormand-Prince 5(4) pair, as
stickslip); ``method="DOP853"`` is the better scipy choice at tight tolerances.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scipy_rig import INFER, ChainModel, ScipyFlow, integrate
from stickslip import Parameters

__all__ = ["ScipyFlow", "lower_acceleration", "scipy_flow"]


def scipy_flow(p: Parameters, u: float, x0: Any, t_end: float, *, rtol: float, atol: float,
               t_eval: Any = None, method: str = "RK45"
               ) -> tuple[np.ndarray, int, list[np.ndarray]]:
    """Integrate from x0 = (alpha, omega_u, omega_l) over [0, t_end] [s]; returns
    (x(t_end), number of mode changes, [the samples at t_eval, shape (4, n)])."""
    run = integrate(p, u, t_end, x0, method=method, rtol=rtol, atol=atol, t_eval=t_eval,
                    modes0=(INFER, INFER))
    return run.x, run.event_times.size, [run.states_out.T]


def lower_acceleration(p: Parameters, u: float, x: Any) -> float:
    """domega_l/dt [rad/s^2] at x = (alpha, omega_u, omega_l) on the slip+ branch of the
    lower disc (the phase condition of the cycles, taken at a maximum of omega_l > 0)."""
    y = np.append(np.asarray(x, dtype=float), 0.0)
    return ChainModel(p, u).acceleration(1, y, 1)
