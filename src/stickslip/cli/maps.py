"""The ``map`` command: stability maps in two parameters (curves of special points and the
regions between them), optionally over a brute-force grid."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..errors import ConvergenceError, InputError
from ._common import (
    BYTES_PER_RUN,
    add_command,
    add_executor_options,
    add_system,
    emit,
    finite_float,
    fixed_input,
    load_system,
    within_memory,
)


def add_commands(sub: Any) -> None:
    """Add map to the subparsers ``sub``."""
    p = add_command(sub, "map", _cmd_map,
                    help="stability map: where stick-slip begins and ends in two parameters",
                    description="Follow every codimension-one point of the diagram in --x "
                    "(sticking threshold, Hopf points, folds, discontinuous folds, grazings, "
                    "folds and period doublings of cycles) as a curve in the plane of --x and "
                    "--y by pseudo-arclength continuation of its defining system, and name "
                    "the regions between the curves (permanent stick, stable equilibrium, "
                    "stick-slip, coexistence, ...). With --grid, a brute-force map of up/down "
                    "sweeps is drawn underneath and compared cell by cell.")
    add_system(p)
    p.add_argument("--x", required=True, metavar="PATH", help="horizontal axis: a parameter "
                   "path (input or u, a Table 1 name, lower.friction.scale, bit.normal_force, "
                   "...)")
    p.add_argument("--x-range", required=True, nargs=2, type=finite_float, metavar=("A", "B"),
                   help="range of --x (its units)")
    p.add_argument("--y", required=True, metavar="PATH", help="vertical axis: a parameter path")
    p.add_argument("--y-range", required=True, nargs=2, type=finite_float, metavar=("C", "D"),
                   help="range of --y (its units)")
    p.add_argument("--input", type=finite_float, metavar="U", help="the fixed input when "
                   "neither axis is the input")
    p.add_argument("--kinds", metavar="KIND[,KIND...]", help="follow only these point kinds "
                   "(e.g. hopf,discontinuous_fold; default every kind the diagram finds)")
    p.add_argument("--grid", nargs=2, type=int, metavar=("NX", "NY"), help="also a "
                   "brute-force map of up/down sweeps on NX x NY cells, drawn underneath")
    p.add_argument("--seed-rows", type=int, choices=(1, 3), default=3, help="seed diagrams at "
                   "the start value of --y only (1) or also at both ends of its range (3, "
                   "default: catches curves that do not cross the start value)")
    p.add_argument("--resolution", type=int, default=240, metavar="N",
                   help="raster cells per axis of the regions (default 240)")
    add_executor_options(p, "the grid", "the grid's steady states")
    p.add_argument("--json", metavar="FILE", help="write curves and regions as JSON")
    p.add_argument("--plot", metavar="FILE", help="write the map (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _cmd_map(args: argparse.Namespace) -> int:
    from ..maps.assemble import MapOptions, stability_map
    from ..sweep.executors import make_executor

    system = load_system(args)
    if not 8 <= args.resolution <= 4000:
        raise InputError(f"--resolution must lie in [8, 4000], not {args.resolution}")
    kinds = None
    if args.kinds is not None:
        kinds = tuple(k.strip() for k in args.kinds.split(",") if k.strip())
        if not kinds:
            raise InputError("--kinds names no kind")
    grid = tuple(args.grid) if args.grid else None
    if grid is not None:
        within_memory(f"the grid's {grid[0] * grid[1]} steady states",
                      grid[0] * grid[1] * BYTES_PER_RUN, "use a coarser --grid")
    if (args.store or args.resume) and grid is None:
        raise InputError("--store and --resume belong to --grid")
    if args.resume and not args.store:
        raise InputError("--resume needs --store (the file the grid was stored in)")
    executor = make_executor(args.scheduler, args.workers) if grid else None
    result = stability_map(system, args.x, tuple(args.x_range), args.y, tuple(args.y_range),
                           u=fixed_input(args), kinds=kinds, grid=grid, executor=executor,
                           grid_store=args.store, resume=args.resume,
                           options=MapOptions(seed_rows=args.seed_rows,
                                              resolution=args.resolution),
                           quiet=args.quiet)
    code = emit(result, json=args.json, plot=args.plot, quiet=args.quiet)
    failed = [f for f in result.failures if f.startswith("curve of")]
    if failed or not result.curves:
        reason = "; ".join(failed) if failed else "no curve could be followed"
        print(f"stickslip map: error: {reason} (what was computed is written)",
              file=sys.stderr)
        return ConvergenceError.exit_code
    return code
