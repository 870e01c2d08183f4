"""Benchmark: the bifurcation diagram, and cycle continuation vs a scipy-driven baseline.

1. The whole nominal diagram over 0-5 V (equilibria, the cycle branch from B through D and E
   to C, all special points), timed on one core. Target: under 10 s.
2. One branch segment both ways, in the same run: N pseudo-arclength steps along the stable
   stick-slip branch from u = 1 V with the same continuation code, once with stickslip's
   compiled flow (monodromy from the variational equations with saltation jumps) and once with
   a plain scipy flow (``solve_ivp`` with terminal events, restarted at every mode change; the
   Jacobian by forward differences, which is how one would do it with scipy alone). Both at
   rtol 1e-10. Target ratio: >= 50x.

The scipy flow is ``bench/scipy_rig.py`` (through ``scipy_baseline.scipy_flow``), RK45 by
default (``--scipy-method DOP853`` for the eighth-order pair).

Run:  python bench/bench_diagram.py [--steps 10] [--scipy-method RK45|DOP853]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from stickslip import Parameters, bifurcation_diagram, periodic_orbit_from_simulation
from stickslip.analysis.continuation import (
    BranchPoint,
    ContinuationOptions,
    Evaluation,
    continue_branch,
    tangent_of,
)
from stickslip.analysis.cycle_branch import CycleProblem
from stickslip.analysis.periodic import scaled_residual

sys.path.insert(0, str(Path(__file__).parent))
from scipy_baseline import lower_acceleration, scipy_flow  # noqa: E402

RTOL, ATOL = 1e-10, 1e-12


class ScipyCycleProblem:
    """The shooting residual of CycleProblem, evaluated with the scipy flow and a
    forward-difference Jacobian (periodicity, phase condition omega_l' = 0, parameter u)."""

    def __init__(self, params: Parameters, method: str = "RK45") -> None:
        self.params = params
        self.method = method

    def _residual(self, y: np.ndarray) -> np.ndarray:
        p = self.params
        x0, period, u = y[:3], y[3], y[4]
        x_t, _, _ = scipy_flow(p, u, x0, period, rtol=RTOL, atol=ATOL, method=self.method)
        return np.concatenate([x_t - x0, [lower_acceleration(p, u, x0)]])

    def evaluate(self, y: np.ndarray) -> Evaluation:
        g = self._residual(y)
        jac = np.empty((4, 5))
        for i in range(5):
            h = 1e-7 * max(1.0, abs(y[i]))
            y_h = y.copy()
            y_h[i] += h
            jac[:, i] = (self._residual(y_h) - g) / h
        return Evaluation(g, jac, None)

    def residual_norm(self, y: np.ndarray, residual: np.ndarray) -> float:
        return scaled_residual(residual, y[:3])


def run_segment(problem, start_y, start_t, steps: int, ds: float):
    options = ContinuationOptions(ds=ds, ds_min=ds, ds_max=ds, tol=1e-7, max_points=steps + 1)
    start = BranchPoint(start_y, start_t, None, 0.0, 0)
    began = time.perf_counter()
    points, reason = continue_branch(problem, start, options=options)
    return time.perf_counter() - began, points, reason


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--ds", type=float, default=0.05)
    parser.add_argument("--scipy-method", choices=("RK45", "DOP853"), default="RK45",
                        help="solve_ivp method of the baseline (default RK45)")
    args = parser.parse_args()
    p = Parameters.nominal()

    bifurcation_diagram(p, 0.0, 5.0, quiet=True)  # warm the compiled kernels
    began = time.perf_counter()
    diagram = bifurcation_diagram(p, 0.0, 5.0, quiet=True)
    t_diagram = time.perf_counter() - began
    orbits = sum(len(c.orbits) for c in diagram.cycles)
    print(f"nominal diagram 0-5 V: {t_diagram:.2f} s on one core ({orbits} cycles, "
          f"{len(diagram.special_points)} special points: "
          f"{', '.join(sp.label for sp in diagram.special_points)})  (target < 10 s)")

    orbit = periodic_orbit_from_simulation(p, 1.0)
    y0 = np.concatenate([orbit.x0, [orbit.period, orbit.u]])
    ours = CycleProblem(p)
    t0 = tangent_of(ours.evaluate(y0).jacobian, np.eye(5)[4], np.ones(5))
    t_ours, pts_ours, _ = run_segment(ours, y0, t0, args.steps, args.ds)
    t_scipy, pts_scipy, _ = run_segment(ScipyCycleProblem(p, args.scipy_method), y0, t0,
                                        args.steps, args.ds)
    n = min(len(pts_ours), len(pts_scipy))
    diff = max(np.max(np.abs(a.y - b.y)) for a, b in zip(pts_ours[:n], pts_scipy[:n],
                                                         strict=True))
    print(f"branch segment: {args.steps} steps of ds = {args.ds} from u = 1 V "
          f"(to u = {pts_ours[-1].y[4]:.4f} V), rtol {RTOL:g}")
    print(f"  stickslip flow + variational equations : {t_ours:8.3f} s")
    label = f"  scipy solve_ivp {args.scipy_method} + FD Jacobian"
    print(f"{label:<41}: {t_scipy:8.3f} s")
    print(f"  agreement of the branch points (max abs): {diff:.2e}")
    print(f"  speed-up ratio scipy / stickslip        : {t_scipy / t_ours:8.1f}x  "
          "(target >= 50x)")


if __name__ == "__main__":
    main()
