"""Stage 1 of a two-stage identification: the lower-disc friction curve from steady states.

At a constant-velocity steady state (an isolated equilibrium) both discs turn at the same
speed omega and the string holds the lower disc's friction: T_fl(omega) = -k_theta alpha. A set
of constant-voltage recordings that settled at constant speed therefore gives points of the
friction curve directly from the angles: omega = mean slope of theta_l over the last part of
the record, alpha = mean of theta_l - theta_u there. The Stribeck parameters of the lower disc
are then fitted to those points by least squares (k_theta from the initial parameters).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ..errors import DataError, InputError
from ..params import Parameters


def lower_friction_points(recordings: Any, k_theta: float, *, tail: float = 0.5
                          ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Points (omega [rad/s], T_fl [N m]) of the lower-disc friction curve from steady-state
    recordings (the last ``tail`` fraction of each is used).

    Raises
    ------
    DataError
        If a recording has no angles or is not at constant speed (the twist still varies more
        than 2 % over the tail, or the disc is at rest).
    """
    omegas, torques = [], []
    for rec in recordings:
        if rec.theta_u is None or rec.theta_l is None:
            raise DataError(f"{rec.source}: steady-state friction needs theta_u and theta_l")
        keep = rec.t >= rec.t[0] + (1 - tail) * (rec.t[-1] - rec.t[0])
        t, th_u, th_l = rec.t[keep], rec.theta_u[keep], rec.theta_l[keep]
        if t.size < 10:
            raise DataError(f"{rec.source}: too few samples in the steady part")
        omega = float(np.polyfit(t, th_l, 1)[0])
        twist = th_l - th_u
        alpha = float(np.mean(twist))
        if omega == 0.0 or np.ptp(twist) > 0.02 * max(abs(alpha), 1e-9) + 1e-6:
            raise DataError(f"{rec.source}: not a constant-velocity steady state (twist varies "
                            f"by {np.ptp(twist):.3g} rad, speed {omega:.3g} rad/s); use "
                            "recordings that settled at constant speed")
        omegas.append(abs(omega))
        torques.append(abs(k_theta * alpha))
    order = np.argsort(omegas)
    return np.array(omegas)[order], np.array(torques)[order]


def fit_lower_friction(recordings: Any, initial: Parameters, names: list[str]) -> Parameters:
    """``initial`` with the Stribeck parameters ``names`` of the lower disc fitted to the
    friction points of steady-state recordings."""
    omega, torque = lower_friction_points(list(recordings), initial.k_theta)
    if omega.size < len(names) + 1:
        raise InputError(f"{omega.size} steady states cannot determine {len(names)} friction "
                         "parameters; record more constant-voltage steady states")
    scale = np.array([abs(getattr(initial, n)) or 1.0 for n in names])

    def residual(z: NDArray[np.float64]) -> NDArray[np.float64]:
        try:
            p = initial.replace(**{n: float(v) for n, v in zip(names, z * scale, strict=True)})
        except Exception:  # invalid combination (e.g. T_cl > T_sl): a flat penalty
            return np.full(omega.size, 1e3)
        return p.lower_friction().slip_torque(omega) - torque

    sol = least_squares(residual, np.ones(len(names)), bounds=(0.0, np.inf), method="trf",
                        x_scale="jac")
    return initial.replace(**{n: float(v) for n, v in zip(names, sol.x * scale, strict=True)})
