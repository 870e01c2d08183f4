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


class ScipyFlow:
    """``stickslip.analysis.flow.Flow.evolve`` implemented with solve_ivp, for benchmarks.

    Extrema of both velocities are recorded with non-terminal events on the accelerations
    (the scipy way); mode changes with terminal events, restarting the integration.
    """

    def __init__(self, params: Parameters, u: float, options=None) -> None:
        from stickslip.simulation.engine import SolverOptions

        self.params = params
        self.u = float(u)
        self.options = options or SolverOptions(rtol=1e-9, atol=1e-11)
        from stickslip.model import CompiledModel

        self._model = CompiledModel.from_params(params)
        self.signal = type("Signal", (), {"values": np.array([self.u])})()

    def vector_field(self, x, modes=None):
        return self._model.vector_field(np.asarray(x, dtype=float), self.u, modes)

    def evolve(self, x0, T, *, record_extrema=False, modes0=(2, 2)):
        from stickslip.analysis.flow import FlowResult

        p, u = self.params, self.u
        rtol, atol = self.options.rtol, self.options.atol
        up_pos, up_neg = p.T_su + p.dT_su, p.T_su - p.dT_su
        b_pos, b_neg = p.b_u + p.db_u, p.b_u - p.db_u

        def t_fu(w, side):
            return up_pos + b_pos * w if side > 0 else -up_neg + b_neg * w

        def t_fl(w, side):
            return side * (p.T_cl + (p.T_sl - p.T_cl)
                           * math.exp(-abs(w / p.omega_sl) ** p.delta_sl)) + p.b_l * w

        def accelerations(y, mu, ml):
            acc_u = 0.0 if mu == 0 else (p.k_m * u + p.k_theta * y[0] - t_fu(y[1], mu)) / p.J_u
            acc_l = 0.0 if ml == 0 else (-p.k_theta * y[0] - t_fl(y[2], ml)) / p.J_l
            return acc_u, acc_l

        def rhs(t, y, mu, ml):
            acc_u, acc_l = accelerations(y, mu, ml)
            return [y[2] - y[1], acc_u, acc_l, y[1]]

        def applied(disc, y):
            return (p.k_m * u + p.k_theta * y[0]) if disc == 0 else -p.k_theta * y[0]

        def limits(disc):
            return (up_neg, up_pos) if disc == 0 else (p.T_sl, p.T_sl)

        def rest_mode(disc, y):
            neg, pos = limits(disc)
            t_app = applied(disc, y)
            return 1 if t_app > pos else (-1 if t_app < -neg else 0)

        y = np.array([x0[0], x0[1], x0[2], 0.0], dtype=float)
        modes = list(modes0)
        for disc in (0, 1):
            if modes[disc] == 2:
                w = y[1 + disc]
                modes[disc] = (1 if w > 0 else -1) if w != 0 else rest_mode(disc, y)
        t = 0.0
        ev_t, ev_info, ex_t, ex_v, ex_i = [], [], [], [], []
        while t < T:
            mu, ml = modes
            events, meta = [], []
            for disc, mode in ((0, mu), (1, ml)):
                if mode != 0:
                    g = (lambda d, m: (lambda tt, yy, *a: m * yy[1 + d]))(disc, mode)
                    g.terminal, g.direction = True, -1
                    events.append(g)
                    meta.append(("velocity", disc, None))
                    if record_extrema:
                        h = (lambda d: (lambda tt, yy, *a: accelerations(yy, *a)[d]))(disc)
                        h.terminal, h.direction = False, 0
                        events.append(h)
                        meta.append(("extremum", disc, None))
                else:
                    neg, pos = limits(disc)
                    for which, to in ((0, 1), (1, -1)):
                        g = (lambda d, w, n, q: (lambda tt, yy, *a: (q - applied(d, yy)) if w == 0
                                                 else (applied(d, yy) + n)))(disc, which, neg, pos)
                        g.terminal, g.direction = True, -1
                        events.append(g)
                        meta.append(("static", disc, to))
            sol = solve_ivp(rhs, (t, T), y, method="RK45", rtol=rtol, atol=atol, args=(mu, ml),
                            events=events)
            for k, (kind, disc, _) in enumerate(meta):
                if kind == "extremum":
                    for te, ye in zip(sol.t_events[k], sol.y_events[k], strict=True):
                        ex_t.append(te)
                        ex_v.append(ye[1 + disc])
                        # the sign of the jerk tells a minimum from a maximum
                        ex_i.append((disc, -1 if _jerk_positive(p, u, ye, mu, ml, disc) else 1))
            if sol.status != 1:
                y = sol.y[:, -1]
                break
            hits = [k for k, (kind, _, _) in enumerate(meta)
                    if kind != "extremum" and sol.t_events[k].size]
            k = hits[0]
            kind, disc, to = meta[k]
            t, y = float(sol.t_events[k][0]), sol.y_events[k][0].copy()
            old = modes[disc]
            if kind == "velocity":
                y[1 + disc] = 0.0
                to = rest_mode(disc, y)
            modes[disc] = to
            ev_t.append(t)
            ev_info.append((disc, old, to))
        return FlowResult(y[:3].copy(), (modes[0], modes[1]), None, None, np.array(ev_t),
                          np.array(ev_info, dtype=np.int8).reshape(-1, 3), np.array(ex_t),
                          np.array(ex_v), np.array(ex_i, dtype=np.int8).reshape(-1, 2), {},
                          float(y[3]))


def _jerk_positive(p, u, y, mu, ml, disc) -> bool:
    """At a zero of a disc's acceleration: True where it is a minimum of its velocity."""
    h = 1e-7
    from stickslip.model import CompiledModel

    model = CompiledModel.from_params(p)
    f = model.vector_field(y[:3], u, (mu, ml))
    acc_later = model.vector_field(y[:3] + h * f, u, (mu, ml))[1 + disc]
    return acc_later > 0
