"""Characteristic numbers of a friction curve (positive direction, x = omega > 0).

``static``: the static level T_hi [N m]; ``minimum_omega``, ``minimum_torque``: where the slip
torque has its (global) minimum on (0, omega_max] and its value [rad/s, N m] (0 and the
torque at 0+ if the curve only rises); ``max_negative_slope``: the most negative slope
dT/domega [N m s/rad] (0 if the curve never falls) and ``max_negative_slope_omega`` where;
``low_velocity_slope``: the slope at 0+ (the damping at very low speed); ``viscous_slope``: the
slope at high speed (at ``omega_max``, by default ten times the speed of the minimum and at
least 10 rad/s). These are the quantities the paper's section 4.2 varies one at a time.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..friction import FrictionLaw


@dataclass(frozen=True)
class FrictionCharacteristics:
    """See the module docstring (units N m, rad/s, N m s/rad)."""

    static: float
    kinetic_zero: float
    minimum_omega: float
    minimum_torque: float
    max_negative_slope: float
    max_negative_slope_omega: float
    low_velocity_slope: float
    viscous_slope: float
    omega_max: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def characteristics(law: FrictionLaw, omega_max: float | None = None) -> FrictionCharacteristics:
    """The characteristic numbers of ``law`` for omega > 0."""
    grid = np.geomspace(1e-6, 1e3, 20001)
    torque, slope = law.branch_arrays(grid, 1)
    i_min = int(np.argmin(torque))
    if i_min == 0 or slope[i_min - 1] >= 0:
        w_min, t_min = 0.0, float(law.branch_arrays(np.array([0.0]), 1)[0][0])
    elif i_min == grid.size - 1 or slope[i_min + 1] <= 0:
        # no interior minimum on the grid (a law without viscous friction decreases towards
        # its Coulomb level): the lowest sampled point stands for it
        w_min, t_min = float(grid[i_min]), float(torque[i_min])
    else:
        w_min = brentq(lambda w: float(law.branch_arrays(np.array([w]), 1)[1][0]),
                       grid[i_min - 1], grid[i_min + 1], xtol=1e-14)
        t_min = float(law.branch_arrays(np.array([w_min]), 1)[0][0])
    i_neg = int(np.argmin(slope))
    if slope[i_neg] >= 0:
        s_neg, w_neg = 0.0, 0.0
    else:
        lo, hi = grid[max(i_neg - 1, 0)], grid[min(i_neg + 1, grid.size - 1)]
        res = minimize_scalar(lambda w: float(law.branch_arrays(np.array([w]), 1)[1][0]),
                              bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        s_neg, w_neg = float(res.fun), float(res.x)
    w_max = omega_max if omega_max is not None else max(10.0 * w_min, 10.0)
    t0, s0 = law.branch_arrays(np.array([0.0, w_max]), 1)
    return FrictionCharacteristics(
        static=float(law.static_interval()[1]), kinetic_zero=float(t0[0]),
        minimum_omega=float(w_min), minimum_torque=float(t_min), max_negative_slope=s_neg,
        max_negative_slope_omega=w_neg, low_velocity_slope=float(s0[0]),
        viscous_slope=float(s0[1]), omega_max=float(w_max))
