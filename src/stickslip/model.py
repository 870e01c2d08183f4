"""The drill-string model as data: modes, system constants, and the compiled representation.

States are ``x = (alpha, omega_u, omega_l)`` [rad, rad/s, rad/s] with alpha = theta_l -
theta_u the twist of the string. Each disc is in one of three *modes*:

========  ====  =================================================================
name      code  dynamics
========  ====  =================================================================
slip+     +1    omega > 0, friction on the positive branch of the law
slip-     -1    omega < 0, friction on the negative branch
stick      0    omega = 0 held exactly; friction balances the applied torque
========  ====  =================================================================

A slipping disc whose velocity reaches zero sticks if the static interval can hold the applied
torque (motor + string for the upper disc, string for the lower), otherwise it reverses; a
stuck disc breaks away when the applied torque leaves the static interval. The vector fields,
guards and transition rules themselves live in :mod:`stickslip._compiled.model`, compiled, and
are the single source used by simulation and analysis; this module is their Python face
(:class:`CompiledModel`, :func:`jacobian`, :func:`applied_torques`, :func:`stick_holds`,
:func:`slip_modes`). Mode codes are those of :class:`stickslip.vocabulary.Mode`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._codes import EVENT, INFER_MODE, LAW_PYTHON, SLIP_NEG, SLIP_POS, STICK
from .errors import InputError
from .params import Parameters
from .vocabulary import MODE_CODES, MODE_NAMES

__all__ = ["DISC_NAMES", "INFER_MODE", "MODE_CODES", "MODE_NAMES", "SLIP_NEG", "SLIP_POS",
           "STICK", "CompiledModel", "applied_torques", "jacobian", "slip_modes",
           "stick_holds", "vector_field"]

DISC_NAMES: tuple[str, str] = ("upper", "lower")


@dataclass(frozen=True, eq=False)
class CompiledModel:
    """The arrays the compiled kernels take: ``sysp = (J_u, J_l, k_m, k_theta)`` and laws."""

    sysp: NDArray[np.float64]
    upper_kind: int
    upper_coef: NDArray[np.float64]
    lower_kind: int
    lower_coef: NDArray[np.float64]

    @classmethod
    def from_params(cls, params: Parameters) -> CompiledModel:
        upper_kind, upper_coef = params.upper_friction().compiled()
        lower_kind, lower_coef = params.lower_friction().compiled()
        sysp = np.array([params.J_u, params.J_l, params.k_m, params.k_theta], dtype=np.float64)
        return cls(sysp, int(upper_kind), np.ascontiguousarray(upper_coef, dtype=np.float64),
                   int(lower_kind), np.ascontiguousarray(lower_coef, dtype=np.float64))

    @property
    def has_python_law(self) -> bool:
        """True if a disc has a Python (CustomFriction) law: the kernels then run as Python."""
        return LAW_PYTHON in (self.upper_kind, self.lower_kind)

    def kernel_args(self) -> tuple[NDArray[np.float64], int, NDArray[np.float64], int,
                                   NDArray[np.float64]]:
        """``(sysp, ku, cu, kl, cl)`` in the order of the compiled signatures."""
        return self.sysp, self.upper_kind, self.upper_coef, self.lower_kind, self.lower_coef

    def dispatch(self, func: Any, *, input_at: Callable[..., float] | None = None) -> Any:
        """The compiled function ``func``, or its pure-Python copy where numba cannot run it:
        a Python (CustomFriction) law, or a callable input ``input_at`` (in the integrator's
        ``input_at`` signature). The one place that decides (see
        :mod:`stickslip._compiled.python_mode`)."""
        overrides: dict[str, Callable[..., Any]] = {}
        if input_at is not None:
            overrides["input_at"] = input_at
        if self.has_python_law:
            from ._compiled.python_mode import python_branch_torque, python_static_limits

            overrides["branch_torque"] = python_branch_torque
            overrides["static_limits"] = python_static_limits
        if not overrides:
            return func
        from ._compiled.python_mode import python_version

        return python_version(func, overrides)

    def initial_modes(self, x: NDArray[np.float64], u: float,
                      modes0: tuple[int, int] = (INFER_MODE, INFER_MODE)) -> tuple[int, int]:
        """The modes the simulator starts in at x: the given ones, or (``INFER_MODE``) slip
        along nonzero velocities, else the static rule."""
        from ._compiled.model import initial_modes

        y = np.zeros(4)
        y[:3] = x
        mode_u, mode_l = self.dispatch(initial_modes)(y, float(u), int(modes0[0]),
                                                     int(modes0[1]), *self.kernel_args())
        return int(mode_u), int(mode_l)

    def default_modes(self, x: NDArray[np.float64], u: float) -> tuple[int, int]:
        """The modes the simulator chooses at x (see :meth:`initial_modes`)."""
        return self.initial_modes(x, u)

    def vector_field(self, x: NDArray[np.float64], u: float,
                     modes: tuple[int, int] | None = None) -> NDArray[np.float64]:
        """dx/dt of the set-valued model at x = (alpha, omega_u, omega_l), input u [V]."""
        from ._compiled.model import rhs

        y = np.zeros(4)
        y[:3] = np.asarray(x, dtype=float)
        if modes is None:
            modes = self.initial_modes(y[:3], u)
        dy = np.empty(4)
        self.dispatch(rhs)(y, modes[0], modes[1], *self.kernel_args(), float(u), EVENT, 0.0,
                           False, dy)
        return dy[:3]

    def jacobian(self, x: NDArray[np.float64], u: float, modes: tuple[int, int]
                 ) -> NDArray[np.float64]:
        """d(dx/dt)/dx (3 x 3) in the given modes, from the compiled variational equations."""
        from ._compiled.model import rhs

        y = np.zeros(16)
        y[:3] = x
        y[4:16] = np.hstack([np.eye(3), np.zeros((3, 1))]).ravel()
        dy = np.empty(16)
        self.dispatch(rhs)(y, modes[0], modes[1], *self.kernel_args(), float(u), EVENT, 0.0,
                           True, dy)
        return dy[4:16].reshape(3, 4)[:, :3].copy()

    def applied_torques(self, alpha: float, u: float) -> tuple[float, float]:
        """Non-friction torques [N m] on the upper and lower disc at twist alpha [rad]."""
        from ._compiled.model import applied_torques

        t_u, t_l = applied_torques(self.sysp, float(alpha), float(u))
        return float(t_u), float(t_l)

    def rest_modes(self, alpha: float, u: float) -> tuple[int, int]:
        """The mode each disc takes at zero velocity under the applied torques: stick where
        the static interval holds them, else slip in their direction."""
        from ._compiled.model import mode_at_rest

        rest = self.dispatch(mode_at_rest)
        t_u, t_l = self.applied_torques(alpha, u)
        return (int(rest(t_u, self.upper_kind, self.upper_coef)),
                int(rest(t_l, self.lower_kind, self.lower_coef)))


def slip_modes(x: Any) -> tuple[int, int]:
    """The slip modes along the velocities of x = (alpha, omega_u, omega_l): slip+ for
    omega >= 0, slip- below (a velocity exactly zero counts as slip+: the branch on which the
    analyses evaluate a disc that is about to move forwards)."""
    return (SLIP_POS if x[1] >= 0.0 else SLIP_NEG, SLIP_POS if x[2] >= 0.0 else SLIP_NEG)


def jacobian(params: Parameters, x: Any, u: float) -> NDArray[np.float64]:
    """Jacobian (3 x 3) of the vector field at a state where both discs slip [1/s, ...].

    Evaluated by the compiled variational equations, the same code the simulator integrates.

    Raises
    ------
    InputError
        If a disc's velocity is zero (the slip modes are then not defined).
    """
    x = np.asarray(x, dtype=float)
    if 0.0 in (x[1], x[2]):
        raise InputError("the Jacobian is defined where both discs slip (omega_u, omega_l != 0)")
    return CompiledModel.from_params(params).jacobian(x, u, slip_modes(x))


def applied_torques(params: Parameters, alpha: float, u: float) -> tuple[float, float]:
    """Non-friction torques [N m] on the upper disc (motor + string) and the lower disc
    (string) at twist alpha [rad] and input u [V]."""
    return CompiledModel.from_params(params).applied_torques(alpha, u)


def stick_holds(params: Parameters, alpha: float, u: float) -> tuple[bool, bool]:
    """Whether the static interval of each disc can hold it at rest at twist alpha [rad] and
    input u [V] (the guards of the stick mode, evaluated)."""
    modes = CompiledModel.from_params(params).rest_modes(alpha, u)
    return modes[0] == STICK, modes[1] == STICK


def vector_field(params: Parameters, x: NDArray[np.float64], u: float,
                 modes: tuple[int, int] | None = None) -> NDArray[np.float64]:
    """dx/dt [rad/s, rad/s^2, rad/s^2] of the set-valued model in the given modes.

    Parameters
    ----------
    params : Parameters
    x : array (3,)
        ``(alpha, omega_u, omega_l)``.
    u : float
        Input voltage [V].
    modes : (mode_u, mode_l), optional
        Default: slip in the direction of each velocity, stick where it is zero and the static
        interval holds (the rule the simulator applies).
    """
    return CompiledModel.from_params(params).vector_field(x, u, modes)
