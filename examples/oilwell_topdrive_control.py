"""Top-drive control of the 4-DOF oilwell string: which controller keeps it free of stick-slip?

Two studies on the built-in rig ``oilwell-4dof-topdrive`` (the string of Navarro-Lopez & Cortes
2007 under a top drive, docs/rigs.md), all with stickslip's exact event-driven closed loop:

1. The stick-slip-free envelopes of the stiff PI, SoftTorque and ZTorque (the tuning rules of
   Kyllingstad & Nessjoen 2009 and Dwars 2015, ``../shared/reference/rigs.md`` section 2) over
   the set-point speed x weight on bit: the lowest weight on bit at which stick-slip exists,
   at each speed (``stickslip control compare``).
2. The observer-based LQR of Cheng, Wu & Chen (2018) as a ``linear`` controller, reproducing
   its published run: from rest at a set-point of 12 rad/s with W_ob = 97 347 N, then a step
   of the weight on bit to 110 000 N at t = 50 s. Published: stick-slip removed, the bit at
   12 rad/s within about 30 s, recovery after the step. The stiff PI runs the same scenario.

Usage::

    python examples/oilwell_topdrive_control.py [--speeds 20] [--json out.json] [--plot-dir D]

Units: SI with radians (speeds rad/s, weight on bit N, torques N m).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import stickslip as ss
from stickslip.analysis.severity import severity
from stickslip.control import controller_rig, stick_slip_envelope
from stickslip.paths import ParameterPath
from stickslip.rig import Rig
from stickslip.sweep.executors import make_executor

SET_POINT = 12.0  # [rad/s], the reference's omega_ref
W_BEFORE, W_AFTER, T_STEP, T_END = 97_347.0, 110_000.0, 50.0, 100.0  # [N], [N], [s], [s]


def _settled_from(t: np.ndarray, bit: np.ndarray, window: np.ndarray) -> float | None:
    """The time [s] from which the bit speed stays within 2 % of the set-point to the end of
    ``window`` (None if it is outside at the window's end)."""
    inside = np.abs(bit[window] - SET_POINT) <= 0.02 * SET_POINT
    times = t[window]
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(times[outside[-1] + 1]) if outside.size else float(times[0])


def weight_step_run(rig: Rig) -> dict:
    """The reference's scenario on ``rig``: from rest at SET_POINT with W_BEFORE, the weight
    on bit stepped to W_AFTER at T_STEP (the second run starts from the first's final state:
    the step is exact)."""
    path = ParameterPath.on(rig, "bit.normal_force")
    before, u = path.set(rig, SET_POINT, W_BEFORE)
    after, _ = path.set(rig, SET_POINT, W_AFTER)
    first = ss.simulate(before, u, T_STEP, rate=100)
    second = ss.simulate(after, u, T_END, t0=T_STEP, x0=first.x_final, rate=100)
    t = np.concatenate([first.t, second.t[1:]])
    bit = np.concatenate([first.speed("bit"), second.speed("bit")[1:]])
    torque = np.concatenate([first.motor_torque, second.motor_torque[1:]])
    sticks = [e.time for e in (*first.events, *second.events)
              if e.disc == "bit" and e.to_mode == "stick"]
    clipped = [e.time for e in (*first.events, *second.events) if e.to_mode.startswith("clip")]
    after_step = t >= T_STEP
    settle = _settled_from(t, bit, ~after_step)
    recover = _settled_from(t, bit, after_step)
    late = t >= T_END - 20.0
    sev = severity(t[late], bit[late], surface_torque=torque[late])
    return {"bit_sticks_after_start_s": [s for s in sticks if s > 1.0],
            "first_breakaway_s": next((e.time for e in first.events
                                       if e.disc == "bit" and e.to_mode == "slip+"), None),
            "settle_time_2pct_s": settle, "bit_speed_at_step": float(first.speed("bit")[-1]),
            "bit_min_after_step": float(bit[after_step].min()),
            "recovered_2pct_at_s": recover, "bit_speed_at_end": float(bit[-1]),
            "peak_motor_torque": float(torque.max()), "min_motor_torque": float(torque.min()),
            "clip_events_s": clipped, "severity_last_20s": sev.to_dict()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--speeds", type=int, default=20, help="set-points of the envelopes")
    parser.add_argument("--json", type=Path, help="write the results as JSON")
    parser.add_argument("--plot-dir", type=Path, help="write the figures here")
    parser.add_argument("--workers", type=int, default=None, help="worker processes")
    args = parser.parse_args(argv)

    rig = Rig.builtin("oilwell-4dof-topdrive")
    began = time.perf_counter()
    executor = make_executor(None, args.workers)
    try:
        envelope = stick_slip_envelope(rig, ["stiff", "soft", "ztorque"],
                                       np.linspace(1.0, 16.0, args.speeds),
                                       value_range=(40e3, 200e3), executor=executor,
                                       quiet=True)
    finally:
        executor.close()
    print(envelope.summary())
    widening = {}
    for name in ("soft", "ztorque"):
        ratios = []
        for a, b in zip(envelope.controller("stiff").boundary,
                        envelope.controller(name).boundary, strict=True):
            if a.value is not None and b.value is not None and a.kind != "below_range":
                ratios.append(b.value / a.value)
        widening[name] = {"speeds_compared": len(ratios),
                          "weight_on_bit_ratio_to_stiff": ratios}
    runs = {name: weight_step_run(controller_rig(rig, name)) for name in ("lqr", "stiff")}
    def seconds(value: float | None) -> str:
        return "never" if value is None else f"{value:.1f} s"

    for name, run in runs.items():
        print(f"{name}: breakaway at {run['first_breakaway_s']:.2f} s, bit within 2 % of "
              f"{SET_POINT:g} rad/s from {seconds(run['settle_time_2pct_s'])}, "
              f"{len(run['bit_sticks_after_start_s'])} stick phase(s) after start, "
              f"min {run['bit_min_after_step']:.3f} rad/s after the step, within 2 % again "
              f"from {seconds(run['recovered_2pct_at_s'])}, peak torque "
              f"{run['peak_motor_torque'] / 1e3:.1f} kN m")
    out = {"envelope": envelope.to_dict(), "widening": widening, "weight_step": runs,
           "elapsed_s": time.perf_counter() - began}
    if args.json:
        args.json.write_text(json.dumps(out, indent=1, allow_nan=False,
                                        default=lambda v: None if isinstance(v, float)
                                        and not math.isfinite(v) else v))
    if args.plot_dir:
        args.plot_dir.mkdir(parents=True, exist_ok=True)
        envelope.plot(args.plot_dir / "envelopes.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
