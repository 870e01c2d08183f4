"""Excitation signals for identification experiments on the rig.

Each signal is a frozen, validated dataclass whose :meth:`samples` returns zero-order-hold
samples ``(t_k, u_k)`` [s, V] of what a DAC updated at ``dac_rate`` [Hz] puts out, ready for
``stickslip.simulate(params, (t_k, u_k), t_end)`` and for the rig's real-time controller:

:class:`RandomSteps`
    Piecewise-constant levels drawn uniformly in [u_min, u_max], held for a random time in
    [hold_min, hold_max] (on the DAC grid). Only the switching instants are returned (the hold
    between them is what the DAC outputs), so a simulation has few input breakpoints. Steps
    excite stick-slip transitions and give long constant-velocity stretches for the friction
    curve.
:class:`Multisine`
    A sum of cosines at chosen frequencies with random (or Schroeder) phases, scaled so that
    the peak uses the whole range [u_min, u_max] around its midpoint. Among ``n_trials``
    random phase sets the one with the lowest crest factor (peak / RMS on the sample grid) is
    kept: for a fixed peak, as set by the amplifier limits, a lower crest factor puts more
    power into the excited frequencies.
:class:`Chirp`
    A sine sweep from f0 to f1 over ``sweep_duration`` (linear or logarithmic), repeated for
    longer records, between u_min and u_max.

:func:`write_plan` writes samples as an excitation plan, the CSV file the rig's controller
plays back (``stickslip excite``).

Randomness comes from ``numpy.random.default_rng(seed)``: the same seed gives the same
signal; ``seed=None`` draws fresh entropy at every call. Validation errors are
:class:`~stickslip.errors.InputError` naming the class and the field.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from .._io import atomic_write
from .._validate import check_fields, finite_number, integer
from ..errors import InputError

Samples = tuple[NDArray[np.float64], NDArray[np.float64]]


@runtime_checkable
class Excitation(Protocol):
    """What the measurement model needs from an excitation signal."""

    dac_rate: float

    def samples(self, duration: float) -> Samples:
        """Zero-order-hold samples ``(t_k, u_k)`` [s, V] covering [0, duration)."""
        ...

    def to_dict(self) -> dict[str, Any]:
        """The specification as a plain dict with a ``kind`` key."""
        ...


def _number(owner: object, name: str, value: Any) -> float:
    value = finite_number(f"{type(owner).__name__}.{name}", value)
    object.__setattr__(owner, name, value)
    return value


def _positive(owner: object, name: str, value: Any) -> float:
    value = _number(owner, name, value)
    if not value > 0:
        raise InputError(f"{type(owner).__name__}.{name} = {value!r} must be > 0")
    return value


#: most DAC periods of one hold or signal (their count must stay an exact whole number)
MAX_PERIODS = 2.0**53


def _periods(owner: object, name: str, seconds: float, dac_rate: float) -> None:
    """Refuse a time whose count of DAC periods is beyond :data:`MAX_PERIODS`."""
    if not seconds * dac_rate < MAX_PERIODS:
        raise InputError(f"{type(owner).__name__}.{name} = {seconds!r} s is "
                         f"{seconds * dac_rate:.3g} DAC periods at {dac_rate:g} Hz, beyond "
                         f"{MAX_PERIODS:.3g}")


def _check_limits(owner: Any) -> None:
    u_min = _number(owner, "u_min", owner.u_min)
    u_max = _number(owner, "u_max", owner.u_max)
    if not u_max > u_min:
        raise InputError(f"{type(owner).__name__}.u_max = {u_max!r} V must be greater than "
                         f"u_min = {u_min!r} V")
    _positive(owner, "dac_rate", owner.dac_rate)


def _check_seed(owner: Any) -> None:
    seed = owner.seed
    if seed is not None:
        integer(f"{type(owner).__name__}.seed", seed, low=0)


#: most DAC periods of the samples of one signal
MAX_SIGNAL_PERIODS = 1e9


def _check_duration(duration: Any, dac_rate: float | None = None) -> float:
    duration = finite_number("duration [s]", duration)
    if dac_rate is not None and not duration * dac_rate <= MAX_SIGNAL_PERIODS:
        raise InputError(f"duration = {duration!r} s is {duration * dac_rate:.3g} DAC periods "
                         f"at {dac_rate:g} Hz, beyond {MAX_SIGNAL_PERIODS:.3g}")
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"duration = {duration!r} s must be positive and finite")
    return duration


def _dac_grid(duration: float, dac_rate: float) -> NDArray[np.float64]:
    """DAC update times k / dac_rate in [0, duration) [s]."""
    n = int(math.ceil(duration * dac_rate - 1e-9))
    return np.arange(max(n, 1)) / dac_rate


def _as_dict(spec: Any) -> dict[str, Any]:
    out = {"kind": type(spec).__name__}
    out.update(dataclasses.asdict(spec))
    return out


@dataclass(frozen=True)
class RandomSteps:
    """Random piecewise-constant voltage levels with random hold times.

    Attributes
    ----------
    u_min, u_max : float
        Range of the levels [V] (the levels are uniform in it).
    hold_min, hold_max : float
        Range of the hold times [s]; each hold is a whole number of DAC periods, uniform
        among those in [hold_min, hold_max].
    dac_rate : float
        DAC update rate [Hz]; switching instants lie on its grid.
    min_jump : float
        Smallest change between consecutive levels [V], 0 <= min_jump < (u_max - u_min) / 2
        (a new level is uniform on the part of the range at least min_jump away from the
        previous one).
    seed : int or None
        Seed of the random generator.
    """

    u_min: float
    u_max: float
    hold_min: float
    hold_max: float
    dac_rate: float = 1000.0
    min_jump: float = 0.0
    seed: int | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        _check_limits(self)
        hold_min = _positive(self, "hold_min", self.hold_min)
        hold_max = _positive(self, "hold_max", self.hold_max)
        _periods(self, "hold_max", hold_max, self.dac_rate)
        if hold_max < hold_min:
            raise InputError(f"RandomSteps.hold_max = {hold_max!r} s must be >= hold_min = "
                             f"{hold_min!r} s")
        k_lo, k_hi = self.hold_counts
        if k_lo > k_hi:
            raise InputError(f"RandomSteps.hold_min..hold_max = [{hold_min!r}, {hold_max!r}] s "
                             f"contains no whole number of DAC periods 1/{self.dac_rate:g} s")
        jump = _number(self, "min_jump", self.min_jump)
        if not 0.0 <= jump < 0.5 * (self.u_max - self.u_min):
            raise InputError(f"RandomSteps.min_jump = {jump!r} V must lie in [0, (u_max - "
                             f"u_min) / 2) = [0, {0.5 * (self.u_max - self.u_min):g})")
        _check_seed(self)

    @property
    def hold_counts(self) -> tuple[int, int]:
        """Fewest and most DAC periods of a hold."""
        # a tolerance of 1e-9 periods so that hold_min = 0.1 s at 1 kHz is 100 periods
        return (max(1, int(math.ceil(self.hold_min * self.dac_rate - 1e-9))),
                int(math.floor(self.hold_max * self.dac_rate + 1e-9)))

    def samples(self, duration: float) -> Samples:
        """Switching instants ``t_k`` (t_0 = 0, all < duration) [s] and levels ``u_k`` [V]."""
        duration = _check_duration(duration, self.dac_rate)
        rng = np.random.default_rng(self.seed)
        k_lo, k_hi = self.hold_counts
        n_total = int(math.ceil(duration * self.dac_rate - 1e-9))
        counts = [0]
        levels = [float(rng.uniform(self.u_min, self.u_max))]
        while True:
            counts.append(counts[-1] + int(rng.integers(k_lo, k_hi + 1)))
            if counts[-1] >= n_total:
                counts.pop()
                break
            levels.append(self._next_level(rng, levels[-1]))
        # integer DAC counts divided once: switching times exactly on the grid
        return np.asarray(counts, dtype=float) / self.dac_rate, np.asarray(levels)

    def _next_level(self, rng: np.random.Generator, previous: float) -> float:
        below = max(0.0, previous - self.min_jump - self.u_min)
        above = max(0.0, self.u_max - previous - self.min_jump)
        x = float(rng.uniform(0.0, below + above))
        return self.u_min + x if x < below else previous + self.min_jump + (x - below)

    def to_dict(self) -> dict[str, Any]:
        """The specification with ``kind = "RandomSteps"``."""
        return _as_dict(self)


@dataclass(frozen=True)
class Staircase:
    """Constant voltage levels held one after the other: the steady-state experiment of the
    paper's section 5 (each level held until the transients are gone), e.g. up then down.

    Attributes
    ----------
    levels : tuple of float
        The voltages [V], in the order applied.
    hold : float
        Time each level is held [s] (a whole number of DAC periods).
    dac_rate : float
        DAC update rate [Hz].
    """

    levels: tuple[float, ...]
    hold: float
    dac_rate: float = 1000.0

    def __post_init__(self) -> None:
        check_fields(self)
        levels = tuple(float(v) for v in np.atleast_1d(np.asarray(self.levels, dtype=float)))
        if not levels or not all(math.isfinite(v) for v in levels):
            raise InputError(f"Staircase.levels = {self.levels!r} must be finite voltages")
        object.__setattr__(self, "levels", levels)
        _positive(self, "hold", self.hold)
        _positive(self, "dac_rate", self.dac_rate)
        _periods(self, "hold", self.hold, self.dac_rate)
        if round(self.hold * self.dac_rate) < 1:
            raise InputError(f"Staircase.hold = {self.hold!r} s is shorter than one DAC period")

    @classmethod
    def up_down(cls, u_min: float, u_max: float, step: float, hold: float,
                dac_rate: float = 1000.0) -> Staircase:
        """Levels u_min, u_min + step, ..., u_max, then back down to u_min."""
        if not (step > 0 and u_max > u_min):
            raise InputError(f"up_down needs step > 0 and u_max > u_min (got step {step!r}, "
                             f"range [{u_min!r}, {u_max!r}])")
        up = u_min + step * np.arange(int(math.floor((u_max - u_min) / step + 1e-9)) + 1)
        return cls(tuple(np.round(np.concatenate([up, up[-2::-1]]), 12)), hold, dac_rate)

    @property
    def duration(self) -> float:
        """Length of the whole staircase [s]."""
        return len(self.levels) * self.hold_counts / self.dac_rate

    @property
    def hold_counts(self) -> int:
        return int(round(self.hold * self.dac_rate))

    def samples(self, duration: float | None = None) -> Samples:
        """Switching instants ``t_k`` (a level every ``hold`` seconds) [s] and levels [V];
        ``duration`` defaults to the whole staircase and truncates it otherwise."""
        duration = self.duration if duration is None else _check_duration(duration,
                                                                          self.dac_rate)
        t_k = np.arange(len(self.levels)) * self.hold_counts / self.dac_rate
        keep = t_k < duration
        return t_k[keep], np.asarray(self.levels)[keep]

    def to_dict(self) -> dict[str, Any]:
        """The specification with ``kind = "Staircase"``."""
        return _as_dict(self)


@dataclass(frozen=True)
class Multisine:
    """A multisine with crest-factor-minimising phases, scaled to fill [u_min, u_max].

    ``u(t) = (u_min + u_max)/2 + a s(t) / max|s|`` with ``s(t) = sum_j A_j cos(2 pi f_j t +
    phi_j)`` and ``a = (u_max - u_min)/2``, evaluated on the DAC grid (the peak of the samples
    is exactly the range).

    Attributes
    ----------
    frequencies : tuple of float
        Distinct frequencies [Hz], each in (0, dac_rate / 2).
    u_min, u_max : float
        Voltage range [V].
    dac_rate : float
        DAC update rate [Hz].
    amplitudes : tuple of float or None
        Relative amplitudes A_j (> 0), default all 1.
    phases : {"random", "schroeder"}
        ``"random"``: the best of ``n_trials`` uniform random phase sets (lowest crest
        factor); ``"schroeder"``: Schroeder's phases phi_j = -2 pi sum_{l<j} (j - l) p_l with
        p_l the power fractions (deterministic; designed for harmonic frequency grids, low
        crest factor for flat spectra).
    n_trials : int
        Random phase sets tried.
    seed : int or None
        Seed of the random phases.
    """

    frequencies: tuple[float, ...]
    u_min: float
    u_max: float
    dac_rate: float = 1000.0
    amplitudes: tuple[float, ...] | None = None
    phases: str = "random"
    n_trials: int = 20
    seed: int | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        _check_limits(self)
        name = type(self).__name__
        try:
            freqs = tuple(float(f) for f in self.frequencies)
        except (TypeError, ValueError):
            raise InputError(f"{name}.frequencies = {self.frequencies!r} must be a sequence of "
                             "numbers [Hz]") from None
        if not freqs:
            raise InputError(f"{name}.frequencies must hold at least one frequency")
        nyquist = 0.5 * self.dac_rate
        for j, f in enumerate(freqs):
            if not (math.isfinite(f) and 0 < f < nyquist):
                raise InputError(f"{name}.frequencies[{j}] = {f!r} Hz must lie in (0, "
                                 f"dac_rate / 2) = (0, {nyquist:g}) Hz")
        if len(set(freqs)) != len(freqs):
            raise InputError(f"{name}.frequencies = {freqs!r} must be distinct")
        object.__setattr__(self, "frequencies", freqs)
        if self.amplitudes is not None:
            try:
                amps = tuple(float(a) for a in self.amplitudes)
            except (TypeError, ValueError):
                raise InputError(f"{name}.amplitudes = {self.amplitudes!r} must be numbers"
                                 ) from None
            if len(amps) != len(freqs):
                raise InputError(f"{name}.amplitudes has {len(amps)} entries for "
                                 f"{len(freqs)} frequencies")
            for j, a in enumerate(amps):
                if not (math.isfinite(a) and a > 0):
                    raise InputError(f"{name}.amplitudes[{j}] = {a!r} must be > 0")
            object.__setattr__(self, "amplitudes", amps)
        if self.phases not in ("random", "schroeder"):
            raise InputError(f"{name}.phases = {self.phases!r} must be 'random' or "
                             "'schroeder'")
        if isinstance(self.n_trials, bool) or not isinstance(self.n_trials, int) \
                or self.n_trials < 1:
            raise InputError(f"{name}.n_trials = {self.n_trials!r} must be a positive integer")
        _check_seed(self)

    def _weights(self) -> NDArray[np.float64]:
        if self.amplitudes is None:
            return np.ones(len(self.frequencies))
        return np.asarray(self.amplitudes, dtype=float)

    def _shape(self, t: NDArray[np.float64], phi: NDArray[np.float64]) -> NDArray[np.float64]:
        freqs = np.asarray(self.frequencies)
        out: NDArray[np.float64] = np.cos(2 * np.pi * t[:, None] * freqs[None, :]
                                          + phi[None, :]) @ self._weights()
        return out

    def phase_set(self, duration: float) -> NDArray[np.float64]:
        """The phases phi_j [rad] :meth:`samples` uses for a record of ``duration`` [s]."""
        duration = _check_duration(duration, self.dac_rate)
        weights = self._weights()
        if self.phases == "schroeder":
            power = weights ** 2 / np.sum(weights ** 2)
            j = np.arange(len(weights))
            return np.array([-2 * np.pi * np.sum((k - j[:k]) * power[:k]) for k in j])
        rng = np.random.default_rng(self.seed)
        t = _dac_grid(duration, self.dac_rate)
        best, best_crest = np.zeros(len(weights)), math.inf
        for _ in range(self.n_trials):
            phi = rng.uniform(0.0, 2 * np.pi, len(weights))
            crest = _crest(self._shape(t, phi))
            if crest < best_crest:
                best, best_crest = phi, crest
        return best

    def crest_factor(self, duration: float) -> float:
        """Peak / RMS of the zero-mean part of the samples over ``duration`` [-]."""
        t = _dac_grid(_check_duration(duration, self.dac_rate), self.dac_rate)
        return _crest(self._shape(t, self.phase_set(duration)))

    def samples(self, duration: float) -> Samples:
        """DAC samples ``t_k = k / dac_rate < duration`` [s] and ``u_k`` [V]."""
        duration = _check_duration(duration)
        t = _dac_grid(duration, self.dac_rate)
        s = self._shape(t, self.phase_set(duration))
        mid, half = 0.5 * (self.u_min + self.u_max), 0.5 * (self.u_max - self.u_min)
        peak = float(np.max(np.abs(s)))
        u = mid + half * s / peak if peak > 0 else np.full_like(t, mid)
        return t, np.clip(u, self.u_min, self.u_max)  # clip only removes rounding

    def to_dict(self) -> dict[str, Any]:
        """The specification with ``kind = "Multisine"``."""
        return _as_dict(self)


def _crest(s: NDArray[np.float64]) -> float:
    rms = float(np.sqrt(np.mean(s ** 2)))
    return float(np.max(np.abs(s))) / rms if rms > 0 else math.inf


@dataclass(frozen=True)
class Chirp:
    """A sine sweep from f0 to f1 between u_min and u_max, repeated every sweep_duration.

    ``u(t) = (u_min + u_max)/2 + (u_max - u_min)/2 sin(phi(t mod sweep_duration))`` with
    phi(0) = 0 (the sweep starts at the midpoint) and instantaneous frequency
    ``f(t) = f0 + (f1 - f0) t / T`` (linear) or ``f0 (f1/f0)^(t/T)`` (logarithmic).

    Attributes
    ----------
    f0, f1 : float
        Start and end frequency [Hz], in (0, dac_rate / 2).
    sweep_duration : float
        Duration T of one sweep [s].
    u_min, u_max : float
        Voltage range [V].
    dac_rate : float
        DAC update rate [Hz].
    method : {"linear", "logarithmic"}
    """

    f0: float
    f1: float
    sweep_duration: float
    u_min: float
    u_max: float
    dac_rate: float = 1000.0
    method: str = "linear"

    def __post_init__(self) -> None:
        check_fields(self)
        _check_limits(self)
        nyquist = 0.5 * self.dac_rate
        for name in ("f0", "f1"):
            f = _positive(self, name, getattr(self, name))
            if not f < nyquist:
                raise InputError(f"Chirp.{name} = {f!r} Hz must be below dac_rate / 2 = "
                                 f"{nyquist:g} Hz")
        _positive(self, "sweep_duration", self.sweep_duration)
        if self.method not in ("linear", "logarithmic"):
            raise InputError(f"Chirp.method = {self.method!r} must be 'linear' or "
                             "'logarithmic'")

    def phase(self, t: Any) -> NDArray[np.float64]:
        """Sweep phase phi [rad] at times ``t`` [s] (restarting every sweep_duration)."""
        tau = np.mod(np.asarray(t, dtype=float), self.sweep_duration)
        T, f0, f1 = self.sweep_duration, self.f0, self.f1
        if self.method == "linear" or f0 == f1:
            out: NDArray[np.float64] = 2 * np.pi * (f0 * tau + 0.5 * (f1 - f0) * tau ** 2 / T)
            return out
        ratio = math.log(f1 / f0)
        out = 2 * np.pi * f0 * T / ratio * (np.exp(ratio * tau / T) - 1.0)
        return out

    def frequency(self, t: Any) -> NDArray[np.float64]:
        """Instantaneous frequency [Hz] at times ``t`` [s]."""
        tau = np.mod(np.asarray(t, dtype=float), self.sweep_duration)
        if self.method == "linear":
            out: NDArray[np.float64] = self.f0 + (self.f1 - self.f0) * tau / self.sweep_duration
            return out
        out = self.f0 * (self.f1 / self.f0) ** (tau / self.sweep_duration)
        return out

    def samples(self, duration: float) -> Samples:
        """DAC samples ``t_k = k / dac_rate < duration`` [s] and ``u_k`` [V]."""
        t = _dac_grid(_check_duration(duration, self.dac_rate), self.dac_rate)
        mid, half = 0.5 * (self.u_min + self.u_max), 0.5 * (self.u_max - self.u_min)
        return t, mid + half * np.sin(self.phase(t))

    def to_dict(self) -> dict[str, Any]:
        """The specification with ``kind = "Chirp"``."""
        return _as_dict(self)


def write_plan(path: str | Path, samples: Samples, *, label: str) -> None:
    """Write zero-order-hold samples as an excitation plan for the rig (atomically).

    The file is a comment line ``# stickslip excitation plan: <label>; zero-order hold: u [V]
    from t [s] until the next row``, the header ``t,u`` and one row per level: ``u_k`` [V]
    is applied from ``t_k`` [s] until the next row's time.

    Parameters
    ----------
    path : str or Path
        The CSV file to write.
    samples : (t_k, u_k)
        Times [s] and voltages [V] of equal length, as returned by ``samples()`` of a signal.
    label : str
        What the comment line says about the signal (``stickslip excite`` writes
        ``"<signal>, seed <seed>"``).

    Raises
    ------
    InputError
        If ``t_k`` and ``u_k`` differ in length, or ``path`` cannot be written.
    """
    t_k, u_k = samples
    if len(t_k) != len(u_k):
        raise InputError(f"excitation plan {path}: {len(t_k)} times but {len(u_k)} voltages")

    def write(handle: IO[Any]) -> None:
        handle.write(f"# stickslip excitation plan: {label}; "
                     "zero-order hold: u [V] from t [s] until the next row\n")
        handle.write("t,u\n")
        # repr of a Python float: the shortest text that reads back to the same double
        # (numpy >= 2 scalars would print as "np.float64(...)")
        for t, u in zip(t_k, u_k, strict=True):
            handle.write(f"{float(t)!r},{float(u)!r}\n")

    atomic_write(Path(path), write)
