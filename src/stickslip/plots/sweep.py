"""Figures of brute-force sweeps: the experimental bifurcation diagram (the paper's symbols:
mean omega_l without vibration, mean local maxima and minima with vibration; up and down
sweeps distinguished), optionally over the continuation diagram, and 2-D behaviour maps."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..vocabulary import NOT_AT_REST, REGIME_CODES, Regime
from ._common import new_figure, save_figure

if TYPE_CHECKING:
    from ..sweep.chained import SweepResult
    from ..sweep.grid import SweepMap

#: colour of each regime in maps and legends
REGIME_COLORS = {Regime.STICKING: "#7f7f7f", Regime.EQUILIBRIUM: "#1f77b4",
                 Regime.STICK_SLIP: "#d62728", Regime.CYCLE: "#2ca02c",
                 Regime.UNSETTLED: "#ffbf00"}
CLASS_COLORS = REGIME_COLORS  # earlier name
DIRECTION_STYLE = {"up": dict(mfc="k", color="k"), "down": dict(mfc="none", color="tab:purple"),
                   "fixed": dict(mfc="tab:green", color="tab:green")}


def draw_sweep(ax: Any, result: SweepResult, *, label_prefix: str = "") -> None:
    """The paper's symbols: o mean omega_l (no vibration); ^ / v mean local max / min."""
    for direction in ("up", "down", "fixed"):
        pts = [p for p in result.points if p.direction == direction]
        if not pts:
            continue
        style = DIRECTION_STYLE[direction]
        still = [p for p in pts if p.state.regime not in NOT_AT_REST]
        vib = [p for p in pts if p.state.regime in NOT_AT_REST]
        name = f"{label_prefix}{direction} sweep"
        if still:
            ax.plot([p.value for p in still], [p.state.omega_l_mean for p in still], "o", ms=4,
                    ls="none", label=f"{name}: mean $\\omega_l$", **style)
        if vib:
            v = [p.value for p in vib]
            ax.plot(v, [p.state.mean_local_max for p in vib], "^", ms=4, ls="none",
                    label=f"{name}: mean local max", **style)
            ax.plot(v, [p.state.mean_local_min for p in vib], "v", ms=4, ls="none",
                    label=f"{name}: mean local min", **style)
    for t in result.transitions:
        ax.axvline(t.value, color="0.6", lw=0.6, ls=":")


def plot_sweep(result: SweepResult, path: str | Path | None = None, *,
               diagram: Any = None) -> Any:
    """The sweep's steady states; over the continuation diagram when ``diagram`` is given."""
    fig, ax = new_figure(figsize=(8, 5))
    if diagram is not None:
        from .bifurcation import draw_model_diagram

        draw_model_diagram(ax, diagram)
    draw_sweep(ax, result)
    unit = "V" if result.parameter == "u" else ""
    ax.set_xlabel(f"{'input voltage u' if result.parameter == 'u' else result.parameter}"
                  + (f" [{unit}]" if unit else ""))
    ax.set_ylabel(r"$\omega_l$ [rad/s]")
    title = "Brute-force sweep (simulated steady states)"
    if diagram is not None:
        title += " over the continuation diagram (grey)"
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_sweep_map(result: SweepMap, path: str | Path | None = None) -> Any:
    """Classification image over (u, parameter) with the refined transitions as markers."""
    from matplotlib.colors import ListedColormap

    names = list(REGIME_CODES)
    cmap = ListedColormap([REGIME_COLORS[Regime(n)] for n in names])
    fig, ax = new_figure(figsize=(8, 5))
    u, v = result.u_values, result.values
    du = np.diff(u).mean() if u.size > 1 else 1.0
    dv = np.diff(v).mean() if v.size > 1 else 1.0
    ax.imshow(result.class_codes(), origin="lower", aspect="auto", cmap=cmap,
              vmin=-0.5, vmax=len(names) - 0.5, interpolation="nearest",
              extent=(u[0] - du / 2, u[-1] + du / 2, v[0] - dv / 2, v[-1] + dv / 2))
    for value, t in result.transitions:
        ax.plot(t.value, value, "k|", ms=10, mew=1.5)
    handles = [ax.plot([], [], "s", color=REGIME_COLORS[Regime(n)], ms=9, label=n)[0]
               for n in names
               if (result.classes == n).any()]
    handles.append(ax.plot([], [], "k|", ms=10, mew=1.5, label="refined transition")[0])
    ax.legend(handles=handles, fontsize=7, loc="upper right")
    ax.set_xlabel("input voltage u [V]")
    ax.set_ylabel(result.parameter)
    ax.set_title(f"Steady-state behaviour ({result.direction} sweeps)", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)
