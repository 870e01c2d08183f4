"""Figures of the experimental analysis: one recording's analysis and its stability across
windows, the experimental bifurcation diagram over the model's (the paper's Figure 11),
measured against simulated steady-state time series (Figure 12), and diagrams and friction
curves of several physical conditions (Figures 13 and 14).

Every figure draws fields of its result only; nothing here computes.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, save_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..experiment.compare import SteadyStateComparison
    from ..experiment.conditions import ConditionResults
    from ..experiment.diagram import ExperimentalDiagram
    from ..experiment.record import RecordAnalysis
    from ..experiment.windows import WindowStability

#: marker styles per sweep direction (filled up, open down, grey for single recordings)
DIRECTION_STYLE = {"up": dict(mfc="k", color="k"), "down": dict(mfc="none", color="tab:purple"),
                   "single": dict(mfc="tab:orange", color="tab:orange")}


def plot_record_analysis(result: RecordAnalysis, path: str | Path | None = None) -> Figure:
    """Speed against time (stick phases shaded, maxima and minima, outliers, the parts not
    analysed) and, with a torque, the friction curve beside it; saved to ``path`` if given."""
    with_friction = result.friction is not None and result.torque is not None
    fig, axes = new_figure(1, 2 if with_friction else 1,
                           figsize=(13, 4.5) if with_friction else (9, 4.5),
                           gridspec_kw={"width_ratios": [2, 1]} if with_friction else None,
                           squeeze=False)
    ax = axes[0, 0]
    ax.plot(result.t, result.omega, color="tab:blue", lw=0.7, label=r"$\omega$ (cleaned)")
    for i, (a, b) in enumerate(result.stick_phases):
        ax.axvspan(a, b, color="0.8", lw=0, label="stick" if i == 0 else None)
    label: str | None = "not analysed (transient, partial cycle)"
    for a, b in ((result.window[0], result.transient_cut), (result.t_end, result.window[1])):
        if b > a:
            ax.axvspan(a, b, color="tab:orange", alpha=0.12, lw=0, label=label)
            label = None
    cyc = result.cycles
    if cyc["t_start"].size:
        steady = cyc["steady"].astype(bool)
        ax.plot(cyc["t_max"][steady], cyc["local_max"][steady], "^", color="k", ms=4,
                ls="none", label="local max")
        ax.plot(cyc["t_min"][steady], cyc["local_min"][steady], "v", color="k", ms=4,
                mfc="none", ls="none", label="local min (stick: 0)")
    if result.outliers.count:
        ax.plot(result.outliers.times, result.outliers.values, "x", color="tab:red", ms=4,
                ls="none", label=f"outliers ({result.outliers.count})")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\omega$ [rad/s]")
    ax.set_title(f"{result.regime}: {result.n_cycles} cycles, period {result.period:.3g} s, "
                 f"stick fraction {result.stick_fraction:.2f}", fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    if with_friction and result.friction is not None and result.torque is not None:
        axf = axes[0, 1]
        fc = result.friction
        axf.plot(result.omega, result.torque, ",", color="0.7",
                 label=r"all samples (stick: $\omega \approx 0$)")
        axf.errorbar(fc.omega, fc.torque, yerr=fc.spread, fmt="o-", ms=3, color="k",
                     lw=1, label="slip median $\\pm$ MAD")
        axf.plot(fc.omega, fc.torque_accelerating, "--", color="tab:red", lw=0.8,
                 label=r"$\dot\omega > 0$")
        axf.plot(fc.omega, fc.torque_decelerating, "--", color="tab:green", lw=0.8,
                 label=r"$\dot\omega < 0$")
        axf.set_xlabel(r"$\omega$ [rad/s]")
        axf.set_ylabel("torque [N m]")
        axf.set_title("friction curve (slip phases)", fontsize=10)
        axf.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_window_stability(result: WindowStability, path: str | Path | None = None) -> Figure:
    """One panel per quantity of :attr:`WindowStability.QUANTITIES`: its value in each window
    (markers), the mean over the windows (line) and mean +- one standard deviation (band);
    saved to ``path`` if given."""
    names = result.QUANTITIES
    fig, axes = new_figure(len(names), 1, figsize=(8, 1.7 * len(names)), sharex=True,
                           squeeze=False)
    index = np.arange(len(result.windows))
    for ax, name in zip(axes[:, 0], names, strict=True):
        mean, std = result.mean(name), result.std(name)
        ax.plot(index, getattr(result, name), "o", color="k", ms=4, ls="none",
                label="per window")
        if np.isfinite(mean):  # NaN for a quantity without vibration (a period at rest)
            ax.axhline(mean, color="tab:blue", lw=1, label="mean")
        if np.isfinite(mean) and np.isfinite(std):
            ax.axhspan(mean - std, mean + std, color="tab:blue", alpha=0.15, lw=0,
                       label="mean $\\pm$ std")
        unit = result.UNITS[name]
        ax.set_ylabel(name.replace("_", " ") + (f"\n[{unit}]" if unit else ""), fontsize=8)
        ax.set_title(f"{name.replace('_', ' ')}: relative scatter "
                     f"{100 * result.relative_scatter(name):.2g} %", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    last = axes[-1, 0]
    last.set_xticks(index)
    last.set_xticklabels([f"{a:g}-{b:g}" for a, b in result.windows], rotation=30, fontsize=7)
    last.set_xlabel("analysis window [s]")
    fig.tight_layout()
    return save_figure(fig, path)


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
        still = [p for p in pts if p.at_rest]
        vib = [p for p in pts if p.vibrating]
        odd = [p for p in pts if not (p.at_rest or p.vibrating)]  # unsettled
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
                              diagram: Any = None) -> Figure:
    """The experimental diagram, over the continuation ``diagram`` (grey) if given."""
    fig, ax = new_figure(figsize=(8, 5))
    if diagram is not None:
        from .bifurcation import draw_model_diagram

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
                     ) -> Figure:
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
                    omega_max: float = 8.0) -> Figure:
    """(a) the lower-disc friction curves of the conditions; (b) their diagrams overlaid, with
    each condition's experimental points where it has recordings (Figures 13 and 14)."""
    from .bifurcation import draw_model_diagram
    from .friction import COLORS, draw_friction_curves

    fig, (ax_f, ax_d) = new_figure(1, 2, figsize=(13, 4.8))
    colors = list(COLORS) * 4  # the friction curves' colours, so that panels match
    draw_friction_curves(ax_f, results.friction_laws, omega_max=omega_max)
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
