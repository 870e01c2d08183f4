"""Identify the UFRJ laboratory rig from its recording and predict its stick-slip.

The workflow of a user with a rig and a recording (``../shared/data/ufrj-rig/175_completo.mat``:
top speed, bit speed, torque on bit and weight on bit at 1 kHz, in sustained stick-slip; see
``../shared/reference/rigs.md`` section 4), on real measured data:

1. **The model**: the top follows the measured top speed (a ``speed`` drive fed with the
   recorded signal, its spikes removed), one spring (stiffness, damping) to the bit, and a
   set-valued friction law at the bit scaled by the measured weight on bit in time.
2. **Two friction-law families** fitted on 37-41 s (the window the original authors calibrate
   on) and compared on two windows they were not fitted to: the Stribeck law and the field
   bit-rock law of the UFRJ group (rigs.md section 3).
3. **The whole record**: every 4-s window of 20-58 s predicted by free runs of each model
   from the measured state at the window's start, its statistics (period, peak and mean bit
   speed, stick time per cycle, torque on bit peak and trough) beside the recording's, with
   the measurement's window-to-window spread as the yardstick
   (:func:`stickslip.identify.validation.validate_record`).
4. **Stability across windows**: the winner fitted on three disjoint windows, the estimates'
   z-scores about their weighted mean (:mod:`stickslip.identify.stability`).
5. **Better models, compared on that yardstick** (issue 33): a joint time-series fit of two
   windows; (a) the fit to the torque-speed hysteresis loop and the stick and slip durations
   (:mod:`stickslip.identify.loop_fit`); (b) a law with a static level above the slip
   curve's limit at 0+ (``breakaway_stribeck``), its level following the measured weight on
   bit; (c) a compliant top (motor at the measured top speed, coupling, top inertia:
   :mod:`stickslip.identify.compliant_top`). Each with its estimates, standard errors, the
   windows it wins and loses against the time-series fit, and the targets met.
6. **Beyond the data**: the fitted rig at constant imposed top speeds (bifurcation diagram and
   steady states from rest and from a stuck bit): where would stick-slip stop?

Usage::

    python examples/ufrj_identification.py [--data DIR] [--json F] [--plot F] [--diagram F]
        [--validation-plot F] [--rig-out F.toml] [--quiet]

Units: SI with radians (speeds rad/s, torques N m, forces N).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from stickslip.errors import StickslipError
from stickslip.friction import BitRockFriction, BreakawayStribeckFriction, StribeckFriction
from stickslip.identify.compliant_top import compliant_top_rig, predict_compliant_window
from stickslip.identify.fit import FitOptions
from stickslip.identify.loop_fit import fit_loop
from stickslip.identify.speed_driven import STATISTICS, identify_speed_driven
from stickslip.identify.stability import window_stability
from stickslip.identify.validation import (
    record_windows,
    validate_record,
    window_errors,
    wins_and_losses,
)
from stickslip.measurement import load_recording
from stickslip.rig import Drive, Inertia, Rig, Spring

RPM = 2.0 * math.pi / 60.0
DATA_DIR = Path(os.environ.get("STICKSLIP_UFRJ_DATA",
                               Path(__file__).resolve().parents[2] / "shared" / "data"
                               / "ufrj-rig"))
FILE = "175_completo.mat"
COLUMNS = {"t": "Time_Sample_175_complete", "omega_u": "Top_Speed_Sample_175_complete",
           "omega_l": "Bit_Speed_Sample_175_complete",
           "torque": "Bit_Torque_Sample_175_complete",
           "normal_force": "WOB_Sample_175_complete"}
UNITS = {"omega_u": "rpm", "omega_l": "rpm"}
FIT_WINDOW = (37.0, 41.0)
VALIDATION = ((30.0, 34.0), (42.0, 46.0))
#: disjoint windows of the stability study (the fit window among them)
STABILITY_WINDOWS = ((30.0, 34.0), (37.0, 41.0), (44.0, 48.0))
#: the joint time-series fit
JOINT_WINDOWS = ((30.0, 34.0), (37.0, 41.0))
#: the whole-record validation: every 4-s window of this span [s]; every model is scored on
#: the windows that no model's fit used (20-28 s and 44-56 s)
SPAN = (20.0, 58.0)
ALL_FIT_WINDOWS = (FIT_WINDOW, *JOINT_WINDOWS)
STICK_SPEED = 5.0 * RPM  # the stick band of rigs.md section 4 [rad/s]
W_NOMINAL = 554.0  # mean weight on bit of the fit window [N]; the law is per newton
#: the bit's inertia held in the motion fit (the torque fixes the scale afterwards)
J_HELD = 0.02


def stribeck_rig() -> tuple[Rig, list[str]]:
    """The Stribeck model: T = W(t) T_s exp(-(omega/omega_s)^delta) (T_c = b = 0: freed, they
    go to zero with standard errors larger than themselves)."""
    law = StribeckFriction(T_s=0.05, T_c=0.0, omega_s=10.0, delta=1.5, b=0.0)
    return (_rig(law, "Stribeck"),
            ["spring1.k", "spring1.c", "bit.friction.T_s", "bit.friction.omega_s",
             "bit.friction.delta"])


def bit_rock_rig() -> tuple[Rig, list[str]]:
    """The field bit-rock law: T = W(t) a [tanh(b1 omega) + b2 omega / (1 + b3 omega^2)] (its
    static level held: the data cannot tell it apart)."""
    law = BitRockFriction(a=0.05, b1=1.9, b2=0.5, b3=0.05)
    return (_rig(law, "bit-rock"),
            ["spring1.k", "spring1.c", "bit.friction.a", "bit.friction.b1",
             "bit.friction.b2", "bit.friction.b3"])


def _rig(law, label: str) -> Rig:
    return Rig("ufrj", (Inertia("top", 1.0), Inertia("bit", J_HELD, friction=law,
                                                      normal_force=W_NOMINAL)),
               (Spring(20.0, 1.0),), Drive("speed"),
               description=f"UFRJ laboratory rig, {label} bit friction scaled by the weight on "
                           "bit; input: the measured top speed [rad/s]")


def validation_error(fit) -> float:
    """Mean relative error of period, peak speed, mean speed and stick time per cycle over
    the validation windows (the measure the law families are compared by)."""
    errors = []
    for w in fit.windows:
        if w["role"] != "validation":
            continue
        for key in ("period", "peak_speed", "mean_speed", "stick_time"):
            m, p = w["measured"][key], w["predicted"][key]
            errors.append(abs(p - m) / abs(m))
    return float(np.mean(errors))


def beyond_the_data(rig: Rig, operating_speed: float, measured: tuple[float, float, float],
                    figure: Path | None = None) -> dict:
    """The fitted rig at constant imposed top speeds: steady states from rest and from a
    stuck bit at the torque it breaks away at, and the bifurcation diagram (seeded at the
    operating point): does stick-slip exist, and where does it stop? ``measured`` is the
    recording's (min, mean, max) bit speed [rad/s] at the operating point, drawn on the
    diagram written to ``figure``."""
    from stickslip.analysis.diagram import DiagramOptions, bifurcation_diagram
    from stickslip.sweep.steady_state import settle

    speeds = [0.5, 1.0, 2.0, 4.0, operating_speed, 12.0, 20.0]
    breakaway = rig.inertias[1].torque_scale * rig.inertias[1].friction.static_interval()[1]
    stuck = [-breakaway / rig.springs[0].k, 0.0, 0.0]
    rows = []
    for u in speeds:
        rest = settle(rig, u)
        stuck[1] = u
        loaded = settle(rig, u, x0=stuck)
        rows.append({"top_speed": u, "from_rest": rest.regime, "from_stuck": loaded.regime,
                     "severity": max(rest.severity if math.isfinite(rest.severity) else 0.0,
                                     loaded.severity if math.isfinite(loaded.severity)
                                     else 0.0)})
    diagram = bifurcation_diagram(rig, 0.25, 40.0,
                                  options=DiagramOptions(seeds=(operating_speed,)))
    if figure is not None:
        from stickslip.plots._common import save_figure

        fig = diagram.plot()
        ax = fig.axes[0]
        ax.errorbar([operating_speed], [measured[1]], yerr=[[measured[1] - measured[0]],
                                                             [measured[2] - measured[1]]],
                    fmt="s", color="tab:red", capsize=4,
                    label="measured operating point (bit speed: mean and range)")
        ax.legend(fontsize=8)
        ax.set_title("fitted UFRJ rig at constant imposed top speed", fontsize=10)
        save_figure(fig, figure)
    stick_slip = any(r["from_rest"] == "stick_slip" or r["from_stuck"] == "stick_slip"
                     for r in rows)
    stable = bool(np.all(diagram.equilibria.stable[~diagram.equilibria.is_set]))
    return {"steady_states": rows, "equilibria_stable": stable,
            "stick_slip_at_constant_speed": stick_slip,
            "special_points": [sp.to_dict() for sp in diagram.special_points],
            "operating_point": {"top_speed": operating_speed}}


def breakaway_rig(rig: Rig) -> Rig:
    """``rig`` (Stribeck) with a ``breakaway_stribeck`` law at the same curve, the static
    level 10 % above the curve's limit at 0+ as a start."""
    import dataclasses

    bit = rig.inertias[1]
    law = bit.friction
    new = BreakawayStribeckFriction(law.T_s, law.T_c, law.omega_s, law.delta, law.b,
                                    breakaway=0.1 * law.T_s)
    return dataclasses.replace(rig, inertias=(rig.inertias[0],
                                              dataclasses.replace(bit, friction=new)))


def compliant_predictor(rig: Rig, rec, window):
    """The free run of the compliant-top model (motor at the measured top speed)."""
    return predict_compliant_window(rig, rec, window)


def model_entry(name: str, rig: Rig, estimates: dict, errors: dict, validation,
                baseline, fit_windows, elapsed: float) -> dict:
    """One model's row of the comparison: estimates, standard errors, the whole-record
    scores, the windows it wins and loses against ``baseline`` (None: it is the baseline)."""
    verdict = ({"wins": [], "losses": []} if baseline is None
               else wins_and_losses(validation, baseline))
    val = [e for e, w in zip(window_errors(validation), validation.windows, strict=True)
           if w["role"] == "validation"]
    return {"name": name, "rig": rig.to_dict(), "estimates": estimates,
            "standard_errors": errors, "fit_windows": [list(w) for w in fit_windows],
            "validation": validation.to_dict(), "mean_window_error": float(np.mean(val)),
            "targets_met": {k: bool(v["met"]) for k, v in validation.scores.items()},
            **verdict, "elapsed_s": elapsed}


def compare_models(rec, fits: dict, winner: str, quiet: bool) -> tuple[dict, dict]:
    """The models of issue 33 fitted and validated on every window of ``SPAN`` (module
    docstring, step 5), all scored on the same windows (those no model was fitted on);
    returns the models by name and their validations."""
    windows = record_windows(rec, SPAN)
    best = fits[winner]
    models: dict[str, dict] = {}
    validations = {}

    def add(name, rig, estimates, errors, fit_windows, elapsed, predict=None):
        began = time.perf_counter()
        validation = validate_record(rec, rig, windows, fit_windows=ALL_FIT_WINDOWS,
                                     stick_speed=STICK_SPEED, predict=predict, quiet=True)
        validations[name] = validation
        models[name] = model_entry(name, rig, estimates, errors, validation,
                                   validations.get("time_series"), fit_windows,
                                   elapsed + time.perf_counter() - began)
        if not quiet:
            entry = models[name]
            print(f"  {name:<18} mean window error {entry['mean_window_error']:.2f}, wins "
                  f"{len(entry['wins'])}, loses {len(entry['losses'])} "
                  f"({entry['elapsed_s']:.1f} s)", flush=True)

    add("time_series", best.rig, best.estimates, best.standard_errors, [FIT_WINDOW],
        best.elapsed)
    rig, free = (stribeck_rig if winner == "stribeck" else bit_rock_rig)()
    began = time.perf_counter()
    joint = identify_speed_driven(rec, rig, free, window=list(JOINT_WINDOWS),
                                  stick_speed=STICK_SPEED, options=FitOptions(segment=0.5))
    add("joint_time_series", joint.rig, joint.estimates, joint.standard_errors,
        list(JOINT_WINDOWS), time.perf_counter() - began)
    paths = list(best.estimates)
    began = time.perf_counter()
    loop = fit_loop(rec, best.rig, paths, FIT_WINDOW, stick_speed=STICK_SPEED)
    add("loop", loop.rig, loop.estimates, loop.standard_errors, [FIT_WINDOW],
        time.perf_counter() - began)
    if winner == "stribeck":
        began = time.perf_counter()
        brk = identify_speed_driven(rec, breakaway_rig(rig), [*free, "bit.friction.breakaway"],
                                    window=FIT_WINDOW, stick_speed=STICK_SPEED,
                                    options=FitOptions(segment=0.5))
        add("breakaway", brk.rig, brk.estimates, brk.standard_errors, [FIT_WINDOW],
            time.perf_counter() - began)
        began = time.perf_counter()
        brk_loop = fit_loop(rec, breakaway_rig(best.rig), [*paths, "bit.friction.breakaway"],
                            FIT_WINDOW, stick_speed=STICK_SPEED)
        add("breakaway_loop", brk_loop.rig, brk_loop.estimates, brk_loop.standard_errors,
            [FIT_WINDOW], time.perf_counter() - began)
    # (c) the compliant top: from a stiff coupling (the two-inertia model's limit), all free
    began = time.perf_counter()
    start = compliant_top_rig(best.rig, J_top=1e-3, k_coupling=300.0, c_coupling=0.3)
    free_c = ["spring1.k", "spring1.c", "top.J", "spring2.k", "spring2.c",
              *[p for p in paths if p.startswith("bit.")]]
    comp = fit_loop(rec, start, free_c, FIT_WINDOW, stick_speed=STICK_SPEED,
                    predict=compliant_predictor)
    add("compliant_top", comp.rig, comp.estimates, comp.standard_errors, [FIT_WINDOW],
        time.perf_counter() - began, predict=compliant_predictor)
    return models, validations


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, default=DATA_DIR,
                        help="folder of 175_completo.mat (default ../shared/data/ufrj-rig)")
    parser.add_argument("--json", type=Path, help="write the results as JSON")
    parser.add_argument("--plot", type=Path, help="write the fit and validation figure")
    parser.add_argument("--diagram", type=Path, help="write the fitted rig's bifurcation "
                        "diagram in the constant top speed, the operating point on it")
    parser.add_argument("--validation-plot", type=Path, help="write the chosen model's "
                        "predicted-against-measured figure of every window")
    parser.add_argument("--rig-out", type=Path, help="write the chosen model as a rig file")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")
    args = parser.parse_args(argv)
    say = (lambda *a, **k: None) if args.quiet else print
    path = args.data / FILE if args.data.is_dir() else args.data
    began = time.perf_counter()
    try:
        rec = load_recording(path, columns=COLUMNS, units=UNITS)
        fits = {}
        for name, make in (("stribeck", stribeck_rig), ("bit_rock", bit_rock_rig)):
            rig, free = make()
            fits[name] = identify_speed_driven(rec, rig, free, window=FIT_WINDOW,
                                               validate=VALIDATION, stick_speed=STICK_SPEED,
                                               options=FitOptions(segment=0.5))
            say(f"fitted {name} on {FIT_WINDOW} s ({fits[name].elapsed:.1f} s)", flush=True)
        errors = {name: validation_error(fit) for name, fit in fits.items()}
        winner = min(errors, key=errors.__getitem__)
        best = fits[winner]
        rig, free = (stribeck_rig if winner == "stribeck" else bit_rock_rig)()
        stability = window_stability(rec, rig, free, STABILITY_WINDOWS,
                                     known={FIT_WINDOW: best}, stick_speed=STICK_SPEED,
                                     options=FitOptions(segment=0.5))
        say(f"models on every 4-s window of {SPAN[0]:g}-{SPAN[1]:g} s, scored on those no "
            "fit used (error in units of the targets or the spread):")
        models, validations = compare_models(rec, fits, winner, args.quiet)
        chosen = min(models, key=lambda n: models[n]["mean_window_error"])
        part = rec.window(*FIT_WINDOW)
        operating = float(np.mean(part.omega_u))
        bit = np.asarray(part.omega_l, dtype=float)
        beyond = beyond_the_data(best.rig, operating,
                                 (float(bit.min()), float(bit.mean()), float(bit.max())),
                                 args.diagram)
    except (StickslipError, OSError) as exc:
        print(f"ufrj_identification: error: {exc}", file=sys.stderr)
        return 2
    for name in fits:
        say(f"{name}: validation error {100 * errors[name]:.1f} % (mean over period, peak, "
            f"mean speed and stick time of {len(VALIDATION)} windows)")
    say(f"winner: {winner}\n{best.summary()}")
    say(stability.summary())
    say(validations[chosen].summary())
    say(f"chosen model: {chosen} (lowest mean window error over the validation windows)")
    found = "found" if beyond["stick_slip_at_constant_speed"] else "nowhere"
    say(f"constant top speed: stick-slip {found} "
        f"in {[round(r['top_speed'], 3) for r in beyond['steady_states']]} rad/s; equilibria "
        f"{'all stable' if beyond['equilibria_stable'] else 'not all stable'}")
    out = {"source": str(path), "law": winner, "rig": best.rig.to_dict(),
           "parameters": best.estimates, "standard_errors": best.standard_errors,
           "windows": list(best.windows), "statistics": list(STATISTICS),
           "law_comparison": {name: {"validation_error": errors[name],
                                     "fit_percent": fits[name].shape.fit_percent,
                                     "windows": list(fits[name].windows)}
                              for name in fits},
           "window_stability": stability.to_dict(), "models": models, "chosen": chosen,
           "beyond_the_data": beyond,
           "torque_scale": best.scale, "elapsed_s": time.perf_counter() - began}
    if args.json:
        from stickslip._io import atomic_write_json

        atomic_write_json(args.json, json.loads(json.dumps(out, default=_jsonable)))
    if args.plot:
        best.plot(args.plot)
    if args.validation_plot:
        validations[chosen].plot(args.validation_plot)
    if args.rig_out:
        from stickslip.rig import Rig as _Rig

        _Rig.from_dict(models[chosen]["rig"]).to_toml(str(args.rig_out))
    return 0


def _jsonable(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(type(value).__name__)


if __name__ == "__main__":
    sys.exit(main())
