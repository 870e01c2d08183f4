"""Benchmark: stickslip's compiled event-driven simulator vs plain scipy ``solve_ivp``.

The same work both ways, in the same run: the nominal model (Table 1) at u = 1.0 V from rest
for 300 s, rtol = 1e-9, atol = 1e-12, output at 100 Hz, exact stick/slip events of both discs.
The scipy baseline is a straightforward hybrid loop: ``solve_ivp(method="RK45")`` (the same
Dormand-Prince 5(4) pair) with terminal event functions for the current modes, restarted after
every mode change with the same transition rule. The ratio printed is baseline time / stickslip
time (median of repeats, compilation excluded: it is cached on disk after the first run).

Run:  python bench/bench_simulate.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

import stickslip
from stickslip import Parameters


def scipy_event_driven(p: Parameters, u: float, t_end: float, rtol: float, atol: float,
                       rate: float):
    """The set-valued model with solve_ivp and terminal events (Python callbacks)."""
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

    def velocity_guard(disc, mode):
        def g(t, y, *args):  # solve_ivp passes its args to events too
            return mode * y[1 + disc]
        g.terminal, g.direction = True, -1
        return g

    def static_guard(disc, which, neg, pos):
        def g(t, y, *args):
            t_app = (p.k_m * u + p.k_theta * y[0]) if disc == 0 else -p.k_theta * y[0]
            return pos - t_app if which == 0 else t_app + neg
        g.terminal, g.direction = True, -1
        return g

    def make_events(mu, ml):
        events = []
        for disc, mode in ((0, mu), (1, ml)):
            if mode != 0:
                events.append((velocity_guard(disc, mode), disc, None))
            else:
                neg, pos = (up_neg, up_pos) if disc == 0 else (p.T_sl, p.T_sl)
                events.append((static_guard(disc, 0, neg, pos), disc, 1))
                events.append((static_guard(disc, 1, neg, pos), disc, -1))
        return events

    t, y = 0.0, np.zeros(4)
    mu = rest_mode(p.k_m * u, up_neg, up_pos)
    ml = rest_mode(0.0, p.T_sl, p.T_sl)
    t_eval_all = np.arange(0.0, t_end + 0.5 / rate, 1.0 / rate)
    outputs, n_events = [], 0
    while t < t_end:
        events = make_events(mu, ml)
        t_eval = t_eval_all[(t_eval_all >= t) & (t_eval_all <= t_end)]
        sol = solve_ivp(rhs, (t, t_end), y, method="RK45", rtol=rtol, atol=atol, args=(mu, ml),
                        events=[e[0] for e in events], t_eval=t_eval)
        outputs.append(sol.y)
        if sol.status != 1:
            y = sol.y[:, -1]  # the state at t_end
            break
        hit = next(i for i, te in enumerate(sol.t_events) if te.size)
        _, disc, to_mode = events[hit]
        t, y = float(sol.t_events[hit][0]), sol.y_events[hit][0].copy()
        if to_mode is None:  # velocity reached zero
            y[1 + disc] = 0.0
            t_app = (p.k_m * u + p.k_theta * y[0]) if disc == 0 else -p.k_theta * y[0]
            neg, pos = (up_neg, up_pos) if disc == 0 else (p.T_sl, p.T_sl)
            to_mode = rest_mode(t_app, neg, pos)
        if disc == 0:
            mu = to_mode
        else:
            ml = to_mode
        n_events += 1
    return y[:3], n_events


def _median_time(func, repeats):
    times = []
    result = None
    for _ in range(repeats):
        start = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--t-end", type=float, default=300.0)
    args = parser.parse_args()
    p = Parameters.nominal()
    u, rtol, atol, rate = 1.0, 1e-9, 1e-12, 100.0
    stickslip.simulate(p, u, 1.0)  # load the compiled kernels from the cache (or compile)

    t_ours, traj = _median_time(lambda: stickslip.simulate(p, u, args.t_end, rtol=rtol,
                                                           atol=atol, rate=rate), args.repeats)
    t_scipy, (x_scipy, n_ev_scipy) = _median_time(
        lambda: scipy_event_driven(p, u, args.t_end, rtol, atol, rate),
        max(1, args.repeats // 2))
    x_ours = traj.x_final
    print(f"simulation: nominal model, u = {u} V, {args.t_end:g} s, rtol {rtol:g}, "
          f"atol {atol:g}, output {rate:g} Hz")
    print(f"  stickslip (compiled, event-driven): {1e3 * t_ours:9.2f} ms  "
          f"({traj.counters['steps']} steps, {len(traj.events)} events)")
    print(f"  scipy solve_ivp RK45 + events     : {1e3 * t_scipy:9.2f} ms  "
          f"({n_ev_scipy} events)")
    print(f"  agreement of final states (max abs): {np.max(np.abs(x_ours - x_scipy)):.2e}")
    print(f"  speed-up ratio scipy / stickslip   : {t_scipy / t_ours:9.1f}x  (target >= 100x)")


if __name__ == "__main__":
    main()
