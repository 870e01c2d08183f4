"""Stick-slip severity numbers of a steady state given as sampled signals.

These are the numbers drilling engineers quote for a run, computed from the bit speed and,
when available, the top (surface) speed and the surface torque over a span that has settled:

``severity`` [-]
    ``(omega_max - omega_min) / (2 omega_mean)`` of the bit speed, the stick-slip severity of
    Kyllingstad & Nessjoen (SPE/IADC 119660, 2009). 0 for steady rotation, 1 when the bit
    just touches zero speed on a symmetric oscillation; the Ritto group's regime maps
    (``/work/shared/reference/rigs.md`` section 3) call a run stick-slip when it is >= 0.8.
``stuck_fraction`` [-]
    Fraction of the time the bit speed is below ``stick_speed``.
``top_speed_std`` [rad/s]
    Standard deviation over time of the top speed (how much the drive lets the surface speed
    oscillate; 0 for a stiff speed-controlled top drive).
``torque_peak_to_peak`` [N m]
    Maximum minus minimum of the surface torque.
``torque_band_energy`` [N^2 m^2]
    The variance of the surface torque carried in the frequency band ``band`` (default
    0.1-10 Hz, where the torsional stick-slip modes of drill strings lie), see
    :func:`severity`.
``mean_bit_speed`` [rad/s], ``duration`` [s]
    Time average of the bit speed and the span analysed.

The signals are taken as the piecewise-linear interpolants of their samples, so that every
statistic is an integral over time divided by the span: sampling that is non-uniform in time
(a simulator's adaptive steps, event times) gives the same numbers as uniform sampling, to
the accuracy of the interpolation, rather than weighting densely sampled stretches more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import finite_array, finite_number
from ..errors import InputError

__all__ = ["Severity", "severity"]

#: default stick threshold relative to the largest bit speed [-]
_RELATIVE_STICK = 1e-3
#: absolute floor of the default stick threshold [rad/s]
_STICK_FLOOR = 1e-9
#: fewest uniform points the torque is resampled onto for its spectrum
_MIN_SPECTRUM_POINTS = 64

#: time mean of the bit speed, relative to its largest magnitude, taken as zero [-]
_ZERO_MEAN = 1e-12

_Array = NDArray[np.float64]


@dataclass(frozen=True)
class Severity:
    """Stick-slip severity numbers of one steady state (see :mod:`stickslip.analysis.severity`).

    Attributes
    ----------
    severity : float
        ``(omega_max - omega_min) / (2 omega_mean)`` of the bit speed [-]; ``inf`` when the
        bit speed varies but its mean is <= 0, NaN when it is constant and <= 0.
    stuck_fraction : float
        Fraction of the time the bit speed is below the stick threshold [-].
    top_speed_std : float
        Standard deviation over time of the top speed [rad/s]; NaN if no top speed was given.
    torque_peak_to_peak : float
        Peak-to-peak surface torque [N m]; NaN if no surface torque was given.
    torque_band_energy : float
        Variance of the surface torque carried in the analysis band [N^2 m^2]; NaN if no
        surface torque was given.
    mean_bit_speed : float
        Time average of the bit speed [rad/s].
    duration : float
        Span analysed, ``t[-1] - t[0]`` [s].
    """

    severity: float
    stuck_fraction: float
    top_speed_std: float
    torque_peak_to_peak: float
    torque_band_energy: float
    mean_bit_speed: float
    duration: float

    def to_dict(self) -> dict[str, float]:
        """The numbers by field name, JSON-safe: NaN (and the ``inf`` severity of a bit that
        does not turn forward on average) become ``None``, as in the package's JSON files."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = float(getattr(self, f.name))
            out[f.name] = value if math.isfinite(value) else None
        return out


def severity(t: Any, bit_speed: Any, *, top_speed: Any = None, surface_torque: Any = None,
             stick_speed: float | None = None, band: tuple[float, float] = (0.1, 10.0),
             periodic: bool = False) -> Severity:
    """Stick-slip severity numbers of a steady state given as sampled signals.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 3; the spacing may be non-uniform.
    bit_speed : array_like, shape (n,)
        Bit speed [rad/s] at ``t``.
    top_speed : array_like, shape (n,), optional
        Top (surface) speed [rad/s] at ``t``; without it ``top_speed_std`` is NaN.
    surface_torque : array_like, shape (n,), optional
        Surface torque [N m] at ``t``; without it the torque numbers are NaN.
    stick_speed : float, optional
        Stick threshold [rad/s], > 0: the bit counts as stuck while its speed is below it
        (reverse rotation counts too). Default ``1e-3 * max |bit_speed|``, at least 1e-9
        rad/s, which suits simulated runs where a stuck bit is exactly 0; for measured,
        noisy speeds pass a threshold above the noise (e.g. 5 rpm = 0.5236 rad/s).
    band : (float, float), optional
        Frequency band ``(lo, hi)`` [Hz] of ``torque_band_energy``, ``0 <= lo < hi``; ``hi``
        may be ``inf``. Default 0.1-10 Hz.
    periodic : bool, optional
        The samples are exactly one period of a periodic orbit (last sample = first sample);
        this makes the torque spectrum exact for a periodic signal (see Notes).

    Returns
    -------
    Severity

    Raises
    ------
    InputError
        A signal of the wrong length, with NaN or infinite entries or not 1-D; fewer than 3
        samples; ``t`` not strictly increasing; ``stick_speed`` not positive and finite;
        ``band`` not a pair with ``0 <= lo < hi``.

    Notes
    -----
    Each signal ``x`` is the piecewise-linear interpolant of its samples over
    ``[t0, t1] = [t[0], t[-1]]``, span ``D = t1 - t0``:

    - time mean ``<x> = (1/D) int x dt`` (trapezoid rule, exact for the interpolant);
    - standard deviation ``sqrt((1/D) int (x - <x>)^2 dt)`` (trapezoid rule on the squared
      deviation, exact for band-limited periodic signals sampled uniformly over whole
      periods);
    - stuck fraction: the measure of ``{t : x(t) < stick_speed}`` of the interpolant over
      ``D``, with the threshold crossings located inside their sampling intervals.

    ``severity`` is ``(max - min) / (2 <omega>)`` of the bit-speed samples. A bit that does not
    turn forward on average (``<omega> <= 0``, where a mean within ``1e-12 max |omega|`` of
    zero counts as zero: rounding) has no meaningful ratio: the result is ``inf`` if the
    speed varies and NaN if it is constant (a bit at rest, or turning backwards steadily). So
    the criterion ``severity >= 0.8`` calls a varying speed that does not advance the bit
    stick-slip (``inf``) and a bit at rest throughout neither (comparisons with NaN are
    false); never is the severity negative.

    ``torque_band_energy`` is the variance of the surface torque carried in ``band``. The
    torque is resampled by linear interpolation onto ``N`` uniform points (``N`` the number of
    samples, at least 64), its mean removed, and the one-sided power spectrum taken with
    ``numpy.fft.rfft``: ``P_0 = |X_0|^2 / N^2``, ``P_k = 2 |X_k|^2 / N^2`` for ``0 < k < N/2``
    and ``P_{N/2} = |X_{N/2}|^2 / N^2`` (N even), at frequencies ``f_k = k / (N dt)``. By
    Parseval the sum of ``P_k`` over all ``k`` is the mean of the squared deviation of the
    resampled torque, its variance [N^2 m^2]; ``torque_band_energy`` is the sum over
    ``band[0] <= f_k <= band[1]``. A sinusoid of amplitude ``b`` on a bin contributes
    ``b^2 / 2``.

    With ``periodic=False`` the grid is ``N`` points from ``t0`` to ``t1`` inclusive,
    ``dt = D / (N - 1)``, and no window is applied (a non-integer number of periods leaks
    power into neighbouring bins, which matters only near the band edges). With
    ``periodic=True`` the samples are one period and the grid is ``t0 + k D / N``,
    ``k = 0 .. N-1``, without repeating the endpoint, so ``dt = D / N``, the bins are the
    harmonics of the period ``D`` and the spectrum of a periodic signal is exact; here ``N``
    is the number of distinct samples (``n - 1``, at least 64), so that uniformly sampled
    periods are not interpolated at all.

    References
    ----------
    Kyllingstad, A. & Nessjoen, P. J., "A new stick-slip prevention system", SPE/IADC
    119660, 2009 (the severity ratio). Ritto group (UFRJ) regime maps, criterion
    severity >= 0.8 over the second half of a run: ``/work/shared/reference/rigs.md`` section 3.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 2001)
    >>> s = severity(t, 10.0 + 4.0 * np.sin(2 * np.pi * t))
    >>> round(s.severity, 6), s.stuck_fraction
    (0.4, 0.0)
    """
    time = finite_array("t", t)
    n = time.size
    if n < 3:
        raise InputError(f"t needs at least 3 samples, got {n}")
    steps = np.diff(time)
    if not np.all(steps > 0):
        k = int(np.argmax(steps <= 0)) + 1
        raise InputError(f"t must be strictly increasing: t[{k}] = {time[k]!r} does not "
                         f"follow t[{k - 1}] = {time[k - 1]!r}")
    omega = _signal("bit_speed", bit_speed, n)
    lo, hi = _band(band)
    span = float(time[-1] - time[0])

    if stick_speed is None:
        threshold = max(_RELATIVE_STICK * float(np.max(np.abs(omega))), _STICK_FLOOR)
    else:
        threshold = finite_number("stick_speed", stick_speed)
        if threshold <= 0:
            raise InputError(f"stick_speed = {threshold!r} must be positive [rad/s]")

    mean = _time_mean(time, omega)
    ptp = float(np.max(omega) - np.min(omega))
    # a mean within rounding of zero (a whole period of a zero-mean oscillation integrates to
    # ~1e-17, not 0) is zero: its ratio would be a meaningless 1e16 of either sign
    if mean > _ZERO_MEAN * float(np.max(np.abs(omega))):
        ratio = ptp / (2.0 * mean)
    else:
        ratio = math.inf if ptp > 0 else math.nan

    top_std = math.nan
    if top_speed is not None:
        top = _signal("top_speed", top_speed, n)
        top_mean = _time_mean(time, top)
        # max(0, .): the trapezoid of a square cannot be negative, but guard the sqrt
        top_std = math.sqrt(max(0.0, _time_mean(time, (top - top_mean) ** 2)))

    torque_ptp = band_energy = math.nan
    if surface_torque is not None:
        torque = _signal("surface_torque", surface_torque, n)
        torque_ptp = float(np.max(torque) - np.min(torque))
        band_energy = _band_energy(time, torque, lo, hi, periodic)

    return Severity(severity=ratio, stuck_fraction=_below_fraction(time, omega, threshold),
                    top_speed_std=top_std, torque_peak_to_peak=torque_ptp,
                    torque_band_energy=band_energy, mean_bit_speed=mean, duration=span)


def _signal(name: str, values: Any, n: int) -> _Array:
    """``values`` as a finite 1-D float array of ``n`` samples (the length of ``t``)."""
    array: _Array = finite_array(name, values)
    if array.size != n:
        raise InputError(f"{name} has {array.size} samples but t has {n}")
    return array


def _band(band: Any) -> tuple[float, float]:
    """The band ``(lo, hi)`` [Hz] with ``0 <= lo < hi`` (``hi`` may be infinite)."""
    try:
        lo_value, hi_value = band
    except (TypeError, ValueError):
        raise InputError(f"band = {band!r} must be a pair (lo, hi) of frequencies [Hz]") from None
    lo = finite_number("band[0]", lo_value)
    # an infinite upper edge is a useful "everything above lo", so only NaN is refused here
    hi = math.inf if _is_plus_inf(hi_value) else finite_number("band[1]", hi_value)
    if not 0 <= lo < hi:
        raise InputError(f"band = ({lo!r}, {hi!r}) must satisfy 0 <= lo < hi [Hz]")
    return lo, hi


def _is_plus_inf(value: Any) -> bool:
    try:
        return (not isinstance(value, (bool, str, bytes))) and float(value) == math.inf
    except (TypeError, ValueError, OverflowError):
        return False


def _time_mean(time: _Array, x: _Array) -> float:
    """``(1/D) int x dt`` by the trapezoid rule [unit of x]."""
    # written out rather than np.trapezoid / np.trapz, whose name differs across numpy 1 and 2
    area = float(np.sum(0.5 * (x[1:] + x[:-1]) * np.diff(time)))
    return area / float(time[-1] - time[0])


def _below_fraction(time: _Array, x: _Array, level: float) -> float:
    """Fraction of ``[t0, t1]`` in which the linear interpolant of ``x`` is below ``level``.

    Counting samples would weight densely sampled stretches (a simulator refines its steps
    around stick events) more than sparse ones; the crossings are located in their intervals
    so that the fraction is a measure of time."""
    u, v = x[:-1] - level, x[1:] - level
    part = np.where((u < 0) & (v < 0), 1.0, 0.0)
    crossing = (u < 0) != (v < 0)
    # in a crossing interval u and v have opposite signs (or one is 0), so u - v != 0 and the
    # crossing lies at the fraction u / (u - v) of the interval from its start
    with np.errstate(divide="ignore", invalid="ignore"):
        at = np.where(crossing, u / np.where(crossing, u - v, 1.0), 0.0)
    part = np.where(crossing & (u < 0), at, part)
    part = np.where(crossing & (v < 0), 1.0 - at, part)
    dt = np.diff(time)
    return float(np.sum(part * dt) / np.sum(dt))


def _band_energy(time: _Array, torque: _Array, lo: float, hi: float, periodic: bool) -> float:
    """Variance of ``torque`` in ``lo <= f <= hi`` [N^2 m^2] (definition in :func:`severity`)."""
    span = float(time[-1] - time[0])
    if periodic:
        # the last sample repeats the first: n - 1 distinct samples of one period, on a grid
        # that stops one step short of t1 so the FFT sees an exactly periodic sequence
        count = max(time.size - 1, _MIN_SPECTRUM_POINTS)
        dt = span / count
        grid = time[0] + dt * np.arange(count)
    else:
        count = max(time.size, _MIN_SPECTRUM_POINTS)
        dt = span / (count - 1)
        grid = np.linspace(time[0], time[-1], count)
    samples = np.interp(grid, time, torque)
    samples = samples - np.mean(samples)
    spectrum = np.abs(np.fft.rfft(samples)) ** 2 / count**2
    # one-sided: every bin but DC and (for even N) Nyquist stands for +f and -f
    spectrum[1:(count + 1) // 2] *= 2.0
    freq = np.fft.rfftfreq(count, d=dt)
    return float(np.sum(spectrum[(freq >= lo) & (freq <= hi)]))
