"""Benchmark: cold start, the compilation of the kernels on the first run after an install.

Each measurement is a fresh Python process whose numba cache is a temporary directory
(``NUMBA_CACHE_DIR``: numba then reads and writes its cache there only, not the in-tree
``__pycache__`` that ``stickslip._compiled`` manages, so an empty directory is a fresh
install as far as compiled code goes):

1. cold: the first ``stickslip simulate --u 1 --t-end 1 --quiet`` with an empty cache
   (target of issue 13: <= 20 s, with one line on stderr saying the kernels are compiled
   once);
2. warm: the same command again with the cache the first run wrote (must be fast, which also
   shows that the cold run really compiled into that directory);
3. the first ``stickslip.simulate`` of ``oilwell-4dof`` (T_m = 10 kN m, 200 s, rtol 1e-9) in a
   new process on that warm cache, and
4. the same on an empty cache of its own (the cold start through the Python API).

Printed: wall times of the processes (interpreter start and imports included), the import /
first call / second call split measured inside the Python processes, the number of cache
files written, and everything printed on stderr.

Run:  python bench/bench_compile.py [--keep]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI_ARGS = ["simulate", "--u", "1", "--t-end", "1", "--quiet"]

FIRST_SIMULATE = """
import json, time
began = time.perf_counter()
import stickslip
from stickslip.rig import Rig
rig = Rig.builtin("oilwell-4dof")
imported = time.perf_counter()
stickslip.simulate(rig, 10000.0, 200.0, rtol=1e-9, atol=1e-12)
first = time.perf_counter()
stickslip.simulate(rig, 10000.0, 200.0, rtol=1e-9, atol=1e-12)
second = time.perf_counter()
print(json.dumps({"import": imported - began, "first": first - imported,
                  "second": second - first}))
"""


def cli_command() -> list[str]:
    """The installed ``stickslip`` console script beside this interpreter, else
    ``python -m stickslip.cli``."""
    script = Path(sys.executable).parent / "stickslip"
    if script.exists():
        return [str(script), *CLI_ARGS]
    return [sys.executable, "-m", "stickslip.cli", *CLI_ARGS]


def run(command: list[str], cache: Path) -> tuple[float, subprocess.CompletedProcess[str]]:
    """Wall time [s] and result of ``command`` with NUMBA_CACHE_DIR = cache."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    began = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
    return time.perf_counter() - began, done


def cache_files(cache: Path) -> int:
    """Number of numba index and data files under ``cache``."""
    return sum(1 for p in cache.rglob("*") if p.suffix in (".nbi", ".nbc"))


def show(label: str, elapsed: float, done: subprocess.CompletedProcess[str], cache: Path,
         *, target: str = "") -> dict[str, float] | None:
    """Print one measurement; returns the child's own timings if it printed them."""
    print(f"{label}: {elapsed:7.2f} s (exit code {done.returncode}; {cache_files(cache)} cache "
          f"files in the cache directory){target}")
    inner = None
    if done.stdout.strip().startswith("{"):
        inner = json.loads(done.stdout.strip().splitlines()[-1])
        print(f"    inside the process: import {inner['import']:.2f} s, first simulate "
              f"{inner['first']:.2f} s, second simulate {1e3 * inner['second']:.1f} ms")
    elif done.stdout.strip():
        print("    stdout: " + done.stdout.strip().replace("\n", "\n            "))
    stderr = done.stderr.strip()
    print("    stderr: " + (stderr.replace("\n", "\n            ") if stderr else "(nothing)"))
    return inner


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", action="store_true", help="keep the cache directories")
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="stickslip-bench-compile-"))
    try:
        cli_cache, api_cache = root / "cli", root / "api"
        cli_cache.mkdir()
        api_cache.mkdir()
        command = cli_command()
        shown = " ".join([Path(command[0]).name, *command[1:]])
        print(f"command: {shown}; NUMBA_CACHE_DIR under {root}")
        cold, done = run(command, cli_cache)
        show("1. cold CLI simulate (empty cache)       ", cold, done, cli_cache,
             target="  (target <= 20 s)")
        warm, done = run(command, cli_cache)
        show("2. warm CLI simulate (same cache)        ", warm, done, cli_cache)
        python = [sys.executable, "-c", FIRST_SIMULATE]
        elapsed, done = run(python, cli_cache)
        show("3. first oilwell-4dof simulate, warm cache", elapsed, done, cli_cache)
        elapsed, done = run(python, api_cache)
        show("4. first oilwell-4dof simulate, cold cache", elapsed, done, api_cache,
             target="  (target <= 20 s)")
        verdict = ("compiled from scratch: the warm run is "
                   f"{cold / warm:.0f}x faster" if warm < 0.5 * cold else
                   "WARNING: the warm run is not much faster; the cold run may have used "
                   "another cache")
        print(f"check: {verdict}")
    finally:
        if args.keep:
            print(f"(cache directories kept under {root})")
        else:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
