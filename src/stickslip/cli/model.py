"""Commands on the model itself: ``simulate``, ``params show|write``, ``equilibria`` and
``diagram``."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ._common import (
    add_command,
    add_params,
    add_system,
    add_voltage_range,
    bounded,
    emit,
    finite_float,
    fixed_input,
    load_params,
    load_system,
    trajectory_bytes,
    voltage_range,
    within_budget,
    within_memory,
)

if TYPE_CHECKING:
    from ..paths import ParameterPath
    from ..rig import Rig


def add_commands(sub: Any) -> None:
    """Add simulate, params, equilibria and diagram to the subparsers ``sub``."""
    _add_simulate(sub)
    _add_params(sub)
    _add_equilibria(sub)
    _add_diagram(sub)


# -- simulate ------------------------------------------------------------------------------
def _add_simulate(sub: Any) -> None:
    p = add_command(sub, "simulate", _cmd_simulate,
                    help="simulate the set-up (or a rig) at a constant input",
                    description="Simulate the drill-string model (exact event-driven "
                    "stick-slip by default) and write the trajectory as CSV or a plot. "
                    "With --rig, any torsional chain at the drive's value --input.")
    p.add_argument("--u", type=finite_float, help="input voltage [V] (required, or --input)")
    p.add_argument("--input", type=finite_float, metavar="V",
                   help="the drive's value (voltage [V], torque [N m] or speed [rad/s]; the "
                   "same as --u on the reference set-up)")
    p.add_argument("--t-end", type=bounded("model_time"), required=True,
                   help="final time [s] (> 0)")
    add_system(p)
    p.add_argument("--method", choices=("event", "switch", "smooth"), default="event",
                   help="exact event-driven model (default), Leine's switch model, or smoothed")
    p.add_argument("--eps", type=bounded("", low=1e-9, inclusive=True), default=1e-3,
                   help="band / smoothing width [rad/s] for switch and smooth (default 1e-3)")
    p.add_argument("--rate", type=bounded("samples"), default=100.0,
                   help="output sampling rate [Hz] (default 100)")
    p.add_argument("--rtol", type=finite_float, default=1e-8, help="relative tolerance")
    p.add_argument("--atol", type=finite_float, default=1e-10, help="absolute tolerance")
    p.add_argument("--pair", choices=("auto", "dp5", "dp8"), default="auto",
                   help="Runge-Kutta pair: Dormand-Prince 5(4), 8(5,3), or auto (default: "
                   "8(5,3) at rtol <= 1e-9 on a rig with smooth friction laws)")
    p.add_argument("--x0", type=finite_float, nargs="+", metavar="X",
                   help="initial twists [rad] then speeds [rad/s]: ALPHA OMEGA_U OMEGA_L on "
                   "the reference set-up, 2N - 1 numbers for a rig of N inertias (default: "
                   "rest)")
    p.add_argument("--out", metavar="traj.csv", help="write the samples as CSV")
    p.add_argument("--plot", metavar="traj.png", help="write a figure (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ..simulation import simulate

    system = load_system(args)
    u = fixed_input(args)
    if u is None:
        raise InputError("the following arguments are required: --u (or --input)")
    within_budget("the output samples (--t-end x --rate)", args.t_end * args.rate, "samples",
                  "lower --rate or --t-end")
    within_memory("the trajectory (--t-end x --rate samples)",
                  trajectory_bytes(args.t_end * args.rate, system.n), "lower --rate or --t-end")
    from ..simulation.options import SolverOptions

    traj = simulate(system, u, args.t_end, x0=args.x0,
                    method=args.method, rtol=args.rtol, atol=args.atol, rate=args.rate,
                    eps=args.eps, options=SolverOptions(pair=args.pair))
    return emit(traj, files=[(args.out, traj.to_csv)], plot=args.plot, quiet=args.quiet,
                after=[f"  wrote {path}" for path in (args.out, args.plot) if path])


# -- params --------------------------------------------------------------------------------
def _add_params(sub: Any) -> None:
    p = sub.add_parser("params", help="show or write parameter files",
                       description="Show a parameter set or write Table 1 as a TOML file.")
    psub = p.add_subparsers(dest="params_command", required=True)
    show = add_command(psub, "show", _cmd_params_show, help="print the parameters with units")
    add_params(show)
    write = add_command(psub, "write", _cmd_params_write,
                        help="write a parameter file (Table 1 by default)")
    write.add_argument("path", metavar="FILE.toml", help="file to write")
    add_params(write, help="copy (and validate) this file")


def _cmd_params_show(args: argparse.Namespace) -> int:
    params = load_params(args.params)
    source = args.params or "Table 1 (nominal: 20.5 N, ondina oil 68, 25-30 degC)"
    print(f"parameters: {source}")
    for name, value, unit, meaning in params.table():
        print(f"  {name:<9} = {value:>12.6g}  {unit:<11} {meaning}")
    for disc, law in (("upper", params.upper_law), ("lower", params.lower_law)):
        if law is not None:
            print(f"  {disc} friction law: {law}")
    return 0


def _cmd_params_write(args: argparse.Namespace) -> int:
    load_params(args.params).to_toml(args.path)
    print(f"wrote {args.path}")
    return 0


# -- equilibria and diagram: the parameter, its range and the fixed input -------------------
def _add_parameter(p: argparse.ArgumentParser, what: str) -> None:
    """``--u-min/--u-max`` (the voltage range), ``--param PATH``, ``--range A B`` and
    ``--input U`` of equilibria and diagram."""
    add_voltage_range(p, explicit=True)
    p.add_argument("--param", metavar="PATH", help=f"compute the {what} in this parameter "
                   "path (default: the input; e.g. bit.normal_force, T_sl), at the fixed "
                   "input --input")
    p.add_argument("--range", type=finite_float, nargs=2, metavar=("A", "B"),
                   help="range of --param (in its unit; for the input the same as --u-min "
                   "--u-max); required with --rig or another --param")
    p.add_argument("--input", type=finite_float, metavar="U",
                   help="the fixed input (drive's value) of a --param other than the input")


def _parameter(args: argparse.Namespace, system: Rig
               ) -> tuple[ParameterPath, tuple[float, float], float | None]:
    """The path of ``--param`` on ``system``, its range and the fixed input (None for the
    input path).

    Raises
    ------
    InputError
        For an unknown path, a range given twice or missing, ``--input`` with the input path
        or a parameter path without ``--input``.
    """
    from ..paths import ParameterPath

    name = args.param if args.param is not None else ("input" if args.rig else "u")
    path = ParameterPath.on(system, name)
    explicit = args.u_min is not None or args.u_max is not None
    if args.range is not None and explicit:
        raise InputError("give the range as --range A B or as --u-min/--u-max, not both")
    fixed = fixed_input(args)
    if path.is_input:
        if fixed is not None:
            raise InputError("--input (or --set input) is the fixed input of a --param other "
                             "than the input; the range of the input is --range A B")
        if args.range is not None:
            lo, hi = args.range
        elif args.rig is not None and not explicit:
            raise InputError("--rig needs the range of the input: --range A B (in the rig's "
                             "input unit, see stickslip rig show)")
        else:
            lo, hi = voltage_range(args)
        return path, (lo, hi), None
    if explicit:
        raise InputError(f"--u-min/--u-max are the voltage range; the range of --param {name} "
                         "is --range A B")
    if args.range is None:
        raise InputError(f"--param {name} needs its range: --range A B")
    if fixed is None:
        raise InputError(f"--param {name} needs the fixed input: --input U")
    return path, (args.range[0], args.range[1]), fixed


def _add_equilibria(sub: Any) -> None:
    p = add_command(sub, "equilibria", _cmd_equilibria,
                    help="equilibria, their stability and Hopf points",
                    description="The equilibrium branch (equilibrium set and isolated "
                    "equilibria) over a voltage range, with the sticking threshold, the "
                    "interval of unstable equilibria and the Hopf points; with --rig or "
                    "--param, of any rig in any parameter path.")
    add_system(p)
    _add_parameter(p, "equilibria")
    p.add_argument("--points", type=bounded("points", integer=True, low=2, inclusive=True),
                   default=400, help="samples along the branch")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.add_argument("--plot", metavar="FILE", help="write a figure (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="no summary (the table is also left "
                   "out when --json is given)")


def _cmd_equilibria(args: argparse.Namespace) -> int:
    from ..analysis.equilibrium_branch import equilibrium_branch
    from ..analysis.equilibrium_continuation import equilibria_along

    system = load_system(args)
    path, (lo, hi), u = _parameter(args, system)
    if u is None:
        branch = equilibrium_branch(system, lo, hi, n_points=args.points)
    else:
        from ..analysis.continuation import ContinuationOptions

        # steps in units of the parameter: scale its axis so that the range looks like the 5 V
        # of the reference branch, as the diagram does (newtons would take steps of 0.01 N)
        scale = 5.0 / (hi - lo) if hi > lo else 1.0
        branch = equilibria_along(system, path.name, (lo, hi), u=u,
                                  n_grid=max(40, args.points // 4),
                                  options=ContinuationOptions(ds=0.01, ds_max=0.1,
                                                              weights=(1.0, scale)))
    # the table goes to stdout unless it went to --json (or --quiet)
    return emit(branch, json=args.json, extra=_named(path), plot=args.plot,
                quiet=bool(args.json) or args.quiet)


def _add_diagram(sub: Any) -> None:
    p = add_command(sub, "diagram", _cmd_diagram,
                    help="the bifurcation diagram (equilibria and limit cycles)",
                    description="Equilibrium branch and all limit-cycle branches (from the "
                    "Hopf points, through the onset and end of stick-slip) with their "
                    "special points; the paper's Figure 7. With --rig or --param, of any rig "
                    "in any parameter path.")
    add_system(p)
    _add_parameter(p, "diagram")
    p.add_argument("--seed", type=finite_float, action="append", default=[], metavar="VALUE",
                   help="also seed a cycle branch from a simulated steady state at this value "
                   "of the parameter (U [V] by default; repeatable)")
    p.add_argument("--json", metavar="FILE", help="write the diagram as JSON")
    p.add_argument("--plot", metavar="FILE", help="write Figure 7 (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _cmd_diagram(args: argparse.Namespace) -> int:
    from ..analysis.diagram import DiagramOptions, bifurcation_diagram

    system = load_system(args)
    path, (lo, hi), u = _parameter(args, system)
    # the input by its canonical name "u" (a seeded branch in "input" fails in the library)
    diagram = bifurcation_diagram(system, lo, hi, parameter="u" if u is None else path.name,
                                  u=u, options=DiagramOptions(seeds=tuple(args.seed)),
                                  quiet=args.quiet)
    return emit(diagram, json=args.json, extra=_named(path), plot=args.plot,
                quiet=args.quiet)


def _named(path: ParameterPath) -> dict[str, str] | None:
    """The JSON key ``parameter`` as the user named the input (``input``), where the result
    calls it ``u``; None otherwise."""
    return {"parameter": path.name} if path.is_input and path.name != "u" else None
