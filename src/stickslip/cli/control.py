"""The ``control`` commands: top-drive controllers compared by their stick-slip-free
envelopes (``control compare``)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..errors import InputError
from ._common import add_command, add_executor_options, add_system, emit, finite_float, load_system

#: set-points of an envelope by default
DEFAULT_SPEEDS = 20


def add_commands(sub: Any) -> None:
    """Add control (with its subcommands) to the subparsers ``sub``."""
    p = sub.add_parser("control", help="top-drive speed controllers and stick-slip",
                       description="Closed loops of a rig's top drive under speed control "
                       "(stiff PI, SoftTorque, ZTorque, the reference's observer-based LQR or "
                       "the rig's own controller): where each keeps the string free of "
                       "stick-slip.")
    csub = p.add_subparsers(dest="control_command", required=True)
    _add_compare(csub)


def _add_compare(sub: Any) -> None:
    c = add_command(sub, "compare", _cmd_compare,
                    help="stick-slip-free envelopes of several controllers on one figure",
                    description="For each controller and set-point speed, the lowest value "
                    "of --param (the weight on bit by default) at which stick-slip exists: "
                    "the closed loop's Hopf point exactly, stick-slip by up/down chained "
                    "sweeps of exact simulations refined by bisection. JSON: {controllers: "
                    "[{name, boundary: [{speed, value, kind, hopf, bracket, onset}]}]}.")
    add_system(c, params=None)
    c.add_argument("--controllers", default="stiff,soft,ztorque", metavar="NAME[,NAME...]",
                   help="stiff, soft, soft-tuned (f_t at the first torsional mode), "
                   "ztorque, lqr (the reference's observer-based LQR), own (the rig's "
                   "controller); default stiff,soft,ztorque")
    c.add_argument("--speed", required=True, nargs=2, type=finite_float, metavar=("A", "B"),
                   help="range of set-point speeds [rad/s]")
    c.add_argument("--speeds", type=int, default=DEFAULT_SPEEDS, metavar="N",
                   help=f"set-points in --speed, evenly spaced (default {DEFAULT_SPEEDS})")
    c.add_argument("--param", default="bit.normal_force", metavar="PATH",
                   help="the vertical axis: a parameter path (default bit.normal_force [N])")
    c.add_argument("--range", required=True, nargs=2, type=finite_float, metavar=("C", "D"),
                   help="range of --param (its unit)")
    c.add_argument("--values", type=int, default=9, metavar="N",
                   help="grid values of each sweep of --param (default 9; transitions are "
                   "refined between them)")
    c.add_argument("--refine-tol", type=finite_float, metavar="W", help="final bracket width "
                   "of a boundary (default 0.5 %% of the range)")
    add_executor_options(c, "the sweeps", "finished runs")
    c.add_argument("--json", metavar="FILE", help="write the envelopes as JSON")
    c.add_argument("--plot", metavar="FILE", help="write the figure (.png, .svg, .pdf)")
    c.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _cmd_compare(args: argparse.Namespace) -> int:
    import numpy as np

    from ..control.envelope import stick_slip_envelope
    from ..sweep.executors import make_executor

    if args.rig is None:
        raise InputError("--rig is required: a rig with a controlled drive (e.g. "
                         "oilwell-4dof-topdrive)")
    system = load_system(args, input_from="the set-points are its --speed range")
    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    if not names:
        raise InputError("--controllers names no controller")
    if not 1 <= args.speeds <= 1000:
        raise InputError(f"--speeds must lie in [1, 1000], not {args.speeds}")
    a, b = args.speed
    if args.speeds > 1 and not 0 < a < b:
        raise InputError(f"--speed {a:g} {b:g} must be increasing positive set-points [rad/s]")
    if args.resume and not args.store:
        raise InputError("--resume needs --store (the file the runs were stored in)")
    speeds = [a] if args.speeds == 1 else np.linspace(a, b, args.speeds).tolist()
    executor = make_executor(args.scheduler, args.workers)
    try:
        result = stick_slip_envelope(system, names, speeds, parameter=args.param,
                                     value_range=tuple(args.range), n_values=args.values,
                                     refine_tol=args.refine_tol, executor=executor,
                                     store_path=args.store, resume=args.resume,
                                     quiet=args.quiet)
    finally:
        executor.close()
    code = emit(result, json=args.json, plot=args.plot, quiet=args.quiet)
    unsettled = [f"{c.name} at {p.speed:g} rad/s" for c in result.controllers
                 for p in c.boundary if p.kind == "unsettled"]
    if unsettled and not args.quiet:
        print(f"stickslip control compare: warning: no located boundary for "
              f"{', '.join(unsettled)} (runs did not settle)", file=sys.stderr)
    return code
