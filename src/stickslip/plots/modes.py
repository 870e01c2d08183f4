"""Figure of natural modes: each mode's shape against depth (or inertia index)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, save_figure

if TYPE_CHECKING:
    from ..analysis.modes import NaturalModes


def plot_modes(modes: NaturalModes, path: str | Path | None = None) -> Any:
    """Mode shapes (angle amplitude, top to bottom) of the lowest modes, labelled with their
    frequencies; against measured depth on a rig made from a drill string."""
    fig, ax = new_figure(figsize=(5.5, 6.0))
    depth = modes.depths
    y = depth if depth is not None else np.arange(len(modes.names))
    for k, (f, shape) in enumerate(zip(modes.frequencies, modes.shapes, strict=True)):
        label = f"mode {k + 1}: {f:.4g} Hz"
        if modes.continuous is not None:
            label += f" (continuous {modes.continuous[k]:.4g})"
        ax.plot(shape, y, marker="." if len(y) <= 40 else None, label=label)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.invert_yaxis()
    ax.set_xlabel("angle amplitude (largest 1)")
    ax.set_ylabel("measured depth [m]" if depth is not None else "inertia (0 = top)")
    ax.set_title(f"natural modes of {modes.rig}, top {modes.top}")
    ax.legend(fontsize=8, loc="best")
    return save_figure(fig, path)
