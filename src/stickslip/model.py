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
guards and transition rule themselves live in :mod:`stickslip._compiled.model`, compiled, and
are the single source used by simulation and analysis.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .params import Parameters

STICK = 0
SLIP_POS = 1
SLIP_NEG = -1
MODE_NAMES: dict[int, str] = {SLIP_POS: "slip+", SLIP_NEG: "slip-", STICK: "stick"}
MODE_CODES: dict[str, int] = {name: code for code, name in MODE_NAMES.items()}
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
        from .friction import KIND_PYTHON

        return KIND_PYTHON in (self.upper_kind, self.lower_kind)

    def kernel_args(self) -> tuple[NDArray[np.float64], int, NDArray[np.float64], int,
                                   NDArray[np.float64]]:
        """``(sysp, ku, cu, kl, cl)`` in the order of the compiled signatures."""
        return self.sysp, self.upper_kind, self.upper_coef, self.lower_kind, self.lower_coef

    def kernel(self, func: Any) -> Any:
        """The compiled function ``func``, or its Python-mode copy if a law is Python."""
        if not self.has_python_law:
            return func
        from ._compiled.python_mode import python_version
        from .friction import python_branch_torque, python_static_limits

        return python_version(func, {"branch_torque": python_branch_torque,
                                     "static_limits": python_static_limits})

    def default_modes(self, x: NDArray[np.float64], u: float) -> tuple[int, int]:
        """The modes the simulator chooses at x: slip along nonzero velocities, else the
        static rule."""
        from ._compiled.hybrid import _initial_modes

        y = np.zeros(4)
        y[:3] = x
        mode_u, mode_l = self.kernel(_initial_modes)(y, float(u), 2, 2, *self.kernel_args())
        return int(mode_u), int(mode_l)

    def vector_field(self, x: NDArray[np.float64], u: float,
                     modes: tuple[int, int] | None = None) -> NDArray[np.float64]:
        """dx/dt of the set-valued model at x = (alpha, omega_u, omega_l), input u [V]."""
        from ._compiled.model import EVENT, rhs

        y = np.zeros(4)
        y[:3] = np.asarray(x, dtype=float)
        if modes is None:
            modes = self.default_modes(y[:3], u)
        dy = np.empty(4)
        self.kernel(rhs)(y, modes[0], modes[1], *self.kernel_args(), float(u), EVENT, 0.0,
                         False, dy)
        return dy[:3]

    def jacobian(self, x: NDArray[np.float64], u: float, modes: tuple[int, int]
                 ) -> NDArray[np.float64]:
        """d(dx/dt)/dx (3 x 3) in the given modes, from the compiled variational equations."""
        from ._compiled.model import EVENT, rhs

        y = np.zeros(16)
        y[:3] = x
        y[4:16] = np.hstack([np.eye(3), np.zeros((3, 1))]).ravel()
        dy = np.empty(16)
        self.kernel(rhs)(y, modes[0], modes[1], *self.kernel_args(), float(u), EVENT, 0.0,
                         True, dy)
        return dy[4:16].reshape(3, 4)[:, :3].copy()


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
