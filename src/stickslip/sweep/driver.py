"""Drive chains of dependent steady-state runs on an executor, storing results as they come.

A *chain* is a generator that yields :class:`Task` requests and receives each result (the
dict form of a :class:`~stickslip.sweep.steady_state.SteadyState`); its return value is the
chain's outcome. An up sweep is a chain (each voltage starts from the previous steady state, as
on the rig), and so is the bisection of one transition. The driver keeps one task of every
unfinished chain in flight, so independent chains run in parallel on any executor while each
chain stays sequential. Every result goes to the :class:`~stickslip.sweep.store.ResultStore`
under the task's key before the chain continues, and a task whose key is already stored is not
computed again (resume).
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass
from typing import Any

from .._progress import Progress
from ..rig import Rig
from .executors import Executor
from .steady_state import SteadyStateOptions, settle
from .store import ResultStore


@dataclass(frozen=True)
class Task:
    """Steady-state runs chained in one worker: run k settles ``runs[k] = (params, u)`` from
    the final state of run k-1 (the first from ``x0`` / ``modes0``). A segment of a chained
    sweep, or a single run (one key). Each run has its own key in the results store."""

    keys: tuple[str, ...]
    runs: tuple[tuple[Rig, float], ...]
    x0: tuple[float, ...] | None
    modes0: tuple[int, ...] | None
    options: SteadyStateOptions

    @property
    def u(self) -> float:
        return self.runs[-1][1]


def run_task(task: Task) -> list[dict[str, Any]]:
    """Execute a task (a top-level function, so that process pools and Dask can pickle it)."""
    results = []
    x, modes = task.x0, task.modes0
    for params, u in task.runs:
        state = settle(params, u, x, modes, options=task.options)
        results.append(state.to_dict())
        x, modes = state.x, state.modes
    return results


Chain = Generator[Task, list[dict[str, Any]], Any]


def drive(chains: list[Chain], executor: Executor, store: ResultStore,
          progress: Progress | None = None) -> list[Any]:
    """Run all chains to completion; returns their return values in order."""
    outcomes: list[Any] = [None] * len(chains)
    in_flight: dict[Any, tuple[int, Task]] = {}

    def advance(index: int, value: list[dict[str, Any]] | None) -> None:
        while True:
            try:
                task = chains[index].send(value)  # type: ignore[arg-type]
            except StopIteration as stop:
                outcomes[index] = stop.value
                return
            cached = [store.get(key) for key in task.keys]
            if any(c is None for c in cached):
                in_flight[executor.submit(run_task, task)] = (index, task)
                return
            if progress is not None:
                progress.update(len(task.keys), f"{task.keys[-1]} (stored)")
            value = cached  # type: ignore[assignment]

    for index in range(len(chains)):
        advance(index, None)
    while in_flight:
        for future in executor.wait_any(list(in_flight)):
            index, task = in_flight.pop(future)
            results = future.result()
            for key, result in zip(task.keys, results, strict=True):
                store.put(key, result)
            if progress is not None:
                progress.update(len(results), f"u = {task.u:.4f} V: {results[-1]['class']}")
            advance(index, results)
    return outcomes
