"""Benchmark: the reference set-up's stability map against brute-force maps.

The map: input voltage 0-8 V x lower-disc friction scale 0.6-1.4 (Table 1 otherwise), its
curves (A, B, C, D, E) followed by continuation and its regions named, with the default
options (three seed diagrams). Target (issue 14): <= 30 s on this machine and >= 20x faster
than a brute-force map that resolves the same boundaries to 1 % of the range.

Brute force, on the same resources (one process, like the map; ``--workers 2`` also prints the
pooled time):

1. the grid: up and down chained sweeps on 100 x 100 cell centres (1 % of each range), every
   cell named by the attractors both directions find; the whole grid is run.
2. refined sweeps (what a careful user would also try): 100 rows, each an up and a down sweep
   on a 0.4 V grid with its transitions bisected to 0.08 V (1 % of 8 V).
3. the plain scipy baseline: the grid of 1. with the same sweep algorithm on a scipy
   ``solve_ivp`` flow (``scipy_rig.ScipyFlow``, RK45); ``--scipy-rows`` rows of the grid are
   run and the time is scaled to all rows (each row is an independent pair of sweeps).

Also printed: the cells of the grid the curves' regions name differently (cells crossed by a
curve left out) and the largest distance between the refined sweeps' transitions and the
curves, in % of the voltage range. The compiled kernels are loaded before timing (their cold
start is reported by bench_compile.py).

Run:  python bench/bench_map.py [--cells 100] [--workers 1] [--scipy-rows 2]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import stickslip.sweep.steady_state as steady_state
from stickslip import Parameters
from stickslip.maps.assemble import MapOptions, compare_with_grid, grid_points, stability_map
from stickslip.simulation import simulate
from stickslip.sweep.chained import SweepOptions
from stickslip.sweep.executors import ProcessExecutor, SerialExecutor
from stickslip.sweep.grid import sweep_map
from stickslip.sweep.steady_state import SteadyStateOptions

sys.path.insert(0, str(Path(__file__).parent))
from scipy_baseline import ScipyFlow  # noqa: E402

X, X_RANGE, Y, Y_RANGE = "u", (0.0, 8.0), "lower.friction.scale", (0.6, 1.4)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=100, help="grid cells per axis")
    parser.add_argument("--workers", type=int, default=1, help="also time the grid on a pool")
    parser.add_argument("--scipy-rows", type=int, default=2, help="rows of the scipy grid run")
    args = parser.parse_args()
    p = Parameters.nominal()
    simulate(p, 1.0, 5.0)  # load the compiled kernels

    began = time.perf_counter()
    result = stability_map(p, X, X_RANGE, Y, Y_RANGE, quiet=True)
    t_map = time.perf_counter() - began
    print(f"stability map: {t_map:.2f} s ({len(result.curves)} curves, "
          f"{len(result.regions.regions)} regions); "
          + ", ".join(f"{k} {v:.2f} s" for k, v in result.timings.items()))

    began = time.perf_counter()
    single = stability_map(p, X, X_RANGE, Y, Y_RANGE, options=MapOptions(seed_rows=1),
                           quiet=True)
    t_single = time.perf_counter() - began
    print(f"  with one seed row (--seed-rows 1): {t_single:.2f} s "
          f"({len(single.curves)} curves)")

    plane = result.plane
    began = time.perf_counter()
    grid = compare_with_grid(plane, list(result.curves), result.regions,
                             (args.cells, args.cells), executor=SerialExecutor())
    t_grid = time.perf_counter() - began
    print(f"brute-force grid {args.cells} x {args.cells}, up and down, one process: "
          f"{t_grid:.1f} s; ratio {t_grid / t_map:.1f}x; {grid.disagree} of {grid.compared} "
          f"cells named differently from the curves ({grid.excluded} crossed by a curve); "
          f"{t_grid / t_single:.1f}x the one-seed-row map")
    if args.workers > 1:
        executor = ProcessExecutor(args.workers)
        began = time.perf_counter()
        compare_with_grid(plane, list(result.curves), result.regions,
                          (args.cells, args.cells), executor=executor)
        print(f"  the same grid on {args.workers} processes: "
              f"{time.perf_counter() - began:.1f} s")

    rows = grid_points(*Y_RANGE, args.cells)
    began = time.perf_counter()
    refined = sweep_map(p, np.arange(0.0, 8.0 + 1e-9, 0.4), Y, rows, direction="both",
                        options=SweepOptions(steady_state=SteadyStateOptions(t_max=1500.0),
                                             refine_tol=0.08), executor=SerialExecutor(),
                        quiet=True)
    t_refined = time.perf_counter() - began
    worst = 0.0
    for y, transition in refined.transitions:
        nearest = min(abs(float(np.interp(y, c.y, c.x)) - transition.value)
                      for c in result.curves if np.all(np.diff(c.y) > 0))
        worst = max(worst, nearest)
    print(f"refined sweeps, {args.cells} rows, up and down, one process: {t_refined:.1f} s; "
          f"ratio {t_refined / t_map:.1f}x; largest distance of a transition from a curve "
          f"{100 * worst / 8.0:.2f} % of the range")

    xs = grid_points(*X_RANGE, args.cells)
    ys = rows[np.linspace(0, args.cells - 1, args.scipy_rows).astype(int)]
    original = steady_state.Flow
    steady_state.Flow = ScipyFlow.using("RK45")
    try:
        began = time.perf_counter()
        sweep_map(p, xs, Y, ys, direction="both",
                  options=SweepOptions(steady_state=SteadyStateOptions(t_max=1500.0),
                                       refine_tol=0.0), executor=SerialExecutor(), quiet=True)
        t_rows = time.perf_counter() - began
    finally:
        steady_state.Flow = original
    t_scipy = t_rows * args.cells / args.scipy_rows
    print(f"scipy brute-force grid (RK45 flow, same sweeps): {t_rows:.1f} s for "
          f"{args.scipy_rows} rows, {t_scipy:.0f} s for all {args.cells} rows; ratio "
          f"{t_scipy / t_map:.0f}x")


if __name__ == "__main__":
    main()
