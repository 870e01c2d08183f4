"""Equilibrium branch in the (u, omega_l) plane, in the style of the paper's Figure 7."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, runs, save_figure

if TYPE_CHECKING:
    from ..analysis.equilibria import Equilibria
    from ..analysis.equilibrium_branch import EquilibriumBranch
    from ..analysis.special_points import SpecialPoint

EQUILIBRIUM_COLOR = "k"
MARKERS = {"sticking_threshold": "s", "hopf": "o", "fold": "D", "discontinuous_fold": "^",
           "grazing": "v", "fold_cycle": "D", "period_doubling": "P", "torus": "X",
           "neimark_sacker": "X"}


def draw_equilibrium_branch(ax: Any, branch: EquilibriumBranch, *, color: str = EQUILIBRIUM_COLOR,
                            label: str | None = "equilibria", lw: float = 1.4,
                            set_lw: float = 3.0, alpha: float = 1.0) -> None:
    """Draw the branch on ``ax``: the set as a thick line at omega_l = 0, isolated equilibria
    solid where stable and dashed where unstable."""
    on_set = branch.is_set
    if on_set.any():
        ax.plot(branch.u[on_set], branch.omega[on_set], color=color, lw=set_lw,
                solid_capstyle="butt", alpha=alpha,
                label=f"{label}: set (both discs stick)" if label else None)
    points = ~on_set
    for side in (1, -1):
        sel = points & (np.sign(branch.omega) == side)
        if not sel.any():
            continue
        u, w, stable = branch.u[sel], branch.omega[sel], branch.stable[sel]
        for start, stop in runs(stable):
            seg = slice(start, min(stop + 1, u.size))  # overlap by one sample: no gaps
            ax.plot(u[seg], w[seg], color=color, lw=lw, ls="-" if stable[start] else "--",
                    alpha=alpha)
    if label:
        ax.plot([], [], color=color, lw=1.4, ls="-", label=f"{label}: stable")
        ax.plot([], [], color=color, lw=1.4, ls="--", label=f"{label}: unstable")


def draw_special_points(ax: Any, points: tuple[SpecialPoint, ...] | list[SpecialPoint], *,
                        color: str = "tab:red", labels: bool = True) -> None:
    """Markers and (unless ``labels`` is False) labels for special points."""
    for sp in points:
        ax.plot(sp.value, sp.omega, marker=MARKERS.get(sp.kind, "o"), color=color, ms=6,
                mfc="white", mew=1.5, zorder=5)
        if sp.label and labels:
            offset = (-4, -14) if sp.kind == "sticking_threshold" else (5, 5)
            ax.annotate(sp.label, (sp.value, sp.omega), textcoords="offset points",
                        xytext=offset, fontsize=10, color=color, fontweight="bold",
                        ha="right" if sp.kind == "sticking_threshold" else "left")


def plot_equilibrium_branch(branch: EquilibriumBranch, path: str | Path | None = None) -> Any:
    """Figure of the equilibrium branch with its special points; saved if ``path`` given."""
    fig, ax = new_figure(figsize=(7.5, 4.5))
    draw_equilibrium_branch(ax, branch)
    draw_special_points(ax, branch.special_points)
    ax.set_xlabel("input voltage u [V]")
    ax.set_ylabel(r"$\omega_l$ [rad/s]")
    ax.set_title("Equilibria of the drill-string model")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    window = zoom_window(branch.special_points, branch.u_min, branch.u_max)
    if window is not None:
        inset = ax.inset_axes([0.58, 0.08, 0.38, 0.38])
        draw_equilibrium_branch(inset, branch, label=None)
        draw_special_points(inset, [sp for sp in branch.special_points
                                    if window[0] <= sp.value <= window[1]])
        inset.set_xlim(*window)
        visible = (branch.u >= window[0]) & (branch.u <= window[1])
        top = float(np.nanmax(np.abs(branch.omega[visible]))) if visible.any() else 1.0
        inset.set_ylim(-0.15 * top, 1.3 * top)
        inset.set_title("zoom near the sticking threshold", fontsize=8)
        inset.tick_params(labelsize=7)
        inset.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def zoom_window(points: tuple[SpecialPoint, ...] | list[SpecialPoint], u_min: float,
                u_max: float) -> tuple[float, float] | None:
    """A u-window around special points crowded near the positive sticking threshold."""
    near = [sp.value for sp in points
            if sp.value >= 0 and sp.value - u_min < 0.1 * (u_max - u_min)]
    if len(near) < 2:
        return None
    span = max(near) - min(near)
    return max(u_min, min(near) - 0.6 * span), max(near) + 0.6 * span


def plot_equilibria(result: Equilibria, path: str | Path | None = None) -> Any:
    """The eigenvalues of every isolated equilibrium at one input, in the complex plane
    (stable ones filled); the equilibrium set, if any, named in the title."""
    fig, ax = new_figure(figsize=(6, 4.5))
    for eq in result.points:
        ev = eq.eigenvalues
        ax.plot(ev.real, ev.imag, "o", ms=6, mfc=None if eq.stable else "white",
                label=f"omega = {eq.omega:.4g} rad/s ({'stable' if eq.stable else 'unstable'})")
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(r"Re $\lambda$ [1/s]")
    ax.set_ylabel(r"Im $\lambda$ [1/s]")
    title = f"Equilibria at u = {result.u:g} V"
    if result.set is not None:
        title += (f"; set for alpha in [{result.set.alpha_min:.3g}, "
                  f"{result.set.alpha_max:.3g}] rad")
    ax.set_title(title, fontsize=10)
    if result.points:
        ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)
