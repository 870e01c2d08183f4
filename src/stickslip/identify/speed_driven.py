"""A recording of a speed-driven rig made ready for identification (issue 16: real data).

A laboratory or field rig whose top follows its drive (the UFRJ rig of
``../shared/reference/rigs.md`` section 4) is modelled with a ``speed`` drive fed with the
*measured* top speed; the fit compares the model's bit with the measured bit. What the
identification needs from a recording of speeds (top, bit), torque on bit and weight on bit:

* the input ``u``: the top speed [rad/s], cleaned of its spikes by the robust outlier filter
  of the experimental analysis (:func:`stickslip.experiment.outliers.remove_outliers`, the
  same two-sided Hampel filter and settings as :class:`~stickslip.experiment.RecordOptions`);
* angles ``theta_u``, ``theta_l`` [rad]: the speeds integrated (trapezoid rule, 0 at the
  window's start), since the fit's residuals are the filtered derivatives of the angles;
* the weight on bit, if recorded, as the bit's normal force varying in time
  (:func:`stickslip.simulation.inputs.with_normal_forces`); it must be > 0.

Units: SI with radians (speeds rad/s, torque N m, force N).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import DataError, InputError
from ..measurement.recording import Recording


def integrated(t: NDArray[np.float64], omega: NDArray[np.float64]) -> NDArray[np.float64]:
    """The angle [rad] of a speed record [rad/s]: trapezoid rule, 0 at t[0]."""
    out = np.zeros(t.size)
    np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t), out=out[1:])
    return out


def speed_driven_recording(rec: Recording, *, window: tuple[float, float] | None = None,
                           clean_top: bool = True) -> Recording:
    """``rec`` (columns t, omega_u, omega_l, optionally torque and normal_force) as the
    identification of a speed-driven rig reads it: input u = the (cleaned) top speed,
    angles integrated from the speeds, restricted to ``window`` = (t0, t1) [s].

    Raises
    ------
    InputError
        For a window outside the recording or too short.
    DataError
        For a recording without top or bit speed, or a weight on bit <= 0.
    """
    from ..experiment.outliers import remove_outliers
    from ..experiment.record import RecordOptions

    if rec.omega_u is None or rec.omega_l is None:
        raise DataError(f"{rec.source}: a speed-driven identification needs the top and the "
                        "bit speed (columns omega_u and omega_l)")
    if window is not None:
        t0, t1 = (float(v) for v in window)
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise InputError(f"window ({t0!r}, {t1!r}) s must be finite and increasing")
        if t0 < rec.t[0] - 1e-9 or t1 > rec.t[-1] + 1e-9:
            raise InputError(f"window [{t0:g}, {t1:g}] s lies outside the recording "
                             f"{rec.source} ([{rec.t[0]:g}, {rec.t[-1]:g}] s)")
        rec = rec.window(t0, t1)
    if rec.n_samples < 20:
        raise InputError(f"{rec.source}: the window holds {rec.n_samples} samples; at least "
                         "20 are needed")
    if rec.normal_force is not None:
        low = np.flatnonzero(~(rec.normal_force > 0))
        if low.size:
            raise DataError(f"{rec.source}: the weight on bit must be > 0 N; it is "
                            f"{float(rec.normal_force[low[0]]):g} N at t = "
                            f"{float(rec.t[low[0]]):g} s (row {low[0] + 1} of the window)")
    t = np.asarray(rec.t, dtype=float)
    top = np.asarray(rec.omega_u, dtype=float)
    report: Any = None
    if clean_top:
        opts = RecordOptions()
        half = max(2, int(round(opts.outlier_window / float(np.median(np.diff(t))))))
        top, report = remove_outliers(t, top, half, opts.outlier_sigmas, noise=0.0,
                                      rel_floor=opts.outlier_rel)
    metadata = dict(rec.metadata)
    if report is not None:
        metadata["top_speed_outliers"] = int(report.indices.size)
    return rec.replace(u=top, omega_u=top, theta_u=integrated(t, top),
                       theta_l=integrated(t, np.asarray(rec.omega_l, dtype=float)),
                       metadata=metadata)


__all__ = ["integrated", "speed_driven_recording"]
