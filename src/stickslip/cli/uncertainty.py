"""The ``uncertainty`` command: confidence bands on the special points of a diagram from
identified parameters (``--fit``) or given distributions (``--distributions``), and the
probability of stick-slip along the input or over a map."""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import InputError
from ._common import (
    add_command,
    add_executor_options,
    add_system,
    bounded,
    check_outputs,
    emit,
    finite_float,
    load_system,
)

#: Monte Carlo samples by default (the issue's benchmark size)
DEFAULT_SAMPLES = 500


def add_commands(sub: Any) -> None:
    """Add uncertainty to the subparsers ``sub``."""
    p = add_command(sub, "uncertainty", _cmd_uncertainty,
                    help="confidence bands on where stick-slip begins and ends",
                    description="Propagate the uncertainty of identified parameters (--fit: "
                    "the JSON of stickslip identify --json) or of given distributions "
                    "(--distributions: a TOML file) to every special point of the diagram "
                    "(A-E on the reference set-up): first-order sensitivities from the "
                    "points' defining systems, Monte Carlo by following each point from the "
                    "nominal one, or both; with --grid or --map, the probability of a stable "
                    "stick-slip cycle and of a stable equilibrium. JSON: special_points "
                    "[{label, kind, value, std, quantiles: {0.025, 0.5, 0.975}, "
                    "sensitivities: {path: d}}] (std_linear with --method both), "
                    "probability.")
    add_system(p)
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--fit", metavar="FIT.json", help="the JSON of stickslip identify "
                        "--json (estimates, standard errors, correlation)")
    source.add_argument("--distributions", metavar="F.toml", help="distributions per "
                        "parameter path (normal, lognormal, uniform, truncated_normal) with "
                        "an optional [correlation]; see docs/uncertainty.md")
    p.add_argument("--range", type=finite_float, nargs=2, metavar=("A", "B"),
                   help="the input range of the diagram (default 0 5 V on the reference "
                   "set-up; required with --rig)")
    p.add_argument("--samples", type=bounded("draws", integer=True, low=2, inclusive=True),
                   default=DEFAULT_SAMPLES,
                   help=f"Monte Carlo samples (default {DEFAULT_SAMPLES})")
    p.add_argument("--method", choices=("linear", "monte-carlo", "both"), default="both",
                   help="first-order propagation, Monte Carlo, or both (default)")
    p.add_argument("--seed", type=int, default=0, help="seed of the samples (default 0)")
    p.add_argument("--grid", type=bounded("points", integer=True, low=2, inclusive=True),
                   metavar="N", help="probability of stick-slip at N inputs over --range")
    p.add_argument("--map", nargs=4, metavar=("PATH", "LOW", "HIGH", "N"),
                   help="probability over a map: the input (--grid values, default 21) "
                   "against N values of PATH in [LOW, HIGH]")
    add_executor_options(p, "the samples", "finished samples")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.add_argument("--plot", metavar="FILE", help="write the figure (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _map_option(text: list[str] | None) -> tuple[str, float, float, int] | None:
    if text is None:
        return None
    name, low, high, count = text
    try:
        lo, hi, n = finite_float(low), finite_float(high), int(count)
    except (argparse.ArgumentTypeError, ValueError):
        raise InputError(f"--map {' '.join(text)}: expected PATH LOW HIGH N (numbers, N an "
                         "integer)") from None
    if n < 2 or n > 200:
        raise InputError(f"--map: N = {n} must lie in [2, 200]")
    return name, lo, hi, n


def _fitted_system(args: argparse.Namespace, uncertain: Any, no_input: str) -> Any:
    """The system of ``--fit``: the fitted one the fit's JSON records, whole (its layout and
    every number it held fixed); ``--params``/``--rig`` may name it again, and must then be
    that system in every number the fit did not estimate.

    Raises
    ------
    InputError
        For a file that records no system without ``--params``/``--rig``, a ``--params`` or
        ``--rig`` that is another system, or ``--set`` (the estimates hold for the numbers
        they were fitted with).
    """
    if args.settings:
        name, value = args.settings[0]
        raise InputError(f"--set {name}={value:g} with --fit: the fit's estimates hold for "
                         f"the system they were fitted on, which {args.fit} records; fit the "
                         "changed system again, or give its distributions (--distributions)")
    given = args.params is not None or args.rig is not None
    named = load_system(args, input_from=no_input) if given else None
    if uncertain.system is None and named is None:
        raise InputError(f"{args.fit} does not record the fitted system (a file of an older "
                         "stickslip, or written by hand): name it with --params or --rig")
    option = "--rig" if args.rig is not None else "--params"
    return uncertain.system_for(named, f"{option} {args.params or args.rig}")


def _cmd_uncertainty(args: argparse.Namespace) -> int:
    from ..sweep.executors import make_executor
    from ..system import table_names
    from ..uncertainty import UncertainParameters
    from ..uncertainty.propagate import propagate

    check_outputs(args.json, args.store, figures=[args.plot])
    if args.resume and not args.store:
        raise InputError("--resume needs --store (the file the samples were stored in)")
    no_input = "the input is the axis of the diagram (--range)"
    if args.fit:
        uncertain = UncertainParameters.from_fit(args.fit)
        system = _fitted_system(args, uncertain, no_input)
    else:
        system = load_system(args, input_from=no_input)
        uncertain = UncertainParameters.from_toml(args.distributions)
    if args.range is None and not table_names(system):
        raise InputError(f"{'--rig' if args.rig else 'a rig'} needs the range of the input: "
                         "--range A B (in the rig's input unit, see stickslip rig show)")
    u_range = tuple(args.range) if args.range is not None else (0.0, 5.0)
    map_y = _map_option(args.map)
    parallel = args.method != "linear" and (args.workers != 1 or args.scheduler)
    executor = make_executor(args.scheduler, args.workers) if parallel else None
    try:
        if executor is not None and hasattr(executor, "warm"):
            executor.warm()
        result = propagate(system, uncertain, u_range, method=args.method,
                           n_samples=args.samples, seed=args.seed, grid=args.grid,
                           map_y=map_y, executor=executor, store_path=args.store,
                           resume=args.resume, quiet=args.quiet)
    finally:
        if executor is not None:
            executor.close()
    return emit(result, json=args.json, plot=args.plot, quiet=args.quiet)
