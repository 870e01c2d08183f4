"""A speed-driven rig with a compliant top: a motor at the measured top speed, a coupling and
a top inertia above the string (issue 33).

On the UFRJ rig the measured top speed itself oscillates at the stick-slip frequency: the
drive is not stiff. The two-inertia model takes that oscillation as given; this one puts a
compliance between the measured speed and the string. Three inertias, top to bottom:

* ``motor``: follows the input (a ``speed`` drive) -- the measured top speed, cleaned of its
  spikes (:func:`~stickslip.identify.speed_driven.speed_driven_recording`), or, with
  ``smoothing`` > 0, its moving average over that many seconds (a slow set-point: the
  oscillation at the stick-slip frequency must then come from the model);
* ``top``: the inertia J_t [kg m^2] below the coupling (k_c [N m/rad], c_c [N m s/rad]);
* ``bit``: the friction element below the string (k, c), its law scaled by the measured
  weight on bit.

:func:`predict_compliant_window` is a window predictor for
:func:`~stickslip.identify.validation.validate_record` and
:func:`~stickslip.identify.loop_fit.fit_loop`; :func:`compliant_top_rig` builds the rig from a
two-inertia speed-driven one.

Units: SI with radians.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..measurement.recording import Recording


def compliant_top_rig(rig: Any, *, J_top: float, k_coupling: float, c_coupling: float) -> Any:
    """The two-inertia speed-driven ``rig`` (top, bit) with a motor, a coupling (k_coupling
    [N m/rad], c_coupling [N m s/rad]) and a top inertia J_top [kg m^2] above its string.
    Paths of the result: ``spring1`` the coupling, ``spring2`` the string, ``top.J``."""
    import dataclasses

    from ..rig import Inertia, Spring

    if rig.drive.kind != "speed" or rig.n != 2:
        raise InputError(f"rig {rig.name!r}: a compliant top is added to a two-inertia rig "
                         "with a speed drive")
    motor = Inertia("motor", 1.0)
    top = dataclasses.replace(rig.inertias[0], J=float(J_top))
    return dataclasses.replace(
        rig, name=f"{rig.name}-compliant", inertias=(motor, top, rig.inertias[1]),
        springs=(Spring(float(k_coupling), float(c_coupling)), rig.springs[0]),
        description=(rig.description + "; " if rig.description else "")
        + "a motor at the measured top speed, a coupling and a top inertia above the string")


def _moving_average(t: NDArray[np.float64], x: NDArray[np.float64], width: float
                    ) -> NDArray[np.float64]:
    from scipy.ndimage import uniform_filter1d

    n = max(1, int(round(width / float(np.median(np.diff(t))))))
    return np.asarray(uniform_filter1d(x, n, mode="nearest"), dtype=float)


def predict_compliant_window(rig: Any, rec: Recording, window: tuple[float, float], *,
                             smoothing: float = 0.0) -> dict[str, NDArray[np.float64]]:
    """The three-inertia ``rig`` (motor, top, bit; :func:`compliant_top_rig`) run freely over
    ``window`` of ``rec`` from the measured state at its start: the motor at the measured top
    speed (its moving average over ``smoothing`` [s] when > 0), the top and the bit at their
    measured speeds, the string's twist from the measured torque and the coupling carrying
    the same torque. Returns ``t``, ``bit_speed``, ``top_speed`` (the top inertia's) and
    ``torque`` (the string's, the sensor's reading) at the recording's samples."""
    from ..simulation.engine import simulate
    from .speed_driven import speed_driven_recording

    if rig.n != 3 or rig.drive.kind != "speed":
        raise InputError(f"rig {rig.name!r}: the compliant-top prediction needs three "
                         "inertias (motor, top, bit) and a speed drive")
    part = speed_driven_recording(rec, window=window)
    t = np.asarray(part.t, dtype=float)
    top, bit = np.asarray(part.u, dtype=float), np.asarray(part.omega_l, dtype=float)
    motor = _moving_average(t, top, smoothing) if smoothing > 0 else top
    coupling, string = rig.springs
    torque0 = 0.0 if part.torque is None else float(part.torque[0])
    string0 = -(torque0 + string.c * (bit[0] - top[0])) / string.k
    coupling0 = -(torque0 + coupling.c * (top[0] - motor[0])) / coupling.k
    x0 = np.array([coupling0, string0, motor[0], top[0], max(bit[0], 0.0)])
    forces = None if part.normal_force is None else {
        rig.names[2]: (t, np.asarray(part.normal_force, dtype=float))}
    dense = simulate(rig, (t, motor), float(t[-1]), t0=float(t[0]), x0=x0,
                     rate=1.0 / float(np.median(np.diff(t))), normal_force=forces)
    bit_sim = np.interp(t, dense.t, dense.speed(rig.names[2]))
    top_sim = np.interp(t, dense.t, dense.speed(rig.names[1]))
    twist = np.interp(t, dense.t, dense.twists[:, 1])
    return {"t": t, "bit_speed": bit_sim, "top_speed": top_sim,
            "torque": -(string.k * twist + string.c * (bit_sim - top_sim))}


__all__ = ["compliant_top_rig", "predict_compliant_window"]
