"""Benchmark: uncertainty of the special points of the reference diagram (issue 17).

1. First-order sensitivities of all special points (A-E) to five parameters, from the points'
   defining systems, against the time of the diagram itself (target: <= 2x the diagram).
2. A Monte Carlo of the special points, 500 samples (five lower-disc parameters, each with
   a 2 % standard deviation: E moves by about 0.08 V), every point followed from the nominal
   one on its defining system, on all cores (target: <= 2 min on 2 cores).
3. The brute-force alternative a user would otherwise run: a full bifurcation diagram per
   sample (points labelled like the nominal ones), timed on a few samples and scaled to 500
   on the same cores; its points must equal the Monte Carlo's.
4. Why the homotopy: Newton's method from the nominal point straight at each sample's
   parameters (no predictor, no intermediate steps), and how many samples it loses.

Usage: python bench/bench_uncertainty.py [--samples 500] [--brute 6] [--workers N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import stickslip as ss
from stickslip.analysis.diagram import match_labels
from stickslip.analysis.periodic import ShootingOptions
from stickslip.errors import ConvergenceError, IntegrationError
from stickslip.maps.curves import problem_for
from stickslip.maps.plane import ParameterPlane
from stickslip.paths import ParameterPath
from stickslip.sweep.executors import make_executor
from stickslip.system import as_rig
from stickslip.uncertainty import Marginal, UncertainParameters, monte_carlo
from stickslip.uncertainty.montecarlo import HomotopyPath, point_seeds
from stickslip.uncertainty.sensitivity import corrected, point_tangents

PATHS = ("T_sl", "T_cl", "omega_sl", "k_theta", "b_l")
RELATIVE_STD = 0.02


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=500)
    parser.add_argument("--brute", type=int, default=6, help="samples of the brute force "
                        "(timed, then scaled to --samples)")
    parser.add_argument("--workers", type=int, default=None, help="worker processes")
    args = parser.parse_args()
    p = ss.Parameters.nominal()
    ss.bifurcation_diagram(p, 0.0, 5.0)  # warm the kernels
    began = time.perf_counter()
    diagram = ss.bifurcation_diagram(p, 0.0, 5.0)
    t_diagram = time.perf_counter() - began
    began = time.perf_counter()
    tangents = point_tangents(p, diagram, list(PATHS))
    t_sens = time.perf_counter() - began
    print(f"1. diagram {t_diagram:.2f} s; sensitivities of {len(tangents)} points to "
          f"{len(PATHS)} parameters {t_sens:.2f} s = {t_sens / t_diagram:.2f}x the diagram "
          "(target <= 2x)")

    uncertain = UncertainParameters(tuple(
        Marginal(q, "normal", getattr(p, q), RELATIVE_STD * abs(getattr(p, q)))
        for q in PATHS))
    seeds = point_seeds(p, diagram, list(PATHS), tangents=tangents)
    executor = make_executor(None, args.workers)
    try:
        if hasattr(executor, "warm"):
            executor.warm()
        began = time.perf_counter()
        result = monte_carlo(p, diagram, uncertain, args.samples, seed=0, executor=executor,
                             seeds=seeds, quiet=True)
        t_mc = time.perf_counter() - began
    finally:
        executor.close()
    failed = int(np.sum(~np.isfinite(result.values)))
    workers = getattr(executor, "workers", 1)
    print(f"2. Monte Carlo: {args.samples} samples in {t_mc:.1f} s on {workers} workers "
          f"({1e3 * t_mc * workers / args.samples:.0f} ms per sample and core), "
          f"{failed} points failed, {result.by_diagram()} samples needed their diagram "
          "(target <= 120 s on 2 cores)")
    for label in result.labels:
        stats = result.statistics(label)
        print(f"   {label}: {stats['mean']:.6g} +- {stats['std']:.3g} V "
              f"(Monte Carlo error of the std {stats['std_error_of_std']:.2g})")

    began = time.perf_counter()
    worst = 0.0
    for i in range(args.brute):
        q = p
        for k, path in enumerate(PATHS):
            q, _ = ParameterPath(path).set(q, None, float(result.samples[i, k]))
        brute = ss.bifurcation_diagram(q, 0.0, 5.0)
        found = {sp.label: sp.value for sp in match_labels(
            list(brute.special_points), list(diagram.special_points), 5.0)}
        for j, label in enumerate(result.labels):
            worst = max(worst, abs(found[label] - result.values[i, j]))
    per_diagram = (time.perf_counter() - began) / args.brute
    scaled = per_diagram * args.samples / workers
    print(f"3. brute force: {per_diagram:.2f} s per sample's diagram, {scaled:.0f} s for "
          f"{args.samples} samples on {workers} workers ({scaled / t_mc:.1f}x the Monte "
          f"Carlo); largest difference of its points from the Monte Carlo's {worst:.1e} V")

    lost = {t.label: 0 for t in tangents}
    n_plain = min(100, args.samples)
    for i in range(n_plain):
        values = tuple(float(v) for v in result.samples[i])
        nominal = tuple(float(getattr(p, q)) for q in PATHS)
        plane = ParameterPlane(as_rig(p), ParameterPath("u"),
                               HomotopyPath("homotopy", PATHS, nominal, values), (0.0, 5.0),
                               (0.0, 1.0))
        for t in tangents:
            z = np.concatenate([t.z, [1.0]])
            try:
                got, _ = corrected(problem_for(plane, t.kind, z, ShootingOptions()), z)
                j = result.labels.index(t.label)
                if abs(got[-2] - result.values[i, j]) > 1e-6:
                    lost[t.label] += 1
            except (ConvergenceError, IntegrationError, np.linalg.LinAlgError):
                lost[t.label] += 1
    print(f"4. Newton from the nominal point straight at the sample: lost of {n_plain} "
          "samples " + ", ".join(f"{k} {v}" for k, v in lost.items()))


if __name__ == "__main__":
    main()
