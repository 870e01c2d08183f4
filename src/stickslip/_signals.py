"""Interruptions of a command: SIGTERM as an exception, like SIGINT's KeyboardInterrupt.

Python ends a process on SIGTERM at once, without unwinding: no ``finally`` runs, so the
temporary files of a command's outputs (:func:`stickslip._io.transaction`) and the worker
processes of a pool would stay behind. :func:`handled` (used by the CLI around a command)
turns SIGTERM into :class:`Terminated` and records SIGINT, so that every cleanup runs and the
executors know to stop their workers instead of waiting for them (:func:`interrupted`).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["Terminated", "exit_on_signal", "handled", "interrupted"]


class Terminated(KeyboardInterrupt):
    """SIGTERM was received (a ``KeyboardInterrupt``, so that everything that cleans up after
    an interruption also cleans up after this)."""


_received: list[int] = []


def interrupted() -> bool:
    """True once SIGINT or SIGTERM arrived while :func:`handled` was active."""
    return bool(_received)


def _on_terminate(signum: int, frame: FrameType | None) -> None:
    _received.append(signum)
    raise Terminated(f"terminated by signal {signum}")


def _on_interrupt(signum: int, frame: FrameType | None) -> None:
    _received.append(signum)
    raise KeyboardInterrupt


@contextmanager
def handled() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` and SIGINT ``KeyboardInterrupt`` inside the block
    (the main thread only; elsewhere nothing changes); the previous handlers come back at its
    end."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signal.SIGTERM: signal.signal(signal.SIGTERM, _on_terminate)}
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, _on_interrupt)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        _received.clear()


def exit_on_signal(code: int) -> None:
    """From now on SIGTERM and SIGINT end the process at once with ``code`` (the main thread
    only): for the interpreter's shutdown after a command has finished (its outputs are in
    place), where Python's defaults would end it by the signal, or print a traceback for a
    KeyboardInterrupt in a finaliser."""
    import os
    import sys

    if threading.current_thread() is not threading.main_thread():
        return

    def leave(signum: int, frame: FrameType | None) -> None:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)

    signal.signal(signal.SIGTERM, leave)
    if signal.getsignal(signal.SIGINT) in (signal.default_int_handler, _on_interrupt):
        signal.signal(signal.SIGINT, leave)
