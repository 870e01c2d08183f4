"""Compiled vector fields, guards and transition rules of the drill-string model: the single
source of the dynamics, used by simulation and every analysis.

State ``y = (alpha, omega_u, omega_l, theta_u)`` [rad, rad/s, rad/s, rad], optionally followed
by the 3 x 4 sensitivity matrix ``X = d(alpha, omega_u, omega_l) / d(alpha_0, omega_u0,
omega_l0, u)`` stored row-major in ``y[4:16]`` (the last column is the sensitivity to a
constant offset of the input voltage u [V]).

Each disc is in one of three modes: slip+ (``+1``), slip- (``-1``) or stick (``0``). In stick
the disc's velocity is held at exactly zero and the friction torque is whatever keeps it there
(reduced dynamics, not a small-velocity approximation).

System constants ``sysp = (J_u, J_l, k_m, k_theta)``; friction laws as kind code + coefficients
(see :mod:`stickslip._compiled.friction`).

Method codes (:mod:`stickslip._codes`): ``EVENT`` (exact set-valued model, modes given),
``SWITCH`` (Leine's switch model with velocity band ``width``), ``SMOOTH`` (sign replaced by
tanh(v / width)).

Transition rules: a slipping disc whose velocity reaches zero sticks if the static interval
holds the applied torque, else it reverses (:func:`mode_at_rest`); a stuck disc breaks away in
the direction of the guard it crossed (:func:`apply_transition`, with the saltation jump of the
sensitivities); a jump of the input may free a stuck disc at once
(:func:`release_on_input_jump`).
"""

from __future__ import annotations

import math

from .._codes import EVENT, INFER_MODE, SLIP_NEG, SLIP_POS, STICK, SWITCH
from . import inlined, kernel, leaf
from .friction import branch_torque, static_limits

N_STATE = 4  # alpha, omega_u, omega_l, theta_u
N_VAR = 12  # 3 x 4 sensitivity matrix


@inlined
def disc_acceleration(method, mode, kind, coef, omega, T_applied, J, width):
    """Angular acceleration of one disc [rad/s^2] and its partial derivatives.

    Parameters
    ----------
    method, mode : int
        Model variant and (for ``EVENT``) the disc's mode.
    kind, coef
        The disc's friction law.
    omega : float
        Disc velocity [rad/s].
    T_applied : float
        Net non-friction torque on the disc [N m] (motor + string, or string).
    J : float
        Disc inertia [kg m^2/rad].
    width : float
        Band (``SWITCH``) or smoothing width (``SMOOTH``) [rad/s].

    Returns
    -------
    acc, dacc_domega, dacc_dT : float
        Acceleration, its derivative w.r.t. omega, and w.r.t. T_applied.
    """
    if method == EVENT:
        if mode == STICK:
            return 0.0, 0.0, 0.0
        torque, slope = branch_torque(kind, coef, omega, mode)
        return (T_applied - torque) / J, -slope / J, 1.0 / J
    if method == SWITCH:
        if abs(omega) > width:
            side = 1 if omega > 0.0 else -1
            torque, slope = branch_torque(kind, coef, omega, side)
            return (T_applied - torque) / J, -slope / J, 1.0 / J
        neg, pos = static_limits(kind, coef)
        if -neg <= T_applied <= pos:
            return 0.0, 0.0, 0.0  # stick band: friction balances the applied torque
        limit = pos if T_applied > pos else -neg
        return (T_applied - limit) / J, 0.0, 1.0 / J
    # SMOOTH: blend the two branches with weights (1 +/- tanh(omega / width)) / 2
    s = math.tanh(omega / width)
    t_pos, d_pos = branch_torque(kind, coef, omega, 1)
    t_neg, d_neg = branch_torque(kind, coef, omega, -1)
    torque = 0.5 * (1.0 + s) * t_pos + 0.5 * (1.0 - s) * t_neg
    slope = (0.5 * (1.0 + s) * d_pos + 0.5 * (1.0 - s) * d_neg
             + 0.5 * (t_pos - t_neg) * (1.0 - s * s) / width)
    return (T_applied - torque) / J, -slope / J, 1.0 / J


@inlined
def applied_torques(sysp, alpha, u):
    """Non-friction torques [N m] on the upper and lower disc at twist alpha, input u."""
    k_m = sysp[2]
    k_theta = sysp[3]
    return k_m * u + k_theta * alpha, -k_theta * alpha


@kernel
def rhs(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, method, width, with_var, dy):
    """Right-hand side ``dy = f(y)`` of the state (and sensitivities if ``with_var``)."""
    J_u = sysp[0]
    J_l = sysp[1]
    k_m = sysp[2]
    k_theta = sysp[3]
    alpha = y[0]
    omega_u = y[1]
    omega_l = y[2]
    t_u, t_l = applied_torques(sysp, alpha, u)
    acc_u, dacc_u_dw, dacc_u_dT = disc_acceleration(method, mode_u, ku, cu, omega_u, t_u, J_u,
                                                    width)
    acc_l, dacc_l_dw, dacc_l_dT = disc_acceleration(method, mode_l, kl, cl, omega_l, t_l, J_l,
                                                    width)
    dy[0] = omega_l - omega_u
    dy[1] = acc_u
    dy[2] = acc_l
    dy[3] = omega_u
    if with_var:
        # dX/dt = A X + [0 | df/du]; A rows follow dy[0..2] above
        a10 = k_theta * dacc_u_dT
        a20 = -k_theta * dacc_l_dT
        for j in range(4):
            x0 = y[4 + j]
            x1 = y[8 + j]
            x2 = y[12 + j]
            dy[4 + j] = x2 - x1
            dy[8 + j] = a10 * x0 + dacc_u_dw * x1
            dy[12 + j] = a20 * x0 + dacc_l_dw * x2
        dy[8 + 3] += k_m * dacc_u_dT


# The same vector field inlined at numba-IR level into the Runge-Kutta step: calls across
# compiled functions pay atomic reference counting on every array argument, which dominated
# the run time; inlining it everywhere instead made compilation minutes long.
rhs_inlined = inlined(rhs.py_func)


@kernel
def guard_value(k, y, mode_u, mode_l, sysp, ku, cu, kl, cl, u):
    """Guard ``k`` (0..3) of the event-driven model; a mode ends when its guard turns < 0.

    Guards ``2 d`` and ``2 d + 1`` belong to disc d (0 upper, 1 lower). In slip s the first is
    s * omega (velocity reaching zero), the second is inactive (+inf). In stick they are
    ``T_hi - T_applied`` (breakaway to slip+) and ``T_applied + |T_lo|`` (breakaway to slip-).
    """
    disc = k // 2
    which = k % 2
    mode = mode_u if disc == 0 else mode_l
    if mode != STICK:
        if which == 1:
            return math.inf
        return mode * y[1 + disc]
    t_u, t_l = applied_torques(sysp, y[0], u)
    if disc == 0:
        neg, pos = static_limits(ku, cu)
        t_app = t_u
    else:
        neg, pos = static_limits(kl, cl)
        t_app = t_l
    if which == 0:
        return pos - t_app
    return t_app + neg


@inlined
def guard_gradient(k, mode_u, mode_l, sysp, grad):
    """Gradient of guard ``k`` w.r.t. (alpha, omega_u, omega_l) into ``grad``; returns dg/du."""
    k_m = sysp[2]
    k_theta = sysp[3]
    disc = k // 2
    which = k % 2
    mode = mode_u if disc == 0 else mode_l
    grad[0] = 0.0
    grad[1] = 0.0
    grad[2] = 0.0
    if mode != STICK:
        grad[1 + disc] = float(mode)
        return 0.0
    sign = -1.0 if which == 0 else 1.0  # T_hi - T_app or T_app + |T_lo|
    if disc == 0:  # T_app = k_m u + k_theta alpha
        grad[0] = sign * k_theta
        return sign * k_m
    grad[0] = -sign * k_theta  # T_app = -k_theta alpha
    return 0.0


@kernel
def mode_at_rest(t_applied, kind, coef):
    """Mode of a disc at zero velocity: stick if the static interval can hold t_applied."""
    neg, pos = static_limits(kind, coef)
    if t_applied > pos:
        return SLIP_POS
    if t_applied < -neg:
        return SLIP_NEG
    return STICK


@leaf
def guard_values(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, out):
    """All four guards (see :func:`guard_value`) into ``out`` in one call."""
    for k in range(4):
        out[k] = _guard_value_inlined(k, y, mode_u, mode_l, sysp, ku, cu, kl, cl, u)


_guard_value_inlined = inlined(guard_value.py_func)


@kernel
def apply_transition(k, y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, method, width, with_var,
                     f_minus, f_plus, grad):
    """Mode change through guard k at state y; returns the new (mode_u, mode_l).

    Updates y in place (a disc arriving at rest gets velocity exactly 0) and, with
    ``with_var``, applies the saltation jump to the sensitivities.
    """
    disc = k // 2
    old = mode_u if disc == 0 else mode_l
    if old != STICK:
        y[1 + disc] = 0.0
        t_u, t_l = applied_torques(sysp, y[0], u)
        if disc == 0:
            new = mode_at_rest(t_u, ku, cu)
        else:
            new = mode_at_rest(t_l, kl, cl)
    else:
        new = SLIP_POS if k % 2 == 0 else SLIP_NEG
    new_u = new if disc == 0 else mode_u
    new_l = new if disc == 1 else mode_l
    if with_var:
        rhs(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, method, width, False, f_minus)
        rhs(y, new_u, new_l, sysp, ku, cu, kl, cl, u, method, width, False, f_plus)
        dg_du = guard_gradient(k, mode_u, mode_l, sysp, grad)
        den = grad[0] * f_minus[0] + grad[1] * f_minus[1] + grad[2] * f_minus[2]
        for j in range(4):
            gx = grad[0] * y[4 + j] + grad[1] * y[8 + j] + grad[2] * y[12 + j]
            if j == 3:
                gx += dg_du
            if den != 0.0 and math.isfinite(den):
                dt_dz = -gx / den
            else:
                dt_dz = math.nan  # grazing: the flow is not differentiable here
            for i in range(3):
                y[4 + 4 * i + j] += (f_minus[i] - f_plus[i]) * dt_dz
        if new == STICK:
            for j in range(4):
                y[4 + 4 * (1 + disc) + j] = 0.0
    return new_u, new_l


@inlined
def _inferred_mode(given, omega, t_applied, kind, coef):
    """A given mode, or (given == INFER_MODE) slip in the direction of omega, or the rest rule."""
    if given != INFER_MODE:
        return given
    if omega != 0.0:
        return SLIP_POS if omega > 0.0 else SLIP_NEG
    return mode_at_rest(t_applied, kind, coef)


@kernel
def initial_modes(y, u, mode0_u, mode0_l, sysp, ku, cu, kl, cl):
    """Modes at the start: given ones, or inferred (``INFER_MODE``) from the velocities and the
    stick rule."""
    t_u, t_l = applied_torques(sysp, y[0], u)
    return (_inferred_mode(mode0_u, y[1], t_u, ku, cu),
            _inferred_mode(mode0_l, y[2], t_l, kl, cl))


@kernel
def zero_stuck_rows(y, mode_u, mode_l, with_var):
    """Hold a stuck disc's velocity (and its sensitivity row) at exactly zero."""
    for disc in range(2):
        if (mode_u if disc == 0 else mode_l) == STICK:
            y[1 + disc] = 0.0
            if with_var:
                for j in range(4):
                    y[4 + 4 * (1 + disc) + j] = 0.0

@kernel
def release_on_input_jump(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u):
    """Modes after a jump of the input to u: a stuck disc whose applied torque now leaves its
    static interval breaks free at once (a time event). Returns the new (mode_u, mode_l)."""
    t_u, t_l = applied_torques(sysp, y[0], u)
    if mode_u == STICK:
        mode_u = mode_at_rest(t_u, ku, cu)
    if mode_l == STICK:
        mode_l = mode_at_rest(t_l, kl, cl)
    return mode_u, mode_l
