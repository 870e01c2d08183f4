"""Time-series figure of a simulated trajectory: velocities, twist, and stick phases.

The reference set-up's figure (``layout == "paper"``: omega_u, omega_l and alpha) or a rig's
(``layout == "rig"``: every inertia's speed, every spring's twist, and one row of stick
phases per friction element)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, save_figure

if TYPE_CHECKING:
    from ..simulation.trajectory import Trajectory


#: most inertias named in a legend; longer chains get the top and the bottom named
LEGEND_INERTIAS = 8


def plot_trajectory(traj: Trajectory, path: str | Path | None = None) -> Any:
    """Plot omega_u, omega_l [rad/s] and alpha [rad] against t [s], stick phases shaded
    (a rig's trajectory: see :func:`plot_rig_trajectory`).

    Returns the figure; saves it to ``path`` (.png/.svg/.pdf) when given.
    """
    if traj.layout == "rig":
        return plot_rig_trajectory(traj, path)
    fig, (ax_w, ax_a) = new_figure(2, 1, sharex=True, figsize=(8, 5.5))
    ax_w.plot(traj.t, traj.omega_u, color="tab:blue", lw=1.0, label=r"$\omega_u$ (upper)")
    ax_w.plot(traj.t, traj.omega_l, color="tab:red", lw=1.0, label=r"$\omega_l$ (lower)")
    _shade(ax_w, traj.t, traj.mode_l == 0, "tab:red", "lower disc sticks")
    _shade(ax_w, traj.t, traj.mode_u == 0, "tab:blue", "upper disc sticks")
    ax_w.set_ylabel("angular velocity [rad/s]")
    ax_w.legend(loc="upper right", fontsize=8)
    ax_w.grid(alpha=0.3)
    ax_a.plot(traj.t, traj.alpha, color="k", lw=1.0)
    ax_a.set_ylabel(r"twist $\alpha = \theta_l - \theta_u$ [rad]")
    ax_a.set_xlabel("time t [s]")
    ax_a.grid(alpha=0.3)
    u_text = (f"u = {traj.u[0]:g} V" if traj.u.size and np.all(traj.u == traj.u[0])
              else "u(t) varying")
    ax_w.set_title(f"{traj.method} simulation, {u_text}")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_rig_trajectory(traj: Trajectory, path: str | Path | None = None) -> Any:
    """A rig's trajectory against t [s]: the speed of every inertia [rad/s] (stick phases
    shaded in the inertia's colour), the twist of every spring [rad], and the stick phases of
    every friction element, one row each.

    Returns the figure; saves it to ``path`` (.png/.svg/.pdf) when given.
    """
    n = len(traj.names)
    frictional = [j for j in range(n) if traj.friction[j]]
    panels = ["speed"] + (["twist"] if n > 1 else []) + (["stick"] if frictional else [])
    ratios = {"speed": 3.0, "twist": 2.0, "stick": max(0.8, 0.35 * len(frictional))}
    fig, axes = new_figure(len(panels), 1, sharex=True, squeeze=False,
                           figsize=(8, 1.0 + 1.1 * sum(ratios[k] for k in panels)),
                           gridspec_kw={"height_ratios": [ratios[k] for k in panels]})
    ax = dict(zip(panels, axes[:, 0], strict=True))
    colors = _colors(n)
    named = n <= LEGEND_INERTIAS
    ax_w = ax["speed"]
    for j, name in enumerate(traj.names):
        label = name if named or j in (0, n - 1) else None
        ax_w.plot(traj.t, traj.speeds[:, j], color=colors[j], lw=1.0, label=label)
    for j in frictional:
        _shade(ax_w, traj.t, traj.modes[:, j] == 0, colors[j], f"{traj.names[j]} sticks"
               if named else None)
    ax_w.set_ylabel("angular velocity [rad/s]")
    ax_w.legend(loc="upper right", fontsize=8, ncol=2 if n > 4 else 1)
    ax_w.grid(alpha=0.3)
    if "twist" in ax:
        ax_a = ax["twist"]
        for i in range(n - 1):
            label = (f"spring{i + 1} ({traj.names[i]}-{traj.names[i + 1]})"
                     if named or i in (0, n - 2) else None)
            ax_a.plot(traj.t, traj.twists[:, i], color=colors[i + 1], lw=1.0, label=label)
        ax_a.set_ylabel("twist [rad]")
        ax_a.legend(loc="upper right", fontsize=8, ncol=2 if n > 4 else 1)
        ax_a.grid(alpha=0.3)
    if "stick" in ax:
        ax_s = ax["stick"]
        for row, j in enumerate(frictional):
            for a, b in _intervals(traj.modes[:, j] == 0):
                ax_s.broken_barh([(traj.t[a], traj.t[b] - traj.t[a])], (row - 0.4, 0.8),
                                 color=colors[j], lw=0)
        ax_s.set_yticks(range(len(frictional)), [traj.names[j] for j in frictional],
                        fontsize=8)
        ax_s.set_ylim(-0.6, len(frictional) - 0.4)
        ax_s.set_ylabel("sticks")
        ax_s.grid(alpha=0.3, axis="x")
    axes[-1, 0].set_xlabel("time t [s]")
    value = traj.input
    u_text = (f"input {value[0]:g} {traj.input_unit}"
              if value.size and np.all(value == value[0]) else "input varying")
    ax_w.set_title(f"{traj.method} simulation of a chain of {n} inertia(s), {u_text}")
    fig.tight_layout()
    return save_figure(fig, path)


def _colors(n: int) -> list[Any]:
    """One colour per inertia: tab10 up to ten, a sequential map beyond."""
    import matplotlib

    if n <= 10:
        cycle = matplotlib.colormaps["tab10"]
        return [cycle(j) for j in range(n)]
    ramp = matplotlib.colormaps["viridis"]
    return [ramp(j / (n - 1)) for j in range(n)]


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index pairs (first, last) of the runs where ``mask`` is True."""
    if not mask.any():
        return []
    edges = np.diff(mask.astype(np.int8), prepend=0, append=0)
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def _shade(ax: Any, t: np.ndarray, mask: np.ndarray, color: Any, label: str | None) -> None:
    for i, (a, b) in enumerate(_intervals(mask)):
        ax.axvspan(t[a], t[b], color=color, alpha=0.08, lw=0, label=label if i == 0 else None)
