"""Progress display for long runs: a tqdm bar on a terminal, silent otherwise.

Quiet when ``quiet`` is set, when stderr is not a terminal (CI, pipes), or when the
environment variable ``STICKSLIP_QUIET`` is set.
"""

from __future__ import annotations

import os
import sys
from types import TracebackType
from typing import Any


class Progress:
    """A progress bar (``total`` known) or counter (``total=None``) with a status text."""

    def __init__(self, description: str, total: int | None = None, *, quiet: bool = False,
                 unit: str = "it") -> None:
        self.enabled = not (quiet or os.environ.get("STICKSLIP_QUIET")
                            or not sys.stderr.isatty())
        self._bar: Any = None
        if self.enabled:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=description, unit=unit, leave=True,
                             dynamic_ncols=True)

    def update(self, n: int = 1, status: str | None = None) -> None:
        if self._bar is not None:
            if status is not None:
                self._bar.set_postfix_str(status, refresh=False)
            self._bar.update(n)

    def write(self, message: str) -> None:
        """A line above the bar (or nothing when quiet)."""
        if self._bar is not None:
            self._bar.write(message)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
