"""Two-dimensional behaviour maps: chained voltage sweeps for each value of a parameter.

Each parameter value is one row, an independent up (or down) sweep in u with its transitions
refined, so rows run in parallel on the executor. The map holds the regime of every
(parameter, u) point and the refined transition voltages of every row: the transition curves.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._io import atomic_write, to_jsonable
from .._progress import Progress
from .._result import ResultBase
from ..errors import InputError
from ..paths import ParameterPath
from ..system import SystemLike, as_rig, system_dict
from ..vocabulary import REGIME_CODES
from .chained import SweepOptions, SweepPoint, Transition, run_chained
from .executors import Executor, SerialExecutor
from .store import ResultStore

if TYPE_CHECKING:
    import pandas as pd

#: deprecated name of :data:`stickslip.vocabulary.REGIME_CODES` (the same dict)
CLASS_CODES = REGIME_CODES

#: steady-state statistics per cell in :meth:`SweepMap.to_dataframe` (velocities in rad/s,
#: period and t_simulated in s, stick_fraction of the statistics window)
_STATISTICS = ("omega_l_min", "omega_l_max", "omega_l_mean", "mean_local_max",
               "mean_local_min", "std_local_max", "std_local_min", "omega_u_min", "omega_u_max",
               "omega_u_mean", "period", "stick_fraction", "converged", "t_simulated")


@dataclass(frozen=True, eq=False)
class SweepMap(ResultBase):
    """Regimes over a (parameter, u) grid and the transition curves.

    Attributes
    ----------
    parameter : str
        The Table-1 field of the rows (its unit: see :meth:`Parameters.table`).
    values : array (m,)
        Parameter values (rows).
    u_values : array (n,)
        Voltages [V] (columns).
    direction : str
    classes : array (m, n) of str
        Regime of the steady state at each grid point (for ``direction="both"``: the up
        sweep's).
    rows : tuple of tuple of SweepPoint
    transitions : tuple of (float, Transition)
        (parameter value, refined transition) for every row.
    counters : dict
        ``computed`` and ``reused`` runs, ``elapsed`` [s], ``executor``.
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
        """The regime code (:data:`~stickslip.vocabulary.REGIME_CODES`) of every cell, (m, n)."""
        return np.vectorize(REGIME_CODES.__getitem__)(self.classes)

    def _points(self) -> list[dict[str, Any]]:
        """Every steady state of the rows (both directions) with its parameter value, in the
        order computed: the rows of the JSON ``points`` and of the CSV file."""
        return [dict(p.to_dict("u"), **{self.parameter: v})
                for v, row in zip(self.values, self.rows, strict=True) for p in row]

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON types: the grid, ``classes`` (m lists of n regime names), ``points``
        (as :meth:`SweepPoint.to_dict` plus the parameter value), ``transitions`` and
        ``counters``."""
        return to_jsonable({
            "parameter": self.parameter, "values": self.values, "u_values": self.u_values,
            "direction": self.direction, "classes": self.classes.tolist(),
            "points": self._points(),
            "transitions": [dict(t.to_dict("u"), **{self.parameter: v})
                            for v, t in self.transitions],
            "counters": self.counters})

    def to_dataframe(self) -> pd.DataFrame:
        """One row per grid cell (rows of the map, then voltages, increasing): the parameter
        value, ``u`` [V], ``regime`` and ``regime_code`` (as in :attr:`classes`, for
        ``direction="both"`` the up sweep's), and the steady state's statistics (velocities
        in rad/s, ``period`` and ``t_simulated`` in s, ``stick_fraction`` of the statistics
        window, ``converged``)."""
        import pandas as pd

        first = "down" if self.direction == "down" else "up"
        records = []
        for v, row in zip(self.values, self.rows, strict=True):
            for p in sorted((q for q in row if q.direction == first), key=lambda q: q.value):
                stats = p.state.to_dict()
                records.append({self.parameter: float(v), "u": p.value,
                                "regime": p.state.regime,
                                "regime_code": REGIME_CODES[p.state.regime],
                                **{k: stats[k] for k in _STATISTICS}})
        columns = [self.parameter, "u", "regime", "regime_code", *_STATISTICS]
        return pd.DataFrame.from_records(records, columns=columns)

    def to_csv(self, path: str | Path) -> None:
        """Every steady state (the JSON ``points``: both directions, the columns of
        :class:`SweepPoint` then the parameter value) as CSV, written atomically; velocities
        in rad/s, ``period`` and ``t_simulated`` in s."""
        import pandas as pd

        frame = pd.DataFrame(self._points())
        atomic_write(Path(path), lambda handle: frame.to_csv(handle, index=False))

    def summary(self) -> str:
        """One line: the grid, the number of steady states and transitions, the time taken."""
        return (f"map over u x {self.parameter}: {self.classes.size} steady states, "
                f"{len(self.transitions)} transitions, {self.counters['elapsed']:.2f} s")

    def plot(self, path: str | Path | None = None, **options: Any) -> Any:
        """The regime image over (u, parameter) with the refined transitions; a Figure,
        saved to ``path`` when given (:func:`stickslip.plots.sweep.plot_sweep_map`)."""
        from ..plots.sweep import plot_sweep_map

        return plot_sweep_map(self, path, **options)


def sweep_map(params: SystemLike, u_values: Any, parameter: str, values: Any, *,
              direction: str = "up", options: SweepOptions = SweepOptions(),
              executor: Executor | None = None, store_path: str | Path | None = None,
              resume: bool = False, quiet: bool = False) -> SweepMap:
    """Behaviour map over the input u (voltage [V] on the reference set-up) x the path
    ``parameter`` (see the module docstring).

    Raises
    ------
    InputError
        For an unknown parameter, invalid values or grids.
    """
    rig = as_rig(params)
    path = ParameterPath.on(rig, parameter)
    if path.is_input:
        raise InputError("the second axis of a sweep map must be a parameter, not the input")
    values = np.asarray(values, dtype=float)
    u_values = np.asarray(u_values, dtype=float)
    for name, arr in (("parameter values", values), ("voltages", u_values)):
        if arr.ndim != 1 or arr.size < 1 or not np.all(np.isfinite(arr)) or (
                arr.size > 1 and not np.all(np.diff(arr) > 0)):
            raise InputError(f"{name} must be a non-empty, strictly increasing 1-D array")
    rows = [(f"{parameter}={v!r}/", path.set(rig, None, float(v))[0]) for v in values]
    config = {"params": system_dict(rig), "u": u_values, "parameter": parameter,
              "values": values, "direction": direction, "options": repr(options)}
    store = ResultStore(Path(store_path) if store_path else None, config, resume=resume)
    executor = executor or SerialExecutor()
    began = time.perf_counter()
    try:
        with Progress("sweep map", quiet=quiet, unit="runs") as progress:
            results = run_chained(rows, "u", None, u_values, direction, None, options,
                                   executor, store, progress)
    finally:
        store.close()
    first = "down" if direction == "down" else "up"
    classes = np.array([[p.state.regime for p in sorted(
        (q for q in pts if q.direction == first), key=lambda q: q.value)]
        for pts, _ in results])
    transitions = tuple((float(v), t) for v, (_, ts) in zip(values, results, strict=True)
                        for t in ts)
    return SweepMap(parameter, values, u_values, direction, classes,
                    tuple(tuple(pts) for pts, _ in results), transitions,
                    {"computed": store.computed, "reused": store.reused,
                     "elapsed": time.perf_counter() - began,
                     "executor": getattr(executor, "name", "executor")})
