"""Benchmark: the start-up of a drill string described by its geometry (Well A) vs plain scipy.

``well-a`` (strings.md section 2: 2500 m of drill pipe and BHA, contact friction on every
inclined node, a top drive under the paper's PI; ``docs/strings.md``) from rest to 60 rpm,
with stickslip's default tolerances (rtol 1e-8, atol 1e-10):

1. **100 elements, 80 s** (the issue's case): ``stickslip.simulate`` (compiled,
   event-driven) against ``bench/scipy_rig.integrate`` with ``solve_ivp(method="DOP853")``
   and terminal events on the guards of every friction element and the motor torque's
   clipping (restarted at every mode change), the same chain and tolerances. Checked before
   timing: the same number of mode changes, the final states (relative difference), the bit
   speed at the end. Printed: best wall times (final state only), the ratio (target >= 100x),
   and the same run on the 8th-order pair (``pair="dp8"``, DOP853's; the default at rtol 1e-8
   is the 5th-order pair).
2. **cost per step** at 25, 50, 100 and 200 elements (``string.elements``), 80 s at 60 rpm,
   final state only: accepted steps, rejected steps, mode changes, wall time, time per
   accepted step and its ratio to 25 elements divided by N / 25 (<= 1: at most linear).
3. **the start-up study** of item 5 at 30, 60 and 180 rpm (80 s each, 50 Hz samples, the
   break-off re-simulated exactly): wall time (target <= 30 s).

Compilation is excluded (one warm-up call).

Run:  python bench/bench_string.py [--repeats 3] [--scipy-repeats 1] [--t-end 80]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import stickslip
from stickslip.rig import Rig

sys.path.insert(0, str(Path(__file__).parent))
from scipy_rig import integrate  # noqa: E402

RPM60 = 2 * np.pi  # rad/s
OPTIONS = stickslip.SolverOptions()  # rtol 1e-8, atol 1e-10
SIZES = (25, 50, 100, 200)
#: zero-duration mode changes the baseline accepts in a row: where several nodes stick at
#: one instant, each restart of solve_ivp meets the next node's guard at its start time
ZERO_DURATION = 2000


def best_of(repeats: int, call):
    times, out = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        out = call()
        times.append(time.perf_counter() - began)
    return min(times), statistics.median(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="stickslip runs (best)")
    parser.add_argument("--scipy-repeats", type=int, default=1, help="scipy runs (best)")
    parser.add_argument("--t-end", type=float, default=80.0, help="model time [s]")
    args = parser.parse_args()
    t_end = args.t_end
    rig = Rig.builtin("well-a")
    stickslip.simulate(rig, RPM60, 0.5)  # warm-up: compile or load the kernels
    print(f"well-a (100 elements, {sum(i.friction is not None for i in rig.inertias)} friction "
          f"elements, {rig.n} inertias + 1 controller state) from rest to 60 rpm, {t_end:g} s, "
          f"rtol {OPTIONS.rtol:g}, atol {OPTIONS.atol:g}, final state only")

    best, median, traj = best_of(args.repeats, lambda: stickslip.simulate(
        rig, RPM60, t_end, rate=None, options=OPTIONS))
    t_sc, _, run = best_of(args.scipy_repeats, lambda: integrate(
        rig, RPM60, t_end, rtol=OPTIONS.rtol, atol=OPTIONS.atol, method="DOP853",
        max_zero_duration=ZERO_DURATION))
    n = rig.n
    scale = np.maximum(np.abs(traj.x_final), 1e-6)
    diff = float(np.max(np.abs(run.x[:traj.x_final.size] - traj.x_final) / scale))
    same_events = len(traj.events) == len(run.event_times)
    bit_ss, bit_sc = traj.x_final[n - 1 + n - 1], run.x[n - 1 + n - 1]
    print(f"  agreement: mode changes {len(traj.events)} (stickslip) / {len(run.event_times)} "
          f"(scipy){'' if same_events else '  DIFFER'}; final states differ by {diff:.2e} "
          f"(relative, per state); bit speed at the end {bit_ss:.9g} / {bit_sc:.9g} rad/s")
    c = traj.counters
    print(f"  stickslip: {1e3 * best:8.1f} ms (median {1e3 * median:.1f}); {c['steps']} steps, "
          f"{c['rejected']} rejected, {c['rhs_evaluations']} rhs evaluations")
    print(f"  scipy DOP853 + events: {t_sc:8.2f} s; {run.segments} segments, {run.nfev} rhs "
          f"evaluations")
    print(f"  ratio scipy / stickslip: {t_sc / best:.1f}x (target >= 100x)")
    dp8 = dataclasses.replace(OPTIONS, pair="dp8")  # the 8th-order pair, as scipy's DOP853
    stickslip.simulate(rig, RPM60, 0.5, options=dp8)
    best8, _, traj8 = best_of(args.repeats, lambda: stickslip.simulate(
        rig, RPM60, t_end, rate=None, options=dp8))
    c8 = traj8.counters
    print(f"  stickslip, pair dp8: {1e3 * best8:8.1f} ms; {c8['steps']} steps, "
          f"{c8['rejected']} rejected, {c8['rhs_evaluations']} rhs evaluations, "
          f"{len(traj8.events)} mode changes; ratio {t_sc / best8:.1f}x")

    print()
    print(f"cost per step, 60 rpm, {t_end:g} s, final state only (best of {args.repeats})")
    print(f"{'N':>5} {'steps':>8} {'rejected':>8} {'mode ch.':>8} {'time':>9} {'per step':>10} "
          f"{'vs 25':>7} {'/(N/25)':>8}")
    base = None
    for size in SIZES:
        chain = rig.replace_path("string.elements", size)
        stickslip.simulate(chain, RPM60, 0.1)
        elapsed, _, tr = best_of(args.repeats, lambda chain=chain: stickslip.simulate(
            chain, RPM60, t_end, rate=None, options=OPTIONS))
        steps = tr.counters["steps"]
        per = elapsed / steps
        base = per if base is None else base
        print(f"{size:>5} {steps:>8} {tr.counters['rejected']:>8} {len(tr.events):>8} "
              f"{elapsed:>7.2f} s {1e6 * per:>7.2f} us {per / base:>6.2f}x "
              f"{per / base / (size / SIZES[0]):>8.2f}")
    print("(/(N/25) <= 1: the cost per step grows at most linearly with the element count)")

    print()
    from stickslip.studies.startup import startup_study

    elapsed, _, study = best_of(1, lambda: startup_study(rig, [30, 60, 180], t_end=t_end))
    print(f"start-up study, 30 60 180 rpm, {t_end:g} s each: {elapsed:.2f} s (target <= 30 s)")
    print(study.summary())


if __name__ == "__main__":
    main()
