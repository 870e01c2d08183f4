"""``experiment diagram|compare|analyze|conditions|validate``: the experimental bifurcation
analysis of recordings, and a fitted rig predicted on every window of one."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import (
    FIGURE_HELP,
    add_command,
    add_system,
    bounded,
    emit,
    finite_float,
    load_params,
    load_system,
)


def add_commands(sub: Any) -> None:
    """Add experiment (with its five subcommands) to the subparsers ``sub``."""
    p = sub.add_parser("experiment", help="experimental bifurcation analysis of recordings",
                       description="Steady states of measured recordings: the experimental "
                       "bifurcation diagram (paper's Figure 11), measured against simulated "
                       "time series (Figure 12), single-record statistics, the diagrams "
                       "of several physical conditions (Figures 13-14), and a fitted rig "
                       "predicted on every window of a recording.")
    esub = p.add_subparsers(dest="experiment_command", required=True)
    _add_diagram(esub)
    _add_compare(esub)
    _add_analyze(esub)
    _add_conditions(esub)
    _add_validate(esub)


# -- experiment diagram --------------------------------------------------------------------
def _add_diagram(sub: Any) -> None:
    d = add_command(sub, "diagram", _cmd_diagram,
                    help="experimental bifurcation diagram of recordings",
                    description="Each CSV/MAT file in DIR is one constant-voltage "
                    "recording (columns t, u and theta_l or omega_l), or a longer record "
                    "whose voltage steps between levels (split automatically).")
    d.add_argument("--data", required=True, metavar="DIR", help="folder (or one file)")
    d.add_argument("--params", metavar="FILE.toml",
                   help="overlay the model's continuation diagram for these parameters")
    d.add_argument("--u-max", type=finite_float, default=None,
                   help="highest voltage of the overlaid diagram [V] (default: the data's)")
    d.add_argument("--json", metavar="FILE", help="points {u, class, omega_l_mean, ...}")
    d.add_argument("--csv", metavar="FILE", help="points as a table")
    d.add_argument("--plot", metavar="FILE", help=FIGURE_HELP)
    d.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _cmd_diagram(args: argparse.Namespace) -> int:
    from ..experiment.diagram import experimental_diagram

    result = experimental_diagram(args.data, quiet=args.quiet)
    model = None
    if args.params:
        from ..analysis.diagram import bifurcation_diagram

        u_max = args.u_max if args.u_max is not None else \
            max(max(p.u for p in result.points) * 1.05, 0.5)
        model = bifurcation_diagram(load_params(args.params), 0.0, u_max, quiet=args.quiet)
    # --json before --csv, the order this command has always written them in
    return emit(result, files=[(args.json, result.to_json), (args.csv, result.to_csv)],
                plot=args.plot, draw=lambda path: result.plot(path, diagram=model),
                quiet=args.quiet)


# -- experiment compare --------------------------------------------------------------------
def _add_compare(sub: Any) -> None:
    c = add_command(sub, "compare", _cmd_compare,
                    help="measured vs simulated steady state at one voltage",
                    description="Simulate the model at the recording's constant voltage "
                    "from the measured state after the transient, align it in phase and "
                    "report the distance.")
    c.add_argument("--data", required=True, metavar="FILE",
                   help="constant-voltage recording (a stepped record: use --segment)")
    c.add_argument("--params", required=True, metavar="FILE.toml")
    c.add_argument("--segment", type=int, default=None, metavar="K",
                   help="compare the K-th constant-voltage segment (0-based) of a stepped "
                   "record")
    c.add_argument("--span", type=bounded("model_time"), default=None,
                   help="compared time [s] (default: 4 periods, 10 s without vibration)")
    c.add_argument("--start", choices=("measured", "rest"), default="measured",
                   help="initial state of the simulation (default: the measured one)")
    c.add_argument("--json", metavar="FILE")
    c.add_argument("--plot", metavar="FILE", help=FIGURE_HELP)
    c.add_argument("--quiet", action="store_true", help="print nothing on success")


def _cmd_compare(args: argparse.Namespace) -> int:
    from ..errors import InputError
    from ..experiment.compare import compare_steady_state
    from ..experiment.diagram import constant_voltage_segments
    from ..measurement import load_recording

    rec = load_recording(args.data)
    if args.segment is not None:
        pieces = constant_voltage_segments(rec)
        if not 0 <= args.segment < len(pieces):
            raise InputError(f"--segment {args.segment}: {args.data} has {len(pieces)} "
                             "constant-voltage segment(s)")
        rec = pieces[args.segment][0]
    result = compare_steady_state(rec, load_params(args.params), span=args.span,
                                  start=args.start)
    return emit(result, json=args.json, plot=args.plot, quiet=args.quiet)


# -- experiment analyze --------------------------------------------------------------------
def _add_analyze(sub: Any) -> None:
    a = add_command(sub, "analyze", _cmd_analyze,
                    help="stick-slip statistics of one speed recording",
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
    a.add_argument("--window", type=finite_float, nargs=2, metavar=("T0", "T1"),
                   help="analyse only T0 <= t <= T1 [s]")
    a.add_argument("--json", metavar="FILE",
                   help="n_cycles, period, stick_fraction, peak_speed, friction_curve, ...")
    a.add_argument("--plot", metavar="FILE", help=FIGURE_HELP)
    a.add_argument("--quiet", action="store_true", help="print nothing on success")


def _cmd_analyze(args: argparse.Namespace) -> int:
    from ..experiment import RecordOptions, analyze_record
    from ..experiment.diagram import lower_speed
    from ..measurement import load_recording

    columns = {key: name for key, name in (("t", args.time), ("omega_l", args.speed),
                                          ("torque", args.torque)) if name}
    units = {"omega_l": args.speed_unit} if args.speed_unit else None
    rec = load_recording(args.data, columns=columns, units=units)
    omega, how, noise = lower_speed(rec)
    result = analyze_record(rec.t, omega, torque=rec.torque,
                            window=tuple(args.window) if args.window else None,
                            options=RecordOptions(noise=noise))
    # the file also says where the speed came from (a column, or the derivative of an angle)
    return emit(result, json=args.json, extra={"speed": how, "source": rec.source},
                plot=args.plot, quiet=args.quiet, before=[f"{rec.source}: omega_l from {how}"])


# -- experiment conditions -----------------------------------------------------------------
def _add_conditions(sub: Any) -> None:
    k = add_command(sub, "conditions", _cmd_conditions,
                    help="diagrams of several physical conditions",
                    description="Compute and overlay the bifurcation diagrams (and "
                    "experimental diagrams, where recordings are registered) of the "
                    "conditions in a registry TOML file (see stickslip.experiment."
                    "conditions).")
    k.add_argument("--registry", required=True, metavar="FILE.toml")
    k.add_argument("--u-max", type=finite_float, default=5.0, help="highest voltage [V]")
    k.add_argument("--json", metavar="FILE")
    k.add_argument("--plot", metavar="FILE", help="friction curves and diagrams")
    k.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _cmd_conditions(args: argparse.Namespace) -> int:
    from ..experiment.conditions import compare_conditions, load_conditions

    results = compare_conditions(load_conditions(args.registry), u_max=args.u_max,
                                 quiet=args.quiet)
    return emit(results, json=args.json, plot=args.plot, quiet=args.quiet)


# -- experiment validate -------------------------------------------------------------------
def _add_validate(sub: Any) -> None:
    v = add_command(sub, "validate", _cmd_validate,
                    help="a fitted speed-driven rig predicted on every window of a recording",
                    description="Free runs of the rig (a speed drive: the top follows the "
                    "measured top speed, the weight on bit is the bit's normal force) from "
                    "the measured state at each window's start; period, peak and mean bit "
                    "speed, stick time per cycle and torque peak and trough, predicted "
                    "against measured, with the measurement's window-to-window spread as "
                    "the yardstick.")
    add_system(v, params=None)
    v.add_argument("--data", required=True, metavar="FILE", help="recording (CSV or MAT) "
                   "with top and bit speed, optionally torque and weight on bit")
    v.add_argument("--columns", metavar="NAME=COLUMN,...", help="map the recording's columns "
                   "(t, omega_u, omega_l, torque, normal_force) to the file's names")
    v.add_argument("--units", metavar="NAME=UNIT,...", help="units of the mapped columns, e.g. "
                   "omega_u=rpm,omega_l=rpm (default SI)")
    v.add_argument("--max-nan-gap", type=int, default=10, metavar="N",
                   help="fill runs of at most N missing samples by interpolation (default 10)")
    v.add_argument("--span", nargs=2, type=finite_float, metavar=("T0", "T1"),
                   help="cut the windows from this part of the recording [s] (default: all)")
    v.add_argument("--length", type=finite_float, default=4.0, metavar="SECONDS",
                   help="window length [s] (default 4)")
    v.add_argument("--step", type=finite_float, metavar="SECONDS",
                   help="start of one window to the next [s] (default the length: disjoint)")
    v.add_argument("--window", nargs=2, type=finite_float, action="append", metavar=("A", "B"),
                   help="validate on this window instead [s] (repeatable)")
    v.add_argument("--fit-window", nargs=2, type=finite_float, action="append",
                   metavar=("A", "B"), default=[], help="a window the fit used: marked and "
                   "left out of the scores [s] (repeatable)")
    v.add_argument("--stick-speed", type=finite_float, metavar="W", help="bit speed [rad/s] "
                   "below which the bit counts as stuck (default 2 %% of the 99th percentile)")
    v.add_argument("--json", metavar="FILE", help="windows, spreads and scores")
    v.add_argument("--csv", metavar="FILE", help="one row per window")
    v.add_argument("--plot", metavar="FILE", help=FIGURE_HELP)
    v.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _cmd_validate(args: argparse.Namespace) -> int:
    from ..errors import InputError
    from ..identify.validation import record_windows, validate_record
    from ..measurement import load_recording
    from .data import _mapping

    if args.rig is None:
        raise InputError("--rig FILE.toml: name the fitted rig to predict with (stickslip "
                         "identify --rig ... --out FITTED.toml writes one)")
    rig = load_system(args, input_from="validate takes the input from the recording")
    if rig.drive.kind != "speed":
        raise InputError(f"rig {rig.name!r}: validate predicts a speed-driven rig (its top "
                         f"follows the measured top speed); this one has a "
                         f"{rig.drive.kind!r} drive")
    if args.max_nan_gap < 0:
        raise InputError(f"--max-nan-gap {args.max_nan_gap} must be >= 0 (samples)")
    if args.window and (args.span is not None or args.step is not None):
        raise InputError("--window names the windows itself: leave out --span and --step")
    rec = load_recording(args.data, columns=_mapping(args.columns, "--columns"),
                         units=_mapping(args.units, "--units"), max_nan_gap=args.max_nan_gap)
    windows = args.window or record_windows(rec, None if args.span is None
                                            else tuple(args.span), args.length, args.step)
    result = validate_record(rec, rig, windows, fit_windows=args.fit_window,
                             stick_speed=args.stick_speed, quiet=args.quiet)
    return emit(result, files=[(args.csv, result.to_csv)], json=args.json, plot=args.plot,
                quiet=args.quiet)
