"""Benchmark: cost per step of the compiled simulator against the length of the chain.

A drill string lumped into N = 2, 5, 10, 20, 50 inertias, built with ``stickslip.rig``: the
string of the ``oilwell-4dof`` rig (pipes and collars, 3532.25 kg m^2 in all; the series
stiffness of its three springs, 288.9 N m/rad) cut into N - 1 uniform segments, each spring
``k = (N - 1) k_string`` with Kelvin-Voigt damping ``c = 0.2 k`` (the ratio c/k of the
oilwell springs), the segments' inertia lumped on the nodes (half a segment at each end); the
top is a rotary table held at Omega = 2 rad/s (a ``speed`` drive: the classical stick-slip
set-up, in which a stuck bit is always wound up until it breaks free), the bottom carries the
oilwell bit (471.97 kg m^2, damping 50 N m s/rad, its Stribeck law scaled by W_ob R_b). Steady
sliding at 2 rad/s lies on the falling part of the bit's law, so every chain settles into
stick-slip, whose period converges as N grows (printed, as a check that the chains are the
same physical string).

Each chain is simulated for the same model time (300 s from rest, rtol 1e-9, atol 1e-12,
no dense output, so that the time is the integration's own); printed: the median wall time,
the accepted steps (``traj.counters["steps"]``) and the time per accepted step, with its
ratio to N = 2 and that ratio divided by N / 2 (<= 1: the cost per step grows at most
linearly with N), and the time per evaluation of the right-hand side. Compilation is excluded
(one warm-up call); the fixed cost of a call (about 0.15 ms) is included. N = 2 costs about as
much per step as N = 5 or more: a quarter of its steps are rejected (each accepted step
carries more stages) and its mode changes are denser among its few steps.

Run:  python bench/bench_chain.py [--repeats 11] [--t-end 300]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import stickslip
from stickslip.rig import Drive, Inertia, Rig, Spring

SIZES = (2, 5, 10, 20, 50)
TOP_SPEED = 2.0  # rad/s, the input of the speed drive
DAMPING_RATIO = 0.2  # c / k of every spring [s]


def lumped_string(n: int) -> Rig:
    """The oilwell-4dof string lumped into ``n`` >= 2 inertias (see the module docstring)."""
    oilwell = Rig.builtin("oilwell-4dof")
    table, bit = oilwell.inertias[0], oilwell.inertias[-1]
    string_J = sum(i.J for i in oilwell.inertias[1:-1])
    string_k = 1.0 / sum(1.0 / s.k for s in oilwell.springs)
    segment = string_J / (n - 1)
    inertias = [Inertia("table", table.J + segment / 2)]
    inertias += [Inertia(f"pipe{j}", segment) for j in range(1, n - 1)]
    inertias.append(Inertia("bit", bit.J + segment / 2, damping=bit.damping,
                            friction=bit.friction, normal_force=bit.normal_force,
                            radius=bit.radius))
    k = (n - 1) * string_k
    return Rig(name=f"string-{n}", inertias=tuple(inertias),
               springs=tuple(Spring(k, DAMPING_RATIO * k) for _ in range(n - 1)),
               drive=Drive("speed"),
               description=f"oilwell-4dof string in {n - 1} segments, top at constant speed")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=11)
    parser.add_argument("--t-end", type=float, default=300.0)
    args = parser.parse_args()
    print(f"lumped drill strings, top at {TOP_SPEED:g} rad/s, {args.t_end:g} s from rest, "
          f"rtol 1e-9, atol 1e-12, no dense output; median of {args.repeats} runs")
    print(f"{'N':>4} {'states':>6} {'steps':>7} {'rejected':>8} {'rhs/step':>8} "
          f"{'mode ch.':>8} {'period':>8} {'time':>10} {'per step':>10} {'vs N=2':>7} "
          f"{'/(N/2)':>7} {'per rhs':>9}")
    base = None
    for n in SIZES:
        rig = lumped_string(n)
        stickslip.simulate(rig, TOP_SPEED, 1.0)  # warm-up (compile or load the kernels)
        times = []
        traj = None
        for _ in range(args.repeats):
            began = time.perf_counter()
            traj = stickslip.simulate(rig, TOP_SPEED, args.t_end, rtol=1e-9, atol=1e-12,
                                      rate=None)
            times.append(time.perf_counter() - began)
        assert traj is not None
        elapsed = statistics.median(times)
        c = traj.counters
        per_step = elapsed / c["steps"]
        base = per_step if base is None else base
        sticks = [e.time for e in traj.events if e.to_mode == "stick"
                  and e.time > args.t_end / 3]
        period = f"{np.mean(np.diff(sticks)):6.2f} s" if len(sticks) > 1 else "   -    "
        print(f"{n:>4} {2 * n:>6} {c['steps']:>7} {c['rejected']:>8} "
              f"{c['rhs_evaluations'] / c['steps']:>8.2f} {len(traj.events):>8} {period:>8} "
              f"{1e3 * elapsed:>7.2f} ms {1e6 * per_step:>7.2f} us {per_step / base:>6.2f}x "
              f"{per_step / base / (n / 2):>7.2f} "
              f"{1e9 * elapsed / c['rhs_evaluations']:>6.0f} ns")
    print("(period: mean time between the bit's stick phases after the first third; "
          "/(N/2) <= 1 means at most linear growth of the cost per step; per rhs: the wall "
          "time divided by the right-hand-side evaluations, all costs included)")


if __name__ == "__main__":
    main()
