"""Benchmark: brute-force sweeps.

1. The nominal up + down sweep over 0-5 V at 0.05 V with transition refinement to 1e-3 V
   (target: under 30 s on this 2-core machine), in-process and on a 2-process pool: the
   speed-up from 1 to 2 workers (the two chains and the refinements run in parallel; process
   start-up, about a second, is included).
2. The ratio against a scipy ``solve_ivp`` implementation of the same sweep: the identical
   steady-state and sweep algorithm driven by a solve_ivp event-driven flow (extrema by
   non-terminal events), in the same run, on a reduced sweep (0.5-4.5 V at 0.25 V, both
   directions, no refinement) so that the baseline finishes in about a minute;
   ``--full-baseline`` runs the baseline on the full sweep of item 1 (several minutes).

The scipy flow is ``scipy_rig.ScipyFlow`` (RK45 by default, ``--scipy-method DOP853``).

Run:  python bench/bench_sweep.py [--full-baseline] [--scipy-method RK45|DOP853]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import stickslip.sweep.steady_state as steady_state
from stickslip import Parameters
from stickslip._io import to_jsonable
from stickslip.sweep.chained import SweepOptions, sweep
from stickslip.sweep.executors import ProcessExecutor, SerialExecutor
from stickslip.sweep.grid import sweep_map

sys.path.insert(0, str(Path(__file__).parent))
from scipy_baseline import ScipyFlow  # noqa: E402


def timed(func):
    began = time.perf_counter()
    result = func()
    return time.perf_counter() - began, result


def _warm_pool(workers: int) -> ProcessExecutor:
    pool = ProcessExecutor(workers)
    pool.warm()
    return pool


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full-baseline", action="store_true")
    parser.add_argument("--scipy-method", choices=("RK45", "DOP853"), default="RK45",
                        help="solve_ivp method of the baseline flow (default RK45)")
    args = parser.parse_args()
    p = Parameters.nominal()
    full = np.round(np.arange(0.0, 5.0 + 1e-9, 0.05), 10)
    sweep(p, [1.0], quiet=True)  # warm the compiled kernels

    t1, r1 = timed(lambda: sweep(p, full, direction="both", quiet=True,
                                 executor=SerialExecutor()))
    t_start, pool = timed(lambda: _warm_pool(2))
    t2, r2 = timed(lambda: sweep(p, full, direction="both", quiet=True, executor=pool))
    pool.close()
    same = json.dumps(to_jsonable(r1.to_dict()["points"])) == json.dumps(
        to_jsonable(r2.to_dict()["points"]))
    print(f"nominal up+down sweep 0-5 V, step 0.05 V, refined to 1e-3 V "
          f"({r1.counters['computed']} steady states):")
    print(f"  1 worker (in-process): {t1:7.2f} s   (target < 30 s)")
    print(f"  2 workers (processes): {t2:7.2f} s   speed-up 1 -> 2 workers: {t1 / t2:.2f}x "
          f"(identical results: {same}); starting the pool took {t_start:.2f} s more")
    for t in r1.transitions:
        print(f"    {t.direction:>4} {t.from_class} -> {t.to_class} at u = {t.value:.4f} V")

    rows = [0.006, 0.008, 0.0105, 0.013, 0.016, 0.02, 0.025, 0.03]
    t_map1, _ = timed(lambda: sweep_map(p, full, "b_l", rows, quiet=True,
                                        executor=SerialExecutor()))
    t_start, pool = timed(lambda: _warm_pool(2))
    t_map2, _ = timed(lambda: sweep_map(p, full, "b_l", rows, quiet=True, executor=pool))
    pool.close()
    print(f"behaviour map u x b_l ({len(rows)} rows of 0-5 V, refined): 1 worker "
          f"{t_map1:.2f} s, 2 workers {t_map2:.2f} s, speed-up {t_map1 / t_map2:.2f}x "
          f"(pool start-up {t_start:.2f} s not included)")

    grid = full if args.full_baseline else np.round(np.arange(0.5, 4.5 + 1e-9, 0.25), 10)
    opts = SweepOptions() if args.full_baseline else SweepOptions(refine_tol=0.0)
    t_ours, ours = timed(lambda: sweep(p, grid, direction="both", quiet=True, options=opts))
    original = steady_state.Flow
    steady_state.Flow = ScipyFlow.using(args.scipy_method)  # the same algorithm on scipy
    try:
        t_scipy, theirs = timed(lambda: sweep(p, grid, direction="both", quiet=True,
                                              options=opts))
    finally:
        steady_state.Flow = original
    agree = sum(a.state.regime == b.state.regime for a, b in zip(ours.points, theirs.points,
                                                               strict=True))
    for a, b in zip(ours.points, theirs.points, strict=True):
        if a.state.regime != b.state.regime:
            print(f"    differs at {a.direction} u = {a.value:g} V: stickslip {a.state.regime}"
                  f", scipy {b.state.regime}")
    label = "full sweep" if args.full_baseline else "reduced sweep 0.5-4.5 V at 0.25 V"
    print(f"{label}, both directions ({len(ours.points)} points):")
    print(f"  {'stickslip compiled flow':<26}: {t_ours:8.2f} s")
    print(f"  {'scipy solve_ivp ' + args.scipy_method + ' flow':<26}: {t_scipy:8.2f} s")
    print(f"  classes agree at {agree}/{len(ours.points)} points; "
          f"speed-up ratio scipy / stickslip: {t_scipy / t_ours:.0f}x")


if __name__ == "__main__":
    main()
