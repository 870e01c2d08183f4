"""Commands on the model itself: ``simulate``, ``params show|write``, ``equilibria`` and
``diagram``."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import (
    add_command,
    add_params,
    add_voltage_range,
    emit,
    finite_float,
    load_params,
)


def add_commands(sub: Any) -> None:
    """Add simulate, params, equilibria and diagram to the subparsers ``sub``."""
    _add_simulate(sub)
    _add_params(sub)
    _add_equilibria(sub)
    _add_diagram(sub)


# -- simulate ------------------------------------------------------------------------------
def _add_simulate(sub: Any) -> None:
    p = add_command(sub, "simulate", _cmd_simulate,
                    help="simulate the set-up at a constant voltage",
                    description="Simulate the drill-string model (exact event-driven "
                    "stick-slip by default) and write the trajectory as CSV or a plot.")
    p.add_argument("--u", type=finite_float, required=True, help="input voltage [V]")
    p.add_argument("--t-end", type=finite_float, required=True, help="final time [s]")
    add_params(p)
    p.add_argument("--method", choices=("event", "switch", "smooth"), default="event",
                   help="exact event-driven model (default), Leine's switch model, or smoothed")
    p.add_argument("--eps", type=finite_float, default=1e-3,
                   help="band / smoothing width [rad/s] for switch and smooth (default 1e-3)")
    p.add_argument("--rate", type=finite_float, default=100.0,
                   help="output sampling rate [Hz] (default 100)")
    p.add_argument("--rtol", type=finite_float, default=1e-8, help="relative tolerance")
    p.add_argument("--atol", type=finite_float, default=1e-10, help="absolute tolerance")
    p.add_argument("--x0", type=finite_float, nargs=3, metavar=("ALPHA", "OMEGA_U", "OMEGA_L"),
                   help="initial twist [rad] and velocities [rad/s] (default: rest)")
    p.add_argument("--out", metavar="traj.csv", help="write the samples as CSV")
    p.add_argument("--plot", metavar="traj.png", help="write a figure (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ..simulation import simulate

    traj = simulate(load_params(args.params), args.u, args.t_end, x0=args.x0,
                    method=args.method, rtol=args.rtol, atol=args.atol, rate=args.rate,
                    eps=args.eps)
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


# -- equilibria ----------------------------------------------------------------------------
def _add_equilibria(sub: Any) -> None:
    p = add_command(sub, "equilibria", _cmd_equilibria,
                    help="equilibria, their stability and Hopf points",
                    description="The equilibrium branch (equilibrium set and isolated "
                    "equilibria) over a voltage range, with the sticking threshold, the "
                    "interval of unstable equilibria and the Hopf points.")
    add_params(p)
    add_voltage_range(p)
    p.add_argument("--points", type=int, default=400, help="samples along the branch")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.add_argument("--plot", metavar="FILE", help="write a figure (.png, .svg, .pdf)")


def _cmd_equilibria(args: argparse.Namespace) -> int:
    from ..analysis.equilibrium_branch import equilibrium_branch

    branch = equilibrium_branch(load_params(args.params), args.u_min, args.u_max,
                                n_points=args.points)
    # the command has no --quiet: the table goes to stdout unless it went to --json
    return emit(branch, json=args.json, plot=args.plot, quiet=bool(args.json))


# -- diagram -------------------------------------------------------------------------------
def _add_diagram(sub: Any) -> None:
    p = add_command(sub, "diagram", _cmd_diagram,
                    help="the bifurcation diagram (equilibria and limit cycles)",
                    description="Equilibrium branch and all limit-cycle branches (from the "
                    "Hopf points, through the onset and end of stick-slip) with their "
                    "special points; the paper's Figure 7.")
    add_params(p)
    add_voltage_range(p)
    p.add_argument("--seed", type=finite_float, action="append", default=[], metavar="U",
                   help="also seed a cycle branch from a simulated steady state at U [V] "
                   "(repeatable)")
    p.add_argument("--json", metavar="FILE", help="write the diagram as JSON")
    p.add_argument("--plot", metavar="FILE", help="write Figure 7 (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _cmd_diagram(args: argparse.Namespace) -> int:
    from ..analysis.diagram import DiagramOptions, bifurcation_diagram

    diagram = bifurcation_diagram(load_params(args.params), args.u_min, args.u_max,
                                  options=DiagramOptions(seeds=tuple(args.seed)),
                                  quiet=args.quiet)
    return emit(diagram, json=args.json, plot=args.plot, quiet=args.quiet)
