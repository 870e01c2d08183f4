"""Compiled vector field, guards and transition rules of a torsional chain: the single source
of the dynamics, used by simulation and every analysis.

A rig is a chain of N inertias, top (index 0) to bottom, joined by N - 1 springs, with a drive
on the top inertia and friction elements on any of them (:mod:`stickslip.rig`). The state is

    y = (alpha_0 .. alpha_{N-2}, omega_0 .. omega_{N-1}, z_0 .. z_{M-1}, theta_0)

with alpha_i = theta_{i+1} - theta_i the twist of spring i [rad], omega_j the speeds [rad/s],
z the M states of a speed controller on the top (``controlled`` drive; M = 0 otherwise) and
theta_0 the angle of the top [rad] (integrated for the output only). For the two discs of
the reference set-up this is (alpha, omega_u, omega_l, theta_u). With ``with_var`` the
n_x x (n_x + 1) sensitivity matrix ``X = d(alpha, omega, z) / d(alpha_0, omega_0, z_0, input)``
follows row-major (n_x = 2N - 1 + M; the last column is the sensitivity to a constant offset of
the input).

Equations of inertia j, with T_app,j its non-friction torque (drive on the top, springs with
stiffness k and damping c to its neighbours, viscous damping d to ground)::

    J_j domega_j/dt = T_app,j - s_j T_f,j(omega_j)
    T_app,j = [j = 0] G u - d_j omega_j + k_j alpha_j + c_j (omega_{j+1} - omega_j)
              - k_{j-1} alpha_{j-1} - c_{j-1} (omega_j - omega_{j-1})

(G the drive gain: k_m for a voltage, 1 for a torque); s_j scales the friction law (normal
force times radius times the friction scale). A *kinematic* top (a speed drive) follows the
input: omega_0 = u, held between input steps.

A *controlled* top (a top drive under speed control, :mod:`stickslip.control`) gets the motor
torque tau_m from a linear controller on the measured signals m = (set-point u, top speed
omega_0, top torque tau_p = -(k_0 alpha_0 + c_0 (omega_1 - omega_0)), monitored (bit) speed):
``dz/dt = A z + B m``, demand ``v = C z + D m + D_acc domega_0/dt`` (the inertia-compensation
term solved in closed form: ``(J_0 (C z + D m) + D_acc T_rest) / (J_0 - D_acc)`` with T_rest the
top's non-drive torque), and tau_m = v clipped to [tau_lo, tau_hi]. The clipping is a mode of
the top (slot 0 of ``modes``): free (``SLIP_POS``; any code but the two clip codes counts as
free), ``CLIP_HIGH`` or ``CLIP_LOW``, with guards 0 and 1 ``tau_hi - v`` and ``v - tau_lo`` when
free, ``v - tau_hi`` (resp. ``tau_lo - v``) when clipped. tau_m is continuous across a clip
event, so its saltation matrix is the identity; only the Jacobian changes there.

Each friction element is in one of three modes: slip+ (``+1``), slip- (``-1``) or stick
(``0``, velocity held at exactly zero, reduced dynamics). Guards ``2 j`` and ``2 j + 1`` belong
to inertia j: in slip s the first is s omega_j (velocity reaching zero), in stick they are
``s_j T_hi - T_app,j`` (breakaway to slip+) and ``T_app,j + s_j |T_lo|`` (to slip-); inactive
guards are +inf. A slipping element whose velocity reaches zero sticks if its static interval
holds the applied torque, else it reverses (:func:`mode_at_rest`); a stuck one breaks away in
the direction of the guard it crossed (:func:`apply_transition`, with the saltation jump of the
sensitivities); a jump of the input may free a stuck one at once (:func:`release_on_input_jump`).

Rig arrays (built by :class:`stickslip.model.CompiledModel`)::

    ri (int64)   = (N, kinematic_top, kind_0 .. kind_{N-1}, offset_0 .. offset_{N-1}, M,
                    controlled_top, monitored inertia)
    rf (float64) = (G, J_0 .. J_{N-1}, d_0 .. d_{N-1}, k_0 .. k_{N-2}, c_0 .. c_{N-2},
                    s_0 .. s_{N-1}[, tau_lo, tau_hi, D_acc, A (M x M), B (M x 4), C (M),
                    D (4)])   (the bracket on a controlled top only; G = 0 there)
    lc (float64) = the friction laws' coefficient blocks, concatenated (kind 0: no friction)

Method codes (:mod:`stickslip._codes`): ``EVENT`` (exact set-valued model, modes given),
``SWITCH`` (Leine's switch model with velocity band ``width``), ``SMOOTH`` (sign replaced by
tanh(v / width)).
"""

from __future__ import annotations

import math

import numpy as np

from .._codes import CLIP_HIGH, CLIP_LOW, EVENT, INFER_MODE, SLIP_NEG, SLIP_POS, STICK, SWITCH
from . import inlined, leaf, with_globals
from .friction import branch_torque, branch_torque_hot, static_limits, static_limits_inlined

# the branch the event-driven model evaluates: called here, inlined in the hot copy below
event_branch_torque = branch_torque

NO_FRICTION = 0  # law kind of an inertia without a friction element


# -- layout -----------------------------------------------------------------------------------
@inlined
def n_inertias(ri):
    return ri[0]


@inlined
def n_controller(ri):
    """Number M of controller states (0 without a controlled top)."""
    return ri[2 + 2 * ri[0]]


@inlined
def is_controlled(ri):
    """True if the top is a top drive under a speed controller."""
    return ri[3 + 2 * ri[0]] != 0


@inlined
def n_state(ri):
    """Integrated states: N - 1 twists, N speeds, M controller states, the top angle."""
    return 2 * ri[0] + ri[2 + 2 * ri[0]]


@inlined
def n_free(ri):
    """States of the sensitivity matrix (twists, speeds, controller states): 2N - 1 + M."""
    return 2 * ri[0] - 1 + ri[2 + 2 * ri[0]]


@inlined
def omega_index(ri, j):
    return ri[0] - 1 + j


@inlined
def has_friction(ri, j):
    return ri[2 + j] != NO_FRICTION


@inlined
def law_of(ri, j):
    """``(kind, offset)`` of inertia j's friction law in ``lc``."""
    n = ri[0]
    return ri[2 + j], ri[2 + n + j]


@inlined
def inertia_J(rf, ri, j):
    return rf[1 + j]


@inlined
def friction_scale(rf, ri, j):
    n = ri[0]
    return rf[4 * n - 1 + j]


@inlined
def applied_torque(j, y, u, rf, ri):
    """Non-friction torque [N m] on inertia j: drive, springs, damping to ground."""
    n = ri[0]
    w0 = n - 1  # index of omega_0 in y
    t = 0.0
    if j == 0 and ri[1] == 0:
        t = rf[0] * u
    t -= rf[1 + n + j] * y[w0 + j]
    if j < n - 1:
        t += rf[1 + 2 * n + j] * y[j] + rf[3 * n + j] * (y[w0 + j + 1] - y[w0 + j])
    if j > 0:
        t -= rf[1 + 2 * n + j - 1] * y[j - 1] + rf[3 * n + j - 1] * (y[w0 + j] - y[w0 + j - 1])
    return t


@inlined
def applied_torque_gradient(j, rf, ri, grad, sign):
    """``grad += sign * d T_app,j / d(alpha, omega)``; returns ``sign * d T_app,j / du``."""
    n = ri[0]
    w0 = n - 1
    grad[w0 + j] -= sign * rf[1 + n + j]
    if j < n - 1:
        k = rf[1 + 2 * n + j]
        c = rf[3 * n + j]
        grad[j] += sign * k
        grad[w0 + j + 1] += sign * c
        grad[w0 + j] -= sign * c
    if j > 0:
        k = rf[1 + 2 * n + j - 1]
        c = rf[3 * n + j - 1]
        grad[j - 1] -= sign * k
        grad[w0 + j] -= sign * c
        grad[w0 + j - 1] += sign * c
    if j == 0 and ri[1] == 0:
        return sign * rf[0]
    return 0.0


@inlined
def event_acceleration(method, mode, kind, lc, off, scale, omega, T_applied, J, width):
    """:func:`friction_acceleration` of the event-driven model (any ``method`` without
    friction); the same arguments and returns."""
    if kind == NO_FRICTION:
        return T_applied / J, 0.0, 1.0
    if mode == STICK:
        return 0.0, 0.0, 0.0
    torque, slope = event_branch_torque(kind, lc, off, omega, mode)
    return (T_applied - scale * torque) / J, -scale * slope, 1.0


@inlined
def friction_acceleration(method, mode, kind, lc, off, scale, omega, T_applied, J, width):
    """Angular acceleration of one inertia [rad/s^2], with what its derivatives need.

    Parameters
    ----------
    method, mode : int
        Model variant and (for ``EVENT``) the element's mode.
    kind, lc, off, scale
        The element's friction law (kind, coefficient array and offset) and its torque scale.
    omega : float
        Velocity [rad/s].
    T_applied : float
        Net non-friction torque on the inertia [N m].
    J : float
        Inertia [kg m^2/rad].
    width : float
        Band (``SWITCH``) or smoothing width (``SMOOTH``) [rad/s].

    Returns
    -------
    acc, dtorque_domega, free : float
        The acceleration; the derivative of the net torque w.r.t. omega [N m s/rad]; 1.0 if
        the acceleration follows T_applied, 0.0 if it is held (stick). The derivatives of the
        acceleration are ``dtorque_domega / J`` and ``free / J``: they are divided by J only
        where the sensitivities need them (each division sits on the hot path).
    """
    if kind == NO_FRICTION or method == EVENT:
        return event_acceleration(method, mode, kind, lc, off, scale, omega, T_applied, J,
                                  width)
    if method == SWITCH:
        if abs(omega) > width:
            side = 1 if omega > 0.0 else -1
            torque, slope = branch_torque(kind, lc, off, omega, side)
            return (T_applied - scale * torque) / J, -scale * slope, 1.0
        neg, pos = static_limits(kind, lc, off)
        if -scale * neg <= T_applied <= scale * pos:
            return 0.0, 0.0, 0.0  # stick band: friction balances the applied torque
        limit = scale * pos if T_applied > scale * pos else -scale * neg
        return (T_applied - limit) / J, 0.0, 1.0
    # SMOOTH: blend the two branches with weights (1 +/- tanh(omega / width)) / 2
    s = math.tanh(omega / width)
    t_pos, d_pos = branch_torque(kind, lc, off, omega, np.int64(1))
    t_neg, d_neg = branch_torque(kind, lc, off, omega, np.int64(-1))
    torque = 0.5 * (1.0 + s) * t_pos + 0.5 * (1.0 - s) * t_neg
    slope = (0.5 * (1.0 + s) * d_pos + 0.5 * (1.0 - s) * d_neg
             + 0.5 * (t_pos - t_neg) * (1.0 - s * s) / width)
    return (T_applied - scale * torque) / J, -scale * slope, 1.0


# -- the controlled top drive -------------------------------------------------------------------
N_SIGNALS = 4  # measured signals of a controller: set-point, top speed, top torque, bit speed


@inlined
def controller_base(ri):
    """Index in ``rf`` of the controller block (tau_lo, tau_hi, D_acc, A, B, C, D)."""
    return 5 * ri[0] - 1


@inlined
def measured_signals(y, u, rf, ri):
    """The measured signals m = (set-point [rad/s], top speed [rad/s], top torque [N m],
    monitored speed [rad/s]); the top torque is the string's torque on the top drive (positive
    when the string resists the drive). One call per use: written out, not looped over k,
    which keeps the compiled code (and its compile time) small."""
    n = ri[0]
    w0 = n - 1
    tau_p = 0.0
    if n > 1:
        tau_p = -(rf[1 + 2 * n] * y[0] + rf[3 * n] * (y[w0 + 1] - y[w0]))
    return u, y[w0], tau_p, y[w0 + ri[4 + 2 * n]]


@inlined
def signal_sensitivities(col, y, rf, ri):
    """Column ``col`` of d m / d(x0, u) from the sensitivity matrix stored in y."""
    n = ri[0]
    w0 = n - 1
    nx = n_free(ri)
    base = n_state(ri)
    x_w0 = y[base + w0 * (nx + 1) + col]
    tau_p = 0.0
    if n > 1:
        tau_p = -(rf[1 + 2 * n] * y[base + col]
                  + rf[3 * n] * (y[base + (w0 + 1) * (nx + 1) + col] - x_w0))
    return (1.0 if col == nx else 0.0), x_w0, tau_p, y[base + (w0 + ri[4 + 2 * n]) * (nx + 1)
                                                       + col]


@inlined
def rest_torque_sensitivity(col, y, rf, ri):
    """Column ``col`` of d T_rest / d(x0, u): the top's non-drive torque (damping, spring),
    T_rest = -d_top omega_top - tau_p with tau_p the measured top torque."""
    _, x_w0, tau_p, _ = signal_sensitivities(col, y, rf, ri)
    return -rf[1 + ri[0]] * x_w0 - tau_p


@leaf
def torque_demand(y, u, rf, ri):
    """The controller's unclipped motor torque [N m] (with the inertia compensation D_acc
    solved in closed form, see the module docstring)."""
    n = ri[0]
    m = n_controller(ri)
    b = controller_base(ri)
    z0 = 2 * n - 1
    c0 = b + 3 + m * m + N_SIGNALS * m
    v = 0.0
    for i in range(m):
        v += rf[c0 + i] * y[z0 + i]
    s0, s1, s2, s3 = measured_signals(y, u, rf, ri)
    v += rf[c0 + m] * s0 + rf[c0 + m + 1] * s1 + rf[c0 + m + 2] * s2 + rf[c0 + m + 3] * s3
    d_acc = rf[b + 2]
    if d_acc == 0.0:
        return v
    J = rf[1]
    return (J * v + d_acc * applied_torque(0, y, u, rf, ri)) / (J - d_acc)


@leaf
def torque_demand_gradient(y, u, rf, ri, grad):
    """d(torque demand)/d(alpha, omega, z) at (y, u) into ``grad`` (n_x); returns d/du
    (constant for the linear controllers compiled here; a Python controller's depends on
    the state)."""
    n = ri[0]
    m = n_controller(ri)
    b = controller_base(ri)
    z0 = 2 * n - 1
    w0 = n - 1
    c0 = b + 3 + m * m + N_SIGNALS * m
    for i in range(n_free(ri)):
        grad[i] = 0.0
    for i in range(m):
        grad[z0 + i] = rf[c0 + i]
    d_u = rf[c0 + m]
    grad[w0] += rf[c0 + m + 1]
    if n > 1:
        gain = rf[c0 + m + 2]
        grad[0] -= gain * rf[1 + 2 * n]
        grad[w0 + 1] -= gain * rf[3 * n]
        grad[w0] += gain * rf[3 * n]
    grad[w0 + ri[4 + 2 * n]] += rf[c0 + m + 3]
    d_acc = rf[b + 2]
    if d_acc != 0.0:
        J = rf[1]
        for i in range(n_free(ri)):
            grad[i] *= J / (J - d_acc)
        d_u *= J / (J - d_acc)
        applied_torque_gradient(0, rf, ri, grad, d_acc / (J - d_acc))
    return d_u


@leaf
def drive_torque(y, modes, u, rf, ri, method):
    """The motor torque tau_m [N m] of a controlled top: in its clip mode (``EVENT``), or the
    demand clipped at once (the switch and smoothed models, which locate no events; the
    vector field is continuous across the limits either way)."""
    b = controller_base(ri)
    if method != EVENT:
        return min(max(torque_demand(y, u, rf, ri), rf[b]), rf[b + 1])
    if modes[0] == CLIP_HIGH:
        return rf[b + 1]
    if modes[0] == CLIP_LOW:
        return rf[b]
    return torque_demand(y, u, rf, ri)


@leaf
def controller_rows(y, modes, rf, ri, u, method, with_var, dy):
    """dz/dt = A z + B m of the controller states and, with ``with_var``, their sensitivity
    rows and the motor torque's share of the top speed's row (free mode only: clipped, the
    torque is constant)."""
    n = ri[0]
    m = n_controller(ri)
    b = controller_base(ri)
    z0 = 2 * n - 1
    a0 = b + 3
    b0 = a0 + m * m
    c0 = b0 + N_SIGNALS * m
    s0, s1, s2, s3 = measured_signals(y, u, rf, ri)
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += rf[a0 + i * m + j] * y[z0 + j]
        r = b0 + i * N_SIGNALS
        dy[z0 + i] = acc + rf[r] * s0 + rf[r + 1] * s1 + rf[r + 2] * s2 + rf[r + 3] * s3
    if not with_var:
        return
    nx = n_free(ri)
    base = n_state(ri)
    w0 = n - 1
    if method == EVENT:
        free = modes[0] != CLIP_HIGH and modes[0] != CLIP_LOW
    else:
        free = rf[b] <= torque_demand(y, u, rf, ri) <= rf[b + 1]
    J = rf[1]
    d_acc = rf[b + 2]
    for col in range(nx + 1):
        d0, d1, d2, d3 = signal_sensitivities(col, y, rf, ri)
        for i in range(m):
            acc = 0.0
            for j in range(m):
                acc += rf[a0 + i * m + j] * y[base + (z0 + j) * (nx + 1) + col]
            r = b0 + i * N_SIGNALS
            dy[base + (z0 + i) * (nx + 1) + col] = (
                acc + rf[r] * d0 + rf[r + 1] * d1 + rf[r + 2] * d2 + rf[r + 3] * d3)
        if free:
            dv = 0.0
            for i in range(m):
                dv += rf[c0 + i] * y[base + (z0 + i) * (nx + 1) + col]
            dv += (rf[c0 + m] * d0 + rf[c0 + m + 1] * d1 + rf[c0 + m + 2] * d2
                   + rf[c0 + m + 3] * d3)
            if d_acc != 0.0:
                dv = (J * dv + d_acc * rest_torque_sensitivity(col, y, rf, ri)) / (J - d_acc)
            dy[base + w0 * (nx + 1) + col] += dv / J


@leaf
def clip_mode(y, u, rf, ri):
    """The clip mode the demand at y calls for: free inside the limits, else clipped."""
    b = controller_base(ri)
    v = torque_demand(y, u, rf, ri)
    if v > rf[b + 1]:
        return CLIP_HIGH
    if v < rf[b]:
        return CLIP_LOW
    return SLIP_POS


# -- the vector field ---------------------------------------------------------------------------
@leaf
def rhs(y, modes, rf, ri, lc, u, method, width, with_var, dy):
    """Right-hand side ``dy = f(y)`` of the state (and sensitivities if ``with_var``)."""
    n = n_inertias(ri)
    w0 = n - 1
    # one pass down the chain: each spring's torque is computed once and used on both of its
    # inertias (T_app,j as in applied_torque, in the same order of operations)
    tau_above = 0.0
    for j in range(n):
        omega = y[w0 + j]
        tau = 0.0
        if j < n - 1:
            dy[j] = y[w0 + j + 1] - omega
            tau = rf[1 + 2 * n + j] * y[j] + rf[3 * n + j] * (y[w0 + j + 1] - omega)
        if j == 0 and ri[1] != 0:  # kinematic top: held at the input between steps
            dy[w0] = 0.0
            tau_above = tau
            continue
        t_app = 0.0
        if j == 0:
            t_app = rf[0] * u
            if is_controlled(ri):
                t_app += drive_torque(y, modes, u, rf, ri, method)
        t_app -= rf[1 + n + j] * omega
        t_app += tau
        t_app -= tau_above
        tau_above = tau
        kind, off = law_of(ri, j)
        J = inertia_J(rf, ri, j)
        acc, dtorque_dw, free = friction_acceleration(method, modes[j], kind, lc, off,
                                                      friction_scale(rf, ri, j), omega,
                                                      t_app, J, width)
        dy[w0 + j] = acc
        if with_var:
            speed_sensitivity_row(j, y, rf, ri, dtorque_dw / J, free / J, dy)
    dy[n_free(ri)] = y[w0]
    if with_var:
        twist_sensitivity_rows(y, ri, dy)
    if is_controlled(ri):
        controller_rows(y, modes, rf, ri, u, method, with_var, dy)


@inlined
def speed_sensitivity_row(j, y, rf, ri, dacc_dw, dacc_dT, dy):
    """Row of inertia j's speed in dX/dt = A X + [0 | B]: the tangent of T_app (springs,
    damping, drive) times dacc/dT, plus the friction slope on the own speed."""
    n = ri[0]
    w0 = n - 1
    nx = n_free(ri)
    base = n_state(ri)
    for col in range(nx + 1):
        dt = 0.0
        if j == 0 and ri[1] == 0 and col == nx:
            dt = rf[0]
        dt -= rf[1 + n + j] * y[base + (w0 + j) * (nx + 1) + col]
        if j < n - 1:
            dt += (rf[1 + 2 * n + j] * y[base + j * (nx + 1) + col]
                   + rf[3 * n + j] * (y[base + (w0 + j + 1) * (nx + 1) + col]
                                      - y[base + (w0 + j) * (nx + 1) + col]))
        if j > 0:
            dt -= (rf[1 + 2 * n + j - 1] * y[base + (j - 1) * (nx + 1) + col]
                   + rf[3 * n + j - 1] * (y[base + (w0 + j) * (nx + 1) + col]
                                          - y[base + (w0 + j - 1) * (nx + 1) + col]))
        dy[base + (w0 + j) * (nx + 1) + col] = (
            dacc_dT * dt + dacc_dw * y[base + (w0 + j) * (nx + 1) + col])


@inlined
def twist_sensitivity_rows(y, ri, dy):
    """Rows of the twists in dX/dt (differences of speed rows) and the held kinematic top."""
    n = ri[0]
    w0 = n - 1
    nx = n_free(ri)
    base = n_state(ri)
    for i in range(n - 1):
        for col in range(nx + 1):
            dy[base + i * (nx + 1) + col] = (y[base + (w0 + i + 1) * (nx + 1) + col]
                                             - y[base + (w0 + i) * (nx + 1) + col])
    if ri[1] != 0:
        for col in range(nx + 1):
            dy[base + w0 * (nx + 1) + col] = 0.0


# The same vector field inlined at numba-IR level into the Runge-Kutta step, with the friction
# branch of the event-driven model inlined too: the hot path. Everywhere else the vector field
# and the branch are called (inlining them everywhere made compilation minutes long).
_hot_event_acceleration = inlined(with_globals(event_acceleration.py_func,
                                               event_branch_torque=branch_torque_hot))


@inlined
def _never_controlled(ri):
    return False


@inlined
def _open_n_state(ri):
    return 2 * ri[0]


@inlined
def _open_n_free(ri):
    return 2 * ri[0] - 1


# The hot copies serve rigs without a controlled top drive (a controlled one runs the called
# vector field, see dopri5.dp5_step): with the layout's sizes fixed at 2N and 2N - 1 and no
# controller code, they compile as small and run as fast as before controllers existed (the
# controller's code inlined here cost about ten seconds of first compilation).
_OPEN_LAYOUT = {"is_controlled": _never_controlled, "n_state": _open_n_state,
                "n_free": _open_n_free}
rhs_inlined = inlined(with_globals(
    rhs.py_func, friction_acceleration=inlined(with_globals(
        friction_acceleration.py_func, event_acceleration=_hot_event_acceleration)),
    speed_sensitivity_row=inlined(with_globals(speed_sensitivity_row.py_func, **_OPEN_LAYOUT)),
    twist_sensitivity_rows=inlined(with_globals(twist_sensitivity_rows.py_func,
                                                **_OPEN_LAYOUT)),
    **_OPEN_LAYOUT))


@inlined
def _two_inertias(ri):
    return 2


@inlined
def _no_speed_row(j, y, rf, ri, dacc_dw, dacc_dT, dy):
    return


@inlined
def _no_twist_rows(y, ri, dy):
    return


# ... and once more for the commonest hot path, a chain of two inertias (the reference set-up)
# under the event-driven model without sensitivities: with N known, LLVM unrolls the chain and
# folds its indices, a quarter of the run time (300 s of the reference set-up: 4.9 -> 3.7 ms)
# for about a second more of compilation (kept small: no sensitivity rows, no switch or
# smooth model in this copy)
rhs_inlined_two = inlined(with_globals(rhs.py_func, n_inertias=_two_inertias,
                                       friction_acceleration=_hot_event_acceleration,
                                       speed_sensitivity_row=_no_speed_row,
                                       twist_sensitivity_rows=_no_twist_rows,
                                       **_OPEN_LAYOUT))


# -- guards -------------------------------------------------------------------------------------
@leaf
def guard_value(k, y, modes, rf, ri, lc, u):
    """Guard ``k`` (0 .. 2N - 1) of the event-driven model; a mode ends when its guard turns
    negative (see the module docstring)."""
    j = k // 2
    which = k % 2
    if j == 0 and is_controlled(ri):
        return clip_guard(which, y, modes, rf, ri, u)
    kind, off = law_of(ri, j)
    if kind == NO_FRICTION or (j == 0 and ri[1] != 0):
        return math.inf
    mode = modes[j]
    if mode != STICK:
        if which == 1:
            return math.inf
        return mode * y[omega_index(ri, j)]
    t_app = applied_torque(j, y, u, rf, ri)
    neg, pos = static_limits(kind, lc, off)
    scale = friction_scale(rf, ri, j)
    if which == 0:
        return scale * pos - t_app
    return t_app + scale * neg


@leaf
def clip_guard(which, y, modes, rf, ri, u):
    """Guard ``which`` (0, 1) of a controlled top's clip mode (see the module docstring)."""
    b = controller_base(ri)
    mode = modes[0]
    if mode == CLIP_HIGH:
        return torque_demand(y, u, rf, ri) - rf[b + 1] if which == 0 else math.inf
    if mode == CLIP_LOW:
        return rf[b] - torque_demand(y, u, rf, ri) if which == 0 else math.inf
    if which == 0:
        return rf[b + 1] - torque_demand(y, u, rf, ri)
    return torque_demand(y, u, rf, ri) - rf[b]


# every step evaluates all guards: the hot copy inlines the static limits
_guard_value_inlined = inlined(with_globals(guard_value.py_func,
                                            static_limits=static_limits_inlined))


@leaf
def guard_gradient(k, y, u, modes, rf, ri, grad):
    """Gradient of guard ``k`` w.r.t. (alpha, omega, z) at (y, u) into ``grad`` (n_x);
    returns dg/du."""
    j = k // 2
    if j == 0 and is_controlled(ri):
        # +-d(demand): + for the free mode's lower guard and the upper limit's release
        d_u = torque_demand_gradient(y, u, rf, ri, grad)
        sign = 1.0 if (modes[0] == CLIP_HIGH or (k == 1 and modes[0] != CLIP_LOW)) else -1.0
        for i in range(n_free(ri)):
            grad[i] *= sign
        return sign * d_u
    for i in range(n_free(ri)):
        grad[i] = 0.0
    kind, _ = law_of(ri, j)
    if kind == NO_FRICTION or (j == 0 and ri[1] != 0):
        return 0.0
    mode = modes[j]
    if mode != STICK:
        if k % 2 == 0:
            grad[omega_index(ri, j)] = float(mode)
        return 0.0
    sign = -1.0 if k % 2 == 0 else 1.0  # s T_hi - T_app or T_app + s |T_lo|
    return applied_torque_gradient(j, rf, ri, grad, sign)


@leaf
def guard_rate(k, K, s, y, u, modes, rf, ri, grad):
    """d(guard k)/dt for the time derivative of the state in row s of ``K`` (the input is
    constant inside a step). A friction element's guards are its speed or its static margin,
    affine in the state with a few nonzero coefficients: their rates are read directly, O(1)
    (the applied torque is linear in the state, so its rate is the applied torque of the
    rates, without the drive); only a controlled top's clip guards go through the gradient
    (``grad``, O(n_x))."""
    j = k // 2
    if j == 0 and is_controlled(ri):
        guard_gradient(k, y, u, modes, rf, ri, grad)
        rate = 0.0
        for i in range(n_free(ri)):
            rate += grad[i] * K[s, i]
        return rate
    kind, _ = law_of(ri, j)
    if kind == NO_FRICTION or (j == 0 and ri[1] != 0):
        return 0.0
    mode = modes[j]
    if mode != STICK:
        return float(mode) * K[s, omega_index(ri, j)] if k % 2 == 0 else 0.0
    rate = applied_torque(j, K[s], 0.0, rf, ri)
    return -rate if k % 2 == 0 else rate


@leaf
def guard_values(y, modes, rf, ri, lc, u, out):
    """All 2N guards (see :func:`guard_value`) into ``out`` in one call."""
    for k in range(2 * ri[0]):
        out[k] = _guard_value_inlined(k, y, modes, rf, ri, lc, u)


@leaf
def mode_at_rest(t_applied, j, rf, ri, lc):
    """Mode of inertia j at zero velocity: stick if its static interval can hold t_applied."""
    kind, off = law_of(ri, j)
    if kind == NO_FRICTION:
        return SLIP_POS if t_applied >= 0.0 else SLIP_NEG
    neg, pos = static_limits(kind, lc, off)
    scale = friction_scale(rf, ri, j)
    if t_applied > scale * pos:
        return SLIP_POS
    if t_applied < -scale * neg:
        return SLIP_NEG
    return STICK


# -- transitions --------------------------------------------------------------------------------
@leaf
def apply_transition(k, y, modes, rf, ri, lc, u, method, width, with_var, f_minus, f_plus,
                     grad):
    """Mode change through guard k at state y; updates ``modes`` and ``y`` in place (an
    inertia arriving at rest gets velocity exactly 0) and, with ``with_var``, applies the
    saltation jump to the sensitivities. Returns the inertia whose mode changed."""
    nx = n_free(ri)
    j = k // 2
    old = modes[j]
    if j == 0 and is_controlled(ri):
        # the clip limits: free -> clipped at the limit whose guard was crossed, or back
        if old == CLIP_HIGH or old == CLIP_LOW:
            new = SLIP_POS
        else:
            new = CLIP_HIGH if k == 0 else CLIP_LOW
    elif old != STICK:
        y[omega_index(ri, j)] = 0.0
        new = mode_at_rest(applied_torque(j, y, u, rf, ri), j, rf, ri, lc)
    else:
        new = SLIP_POS if k % 2 == 0 else SLIP_NEG
    if with_var:
        rhs(y, modes, rf, ri, lc, u, method, width, np.bool_(False), f_minus)
    modes[j] = new
    if with_var:
        rhs(y, modes, rf, ri, lc, u, method, width, np.bool_(False), f_plus)
        modes[j] = old
        dg_du = guard_gradient(k, y, u, modes, rf, ri, grad)
        modes[j] = new
        den = 0.0
        for i in range(nx):
            den += grad[i] * f_minus[i]
        base = n_state(ri)
        for col in range(nx + 1):
            gx = 0.0
            for i in range(nx):
                gx += grad[i] * y[base + i * (nx + 1) + col]
            if col == nx:
                gx += dg_du
            if den != 0.0 and math.isfinite(den):
                dt_dz = -gx / den
            else:
                dt_dz = math.nan  # grazing: the flow is not differentiable here
            for i in range(nx):
                y[base + i * (nx + 1) + col] += (f_minus[i] - f_plus[i]) * dt_dz
        if new == STICK:
            row = omega_index(ri, j)
            for col in range(nx + 1):
                y[base + row * (nx + 1) + col] = 0.0
    return j


@inlined
def _inferred_mode(given, omega, t_applied, j, rf, ri, lc):
    """A given mode, or (given == INFER_MODE) slip in the direction of omega, or the rest
    rule."""
    if given != INFER_MODE:
        return given
    if omega != 0.0:
        return SLIP_POS if omega > 0.0 else SLIP_NEG
    return mode_at_rest(t_applied, j, rf, ri, lc)


@leaf
def initial_modes(y, u, modes0, rf, ri, lc, modes):
    """Modes at the start into ``modes``: given ones, or inferred (``INFER_MODE``) from the
    velocities and the stick rule. Inertias without friction (and a kinematic top) slip."""
    for j in range(ri[0]):
        kind, _ = law_of(ri, j)
        omega = y[omega_index(ri, j)]
        if j == 0 and is_controlled(ri):
            given = modes0[0]
            if given == CLIP_HIGH or given == CLIP_LOW or given == SLIP_POS:
                modes[0] = given
            else:  # inferred (slip- or INFER_MODE count as free: the top has no friction)
                modes[0] = clip_mode(y, u, rf, ri)
            continue
        if kind == NO_FRICTION or (j == 0 and ri[1] != 0):
            modes[j] = SLIP_POS if omega >= 0.0 else SLIP_NEG
            continue
        modes[j] = _inferred_mode(modes0[j], omega, applied_torque(j, y, u, rf, ri), j, rf,
                                  ri, lc)


@leaf
def zero_stuck_rows(y, modes, ri, with_var):
    """Hold a stuck inertia's velocity (and its sensitivity row) at exactly zero."""
    n = ri[0]
    nx = n_free(ri)
    base = n_state(ri)
    for j in range(n):
        if modes[j] == STICK and ri[2 + j] != NO_FRICTION:
            row = omega_index(ri, j)
            y[row] = 0.0
            if with_var:
                for col in range(nx + 1):
                    y[base + row * (nx + 1) + col] = 0.0


@leaf
def release_on_input_jump(y, modes, rf, ri, lc, u, changed):
    """Modes after a jump of the input to u: a stuck element whose applied torque now leaves
    its static interval breaks free at once (a time event), and a controlled top's clip mode
    follows the jump of its demand. ``changed[j]`` is set to the old mode of every element
    that changed (else to ``INFER_MODE``)."""
    for j in range(ri[0]):
        changed[j] = INFER_MODE
        if j == 0 and is_controlled(ri):
            new = clip_mode(y, u, rf, ri)
            if new != modes[0]:
                changed[0] = modes[0]
                modes[0] = new
            continue
        if modes[j] == STICK and ri[2 + j] != NO_FRICTION:
            new = mode_at_rest(applied_torque(j, y, u, rf, ri), j, rf, ri, lc)
            if new != STICK:
                changed[j] = STICK
                modes[j] = new


@leaf
def set_kinematic_top(y, ri, u, with_var):
    """A speed drive's top follows the input: omega_0 = u, its sensitivity to the input 1."""
    if ri[1] == 0:
        return
    n = ri[0]
    nx = n_free(ri)
    w0 = n - 1
    y[w0] = u
    if with_var:
        base = n_state(ri)
        for col in range(nx + 1):
            y[base + w0 * (nx + 1) + col] = 1.0 if col == nx else 0.0
