"""Benchmark: the time of ``stickslip reproduce``, warm and cold, stage by stage.

Each run is a fresh process (``python -m stickslip.cli reproduce --out DIR --quiet``):

1. cold: with an empty ``NUMBA_CACHE_DIR`` (a fresh install as far as compiled code goes:
   the first run compiles the kernels, the report's second process then finds them cached);
2. warm: again on that cache.

Printed: the wall time of each run, the stages' own times from the report's
``data/summary.json`` (the friction studies run in a second process, concurrently with the
stages listed before them; the stages' times therefore add up to more than the wall time),
and the difference cold - warm (the compilation the first run pays). Targets (issue 31):
warm <= 30 s, cold <= 60 s on a 2-core machine.

Run:  python bench/bench_reproduce.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(out: Path, cache: Path, quick: bool) -> tuple[float, dict[str, float]]:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    argv = [sys.executable, "-m", "stickslip.cli", "reproduce", "--out", str(out), "--quiet"]
    if quick:
        argv.append("--quick")
    began = time.perf_counter()
    subprocess.run(argv, env=env, check=True)
    wall = time.perf_counter() - began
    summary = json.loads((out / "data" / "summary.json").read_text())
    return wall, summary["timings_seconds"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the report's --quick variant")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="stickslip-bench-reproduce-") as tmp:
        cache = Path(tmp) / "numba-cache"
        cache.mkdir()
        results = {}
        for label in ("cold", "warm"):
            wall, stages = run(Path(tmp) / label, cache, args.quick)
            results[label] = wall
            print(f"{label} reproduce{' --quick' if args.quick else ''}: {wall:6.1f} s wall "
                  f"(targets: warm <= 30 s, cold <= 60 s)")
            print("    stages: " + ", ".join(f"{k} {v:.1f} s" for k, v in stages.items()))
        print(f"compilation paid by the first run: {results['cold'] - results['warm']:.1f} s "
              "(target <= 30 s)")


if __name__ == "__main__":
    main()
