"""Shared figure handling: a non-interactive backend and atomic saving."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from .._io import atomic_write_bytes
from ..errors import InputError

_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def new_figure(*args: Any, **kwargs: Any) -> tuple[Any, Any]:
    """``plt.subplots`` on the Agg backend (works without a display)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def save_figure(fig: Any, path: str | Path | None) -> Any:
    """Save ``fig`` to ``path`` (format from the suffix: .png, .svg, .pdf) atomically."""
    if path is None:
        return fig
    path = Path(path)
    fmt = _FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise InputError(f"cannot save a figure as {path}: use a .png, .svg or .pdf name")
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, dpi=150, bbox_inches="tight")
    atomic_write_bytes(path, buffer.getvalue())
    import matplotlib.pyplot as plt

    plt.close(fig)
    return fig
