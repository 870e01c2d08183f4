"""The bifurcation diagram in the style of the paper's Figure 7: (a) the full voltage range,
(b) a zoom on small u around the sticking threshold. Max and min of omega_l of the cycles,
stable solid, unstable dashed; stick-slip cycles in red, cycles without stick in blue."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._common import new_figure, runs, save_figure
from .equilibria import draw_equilibrium_branch, draw_special_points, zoom_window

if TYPE_CHECKING:
    from ..analysis.cycle_branch import CycleBranch
    from ..analysis.diagram import BifurcationDiagram as Diagram

STICK_SLIP_COLOR = "tab:red"
NO_STICK_COLOR = "tab:blue"


def draw_cycle_branch(ax: Any, branch: CycleBranch, *, color: str | None = None,
                      lw: float = 1.3) -> None:
    """Max and min of omega_l along a cycle branch; solid stable, dashed unstable; colour by
    stick-slip (unless ``color`` is given)."""
    u = branch.values
    stable = branch.stable
    sticks = branch.sticks
    key = stable.astype(int) * 2 + sticks.astype(int)
    for start, stop in runs(key):
        seg = slice(start, min(stop + 1, u.size))
        c = color or (STICK_SLIP_COLOR if sticks[start] else NO_STICK_COLOR)
        ls = "-" if stable[start] else "--"
        ax.plot(u[seg], branch.omega_l_max[seg], color=c, lw=lw, ls=ls)
        ax.plot(u[seg], branch.omega_l_min[seg], color=c, lw=lw, ls=ls)


def draw_model_diagram(ax: Any, diagram: Diagram, *, color: str = "0.55",
                       label: str | None = None, point_color: str = "tab:red",
                       point_labels: bool = True) -> None:
    """The continuation diagram in one colour, as the background of measured or swept
    points (stable solid, unstable dashed; special points marked)."""
    draw_equilibrium_branch(ax, diagram.equilibria, color=color, label=label)
    for branch in diagram.cycles:
        draw_cycle_branch(ax, branch, color=color, lw=1.0)
    draw_special_points(ax, diagram.special_points, color=point_color, labels=point_labels)


def _legend(ax: Any) -> None:
    ax.plot([], [], color="k", lw=1.4, label="equilibria (stable / - - unstable)")
    ax.plot([], [], color=STICK_SLIP_COLOR, lw=1.3,
            label=r"cycles with stick-slip: max/min $\omega_l$")
    ax.plot([], [], color=NO_STICK_COLOR, lw=1.3,
            label=r"cycles without stick: max/min $\omega_l$")
    ax.legend(fontsize=7, loc="upper left")


def plot_diagram(diagram: Diagram, path: str | Path | None = None) -> Any:
    """Two panels: the whole diagram and a zoom on the special points near the threshold."""
    window = zoom_window(diagram.special_points, diagram.u_min, diagram.u_max)
    ncols = 2 if window else 1
    fig, axes = new_figure(1, ncols, figsize=(7.5 * ncols, 4.8), squeeze=False)
    panels: list[tuple[Any, tuple[float, float] | None, str]] = [
        (axes[0, 0], None, "(a) bifurcation diagram")]
    if window:
        panels.append((axes[0, 1], window, "(b) small input voltages"))
    for ax, win, title in panels:
        draw_equilibrium_branch(ax, diagram.equilibria, label=None)
        for branch in diagram.cycles:
            draw_cycle_branch(ax, branch)
        shown = [sp for sp in diagram.special_points
                 if win is None or win[0] <= sp.value <= win[1]]
        draw_special_points(ax, shown)
        if win is not None:
            ax.set_xlim(*win)
            top = max([sp.omega_l for sp in shown] + [0.05])
            ax.set_ylim(-0.1 * top, 1.6 * top)
        else:
            ax.set_xlim(diagram.u_min, diagram.u_max)
        ax.set_xlabel(diagram.axis_label)
        ax.set_ylabel(r"$\omega_l$ [rad/s]")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    _legend(axes[0, 0])
    fig.tight_layout()
    return save_figure(fig, path)


def plot_cycle_branch(branch: CycleBranch, path: str | Path | None = None) -> Any:
    """One cycle branch: max and min of omega_l against its parameter, with its special
    points."""
    fig, ax = new_figure(figsize=(7.5, 4.5))
    draw_cycle_branch(ax, branch)
    draw_special_points(ax, branch.special_points)
    ax.set_xlabel(f"{branch.parameter}")
    ax.set_ylabel(r"$\omega_l$ [rad/s]")
    ax.set_title(f"Cycle branch in {branch.parameter} ({len(branch.orbits)} orbits; red: "
                 "stick-slip, blue: no stick; dashed: unstable)", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)
