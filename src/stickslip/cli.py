"""The ``stickslip`` command line.

Every command validates its input and turns stickslip's typed errors into one line on stderr
with a non-zero exit code (2 for bad input, 1 for a computation that failed); set
``STICKSLIP_DEBUG=1`` to see the traceback of an unexpected error.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from .errors import InputError, StickslipError

Handler = Callable[[argparse.Namespace], int]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2) instead of usage dumps."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _load_params(path: str | None) -> Any:
    from .params import Parameters

    return Parameters.nominal() if path is None else Parameters.from_toml(path)


def _emit(result: Any, args: argparse.Namespace) -> int:
    """The common tail of a command: write ``--json`` and ``--plot`` if asked, print the
    summary unless ``--quiet``; exit code 0."""
    if args.json:
        result.to_json(args.json)
    if args.plot:
        result.plot(args.plot)
    if not args.quiet:
        print(result.summary())
    return 0


# -- simulate ------------------------------------------------------------------------------
def _add_simulate(sub: Any) -> None:
    p = sub.add_parser("simulate", help="simulate the set-up at a constant voltage",
                       description="Simulate the drill-string model (exact event-driven "
                       "stick-slip by default) and write the trajectory as CSV or a plot.")
    p.add_argument("--u", type=_finite_float, required=True, help="input voltage [V]")
    p.add_argument("--t-end", type=_finite_float, required=True, help="final time [s]")
    p.add_argument("--params", metavar="FILE.toml", help="parameter file (default: Table 1)")
    p.add_argument("--method", choices=("event", "switch", "smooth"), default="event",
                   help="exact event-driven model (default), Leine's switch model, or smoothed")
    p.add_argument("--eps", type=_finite_float, default=1e-3,
                   help="band / smoothing width [rad/s] for switch and smooth (default 1e-3)")
    p.add_argument("--rate", type=_finite_float, default=100.0,
                   help="output sampling rate [Hz] (default 100)")
    p.add_argument("--rtol", type=_finite_float, default=1e-8, help="relative tolerance")
    p.add_argument("--atol", type=_finite_float, default=1e-10, help="absolute tolerance")
    p.add_argument("--x0", type=_finite_float, nargs=3, metavar=("ALPHA", "OMEGA_U", "OMEGA_L"),
                   help="initial twist [rad] and velocities [rad/s] (default: rest)")
    p.add_argument("--out", metavar="traj.csv", help="write the samples as CSV")
    p.add_argument("--plot", metavar="traj.png", help="write a figure (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(handler=_cmd_simulate)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .simulation import simulate

    params = _load_params(args.params)
    traj = simulate(params, args.u, args.t_end, x0=args.x0, method=args.method, rtol=args.rtol,
                    atol=args.atol, rate=args.rate, eps=args.eps)
    if args.out:
        traj.to_csv(args.out)
    if args.plot:
        traj.plot(args.plot)
    if not args.quiet:
        print(traj.summary())
        for path in (args.out, args.plot):
            if path:
                print(f"  wrote {path}")
    return 0


# -- params --------------------------------------------------------------------------------
def _add_params(sub: Any) -> None:
    p = sub.add_parser("params", help="show or write parameter files",
                       description="Show a parameter set or write Table 1 as a TOML file.")
    psub = p.add_subparsers(dest="params_command", required=True, parser_class=_Parser)
    show = psub.add_parser("show", help="print the parameters with units")
    show.add_argument("--params", metavar="FILE.toml", help="parameter file (default: Table 1)")
    show.set_defaults(handler=_cmd_params_show)
    write = psub.add_parser("write", help="write a parameter file (Table 1 by default)")
    write.add_argument("path", metavar="FILE.toml", help="file to write")
    write.add_argument("--params", metavar="FILE.toml", help="copy (and validate) this file")
    write.set_defaults(handler=_cmd_params_write)


def _cmd_params_show(args: argparse.Namespace) -> int:
    params = _load_params(args.params)
    source = args.params or "Table 1 (nominal: 20.5 N, ondina oil 68, 25-30 degC)"
    print(f"parameters: {source}")
    for name, value, unit, meaning in params.table():
        print(f"  {name:<9} = {value:>12.6g}  {unit:<11} {meaning}")
    for disc, law in (("upper", params.upper_law), ("lower", params.lower_law)):
        if law is not None:
            print(f"  {disc} friction law: {law}")
    return 0


def _cmd_params_write(args: argparse.Namespace) -> int:
    params = _load_params(args.params)
    params.to_toml(args.path)
    print(f"wrote {args.path}")
    return 0


# -- equilibria ----------------------------------------------------------------------------
def _add_equilibria(sub: Any) -> None:
    p = sub.add_parser("equilibria", help="equilibria, their stability and Hopf points",
                       description="The equilibrium branch (equilibrium set and isolated "
                       "equilibria) over a voltage range, with the sticking threshold, the "
                       "interval of unstable equilibria and the Hopf points.")
    p.add_argument("--params", metavar="FILE.toml", help="parameter file (default: Table 1)")
    p.add_argument("--u-min", type=_finite_float, default=0.0, help="lowest voltage [V]")
    p.add_argument("--u-max", type=_finite_float, default=5.0, help="highest voltage [V]")
    p.add_argument("--points", type=int, default=400, help="samples along the branch")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.add_argument("--plot", metavar="FILE", help="write a figure (.png, .svg, .pdf)")
    p.set_defaults(handler=_cmd_equilibria)


def _cmd_equilibria(args: argparse.Namespace) -> int:
    from .analysis.equilibrium_branch import equilibrium_branch

    branch = equilibrium_branch(_load_params(args.params), args.u_min, args.u_max,
                                n_points=args.points)
    if args.json:
        branch.to_json(args.json)
    else:
        print(branch.summary())
    if args.plot:
        branch.plot(args.plot)
    return 0


# -- diagram -------------------------------------------------------------------------------
def _add_diagram(sub: Any) -> None:
    p = sub.add_parser("diagram", help="the bifurcation diagram (equilibria and limit cycles)",
                       description="Equilibrium branch and all limit-cycle branches (from the "
                       "Hopf points, through the onset and end of stick-slip) with their "
                       "special points; the paper's Figure 7.")
    p.add_argument("--params", metavar="FILE.toml", help="parameter file (default: Table 1)")
    p.add_argument("--u-min", type=_finite_float, default=0.0, help="lowest voltage [V]")
    p.add_argument("--u-max", type=_finite_float, default=5.0, help="highest voltage [V]")
    p.add_argument("--seed", type=_finite_float, action="append", default=[], metavar="U",
                   help="also seed a cycle branch from a simulated steady state at U [V] "
                   "(repeatable)")
    p.add_argument("--json", metavar="FILE", help="write the diagram as JSON")
    p.add_argument("--plot", metavar="FILE", help="write Figure 7 (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="no progress display or summary")
    p.set_defaults(handler=_cmd_diagram)


def _cmd_diagram(args: argparse.Namespace) -> int:
    from .analysis.diagram import DiagramOptions, bifurcation_diagram

    diagram = bifurcation_diagram(_load_params(args.params), args.u_min, args.u_max,
                                  options=DiagramOptions(seeds=tuple(args.seed)),
                                  quiet=args.quiet)
    return _emit(diagram, args)


# -- sweep ---------------------------------------------------------------------------------
def _values(text: list[str]) -> list[float]:
    """Numbers, or one ``start:stop:step`` range (stop included when on the grid)."""
    if len(text) == 1 and ":" in text[0]:
        try:
            start, stop, step = (float(v) for v in text[0].split(":"))
        except ValueError:
            raise InputError(f"--values {text[0]!r}: expected start:stop:step") from None
        if not step > 0 or stop < start:
            raise InputError(f"--values {text[0]!r}: need step > 0 and stop >= start")
        return _grid(start, stop, step)
    try:
        return [float(v) for v in text]
    except ValueError as exc:
        raise InputError(f"--values: {exc}") from None


def _grid(start: float, stop: float, step: float) -> list[float]:
    import numpy as np

    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    return [round(start + i * step, 12) for i in range(n)]


def _add_sweep(sub: Any) -> None:
    p = sub.add_parser("sweep", help="brute-force sweep of steady states (up/down, maps)",
                       description="Apply each voltage (or parameter value), wait for the "
                       "steady state, classify it and step on, as on the rig; transitions are "
                       "refined. With --param and a voltage range: a 2-D behaviour map.")
    p.add_argument("--params", metavar="FILE.toml", help="parameter file (default: Table 1)")
    p.add_argument("--u-min", type=_finite_float, default=0.0, help="lowest voltage [V]")
    p.add_argument("--u-max", type=_finite_float, default=5.0, help="highest voltage [V]")
    p.add_argument("--step", type=_finite_float, default=0.05, help="voltage step [V]")
    p.add_argument("--direction", choices=("up", "down", "both"), default="both",
                   help="sweep direction(s) (default both: reveals coexistence)")
    p.add_argument("--param", metavar="NAME", help="also sweep this parameter (2-D map), or "
                   "only it at the fixed voltage --u")
    p.add_argument("--values", nargs="+", metavar="V", help="values of --param: numbers or "
                   "one start:stop:step")
    p.add_argument("--u", type=_finite_float, help="fixed voltage [V] for a 1-D sweep of --param")
    p.add_argument("--refine", type=_finite_float, default=1e-3, metavar="TOL",
                   help="refine transitions to this width (0: off; default 1e-3)")
    p.add_argument("--t-max", type=_finite_float, default=3000.0,
                   help="longest simulation per steady state [s]")
    p.add_argument("--scheduler", metavar="local|ADDRESS", help="run on Dask: 'local' starts a "
                   "LocalCluster, else the address of a scheduler (tcp://host:8786)")
    p.add_argument("--workers", type=int, help="worker processes (default: all cores; 1: "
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
    p.set_defaults(handler=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .sweep.executors import make_executor
    from .sweep.grid import sweep_map
    from .sweep.steady_state import SteadyStateOptions
    from .sweep.sweep import SweepOptions, sweep

    params = _load_params(args.params)
    if args.resume and not args.out:
        raise InputError("--resume needs --out (the store lives beside the output file)")
    if (args.param is None) != (args.values is None):
        raise InputError("--param and --values go together")
    if not (args.step > 0 and args.u_max > args.u_min):
        raise InputError("need --step > 0 and --u-max > --u-min")
    store = Path(args.out + ".store.jsonl") if args.out else None
    options = SweepOptions(steady=SteadyStateOptions(t_max=args.t_max), refine_tol=args.refine)
    executor = make_executor(args.scheduler, args.workers)
    try:
        if args.param and args.u is None:
            result: Any = sweep_map(params, _grid(args.u_min, args.u_max, args.step),
                                    args.param, _values(args.values),
                                    direction="up" if args.direction == "both" else args.direction,
                                    options=options, executor=executor, store_path=store,
                                    resume=args.resume, quiet=args.quiet)
        elif args.param:
            result = sweep(params, _values(args.values), parameter=args.param, u=args.u,
                           direction=args.direction, options=options, executor=executor,
                           store_path=store, resume=args.resume, quiet=args.quiet)
        else:
            result = sweep(params, _grid(args.u_min, args.u_max, args.step),
                           direction=args.direction, options=options, executor=executor,
                           store_path=store, resume=args.resume, quiet=args.quiet)
    finally:
        executor.close()
    if args.out:
        if hasattr(result, "to_csv"):
            result.to_csv(args.out)
        else:
            import pandas as pd

            from ._io import atomic_write

            frame = pd.DataFrame(result.to_dict()["points"])
            atomic_write(Path(args.out), lambda h: frame.to_csv(h, index=False))
    if args.json:
        result.to_json(args.json)
    if args.plot:
        if args.overlay and not args.param:
            from .analysis.diagram import bifurcation_diagram

            diagram = bifurcation_diagram(params, args.u_min, args.u_max, quiet=True)
            result.plot(args.plot, diagram=diagram)
        else:
            result.plot(args.plot)
    if not args.quiet and hasattr(result, "summary"):
        print(result.summary())
    elif not args.quiet:
        print(f"map over u x {args.param}: {result.classes.size} steady states, "
              f"{len(result.transitions)} transitions, {result.counters['elapsed']:.2f} s")
    return 0


# -- friction studies ----------------------------------------------------------------------
def _add_study(sub: Any) -> None:
    p = sub.add_parser("study", help="the paper's friction studies (section 4.2)",
                       description="Vary one characteristic of the lower-disc friction curve "
                       "(very-low-velocity part, negative damping, viscous level) and compare "
                       "the bifurcation diagrams (Figures 8-10).")
    p.add_argument("study", choices=("low-velocity", "negative-damping", "viscous"))
    p.add_argument("--params", metavar="FILE.toml", help="parameter file (default: Table 1)")
    p.add_argument("--u-min", type=_finite_float, default=0.0, help="lowest voltage [V]")
    p.add_argument("--u-max", type=_finite_float, default=5.0, help="highest voltage [V]")
    p.add_argument("--json", metavar="FILE", help="write members and special points as JSON")
    p.add_argument("--plot", metavar="FILE", help="write the figure (.png, .svg, .pdf)")
    p.add_argument("--quiet", action="store_true", help="no progress display or summary")
    p.set_defaults(handler=_cmd_study)


def _cmd_study(args: argparse.Namespace) -> int:
    from .studies.friction_study import run_study

    result = run_study(_load_params(args.params), args.study, args.u_min, args.u_max,
                       quiet=args.quiet)
    return _emit(result, args)


# -- identification ------------------------------------------------------------------------
def _add_identify(sub: Any) -> None:
    p = sub.add_parser("identify", help="fit parameters to measured angles",
                       description="Least-squares fit of the exact model to a recording "
                       "(CSV with t, u, theta_u, theta_l; or MAT), with standard errors, "
                       "correlations and a validation fit.")
    p.add_argument("--data", required=True, metavar="FILE", help="identification recording")
    p.add_argument("--validate", metavar="FILE", help="separate validation recording")
    p.add_argument("--free", metavar="NAMES", default="J_l,k_theta,T_sl,T_cl,omega_sl,b_l",
                   help="comma-separated parameters to estimate (default: the lower-disc "
                   "friction, J_l and k_theta); the others stay at --initial")
    p.add_argument("--initial", metavar="FILE.toml", help="initial and fixed values "
                   "(default: Table 1)")
    p.add_argument("--steady", nargs="+", metavar="FILE", help="constant-velocity steady-state "
                   "recordings: fit the lower-disc friction to them first (two-stage)")
    p.add_argument("--starts", type=int, default=1, help="number of starts (default 1)")
    p.add_argument("--fit-to", choices=("velocities", "angles", "both"),
                   default="velocities", help="residuals on velocities from the angles "
                   "(default), on the angles, or both in turn")
    p.add_argument("--out", required=True, metavar="FITTED.toml", help="fitted parameters")
    p.add_argument("--json", metavar="FILE", help="estimates, standard errors and statistics")
    p.add_argument("--report", metavar="DIR", help="write figures into DIR")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(handler=_cmd_identify)


def _cmd_identify(args: argparse.Namespace) -> int:
    from .identify.fit import FitOptions, identify
    from .measurement import load_recording

    initial = _load_params(args.initial)
    free = [n.strip() for n in args.free.split(",") if n.strip()]
    data = load_recording(args.data)
    validate = load_recording(args.validate) if args.validate else None
    steady = [load_recording(f) for f in args.steady] if args.steady else None
    result = identify(data, free=free, initial=initial, validate=validate, steady_states=steady,
                      options=FitOptions(starts=args.starts, fit_to=args.fit_to))
    result.params.to_toml(args.out)
    if args.json:
        result.to_json(args.json)
    if args.report:
        result.plot(args.report)
    if not args.quiet:
        print(result.summary())
        print(f"  wrote {args.out}")
    return 0


def _add_excite(sub: Any) -> None:
    p = sub.add_parser("excite", help="generate an excitation experiment (plan or synthetic)",
                       description="Write a persistently exciting input signal as CSV "
                       "(t, u) for the rig, or with --synthetic a simulated recording of it "
                       "(angles quantised by an encoder, with noise).")
    p.add_argument("--params", metavar="FILE.toml", help="parameters (default: Table 1)")
    p.add_argument("--out", required=True, metavar="FILE.csv")
    p.add_argument("--signal", choices=("steps", "multisine", "chirp"), default="steps")
    p.add_argument("--duration", type=_finite_float, default=60.0, help="length [s]")
    p.add_argument("--u-min", type=_finite_float, default=0.0, help="lowest voltage [V]")
    p.add_argument("--u-max", type=_finite_float, default=3.0, help="highest voltage [V]")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--synthetic", action="store_true", help="simulate and measure it")
    p.add_argument("--rate", type=_finite_float, default=200.0, help="sample rate [Hz]")
    p.add_argument("--counts-per-rev", type=_finite_float, default=4000.0,
                   help="encoder resolution for --synthetic (0: none)")
    p.add_argument("--noise", type=_finite_float, default=1e-4, help="angle noise [rad]")
    p.set_defaults(handler=_cmd_excite)


def _cmd_excite(args: argparse.Namespace) -> int:
    import numpy as np

    from ._io import atomic_write
    from .measurement import Chirp, Multisine, RandomSteps, synthetic_recording

    if args.signal == "steps":
        spec: Any = RandomSteps(u_min=args.u_min, u_max=args.u_max, hold_min=2.0, hold_max=6.0,
                                dac_rate=100.0, seed=args.seed)
    elif args.signal == "multisine":
        spec = Multisine(frequencies=tuple(np.geomspace(0.02, 2.0, 12)), u_min=args.u_min,
                         u_max=args.u_max, dac_rate=100.0, seed=args.seed)
    else:
        spec = Chirp(f0=0.02, f1=2.0, sweep_duration=args.duration, u_min=args.u_min,
                     u_max=args.u_max, dac_rate=100.0)
    if args.synthetic:
        rec = synthetic_recording(_load_params(args.params), spec, args.duration,
                                  sample_rate=args.rate,
                                  counts_per_rev=args.counts_per_rev or None,
                                  noise_std=args.noise, seed=args.seed)
        rec.to_csv(args.out)
        print(f"wrote synthetic recording {args.out} ({rec.n_samples} samples, "
              f"{args.signal} excitation; SYNTHETIC data, not measured)")
    else:
        t_k, u_k = spec.samples(args.duration)

        def write(handle: Any) -> None:
            handle.write(f"# stickslip excitation plan: {args.signal}, seed {args.seed}; "
                         "zero-order hold: u [V] from t [s] until the next row\n")
            handle.write("t,u\n")
            for t, u in zip(t_k, u_k, strict=True):
                handle.write(f"{t!r},{u!r}\n")

        atomic_write(Path(args.out), write)
        print(f"wrote excitation plan {args.out} ({len(t_k)} levels over {args.duration:g} s)")
    return 0


# -- experiment ----------------------------------------------------------------------------
def _add_experiment(sub: Any) -> None:
    p = sub.add_parser("experiment", help="experimental bifurcation analysis of recordings",
                       description="Steady states of measured recordings: the experimental "
                       "bifurcation diagram (paper's Figure 11), measured against simulated "
                       "time series (Figure 12), single-record statistics, and the diagrams "
                       "of several physical conditions (Figures 13-14).")
    esub = p.add_subparsers(dest="experiment_command", required=True, parser_class=_Parser)

    d = esub.add_parser("diagram", help="experimental bifurcation diagram of recordings",
                        description="Each CSV/MAT file in DIR is one constant-voltage "
                        "recording (columns t, u and theta_l or omega_l), or a longer record "
                        "whose voltage steps between levels (split automatically).")
    d.add_argument("--data", required=True, metavar="DIR", help="folder (or one file)")
    d.add_argument("--params", metavar="FILE.toml",
                   help="overlay the model's continuation diagram for these parameters")
    d.add_argument("--u-max", type=_finite_float, default=None,
                   help="highest voltage of the overlaid diagram [V] (default: the data's)")
    d.add_argument("--json", metavar="FILE", help="points {u, class, omega_l_mean, ...}")
    d.add_argument("--csv", metavar="FILE", help="points as a table")
    d.add_argument("--plot", metavar="FILE", help="figure (.png, .svg, .pdf)")
    d.add_argument("--quiet", action="store_true", help="no progress display or summary")
    d.set_defaults(handler=_cmd_experiment_diagram)

    c = esub.add_parser("compare", help="measured vs simulated steady state at one voltage",
                        description="Simulate the model at the recording's constant voltage "
                        "from the measured state after the transient, align it in phase and "
                        "report the distance.")
    c.add_argument("--data", required=True, metavar="FILE",
                   help="constant-voltage recording (a stepped record: use --segment)")
    c.add_argument("--params", required=True, metavar="FILE.toml")
    c.add_argument("--segment", type=int, default=None, metavar="K",
                   help="compare the K-th constant-voltage segment (0-based) of a stepped "
                   "record")
    c.add_argument("--span", type=_finite_float, default=None,
                   help="compared time [s] (default: 4 periods, 10 s without vibration)")
    c.add_argument("--start", choices=("measured", "rest"), default="measured",
                   help="initial state of the simulation (default: the measured one)")
    c.add_argument("--json", metavar="FILE")
    c.add_argument("--plot", metavar="FILE", help="figure (.png, .svg, .pdf)")
    c.add_argument("--quiet", action="store_true", help="print nothing on success")
    c.set_defaults(handler=_cmd_experiment_compare)

    a = esub.add_parser("analyze", help="stick-slip statistics of one speed recording",
                        description="Classify one recording of a lower-end speed (and "
                        "optionally torque): cycles, period, stick fraction, peak speed, "
                        "outliers, friction curve from the slip phases.")
    a.add_argument("--data", required=True, metavar="FILE", help="CSV or MAT file")
    a.add_argument("--time", metavar="NAME", help="name of the time column [s] (default t)")
    a.add_argument("--speed", metavar="NAME",
                   help="name of the lower-end speed column (default omega_l, or the "
                   "derivative of theta_l)")
    a.add_argument("--speed-unit", metavar="UNIT", default=None,
                   help="unit of the speed column (rad/s, rpm, deg/s, ...)")
    a.add_argument("--torque", metavar="NAME", help="name of the torque column [N m]")
    a.add_argument("--window", type=_finite_float, nargs=2, metavar=("T0", "T1"),
                   help="analyse only T0 <= t <= T1 [s]")
    a.add_argument("--json", metavar="FILE",
                   help="n_cycles, period, stick_fraction, peak_speed, friction_curve, ...")
    a.add_argument("--plot", metavar="FILE", help="figure (.png, .svg, .pdf)")
    a.add_argument("--quiet", action="store_true", help="print nothing on success")
    a.set_defaults(handler=_cmd_experiment_analyze)

    k = esub.add_parser("conditions", help="diagrams of several physical conditions",
                        description="Compute and overlay the bifurcation diagrams (and "
                        "experimental diagrams, where recordings are registered) of the "
                        "conditions in a registry TOML file (see stickslip.experiment."
                        "conditions).")
    k.add_argument("--registry", required=True, metavar="FILE.toml")
    k.add_argument("--u-max", type=_finite_float, default=5.0, help="highest voltage [V]")
    k.add_argument("--json", metavar="FILE")
    k.add_argument("--plot", metavar="FILE", help="friction curves and diagrams")
    k.add_argument("--quiet", action="store_true", help="no progress display or summary")
    k.set_defaults(handler=_cmd_experiment_conditions)


def _cmd_experiment_diagram(args: argparse.Namespace) -> int:
    from .experiment.diagram import experimental_diagram

    result = experimental_diagram(args.data, quiet=args.quiet)
    model = None
    if args.params:
        from .analysis.diagram import bifurcation_diagram

        u_max = args.u_max if args.u_max is not None else \
            max(max(p.u for p in result.points) * 1.05, 0.5)
        model = bifurcation_diagram(_load_params(args.params), 0.0, u_max, quiet=args.quiet)
    if args.json:
        result.to_json(args.json)
    if args.csv:
        result.to_csv(args.csv)
    if args.plot:
        result.plot(args.plot, diagram=model)
    if not args.quiet:
        print(result.summary())
    return 0


def _cmd_experiment_compare(args: argparse.Namespace) -> int:
    from .errors import InputError
    from .experiment.compare import compare_steady_state
    from .experiment.diagram import constant_voltage_segments
    from .measurement import load_recording

    rec = load_recording(args.data)
    if args.segment is not None:
        pieces = constant_voltage_segments(rec)
        if not 0 <= args.segment < len(pieces):
            raise InputError(f"--segment {args.segment}: {args.data} has {len(pieces)} "
                             "constant-voltage segment(s)")
        rec = pieces[args.segment][0]
    result = compare_steady_state(rec, _load_params(args.params), span=args.span,
                                  start=args.start)
    return _emit(result, args)


def _cmd_experiment_analyze(args: argparse.Namespace) -> int:
    from ._io import atomic_write_json
    from .experiment import analyze_record
    from .experiment.diagram import lower_speed
    from .measurement import load_recording

    columns = {key: name for key, name in (("t", args.time), ("omega_l", args.speed),
                                          ("torque", args.torque)) if name}
    units = {"omega_l": args.speed_unit} if args.speed_unit else None
    rec = load_recording(args.data, columns=columns, units=units)
    from .experiment import RecordOptions

    omega, how, noise = lower_speed(rec)
    result = analyze_record(rec.t, omega, torque=rec.torque,
                            window=tuple(args.window) if args.window else None,
                            options=RecordOptions(noise=noise))
    if args.json:
        data = result.to_dict()
        data["speed"] = how
        data["source"] = rec.source
        atomic_write_json(Path(args.json), data)
    if args.plot:
        result.plot(args.plot)
    if not args.quiet:
        print(f"{rec.source}: omega_l from {how}")
        print(result.summary())
    return 0


def _cmd_experiment_conditions(args: argparse.Namespace) -> int:
    from .experiment.conditions import compare_conditions, load_conditions

    results = compare_conditions(load_conditions(args.registry), u_max=args.u_max,
                                 quiet=args.quiet)
    return _emit(results, args)


# -- reproduce -----------------------------------------------------------------------------
def _add_reproduce(sub: Any) -> None:
    p = sub.add_parser("reproduce", help="the paper's model-based results as an HTML report",
                       description="Regenerate Table 1, the friction curves, the nominal "
                       "bifurcation diagram with its special points, the three friction "
                       "studies, a brute-force sweep and a synthetic experiment over the "
                       "diagram, and time series in each regime; writes DIR/index.html with "
                       "figures (PNG/SVG) and raw results (JSON/CSV).")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--quick", action="store_true",
                   help="coarse version (well under a minute)")
    p.add_argument("--quiet", action="store_true", help="no progress display or summary")
    p.set_defaults(handler=_cmd_reproduce)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .reproduce import reproduce

    result = reproduce(args.out, quick=args.quick, quiet=args.quiet)
    if not args.quiet:
        print(result.summary())
    return 0


# -- entry point ---------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(prog="stickslip", description="Numerical and experimental bifurcation "
                     "analysis of friction-induced stick-slip in flexible rotor systems.")
    parser.add_argument("--version", action="version", version=f"stickslip {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_simulate(sub)
    _add_params(sub)
    _add_equilibria(sub)
    _add_diagram(sub)
    _add_sweep(sub)
    _add_study(sub)
    _add_identify(sub)
    _add_excite(sub)
    _add_experiment(sub)
    _add_reproduce(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 success, 2 bad input, 1 failed computation)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler = args.handler
    try:
        return handler(args)
    except StickslipError as exc:
        print(f"stickslip {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"stickslip {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        print(f"stickslip {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # an unexpected failure: one line, traceback on request
        if os.environ.get("STICKSLIP_DEBUG"):
            raise
        print(f"stickslip {args.command}: internal error: {type(exc).__name__}: {exc} "
              "(set STICKSLIP_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
