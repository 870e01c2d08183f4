"""Benchmark: stickslip's compiled event-driven simulator vs plain scipy ``solve_ivp``.

The same work both ways, in the same run, from rest, rtol 1e-9, atol 1e-12, output at 100 Hz,
every stick/slip transition located:

1. the reference set-up (Table 1) at u = 1 V for 300 s (stick-slip of the lower disc);
2. the ``oilwell-4dof`` rig at T_m = 10 000 N m for 200 s (stick-slip of the bit).

The baseline is ``bench/scipy_rig.py``: an independent plain-scipy implementation of the same
set-valued chain model (reduced dynamics in stick, terminal events on the guards of the
current modes, restarts with the same transition rule), with ``solve_ivp`` methods RK45 (the
same Dormand-Prince 5(4) pair as stickslip) and DOP853 (eighth order: fewer steps at this
tolerance, the better scipy choice, hence the target). Printed: median times of repeats
(compilation excluded by one warm-up call), the ratios scipy / stickslip (target >= 100x
against DOP853, issue 13), the number of mode changes both ways, and the agreement of the
final states and of all output samples, and the final-state error of each run against
scipy DOP853 at rtol 1e-13 (with stickslip's agreement at that tolerance: both codes converge
to the same solution, so the differences at rtol 1e-9 are truncation errors).

stickslip runs each case twice: with ``pair="auto"`` (the 8th-order Dormand-Prince 8(5,3) pair
at this tolerance, the pair DOP853 uses) and with the 5th-order pair, and prints the ratio of
each.

Run:  python bench/bench_simulate.py [--repeats 21] [--scipy-repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import stickslip
from stickslip import Parameters
from stickslip.rig import Rig
from stickslip.simulation.options import choose_pair

sys.path.insert(0, str(Path(__file__).parent))
from scipy_rig import integrate  # noqa: E402

RTOL, ATOL, RATE = 1e-9, 1e-12, 100.0
TIGHT = (1e-13, 1e-15)  # tolerances of the accuracy reference


def median_time(func: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Median wall time [s] of ``repeats`` calls, and the last result."""
    times = []
    result = None
    for _ in range(repeats):
        began = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - began)
    return statistics.median(times), result


def compare(title: str, systems: list[tuple[str, Parameters | Rig]], u: float, t_end: float,
            repeats: int, scipy_repeats: int) -> None:
    """Time stickslip on each of ``systems`` (the same model) and the scipy baseline on the
    first, and print the ratios and the agreement."""
    print(f"{title}, {t_end:g} s from rest, rtol {RTOL:g}, atol {ATOL:g}, output {RATE:g} Hz")
    reference = None
    t_ref = 0.0
    t_pair: dict[str, float] = {}
    for label, system in systems:
        for pair in ("auto", "dp5"):
            options = stickslip.SolverOptions(rtol=RTOL, atol=ATOL, pair=pair)
            stickslip.simulate(system, u, 1.0, options=options)  # warm-up: load the kernels
            t_ours, traj = median_time(lambda s=system, o=options: stickslip.simulate(
                s, u, t_end, rate=RATE, options=o), repeats)
            c = traj.counters
            name = f"{label}, {pair}" + (f" = {choose_pair('auto', RTOL)}" if pair == "auto"
                                          else "")
            print(f"  stickslip ({name:<28}): {1e3 * t_ours:9.2f} ms  ({c['steps']} steps, "
                  f"{c['rejected']} rejected, {c['rhs_evaluations']} rhs evaluations, "
                  f"{len(traj.events)} mode changes)")
            t_pair.setdefault(pair, t_ours)
            if reference is None:
                reference, t_ref = traj, t_ours
    assert reference is not None
    system = systems[0][1]
    finals = {"stickslip": reference.x_final}
    for method in ("RK45", "DOP853"):
        t_scipy, run = median_time(lambda m=method: integrate(
            system, u, t_end, method=m, rtol=RTOL, atol=ATOL, t_eval=reference.t),
            scipy_repeats)
        final = np.max(np.abs(run.x - reference.x_final))
        same_times = run.t_out.shape == reference.t.shape and np.array_equal(run.t_out,
                                                                             reference.t)
        samples = (np.max(np.abs(run.states_out[:, :-1] - reference.states))
                   if same_times else np.nan)
        n_ev = len(reference.events)
        events = f"{run.event_times.size} mode changes"
        if run.event_times.size == n_ev and n_ev:
            ours = np.array([e.time for e in reference.events])
            events += f" (times agree to {np.max(np.abs(run.event_times - ours)):.1e} s)"
        print(f"  scipy solve_ivp {method:<6} + events  : {1e3 * t_scipy:9.2f} ms  "
              f"({run.nfev} rhs evaluations, {run.segments} segments, {events})")
        print(f"      ratio scipy {method} / stickslip : {t_scipy / t_ref:7.1f}x (auto), "
              f"{t_scipy / t_pair['dp5']:7.1f}x (dp5)"
              + ("  (target >= 100x)" if method == "DOP853" else ""))
        print(f"      agreement (max abs): final state {final:.2e}, all {reference.t.size} "
              f"samples {samples:.2e}")
        finals[method] = run.x
    # whose error is it: both codes at tight tolerances, as a reference for the final state
    tight = integrate(system, u, t_end, method="DOP853", rtol=TIGHT[0], atol=TIGHT[1]).x
    ours_tight = stickslip.simulate(system, u, t_end, rtol=TIGHT[0], atol=TIGHT[1],
                                    rate=None).x_final
    errors = ", ".join(f"{name} {np.max(np.abs(x - tight)):.1e}" for name, x in finals.items())
    print(f"  final-state error against scipy DOP853 at rtol {TIGHT[0]:g}, atol {TIGHT[1]:g} "
          f"(stickslip there agrees to {np.max(np.abs(ours_tight - tight)):.1e}): {errors}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21, help="stickslip runs (median)")
    parser.add_argument("--scipy-repeats", type=int, default=5, help="scipy runs (median)")
    args = parser.parse_args()
    compare("reference set-up (Table 1), u = 1 V",
            [("Parameters", Parameters.nominal()), ('Rig.builtin("paper")', Rig.builtin("paper"))],
            1.0, 300.0, args.repeats, args.scipy_repeats)
    print()
    compare("oilwell-4dof, T_m = 10 000 N m", [("oilwell-4dof", Rig.builtin("oilwell-4dof"))],
            10_000.0, 200.0, args.repeats, args.scipy_repeats)


if __name__ == "__main__":
    main()
