"""The figure of a stability map: the named regions (or the brute-force grid) underneath,
the curves of special points on top, with their labels and points of codimension two."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, save_figure

if TYPE_CHECKING:
    from ..maps.assemble import StabilityMap

#: colour of each region name
REGION_COLORS = {"permanent_stick": "#bdbdbd", "stable_equilibrium": "#c6dbef",
                 "stick_slip": "#fcbba1", "coexistence": "#dadaeb",
                 "rest_or_equilibrium": "#d9d9d9",
                 "vibration_without_stick": "#c7e9c0", "no_stable_state": "#ffeda0"}

#: line style of each curve kind
CURVE_STYLES = {"sticking_threshold": dict(color="0.3", ls="-."),
                "hopf": dict(color="tab:blue", ls="-"),
                "fold": dict(color="tab:cyan", ls="--"),
                "discontinuous_fold": dict(color="tab:red", ls="-"),
                "grazing": dict(color="tab:orange", ls=":"),
                "fold_cycle": dict(color="tab:purple", ls="--"),
                "period_doubling": dict(color="tab:green", ls="--")}


def _background(ax: Any, names: list[list[str]], x: Any, y: Any, alpha: float) -> None:
    from matplotlib.colors import ListedColormap

    order = list(REGION_COLORS)
    codes = np.array([[order.index(n) if n in order else np.nan for n in row]
                      for row in names], dtype=float)
    cmap = ListedColormap([REGION_COLORS[n] for n in order])
    ax.pcolormesh(x, y, codes, cmap=cmap, vmin=-0.5, vmax=len(order) - 0.5, shading="nearest",
                  alpha=alpha, rasterized=True)


def plot_stability_map(result: StabilityMap, path: str | Path | None = None) -> Any:
    """Regions (named at their representative points) or, with a grid, the brute-force
    cells; the curves, labelled at their seeds; generalised Hopf and grazing-fold points."""
    from matplotlib.patches import Patch

    fig, ax = new_figure(figsize=(8, 6))
    raster = result.regions
    labels = np.asarray(raster.labels)
    if np.any(labels >= 0) and np.any(labels < 0):
        # the cells under the curves take the nearest region's colour (the curves are drawn
        # over them), so that the picture has no white seams
        from scipy import ndimage

        index = ndimage.distance_transform_edt(labels < 0, return_distances=False,
                                               return_indices=True)
        labels = labels[index[0], index[1]]
    names = [[raster.regions[k]["name"] if k >= 0 else "" for k in row] for row in labels]
    if result.grid is None:
        _background(ax, names, raster.x, raster.y, 1.0)
    else:
        _background(ax, result.grid.names, result.grid.x, result.grid.y, 0.9)
        for d in result.grid.disagreements:
            ax.plot(d["x"], d["y"], "x", color="k", ms=5, mew=1.0)
    for region in raster.regions:
        if region["area_fraction"] > 0.01:
            ax.text(region["x"], region["y"], region["name"].replace("_", " "), fontsize=7,
                    ha="center", va="center", color="0.15")
    for curve in result.curves:
        style = CURVE_STYLES.get(curve.kind, dict(color="k", ls="-"))
        ax.plot(curve.x, curve.y, lw=1.6, **style, label=f"{curve.label}: "
                f"{curve.kind.replace('_', ' ')}")
        if curve.seed:
            ax.annotate(curve.label, (curve.seed["x"], curve.seed["y"]), fontsize=9,
                        xytext=(4, 4), textcoords="offset points", color=style["color"])
        for sp in curve.special_points:
            ax.plot(sp.x, sp.y, "*", color="k", ms=9)
            ax.annotate("GH" if sp.kind == "generalised_hopf" else "GF", (sp.x, sp.y),
                        fontsize=8, xytext=(4, -10), textcoords="offset points")
    plane = result.plane
    ax.set_xlim(*plane.x_range)
    ax.set_ylim(*plane.y_range)
    ax.set_xlabel(plane.axis_label("x"))
    ax.set_ylabel(plane.axis_label("y"))
    handles, _ = ax.get_legend_handles_labels()
    shown = {n for row in (result.grid.names if result.grid is not None else names)
             for n in row if n}
    handles += [Patch(color=REGION_COLORS[n], label=n.replace("_", " "))
                for n in REGION_COLORS if n in shown]
    ax.legend(handles=handles, fontsize=7, loc="best", framealpha=0.85)
    title = "stability map" if result.grid is None else (
        f"stability map over a {result.grid.x.size} x {result.grid.y.size} brute-force grid "
        f"({result.grid.disagree} of {result.grid.compared} cells differ)")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)
