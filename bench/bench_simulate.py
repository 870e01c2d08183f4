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
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import stickslip
from stickslip import Parameters

sys.path.insert(0, str(Path(__file__).parent))
from scipy_baseline import scipy_flow  # noqa: E402


def scipy_event_driven(p: Parameters, u: float, t_end: float, rtol: float, atol: float,
                       rate: float):
    """The baseline run: from rest, output at ``rate`` [Hz]."""
    t_eval = np.arange(0.0, t_end + 0.5 / rate, 1.0 / rate)
    x, n_events, _ = scipy_flow(p, u, np.zeros(3), t_end, rtol=rtol, atol=atol, t_eval=t_eval)
    return x, n_events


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
