"""One executor interface for independent runs: in-process, a local process pool, or Dask.

``submit(func, arg)`` returns a future; ``wait_any(futures)`` returns those that are done.
Functions and arguments must be picklable (top-level functions, frozen dataclasses).

* :class:`SerialExecutor`: runs at submission, in this process (deterministic, no overhead).
* :class:`ProcessExecutor`: ``concurrent.futures.ProcessPoolExecutor`` with the ``spawn``
  start method (safe with numba and BLAS threads); workers load the cached kernels.
* :class:`DaskExecutor`: a ``dask.distributed`` client, either to a running scheduler
  (``tcp://host:8786``) or to a ``LocalCluster`` it starts (``"local"``).
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
from collections.abc import Callable, Iterable
from typing import Any

from ..errors import InputError


class SerialExecutor:
    """Runs each task at submission in the calling process."""

    workers = 1
    name = "in-process"

    def submit(self, func: Callable[[Any], Any], arg: Any) -> cf.Future[Any]:
        future: cf.Future[Any] = cf.Future()
        try:
            future.set_result(func(arg))
        except BaseException as exc:  # delivered through the future, like a real pool
            future.set_exception(exc)
        return future

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        return set(futures)

    def close(self) -> None:
        return None


class ProcessExecutor:
    """A local process pool (``workers`` processes, default: all cores)."""

    name = "process pool"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or os.cpu_count() or 1
        context = multiprocessing.get_context("spawn")
        self._pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=context,
                                            initializer=_warm_worker)

    def warm(self) -> None:
        """Start every worker and load the compiled kernels now (about a second each, in
        parallel) rather than at the first tasks."""
        futures = [self._pool.submit(_ready) for _ in range(self.workers)]
        cf.wait(futures)

    def submit(self, func: Callable[[Any], Any], arg: Any) -> cf.Future[Any]:
        return self._pool.submit(func, arg)

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        done, _ = cf.wait(list(futures), return_when=cf.FIRST_COMPLETED)
        return set(done)

    def close(self) -> None:
        """Wait for the running tasks and stop the workers; after an interruption (SIGINT,
        SIGTERM: :func:`stickslip._signals.interrupted`) stop them at once instead, so that
        the command ends now and leaves no worker behind."""
        from .._signals import interrupted

        if interrupted():
            processes = list((getattr(self._pool, "_processes", None) or {}).values())
            for process in processes:
                process.terminate()
            self._pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                process.join(timeout=5)
            return
        self._pool.shutdown(wait=True, cancel_futures=True)


def _warm_worker() -> None:
    """Process-pool initializer: load the compiled kernels before the first task."""
    from ..params import Parameters
    from ..sweep.steady_state import settle

    settle(Parameters.nominal(), 1.0)


def _ready() -> bool:
    return True


class DaskExecutor:
    """A ``dask.distributed`` client: ``address`` of a scheduler, or ``"local"`` to start a
    ``LocalCluster`` with ``workers`` single-threaded worker processes."""

    def __init__(self, address: str = "local", workers: int | None = None) -> None:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise InputError("--scheduler needs dask.distributed: pip install "
                             "'stickslip[dask]'") from None
        self._cluster = None
        if address == "local":
            n = workers or os.cpu_count() or 1
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                         dashboard_address=None)
            self._client = Client(self._cluster)
            self.name = f"dask LocalCluster ({n} workers)"
        else:
            try:
                self._client = Client(address, timeout="10s")
            except OSError as exc:
                raise InputError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
            self.name = f"dask scheduler {address}"
        self.workers = max(1, len(self._client.scheduler_info().get("workers", {})))

    def submit(self, func: Callable[[Any], Any], arg: Any) -> Any:
        return self._client.submit(func, arg, pure=False)

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        from dask.distributed import wait

        done, _ = wait(list(futures), return_when="FIRST_COMPLETED")
        return set(done)

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


Executor = SerialExecutor | ProcessExecutor | DaskExecutor


def make_executor(scheduler: str | None = None, workers: int | None = None) -> Executor:
    """Executor from CLI-style options.

    Parameters
    ----------
    scheduler : str or None
        ``None`` or ``"processes"``: local process pool (``workers == 1``: in-process);
        ``"serial"``: in-process; ``"local"``: a Dask LocalCluster; anything else: the address
        of a Dask scheduler.
    workers : int or None
        Processes for the pool or the LocalCluster (default: all cores).
    """
    if workers is not None and workers < 1:
        raise InputError(f"workers = {workers} must be >= 1")
    if scheduler in (None, "processes"):
        return SerialExecutor() if workers == 1 else ProcessExecutor(workers)
    if scheduler == "serial":
        return SerialExecutor()
    return DaskExecutor(scheduler, workers)
