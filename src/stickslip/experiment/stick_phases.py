"""Stick phases of a measured speed: a hysteresis band around zero, with edges extrapolated to
zero speed.

The method and the evidence for the edge refinement: ``docs/experiment.md``, "Stick phases".
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ._samples import FloatArray, crossing_time


def stick_phases(t: ArrayLike, omega: ArrayLike, threshold: float, *,
                 release_factor: float = 1.5, min_duration: float = 0.0,
                 edge_fit: float = 0.0) -> FloatArray:
    """Stick phases ``(t_start, t_end)`` [s] of a speed signal.

    The disc sticks while ``|omega| <= threshold``; a phase ends only once ``|omega|``
    exceeds ``release_factor * threshold`` (hysteresis), at the last threshold crossing.
    Edges at the crossings overestimate each phase by the time the speed takes to cross the
    band. With ``edge_fit > 1`` each edge moves to the zero of the better of two local models
    fitted to the adjacent slip-side samples with ``threshold < |omega| <= edge_fit *
    threshold``: ``|omega| = b |t - t0|`` (finite slope) or ``c (t - t0)^2`` (zero slope, a
    continuous Stribeck curve at break-away; only if it lowers the squared error by more than
    4 residual variances). A refinement is used only if ``t0`` lies between the crossing and
    the phase's other edge, from at least 4 samples, and keeps at least half the phase.

    Parameters
    ----------
    t, omega : arrays (n,)
        Times [s] and speeds [rad/s].
    threshold : float
        Stick band [rad/s].
    release_factor : float
        A phase ends when ``|omega| > release_factor * threshold``.
    min_duration : float
        Shorter phases are dropped [s].
    edge_fit : float
        Refine the edges (see above); 0 keeps the threshold crossings.

    Returns
    -------
    array (m, 2)
        Times interpolated at the threshold or refined (the record's ends where a phase is cut
        off) [s].
    """
    tt = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(omega, dtype=float))
    inside = a <= threshold
    outside = a > release_factor * threshold
    # hysteresis: the state is set by the last decisive sample (inside or outside the release)
    decisive = inside | outside
    last = np.maximum.accumulate(np.where(decisive, np.arange(a.size), -1))
    state = np.where(last >= 0, inside[np.maximum(last, 0)], False)
    edges = np.diff(state.astype(np.int8), prepend=np.int8(0), append=np.int8(0))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1  # last stuck sample (may be a held one)
    out = []
    for i0, i1 in zip(starts, ends, strict=True):
        i1 = i0 + int(np.flatnonzero(inside[i0:i1 + 1])[-1])  # back to the last in-band sample
        t0 = tt[i0] if i0 == 0 else crossing_time(tt, a, int(i0) - 1, threshold)
        t1 = tt[i1] if i1 == a.size - 1 else crossing_time(tt, a, int(i1), threshold)
        if edge_fit > 1 and t1 > t0:
            f0 = _fitted_edge(tt, a, int(i0) - 1, -1, threshold, edge_fit, t0, t1) \
                if i0 > 0 else t0
            f1 = _fitted_edge(tt, a, int(i1) + 1, +1, threshold, edge_fit, t1, t0) \
                if i1 < a.size - 1 else t1
            # a short phase of a smoothed signal (a low-pass filtered tachometer approaches
            # zero tangentially) can extrapolate to nearly nothing: keep its crossings then
            if f1 - f0 >= 0.5 * (t1 - t0):
                t0, t1 = f0, f1
        if t1 - t0 >= min_duration and t1 > t0:
            out.append((t0, t1))
    return np.array(out, dtype=float).reshape(-1, 2)


def overlap(phases: FloatArray, t0: float, t1: float) -> float:
    """Total time [s] of the phases (m, 2) inside [t0, t1] [s]."""
    if phases.size == 0:
        return 0.0
    return float(np.sum(np.clip(np.minimum(phases[:, 1], t1) - np.maximum(phases[:, 0], t0),
                                0.0, None)))


def _fitted_edge(t: FloatArray, a: FloatArray, first: int, step: int, threshold: float,
                 factor: float, crossing: float, other: float) -> float:
    """Zero of a local model through the slip-side samples next to a stick edge (see
    :func:`stick_phases`); ``first`` is the first slip sample, ``step`` the direction away
    from the phase. Returns ``crossing`` when the fit is not usable."""
    idx = []
    i = first
    while 0 <= i < a.size and threshold < a[i] <= factor * threshold:
        idx.append(i)
        i += step
    if len(idx) < 4:
        return crossing
    s = t[idx] - crossing
    y = a[idx]
    fits = {}
    for power in (1.0, 2.0):
        # |omega| = (beta (s - root))^power: a straight line through |omega|^(1/power)
        slope, intercept = np.polyfit(s, y ** (1.0 / power), 1)
        if slope == 0.0:
            return crossing
        root = -intercept / slope
        fits[power] = (root, float(np.sum((y - np.abs(slope * (s - root)) ** power) ** 2)))
    # the zero-slope model only on evidence: its squared error lower by more than 4 residual
    # variances (a 2-sigma likelihood-ratio test with one degree of freedom; why not 1 or 3
    # sigma: docs/experiment.md, "Stick phases")
    variance = min(fits[1.0][1], fits[2.0][1]) / max(len(idx) - 2, 1)
    root = fits[2.0][0] if fits[1.0][1] - fits[2.0][1] > 4.0 * variance else fits[1.0][0]
    # on the stick side of the crossing, not beyond the phase's other edge
    if root * step > 0.0 or abs(root) >= abs(other - crossing):
        return crossing
    return crossing + root
