"""The compiled hybrid integrator: Dormand-Prince 5(4) with exact stick/slip events.

The driver :func:`integrate` advances the state step by step with the stepper of
:mod:`stickslip._compiled.dopri5`, watches the guards of the current modes
(:mod:`stickslip._compiled.model`), locates every crossing with
:mod:`stickslip._compiled.locate`, applies the transition rule, and writes dense output,
mode changes and (optionally) velocity extrema.

Events (``method == EVENT``)
----------------------------
Each friction element's mode has guard functions
(:func:`~stickslip._compiled.model.guard_value`); a mode ends when a guard turns negative.
After an accepted step in which a guard changed sign, the crossing is bracketed on the dense
output and located by the Illinois method; then the step is *recomputed* from its start with
the step length that ends on the event, refined by Newton's method on that length until the
guard vanishes to rounding error. The event state is therefore a genuine Runge-Kutta step end,
not an interpolated value, and the event time is located to near machine precision. The
transition rule then picks the new mode (stick if the static interval can hold the applied
torque, else slip in the direction of that torque).

A guard that is exactly zero at the start of a mode (a disc just released from stick has zero
velocity) is not an event; if it is negative at the end of the first step, the crossing is
sought after the first positive dense-output sample; if no sample is positive the step is
retried 16 times shorter (a reversal through zero speed may slip for only ~1e-4 s), and a mode
whose guard is not positive even on steps of 1e-10 s ends at once (zero duration). More than
``MAX_ZENO`` zero-duration events in a row stop the integration with status ``CHATTERING``
rather than hanging.

Sensitivities (``with_var``)
----------------------------
The variational equations are integrated with the same stages (so they are the exact
derivative of the numerical flow for the chosen steps). At every event the sensitivity matrix
jumps by the saltation rule ``X+ = X- + (f- - f+) dt*/dz`` with
``dt*/dz = -(grad g . X-_z + dg/dz) / (grad g . f-)``; entering stick zeroes the stuck disc's
velocity row (the reduced dynamics), which is why a Floquet multiplier can be exactly zero.
The state and rig layout is that of :mod:`stickslip._compiled.model` (any number of inertias).

Inputs are piecewise constant (zero-order hold), read only through
:func:`~stickslip._compiled.inputs.input_at`, so that a pure-Python copy of :func:`integrate`
can read an arbitrary callable instead (see :mod:`stickslip._compiled.python_mode`).
Status and counter codes are those of :mod:`stickslip._codes`.
"""

from __future__ import annotations

import math

import numpy as np

from .._codes import (
    C_EVENTS,
    C_REJECTED,
    C_RHS,
    C_STEPS,
    C_ZERO_DURATION,
    CHATTERING,
    EVENT,
    INFER_MODE,
    MAX_STEPS,
    MAX_ZENO,
    MAXIMUM,
    MINIMUM,
    N_COUNTERS,
    NONFINITE,
    OK,
    STEP_TOO_SMALL,
    STICK,
)
from . import kernel, leaf
from .inputs import input_at
from .locate import (
    NEED_DENSE,
    earliest_crossing,
    event_step,
    linear_crossing,
    locate_extremum,
)
from .model import (
    apply_transition,
    guard_values,
    has_friction,
    initial_modes,
    n_free,
    n_state,
    omega_index,
    release_on_input_jump,
    rhs,
    set_kinematic_top,
    zero_stuck_rows,
)
from .rk import (
    DENSE_LIMIT,
    K_ROWS,
    RC_ROWS,
    dense_coefficients,
    dense_eval,
    dense_evaluations,
    end_row,
    initial_step,
    rk_step,
    stage_inputs,
    step_factor,
)


@leaf
def _extremum_kind(K, end, j, modes, ri):
    """MAXIMUM or MINIMUM if inertia j's velocity has an extremum inside the step (its
    acceleration, K[0] at the start and K[end] at the end, changes sign; a stuck inertia and
    a kinematic top have none), else 0."""
    if modes[j] == STICK or (j == 0 and ri[1] != 0):
        return 0
    row = omega_index(ri, j)
    a0 = K[0, row]
    a1 = K[end, row]
    if a0 > 0.0 and a1 <= 0.0:
        return MAXIMUM
    if a0 < 0.0 and a1 >= 0.0:
        return MINIMUM
    return 0


@leaf
def dense_needed(pair, K, modes, ri, t_out, i_out, t_stop, record_extrema):
    """True if the step ending at t_stop writes output samples or (``record_extrema``) has
    an extremum: its dense output is read."""
    if i_out < t_out.shape[0] and t_out[i_out] <= t_stop:
        return True
    if record_extrema:
        end = end_row(pair)
        for j in range(ri[0]):
            if _extremum_kind(K, end, j, modes, ri) != 0:
                return True
    return False


@leaf
def append_extrema(pair, t, h, K, rc, modes, ri, method, ex_t, ex_v, ex_info, n_ex):
    """Append the local extrema of every inertia's velocity inside the step [t, t + h], located
    on its dense output ``rc`` (filled when :func:`dense_needed`). Rows of ``ex_info`` are
    ``(inertia, MAXIMUM / MINIMUM)``. The arrays have room for N more rows (:func:`_advance`
    makes sure of it); returns the new count.

    A slipping friction element's speed keeps its mode's sign until the step that ends on its
    event: an extremum of the other sign is the dense output a hair past that event (a
    near-tangential arrival at rest, -6e-30 rad/s measured) and is recorded as 0.
    """
    end = end_row(pair)
    for j in range(ri[0]):
        extremum = _extremum_kind(K, end, j, modes, ri)
        if extremum == 0:
            continue
        theta, value = locate_extremum(pair, rc, omega_index(ri, j))
        if method == EVENT and has_friction(ri, j) and value * modes[j] < 0.0:
            value = 0.0
        ex_t[n_ex] = t + theta * h
        ex_v[n_ex] = value
        ex_info[n_ex, 0] = j
        ex_info[n_ex, 1] = extremum
        n_ex += 1
    return n_ex


@leaf
def _others_hold(g, k):
    """True if every guard but k is non-negative (no other mode ended before k's)."""
    for i in range(g.shape[0]):
        if i != k and g[i] < 0.0:
            return False
    return True


@leaf
def push_event(ev_t, ev_info, n_ev, t, inertia, mode_from, mode_to):
    """Append a mode change (the arrays have room, see :func:`_advance`); the new count."""
    ev_t[n_ev] = t
    ev_info[n_ev, 0] = inertia
    ev_info[n_ev, 1] = mode_from
    ev_info[n_ev, 2] = mode_to
    return n_ev + 1


@kernel
def _grown(times, info, count):
    """``(times, info)`` copied into arrays of twice the length (rows ``info[:count]``)."""
    grown_t = np.empty(2 * times.shape[0])
    grown_info = np.empty((2 * times.shape[0], info.shape[1]), dtype=np.int32)
    for k in range(count):  # loops, not slices: no shape-check error paths to compile
        grown_t[k] = times[k]
        for c in range(info.shape[1]):
            grown_info[k, c] = info[k, c]
    return grown_t, grown_info


@kernel
def _grown_values(values, count):
    grown = np.empty(2 * values.shape[0])
    for k in range(count):
        grown[k] = values[k]
    return grown


@leaf
def write_outputs(pair, t_out, i_out, t, t_stop, h, rc, modes, ri, y_out, modes_out, tmp):
    """Dense output ``rc`` of the step [t, t + h] (filled when :func:`dense_needed`) at every
    output time up to t_stop; new i_out."""
    n_total = t_out.shape[0]
    if i_out >= n_total or t_out[i_out] > t_stop:
        return i_out
    ns = n_state(ri)
    while i_out < n_total and t_out[i_out] <= t_stop:
        dense_eval(pair, rc, (t_out[i_out] - t) / h, ns, tmp)
        for i in range(ns):
            y_out[i_out, i] = tmp[i]
        for j in range(ri[0]):
            modes_out[i_out, j] = modes[j]
        i_out += 1
    return i_out


@leaf
def _copy(src, dst, n):
    """dst[:n] = src[:n] as a loop (a slice assignment compiles shape checks and messages)."""
    for i in range(n):
        dst[i] = src[i]


@leaf
def apply_scales(rf, rf0, ri, s_values, segment):
    """Friction scales of input segment ``segment``: the rig's times the factors
    ``s_values[segment, j]`` of every inertia j (a time-varying normal force); nothing when
    ``s_values`` has no rows (constant scales)."""
    if s_values.shape[0] == 0:
        return
    n = ri[0]
    row = min(segment, s_values.shape[0] - 1)
    for j in range(n):
        rf[4 * n - 1 + j] = rf0[4 * n - 1 + j] * s_values[row, j]


@leaf
def _store_samples(y, modes, ri, i_out, y_out, modes_out):
    for i in range(n_state(ri)):
        y_out[i_out, i] = y[i]
    for j in range(ri[0]):
        modes_out[i_out, j] = modes[j]


@kernel
def integrate(y0, t0, t_end, modes0, rf0, ri, lc, u_times, u_values, s_values, t_out, rtol,
              atol, h_max,
              max_steps, method, width, with_var, record_extrema, pair):
    """Integrate the rig from ``(t0, y0)`` to ``t_end``.

    Parameters
    ----------
    y0 : array (2N,)
        Twists [rad], speeds [rad/s] and the top angle [rad] at t0 (layout of
        :mod:`stickslip._compiled.model`).
    t0, t_end : float
        Time interval [s].
    modes0 : int array (N,)
        Initial modes (+1, -1, 0), or ``INFER_MODE`` (2) to infer them from y0 and the static
        intervals.
    rf0, ri, lc
        The rig (see :mod:`stickslip._compiled.model`).
    u_times, u_values : arrays
        Zero-order-hold input: u = u_values[k] on [u_times[k], u_times[k+1]) [s, input unit];
        ``u_times[0] <= t0``.
    s_values : array (n_seg, N) or (0, N)
        Factors on every inertia's friction scale per input segment (a normal force that
        varies in time, e.g. a measured weight on bit); no rows for constant scales.
    t_out : array
        Sorted output times in [t0, t_end] [s].
    rtol, atol, h_max : float
        Tolerances and largest step [s].
    max_steps : int
        Step limit (accepted + rejected).
    method : int
        EVENT, SWITCH or SMOOTH; ``width`` [rad/s] for the latter two.
    with_var : bool
        Also integrate the (2N-1) x 2N sensitivity matrix (EVENT and SMOOTH only).
    record_extrema : bool
        Record the local extrema of every inertia's velocity (time, value, inertia, max/min).
    pair : int
        The Runge-Kutta pair, ``PAIR_DP5`` or ``PAIR_DP8`` (:mod:`stickslip._compiled.rk`).

    Returns
    -------
    status, t, y, modes, y_out, modes_out, n_out, ev_t, ev_info, n_ev, counters, ex_t, ex_v,
    ex_info, n_ex
        ``y`` is the final state (with sensitivities), ``modes`` the final modes, ``y_out`` the
        states at ``t_out[:n_out]`` (2N columns), ``ev_t[:n_ev]``, ``ev_info[:n_ev]`` the mode
        changes (rows ``(inertia, from, to)``), ``ex_*[:n_ex]`` the extrema (rows
        ``(inertia, MAXIMUM / MINIMUM)``); the arrays may be longer than their counts.
    """
    n_in = ri[0]
    ns = n_state(ri)
    nx = n_free(ri)
    n = ns + (nx * (nx + 1) if with_var else 0)
    y = np.zeros(n)
    _copy(y0, y, ns)
    if with_var:
        for i in range(nx):
            y[ns + i * (nx + 1) + i] = 1.0
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    n_out_total = t_out.shape[0]
    y_out = np.empty((n_out_total, ns))
    modes_out = np.empty((n_out_total, n_in), dtype=np.int8)
    ev_t = np.empty(64)
    ev_info = np.empty((64, 3), dtype=np.int32)
    ex_t = np.empty(64)
    ex_v = np.empty(64)
    ex_info = np.empty((64, 2), dtype=np.int32)

    K = np.empty((K_ROWS, n))
    y_new = np.empty(n)
    y_tmp = np.empty(n)
    rc = np.empty((RC_ROWS, ns))
    tmp = np.empty(ns)
    f_minus = np.empty(ns)
    f_plus = np.empty(ns)
    grad = np.empty(nx)
    u_stage = np.empty(K_ROWS)
    n_guards = 2 * n_in
    g_start = np.empty(n_guards)
    g_end = np.empty(n_guards)
    modes = np.empty(n_in, dtype=np.int64)
    old_modes = np.empty(n_in, dtype=np.int64)
    changed = np.empty(n_in, dtype=np.int64)

    # the rig's numbers, with the friction scales of the input segment when they vary in time
    # (a measured normal force): a copy, updated at every segment
    rf = np.empty(rf0.shape[0])
    _copy(rf0, rf, rf0.shape[0])

    t = t0
    segment = 0
    n_seg = u_times.shape[0]
    while segment + 1 < n_seg and u_times[segment + 1] <= t:
        segment += 1
    apply_scales(rf, rf0, ri, s_values, segment)
    u = input_at(t, u_times, u_values, segment)
    set_kinematic_top(y, ri, u, with_var)

    for j in range(n_in):
        modes[j] = 1
    if method == EVENT:
        initial_modes(y, u, modes0, rf, ri, lc, modes)
        zero_stuck_rows(y, modes, ri, with_var)

    i_out = np.int64(0)
    while i_out < n_out_total and t_out[i_out] <= t:
        _store_samples(y, modes, ri, i_out, y_out, modes_out)
        i_out += 1

    rhs(y, modes, rf, ri, lc, u, method, width, with_var, K[0])
    h = initial_step(pair, y, K[0], h_max, rtol, atol, n, modes, rf, ri, lc, u, method, width,
                     with_var, y_tmp, y_new)
    counters[C_RHS] += 2
    if method == EVENT:
        guard_values(y, modes, rf, ri, lc, u, g_start)

    sf = np.empty(3)
    sf[_T] = t
    sf[_H] = h
    sf[_ERR_OLD] = 1e-4
    si = np.zeros(_N_INT, dtype=np.int64)
    si[_SEGMENT] = segment
    si[_I_OUT] = i_out
    si[_STATUS] = OK
    # the loop runs without the numba runtime (no reference counting in the hot path); it
    # stops when the event or extremum arrays may fill up, and they are grown here
    while not _advance(sf, si, y, t_end, modes, rf, rf0, ri, lc, u_times, u_values, s_values,
                       t_out, rtol,
                       atol, h_max, max_steps, method, width, with_var, record_extrema, pair, K,
                       y_new, y_tmp, rc, tmp, f_minus, f_plus, grad, u_stage, g_start, g_end,
                       old_modes, changed, y_out, modes_out, ev_t, ev_info, ex_t, ex_v,
                       ex_info, counters):
        if si[_N_EV] + n_in + 1 > ev_t.shape[0]:
            ev_t, ev_info = _grown(ev_t, ev_info, si[_N_EV])
        if si[_N_EX] + n_in > ex_t.shape[0]:
            ex_v = _grown_values(ex_v, si[_N_EX])
            ex_t, ex_info = _grown(ex_t, ex_info, si[_N_EX])
    return (si[_STATUS], sf[_T], y, modes, y_out, modes_out, si[_I_OUT], ev_t, ev_info,
            si[_N_EV], counters, ex_t, ex_v, ex_info, si[_N_EX])


# loop state of _advance kept between its calls: floats (time, next step, the error norm of
# the last accepted step for the PI controller) and integers
_T, _H, _ERR_OLD = 0, 1, 2
_SEGMENT, _ZENO, _I_OUT, _N_EV, _N_EX, _STATUS, _REJECTED = 0, 1, 2, 3, 4, 5, 6
#: shortest step [s per s of time] tried before a mode that starts on its guard ends at once
_EXCURSION_FLOOR = 1e-10
_N_INT = 7


@leaf
def _advance(sf, si, y, t_end, modes, rf, rf0, ri, lc, u_times, u_values, s_values, t_out,
             rtol, atol, h_max,
             max_steps, method, width, with_var, record_extrema, pair, K, y_new, y_tmp, rc,
             tmp,
             f_minus, f_plus, grad, u_stage, g_start, g_end, old_modes, changed, y_out,
             modes_out, ev_t, ev_info, ex_t, ex_v, ex_info, counters):
    """The step loop of :func:`integrate`, from the state in ``sf``/``si`` to ``t_end``.

    Returns True when the integration ended (``si[_STATUS]`` says how), False when the event
    or extremum arrays might not hold what the next step records (the caller grows them and
    calls again; the loop state is saved in ``sf`` and ``si``).
    """
    n_in = ri[0]
    ns = n_state(ri)
    nx = n_free(ri)
    n = ns + (nx * (nx + 1) if with_var else 0)
    n_seg = u_times.shape[0]
    n_guards = 2 * n_in
    t = sf[_T]
    h = sf[_H]
    err_old = sf[_ERR_OLD]
    segment = si[_SEGMENT]
    zeno = si[_ZENO]
    i_out = si[_I_OUT]
    n_ev = si[_N_EV]
    n_ex = si[_N_EX]
    rejected = si[_REJECTED] != 0
    end = end_row(pair)
    stages = end  # new stages a step (FSAL: row 0 is the last step's row end)
    u = input_at(t, u_times, u_values, segment)
    status = OK
    finished = True
    while t < t_end:
        # room for what one step records: one event plus releases of every element on an
        # input jump, and one extremum per inertia
        if n_ev + n_in + 1 > ev_t.shape[0] or (record_extrema and n_ex + n_in > ex_t.shape[0]):
            finished = False
            break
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
        stage_inputs(pair, t, h, u_times, u_values, segment, u_stage)
        err = rk_step(pair, y, h, K, u_stage, n, modes, rf, ri, lc, method, width, with_var,
                      rtol, atol, y_new, y_tmp)
        counters[C_RHS] += stages
        if not math.isfinite(err):
            counters[C_REJECTED] += 1
            rejected = True
            h *= 0.25
            if h < h_min:
                status = NONFINITE
                break
            continue
        dense = False  # rc holds this step's dense output
        k_event = np.int64(-1)
        theta_event = 2.0
        h_e = 0.0
        t_new = t_break if to_break else t + h
        if err > 1.0:
            counters[C_REJECTED] += 1
            rejected = True
            if method == EVENT:
                # a trial step across a mode change meets the kink of the vector field there
                # (a friction branch continued past zero speed, |omega| in a Stribeck law): a
                # high-order error estimate rejects it, and shrinking steps creep towards the
                # kink, rejected again and again. Instead end the step on the crossing, which
                # the trial's guards bracket (event_step from their linear interpolation),
                # and accept that step if its own error is, and no other guard crossed first.
                guard_values(y_new, modes, rf, ri, lc, u_stage[end], g_end)
                k_event, theta_event = linear_crossing(g_start, g_end)
                if k_event >= 0:
                    h_e, err_e = event_step(pair, k_event, t, y, h, theta_event, K, u_stage, n,
                                            modes, rf, ri, lc, u_times, u_values, segment,
                                            method, width, with_var, rtol, atol, y_new, y_tmp,
                                            grad, counters, True)
                    guard_values(y_new, modes, rf, ri, lc, u_stage[end], g_end)
                    if not (h_e > 0.0 and err_e <= 1.0 and _others_hold(g_end, k_event)):
                        k_event = np.int64(-1)
            if k_event < 0:
                h *= step_factor(pair, err, err_old, True)
                continue
            counters[C_STEPS] += 1  # the step to the crossing, accepted as an event step
        else:
            counters[C_STEPS] += 1

            # ---- event detection: the earliest guard crossing in the step ------------------
            if method == EVENT:
                guard_values(y_new, modes, rf, ri, lc, u_stage[end], g_end)
                k_event, theta_event = earliest_crossing(pair, t, h, y, K, rc, tmp, grad, u,
                                                         modes, rf, ri, lc, u_times, u_values,
                                                         segment, g_start, g_end, dense)
                if k_event == NEED_DENSE:
                    counters[C_RHS] += dense_evaluations(pair)
                    if dense_coefficients(pair, t, y, y_new, K, h, ns, rc, modes, rf, ri, lc,
                                          u_times, u_values, segment, method, width, y_tmp,
                                          rtol, atol) > DENSE_LIMIT:
                        counters[C_STEPS] -= 1  # its dense output fails its tolerance
                        counters[C_REJECTED] += 1
                        rejected = True
                        h *= 0.5
                        continue
                    dense = True
                    k_event, theta_event = earliest_crossing(pair, t, h, y, K, rc, tmp, grad,
                                                             u, modes, rf, ri, lc, u_times,
                                                             u_values, segment, g_start, g_end,
                                                             dense)
            skipped = False
            while k_event >= 0:
                h_e, _ = event_step(pair, k_event, t, y, h, theta_event, K, u_stage, n, modes,
                                    rf, ri, lc, u_times, u_values, segment, method, width,
                                    with_var, rtol, atol, y_new, y_tmp, grad, counters,
                                    g_end[k_event] < 0.0)
                if h_e >= 0.0:
                    break
                # the guard dipped below zero in the dense output only, the solution passes
                # by (a near-grazing): the full step again (rc, of the full step, stays
                # valid), without this guard's dip
                g_end[k_event] = math.inf
                skipped = True
                stage_inputs(pair, t, h, u_times, u_values, segment, u_stage)
                rk_step(pair, y, h, K, u_stage, n, modes, rf, ri, lc, method, width, with_var,
                        rtol, atol, y_new, y_tmp)
                counters[C_RHS] += stages
                k_event, theta_event = earliest_crossing(pair, t, h, y, K, rc, tmp, grad, u,
                                                         modes, rf, ri, lc, u_times, u_values,
                                                         segment, g_start, g_end, dense)
            if skipped:
                guard_values(y_new, modes, rf, ri, lc, u_stage[end], g_end)  # the true values

            if k_event >= 0 and theta_event == 0.0 and not g_start[k_event] > 0.0 \
                    and h > _EXCURSION_FLOOR * max(1.0, abs(t)):
                # a mode that starts on its guard and shows no positive sample in this step:
                # its excursion may be shorter than a sixteenth of the step (a disc reversing
                # through zero speed with the torque a hair above the static level slips for
                # ~1e-4 s); a zero-duration event here would re-enter the same mode at the
                # same state, forever. Retry with a shorter step; only below the floor is it
                # zero duration.
                counters[C_REJECTED] += 1
                h *= 1.0 / 16.0
                continue
        if k_event >= 0:
            t_e = t + h_e
            if h_e > 0.0:
                # the event step is a new step: its own dense output where it is read
                if dense_needed(pair, K, modes, ri, t_out, i_out, t_e, record_extrema):
                    counters[C_RHS] += dense_evaluations(pair)
                    if dense_coefficients(pair, t, y, y_new, K, h_e, ns, rc, modes, rf, ri,
                                          lc, u_times, u_values, segment, method, width,
                                          y_tmp, rtol, atol) > DENSE_LIMIT:
                        counters[C_STEPS] -= 1
                        counters[C_REJECTED] += 1
                        rejected = True
                        h = 0.5 * h_e
                        continue
                    i_out = write_outputs(pair, t_out, i_out, t, t_e, h_e, rc, modes, ri,
                                          y_out, modes_out, tmp)
                    if record_extrema:
                        n_ex = append_extrema(pair, t, h_e, K, rc, modes, ri, method, ex_t,
                                              ex_v, ex_info, n_ex)
            _copy(y_new, y, n)
            u = u_stage[end]
            for j in range(n_in):
                old_modes[j] = modes[j]
            j_event = apply_transition(k_event, y, modes, rf, ri, lc, u, method, width,
                                       with_var, f_minus, f_plus, grad)
            if with_var:
                counters[C_RHS] += 2
            if h_e == 0.0:
                zeno += 1
                counters[C_ZERO_DURATION] += 1
            else:
                zeno = 0
            t = t_e
            if modes[j_event] != old_modes[j_event]:
                n_ev = push_event(ev_t, ev_info, n_ev, t_e, j_event, old_modes[j_event],
                                  modes[j_event])
                counters[C_EVENTS] += 1
            if zeno > MAX_ZENO:
                status = CHATTERING
                break
            rhs(y, modes, rf, ri, lc, u, method, width, with_var, K[0])
            counters[C_RHS] += 1
            guard_values(y, modes, rf, ri, lc, u, g_start)
            # the vector field changed: choose the next step afresh rather than reusing h
            h = initial_step(pair, y, K[0], min(h_wanted, h_max), rtol, atol, n, modes, rf, ri,
                             lc, u, method, width, with_var, y_tmp, y_new)
            counters[C_RHS] += 1
            rejected = False
            continue

        # ---- accepted step without event ---------------------------------------------------
        if dense or dense_needed(pair, K, modes, ri, t_out, i_out, t_new, record_extrema):
            if not dense:
                counters[C_RHS] += dense_evaluations(pair)
            if not dense and dense_coefficients(pair, t, y, y_new, K, h, ns, rc, modes, rf, ri,
                                                lc, u_times, u_values, segment, method, width,
                                                y_tmp, rtol, atol) > DENSE_LIMIT:
                counters[C_STEPS] -= 1
                counters[C_REJECTED] += 1
                rejected = True
                h *= 0.5
                continue
            i_out = write_outputs(pair, t_out, i_out, t, t_new, h, rc, modes, ri, y_out,
                                  modes_out, tmp)
            if record_extrema:
                n_ex = append_extrema(pair, t, h, K, rc, modes, ri, method, ex_t, ex_v,
                                      ex_info, n_ex)
        _copy(y_new, y, n)
        _copy(K[end], K[0], n)
        t = t_new
        u = u_stage[end]
        zeno = 0
        if method == EVENT:
            _copy(g_end, g_start, n_guards)
        h_next = h * step_factor(pair, err, err_old, rejected)
        err_old = max(err, 1e-4)
        rejected = False
        if to_break and t < t_end:
            h_next = max(h_next, h_wanted)
            segment += 1
            apply_scales(rf, rf0, ri, s_values, segment)
            u = input_at(t, u_times, u_values, segment)
            set_kinematic_top(y, ri, u, with_var)
            if method == EVENT:
                # a jump of the input may break a stuck element free at once (a time event)
                release_on_input_jump(y, modes, rf, ri, lc, u, changed)
                for j in range(n_in):
                    if changed[j] != INFER_MODE:
                        n_ev = push_event(ev_t, ev_info, n_ev, t, j, changed[j], modes[j])
                        counters[C_EVENTS] += 1
                guard_values(y, modes, rf, ri, lc, u, g_start)
            rhs(y, modes, rf, ri, lc, u, method, width, with_var, K[0])
            counters[C_RHS] += 1
        h = h_next

    sf[_T] = t
    sf[_H] = h
    sf[_ERR_OLD] = err_old
    si[_SEGMENT] = segment
    si[_ZENO] = zeno
    si[_I_OUT] = i_out
    si[_N_EV] = n_ev
    si[_N_EX] = n_ex
    si[_STATUS] = status
    si[_REJECTED] = 1 if rejected else 0
    return finished
