"""Brute-force sweeps: the experimentalist's bifurcation diagram.

``sweep(params, values)`` applies each value of the swept quantity (the input voltage u by
default, or any field of :class:`~stickslip.Parameters` at a fixed u), waits for the steady
state (:func:`~stickslip.sweep.steady_state.settle`) and records it:

* ``mode="chained"`` (default): each run starts from the final state of the previous one, as
  on the rig; ``direction`` ``"up"``, ``"down"`` or ``"both"`` (two independent chains, each
  from the initial state at its first value). Comparing up and down reveals coexistence
  (hysteresis).
* ``mode="fixed"``: every value starts from each of the given initial states (basins of
  coexisting attractors); all runs are independent.

Where the class of the steady state changes between neighbouring values, the transition is
located by bisection: the run at the midpoint starts from the last steady state on the side of
the old class (the experiment steps the voltage from there), until the bracket is below
``refine_tol``. Chains run in parallel through the executor; results are stored as they arrive
and a stored sweep resumes without recomputing finished runs.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._compat import renamed_fields
from .._io import atomic_write
from .._progress import Progress
from .._result import ResultBase
from .._validate import (
    check_fields,
    finite_array,
    finite_number,
    of_type,
    path_argument,
    short_repr,
)
from ..errors import InputError, WrongTypeError
from ..model import CompiledModel
from ..paths import ParameterPath
from ..rig import Rig
from ..system import SystemLike, as_rig, public_system, system_dict
from .driver import Chain, Task, drive
from .executors import Executor, SerialExecutor
from .steady_state import SteadyState, SteadyStateOptions
from .store import ResultStore

if TYPE_CHECKING:
    import pandas as pd

DIRECTIONS = ("up", "down", "both")
POINT_COLUMNS = ("direction", "class", "omega_l_min", "omega_l_max", "omega_l_mean",
                 "mean_local_max", "mean_local_min", "std_local_max", "std_local_min",
                 "omega_u_min", "omega_u_max", "omega_u_mean", "period", "stick_fraction",
                 "converged", "t_simulated", "start")


@renamed_fields(steady="steady_state")
@dataclass(frozen=True)
class SweepOptions:
    """Settings of a sweep.

    Attributes
    ----------
    steady_state : SteadyStateOptions
        Steady-state detection (``steady`` in earlier versions).
    refine_tol : float
        Width of the bracket [units of the swept value] to which transitions are refined;
        0 disables refinement.
    max_refine : int
        Runs per refined grid interval at most.
    segment : int
        Consecutive values of a chained sweep run as one task in a worker (amortises the
        per-task cost of process pools and Dask; each run is still stored on its own).
    """

    steady_state: SteadyStateOptions = field(default_factory=SteadyStateOptions)
    refine_tol: float = 1e-3
    max_refine: int = 80
    segment: int = 10

    def __post_init__(self) -> None:
        check_fields(self)
        if not (self.refine_tol >= 0 and self.max_refine >= 0 and self.segment >= 1):
            raise InputError("refine_tol and max_refine must be >= 0, segment >= 1")


@dataclass(frozen=True)
class SweepPoint:
    """The steady state at one value of a sweep."""

    value: float
    direction: str
    index: int
    state: SteadyState
    start: int = 0

    def to_dict(self, name: str = "u") -> dict[str, Any]:
        data = self.state.to_dict()
        out: dict[str, Any] = {name: self.value, "direction": self.direction}
        for key in POINT_COLUMNS[1:-1]:
            out[key] = data[key]
        out["severity"] = self.state.severity
        out["start"] = self.start
        return out


@dataclass(frozen=True)
class Transition:
    """A change of steady-state class between neighbouring values, refined by bisection.

    ``value`` is the midpoint of the final bracket ``(lo, hi)`` (in the sweep's direction,
    ``lo`` on the side of ``from_class``).
    """

    direction: str
    value: float
    from_class: str
    to_class: str
    bracket: tuple[float, float]
    start: int = 0

    def to_dict(self, name: str = "u") -> dict[str, Any]:
        return {"direction": self.direction, name: self.value, "from": self.from_class,
                "to": self.to_class, "bracket": list(self.bracket), "start": self.start}


@dataclass(frozen=True, eq=False)
class SweepResult(ResultBase):
    """Steady states of a sweep, its transitions and the coexistence it revealed.

    Attributes
    ----------
    parameter : str
        The swept quantity (``"u"`` or a parameter name); ``u`` the fixed voltage otherwise.
    points : tuple of SweepPoint
    transitions : tuple of Transition
    coexistence : tuple of dict
        Intervals ``{low, high, up, down}`` where the up and down sweeps settled in different
        classes (at the grid values; edges from the refined transitions where available).
    counters : dict
        ``computed`` and ``reused`` runs, ``elapsed`` [s], ``executor``.
    """

    parameter: str
    u: float | None
    mode: str
    points: tuple[SweepPoint, ...]
    transitions: tuple[Transition, ...]
    coexistence: tuple[dict[str, Any], ...]
    counters: dict[str, Any]
    rig: Rig

    @property
    def params(self) -> Any:
        """The system as given: :class:`~stickslip.Parameters` or the rig."""
        return public_system(self.rig)

    def select(self, direction: str) -> list[SweepPoint]:
        return [p for p in self.points if p.direction == direction]

    def to_dict(self) -> dict[str, Any]:
        name = self.parameter
        return {"parameter": name, "u": self.u, "mode": self.mode,
                "points": [p.to_dict(name) for p in self.points],
                "transitions": [t.to_dict(name) for t in self.transitions],
                "coexistence": list(self.coexistence), "counters": self.counters,
                "parameters": system_dict(self.rig)}

    def to_dataframe(self) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame([p.to_dict(self.parameter) for p in self.points])

    def to_csv(self, path: str | Path) -> None:
        """The points as CSV (atomically) with a units comment header."""
        frame = self.to_dataframe()
        unit = "V" if self.parameter == "u" else "see parameter table"

        def write(handle: Any) -> None:
            handle.write(f"# stickslip sweep over {self.parameter} [{unit}]"
                         + (f" at u = {self.u:g} V" if self.u is not None else "") + "\n")
            handle.write("# velocities in rad/s, period and t_simulated in s; class: "
                         "sticking, equilibrium, stick_slip, cycle, unsettled\n")
            frame.to_csv(handle, index=False)

        atomic_write(Path(path), write)

    def plot(self, path: str | Path | None = None, *, diagram: Any = None) -> Any:
        """Steady states with the paper's experimental symbols (optionally over a diagram)."""
        from ..plots.sweep import plot_sweep

        return plot_sweep(self, path, diagram=diagram)

    def summary(self) -> str:
        lines = [f"sweep over {self.parameter}: {len(self.points)} steady states "
                 f"({self.counters.get('computed', 0)} computed, "
                 f"{self.counters.get('reused', 0)} from the store) in "
                 f"{self.counters.get('elapsed', 0.0):.2f} s on "
                 f"{self.counters.get('executor', '')}"]
        for t in self.transitions:
            lines.append(f"  {t.direction:>4}: {t.from_class} -> {t.to_class} at "
                         f"{self.parameter} = {t.value:.6g} (bracket {t.bracket[0]:.6g} .. "
                         f"{t.bracket[1]:.6g})")
        for c in self.coexistence:
            lines.append(f"  coexistence for {self.parameter} in [{c['low']:.6g}, "
                         f"{c['high']:.6g}]: up {c['up']}, down {c['down']}")
        unsettled = [p for p in self.points if not p.state.converged]
        if unsettled:
            lines.append(f"  {len(unsettled)} point(s) did not settle within t_max")
        return "\n".join(lines)


# -- chains --------------------------------------------------------------------------------
def _at(params: Rig, parameter: str, u: float | None, value: float
        ) -> tuple[Rig, float]:
    """The system and input of one run: ``value`` set on the swept path."""
    params, at_u = ParameterPath.on(params, parameter).set(params, u, value)
    return params, float(at_u)


def _chain(params: Rig, parameter: str, u: float | None, values: NDArray[np.float64],
           x0: tuple[float, ...] | None, label: str, options: SweepOptions) -> Chain:
    states: list[SteadyState] = []
    x = x0
    modes: tuple[int, ...] | None = None  # inferred from the state
    for first in range(0, len(values), options.segment):
        chunk = range(first, min(first + options.segment, len(values)))
        results = yield Task(tuple(f"{label}/{i}" for i in chunk),
                             tuple(_at(params, parameter, u, values[i]) for i in chunk),
                             x, modes, options.steady_state)
        states += [SteadyState.from_dict(r) for r in results]
        x, modes = states[-1].x, states[-1].modes
    return states


def _walk(params: Rig, parameter: str, u: float | None, lo: float,
          lo_state: SteadyState, hi: float, hi_class: str, limit: float, direction: str, label: str,
          options: SweepOptions, fixed_start: tuple[float, ...] | None, start: int
          ) -> Chain:
    """Locate the transitions between grid values lo and hi by a quasi-static walk.

    From the last steady state of the old class the value *advances* by steps that double
    (up to half the grid gap) while the class persists, like a slow ramp on the rig, so the
    attractor is followed as far as it exists, past ``hi`` up to ``limit`` if a large grid
    step had left it early (as near a fold whose basin is thin). At the first change of class
    the bracket is *bisected*, each run starting from the last state of the old class, to
    ``refine_tol``; the end of the bracket is then tried once more from the closest state, and
    if the old class survives the walk advances again. Further transitions before ``hi`` are
    sought from the new class on. With ``fixed_start`` every run starts from that state (basin
    mode). Returns the transitions.
    """
    transitions: list[Transition] = []
    sign = 1.0 if hi > lo else -1.0
    max_step = max(0.5 * abs(hi - lo), 2 * options.refine_tol)
    tiny = 1e-12 * max(1.0, abs(limit))
    value, state = lo, lo_state
    runs = 0
    step = max_step

    def run(at: float, origin: SteadyState) -> Chain:
        nonlocal runs
        x0 = fixed_start if fixed_start is not None else origin.x
        modes = None if fixed_start is not None else origin.modes
        results = yield Task((f"{label}/{runs}",), (_at(params, parameter, u, at),), x0, modes,
                             options.steady_state)
        runs += 1
        return SteadyState.from_dict(results[0])

    while runs < options.max_refine:
        regime = state.regime
        # advance while the class persists
        failed: tuple[float, SteadyState] | None = None
        while runs < options.max_refine:
            if sign * (limit - value) <= tiny:
                break
            trial = value + sign * min(step, abs(limit - value))
            trial_state = yield from run(trial, state)
            if trial_state.regime != regime:
                failed = (trial, trial_state)
                break
            value, state = trial, trial_state
            step = min(2 * step, max_step)
        if failed is None:
            break  # the old class persists to the end of the range
        # bisect [value, failed] from the old-class side; then confirm the failure nearby
        while runs < options.max_refine:
            while abs(failed[0] - value) > options.refine_tol and runs < options.max_refine:
                mid = 0.5 * (value + failed[0])
                mid_state = yield from run(mid, state)
                if mid_state.regime == regime:
                    value, state = mid, mid_state
                else:
                    failed = (mid, mid_state)
            confirm = yield from run(failed[0], state)
            if confirm.regime != regime:
                failed = (failed[0], confirm)
                break
            value, state = failed[0], confirm  # it was the size of the jump: go on, gently
            failed = None
            break
        if failed is None:
            step = 2 * options.refine_tol
            continue
        step = max_step
        transitions.append(Transition(direction, 0.5 * (value + failed[0]), regime,
                                      failed[1].regime, (value, failed[0]), start))
        value, state = failed
        if state.regime == hi_class or sign * (hi - value) <= options.refine_tol:
            break
    return transitions


def _transitions_of(points: list[SweepPoint]) -> list[tuple[SweepPoint, SweepPoint]]:
    return [(a, b) for a, b in zip(points[:-1], points[1:], strict=True)
            if a.state.regime != b.state.regime]


def _coexistence(points: list[SweepPoint], transitions: list[Transition]
                 ) -> list[dict[str, Any]]:
    """Runs of grid values where up and down settled differently; each edge moved to the
    refined transition (of either sweep) that leaves one of the two classes in the grid gap
    next to it."""
    up = {p.value: p.state.regime for p in points if p.direction == "up"}
    down = {p.value: p.state.regime for p in points if p.direction == "down"}
    values = sorted(set(up) & set(down))
    intervals: list[dict[str, Any]] = []
    for i, v in enumerate(values):
        if up[v] == down[v]:
            continue
        last = intervals[-1] if intervals else None
        if last and last["up"] == up[v] and last["down"] == down[v] and \
                last["high"] == values[i - 1]:
            last["high"] = v
        else:
            intervals.append({"low": v, "high": v, "up": up[v], "down": down[v]})
    for iv in intervals:
        pair = (iv["up"], iv["down"])
        i_low, i_high = values.index(iv["low"]), values.index(iv["high"])
        gap_low = values[i_low - 1] if i_low > 0 else iv["low"]
        gap_high = values[i_high + 1] if i_high + 1 < len(values) else iv["high"]
        lows = [t.value for t in transitions if t.from_class in pair
                and gap_low <= t.value <= iv["low"]]
        highs = [t.value for t in transitions if t.from_class in pair
                 and iv["high"] <= t.value <= max(gap_high, max(t.bracket))]
        if lows:
            iv["low"] = min(lows)
        if highs:
            iv["high"] = max(highs)
    return intervals


def sweep(params: SystemLike, values: Any, *, direction: str = "up", parameter: str = "u",
          u: float | None = None, mode: str = "chained", x0: Any = None,
          initial_states: Any = None, options: SweepOptions = SweepOptions(),
          executor: Executor | None = None, store_path: str | Path | None = None,
          resume: bool = False, quiet: bool = False) -> SweepResult:
    """Steady states over ``values`` of ``parameter`` (see the module docstring).

    Parameters
    ----------
    params : Parameters
    values : array
        The swept values, in increasing order (u [V] or the parameter's unit).
    direction : {"up", "down", "both"}
        Chained sweeps only.
    parameter : str
        ``"u"`` or a Table-1 field; then ``u`` is the fixed voltage [V].
    mode : {"chained", "fixed"}
    x0 : array (2N - 1,), optional
        Initial state of each chain (default rest).
    initial_states : array (k, 3), optional
        For ``mode="fixed"``: the starting states (default: rest only).
    options : SweepOptions
    executor : executor, optional
        Default: in-process.
    store_path : path, optional
        JSON Lines results store (incremental; resumable with ``resume=True``).
    quiet : bool
        No progress bar.

    Raises
    ------
    InputError
        For invalid values, directions, parameter names or a store of another sweep.
    """
    of_type("options", options, SweepOptions)
    values = finite_array("sweep values", values)
    if u is not None:
        u = finite_number("u", u)
    if store_path is not None:
        store_path = path_argument("store_path", store_path)
    if values.ndim != 1 or values.size < 1 or not np.all(np.isfinite(values)):
        raise InputError("sweep values must be a non-empty 1-D array of finite numbers")
    if values.size > 1 and not np.all(np.diff(values) > 0):
        raise InputError("sweep values must increase strictly")
    if direction not in DIRECTIONS:
        raise InputError(f"direction {direction!r} is not one of {', '.join(DIRECTIONS)}")
    if mode not in ("chained", "fixed"):
        raise InputError(f"mode {mode!r} is not 'chained' or 'fixed'")
    rig = as_rig(params)
    path = ParameterPath.on(rig, parameter)
    if not path.is_input:
        if u is None or not math.isfinite(float(u)):
            raise InputError(f"a sweep over {parameter} needs a fixed, finite voltage u")
        for v in values:
            path.set(rig, u, float(v))  # validate every value up front
    start_state: tuple[float, ...] | None = None
    if x0 is not None:
        x0_arr = finite_array("x0", x0)
        n_x = CompiledModel.of(rig).n_x
        if x0_arr.shape != (n_x,) or not np.all(np.isfinite(x0_arr)):
            raise InputError(f"x0 = {x0!r} must be {n_x} finite numbers (the twists, then the "
                             "speeds: alpha, omega_u, omega_l on the reference set-up)")
        start_state = tuple(float(v) for v in x0_arr)
    starts = ([None] if initial_states is None else _initial_states(initial_states,
                                                                    CompiledModel.of(rig).n_x))
    config = {"params": system_dict(rig), "values": values, "direction": direction,
              "parameter": parameter, "u": u, "mode": mode, "x0": start_state,
              "starts": starts, "options": repr(options)}
    store = ResultStore(Path(store_path) if store_path else None, config, resume=resume)
    executor = executor or SerialExecutor()
    began = time.perf_counter()
    try:
        with Progress("sweep", quiet=quiet, unit="runs") as progress:
            if mode == "chained":
                points, transitions = run_chained([("", rig)], parameter, u, values,
                                                   direction, start_state, options, executor,
                                                   store, progress)[0]
            else:
                points, transitions = _run_fixed(rig, parameter, u, values, starts,
                                                 options, executor, store, progress)
    finally:
        store.close()
    counters = {"computed": store.computed, "reused": store.reused,
                "elapsed": time.perf_counter() - began, "executor": getattr(executor, "name",
                                                                            "executor")}
    return SweepResult(parameter, None if u is None else float(u), mode, tuple(points),
                       tuple(transitions), tuple(_coexistence(points, transitions)), counters,
                       rig)


def _initial_states(states: Any, n_x: int) -> list[tuple[float, ...] | None]:
    """The starting states of a fixed sweep: rows of ``n_x`` finite numbers.

    Raises
    ------
    InputError
        For anything else (a :class:`WrongTypeError` for text and other non-numbers).
    """
    if isinstance(states, (str, bytes)):
        raise WrongTypeError("initial_states must be rows of numbers, not text")
    try:
        rows = np.atleast_2d(np.asarray(states, dtype=float))
    except OverflowError:
        raise InputError("initial_states: a value is too large for a floating-point number") \
            from None
    except (TypeError, ValueError):
        raise WrongTypeError(f"initial_states = {short_repr(states)} must be rows of "
                             "numbers") from None
    if rows.ndim != 2 or rows.shape[1] != n_x or not np.all(np.isfinite(rows)):
        raise InputError(f"initial_states must be rows of {n_x} finite numbers (the twists, "
                         "then the speeds)")
    return [tuple(float(v) for v in row) for row in rows]


def run_chained(rows: list[tuple[str, Rig]], parameter: str, u: float | None,
                 values: NDArray[np.float64], direction: str,
                 start: tuple[float, ...] | None | list[tuple[float, ...] | None],
                 options: SweepOptions, executor: Executor, store: ResultStore,
                 progress: Progress) -> list[tuple[list[SweepPoint], list[Transition]]]:
    """Chained sweeps of several rows (parameter sets, labelled) driven together, so that
    rows and directions run in parallel; then all their transitions are refined together.
    ``start`` is the initial state of every chain, or a list of one per row."""
    directions = ["up", "down"] if direction == "both" else [direction]
    ordered = {"up": values, "down": values[::-1]}
    jobs = [(r, d) for r in range(len(rows)) for d in directions]
    starts = start if isinstance(start, list) else [start] * len(rows)
    chains = [_chain(rows[r][1], parameter, u, ordered[d], starts[r], f"{rows[r][0]}{d}",
                     options) for r, d in jobs]
    outcomes = drive(chains, executor, store, progress)
    points: list[list[SweepPoint]] = [[] for _ in rows]
    walks, owners = [], []
    simple: list[list[Transition]] = [[] for _ in rows]
    for (r, d), states in zip(jobs, outcomes, strict=True):
        pts = [SweepPoint(float(v), d, i, st)
               for i, (v, st) in enumerate(zip(ordered[d], states, strict=True))]
        points[r] += pts
        for k, (a, b) in enumerate(_transitions_of(pts)):
            if options.refine_tol > 0:
                walks.append(_walk(rows[r][1], parameter, u, a.value, a.state, b.value,
                                   b.state.regime, pts[-1].value, d,
                                   f"{rows[r][0]}{d}/refine/{k}", options, None, 0))
                owners.append(r)
            else:
                simple[r].append(Transition(d, 0.5 * (a.value + b.value), a.state.regime,
                                            b.state.regime, (a.value, b.value)))
    for r, found in zip(owners, drive(walks, executor, store, progress), strict=True):
        simple[r] += found
    return list(zip(points, simple, strict=True))


def _run_fixed(params: Rig, parameter: str, u: float | None,
               values: NDArray[np.float64], starts: list[Any], options: SweepOptions,
               executor: Executor, store: ResultStore, progress: Progress
               ) -> tuple[list[SweepPoint], list[Transition]]:
    chains = []
    layout = []
    for j, x0 in enumerate(starts):
        for i, value in enumerate(values):
            chains.append(_chain(params, parameter, u, np.array([value]), x0,
                                 f"fixed/{j}/{i}", options))
            layout.append((j, i, float(value)))
    outcomes = drive(chains, executor, store, progress)
    points = [SweepPoint(value, "fixed", i, states[0], j)
              for (j, i, value), states in zip(layout, outcomes, strict=True)]
    transitions: list[Transition] = []
    refine = []
    for j, x0 in enumerate(starts):
        row = [p for p in points if p.start == j]
        for k, (a, b) in enumerate(_transitions_of(row)):
            if options.refine_tol > 0:
                refine.append(_walk(params, parameter, u, a.value, a.state, b.value,
                                    b.state.regime, b.value, "fixed", f"fixed/{j}/refine/{k}",
                                    options, x0 if x0 is not None else (0.0, 0.0, 0.0), j))
            else:
                transitions.append(Transition("fixed", 0.5 * (a.value + b.value), a.state.regime,
                                              b.state.regime, (a.value, b.value), j))
    for found in drive(refine, executor, store, progress):
        transitions += found
    return points, transitions


_run_chained = run_chained  # the name sweep.grid used before the rename
