"""The ``startup`` command: a drill string from rest to set-point speeds, against the
paper's closed forms (:mod:`stickslip.studies.startup`)."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import RIG_HELP, SET_HELP, add_command, bounded, emit, setting, within_budget


def add_commands(sub: Any) -> None:
    """Add startup to the subparsers ``sub``."""
    p = add_command(sub, "startup", _cmd_startup,
                    help="start a drill string from rest to set-point speeds",
                    description="Start a rig with a top drive (or a speed-driven top) from "
                    "rest to each set-point, a step or a ramp: the break-off time and torque, "
                    "whether it settles or stick-slips, and over the settled second half the "
                    "period, surface-torque and bit-speed ranges and the stuck fraction, next "
                    "to the closed forms of Aarsnes & Shor (2018).")
    p.add_argument("--rig", metavar="NAME|FILE", required=True, help=RIG_HELP +
                   "; e.g. well-a")
    p.add_argument("--rpm", type=bounded(""), nargs="+", required=True, metavar="RPM",
                   help="set-points [rpm] (> 0), one run each")
    p.add_argument("--ramp", type=bounded(""), metavar="S", help="ramp the set-point over S "
                   "seconds (default: a step at t = 0)")
    p.add_argument("--t-end", type=bounded("model_time"), default=80.0, metavar="T",
                   help="simulated time of each run [s] (default 80; the second half is "
                   "taken as settled)")
    p.add_argument("--rate", type=bounded("samples"), default=50.0,
                   help="samples per second of the ranges and the figure [Hz] (default 50)")
    p.add_argument("--set", type=setting, action="append", default=[], dest="settings",
                   metavar="PATH=VALUE", help=SET_HELP)
    p.add_argument("--json", metavar="FILE", help="write the study as JSON")
    p.add_argument("--plot", metavar="FILE", help="write surface torque and bit speed against "
                   "time with the closed forms (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def _cmd_startup(args: argparse.Namespace) -> int:
    from ..errors import InputError
    from ..studies.startup import startup_study
    from ._common import load_system

    system = load_system(args, input_from="the set-points are --rpm")
    if args.ramp is not None and not args.ramp < args.t_end:
        raise InputError(f"--ramp {args.ramp:g} s must be below --t-end {args.t_end:g} s")
    within_budget("the model time (--t-end x set-points)", args.t_end * len(args.rpm),
                  "model_time", "give fewer set-points or a shorter --t-end")
    within_budget("the output samples (--t-end x --rate x set-points)",
                  args.t_end * args.rate * len(args.rpm), "samples", "lower --rate")
    study = startup_study(system, args.rpm, ramp=args.ramp, t_end=args.t_end, rate=args.rate)
    return emit(study, json=args.json, plot=args.plot, quiet=args.quiet,
                after=[f"  wrote {path}" for path in (args.json, args.plot) if path])
