"""Diagrams of several physical conditions of the rig: Table 1 and two HYPOTHETICAL variants.

The paper's section 5.2 (Figures 13-14) re-identifies the lower-disc friction for a lower
normal force at the brake and for a lower temperature and compares the bifurcation diagrams.
It reports those conditions only qualitatively (figures, no parameter values):

* lower normal force: lower static friction and less negative damping, the Hopf point C and
  the fold E at lower voltages, a smaller coexistence region C..E;
* lower temperature (17-22 degC instead of 25-30 degC): a more viscous oil, full fluid
  lubrication at a lower speed (the friction minimum moves to a lower omega_l), C at a lower
  voltage.

This example does NOT reproduce those measurements. It derives two illustrative parameter
sets from Table 1 that follow the findings above (modest changes, chosen by hand, not
identified from any data), generates SYNTHETIC constant-voltage steady-state recordings of
all three with the measurement model (:func:`stickslip.measurement.synthetic_recording`, an
up-then-down voltage staircase), registers everything in a conditions registry and runs
:func:`stickslip.experiment.compare_conditions` on it: the continuation diagram of every
condition with its experimental (here synthetic) points. It prints the summary and where the
special points A..E moved relative to the nominal condition.

Usage::

    python examples/physical_conditions.py [--out DIR] [--quick]

``--out`` defaults to ``conditions_example/``; ``--quick`` uses a coarser, shorter staircase.
The output directory receives::

    nominal.toml, low_force.toml, cold.toml   parameter sets (Table 1 and two hypothetical)
    recordings/NAME/staircase.csv             one synthetic up/down staircase per condition
    conditions.toml                           the registry (stickslip experiment conditions)
    conditions.json, conditions.png           results and figure

The same registry can be analysed from the command line::

    stickslip experiment conditions --registry DIR/conditions.toml --plot conditions.png
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from stickslip import Parameters
from stickslip.errors import StickslipError
from stickslip.experiment.conditions import compare_conditions, load_conditions
from stickslip.measurement import Staircase, synthetic_recording
from stickslip.vocabulary import Regime

U_MAX = 5.0  # highest voltage of the staircases and the diagrams [V]
SAMPLE_RATE = 200.0  # [Hz]
COUNTS_PER_REV = 4000  # encoder resolution
NOISE_STD = 2e-4  # angle noise [rad], about an eighth of an encoder count
#: staircase (step [V], hold [s]): most transients die out within about 20 s of a step; the
#: stick-slip period reaches about 11 s at 0.5 V, and 3 steady cycles are needed to classify it
STAIRCASE = {"full": (0.5, 60.0), "quick": (0.5, 40.0)}

#: Table 1 at 20.5 N, ondina oil 68, 25-30 degC
NOMINAL = Parameters.nominal()

# The two variants below are HYPOTHETICAL: illustrative changes of Table 1 in the direction
# the paper reports, not identified values (the paper gives none for these conditions).
#
# low_force: Coulomb-like friction scales with the normal force, so both friction levels of
#   the brake are scaled by 0.8 (20.5 N -> 16.4 N). T_sl - T_cl shrinks by the same factor:
#   lower static friction and less negative damping.
# cold: a more viscous oil reaches full fluid lubrication at a lower speed (Stribeck velocity
#   omega_sl 15 % lower, so the friction minimum moves to a lower speed) and adds viscous
#   friction (b_l 20 % higher).
FORCE_SCALE = 0.8
CONDITIONS = {
    "nominal": {
        "changes": {},
        "normal_force": 20.5,
        "temperature": 27.5,  # middle of the paper's 25-30 degC
        "description": "Table 1 of the paper (20.5 N, ondina oil 68, 25-30 degC); "
                       "SYNTHETIC recordings from the measurement model",
        "seed": 1,
    },
    "low_force": {
        "changes": {"T_sl": FORCE_SCALE * NOMINAL.T_sl, "T_cl": FORCE_SCALE * NOMINAL.T_cl},
        "normal_force": FORCE_SCALE * 20.5,
        "temperature": 27.5,
        "description": "HYPOTHETICAL, illustrative only: Table 1 with T_sl and T_cl scaled by "
                       f"{FORCE_SCALE:g} (friction proportional to the normal force); not "
                       "identified values; SYNTHETIC recordings",
        "seed": 2,
    },
    "cold": {
        "changes": {"omega_sl": 0.85 * NOMINAL.omega_sl, "b_l": 1.2 * NOMINAL.b_l},
        "normal_force": 20.5,
        "temperature": 19.5,  # middle of the paper's 17-22 degC
        "description": "HYPOTHETICAL, illustrative only: Table 1 with omega_sl 15 % lower and "
                       "b_l 20 % higher (more viscous oil); not identified values; SYNTHETIC "
                       "recordings",
        "seed": 3,
    },
}
LABELS = ("A", "B", "C", "D", "E")


def write_inputs(out: Path, *, quick: bool) -> Path:
    """Parameter files, synthetic recordings and the registry in ``out``; returns the
    registry's path."""
    step, hold = STAIRCASE["quick" if quick else "full"]
    staircase = Staircase.up_down(0.0, U_MAX, step, hold)
    entries = []
    for name, spec in CONDITIONS.items():
        params = NOMINAL.replace(**spec["changes"])
        header = ("# HYPOTHETICAL parameter set for the example physical_conditions.py: "
                  "illustrative changes\n# of Table 1 (" + ", ".join(
                      f"{k} = {v:.6g}" for k, v in spec["changes"].items())
                  + "), not identified values.\n") if spec["changes"] else \
            "# Table 1 of the paper (nominal condition).\n"
        (out / f"{name}.toml").write_text(header + params.to_toml_string())
        folder = out / "recordings" / name
        folder.mkdir(parents=True, exist_ok=True)
        recording = synthetic_recording(params, staircase, staircase.duration,
                                        sample_rate=SAMPLE_RATE, counts_per_rev=COUNTS_PER_REV,
                                        noise_std=NOISE_STD, seed=spec["seed"])
        recording.to_csv(folder / "staircase.csv")
        entries.append("\n".join([
            f"[conditions.{name}]",
            f'params = "{name}.toml"',
            f"normal_force = {spec['normal_force']:g}  # [N]",
            f"temperature = {spec['temperature']:g}  # [degC]",
            'lubricant = "ondina oil 68"',
            'pad_material = "bronze"',
            f'recordings = "recordings/{name}"',
            f"description = {json.dumps(spec['description'])}",
        ]))
    registry = out / "conditions.toml"
    registry.write_text(
        "# Conditions registry written by examples/physical_conditions.py.\n"
        "# low_force and cold are HYPOTHETICAL (illustrative changes of Table 1); all\n"
        f"# recordings are SYNTHETIC: up/down staircase 0..{U_MAX:g} V in {step:g} V steps held "
        f"{hold:g} s,\n# {SAMPLE_RATE:g} Hz, {COUNTS_PER_REV} counts/rev, angle noise "
        f"{NOISE_STD:g} rad.\n\n" + "\n\n".join(entries) + "\n")
    return registry


def shift_table(results) -> str:
    """Voltages of the special points A..E (and the width E - C of the coexistence region)
    per condition, with the shift from nominal in parentheses."""
    def voltages(name: str) -> dict[str, float]:
        u = {sp.label: sp.u for sp in results.diagrams[name].special_points
             if sp.label in LABELS}
        u["E - C"] = u.get("E", math.nan) - u.get("C", math.nan)
        return u

    columns = LABELS + ("E - C",)
    reference = voltages("nominal")
    lines = [f"{'':<10}" + "".join(f"{label:>9}{'':9}" for label in columns).rstrip()]
    for condition in results.conditions:
        u = voltages(condition.name)
        cells = []
        for label in columns:
            value = u.get(label, math.nan)
            if math.isnan(value):
                cells.append(f"{'-':>18}")
            elif condition.name == "nominal":
                cells.append(f"{value:>9.4f}{'':9}")
            else:
                cells.append(f"{value:>9.4f} ({value - reference[label]:+.3f})")
        lines.append((f"{condition.name:<10}" + "".join(cells)).rstrip())
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("conditions_example"),
                        help="output directory (default conditions_example/)")
    parser.add_argument("--quick", action="store_true",
                        help=f"shorter staircase (holds of {STAIRCASE['quick'][1]:g} s "
                        f"instead of {STAIRCASE['full'][1]:g} s)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        registry = write_inputs(args.out, quick=args.quick)
        conditions = load_conditions(registry)
        results = compare_conditions(conditions, u_max=U_MAX, quiet=True)
        results.to_json(args.out / "conditions.json")
        results.plot(args.out / "conditions.png")
    except StickslipError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {args.out}: {exc}", file=sys.stderr)
        return 2

    print("Physical conditions (low_force and cold are HYPOTHETICAL; recordings SYNTHETIC)\n")
    print(results.summary())
    print("\nspecial points [V] and shift from nominal (model continuation diagrams)")
    print(shift_table(results))
    print("\nsynthetic experiments: voltages with stick-slip [V] per sweep direction")
    for condition in results.conditions:
        points = results.experiments[condition.name].points
        cells = []
        for direction in ("up", "down"):
            volts = sorted(p.u for p in points
                           if p.direction == direction and p.regime == Regime.STICK_SLIP)
            cells.append(f"{direction} " + (", ".join(f"{v:g}" for v in volts) or "none"))
        print(f"  {condition.name:<10} " + "; ".join(cells))
    print(f"\nwritten to {args.out}/: registry {registry.name}, conditions.json, "
          f"conditions.png ({time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
