"""Benchmark: the cycle machinery of issue 28, measured in one run.

1. Floquet multipliers of a product of segment monodromies: the periodic eigenvalue method
   against the plain product's ``eig`` (cost ratio, and the relative error of the smallest
   multiplier, 1e-10 beside 1e6, against the closed form of ``tests/test_floquet.py``).
2. One shooting evaluation (residual, Jacobian, orbit record) of a 4-DOF stick-slip cycle by
   single and by multiple shooting (cost ratio per Newton iteration).
3. The nominal two-disc diagram (the paper's Figure 7) and the ``oilwell-4dof`` diagram in
   ``bit.normal_force`` at 10 kN m seeded at 95 kN (wall time each; the issue's targets are
   about 1 s and 30 s on an idle machine).

Run:  python bench/bench_cycles.py [--skip-4dof]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from stickslip import Parameters, bifurcation_diagram
from stickslip.analysis.cycle_branch import CycleProblem
from stickslip.analysis.diagram import DiagramOptions
from stickslip.analysis.floquet import periodic_eigenvalues
from stickslip.analysis.multiple_shooting import (
    MultipleShootingProblem,
    segment_fractions,
)
from stickslip.analysis.periodic import find_periodic_orbit
from stickslip.paths import ParameterPath
from stickslip.rig import Rig
from stickslip.simulation.flow import Flow

sys.path.insert(0, str(Path(__file__).parent.parent / "tests"))
from test_floquet import REFERENCE, _segments  # noqa: E402

GUESS_X0 = [-14.3680801, -9.80811677, -8.75150521, 3.44009242, 2.43868812, 5.74244112,
            8.00513247]


def best_of(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        began = time.perf_counter()
        fn()
        times.append(time.perf_counter() - began)
    return min(times)


def floquet() -> None:
    factors = _segments(20)

    def plain() -> np.ndarray:
        product = np.eye(6)
        for a in factors:
            product = a @ product
        return np.linalg.eigvals(product)

    t_plain = best_of(plain)
    t_periodic = best_of(lambda: periodic_eigenvalues(factors))
    values = periodic_eigenvalues(factors).values
    p = plain()
    p = p[np.argsort(-np.abs(p))]
    err_periodic = abs(values[-1] - REFERENCE[-1]) / abs(REFERENCE[-1])
    err_plain = abs(p[-1] - REFERENCE[-1]) / abs(REFERENCE[-1])
    print(f"1. multipliers of 20 segments: periodic {t_periodic * 1e3:.2f} ms, plain eig "
          f"{t_plain * 1e3:.3f} ms (ratio {t_periodic / t_plain:.0f}); smallest (1e-10) "
          f"relative error: periodic {err_periodic:.1e}, plain {err_plain:.1e}")


def shooting() -> None:
    rig = Rig.builtin("oilwell-4dof")
    system, u = ParameterPath.on(rig, "bit.normal_force").set(rig, 10000.0,
                                                                91630.72876088318)
    orbit = find_periodic_orbit(system, u, GUESS_X0, 7.119398162752006)
    single = CycleProblem(system, "input", None)
    y1 = np.concatenate([orbit.x0, [orbit.period, u]])
    flow = Flow(system, u)
    run = flow.evolve(orbit.x0, orbit.period)
    fractions = segment_fractions(run, flow.model.n, orbit.period, 4)
    multiple = MultipleShootingProblem(system, "input", None, fractions, orbit.x0, u)
    ym = multiple.y_from_orbit(orbit.x0, orbit.period, u)
    t_single = best_of(lambda: single.evaluate(y1))
    t_multiple = best_of(lambda: multiple.evaluate(ym))
    print(f"2. one shooting evaluation of a 4-DOF stick-slip cycle: single {t_single * 1e3:.1f}"
          f" ms, multiple ({len(fractions)} segments) {t_multiple * 1e3:.1f} ms (ratio "
          f"{t_multiple / t_single:.2f})")


def diagrams(skip_4dof: bool) -> None:
    p = Parameters.nominal()
    bifurcation_diagram(p, 0.0, 5.0, quiet=True)  # warm
    t_nominal = best_of(lambda: bifurcation_diagram(p, 0.0, 5.0, quiet=True), repeat=3)
    print(f"3. nominal two-disc diagram (warm, best of 3): {t_nominal:.2f} s")
    if skip_4dof:
        return
    began = time.perf_counter()
    d = bifurcation_diagram(Rig.builtin("oilwell-4dof"), 60000.0, 140000.0,
                            parameter="bit.normal_force", u=10000.0,
                            options=DiagramOptions(seeds=(95000.0,)), quiet=True)
    elapsed = time.perf_counter() - began
    kinds = [f"{sp.label} {sp.kind} {sp.value:.3f}" for sp in d.special_points]
    orbits = sum(len(b.orbits) for b in d.cycles)
    print(f"   oilwell-4dof in bit.normal_force, seed at 95 kN: {elapsed:.1f} s, "
          f"{len(d.cycles)} cycle branches, {orbits} orbits; " + "; ".join(kinds))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-4dof", action="store_true")
    args = parser.parse_args()
    floquet()
    shooting()
    diagrams(args.skip_4dof)


if __name__ == "__main__":
    main()
