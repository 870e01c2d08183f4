"""Plain scipy reference implementation of the event-driven drill-string model.

``solve_ivp(method="RK45")`` (the same Dormand-Prince 5(4) pair as stickslip) with terminal
event functions for the current modes of both discs, restarted after every mode change with
the same transition rule as stickslip. Used by the benchmarks as the baseline that a user
would write with scipy alone. Parameters are the paper's laws only (Stribeck lower disc,
asymmetric Coulomb + viscous upper disc).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from stickslip import Parameters


def scipy_flow(p: Parameters, u: float, x0, t_end: float, *, rtol: float, atol: float,
               t_eval=None):
    """Integrate from x0 = (alpha, omega_u, omega_l) over [0, t_end]; returns
    (x(t_end), number of events, list of solution arrays at t_eval per segment)."""
    up_pos, up_neg = p.T_su + p.dT_su, p.T_su - p.dT_su
    b_pos, b_neg = p.b_u + p.db_u, p.b_u - p.db_u

    def t_fu(w, side):
        return up_pos + b_pos * w if side > 0 else -up_neg + b_neg * w

    def t_fl(w, side):
        return side * (p.T_cl + (p.T_sl - p.T_cl) * math.exp(-abs(w / p.omega_sl) ** p.delta_sl)
                       ) + p.b_l * w

    def rhs(t, y, mu, ml):
        alpha, wu, wl = y[0], y[1], y[2]
        acc_u = 0.0 if mu == 0 else (p.k_m * u + p.k_theta * alpha - t_fu(wu, mu)) / p.J_u
        acc_l = 0.0 if ml == 0 else (-p.k_theta * alpha - t_fl(wl, ml)) / p.J_l
        return [wl - wu, acc_u, acc_l, wu]

    def rest_mode(t_app, neg, pos):
        return 1 if t_app > pos else (-1 if t_app < -neg else 0)

    def applied(disc, y):
        return (p.k_m * u + p.k_theta * y[0]) if disc == 0 else -p.k_theta * y[0]

    def limits(disc):
        return (up_neg, up_pos) if disc == 0 else (p.T_sl, p.T_sl)

    def velocity_guard(disc, mode):
        def g(t, y, *args):  # solve_ivp passes its args to events too
            return mode * y[1 + disc]
        g.terminal, g.direction = True, -1
        return g

    def static_guard(disc, which):
        neg, pos = limits(disc)

        def g(t, y, *args):
            t_app = applied(disc, y)
            return pos - t_app if which == 0 else t_app + neg
        g.terminal, g.direction = True, -1
        return g

    def make_events(mu, ml):
        events = []
        for disc, mode in ((0, mu), (1, ml)):
            if mode != 0:
                events.append((velocity_guard(disc, mode), disc, None))
            else:
                events.append((static_guard(disc, 0), disc, 1))
                events.append((static_guard(disc, 1), disc, -1))
        return events

    y = np.array([x0[0], x0[1], x0[2], 0.0], dtype=float)
    t = 0.0
    modes = []
    for disc in (0, 1):
        w = y[1 + disc]
        modes.append((1 if w > 0 else -1) if w != 0 else rest_mode(applied(disc, y),
                                                                    *limits(disc)))
    mu, ml = modes
    outputs, n_events = [], 0
    while t < t_end:
        events = make_events(mu, ml)
        te = None
        if t_eval is not None:  # the requested samples of this segment, and t_end last
            te = np.unique(np.append(t_eval[(t_eval >= t) & (t_eval <= t_end)], t_end))
        sol = solve_ivp(rhs, (t, t_end), y, method="RK45", rtol=rtol, atol=atol, args=(mu, ml),
                        events=[e[0] for e in events], t_eval=te)
        outputs.append(sol.y)
        if sol.status != 1:
            y = sol.y[:, -1]  # the state at t_end (the last output time)
            break
        hit = next(i for i, ev_times in enumerate(sol.t_events) if ev_times.size)
        _, disc, to_mode = events[hit]
        t, y = float(sol.t_events[hit][0]), sol.y_events[hit][0].copy()
        if to_mode is None:  # velocity reached zero
            y[1 + disc] = 0.0
            to_mode = rest_mode(applied(disc, y), *limits(disc))
        if disc == 0:
            mu = to_mode
        else:
            ml = to_mode
        n_events += 1
    return y[:3], n_events, outputs
