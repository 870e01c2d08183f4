"""Locating events and extrema inside an accepted step, on its dense output.

A guard that changed sign in a step is bracketed on the dense output and located by the
Illinois method (a regula falsi that halves the stale end's value, superlinear and safe);
:func:`event_step` then recomputes the step from its start with the length that ends on the
event, refined by Newton's method on that length, so that an event state is a genuine
Runge-Kutta step end. Crossings hidden inside a step (the guard dips below zero and returns,
near a grazing) are found from the sign change of the guard's rate.
"""

from __future__ import annotations

import math

import numpy as np

from .._codes import C_EVENT_ITER, C_RHS
from . import inlined, leaf
from .inputs import input_at
from .model import guard_gradient, guard_rate, guard_value, n_free, n_state
from .rk import dense_component, dense_eval, end_row, rk_step, stage_inputs

_MAX_BRACKET_ITER = 200
_BRACKET_WIDTH = 4e-16
#: what :func:`earliest_crossing` returns for a step whose dense output it needs first
NEED_DENSE = -2


@inlined
def illinois_point(a, fa, b, fb):
    """The regula-falsi point of the bracket [a, b] (its midpoint if that leaves the open
    interval)."""
    c = (a * fb - b * fa) / (fb - fa)
    if not (a < c < b):
        c = 0.5 * (a + b)
    return c


@inlined
def illinois_update(a, fa, b, fb, c, fc, side):
    """Replace the end of the bracket [a, b] whose value has the sign of ``fc``; halve the
    other end's value if the same end was replaced last time (``side`` remembers it).

    Returns ``(a, fa, b, fb, side, hit)`` with ``hit`` True if ``fc`` is exactly zero.
    """
    if fc * fa > 0.0:
        if side == 1:
            fb *= 0.5
        return c, fc, b, fb, 1, False
    if fc * fb > 0.0:
        if side == -1:
            fa *= 0.5
        return a, fa, c, fc, -1, False
    return a, fa, b, fb, side, True


@leaf
def locate_extremum(pair, rc, i):
    """Fraction in [0, 1] where d(component i)/dtheta vanishes (it changes sign in the step),
    by the Illinois method; returns (theta, value)."""
    a = 0.0
    b = 1.0
    fa = dense_component(pair, rc, a, i)[1]
    fb = dense_component(pair, rc, b, i)[1]
    if fa == 0.0:
        return a, dense_component(pair, rc, a, i)[0]
    if fb == 0.0 or fa * fb > 0.0:
        return b, dense_component(pair, rc, b, i)[0]
    side = 0
    theta = -1.0
    for _ in range(_MAX_BRACKET_ITER):
        if b - a <= _BRACKET_WIDTH:
            break
        c = illinois_point(a, fa, b, fb)
        fc = dense_component(pair, rc, c, i)[1]
        a, fa, b, fb, side, hit = illinois_update(a, fa, b, fb, c, fc, side)
        if hit:
            theta = c
            break
    if theta < 0.0:
        theta = 0.5 * (a + b)
    return theta, dense_component(pair, rc, theta, i)[0]


@leaf
def guard_on_dense(pair, k, rc, theta, t, h, modes, rf, ri, lc, u_times, u_values,
                   segment, tmp):
    """Guard k on the dense output at fraction theta of the step [t, t + h]."""
    dense_eval(pair, rc, theta, n_state(ri), tmp)
    u = input_at(t + theta * h, u_times, u_values, segment)
    return guard_value(k, tmp, modes, rf, ri, lc, u)


@leaf
def locate_on_dense(pair, k, g_start, g_end, rc, t, h, modes, rf, ri, lc, u_times,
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
            g = guard_on_dense(pair, k, rc, theta, t, h, modes, rf, ri, lc,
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
    for _ in range(_MAX_BRACKET_ITER):
        if b - a <= _BRACKET_WIDTH:
            break
        c = illinois_point(a, ga, b, gb)
        gc = guard_on_dense(pair, k, rc, c, t, h, modes, rf, ri, lc, u_times,
                            u_values, segment, tmp)
        a, ga, b, gb, side, hit = illinois_update(a, ga, b, gb, c, gc, side)
        if hit:
            return c
    return b


@leaf
def _guard_rate_on_dense(pair, rc, theta, grad, nx):
    """d/dtheta of a guard that is linear in the state with gradient ``grad`` (nx entries)."""
    rate = 0.0
    for i in range(nx):
        if grad[i] != 0.0:
            rate += grad[i] * dense_component(pair, rc, theta, i)[1]
    return rate


@leaf
def _hidden_minimum(pair, rc, grad, nx):
    """Fraction where a linear guard, decreasing at the step start and increasing at its end,
    has its minimum on the dense output (Illinois method on its rate)."""
    a = 0.0
    b = 1.0
    fa = _guard_rate_on_dense(pair, rc, a, grad, nx)
    fb = _guard_rate_on_dense(pair, rc, b, grad, nx)
    side = 0
    for _ in range(_MAX_BRACKET_ITER):
        if b - a <= _BRACKET_WIDTH:
            break
        c = illinois_point(a, fa, b, fb)
        fc = _guard_rate_on_dense(pair, rc, c, grad, nx)
        a, fa, b, fb, side, hit = illinois_update(a, fa, b, fb, c, fc, side)
        if hit:
            return c
    return 0.5 * (a + b)


@leaf
def dips(pair, k, g_start, y, u, K, modes, rf, ri, grad):
    """True if guard k is positive at the step start, decreasing there and increasing at the
    end: its minimum lies inside the step (a cheap test before any dense output, O(1) per
    guard: :func:`~stickslip._compiled.model.guard_rate`). Fills ``grad`` with the guard's
    gradient when it dips (for :func:`hidden_crossing`)."""
    if not g_start > 0.0:
        return False
    if not (guard_rate(k, K, 0, y, u, modes, rf, ri, grad) < 0.0
            and guard_rate(k, K, end_row(pair), y, u, modes, rf, ri, grad) > 0.0):
        return False
    guard_gradient(k, y, u, modes, rf, ri, grad)
    return True


@leaf
def hidden_crossing(pair, k, rc, t, h, modes, rf, ri, lc, u_times, u_values,
                    segment, grad, tmp):
    """A crossing of guard k hidden inside a step whose ends are both non-negative.

    A trajectory that dips below a guard and comes back within one step (typical near a
    grazing, where the orbit touches omega_l = 0) has the guard decreasing at the step start
    and increasing at its end (:func:`dips`, which also fills ``grad``). The guard's minimum
    is located on the dense output; if it is negative, its fraction is returned (a bracket
    end for the root), else -1.0.
    """
    theta = _hidden_minimum(pair, rc, grad, n_free(ri))
    g_min = guard_on_dense(pair, k, rc, theta, t, h, modes, rf, ri, lc, u_times,
                           u_values, segment, tmp)
    return theta if g_min < 0.0 else -1.0


@leaf
def earliest_crossing(pair, t, h, y, K, rc, tmp, grad, u, modes, rf, ri, lc, u_times,
                      u_values, segment, g_start, g_end, dense):
    """The earliest guard crossing in the accepted step [t, t + h]: ``(k, theta)``, the guard
    and the fraction of the step, or ``(-1, 2.0)`` if none; ``(NEED_DENSE, 2.0)`` when a
    crossing must be looked for on the dense output and ``dense`` says that ``rc`` does not
    hold it yet (the caller fills it and asks again).

    A guard negative at the step end (``g_end``) crossed; one non-negative at both ends may
    have dipped below zero inside (:func:`dips`, :func:`hidden_crossing`), unless its
    ``g_end`` is ``inf`` (no dip test: a guard the caller found not to cross).
    """
    k_event = np.int64(-1)
    theta_event = 2.0
    for k in range(g_end.shape[0]):
        if g_end[k] < 0.0:
            if not dense:
                return np.int64(NEED_DENSE), 2.0
            theta = locate_on_dense(pair, k, g_start[k], g_end[k], rc, t, h, modes, rf, ri,
                                    lc, u_times, u_values, segment, tmp, 1.0)
        elif g_end[k] < math.inf and dips(pair, k, g_start[k], y, u, K, modes, rf, ri, grad):
            if not dense:
                return np.int64(NEED_DENSE), 2.0
            b_end = hidden_crossing(pair, k, rc, t, h, modes, rf, ri, lc, u_times, u_values,
                                    segment, grad, tmp)
            if b_end < 0.0:
                continue
            g_b = guard_on_dense(pair, k, rc, b_end, t, h, modes, rf, ri, lc, u_times,
                                 u_values, segment, tmp)
            theta = locate_on_dense(pair, k, g_start[k], g_b, rc, t, h, modes, rf, ri, lc,
                                    u_times, u_values, segment, tmp, b_end)
        else:
            continue
        if theta < theta_event:
            theta_event = theta
            k_event = k
    return k_event, theta_event


@leaf
def linear_crossing(g_start, g_end):
    """The earliest guard crossing of a step whose dense output is not trusted (a rejected
    trial): ``(k, theta)`` with theta the guard's linear interpolation g_start / (g_start -
    g_end) (a start guess for :func:`event_step`), over the guards positive at the start and
    negative at the end; ``(-1, 2.0)`` if none."""
    k_event = np.int64(-1)
    theta_event = 2.0
    for k in range(g_end.shape[0]):
        if g_start[k] > 0.0 and g_end[k] < 0.0:
            theta = g_start[k] / (g_start[k] - g_end[k])
            if theta < theta_event:
                theta_event = theta
                k_event = k
    return k_event, theta_event


#: iterations on the event step's length (each a full Runge-Kutta step): from the
#: dense-output estimate Newton's method reaches rounding in 2-4; a bracketed search may take
#: more (its bisection safeguard), an unbracketed one that finds no negative guard in
#: _DIP_ITER iterations is a crossing of the dense output only
_EVENT_ITER = 48
_DIP_ITER = 8
#: an event step is converged when Newton's next correction of its length is below this
#: (relative to the full step): the event time is then located to ~1e-14 of the step, the
#: state's error from it far below the tolerances, and no further Runge-Kutta step is spent
#: on confirming rounding
_EVENT_XTOL = 1e-13


@leaf
def event_step(pair, k, t, y, h_full, theta, K, u_stage, n, modes, rf, ri, lc,
               u_times, u_values, segment, method, width, with_var, rtol, atol, y_new, y_tmp,
               grad, counters, bracketed):
    """Recompute the step from (t, y) so that it ends where guard k vanishes.

    Starts from the estimate ``theta * h_full`` (of the dense output, or of a rejected trial's
    guards) and applies Newton's method to the step length, each iterate a full Runge-Kutta
    step, until its correction is below ``_EVENT_XTOL`` of the step. ``bracketed`` says that
    the full step ends with the guard negative (a sign change of the Runge-Kutta solution
    itself); every iterate with a negative guard narrows
    the bracket, and an iterate outside it is replaced by the bracket's midpoint, so that
    Newton's method cannot wander where the guard is flat (its minimum near a grazing).

    Returns ``(h, err)``: the length of the last step computed (``y_new``, ``K`` and
    ``u_stage`` belong to it: the state and the event time always agree) and its error
    norm, or ``(-1.0, err)`` when the crossing was in the dense output only: a dip found by
    :func:`hidden_crossing` (not ``bracketed``) for which no Runge-Kutta step ends with the
    guard negative or converges onto its zero. The solution
    then does not cross (it passes within the interpolation error of the guard, a
    near-grazing) and the caller takes the full step without an event. (Ending such a step
    where Newton's method stopped, as this function once did, put the state of one step
    length at the time of another: near a grazing the orbit lost up to 5e-7 s, and shooting
    Newton iterations cycled between the two sides of the touch.)
    """
    end = end_row(pair)
    h_e = theta * h_full
    if h_e == 0.0:
        for i in range(n):
            y_new[i] = y[i]
        u_stage[end] = input_at(t, u_times, u_values, segment)
        return 0.0, 0.0
    lo = 0.0
    hi = h_full if bracketed else -1.0
    err = 0.0
    for iteration in range(_EVENT_ITER):
        if hi < 0.0 and iteration >= _DIP_ITER:
            return -1.0, err
        stage_inputs(pair, t, h_e, u_times, u_values, segment, u_stage)
        err = rk_step(pair, y, h_e, K, u_stage, n, modes, rf, ri, lc, method, width,
                      with_var, rtol, atol, y_new, y_tmp)
        counters[C_RHS] += end
        counters[C_EVENT_ITER] += 1
        g = guard_value(k, y_new, modes, rf, ri, lc, u_stage[end])
        if g == 0.0:
            return h_e, err
        if g < 0.0:
            hi = h_e
        else:
            lo = h_e
        dg_dt = guard_rate(k, K, end, y_new, u_stage[end], modes, rf, ri, grad)
        h_next = h_e - g / dg_dt if dg_dt != 0.0 else math.nan
        if abs(h_next - h_e) <= _EVENT_XTOL * h_full:
            return h_e, err  # Newton's correction is at rounding
        if hi >= 0.0:
            if hi - lo <= 1e-15 * h_full:
                return h_e, err  # the bracket is at rounding
            if not (lo <= h_next <= hi):  # also a NaN
                h_next = 0.5 * (lo + hi)
        elif math.isfinite(h_next):
            h_next = min(max(h_next, 0.0), h_full)
        else:
            return -1.0, err  # no bracket and a flat guard: nothing to converge on
        h_e = h_next
    if hi < 0.0:
        return -1.0, err
    # not at rounding within the iterations: end on the bracket's side past the crossing
    stage_inputs(pair, t, hi, u_times, u_values, segment, u_stage)
    err = rk_step(pair, y, hi, K, u_stage, n, modes, rf, ri, lc, method, width, with_var, rtol,
                  atol, y_new, y_tmp)
    counters[C_RHS] += end
    counters[C_EVENT_ITER] += 1
    return hi, err
