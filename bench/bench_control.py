"""Benchmark: closed-loop simulation of a top drive under speed control vs plain scipy.

The built-in rig ``oilwell-4dof-topdrive`` (the 4-DOF oilwell string whose top inertia is a
top drive under a stiff PI speed controller, motor torque clipped to [0, 50 kN m]) over 200 s
from rest, with stickslip's default tolerances (``SolverOptions()``: rtol 1e-8, atol 1e-10)
and output at 100 Hz, in four cases:

1. stiff PI at the set-point 4 rad/s (stick-slip of the bit);
2. stiff PI at 12 rad/s (smooth drilling after the first breakaway);
3. the SoftTorque controller (``Controller("soft")``) at 4 rad/s;
4. the ZTorque controller (``Controller("ztorque")``) at 4 rad/s.

Both ways integrate the exact set-valued closed loop with every mode change located: the
bit's stick/slip switching and the clipping of the motor torque (free, clip-high, clip-low).
stickslip is ``stickslip.simulate`` (compiled, event-driven). The baseline is
``bench/scipy_rig.py``: an independent plain-scipy implementation of the same model (the
controller's (A, B, C, D) from ``Controller.state_space``, the clip modes and the bit's
stick/slip as terminal events of ``solve_ivp(method="DOP853")``, restarted at every event),
the method a careful user would choose.

Printed per case: the agreement checked before any timing (mode changes and stick events of
the bit both ways, the final state, the bit speed at t = 200 s to 1e-4 relative, and the
100 Hz samples of the bit speed), the best (and median) wall time of ``--repeats`` warm
stickslip runs and the best of ``--scipy-repeats`` scipy runs, with 100 Hz output and with the
final state only, and the ratios scipy / stickslip (the issue's target: >= 100x against
DOP853 + events); then a summary of one 200-s simulation per controller, and the cold start:
importing stickslip and running the first closed-loop simulation in a fresh process whose
numba cache is an empty temporary directory (the approach of ``bench_compile.py``), then the
same on the cache it wrote.

Run:  python bench/bench_control.py [--repeats 21] [--scipy-repeats 2] [--quick] [--no-cold]
"""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import stickslip
from stickslip.control import Controller
from stickslip.rig import Rig

sys.path.insert(0, str(Path(__file__).parent))
from bench_compile import run as run_process  # noqa: E402
from bench_compile import show  # noqa: E402
from scipy_rig import STICK, integrate  # noqa: E402

RIG = "oilwell-4dof-topdrive"
T_END, RATE = 200.0, 100.0
OPTIONS = stickslip.SolverOptions()  # the defaults: rtol 1e-8, atol 1e-10
RTOL, ATOL = OPTIONS.rtol, OPTIONS.atol
BIT_TOLERANCE = 1e-4  # relative agreement of the bit speed at T_END asked for

FIRST_CLOSED_LOOP = f"""
import json, time
began = time.perf_counter()
import stickslip
rig = stickslip.Rig.builtin({RIG!r})
imported = time.perf_counter()
stickslip.simulate(rig, 4.0, {T_END!r})
first = time.perf_counter()
stickslip.simulate(rig, 4.0, {T_END!r})
second = time.perf_counter()
print(json.dumps({{"import": imported - began, "first": first - imported,
                  "second": second - first}}))
"""


def with_controller(rig: Rig, kind: str) -> Rig:
    """The rig with another controller kind on its top drive (the kind's tuning rule)."""
    return dataclasses.replace(rig, drive=dataclasses.replace(rig.drive,
                                                              controller=Controller(kind)))


def timings(func: Callable[[], Any], repeats: int) -> tuple[float, float, Any]:
    """Best and median wall time [s] of ``repeats`` calls, and the last result."""
    times = []
    result = None
    for _ in range(repeats):
        began = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - began)
    return min(times), statistics.median(times), result


def agreement(rig: Rig, traj: Any, run: Any) -> bool:
    """Print how stickslip's trajectory and the scipy run (100 Hz samples) agree; True if
    the mode changes, stick events and final bit speed agree."""
    bit = rig.monitored
    name = rig.names[bit]
    ours_stick = sum(1 for e in traj.events if e.disc == name and e.to_mode == "stick")
    theirs_stick = int(np.sum((run.event_info[:, 0] == bit) & (run.event_info[:, 2] == STICK)))
    n_ours, n_theirs = len(traj.events), run.event_times.size
    events = (f"mode changes {n_ours} / {n_theirs} (stickslip / scipy), bit stick events "
              f"{ours_stick} / {theirs_stick}")
    if n_ours == n_theirs and n_ours:
        times = np.array([e.time for e in traj.events])
        events += f", event times agree to {np.max(np.abs(run.event_times - times)):.1e} s"
    print(f"  agreement: {events}")
    x_ours, x_theirs = traj.x_final, run.x
    final = np.max(np.abs(x_theirs - x_ours))
    relative = np.max(np.abs(x_theirs - x_ours) / np.maximum(np.abs(x_ours), 1.0))
    w0 = rig.n - 1
    b_ours, b_theirs = float(x_ours[w0 + bit]), float(x_theirs[w0 + bit])
    scale = max(abs(b_ours), abs(b_theirs))
    b_rel = abs(b_theirs - b_ours) / scale if scale > 0 else 0.0
    same_times = run.t_out.shape == traj.t.shape and np.array_equal(run.t_out, traj.t)
    samples = (np.max(np.abs(run.states_out[:, w0 + bit] - traj.speeds[:, bit]))
               if same_times else np.nan)
    print(f"             final state (twists, speeds, controller states) max abs diff "
          f"{final:.1e} (relative to max(|x|, 1): {relative:.1e}); bit speed at "
          f"{T_END:g} s {b_ours:.9g} / {b_theirs:.9g} rad/s (relative diff {b_rel:.1e}); "
          f"bit speed over all {traj.t.size} samples max abs diff {samples:.1e} rad/s")
    ok = n_ours == n_theirs and ours_stick == theirs_stick and b_rel <= BIT_TOLERANCE
    print(f"             {'AGREE' if ok else 'DISAGREE'} (same mode changes and stick events, "
          f"bit speed to {BIT_TOLERANCE:g} relative)")
    return ok


def compare(label: str, rig: Rig, u: float, repeats: int, scipy_repeats: int
            ) -> tuple[bool, dict[str, Any]]:
    """Check the agreement, then time both ways with 100 Hz output and with the final state
    only; print and return the numbers."""
    kind = rig.drive.controller.kind
    print(f"{label}: {kind} controller, set-point {u:g} rad/s, {T_END:g} s from rest")
    stickslip.simulate(rig, u, 1.0)  # warm-up: load (or compile) the kernels

    def ours(rate: float | None) -> Any:
        return stickslip.simulate(rig, u, T_END, rtol=RTOL, atol=ATOL, rate=rate)

    reference = ours(RATE)

    def theirs(t_eval: Any) -> Any:
        return integrate(rig, u, T_END, method="DOP853", rtol=RTOL, atol=ATOL, t_eval=t_eval)

    began = time.perf_counter()
    check = theirs(reference.t)
    first_scipy = time.perf_counter() - began
    ok = agreement(rig, reference, check)
    out: dict[str, Any] = {"label": label, "kind": kind, "u": u, "ok": ok}
    for what, rate, t_eval in (("100 Hz output", RATE, reference.t),
                               ("final state only", None, None)):
        best, median, traj = timings(lambda r=rate: ours(r), repeats)
        if scipy_repeats == 1 and t_eval is not None:
            t_scipy, run = first_scipy, check  # the agreement run was the timed one
        else:
            t_scipy, _, run = timings(lambda te=t_eval: theirs(te), scipy_repeats)
        c = traj.counters
        print(f"  {what}:")
        print(f"    stickslip.simulate            : best {1e3 * best:8.2f} ms, median "
              f"{1e3 * median:8.2f} ms of {repeats}  ({c['steps']} steps, {c['rejected']} "
              f"rejected, {c['rhs_evaluations']} rhs evaluations, {c['events']} events)")
        print(f"    scipy solve_ivp DOP853 + events: best {1e3 * t_scipy:8.2f} ms of "
              f"{scipy_repeats}  ({run.nfev} rhs evaluations, {run.segments} segments)")
        print(f"    ratio scipy DOP853 / stickslip: {t_scipy / best:7.1f}x (on the median "
              f"{t_scipy / median:.1f}x; target >= 100x)")
        key = "output" if rate is not None else "final"
        out[key] = (best, median, t_scipy, traj)
    output_cost = out["output"][0] - out["final"][0]
    samples = out["output"][3].t.size
    print(f"  stickslip's cost of the {samples} output samples: {1e3 * output_cost:.2f} ms "
          f"({1e6 * output_cost / samples:.2f} us per sample)")
    return ok, out


def cold_start() -> None:
    """The first closed-loop simulation in a fresh process on an empty numba cache, then
    again on the cache it wrote (``bench_compile.py``'s approach)."""
    root = Path(tempfile.mkdtemp(prefix="stickslip-bench-control-"))
    try:
        print(f"cold start: import stickslip, Rig.builtin({RIG!r}), the first "
              f"stickslip.simulate(rig, 4.0, {T_END:g}) and a second one, in a fresh process "
              f"(NUMBA_CACHE_DIR under {root})")
        python = [sys.executable, "-c", FIRST_CLOSED_LOOP]
        cold, done = run_process(python, root)
        inner_cold = show("  cold (empty numba cache)    ", cold, done, root,
                          target="  (target of issue 13: <= 20 s for a first simulate)")
        warm, done = run_process(python, root)
        inner_warm = show("  warm (the cache just written)", warm, done, root)
        if inner_cold and inner_warm:
            print(f"  compilation in the first simulate: about "
                  f"{inner_cold['first'] - inner_warm['first']:.1f} s (cold first "
                  f"{inner_cold['first']:.2f} s - warm first {inner_warm['first']:.2f} s)")
    finally:
        shutil.rmtree(root, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21, help="stickslip runs (best)")
    parser.add_argument("--scipy-repeats", type=int, default=2, help="scipy runs (best)")
    parser.add_argument("--quick", action="store_true",
                        help="5 stickslip runs, 1 scipy run per case")
    parser.add_argument("--no-cold", action="store_true", help="skip the cold start")
    args = parser.parse_args()
    repeats = 5 if args.quick else max(args.repeats, 1)
    scipy_repeats = 1 if args.quick else max(args.scipy_repeats, 1)
    print(f"{RIG}: closed loop, {T_END:g} s from rest, rtol {RTOL:g}, atol {ATOL:g} "
          f"(stickslip's defaults), output {RATE:g} Hz unless said")
    stiff = Rig.builtin(RIG)
    cases = [("1", stiff, 4.0), ("2", stiff, 12.0),
             ("3", with_controller(stiff, "soft"), 4.0),
             ("4", with_controller(stiff, "ztorque"), 4.0)]
    results = []
    all_ok = True
    for label, rig, u in cases:
        print()
        ok, out = compare(label, rig, u, repeats, scipy_repeats)
        all_ok &= ok
        results.append(out)
    print()
    print(f"summary: one {T_END:g}-s closed-loop simulation (best warm wall time, 100 Hz "
          f"output / final state only; scipy DOP853 + events with 100 Hz output)")
    for out in results:
        best, _, t_scipy, traj = out["output"]
        best_final = out["final"][0]
        print(f"  {out['label']}. {out['kind']:<8} {out['u']:4g} rad/s: stickslip "
              f"{1e3 * best:7.2f} ms / {1e3 * best_final:7.2f} ms, scipy {1e3 * t_scipy:8.1f} "
              f"ms, ratio {t_scipy / best:6.1f}x / {out['final'][2] / best_final:6.1f}x; "
              f"{len(traj.events)} mode changes; {'agree' if out['ok'] else 'DISAGREE'}")
    if not args.no_cold:
        print()
        cold_start()
    if not all_ok:
        print("\nWARNING: stickslip and the scipy baseline disagree in at least one case")
        sys.exit(1)


if __name__ == "__main__":
    main()
