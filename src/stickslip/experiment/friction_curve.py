"""Friction curve of a recording: torque on bit against bit speed in the slip phases, binned by
speed, with the breakaway torque of each stick phase.

What the torque on bit measures, why stick samples are left out and what the inertia
correction does: ``docs/experiment.md``, "Friction curve".
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..measurement.noise import MAD_TO_SIGMA
from ._samples import FloatArray, IntArray


@dataclass(frozen=True, eq=False)
class FrictionCurve:
    """Torque on bit against bit speed in the slip phases, binned by speed.

    In a stick phase the contact holds whatever torque the string applies (static friction
    is set-valued at zero speed), so only its largest value, the breakaway torque, is kept.
    A sensor above the bit's inertia reads ``T_friction + J_below omega'``: the accelerating
    and decelerating branches are reported apart, and ``bit_inertia`` subtracts the inertial
    torque (torque positive when it drives the bit forwards).

    Attributes
    ----------
    omega : array
        Bin centres [rad/s] (bins with at least ``friction_min_count`` samples).
    torque : array
        Median torque per bin [N m].
    spread : array
        Scaled MAD of the torque per bin [N m].
    count : int array
        Samples per bin.
    torque_accelerating, torque_decelerating : array
        Median torque of the samples with omega' > 0 and omega' < 0 [N m] (NaN if fewer than
        ``friction_min_count``).
    edges : array
        Edges of the reported bins [rad/s], shape (n, 2).
    breakaway : array
        Largest torque in each stick phase that ended inside the analysed part [N m].
    inertia_corrected : bool
        Whether ``bit_inertia * omega'`` was subtracted.
    n_samples : int
        Slip samples used.
    """

    omega: FloatArray
    torque: FloatArray
    spread: FloatArray
    count: IntArray
    torque_accelerating: FloatArray
    torque_decelerating: FloatArray
    edges: FloatArray
    breakaway: FloatArray
    inertia_corrected: bool
    n_samples: int

    @property
    def points(self) -> list[tuple[float, float]]:
        """``(omega [rad/s], torque [N m])`` per bin."""
        return [(float(w), float(q)) for w, q in zip(self.omega, self.torque, strict=True)]

    def to_list(self) -> list[dict[str, Any]]:
        return [{"omega": float(self.omega[i]), "torque": float(self.torque[i]),
                 "spread": float(self.spread[i]), "count": int(self.count[i]),
                 "torque_accelerating": float(self.torque_accelerating[i]),
                 "torque_decelerating": float(self.torque_decelerating[i])}
                for i in range(self.omega.size)]


def slip_friction_curve(t: FloatArray, omega: FloatArray, torque: FloatArray, *,
                        stick_phases: FloatArray, analysed: tuple[float, float],
                        release_speed: float, excluded: NDArray[np.bool_], half_width: int,
                        inertia: float | None, bins: int, min_count: int
                        ) -> tuple[FrictionCurve, FloatArray]:
    """The friction curve of the analysed slip samples of a cleaned record.

    Parameters
    ----------
    t, omega, torque : arrays (n,)
        Times [s], speed [rad/s] and torque on bit [N m], outliers already replaced.
    stick_phases : array (m, 2)
        Stick phases [s].
    analysed : (float, float)
        The analysed part [s]; breakaway torques only of stick phases ending inside it.
    release_speed : float
        Slip samples are faster than this [rad/s] (the stick band's release level).
    excluded : bool array (n,)
        Samples left out (the outliers of either channel).
    half_width : int
        omega' is a central difference over ``2 half_width`` samples.
    inertia : float or None
        Inertia below the torque sensor [kg m^2/rad]; subtracts ``inertia * omega'``.
    bins, min_count : int
        Speed bins, and the fewest samples of a reported bin (or branch median).

    Returns
    -------
    (FrictionCurve, array (n,))
        The curve and the torque it was binned from [N m] (inertia-corrected if asked).
    """
    h = half_width
    t0, t1 = analysed
    # omega' by a central difference over the outlier window: smooth enough to give the sign
    # of the acceleration (and the inertial torque) without amplifying sample noise
    dw = np.empty_like(omega)
    dw[h:-h] = (omega[2 * h:] - omega[:-2 * h]) / (t[2 * h:] - t[:-2 * h])
    dw[:h], dw[-h:] = dw[h], dw[-h - 1]
    corrected = inertia is not None and inertia > 0
    q = torque
    q_held = q  # during stick omega' = 0: the reading needs no inertia correction there
    if corrected and inertia is not None:
        q = q - inertia * dw
    in_part = (t >= t0) & (t <= t1)
    stuck = np.zeros(t.size, dtype=bool)
    for a, b in stick_phases:
        stuck |= (t >= a) & (t <= b)
    slip = in_part & ~stuck & (np.abs(omega) > release_speed) & ~excluded
    breakaway = []
    for a, b in stick_phases:
        if a >= t0 and b <= t1 and b < t[-1]:
            inside = (t >= a) & (t <= b)
            if inside.any():
                breakaway.append(float(np.max(q_held[inside])))
    curve = bin_curve(omega[slip], q[slip], dw[slip], bins=bins, min_count=min_count)
    return replace(curve, breakaway=np.array(breakaway), inertia_corrected=corrected), q


def bin_curve(w: FloatArray, q: FloatArray, dw: FloatArray, *, bins: int,
              min_count: int) -> FrictionCurve:
    """Median (scaled MAD, count) torque ``q`` [N m] per speed bin of ``w`` [rad/s], and the
    medians of the samples with ``dw`` > 0 and < 0; bins with fewer than ``min_count``
    samples are left out. ``breakaway`` empty, ``inertia_corrected`` False."""
    empty = np.zeros(0)
    if w.size < min_count:
        return FrictionCurve(empty, empty, empty, np.zeros(0, dtype=np.intp), empty, empty,
                             empty.reshape(0, 2), empty, False, int(w.size))
    edges = np.linspace(float(w.min()), float(w.max()), bins + 1)
    which = np.clip(np.searchsorted(edges, w, side="right") - 1, 0, bins - 1)
    rows = []
    for k in range(bins):
        sel = which == k
        count = int(sel.sum())
        if count < min_count:
            continue
        qk = q[sel]
        med = float(np.median(qk))
        acc, dec = qk[dw[sel] > 0], qk[dw[sel] < 0]
        rows.append((float(np.median(w[sel])), med,
                     MAD_TO_SIGMA * float(np.median(np.abs(qk - med))), count,
                     float(np.median(acc)) if acc.size >= min_count else math.nan,
                     float(np.median(dec)) if dec.size >= min_count else math.nan,
                     edges[k], edges[k + 1]))
    cols: list[Sequence[float]] = (list(zip(*rows, strict=True)) if rows
                                   else [[] for _ in range(8)])
    return FrictionCurve(omega=np.array(cols[0], dtype=float),
                         torque=np.array(cols[1], dtype=float),
                         spread=np.array(cols[2], dtype=float),
                         count=np.array(cols[3], dtype=np.intp),
                         torque_accelerating=np.array(cols[4], dtype=float),
                         torque_decelerating=np.array(cols[5], dtype=float),
                         edges=np.column_stack([np.array(cols[6], dtype=float),
                                                np.array(cols[7], dtype=float)]),
                         breakaway=empty, inertia_corrected=False, n_samples=int(w.size))
