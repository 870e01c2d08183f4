"""Commands for identification experiments: ``identify`` (fit parameters to a recording) and
``excite`` (an excitation plan for the rig, or a synthetic recording of it)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ._common import (
    add_command,
    add_system,
    add_voltage_range,
    bounded,
    emit,
    finite_float,
    load_system,
    within_budget,
)

if TYPE_CHECKING:
    from ..params import Parameters
    from ..rig import Rig


def add_commands(sub: Any) -> None:
    """Add identify and excite to the subparsers ``sub``."""
    _add_identify(sub)
    _add_excite(sub)


# -- identification ------------------------------------------------------------------------
#: the free parameters of identify without --free
DEFAULT_FREE = "J_l,k_theta,T_sl,T_cl,omega_sl,b_l"


def _add_identify(sub: Any) -> None:
    p = add_command(sub, "identify", _cmd_identify, help="fit parameters to measured angles",
                    description="Least-squares fit of the exact model to a recording "
                    "(CSV with t, u, theta_u, theta_l; or MAT), with standard errors, "
                    "correlations and a validation fit.")
    p.add_argument("--data", required=True, metavar="FILE", help="identification recording")
    p.add_argument("--validate", metavar="FILE", help="separate validation recording")
    p.add_argument("--free", metavar="NAMES", help="comma-separated parameters to estimate "
                   f"(default: the lower-disc friction, J_l and k_theta: {DEFAULT_FREE}); "
                   "with --rig any parameter paths; the others stay at --initial")
    p.add_argument("--initial", metavar="FILE.toml", help="initial and fixed values "
                   "(default: Table 1)")
    add_system(p, params=None)
    p.add_argument("--steady", nargs="+", metavar="FILE", help="constant-velocity steady-state "
                   "recordings: fit the lower-disc friction to them first (two-stage)")
    p.add_argument("--starts", type=bounded("starts", integer=True, low=1, inclusive=True),
                   default=1, help="number of starts (default 1)")
    p.add_argument("--segment", type=_segment, default=20.0, metavar="SECONDS",
                   help="simulate long recordings in pieces of this length [s], each from "
                        "the state measured at its start (default 20; 'none': one "
                        "simulation per recording)")
    p.add_argument("--covariance", choices=("measurement", "newey-west"),
                   default="measurement",
                   help="standard errors from the measurement errors' structure (default) "
                        "or Newey-West")
    p.add_argument("--fit-to", choices=("velocities", "angles", "both"),
                   default="velocities", help="residuals on velocities from the angles "
                   "(default), on the angles, or both in turn")
    p.add_argument("--columns", metavar="NAME=COLUMN,...", help="map the recording's columns "
                   "(t, u, theta_u, theta_l, omega_u, omega_l, torque, normal_force) to the "
                   "file's names, e.g. t=Time,omega_l=BitSpeed (MAT files need it)")
    p.add_argument("--units", metavar="NAME=UNIT,...", help="units of the mapped columns, e.g. "
                   "omega_u=rpm,omega_l=rpm (default SI: s, rad, rad/s, N m, N)")
    p.add_argument("--max-nan-gap", type=int, default=10, metavar="N",
                   help="fill runs of at most N missing (NaN) samples by interpolation; a "
                   "longer gap is an error (default 10 samples; 0: none allowed)")
    p.add_argument("--window", nargs=2, type=finite_float, action="append",
                   metavar=("T0", "T1"), help="fit on this part of the recording [s]; "
                   "speed-driven rigs: repeat it to fit one parameter set to several "
                   "disjoint windows jointly")
    p.add_argument("--validate-window", nargs=2, type=finite_float, action="append",
                   metavar=("A", "B"), help="a part of the recording not fitted, on which the "
                   "fitted rig's prediction is compared with the measurement [s] (repeatable)")
    p.add_argument("--stick-speed", type=finite_float, metavar="W", help="bit speed [rad/s] "
                   "below which the statistics count the bit as stuck (default: the "
                   "experimental analysis's noise-based band)")
    p.add_argument("--friction-from-torque", action="store_true", help="speed-driven rigs: "
                   "fit the bit's friction law to the measured torque in slip first, then the "
                   "motion (default: all free paths to the motion, the bit's J held, the "
                   "torque's scale from the measured torque)")
    p.add_argument("--out", required=True, metavar="FITTED.toml", help="fitted parameters (a "
                   "rig file with --rig)")
    p.add_argument("--json", metavar="FILE", help="estimates, standard errors and statistics")
    p.add_argument("--report", metavar="DIR", help="write figures into DIR")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def _cmd_identify(args: argparse.Namespace) -> int:
    from ..identify.fit import FitOptions, identify
    from ..measurement import load_recording
    from ..system import table_names

    initial = load_system(args, params="initial",
                          input_from="identify takes the input from the recording")
    if args.free is None and not (table_names(initial) or initial.aliases()):
        raise InputError(f"--free: name the parameter paths of rig {initial.name!r} to "
                         "estimate (the default names Table 1 parameters; stickslip rig show "
                         "lists the paths)")
    speed_driven = initial.drive.kind == "speed"
    if not table_names(initial) and args.report and not speed_driven:
        reference_parameters(initial, "--report (the friction figures of the two discs)")
    free = [n.strip() for n in (args.free or DEFAULT_FREE).split(",") if n.strip()]
    columns, units = _mapping(args.columns, "--columns"), _mapping(args.units, "--units")
    if args.max_nan_gap < 0:
        raise InputError(f"--max-nan-gap {args.max_nan_gap} must be >= 0 (samples)")
    data = load_recording(args.data, columns=columns, units=units,
                          max_nan_gap=args.max_nan_gap)
    if speed_driven and data.u is None:
        return _identify_speed_driven(args, initial, free, data)
    if args.validate_window or args.stick_speed is not None:
        raise InputError("--validate-window and --stick-speed belong to the identification of "
                         "a speed-driven rig from speeds (--rig with a speed drive, a "
                         "recording without u)")
    if args.window is not None:
        if len(args.window) > 1:
            raise InputError("--window once: a joint fit of several windows is available for "
                             "a speed-driven rig identified from speeds")
        t0, t1 = args.window[0]
        if not (data.t[0] <= t0 < t1 <= data.t[-1]):
            raise InputError(f"--window {t0:g} {t1:g} lies outside the recording "
                             f"([{data.t[0]:g}, {data.t[-1]:g}] s) or is not increasing")
        data = data.window(t0, t1)
    validate = load_recording(args.validate) if args.validate else None
    steady = [load_recording(f) for f in args.steady] if args.steady else None
    result = identify(data, free=free, initial=initial, validate=validate, steady_states=steady,
                      options=FitOptions(starts=args.starts, fit_to=args.fit_to,
                                         segment=args.segment, covariance=args.covariance))
    return emit(result, files=[(args.out, result.params.to_toml)], json=args.json,
                plot=args.report, draw=result.save_figures, quiet=args.quiet,
                after=[f"  wrote {args.out}"])


def _mapping(text: str | None, option: str) -> dict[str, str] | None:
    """``NAME=VALUE,...`` as a dict (None without the option)."""
    if text is None:
        return None
    out: dict[str, str] = {}
    for item in text.split(","):
        if not item.strip():
            continue
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise InputError(f"{option}: {item.strip()!r} is not NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def _identify_speed_driven(args: argparse.Namespace, rig: Any, free: list[str],
                           data: Any) -> int:
    """identify on a speed-driven rig from a recording of speeds, torque and weight on bit
    (:func:`stickslip.identify.speed_driven.identify_speed_driven`)."""
    from ..identify.fit import FitOptions
    from ..identify.speed_driven import identify_speed_driven

    if args.window is None:
        raise InputError("--window T0 T1: name the part of the recording to fit [s]")
    if args.steady:
        raise InputError("--steady is not available for a speed-driven rig identified from "
                         "speeds")
    segment = 0.5 if args.segment == 20.0 else args.segment
    result = identify_speed_driven(
        data, rig, free, window=[tuple(w) for w in args.window],
        validate=args.validate_window or (),
        stick_speed=args.stick_speed, friction_from_torque=args.friction_from_torque,
        options=FitOptions(starts=args.starts, fit_to=args.fit_to, segment=segment,
                           covariance=args.covariance))
    report = None if args.report is None else str(Path(args.report) / "speed_driven_fit.png")
    if report is not None:
        from .._io import make_directory

        make_directory(args.report)
    return emit(result, files=[(args.out, result.rig.to_toml)], json=args.json, plot=report,
                quiet=args.quiet, after=[f"  wrote {args.out}"])


# -- excitation ----------------------------------------------------------------------------
def _add_excite(sub: Any) -> None:
    p = add_command(sub, "excite", _cmd_excite,
                    help="generate an excitation experiment (plan or synthetic)",
                    description="Write a persistently exciting input signal as CSV "
                    "(t, u) for the rig, or with --synthetic a simulated recording of it "
                    "(angles quantised by an encoder, with noise).")
    add_system(p, params_help="parameters (default: Table 1)")
    p.add_argument("--out", required=True, metavar="FILE.csv")
    p.add_argument("--signal", choices=("steps", "multisine", "chirp"), default="steps")
    p.add_argument("--duration", type=bounded("model_time"), default=60.0, help="length [s]")
    add_voltage_range(p, u_max=3.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--synthetic", action="store_true", help="simulate and measure it")
    p.add_argument("--rate", type=bounded("samples"), default=200.0, help="sample rate [Hz]")
    p.add_argument("--counts-per-rev", type=finite_float, default=4000.0,
                   help="encoder resolution for --synthetic (0: none)")
    p.add_argument("--noise", type=finite_float, default=1e-4, help="angle noise [rad]")
    p.add_argument("--quiet", action="store_true", help="no line saying what was written")


def _cmd_excite(args: argparse.Namespace) -> int:
    import numpy as np

    from .._io import commit_outputs
    from ..measurement import Chirp, Multisine, RandomSteps, synthetic_recording
    from ..measurement.excitation import write_plan

    params = reference_parameters(load_system(args, input_from="excite writes the input "
                                              "(--signal, --u-min, --u-max)"), "excite")
    within_budget("the samples (--duration x --rate)", args.duration * args.rate, "samples",
                  "lower --rate or --duration")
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
        rec = synthetic_recording(params, spec, args.duration,
                                  sample_rate=args.rate,
                                  counts_per_rev=args.counts_per_rev or None,
                                  noise_std=args.noise, seed=args.seed)
        rec.to_csv(args.out)
        commit_outputs()
        if not args.quiet:
            print(f"wrote synthetic recording {args.out} ({rec.n_samples} samples, "
                  f"{args.signal} excitation; SYNTHETIC data, not measured)")
    else:
        t_k, u_k = spec.samples(args.duration)
        write_plan(args.out, (t_k, u_k), label=f"{args.signal}, seed {args.seed}")
        commit_outputs()
        if not args.quiet:
            print(f"wrote excitation plan {args.out} ({len(t_k)} levels over "
                  f"{args.duration:g} s)")
    return 0


def reference_parameters(system: Rig, what: str) -> Parameters:
    """The :class:`~stickslip.Parameters` of ``system``: the reference set-up's, or those of a
    rig with the reference layout (``--rig paper``, with any ``--set``), for what works on
    the reference set-up only (``what``: the command or option, named in the error).

    Raises
    ------
    InputError
        For a rig of another layout.
    """
    try:
        return system.to_parameters()
    except InputError:
        raise InputError(f"{what} is not yet supported for rigs other than the reference "
                         f"set-up (rig {system.name!r}; --rig paper works, as does a rig of "
                         "its layout without damping or scaled friction)") from None


def _segment(text: str) -> float | None:
    """--segment: a positive number of seconds, or 'none'."""
    import argparse
    import math

    if text.strip().lower() == "none":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds or 'none'") \
            from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number of seconds")
    return value
