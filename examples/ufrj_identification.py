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
3. **Prediction**: the fitted rig run freely over each window from the measured state at its
   start, beside the recording's own statistics (period, peak and mean bit speed, stick time
   per cycle, torque on bit peak and trough).
4. **Stability across windows**: the winner fitted again on 42-46 s, the parameters compared
   within their combined standard errors.
5. **Beyond the data**: the fitted rig at constant imposed top speeds (bifurcation diagram and
   steady states from rest and from a stuck bit): where would stick-slip stop?

Usage::

    python examples/ufrj_identification.py [--data DIR] [--json F] [--plot F] [--diagram F]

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
from stickslip.friction import BitRockFriction, StribeckFriction
from stickslip.identify.fit import FitOptions
from stickslip.identify.speed_driven import STATISTICS, identify_speed_driven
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
SECOND_WINDOW = (42.0, 46.0)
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, default=DATA_DIR,
                        help="folder of 175_completo.mat (default ../shared/data/ufrj-rig)")
    parser.add_argument("--json", type=Path, help="write the results as JSON")
    parser.add_argument("--plot", type=Path, help="write the fit and validation figure")
    parser.add_argument("--diagram", type=Path, help="write the fitted rig's bifurcation "
                        "diagram in the constant top speed, the operating point on it")
    args = parser.parse_args(argv)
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
        errors = {name: validation_error(fit) for name, fit in fits.items()}
        winner = min(errors, key=errors.__getitem__)
        best = fits[winner]
        rig, free = (stribeck_rig if winner == "stribeck" else bit_rock_rig)()
        second = identify_speed_driven(rec, rig, free, window=SECOND_WINDOW,
                                       stick_speed=STICK_SPEED,
                                       options=FitOptions(segment=0.5))
        stability = {}
        for key, value in best.estimates.items():
            other = second.estimates[key]
            combined = math.hypot(best.standard_errors[key], second.standard_errors[key])
            stability[key] = {"fit_37_41": value, "fit_42_46": other,
                              "z": (value - other) / combined if combined > 0 else math.inf}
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
        print(f"{name}: validation error {100 * errors[name]:.1f} % (mean over period, peak, "
              f"mean speed and stick time of {len(VALIDATION)} windows)")
    print(f"winner: {winner}\n{best.summary()}")
    print("stability across windows (fitted on 37-41 s and on 42-46 s):")
    for key, row in stability.items():
        print(f"  {key:<22} {row['fit_37_41']:12.6g} {row['fit_42_46']:12.6g}  "
              f"z = {row['z']:+.2f}")
    found = "found" if beyond["stick_slip_at_constant_speed"] else "nowhere"
    print(f"constant top speed: stick-slip {found} "
          f"in {[round(r['top_speed'], 3) for r in beyond['steady_states']]} rad/s; equilibria "
          f"{'all stable' if beyond['equilibria_stable'] else 'not all stable'}")
    out = {"source": str(path), "law": winner, "rig": best.rig.to_dict(),
           "parameters": best.estimates, "standard_errors": best.standard_errors,
           "windows": list(best.windows), "statistics": list(STATISTICS),
           "law_comparison": {name: {"validation_error": errors[name],
                                     "fit_percent": fits[name].shape.fit_percent,
                                     "windows": list(fits[name].windows)}
                              for name in fits},
           "window_stability": stability, "beyond_the_data": beyond,
           "torque_scale": best.scale, "elapsed_s": time.perf_counter() - began}
    if args.json:
        args.json.write_text(json.dumps(out, indent=1, default=_jsonable))
    if args.plot:
        best.plot(args.plot)
    return 0


def _jsonable(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(type(value).__name__)


if __name__ == "__main__":
    sys.exit(main())
