"""Commands over many steady states or diagrams: ``sweep`` (1-D sweeps and 2-D maps) and
``study`` (the paper's friction studies)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ._common import (
    BYTES_PER_RUN,
    WORKERS,
    add_command,
    add_params,
    add_system,
    add_voltage_range,
    bounded,
    emit,
    finite_float,
    fixed_input,
    grid,
    load_params,
    load_system,
    values,
    within_memory,
    work_factor,
)

if TYPE_CHECKING:
    from ..sweep.chained import SweepResult
    from ..sweep.grid import SweepMap



def add_commands(sub: Any) -> None:
    """Add sweep and study to the subparsers ``sub``."""
    _add_sweep(sub)
    _add_study(sub)


# -- sweep ---------------------------------------------------------------------------------
def _add_sweep(sub: Any) -> None:
    p = add_command(sub, "sweep", _cmd_sweep,
                    help="brute-force sweep of steady states (up/down, maps)",
                    description="Apply each voltage (or parameter value), wait for the "
                    "steady state, classify it and step on, as on the rig; transitions are "
                    "refined. With --param and a voltage range: a 2-D behaviour map. With "
                    "--rig: any rig, swept in --param (default: the input) over --values.")
    add_system(p)
    add_voltage_range(p)
    p.add_argument("--step", type=finite_float, default=0.05, help="voltage step [V]")
    p.add_argument("--direction", choices=("up", "down", "both"), default="both",
                   help="sweep direction(s) (default both: reveals coexistence)")
    p.add_argument("--param", metavar="NAME", help="also sweep this parameter (2-D map), or "
                   "only it at the fixed voltage --u; with --rig any parameter path, "
                   "default input")
    p.add_argument("--values", nargs="+", metavar="V", help="values of --param: numbers or "
                   "one start:stop:step")
    p.add_argument("--u", type=finite_float, help="fixed voltage [V] for a 1-D sweep of --param")
    p.add_argument("--input", type=finite_float, metavar="U", help="the fixed input (drive's "
                   "value) for a 1-D sweep of --param; the same as --u")
    p.add_argument("--refine", type=finite_float, default=1e-3, metavar="TOL",
                   help="refine transitions to this width (0: off; default 1e-3)")
    p.add_argument("--t-max", type=bounded("model_time"), default=3000.0,
                   help="longest simulation per steady state [s]")
    p.add_argument("--scheduler", metavar="local|ADDRESS", help="run on Dask: 'local' starts a "
                   "LocalCluster, else the address of a scheduler (tcp://host:8786)")
    p.add_argument("--workers", type=WORKERS, help="worker processes (default: all cores; 1: "
                   "in-process)")
    p.add_argument("--out", metavar="FILE.csv", help="write the steady states as CSV; results "
                   "are stored incrementally in FILE.csv.store.jsonl for --resume")
    p.add_argument("--json", metavar="FILE", help="write points and transitions as JSON")
    p.add_argument("--plot", metavar="FILE", help="write a figure (.png, .svg, .pdf)")
    p.add_argument("--overlay", action="store_true",
                   help="draw the continuation diagram under the sweep")
    p.add_argument("--resume", action="store_true", help="continue an interrupted sweep from "
                   "the store of --out (nothing finished is recomputed)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def _cmd_sweep(args: argparse.Namespace) -> int:
    from ..sweep.chained import SweepOptions, sweep
    from ..sweep.executors import make_executor
    from ..sweep.grid import sweep_map
    from ..sweep.steady_state import SteadyStateOptions

    params = load_system(args)
    fixed = fixed_input(args)
    if args.resume and not args.out:
        raise InputError("--resume needs --out (the store lives beside the output file)")
    if (args.param is None) != (args.values is None) and not (args.rig and args.values):
        raise InputError("--param and --values go together")
    rig_values = None
    if args.rig:
        rig_values = _rig_sweep(args, params, fixed)
    elif not (args.step > 0 and args.u_max > args.u_min):
        raise InputError("need --step > 0 and --u-max > --u-min")
    _check_memory(args, rig_values)
    store = Path(args.out + ".store.jsonl") if args.out else None
    options = SweepOptions(steady_state=SteadyStateOptions(t_max=args.t_max),
                           refine_tol=args.refine)
    executor = make_executor(args.scheduler, args.workers)
    common: dict[str, Any] = dict(options=options, executor=executor, store_path=store,
                                  resume=args.resume, quiet=args.quiet)
    try:
        result: SweepResult | SweepMap
        if rig_values is not None:
            name, swept, u = rig_values
            result = sweep(params, swept, parameter=name, u=u, direction=args.direction,
                           **common)
        elif args.param and fixed is None:
            # a map holds one direction per cell: the default "both" runs the up sweeps only
            result = sweep_map(params, grid(args.u_min, args.u_max, args.step), args.param,
                               values(args.values),
                               direction="up" if args.direction == "both" else args.direction,
                               **common)
        elif args.param:
            result = sweep(params, values(args.values), parameter=args.param, u=fixed,
                           direction=args.direction, **common)
        else:
            result = sweep(params, grid(args.u_min, args.u_max, args.step),
                           direction=args.direction, **common)
    finally:
        executor.close()

    def overlaid(path: str) -> None:
        """The sweep over the continuation diagram, computed only when drawn."""
        from ..analysis.diagram import bifurcation_diagram

        if rig_values is not None:
            name, swept, u = rig_values
            diagram = bifurcation_diagram(params, swept[0], swept[-1], parameter=name, u=u,
                                          quiet=True)
        else:
            diagram = bifurcation_diagram(params, args.u_min, args.u_max, quiet=True)
        result.plot(path, diagram=diagram)

    overlay = args.overlay and (rig_values is not None or not args.param)
    return emit(result, files=[(args.out, result.to_csv)], json=args.json, plot=args.plot,
                draw=overlaid if overlay else None, quiet=args.quiet)


def _check_memory(args: argparse.Namespace, rig_values: Any) -> None:
    """Refuse, before any work, a sweep whose steady states would not fit under the
    process's address-space limit (:func:`._common.within_memory`)."""
    if rig_values is not None:
        runs = len(rig_values[1])
    elif args.param is not None:
        runs = len(values(args.values)) * (
            1 if fixed_input(args) is not None else len(grid(args.u_min, args.u_max, args.step)))
    else:
        runs = len(grid(args.u_min, args.u_max, args.step))
    runs *= 2 if args.direction == "both" else 1
    within_memory(f"the sweep's {runs} steady states", runs * BYTES_PER_RUN,
                  "use fewer values or a larger step")


def _rig_sweep(args: argparse.Namespace, system: Any, fixed: float | None
               ) -> tuple[str, list[float], float | None]:
    """``(path, values, fixed input)`` of a sweep with ``--rig``: ``--param`` (default the
    input) over ``--values`` (the voltage grid of --u-min, --u-max and --step is the
    reference set-up's).

    Raises
    ------
    InputError
        For no ``--values``, an unknown path, a parameter path without ``--input`` or the
        input path with it.
    """
    from ..paths import ParameterPath

    if args.values is None:
        raise InputError("--rig needs the swept values: --values V ... or start:stop:step "
                         "(of --param, default the input, in its unit)")
    name = args.param or "input"
    path = ParameterPath.on(system, name)
    if path.is_input:
        if fixed is not None:
            raise InputError("--input/--u is the fixed input of a sweep in another parameter; "
                             "the swept values of the input are --values")
        return name, values(args.values), None
    if fixed is None:
        raise InputError(f"--param {name} needs the fixed input: --input U (a 2-D map over the "
                         "input is available for the reference set-up without --rig)")
    return name, values(args.values), fixed


# -- friction studies ----------------------------------------------------------------------
def _add_study(sub: Any) -> None:
    p = add_command(sub, "study", _cmd_study, help="the paper's friction studies (section 4.2)",
                    description="Vary one characteristic of the lower-disc friction curve "
                    "(very-low-velocity part, negative damping, viscous level) and compare "
                    "the bifurcation diagrams (Figures 8-10): one diagram per curve (3), each "
                    "over --u-min..--u-max. A curve whose stick-slip goes on beyond --u-max "
                    "is computed again on a range widened upwards by its width at a time, "
                    "up to --u-limit, to find where stick-slip ends (at most 100 diagrams; "
                    "a terminal shows the progress and each widening).")
    p.add_argument("study", choices=("low-velocity", "negative-damping", "viscous"))
    add_params(p)
    add_voltage_range(p)
    p.add_argument("--u-limit", type=finite_float, default=None, metavar="U",
                   help="widen the range of a curve whose stick-slip goes on up to U [V] "
                   "(default --u-min + 4 (--u-max - --u-min); --u-max: never widen)")
    p.add_argument("--json", metavar="FILE", help="write members and special points as JSON")
    p.add_argument("--plot", metavar="FILE", help="write the figure (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _cmd_study(args: argparse.Namespace) -> int:
    from ..studies.friction_study import MAX_DIAGRAMS, run_study

    if not args.u_max > args.u_min:
        raise InputError(f"need --u-max > --u-min (got {args.u_min:g} and {args.u_max:g})")
    result = run_study(load_params(args.params), args.study, args.u_min, args.u_max,
                       quiet=args.quiet, u_limit=args.u_limit,
                       max_diagrams=MAX_DIAGRAMS * work_factor())
    return emit(result, json=args.json, plot=args.plot, quiet=args.quiet)
