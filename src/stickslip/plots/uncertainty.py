"""The figure of ``stickslip uncertainty``: (a) the nominal bifurcation diagram with the 95 %
bands of its special points, (b) the probability of stick-slip and of a stable equilibrium
(a curve along the input, or a map), and below one histogram per special point (the Monte
Carlo samples, with the first-order normal density over them)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, save_figure
from .bifurcation import draw_model_diagram

if TYPE_CHECKING:
    from ..uncertainty.propagate import UncertaintyResult

BAND_COLOR = "tab:orange"


def plot_uncertainty(result: UncertaintyResult, path: str | Path | None = None) -> Any:
    """The bands, the probability (when computed) and the histograms (module docstring)."""
    points = result.points
    n = max(len(points), 1)
    fig, _ = new_figure(figsize=(max(9.0, 2.2 * n), 7.5))
    fig.clear()
    rows = fig.add_gridspec(2, 1, height_ratios=(1.6, 1.0), hspace=0.4)
    top = rows[0].subgridspec(1, 2 if result.probability is not None else 1, wspace=0.3)
    bottom = rows[1].subgridspec(1, n, wspace=0.35)
    _draw_bands(fig.add_subplot(top[0, 0]), result)
    if result.probability is not None:
        _draw_probability(fig.add_subplot(top[0, 1]), result)
    for k, p in enumerate(points):
        _draw_histogram(fig.add_subplot(bottom[0, k]), result, p)
    return save_figure(fig, path)


def _draw_bands(ax: Any, result: UncertaintyResult) -> None:
    diagram = result.diagram
    draw_model_diagram(ax, diagram, color="0.35")
    for p in result.points:
        lo, hi = p["quantiles"]["0.025"], p["quantiles"]["0.975"]
        if lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi):
            ax.axvspan(lo, hi, color=BAND_COLOR, alpha=0.25, lw=0)
    ax.axvspan(np.nan, np.nan, color=BAND_COLOR, alpha=0.25, lw=0,
               label="95 % band of each special point")
    ax.set_xlim(diagram.u_min, diagram.u_max)
    ax.set_xlabel(diagram.axis_label)
    ax.set_ylabel(r"$\omega_l$ [rad/s]")
    ax.set_title(f"special points with their uncertainty ({result.method})", fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)


def _draw_probability(ax: Any, result: UncertaintyResult) -> None:
    prob: Any = result.probability
    label = result.diagram.axis_label
    if hasattr(prob, "y_values"):  # a map (ProbabilityMap), not one line
        x, y = prob.input, prob.y_values
        mesh = ax.pcolormesh(x, y, prob.fractions("stick_slip"), shading="nearest",
                             cmap="Reds", vmin=0.0, vmax=1.0)
        ax.figure.colorbar(mesh, ax=ax, label="P(stable stick-slip)")
        if x.size > 1 and y.size > 1:
            ax.contour(x, y, prob.fractions("stick_slip"), levels=[0.05, 0.5, 0.95],
                       colors="k", linewidths=0.8)
        ax.set_ylabel(f"{prob.y} [{prob.y_unit}]")
    else:
        assert prob is not None
        ax.plot(prob.input, prob.fractions["stick_slip"], color="tab:red",
                label="stable stick-slip cycle")
        ax.plot(prob.input, prob.fractions["equilibrium"], color="k", ls="--",
                label="stable equilibrium")
        ax.set_ylim(-0.03, 1.03)
        ax.set_ylabel("probability")
        ax.legend(fontsize=7, loc="best")
        ax.grid(alpha=0.3)
    ax.set_xlabel(label)
    ax.set_title("probability", fontsize=10)


def _draw_histogram(ax: Any, result: UncertaintyResult, point: dict[str, Any]) -> None:
    mc = result.monte_carlo
    value, std = point["value"], point.get("std_linear", point["std"])
    if mc is not None:
        data = mc.values[:, mc.labels.index(point["label"])]
        data = data[np.isfinite(data)]
        if data.size:
            ax.hist(data, bins=max(5, min(40, data.size // 10)), density=True,
                    color="0.7", edgecolor="0.4", lw=0.4)
    if std is not None and math.isfinite(std) and std > 0:
        x = np.linspace(value - 4 * std, value + 4 * std, 200)
        ax.plot(x, np.exp(-0.5 * ((x - value) / std) ** 2) / (std * math.sqrt(2 * math.pi)),
                color=BAND_COLOR, lw=1.2)
    ax.axvline(value, color="k", lw=0.8)
    ax.set_title(f"{point['label']} ({point['kind'].replace('_', ' ')})", fontsize=8)
    ax.tick_params(labelsize=6)
    ax.set_yticks([])
