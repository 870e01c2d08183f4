"""Stage 1 of a two-stage identification: the lower-disc friction curve from steady states.

At a constant-velocity steady state (an isolated equilibrium) both discs turn at the same
speed omega and the string holds the lower disc's friction: T_fl(omega) = -k_theta alpha. A set
of constant-voltage recordings that settled at constant speed therefore gives points of the
friction curve directly from the angles: omega = mean slope of theta_l over the last part of
the record, alpha = mean of theta_l - theta_u there. The Stribeck parameters of the lower disc
are then fitted to those points by least squares (k_theta from the initial parameters).

The reference layout only: :class:`~stickslip.Parameters`, or a rig with the inertias
``upper`` and ``lower`` (:meth:`Rig.aliases <stickslip.rig.Rig.aliases>` non-empty); on a rig
the lower inertia's steady torque also holds its damping to ground and its friction scale.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ..errors import DataError, InputError, ParameterError
from ..paths import ParameterPath
from ..rig import Rig
from ..system import table_names

#: the rig paths of the lower disc's Stribeck law that stage 1 fits (Table 1: T_sl, T_cl,
#: omega_sl, delta_sl, b_l), in this order
LOWER_FRICTION_PATHS: tuple[str, ...] = ("lower.friction.T_s", "lower.friction.T_c",
                                         "lower.friction.omega_s", "lower.friction.delta",
                                         "lower.friction.b")


def check_reference_layout(system: Rig) -> None:
    """Raise :class:`InputError` unless ``system`` has the reference layout (the reference
    set-up's Parameters, or a rig with the inertias ``upper`` and ``lower`` and the paper's
    laws)."""
    if not (table_names(system) or system.aliases()):
        raise InputError(f"two-stage steady-state friction fits the reference set-up only (a "
                         f"Parameters set, or a rig with the inertias upper and lower); rig "
                         f"{system.name!r} has {', '.join(system.names)}: leave steady_states "
                         "out and fit its friction to the dynamic data")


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


def _lower_slip_torque(system: Rig, omega: NDArray[np.float64]) -> NDArray[np.float64]:
    """Steady torque [N m] the lower disc takes at the speeds ``omega`` > 0: its scaled
    friction and its damping to ground."""
    lower = system.inertias[system.index("lower")]
    assert lower.friction is not None
    return np.asarray(lower.torque_scale * lower.friction.slip_torque(omega)
                      + lower.damping * omega, dtype=float)


def fit_lower_friction(recordings: Any, initial: Rig, names: list[str]) -> Rig:
    """``initial`` with the Stribeck parameters ``names`` of the lower disc (Table 1 names or
    their rig paths) fitted to the friction points of steady-state recordings.

    Raises
    ------
    InputError
        If ``initial`` is a rig without the reference layout, or there are too few steady
        states.
    """
    from .problem import apply_paths

    check_reference_layout(initial)
    omega, torque = lower_friction_points(list(recordings),
                                          ParameterPath("k_theta").get(initial))
    if omega.size < len(names) + 1:
        raise InputError(f"{omega.size} steady states cannot determine {len(names)} friction "
                         "parameters; record more constant-voltage steady states")
    paths = tuple(ParameterPath.on(initial, n) for n in names)
    scale = np.array([abs(path.get(initial)) or 1.0 for path in paths])

    def residual(z: NDArray[np.float64]) -> NDArray[np.float64]:
        try:
            p = apply_paths(initial, paths, z * scale)
        except ParameterError:  # invalid combination (e.g. T_cl > T_sl): a flat penalty
            return np.full(omega.size, 1e3)
        return _lower_slip_torque(p, omega) - torque

    sol = least_squares(residual, np.ones(len(names)), bounds=(0.0, np.inf), method="trf",
                        x_scale="jac")
    return apply_paths(initial, paths, sol.x * scale)
