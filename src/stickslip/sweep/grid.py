"""Two-dimensional behaviour maps: chained voltage sweeps for each value of a parameter.

Each parameter value is one row, an independent up (or down) sweep in u with its transitions
refined, so rows run in parallel on the executor. The map holds the class of every
(parameter, u) point and the refined transition voltages of every row: the transition curves.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._io import atomic_write_json
from .._progress import Progress
from ..errors import InputError
from ..params import TABLE_FIELDS, Parameters
from .executors import Executor, SerialExecutor
from .store import ResultStore
from .sweep import SweepOptions, SweepPoint, Transition, _run_chained

CLASS_CODES = {"sticking": 0, "equilibrium": 1, "stick_slip": 2, "cycle": 3, "unsettled": 4}


@dataclass(frozen=True, eq=False)
class SweepMap:
    """Classes over a (parameter, u) grid and the transition curves.

    Attributes
    ----------
    parameter : str
    values : array (m,)
        Parameter values (rows).
    u_values : array (n,)
        Voltages [V] (columns).
    direction : str
    classes : array (m, n) of str
        Steady-state class at each grid point (for ``direction="both"``: the up sweep's).
    rows : tuple of tuple of SweepPoint
    transitions : tuple of (float, Transition)
        (parameter value, refined transition) for every row.
    """

    parameter: str
    values: NDArray[np.float64]
    u_values: NDArray[np.float64]
    direction: str
    classes: NDArray[np.str_]
    rows: tuple[tuple[SweepPoint, ...], ...]
    transitions: tuple[tuple[float, Transition], ...]
    counters: dict[str, Any]

    def class_codes(self) -> NDArray[np.int_]:
        return np.vectorize(CLASS_CODES.__getitem__)(self.classes)

    def to_dict(self) -> dict[str, Any]:
        return {"parameter": self.parameter, "values": self.values, "u_values": self.u_values,
                "direction": self.direction, "classes": self.classes.tolist(),
                "points": [dict(p.to_dict("u"), **{self.parameter: v})
                           for v, row in zip(self.values, self.rows, strict=True) for p in row],
                "transitions": [dict(t.to_dict("u"), **{self.parameter: v})
                                for v, t in self.transitions],
                "counters": self.counters}

    def to_json(self, path: str | Path) -> None:
        atomic_write_json(Path(path), self.to_dict())

    def plot(self, path: str | Path | None = None) -> Any:
        from ..plots.sweep import plot_sweep_map

        return plot_sweep_map(self, path)


def sweep_map(params: Parameters, u_values: Any, parameter: str, values: Any, *,
              direction: str = "up", options: SweepOptions = SweepOptions(),
              executor: Executor | None = None, store_path: str | Path | None = None,
              resume: bool = False, quiet: bool = False) -> SweepMap:
    """Behaviour map over u [V] x ``parameter`` (see the module docstring).

    Raises
    ------
    InputError
        For an unknown parameter, invalid values or grids.
    """
    if parameter not in TABLE_FIELDS:
        raise InputError(f"parameter {parameter!r} is not one of {', '.join(TABLE_FIELDS)}")
    values = np.asarray(values, dtype=float)
    u_values = np.asarray(u_values, dtype=float)
    for name, arr in (("parameter values", values), ("voltages", u_values)):
        if arr.ndim != 1 or arr.size < 1 or not np.all(np.isfinite(arr)) or (
                arr.size > 1 and not np.all(np.diff(arr) > 0)):
            raise InputError(f"{name} must be a non-empty, strictly increasing 1-D array")
    rows = [(f"{parameter}={v!r}/", params.replace(**{parameter: float(v)})) for v in values]
    config = {"params": params.to_dict(), "u": u_values, "parameter": parameter,
              "values": values, "direction": direction, "options": repr(options)}
    store = ResultStore(Path(store_path) if store_path else None, config, resume=resume)
    executor = executor or SerialExecutor()
    began = time.perf_counter()
    try:
        with Progress("sweep map", quiet=quiet, unit="runs") as progress:
            results = _run_chained(rows, "u", None, u_values, direction, None, options,
                                   executor, store, progress)
    finally:
        store.close()
    first = "down" if direction == "down" else "up"
    classes = np.array([[p.state.klass for p in sorted(
        (q for q in pts if q.direction == first), key=lambda q: q.value)]
        for pts, _ in results])
    transitions = tuple((float(v), t) for v, (_, ts) in zip(values, results, strict=True)
                        for t in ts)
    return SweepMap(parameter, values, u_values, direction, classes,
                    tuple(tuple(pts) for pts, _ in results), transitions,
                    {"computed": store.computed, "reused": store.reused,
                     "elapsed": time.perf_counter() - began,
                     "executor": getattr(executor, "name", "executor")})
