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

from ._codes import EVENT, INFER_MODE, LAW_PYTHON, LAW_TABULATED, SLIP_NEG, SLIP_POS, STICK
from .errors import InputError
from .params import Parameters
from .rig import Rig
from .system import SystemLike, as_rig
from .vocabulary import MODE_CODES, MODE_NAMES

NO_FRICTION = 0  # law kind of an inertia without friction (as in _compiled.model)

__all__ = ["DISC_NAMES", "INFER_MODE", "MODE_CODES", "MODE_NAMES", "SLIP_NEG", "SLIP_POS",
           "STICK", "CompiledModel", "applied_torques", "jacobian", "slip_modes",
           "stick_holds", "vector_field"]

DISC_NAMES: tuple[str, str] = ("upper", "lower")


@dataclass(frozen=True, eq=False)
class CompiledModel:
    """The arrays the compiled kernels take for one rig (layout in
    :mod:`stickslip._compiled.model`): ``rf`` (drive gain, inertias, damping, springs, friction
    scales), ``ri`` (N, kinematic top, law kinds and offsets) and ``lc`` (law coefficients)."""

    rf: NDArray[np.float64]
    ri: NDArray[np.int64]
    lc: NDArray[np.float64]
    names: tuple[str, ...]
    monitored: int

    @classmethod
    def from_rig(cls, rig: Rig) -> CompiledModel:
        n = rig.n
        kinds: list[int] = []
        offsets: list[int] = []
        blocks: list[NDArray[np.float64]] = []
        size = 0
        for inertia in rig.inertias:
            if inertia.friction is None:
                kinds.append(NO_FRICTION)
                offsets.append(0)
                continue
            kind, coef = inertia.friction.compiled()
            kinds.append(int(kind))
            offsets.append(size)
            blocks.append(np.asarray(coef, dtype=np.float64))
            size += int(np.asarray(coef).size)
        lc = np.concatenate(blocks) if blocks else np.zeros(1)
        drive = rig.drive
        block: list[float] = []
        n_c = 0
        python_controller = 0
        if drive.controlled:
            assert drive.tau_max is not None
            if drive.controller.kind == "python":
                from ._compiled.python_mode import register_python_controller

                n_c = drive.controller.n_states
                python_controller = 1
                block = [drive.tau_min, drive.tau_max, 0.0,
                         float(register_python_controller(drive.controller.function))]
            else:
                a, b, c, d, d_acc = drive.controller.state_space(rig.inertias[0].J,
                                                                 drive.impedance)
                n_c = a.shape[0]
                block = [drive.tau_min, drive.tau_max, d_acc, *a.ravel(), *b.ravel(), *c,
                         *d]
        ri = np.array([n, 1 if drive.kinematic else 0, *kinds, *offsets, n_c,
                       1 if drive.controlled else 0, rig.monitored, python_controller],
                      dtype=np.int64)
        rf = np.array([drive.gain, *(i.J for i in rig.inertias),
                       *(i.damping for i in rig.inertias), *(s.k for s in rig.springs),
                       *(s.c for s in rig.springs), *(i.torque_scale for i in rig.inertias),
                       *block], dtype=np.float64)
        return cls(rf, ri, np.ascontiguousarray(lc, dtype=np.float64), rig.names, rig.monitored)

    @classmethod
    def from_params(cls, params: Parameters) -> CompiledModel:
        """The compiled model of the reference set-up's parameters."""
        return cls.of(Rig.from_parameters(params))

    @classmethod
    def of(cls, rig: Rig) -> CompiledModel:
        """The compiled model of a rig, built once per rig object (rigs are immutable; a
        changed rig is a new object; the cache is not pickled, see :meth:`Rig.__getstate__`)."""
        cached = rig.__dict__.get("_compiled_model")
        if cached is None:
            if not isinstance(rig, Rig):
                raise InputError(f"expected a stickslip.Rig, not {type(rig).__name__}")
            cached = cls.from_rig(rig)
            object.__setattr__(rig, "_compiled_model", cached)
        return cached

    # -- sizes ------------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of inertias N."""
        return int(self.ri[0])

    @property
    def n_controller(self) -> int:
        """Controller states M of a controlled top drive (0 otherwise)."""
        return int(self.ri[2 + 2 * self.n])

    @property
    def controlled(self) -> bool:
        """True if the top is a top drive under a speed controller."""
        return bool(self.ri[3 + 2 * self.n])

    @property
    def n_state(self) -> int:
        """Integrated states (twists, speeds, controller states, top angle): 2N + M."""
        return 2 * self.n + self.n_controller

    @property
    def n_x(self) -> int:
        """States of the sensitivity matrix (twists, speeds, controller states): 2N - 1 + M."""
        return 2 * self.n - 1 + self.n_controller

    @property
    def controller_slice(self) -> slice:
        """Where the controller states sit in a state x."""
        return slice(2 * self.n - 1, 2 * self.n - 1 + self.n_controller)

    @property
    def kinematic(self) -> bool:
        """True if the top follows the input (a speed drive)."""
        return bool(self.ri[1])

    def omega_index(self, j: int) -> int:
        """Position of inertia j's speed in the state."""
        return self.n - 1 + j

    def has_friction(self, j: int) -> bool:
        return int(self.ri[2 + j]) != NO_FRICTION

    @property
    def smooth(self) -> bool:
        """True if every friction law is analytic in the speed while it slips (no tabulated
        law, whose cubic pieces meet with a jump in a derivative, and no Python law of unknown
        smoothness): what a high-order pair needs to pay (:func:`~stickslip.simulation.
        options.choose_pair`)."""
        kinds = self.ri[2:2 + self.n]
        return not bool(np.any((kinds == LAW_TABULATED) | (kinds == LAW_PYTHON)))

    @property
    def has_python_law(self) -> bool:
        """True if an element has a Python (CustomFriction) law: the kernels then run as
        Python."""
        return bool(np.any(self.ri[2:2 + self.n] == LAW_PYTHON))

    @property
    def has_python_controller(self) -> bool:
        """True for a controlled drive with a Python callable controller: the kernels then run
        as Python."""
        return bool(self.ri[5 + 2 * self.n])

    def kernel_args(self) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
        """``(rf, ri, lc)`` in the order of the compiled signatures."""
        return self.rf, self.ri, self.lc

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
        if self.has_python_controller:
            from ._compiled.python_mode import PYTHON_CONTROLLER_OVERRIDES

            overrides.update(PYTHON_CONTROLLER_OVERRIDES)
        if not overrides:
            return func
        name = getattr(getattr(func, "py_func", func), "__name__", "")
        if name in overrides:
            return overrides[name]
        from ._compiled.python_mode import python_version

        return python_version(func, overrides)

    # -- evaluation -------------------------------------------------------------------------
    def _state(self, x: Any) -> NDArray[np.float64]:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_x,):
            raise InputError(f"a state of this rig has {self.n_x} numbers (twists, then "
                             f"speeds), not shape {x.shape}")
        y = np.zeros(self.n_state)
        y[:self.n_x] = x
        return y

    def initial_modes(self, x: Any, u: float, modes0: Any = None) -> tuple[int, ...]:
        """The modes the simulator starts in at x: the given ones, or (``INFER_MODE``) slip
        along nonzero velocities, else the static rule."""
        from ._compiled.model import initial_modes

        y = self._state(x)
        given = np.full(self.n, INFER_MODE, dtype=np.int64) if modes0 is None else \
            np.asarray(modes0, dtype=np.int64)
        out = np.empty(self.n, dtype=np.int64)
        self.dispatch(initial_modes)(y, float(u), given, *self.kernel_args(), out)
        return tuple(int(m) for m in out)

    def default_modes(self, x: Any, u: float) -> tuple[int, ...]:
        """The modes the simulator chooses at x (see :meth:`initial_modes`)."""
        return self.initial_modes(x, u)

    def vector_field(self, x: Any, u: float, modes: Any = None) -> NDArray[np.float64]:
        """dx/dt (2N - 1) of the set-valued model at x (twists, speeds), input u."""
        from ._compiled.model import rhs

        y = self._state(x)
        if modes is None:
            modes = self.initial_modes(y[:self.n_x], u)
        dy = np.empty(self.n_state)
        self.dispatch(rhs)(y, np.asarray(modes, dtype=np.int64), *self.kernel_args(), float(u),
                           EVENT, 0.0, False, dy)
        return dy[:self.n_x]

    def jacobian(self, x: Any, u: float, modes: Any) -> NDArray[np.float64]:
        """d(dx/dt)/dx ((2N - 1) x (2N - 1)) in the given modes, from the compiled
        variational equations."""
        from ._compiled.model import rhs

        nx = self.n_x
        y = np.zeros(self.n_state + nx * (nx + 1))
        y[:nx] = np.asarray(x, dtype=float)
        y[self.n_state:] = np.hstack([np.eye(nx), np.zeros((nx, 1))]).ravel()
        dy = np.empty(y.size)
        self.dispatch(rhs)(y, np.asarray(modes, dtype=np.int64), *self.kernel_args(), float(u),
                           EVENT, 0.0, True, dy)
        return dy[self.n_state:].reshape(nx, nx + 1)[:, :nx].copy()

    def applied_torques(self, x: Any, u: float) -> NDArray[np.float64]:
        """Non-friction torque on every inertia [N m] at state x (twists, speeds; a controlled
        top's motor torque clipped to its limits)."""
        from ._compiled.model import applied_torque

        y = self._state(x)
        out = np.array([applied_torque(j, y, float(u), self.rf, self.ri)
                        for j in range(self.n)])
        if self.controlled:
            out[0] += self.motor_torque(x, u)
        return out

    def torque_demand(self, x: Any, u: float) -> float:
        """A controlled top's unclipped motor-torque demand [N m] at state x, set-point u."""
        from ._compiled.model import torque_demand

        if not self.controlled:
            raise InputError("only a controlled drive has a torque demand")
        return float(self.dispatch(torque_demand)(self._state(x), float(u), self.rf, self.ri))

    def motor_torque(self, x: Any, u: float) -> float:
        """A controlled top's motor torque [N m]: the demand clipped to [tau_min, tau_max]."""
        base = 5 * self.n - 1
        return float(np.clip(self.torque_demand(x, u), self.rf[base], self.rf[base + 1]))

    def motor_torques(self, states: Any, inputs: Any) -> NDArray[np.float64]:
        """:meth:`motor_torque` at many states at once (rows of (twists, speeds, controller
        states), inputs one per row): the demand is linear in them, so one matrix product
        (the compiled :func:`~stickslip._compiled.model.torque_demand` in numpy)."""
        if not self.controlled:
            raise InputError("only a controlled drive has a motor torque")
        x = np.atleast_2d(np.asarray(states, dtype=float))
        u = np.broadcast_to(np.asarray(inputs, dtype=float), (x.shape[0],))
        if self.has_python_controller:
            return np.array([self.motor_torque(x[i], u[i]) for i in range(x.shape[0])])
        n, m = self.n, self.n_controller
        base = 5 * n - 1
        rf = self.rf
        c0 = base + 3 + m * m + 4 * m
        w0 = n - 1
        top = x[:, w0]
        if n > 1:
            spring = rf[1 + 2 * n] * x[:, 0] + rf[3 * n] * (x[:, w0 + 1] - top)
            signals = [u, top, -spring, x[:, w0 + int(self.ri[4 + 2 * n])]]
        else:
            spring = np.zeros_like(top)
            signals = [u, top, spring, top]
        demand = x[:, 2 * n - 1:2 * n - 1 + m] @ rf[c0:c0 + m] + sum(
            rf[c0 + m + k] * signals[k] for k in range(4))
        d_acc = rf[base + 2]
        if d_acc != 0.0:
            rest = -rf[1 + n] * top + spring  # the top's non-drive torque
            demand = (rf[1] * demand + d_acc * rest) / (rf[1] - d_acc)
        return np.asarray(np.clip(demand, rf[base], rf[base + 1]), dtype=float)

    def rest_modes(self, x: Any, u: float) -> tuple[int, ...]:
        """The mode each inertia takes at zero velocity under the applied torques at x: stick
        where the static interval holds them, else slip in their direction."""
        from ._compiled.model import mode_at_rest

        rest = self.dispatch(mode_at_rest)
        torques = self.applied_torques(x, u)
        return tuple(int(rest(float(t), j, *self.kernel_args()))
                     for j, t in enumerate(torques))

    def slip_modes(self, x: Any) -> tuple[int, ...]:
        """Slip along the velocities of x (slip+ for omega >= 0, slip- below)."""
        x = np.asarray(x, dtype=float)
        return tuple(SLIP_POS if x[self.omega_index(j)] >= 0.0 else SLIP_NEG
                     for j in range(self.n))


def slip_modes(x: Any) -> tuple[int, ...]:
    """The slip modes along the speeds of a state x (twists, then N speeds): slip+ for
    omega >= 0, slip- below (a velocity exactly zero counts as slip+: the branch on which the
    analyses evaluate an inertia that is about to move forwards)."""
    x = np.asarray(x, dtype=float)
    n = (x.size + 1) // 2
    return tuple(SLIP_POS if w >= 0.0 else SLIP_NEG for w in x[n - 1:2 * n - 1])


def jacobian(system: SystemLike, x: Any, u: float) -> NDArray[np.float64]:
    """Jacobian ((2N - 1) x (2N - 1)) of the vector field at a state where every friction
    element slips [1/s, ...] (3 x 3 for the reference set-up).

    Evaluated by the compiled variational equations, the same code the simulator integrates.

    Raises
    ------
    InputError
        If the speed of an inertia with friction is zero (the slip modes are then not
        defined).
    """
    model = CompiledModel.of(as_rig(system))
    x = np.asarray(x, dtype=float)
    for j in range(model.n):
        if model.has_friction(j) and x[model.omega_index(j)] == 0.0:
            raise InputError("the Jacobian is defined where every friction element slips "
                             f"(the speed of {model.names[j]} is 0)")
    return model.jacobian(x, u, model.slip_modes(x))


def applied_torques(params: Parameters, alpha: float, u: float) -> tuple[float, float]:
    """Non-friction torques [N m] on the upper disc (motor + string) and the lower disc
    (string) of the reference set-up at twist alpha [rad], both at rest, input u [V]."""
    t_u, t_l = CompiledModel.from_params(params).applied_torques((alpha, 0.0, 0.0), u)
    return float(t_u), float(t_l)


def stick_holds(params: Parameters, alpha: float, u: float) -> tuple[bool, bool]:
    """Whether the static interval of each disc can hold it at rest at twist alpha [rad] and
    input u [V] (the guards of the stick mode, evaluated)."""
    modes = CompiledModel.from_params(params).rest_modes((alpha, 0.0, 0.0), u)
    return modes[0] == STICK, modes[1] == STICK


def vector_field(params: SystemLike, x: NDArray[np.float64], u: float,
                 modes: Any = None) -> NDArray[np.float64]:
    """dx/dt [rad/s, rad/s^2, rad/s^2] of the set-valued model in the given modes.

    Parameters
    ----------
    params : Parameters or Rig
    x : array (2N - 1,)
        Twists, then speeds (``(alpha, omega_u, omega_l)`` on the reference set-up).
    u : float
        Input voltage [V].
    modes : (mode_u, mode_l), optional
        Default: slip in the direction of each velocity, stick where it is zero and the static
        interval holds (the rule the simulator applies).
    """
    return CompiledModel.of(as_rig(params)).vector_field(x, u, modes)
