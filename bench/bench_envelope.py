"""Benchmark: the stick-slip-free envelope of three controllers against a plain grid.

The envelope (``stickslip control compare``: exact Hopf points, up/down chained sweeps of the
weight on bit refined by bisection to 0.5 % of the range, the down sweeps carried along the
set-points) of the stiff PI, SoftTorque and ZTorque on ``oilwell-4dof-topdrive``, 20 set-points
in 1-16 rad/s, weight on bit 40-200 kN, on all cores (target: <= 2 min on 2 cores). Against
the brute force a user would otherwise run: a plain grid at the envelope's resolution (201
values of the weight on bit, chained down sweeps from the same starts, no refinement) at a few
set-points, timed and scaled to all 20, and the boundaries both find (they must agree to the
grid's spacing).

Usage: python bench/bench_envelope.py [--grid-speeds 2] [--workers N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from stickslip._progress import Progress
from stickslip.control import controller_rig, stick_slip_envelope
from stickslip.control.envelope import ENVELOPE_STEADY_STATE
from stickslip.paths import ParameterPath
from stickslip.rig import Rig
from stickslip.sweep.chained import SweepOptions, run_chained
from stickslip.sweep.executors import make_executor
from stickslip.sweep.steady_state import settle
from stickslip.sweep.store import ResultStore
from stickslip.vocabulary import Regime

CONTROLLERS = ("stiff", "soft", "ztorque")
SPEEDS = np.linspace(1.0, 16.0, 20)
RANGE = (40e3, 200e3)
PARAMETER = "bit.normal_force"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--grid-speeds", type=int, default=2,
                        help="set-points of the plain grid (timed, then scaled to 20)")
    parser.add_argument("--workers", type=int, default=None, help="worker processes")
    args = parser.parse_args()
    rig = Rig.builtin("oilwell-4dof-topdrive")
    executor = make_executor(None, args.workers)
    try:
        began = time.perf_counter()
        env = stick_slip_envelope(rig, CONTROLLERS, SPEEDS, value_range=RANGE,
                                  executor=executor, quiet=True)
        t_env = time.perf_counter() - began
        print(env.summary())
        print(f"\nenvelope: {t_env:.1f} s for {len(CONTROLLERS)} controllers x {SPEEDS.size} "
              f"set-points, {env.counters['runs']} runs (target <= 120 s on 2 cores)")

        # the plain grid at the envelope's resolution, at set-points where it found a boundary
        values = np.linspace(*RANGE, 201)
        options = SweepOptions(steady_state=ENVELOPE_STEADY_STATE, refine_tol=0.0)
        picked = [k for k in range(SPEEDS.size)
                  if all(c.boundary[k].bracket is not None for c in env.controllers[:2])]
        picked = picked[:args.grid_speeds]
        grid_time, grid_runs, worst = 0.0, 0, 0.0
        for k in picked:
            speed = float(SPEEDS[k])
            rows = [(f"{name}@{speed}/", controller_rig(rig, name)) for name in CONTROLLERS]
            starts = []
            for _, system in rows:  # the stick-slip state at the top of the range
                top, u = ParameterPath.on(system, PARAMETER).set(system, speed, RANGE[1])
                s = settle(top, u, options=ENVELOPE_STEADY_STATE)
                starts.append(s.x if s.regime == Regime.STICK_SLIP.value else None)
            store = ResultStore(None, {})
            t0 = time.perf_counter()
            results = run_chained(list(rows), PARAMETER, speed, values, "down", starts, options,
                                  executor, store, Progress("grid", quiet=True))
            grid_time += time.perf_counter() - t0
            grid_runs += store.computed
            for name, (points, _) in zip(CONTROLLERS, results, strict=True):
                ss = [p.value for p in points if p.state.regime == Regime.STICK_SLIP.value]
                grid_value = min(ss) if ss else None
                b = env.controller(name).boundary[k]
                text = "-" if grid_value is None else f"{grid_value:.6g}"
                envelope_value = "-" if b.value is None else f"{b.value:.6g}"
                if grid_value is not None and b.value is not None:
                    worst = max(worst, abs(grid_value - b.value))
                print(f"  {name:>8} at {speed:.4g} rad/s: envelope {envelope_value} N "
                      f"({b.kind}), plain grid {text} N")
        if picked:
            scaled = grid_time / len(picked) * SPEEDS.size
            print(f"\nplain grid (201 values, down, no refinement): {grid_time:.1f} s for "
                  f"{len(picked)} set-point(s), {grid_runs} runs; scaled to {SPEEDS.size} "
                  f"set-points {scaled:.0f} s = {scaled / t_env:.1f}x the envelope; largest "
                  f"difference of the boundaries {worst:.0f} N (grid spacing "
                  f"{values[1] - values[0]:.0f} N)")
    finally:
        executor.close()


if __name__ == "__main__":
    main()
