"""The compiled hybrid integrator: Dormand-Prince 5(4) with exact stick/slip events.

Integration method
------------------
Explicit Runge-Kutta pair of Dormand & Prince (1980), order 5 with an embedded order-4 error
estimate, FSAL, and the order-4 continuous extension of Shampine (1986) as given by Hairer,
Norsett & Wanner, *Solving ODEs I*, sec. II.6 (code DOPRI5). Step-size control on the four
states with the RMS norm of ``e_i / (atol + rtol max(|y_i|, |y_new_i|))``.

Events (``method == EVENT``)
----------------------------
Each disc's mode has guard functions (:func:`~stickslip._compiled.model.guard_value`); a mode
ends when a guard turns negative. After an accepted step in which a guard changed sign, the
crossing is bracketed on the dense output and located by the Illinois method; then the step is
*recomputed* from its start with the step length that ends on the event, refined by Newton's
method on that length until the guard vanishes to rounding error. The event state is therefore
a genuine Runge-Kutta step end, not an interpolated value, and the event time is located to
near machine precision. The transition rule then picks the new mode (stick if the static
interval can hold the applied torque, else slip in the direction of that torque).

A guard that is exactly zero at the start of a mode (a disc just released from stick has zero
velocity) is not an event; if it is negative at the end of the first step, the crossing is
sought after the first positive dense-output sample, and a mode whose guard is never positive
ends at once (zero duration). More than ``_MAX_ZENO`` zero-duration events in a row stop the
integration with status ``CHATTERING`` rather than hanging.

Sensitivities (``with_var``)
----------------------------
The variational equations are integrated with the same stages (so they are the exact
derivative of the numerical flow for the chosen steps). At every event the sensitivity matrix
jumps by the saltation rule ``X+ = X- + (f- - f+) dt*/dz`` with
``dt*/dz = -(grad g . X-_z + dg/dz) / (grad g . f-)``; entering stick zeroes the stuck disc's
velocity row (the reduced dynamics), which is why a Floquet multiplier can be exactly zero.

Inputs are piecewise constant (zero-order hold): every change of u is a time breakpoint that
no step crosses. :func:`input_at` is the only place the input is read, so that a
pure-Python copy of :func:`integrate` can read an arbitrary callable instead
(see :mod:`stickslip._compiled.python_mode`).
"""

from __future__ import annotations

import math

import numpy as np

from . import inlined, kernel, leaf
from .model import (
    EVENT,
    N_STATE,
    N_VAR,
    STICK,
    applied_torques,
    guard_gradient,
    guard_value,
    guard_values,
    mode_at_rest,
    rhs,
    rhs_inlined,
)

# status codes
OK = 0
MAX_STEPS = 1
STEP_TOO_SMALL = 2
NONFINITE = 3
CHATTERING = 4

# counter indices
C_STEPS = 0
C_REJECTED = 1
C_RHS = 2
C_EVENTS = 3
C_EVENT_ITER = 4
C_ZERO_DURATION = 5
N_COUNTERS = 6

_MAX_ZENO = 50
_SAFETY = 0.9
_FAC_MIN = 0.2
_FAC_MAX = 10.0

# Dormand-Prince 5(4) tableau
_C2, _C3, _C4, _C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
_A21 = 1.0 / 5.0
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0
_A64, _A65 = 49.0 / 176.0, -5103.0 / 18656.0
_A71, _A73, _A74 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0
_A75, _A76 = -2187.0 / 6784.0, 11.0 / 84.0
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [_A21, 0.0, 0.0, 0.0, 0.0, 0.0],
    [_A31, _A32, 0.0, 0.0, 0.0, 0.0],
    [_A41, _A42, _A43, 0.0, 0.0, 0.0],
    [_A51, _A52, _A53, _A54, 0.0, 0.0],
    [_A61, _A62, _A63, _A64, _A65, 0.0],
    [_A71, 0.0, _A73, _A74, _A75, _A76],
])
# error coefficients b5 - b4
_E1, _E3, _E4 = 71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0
_E5, _E6, _E7 = -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0
_E = np.array([_E1, 0.0, _E3, _E4, _E5, _E6, _E7])
# dense output (Shampine 1986, in Hairer's DOPRI5 form)
_D1 = -12715105075.0 / 11282082432.0
_D3 = 87487479700.0 / 32700410799.0
_D4 = -10690763975.0 / 1880347072.0
_D5 = 701980252875.0 / 199316789632.0
_D6 = -1453857185.0 / 822651844.0
_D7 = 69997945.0 / 29380423.0


@inlined
def input_at(t, u_times, u_values, segment):
    """Input voltage [V] at time t [s], known to lie in zero-order-hold segment ``segment``."""
    return u_values[segment]


@leaf
def dp5_step(y, h, K, u_stage, n, mode_u, mode_l, sysp, ku, cu, kl, cl, method, width, with_var,
             rtol, atol, y_new, y_tmp):
    """One Dormand-Prince step of length h from y (``K[0] = f(y)`` on entry).

    Fills ``K[1:7]`` (``K[6] = f(y_new)``, first-same-as-last) and ``y_new``; returns the
    RMS error norm of the four states (<= 1 means acceptable).
    """
    for s in range(1, 7):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            y_tmp[i] = y[i] + h * acc
        # one call site, so the inlined vector field is compiled once
        rhs_inlined(y_tmp, mode_u, mode_l, sysp, ku, cu, kl, cl, u_stage[s], method, width,
                    with_var, K[s])
    for i in range(n):
        y_new[i] = y_tmp[i]  # the last stage is evaluated at the 5th-order solution (FSAL)
    acc = 0.0
    for i in range(N_STATE):
        e = 0.0
        for j in range(7):
            e += _E[j] * K[j, i]
        scale = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        acc += (h * e / scale) ** 2
    return math.sqrt(acc / N_STATE)


@leaf
def dense_coefficients(y, y_new, K, h, n, rc):
    """Coefficients ``rc`` (5 x n) of the order-4 continuous extension of the last step."""
    for i in range(n):
        dy = y_new[i] - y[i]
        bspl = h * K[0, i] - dy
        rc[0, i] = y[i]
        rc[1, i] = dy
        rc[2, i] = bspl
        rc[3, i] = dy - h * K[6, i] - bspl
        rc[4, i] = h * (_D1 * K[0, i] + _D3 * K[2, i] + _D4 * K[3, i] + _D5 * K[4, i]
                        + _D6 * K[5, i] + _D7 * K[6, i])


@leaf
def dense_eval(rc, theta, n, out):
    """Dense output at fraction ``theta`` in [0, 1] of the step into ``out[:n]``."""
    t1 = 1.0 - theta
    for i in range(n):
        out[i] = rc[0, i] + theta * (rc[1, i] + t1 * (rc[2, i] + theta * (rc[3, i]
                                                                         + t1 * rc[4, i])))


@leaf
def dense_component(rc, theta, i):
    """Dense output of component i at fraction theta, and its derivative d/dtheta."""
    t1 = 1.0 - theta
    r = rc[3, i] + t1 * rc[4, i]
    q = rc[2, i] + theta * r
    p = rc[1, i] + t1 * q
    dq = r - theta * rc[4, i]
    dp = -q + t1 * dq
    return rc[0, i] + theta * p, p + theta * dp


@leaf
def _locate_extremum(rc, i):
    """Fraction in [0, 1] where d(component i)/dtheta vanishes (it changes sign in the step),
    by the Illinois method; returns (theta, value)."""
    a = 0.0
    b = 1.0
    fa = dense_component(rc, a, i)[1]
    fb = dense_component(rc, b, i)[1]
    if fa == 0.0:
        return a, dense_component(rc, a, i)[0]
    if fb == 0.0 or fa * fb > 0.0:
        return b, dense_component(rc, b, i)[0]
    side = 0
    for _ in range(200):
        if b - a <= 4e-16:
            break
        c = (a * fb - b * fa) / (fb - fa)
        if not (a < c < b):
            c = 0.5 * (a + b)
        fc = dense_component(rc, c, i)[1]
        if fc * fa > 0.0:
            a = c
            fa = fc
            if side == 1:
                fb *= 0.5
            side = 1
        elif fc * fb > 0.0:
            b = c
            fb = fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a = c
            b = c
            break
    theta = 0.5 * (a + b)
    return theta, dense_component(rc, theta, i)[0]


@kernel
def _record_extrema(t, h, y, y_new, K, n, rc, mode_u, mode_l, ex_t, ex_v, ex_info, n_ex):
    """Append the local extrema of omega_u and omega_l inside the step [t, t + h].

    An extremum of a slipping disc's velocity is where its acceleration (K[0] at the start,
    K[6] at the end of the step) changes sign; it is located on the dense output. Rows of
    ``ex_info`` are ``(disc, +1 max / -1 min)``. Returns the (possibly grown) arrays and count.
    """
    have_rc = False
    for disc in range(2):
        if (mode_u if disc == 0 else mode_l) == STICK:
            continue
        a0 = K[0, 1 + disc]
        a1 = K[6, 1 + disc]
        kind = 0
        if a0 > 0.0 and a1 <= 0.0:
            kind = 1
        elif a0 < 0.0 and a1 >= 0.0:
            kind = -1
        if kind == 0:
            continue
        if not have_rc:
            dense_coefficients(y, y_new, K, h, n, rc)
            have_rc = True
        theta, value = _locate_extremum(rc, 1 + disc)
        if n_ex == ex_t.shape[0]:
            grown_t = np.empty(2 * n_ex)
            grown_v = np.empty(2 * n_ex)
            grown_i = np.empty((2 * n_ex, 2), dtype=np.int8)
            grown_t[:n_ex] = ex_t[:n_ex]
            grown_v[:n_ex] = ex_v[:n_ex]
            grown_i[:n_ex] = ex_info[:n_ex]
            ex_t = grown_t
            ex_v = grown_v
            ex_info = grown_i
        ex_t[n_ex] = t + theta * h
        ex_v[n_ex] = value
        ex_info[n_ex, 0] = disc
        ex_info[n_ex, 1] = kind
        n_ex += 1
    return ex_t, ex_v, ex_info, n_ex


@leaf
def _guard_on_dense(k, rc, theta, t, h, mode_u, mode_l, sysp, ku, cu, kl, cl, u_times, u_values,
                    segment, tmp):
    dense_eval(rc, theta, N_STATE, tmp)
    u = input_at(t + theta * h, u_times, u_values, segment)
    return guard_value(k, tmp, mode_u, mode_l, sysp, ku, cu, kl, cl, u)


@leaf
def _locate_on_dense(k, g_start, g_end, rc, t, h, mode_u, mode_l, sysp, ku, cu, kl, cl, u_times,
                     u_values, segment, tmp, b_end):
    """Fraction of the step at which guard k first crosses zero, searched in [0, b_end]
    where the guard is ``g_end`` < 0 at ``b_end``."""
    a = 0.0
    ga = g_start
    b = b_end
    gb = g_end
    if not g_start > 0.0:
        # the mode started on its guard: look for the first positive excursion
        found = False
        n_samples = 16
        for j in range(1, n_samples):
            theta = j / n_samples
            g = _guard_on_dense(k, rc, theta, t, h, mode_u, mode_l, sysp, ku, cu, kl, cl,
                                u_times, u_values, segment, tmp)
            if not found:
                if g > 0.0:
                    found = True
                    a = theta
                    ga = g
            elif g < 0.0:
                b = theta
                gb = g
                break
            else:
                a = theta
                ga = g
        if not found:
            return 0.0
    # Illinois method on [a, b] with ga > 0 > gb
    side = 0
    for _ in range(200):
        if b - a <= 4e-16:
            break
        c = (a * gb - b * ga) / (gb - ga)
        if not (a < c < b):
            c = 0.5 * (a + b)
        gc = _guard_on_dense(k, rc, c, t, h, mode_u, mode_l, sysp, ku, cu, kl, cl, u_times,
                             u_values, segment, tmp)
        if gc > 0.0:
            a = c
            ga = gc
            if side == 1:
                gb *= 0.5
            side = 1
        elif gc < 0.0:
            b = c
            gb = gc
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            return c
    return b


@leaf
def _guard_rate_on_dense(rc, theta, grad):
    """d/dtheta of a guard that is linear in the state with gradient ``grad``."""
    rate = 0.0
    for i in range(3):
        rate += grad[i] * dense_component(rc, theta, i)[1]
    return rate


@leaf
def _hidden_minimum(rc, grad):
    """Fraction where a linear guard, decreasing at the step start and increasing at its end,
    has its minimum on the dense output (Illinois method on its rate)."""
    a = 0.0
    b = 1.0
    fa = _guard_rate_on_dense(rc, a, grad)
    fb = _guard_rate_on_dense(rc, b, grad)
    side = 0
    for _ in range(200):
        if b - a <= 4e-16:
            break
        c = (a * fb - b * fa) / (fb - fa)
        if not (a < c < b):
            c = 0.5 * (a + b)
        fc = _guard_rate_on_dense(rc, c, grad)
        if fc < 0.0:
            a = c
            fa = fc
            if side == 1:
                fb *= 0.5
            side = 1
        elif fc > 0.0:
            b = c
            fb = fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            return c
    return 0.5 * (a + b)


@leaf
def _dips(k, g_start, K, mode_u, mode_l, sysp, grad):
    """True if guard k is positive at the step start, decreasing there and increasing at the
    end: its minimum lies inside the step (a cheap test before any dense output)."""
    guard_gradient(k, mode_u, mode_l, sysp, grad)
    rate_start = grad[0] * K[0, 0] + grad[1] * K[0, 1] + grad[2] * K[0, 2]
    rate_end = grad[0] * K[6, 0] + grad[1] * K[6, 1] + grad[2] * K[6, 2]
    return g_start > 0.0 and rate_start < 0.0 and rate_end > 0.0


@leaf
def _hidden_crossing(k, rc, t, h, mode_u, mode_l, sysp, ku, cu, kl, cl, u_times, u_values,
                     segment, grad, tmp):
    """A crossing of guard k hidden inside a step whose ends are both non-negative.

    A trajectory that dips below a guard and comes back within one step (typical near a
    grazing, where the orbit touches omega_l = 0) has the guard decreasing at the step start
    and increasing at its end (:func:`_dips`, which also fills ``grad``). The guard's minimum
    is located on the dense output; if it is negative, its fraction is returned (a bracket
    end for the root), else -1.0.
    """
    theta = _hidden_minimum(rc, grad)
    g_min = _guard_on_dense(k, rc, theta, t, h, mode_u, mode_l, sysp, ku, cu, kl, cl, u_times,
                            u_values, segment, tmp)
    return theta if g_min < 0.0 else -1.0


@kernel
def _apply_transition(k, y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, method, width, with_var,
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
        new = 1 if k % 2 == 0 else -1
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


@kernel
def _initial_step(y, f, h_max, rtol, atol, n, mode_u, mode_l, sysp, ku, cu, kl, cl, u, method,
                  width, with_var, y_tmp, f_tmp):
    """Starting step size (Hairer, Norsett & Wanner, sec. II.4)."""
    d0 = 0.0
    d1 = 0.0
    for i in range(N_STATE):
        scale = atol + rtol * abs(y[i])
        d0 += (y[i] / scale) ** 2
        d1 += (f[i] / scale) ** 2
    d0 = math.sqrt(d0 / N_STATE)
    d1 = math.sqrt(d1 / N_STATE)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, h_max)
    for i in range(n):
        y_tmp[i] = y[i] + h0 * f[i]
    rhs(y_tmp, mode_u, mode_l, sysp, ku, cu, kl, cl, u, method, width, with_var, f_tmp)
    d2 = 0.0
    for i in range(N_STATE):
        scale = atol + rtol * abs(y[i])
        d2 += ((f_tmp[i] - f[i]) / scale) ** 2
    d2 = math.sqrt(d2 / N_STATE) / h0
    if max(d1, d2) <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.2
    return min(100.0 * h0, h1, h_max)


@leaf
def _stage_inputs(t, h, u_times, u_values, segment, u_stage):
    """Input at the seven stage times of a step of length h from t (stage 7 = end)."""
    u_stage[0] = input_at(t, u_times, u_values, segment)
    u_stage[1] = input_at(t + _C2 * h, u_times, u_values, segment)
    u_stage[2] = input_at(t + _C3 * h, u_times, u_values, segment)
    u_stage[3] = input_at(t + _C4 * h, u_times, u_values, segment)
    u_stage[4] = input_at(t + _C5 * h, u_times, u_values, segment)
    u_stage[5] = input_at(t + h, u_times, u_values, segment)
    u_stage[6] = u_stage[5]


@kernel
def _push_event(ev_t, ev_info, n_ev, t, disc, mode_from, mode_to):
    """Append an event, growing the arrays by doubling; returns (ev_t, ev_info, n_ev)."""
    if n_ev == ev_t.shape[0]:
        grown_t = np.empty(2 * n_ev)
        grown_info = np.empty((2 * n_ev, 3), dtype=np.int8)
        grown_t[:n_ev] = ev_t[:n_ev]
        grown_info[:n_ev] = ev_info[:n_ev]
        ev_t = grown_t
        ev_info = grown_info
    ev_t[n_ev] = t
    ev_info[n_ev, 0] = disc
    ev_info[n_ev, 1] = mode_from
    ev_info[n_ev, 2] = mode_to
    return ev_t, ev_info, n_ev + 1


@leaf
def _write_outputs(t_out, i_out, t, t_stop, h, y, y_new, K, n, rc, mode_u, mode_l, y_out,
                   modes_out, tmp):
    """Dense output of the step [t, t + h] at every output time up to t_stop; new i_out."""
    n_total = t_out.shape[0]
    if i_out >= n_total or t_out[i_out] > t_stop:
        return i_out
    dense_coefficients(y, y_new, K, h, n, rc)
    while i_out < n_total and t_out[i_out] <= t_stop:
        dense_eval(rc, (t_out[i_out] - t) / h, N_STATE, tmp)
        for i in range(N_STATE):
            y_out[i_out, i] = tmp[i]
        modes_out[i_out, 0] = mode_u
        modes_out[i_out, 1] = mode_l
        i_out += 1
    return i_out


@kernel
def _event_step(k, t, y, h_full, theta, K, u_stage, n, mode_u, mode_l, sysp, ku, cu, kl, cl,
                u_times, u_values, segment, method, width, with_var, rtol, atol, y_new, y_tmp,
                grad, counters):
    """Recompute the step from (t, y) so that it ends where guard k vanishes.

    Starts from the dense-output estimate ``theta * h_full`` and applies Newton's method to
    the step length, each iterate a full Runge-Kutta step, until the guard is zero to
    rounding. Returns the step length (``y_new``, ``K`` and ``u_stage`` belong to it).
    """
    h_e = theta * h_full
    if h_e == 0.0:
        for i in range(n):
            y_new[i] = y[i]
        u_stage[6] = input_at(t, u_times, u_values, segment)
        return 0.0
    for _ in range(8):
        _stage_inputs(t, h_e, u_times, u_values, segment, u_stage)
        dp5_step(y, h_e, K, u_stage, n, mode_u, mode_l, sysp, ku, cu, kl, cl, method, width,
                 with_var, rtol, atol, y_new, y_tmp)
        counters[C_RHS] += 6
        counters[C_EVENT_ITER] += 1
        g = guard_value(k, y_new, mode_u, mode_l, sysp, ku, cu, kl, cl, u_stage[6])
        guard_gradient(k, mode_u, mode_l, sysp, grad)
        dg_dt = grad[0] * K[6, 0] + grad[1] * K[6, 1] + grad[2] * K[6, 2]
        if g == 0.0 or dg_dt == 0.0 or not math.isfinite(dg_dt):
            break
        h_next = min(max(h_e - g / dg_dt, 0.0), h_full)
        if abs(h_next - h_e) <= 1e-15 * h_full:
            break
        h_e = h_next
    return h_e


@inlined
def _inferred_mode(given, omega, t_applied, kind, coef):
    """A given mode, or (given == 2) slip in the direction of omega, or the rest rule."""
    if given != 2:
        return given
    if omega != 0.0:
        return 1 if omega > 0.0 else -1
    return mode_at_rest(t_applied, kind, coef)


@kernel
def _initial_modes(y, u, mode0_u, mode0_l, sysp, ku, cu, kl, cl):
    """Modes at the start: given ones, or inferred (2) from the velocities and stick rule."""
    t_u, t_l = applied_torques(sysp, y[0], u)
    return (_inferred_mode(mode0_u, y[1], t_u, ku, cu),
            _inferred_mode(mode0_l, y[2], t_l, kl, cl))


@kernel
def _zero_stuck_rows(y, mode_u, mode_l, with_var):
    """Hold a stuck disc's velocity (and its sensitivity row) at exactly zero."""
    for disc in range(2):
        if (mode_u if disc == 0 else mode_l) == STICK:
            y[1 + disc] = 0.0
            if with_var:
                for j in range(4):
                    y[4 + 4 * (1 + disc) + j] = 0.0


@kernel
def integrate(y0, t0, t_end, mode0_u, mode0_l, sysp, ku, cu, kl, cl, u_times, u_values, t_out,
              rtol, atol, h_max, max_steps, method, width, with_var, record_extrema):
    """Integrate the drill-string model from ``(t0, y0)`` to ``t_end``.

    Parameters
    ----------
    y0 : array (4,)
        alpha [rad], omega_u, omega_l [rad/s], theta_u [rad] at t0.
    t0, t_end : float
        Time interval [s].
    mode0_u, mode0_l : int
        Initial modes (+1, -1, 0), or 2 to infer them from y0 and the static intervals.
    sysp, ku, cu, kl, cl
        System constants and friction laws (see :mod:`stickslip._compiled.model`).
    u_times, u_values : arrays
        Zero-order-hold input: u = u_values[k] on [u_times[k], u_times[k+1]) [s, V];
        ``u_times[0] <= t0``.
    t_out : array
        Sorted output times in [t0, t_end] [s].
    rtol, atol, h_max : float
        Tolerances and largest step [s].
    max_steps : int
        Step limit (accepted + rejected).
    method : int
        EVENT, SWITCH or SMOOTH; ``width`` [rad/s] for the latter two.
    with_var : bool
        Also integrate the 3 x 4 sensitivity matrix (EVENT and SMOOTH only).
    record_extrema : bool
        Record the local extrema of omega_u and omega_l (time, value, disc, max/min).

    Returns
    -------
    status, t, y, mode_u, mode_l, y_out, modes_out, n_out, ev_t, ev_info, n_ev, counters,
    ex_t, ex_v, ex_info
        ``y`` is the final state (with sensitivities), ``y_out`` the states at ``t_out[:n_out]``
        (4 columns), ``ev_info`` rows ``(disc, from, to)``, ``ex_info`` rows
        ``(disc, +1 max / -1 min)``.
    """
    n = N_STATE + (N_VAR if with_var else 0)
    y = np.zeros(n)
    y[:N_STATE] = y0[:N_STATE]
    if with_var:
        for i in range(3):
            y[4 + 4 * i + i] = 1.0
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    n_out_total = t_out.shape[0]
    y_out = np.empty((n_out_total, N_STATE))
    modes_out = np.empty((n_out_total, 2), dtype=np.int8)
    ev_t = np.empty(64)
    ev_info = np.empty((64, 3), dtype=np.int8)
    n_ev = 0
    ex_t = np.empty(64)
    ex_v = np.empty(64)
    ex_info = np.empty((64, 2), dtype=np.int8)
    n_ex = 0

    K = np.empty((7, n))
    y_new = np.empty(n)
    y_tmp = np.empty(n)
    rc = np.empty((5, n))
    tmp4 = np.empty(N_STATE)
    f_minus = np.empty(N_STATE)
    f_plus = np.empty(N_STATE)
    grad = np.empty(3)
    u_stage = np.empty(7)
    g_start = np.empty(4)
    g_end = np.empty(4)

    t = t0
    segment = 0
    n_seg = u_times.shape[0]
    while segment + 1 < n_seg and u_times[segment + 1] <= t:
        segment += 1
    u = input_at(t, u_times, u_values, segment)

    mode_u = 1
    mode_l = 1
    if method == EVENT:
        mode_u, mode_l = _initial_modes(y, u, mode0_u, mode0_l, sysp, ku, cu, kl, cl)
        _zero_stuck_rows(y, mode_u, mode_l, with_var)

    i_out = 0
    while i_out < n_out_total and t_out[i_out] <= t:
        y_out[i_out, :] = y[:N_STATE]
        modes_out[i_out, 0] = mode_u
        modes_out[i_out, 1] = mode_l
        i_out += 1

    rhs(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, method, width, with_var, K[0])
    h = _initial_step(y, K[0], h_max, rtol, atol, n, mode_u, mode_l, sysp, ku, cu, kl, cl, u,
                      method, width, with_var, y_tmp, y_new)
    counters[C_RHS] += 2
    if method == EVENT:
        guard_values(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, g_start)

    status = OK
    zeno = 0
    while t < t_end:
        if counters[C_STEPS] + counters[C_REJECTED] >= max_steps:
            status = MAX_STEPS
            break
        t_break = t_end
        if segment + 1 < n_seg and u_times[segment + 1] < t_break:
            t_break = u_times[segment + 1]
        h = min(h, h_max)
        h_wanted = h
        to_break = t + h >= t_break - 1e-12 * max(1.0, abs(t_break))
        if to_break:
            h = t_break - t
        h_min = 1e-14 * max(1.0, abs(t))
        if h < h_min and not to_break:
            status = STEP_TOO_SMALL
            break
        _stage_inputs(t, h, u_times, u_values, segment, u_stage)
        err = dp5_step(y, h, K, u_stage, n, mode_u, mode_l, sysp, ku, cu, kl, cl, method, width,
                       with_var, rtol, atol, y_new, y_tmp)
        counters[C_RHS] += 6
        if not math.isfinite(err):
            counters[C_REJECTED] += 1
            h *= 0.25
            if h < h_min:
                status = NONFINITE
                break
            continue
        if err > 1.0:
            counters[C_REJECTED] += 1
            h *= max(_FAC_MIN, _SAFETY * err ** -0.2)
            continue
        counters[C_STEPS] += 1
        t_new = t_break if to_break else t + h

        # ---- event detection: the earliest guard crossing in the step ----------------------
        k_event = -1
        theta_event = 2.0
        if method == EVENT:
            guard_values(y_new, mode_u, mode_l, sysp, ku, cu, kl, cl, u_stage[6], g_end)
            have_rc = False
            for k in range(4):
                if g_end[k] < 0.0:
                    if not have_rc:
                        dense_coefficients(y, y_new, K, h, n, rc)
                        have_rc = True
                    theta = _locate_on_dense(k, g_start[k], g_end[k], rc, t, h, mode_u, mode_l,
                                             sysp, ku, cu, kl, cl, u_times, u_values, segment,
                                             tmp4, 1.0)
                elif g_end[k] < math.inf and _dips(k, g_start[k], K, mode_u, mode_l, sysp,
                                                   grad):
                    if not have_rc:
                        dense_coefficients(y, y_new, K, h, n, rc)
                        have_rc = True
                    b_end = _hidden_crossing(k, rc, t, h, mode_u, mode_l, sysp, ku, cu, kl, cl,
                                             u_times, u_values, segment, grad, tmp4)
                    if b_end < 0.0:
                        continue
                    g_b = _guard_on_dense(k, rc, b_end, t, h, mode_u, mode_l, sysp, ku, cu, kl,
                                          cl, u_times, u_values, segment, tmp4)
                    theta = _locate_on_dense(k, g_start[k], g_b, rc, t, h, mode_u, mode_l,
                                             sysp, ku, cu, kl, cl, u_times, u_values, segment,
                                             tmp4, b_end)
                else:
                    continue
                if theta < theta_event:
                    theta_event = theta
                    k_event = k

        if k_event >= 0:
            h_e = _event_step(k_event, t, y, h, theta_event, K, u_stage, n, mode_u, mode_l, sysp,
                              ku, cu, kl, cl, u_times, u_values, segment, method, width, with_var,
                              rtol, atol, y_new, y_tmp, grad, counters)
            t_e = t + h_e
            if h_e > 0.0:
                i_out = _write_outputs(t_out, i_out, t, t_e, h_e, y, y_new, K, n, rc, mode_u,
                                       mode_l, y_out, modes_out, tmp4)
                if record_extrema:
                    ex_t, ex_v, ex_info, n_ex = _record_extrema(t, h_e, y, y_new, K, n, rc,
                                                                mode_u, mode_l, ex_t, ex_v,
                                                                ex_info, n_ex)
            y[:] = y_new
            u = u_stage[6]
            old_u = mode_u
            old_l = mode_l
            mode_u, mode_l = _apply_transition(k_event, y, mode_u, mode_l, sysp, ku, cu, kl, cl,
                                               u, method, width, with_var, f_minus, f_plus, grad)
            if with_var:
                counters[C_RHS] += 2
            if h_e == 0.0:
                zeno += 1
                counters[C_ZERO_DURATION] += 1
            else:
                zeno = 0
            t = t_e
            disc = k_event // 2
            if mode_u != old_u or mode_l != old_l:
                ev_t, ev_info, n_ev = _push_event(ev_t, ev_info, n_ev, t_e, disc,
                                                  old_u if disc == 0 else old_l,
                                                  mode_u if disc == 0 else mode_l)
                counters[C_EVENTS] += 1
            if zeno > _MAX_ZENO:
                status = CHATTERING
                break
            rhs(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, method, width, with_var, K[0])
            counters[C_RHS] += 1
            guard_values(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, g_start)
            # the vector field changed: choose the next step afresh rather than reusing h
            h = _initial_step(y, K[0], min(h_wanted, h_max), rtol, atol, n, mode_u, mode_l,
                              sysp, ku, cu, kl, cl, u, method, width, with_var, y_tmp, y_new)
            counters[C_RHS] += 1
            continue

        # ---- accepted step without event ---------------------------------------------------
        i_out = _write_outputs(t_out, i_out, t, t_new, h, y, y_new, K, n, rc, mode_u, mode_l,
                               y_out, modes_out, tmp4)
        if record_extrema:
            ex_t, ex_v, ex_info, n_ex = _record_extrema(t, h, y, y_new, K, n, rc, mode_u, mode_l,
                                                        ex_t, ex_v, ex_info, n_ex)
        y[:] = y_new
        K[0, :] = K[6, :]
        t = t_new
        u = u_stage[6]
        zeno = 0
        if method == EVENT:
            g_start[:] = g_end
        fac = _FAC_MAX if err == 0.0 else min(_FAC_MAX, max(_FAC_MIN, _SAFETY * err ** -0.2))
        h_next = h * fac
        if to_break and t < t_end:
            h_next = max(h_next, h_wanted)
            segment += 1
            u = input_at(t, u_times, u_values, segment)
            if method == EVENT:
                # a jump of the input may break a stuck disc free at once (a time event)
                t_u, t_l = applied_torques(sysp, y[0], u)
                if mode_u == STICK and mode_at_rest(t_u, ku, cu) != STICK:
                    mode_u = mode_at_rest(t_u, ku, cu)
                    ev_t, ev_info, n_ev = _push_event(ev_t, ev_info, n_ev, t, 0, STICK, mode_u)
                    counters[C_EVENTS] += 1
                if mode_l == STICK and mode_at_rest(t_l, kl, cl) != STICK:
                    mode_l = mode_at_rest(t_l, kl, cl)
                    ev_t, ev_info, n_ev = _push_event(ev_t, ev_info, n_ev, t, 1, STICK, mode_l)
                    counters[C_EVENTS] += 1
                guard_values(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, g_start)
            rhs(y, mode_u, mode_l, sysp, ku, cu, kl, cl, u, method, width, with_var, K[0])
            counters[C_RHS] += 1
        h = h_next

    return (status, t, y, mode_u, mode_l, y_out, modes_out, i_out, ev_t[:n_ev].copy(),
            ev_info[:n_ev].copy(), n_ev, counters, ex_t[:n_ex].copy(), ex_v[:n_ex].copy(),
            ex_info[:n_ex].copy())
