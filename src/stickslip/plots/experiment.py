"""Figures of the experimental analysis: the experimental bifurcation diagram over the model's
(the paper's Figure 11), measured against simulated steady-state time series (Figure 12), and
diagrams and friction curves of several physical conditions (Figures 13 and 14)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, save_figure

if TYPE_CHECKING:
    from ..experiment.compare import SteadyStateComparison
    from ..experiment.conditions import ConditionResults
    from ..experiment.diagram import ExperimentalDiagram

#: marker styles per sweep direction (filled up, open down, grey for single recordings)
DIRECTION_STYLE = {"up": dict(mfc="k", color="k"), "down": dict(mfc="none", color="tab:purple"),
                   "single": dict(mfc="tab:orange", color="tab:orange")}


def draw_experimental_diagram(ax: Any, result: ExperimentalDiagram, *, label: str = "",
                              color: str | None = None) -> None:
    """The paper's symbols: o mean omega_l without vibration; ^ and v mean local maxima and
    minima with vibration (error bars: their spread); unsettled segments as x."""
    tag = label or ("synthetic" if result.synthetic else "measured")
    for direction, style in DIRECTION_STYLE.items():
        style = dict(style)
        if color is not None:
            style["color"] = color
            style["mfc"] = color if style["mfc"] != "none" else "none"
        pts = [p for p in result.points if p.direction == direction]
        if not pts:
            continue
        name = tag if direction == "single" else f"{tag}, {direction}"
        still = [p for p in pts if p.klass in ("sticking", "equilibrium")]
        vib = [p for p in pts if p.vibrating]
        odd = [p for p in pts if p.klass == "unsettled"]
        if still:
            ax.plot([p.u for p in still], [p.omega_l_mean for p in still], "o", ms=4.5,
                    ls="none", label=f"{name}: mean $\\omega_l$", **style)
        if vib:
            u = [p.u for p in vib]
            ax.errorbar(u, [p.mean_local_max for p in vib], yerr=[p.std_local_max for p in vib],
                        fmt="^", ms=4.5, capsize=2, label=f"{name}: mean local max", **style)
            ax.errorbar(u, [p.mean_local_min for p in vib], yerr=[p.std_local_min for p in vib],
                        fmt="v", ms=4.5, capsize=2, label=f"{name}: mean local min", **style)
        if odd:
            ax.plot([p.u for p in odd], [p.omega_l_mean for p in odd], "x", ms=5, ls="none",
                    color=style["color"], label=f"{name}: unsettled (mean)")


def plot_experimental_diagram(result: ExperimentalDiagram, path: str | Path | None = None, *,
                              diagram: Any = None) -> Any:
    """The experimental diagram, over the continuation ``diagram`` (grey) if given."""
    fig, ax = new_figure(figsize=(8, 5))
    if diagram is not None:
        from .diagram import draw_model_diagram

        draw_model_diagram(ax, diagram)
        ax.plot([], [], color="0.55", label="model: continuation (stable solid, unstable "
                "dashed)")
    draw_experimental_diagram(ax, result)
    ax.set_xlabel("input voltage u [V]")
    ax.set_ylabel(r"$\omega_l$ [rad/s]")
    what = "SYNTHETIC recordings (measurement model), not measured" if result.synthetic \
        else "measured steady states"
    ax.set_title(f"Experimental bifurcation diagram: {what}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_comparisons(comparisons: list[SteadyStateComparison], path: str | Path | None = None
                     ) -> Any:
    """One panel per comparison: measured omega_l (solid black) and the simulated steady state
    aligned in phase (dashed grey), as in the paper's Figure 12."""
    n = len(comparisons)
    fig, axes = new_figure(n, 1, figsize=(8, 2.4 * n), squeeze=False)
    for ax, comp in zip(axes[:, 0], comparisons, strict=True):
        ax.plot(comp.t, comp.measured, color="k", lw=1.2, label="measured"
                + (" (synthetic)" if comp.synthetic else ""))
        ax.plot(comp.t, comp.simulated, color="0.5", lw=1.2, ls="--",
                label="model, aligned in phase")
        ax.set_ylabel(r"$\omega_l$ [rad/s]")
        ax.set_title(f"u = {comp.u:.3g} V: measured {comp.measured_class}, model "
                     f"{comp.simulated_class}; distance {100 * comp.distance:.2g} %",
                     fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time in the analysed part [s]")
    fig.tight_layout()
    return save_figure(fig, path)


def _draw_points_quietly(ax: Any, result: ExperimentalDiagram, color: str) -> None:
    """The experimental symbols in one colour without legend entries (one per condition is
    enough in an overlay of several)."""
    start = len(ax.get_lines())
    containers = len(ax.containers)
    draw_experimental_diagram(ax, result, color=color)
    for line in ax.get_lines()[start:]:
        line.set_label("_nolegend_")
    for container in ax.containers[containers:]:
        container.set_label("_nolegend_")


def plot_conditions(results: ConditionResults, path: str | Path | None = None, *,
                    omega_max: float = 8.0) -> Any:
    """(a) the lower-disc friction curves of the conditions; (b) their diagrams overlaid, with
    each condition's experimental points where it has recordings (Figures 13 and 14)."""
    from .diagram import draw_model_diagram
    from .friction import COLORS, draw_friction_curves

    fig, (ax_f, ax_d) = new_figure(1, 2, figsize=(13, 4.8))
    colors = list(COLORS) * 4  # the friction curves' colours, so that panels match
    laws = {c.label: c.params.lower_friction() for c in results.conditions}
    draw_friction_curves(ax_f, laws, omega_max=omega_max)
    ax_f.set_title("(a) lower-disc friction of each condition", fontsize=10)
    for k, condition in enumerate(results.conditions):
        color = colors[k % len(colors)]
        diagram = results.diagrams.get(condition.name)
        if diagram is not None:
            # special points in the condition's colour, labelled once (for the first
            # condition): with three conditions three red "E"s could not be told apart
            draw_model_diagram(ax_d, diagram, color=color, point_color=color,
                               point_labels=k == 0)
        measured = results.experiments.get(condition.name)
        if measured is not None:
            _draw_points_quietly(ax_d, measured, color)
        ax_d.plot([], [], color=color, marker="o" if measured is not None else None,
                  mfc="none", label=condition.name + (": model and points" if measured
                                                      is not None else ": model"))
    synthetic = any(e.synthetic for e in results.experiments.values())
    ax_d.set_title("(b) bifurcation diagrams" + (" (points: SYNTHETIC recordings)"
                                                 if synthetic else ""), fontsize=10)
    ax_d.set_xlabel("input voltage u [V]")
    ax_d.set_ylabel(r"$\omega_l$ [rad/s]")
    ax_d.grid(alpha=0.3)
    ax_d.legend(fontsize=7, loc="upper left")
    ax_d.set_ylim(bottom=min(-0.5, float(np.nanmin(ax_d.get_ylim()))))
    fig.tight_layout()
    return save_figure(fig, path)
