"""Time-series figure of a simulated trajectory: velocities, twist, and stick phases."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, save_figure

if TYPE_CHECKING:
    from ..simulation.trajectory import Trajectory


def plot_trajectory(traj: Trajectory, path: str | Path | None = None) -> Any:
    """Plot omega_u, omega_l [rad/s] and alpha [rad] against t [s], stick phases shaded.

    Returns the figure; saves it to ``path`` (.png/.svg/.pdf) when given.
    """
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


def _shade(ax: Any, t: np.ndarray, mask: np.ndarray, color: str, label: str) -> None:
    if not mask.any():
        return
    edges = np.diff(mask.astype(np.int8), prepend=0, append=0)
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    for i, (a, b) in enumerate(zip(starts, ends, strict=True)):
        ax.axvspan(t[a], t[b], color=color, alpha=0.08, lw=0, label=label if i == 0 else None)
