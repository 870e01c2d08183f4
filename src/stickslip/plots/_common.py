"""Shared figure handling: a non-interactive backend, atomic saving, drawing helpers.

matplotlib is imported here only (lazily, in :func:`new_figure` and :func:`save_figure`), so
that importing any plots module stays cheap."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._io import atomic_write_bytes
from ..errors import InputError

_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def new_figure(*args: Any, **kwargs: Any) -> tuple[Any, Any]:
    """``plt.subplots`` on the Agg backend (works without a display)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def save_figure(fig: Any, path: str | Path | None, *also: str | Path) -> Any:
    """Save ``fig`` to ``path`` and to every path in ``also`` (format from each suffix: .png,
    .svg, .pdf) atomically, then close it; with ``path`` None just return it."""
    if path is None:
        return fig
    for target in (Path(path), *map(Path, also)):
        fmt = _FORMATS.get(target.suffix.lower())
        if fmt is None:
            raise InputError(f"cannot save a figure as {target}: use a .png, .svg or .pdf "
                             "name")
        buffer = io.BytesIO()
        fig.savefig(buffer, format=fmt, dpi=150, bbox_inches="tight")
        atomic_write_bytes(target, buffer.getvalue())
    import matplotlib.pyplot as plt

    plt.close(fig)
    return fig


def runs(values: NDArray[np.generic]) -> list[tuple[int, int]]:
    """Index ranges [start, stop) of constant value in a 1-D array (for drawing a branch in
    segments of one style)."""
    if values.size == 0:
        return []
    change = np.flatnonzero(values[1:] != values[:-1]) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change, [values.size]])
    return list(zip(starts.tolist(), stops.tolist(), strict=True))
