"""The figure of ``stickslip control compare``: each controller's stick-slip-free envelope
over the set-point speed, with the Hopf points of its closed loop and the kind of every
boundary point."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, save_figure

if TYPE_CHECKING:
    from ..control.envelope import Envelope

#: marker of each boundary kind
KIND_MARKERS = {"hopf": "o", "fold_cycle": "s", "grazing": "^", "sticking_threshold": "v",
                "below_range": "x", "above_range": "P", "unsettled": "d"}


def plot_envelope(envelope: Envelope, path: str | Path | None = None) -> Any:
    """Boundary value against set-point speed for every controller: stick-slip exists above
    each line (shaded for the first controller's region); dashed, the closed loop's Hopf
    points; markers, the boundary kinds; arrows at speeds without stick-slip in the range."""
    fig, ax = new_figure(figsize=(7.5, 5.0))
    lo, hi = envelope.value_range
    speeds = np.array(envelope.speeds)
    colors = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown"]
    seen: set[str] = set()
    for k, item in enumerate(envelope.controllers):
        color = colors[k % len(colors)]
        values = np.array([np.nan if b.value is None else b.value for b in item.boundary])
        shown = np.where(np.isnan(values), hi, values)
        ax.plot(speeds, shown, "-", color=color, lw=1.8, label=item.name)
        if k == 0:
            ax.fill_between(speeds, shown, hi, color=color, alpha=0.08, lw=0)
        hopf = np.array([np.nan if b.hopf is None else b.hopf for b in item.boundary])
        if np.any(np.isfinite(hopf)):
            ax.plot(speeds, hopf, "--", color=color, lw=1.0, alpha=0.8)
        for s, v, b in zip(speeds, shown, item.boundary, strict=True):
            label = b.kind.replace("_", " ") if b.kind not in seen else None
            seen.add(b.kind)
            ax.plot([s], [v], KIND_MARKERS.get(b.kind, "."), color=color, ms=5,
                    mfc="none" if b.kind in ("above_range", "below_range") else color)
            if label:
                ax.plot([], [], KIND_MARKERS.get(b.kind, "."), color="0.3", ms=5, ls="none",
                        label=label)
    ax.plot([], [], "--", color="0.3", lw=1.0, label="Hopf point of the closed loop")
    ax.set_xlabel("set-point speed [rad/s]")
    ax.set_ylabel(f"{envelope.parameter} [{envelope.unit}]")
    ax.set_ylim(lo, hi)
    ax.set_title(f"stick-slip-free envelope, rig {envelope.rig_name} (stick-slip above each "
                 "line)", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return save_figure(fig, path)
