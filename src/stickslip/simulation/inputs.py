"""Input voltage signals for the simulator.

Three forms are accepted wherever an input ``u`` is expected:

* a number: constant voltage [V];
* samples ``(t_k, u_k)`` (a pair of 1-D arrays, or an (n, 2) array): held piecewise constant
  (zero-order hold, as a DAC drives the amplifier), u(t) = u_k for t_k <= t < t_{k+1}; every
  sample time is a time event of the integrator;
* a callable ``u(t)`` of time [s] returning volts: evaluated at every Runge-Kutta stage. The
  integrator then runs as Python (same algorithm, slower); use samples for speed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._validate import finite_number, short_repr
from ..errors import InputError, WrongTypeError

if TYPE_CHECKING:
    from ..rig import Rig


@dataclass(frozen=True, eq=False)
class InputSignal:
    """A normalised input: zero-order-hold samples, or a callable.

    Attributes
    ----------
    times, values : arrays
        Sample times [s] (strictly increasing) and voltages [V]; for a callable, a single
        placeholder sample.
    func : callable or None
        u(t) for callable inputs.
    scales : array (n, N) or None
        Factors on every inertia's friction scale on the same segments (a normal force that
        varies in time, see :func:`with_normal_forces`); None for constant scales.
    """

    times: NDArray[np.float64]
    values: NDArray[np.float64]
    func: Callable[[float], float] | None = None
    scales: NDArray[np.float64] | None = None

    @property
    def is_callable(self) -> bool:
        return self.func is not None

    @property
    def is_constant(self) -> bool:
        return self.func is None and self.values.shape[0] == 1

    def value(self, t: Any) -> NDArray[np.float64]:
        """u(t) [V] at times ``t`` [s] (vectorised)."""
        t_arr = np.asarray(t, dtype=float)
        func = self.func
        if func is not None:
            return np.vectorize(lambda s: _checked_call(func, s), otypes=[float])(t_arr)
        if self.values.shape[0] == 1:
            return np.full(t_arr.shape, self.values[0])
        index = np.searchsorted(self.times, t_arr, side="right") - 1
        return self.values[np.clip(index, 0, self.values.shape[0] - 1)]

    def checked_func(self) -> Callable[[float, Any, Any, int], float]:
        """The callable in the integrator's ``input_at`` signature, with a NaN check."""
        func = self.func
        assert func is not None

        def input_at(t: float, u_times: Any, u_values: Any, segment: int) -> float:
            return _checked_call(func, t)

        return input_at


def as_input(u: Any, t0: float = 0.0) -> InputSignal:
    """Normalise ``u`` (number, samples or callable) to an :class:`InputSignal`.

    Raises
    ------
    InputError
        For NaN/infinite voltages, unsorted or mismatched samples, samples starting after t0.
    """
    if isinstance(u, InputSignal):
        return u
    if callable(u):
        return InputSignal(np.array([t0]), np.array([math.nan]), func=u)
    if isinstance(u, (int, float, np.integer, np.floating)) and not isinstance(u, bool):
        value = finite_number("input u", u)
        return InputSignal(np.array([t0]), np.array([value]))
    expected = ("input u must be a number, a callable u(t), or samples (t_k, u_k) (a pair of "
                "arrays or an (n, 2) array)")
    try:
        if isinstance(u, tuple) and len(u) == 2:
            times = np.asarray(u[0], dtype=float)
            values = np.asarray(u[1], dtype=float)
        else:
            arr = np.asarray(u, dtype=float)
            if arr.ndim != 2 or arr.shape[1] != 2:
                raise InputError(f"{expected}; got shape {arr.shape}")
            times, values = arr[:, 0], arr[:, 1]
    except (TypeError, ValueError):
        raise InputError(f"{expected}; got {u!r}") from None
    if times.ndim != 1 or values.ndim != 1 or times.shape != values.shape or times.size == 0:
        raise InputError("input samples (t_k, u_k) must be two 1-D arrays of equal, non-zero "
                         f"length; got shapes {times.shape} and {values.shape}")
    bad = np.flatnonzero(~np.isfinite(times) | ~np.isfinite(values))
    if bad.size:
        raise InputError(f"input sample {bad[0]} is not finite: t = {times[bad[0]]!r}, "
                         f"u = {values[bad[0]]!r}")
    steps = np.flatnonzero(np.diff(times) <= 0)
    if steps.size:
        raise InputError(f"input sample times must increase strictly; t[{steps[0] + 1}] = "
                         f"{times[steps[0] + 1]!r} follows t[{steps[0]}] = {times[steps[0]]!r}")
    if times[0] > t0:
        raise InputError(f"input samples start at t = {times[0]!r} s, after the simulation "
                         f"start t0 = {t0!r} s; give a sample at or before t0")
    return InputSignal(np.ascontiguousarray(times), np.ascontiguousarray(values))


def _checked_call(func: Callable[[float], float], t: float) -> float:
    try:
        value = float(func(t))
    except InputError:
        raise
    except Exception as exc:  # the user's callable failed: say where
        raise InputError(f"input u(t) raised {type(exc).__name__} at t = {t!r} s: {exc}") from exc
    if not math.isfinite(value):
        raise InputError(f"input u(t) returned {value!r} at t = {t!r} s; it must be finite")
    return value


def with_normal_forces(signal: InputSignal, system: Rig, forces: Any) -> InputSignal:
    """``signal`` with normal forces that vary in time: ``forces`` maps inertia names to
    zero-order-hold samples ``(t_k, W_k)`` [s, N] (a measured weight on bit) or constants [N].

    The friction torque of such an inertia is W(t) R scale mu(omega): its factor on the rig's
    torque scale is W(t) / W, W the rig's ``normal_force`` (1 when the rig gives none). The
    segments are the union of the input's and the forces' sample times, so no integration
    step crosses a change of either.

    Raises
    ------
    InputError
        For an unknown inertia, one without friction, a callable input, samples that are not
        finite, not increasing, start after the input's first sample, or a normal force <= 0.
    """
    if not forces:
        return signal
    if signal.is_callable:
        raise InputError("a time-varying normal force needs a sampled or constant input, not "
                         "a callable u(t)")
    if not isinstance(forces, Mapping):
        raise WrongTypeError(f"normal_force = {short_repr(forces)} must map inertia names to "
                             "samples (t_k, W_k) [s, N] or constants [N]")
    t0 = float(signal.times[0])
    series = []
    for name, value in forces.items():
        j = system.index(name)
        inertia = system.inertias[j]
        if inertia.friction is None:
            raise InputError(f"normal force of {name!r}: the inertia has no friction element")
        samples = as_input(value, t0)
        if samples.is_callable:
            raise InputError(f"normal force of {name!r} must be samples (t_k, W_k) or a "
                             "number, not a callable")
        low = np.flatnonzero(~(samples.values > 0))
        if low.size:
            raise InputError(f"normal force of {name!r} must be > 0 N; sample {low[0]} is "
                             f"{float(samples.values[low[0]])!r} N at t = "
                             f"{float(samples.times[low[0]])!r} s")
        nominal = 1.0 if inertia.normal_force is None else inertia.normal_force
        series.append((j, samples, nominal))
    times = np.unique(np.concatenate([signal.times, *(s.times for _, s, _ in series)]))
    times = times[times >= t0]
    scales = np.ones((times.size, system.n))
    if signal.scales is not None:
        index = np.clip(np.searchsorted(signal.times, times, side="right") - 1, 0,
                        signal.scales.shape[0] - 1)
        scales *= signal.scales[index]
    for j, samples, nominal in series:
        scales[:, j] = scales[:, j] * samples.value(times) / nominal
    return InputSignal(np.ascontiguousarray(times), np.ascontiguousarray(signal.value(times)),
                       scales=np.ascontiguousarray(scales))
