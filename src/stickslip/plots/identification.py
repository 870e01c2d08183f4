"""Figures of an identification: measured vs simulated angles and velocities, residuals, and
the identified friction curves (the paper's Figure 5 style)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ._common import new_figure, save_figure
from .friction import draw_friction_curves

if TYPE_CHECKING:
    from ..identify.fit import FitResult


def plot_fit(result: FitResult, directory: Path) -> list[Path]:
    """Write ``response.png``, ``residuals.png`` and ``friction.png`` into ``directory``."""
    from ..identify.fit import FitOptions, _Problem
    from ..measurement import velocity_from_angle

    directory.mkdir(parents=True, exist_ok=True)
    data = result._data
    problem = _Problem(data, result.params, result.free, FitOptions(fit_to=result.fit_to),
                       None)
    files = []
    fig, axes = new_figure(4, 1, sharex=True, figsize=(9, 9))
    fig_r, axes_r = new_figure(2, 1, sharex=True, figsize=(9, 5))
    for k, rec in enumerate(data):
        theta_u, theta_l, omega_u, omega_l = problem.simulate(result.params, rec, k)
        meas_w_u = velocity_from_angle(rec.t, rec.theta_u)
        meas_w_l = velocity_from_angle(rec.t, rec.theta_l)
        tag = f" ({rec.source})" if len(data) > 1 else ""
        for ax, meas, sim, name in ((axes[0], rec.theta_u, theta_u, r"$\theta_u$ [rad]"),
                                    (axes[1], rec.theta_l, theta_l, r"$\theta_l$ [rad]"),
                                    (axes[2], meas_w_u, omega_u, r"$\omega_u$ [rad/s]"),
                                    (axes[3], meas_w_l, omega_l, r"$\omega_l$ [rad/s]")):
            ax.plot(rec.t, meas, color="0.5", lw=1.2, label="measured" + tag)
            ax.plot(rec.t, sim, color="tab:red", lw=0.8, label="simulated, fitted model")
            ax.set_ylabel(name)
            ax.grid(alpha=0.3)
        axes_r[0].plot(rec.t, theta_u - rec.theta_u, lw=0.8)
        axes_r[1].plot(rec.t, theta_l - rec.theta_l, lw=0.8)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("Identification: measured and simulated response", fontsize=10)
    axes_r[0].set_ylabel(r"residual $\theta_u$ [rad]")
    axes_r[1].set_ylabel(r"residual $\theta_l$ [rad]")
    axes_r[1].set_xlabel("time [s]")
    for ax in axes_r:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig_r.tight_layout()
    files += [directory / "response.png", directory / "residuals.png"]
    save_figure(fig, files[0])
    save_figure(fig_r, files[1])
    fig_f, (ax_u, ax_l) = new_figure(1, 2, figsize=(11, 4))
    draw_friction_curves(ax_u, {"upper disc (fitted)": result.params.upper_friction()},
                         omega_max=3.0, both_sides=True, mark=False)
    draw_friction_curves(ax_l, {"lower disc (fitted)": result.params.lower_friction()},
                         omega_max=8.0, both_sides=True)
    ax_u.set_title("upper disc friction", fontsize=10)
    ax_l.set_title("lower disc friction", fontsize=10)
    fig_f.tight_layout()
    files.append(directory / "friction.png")
    save_figure(fig_f, files[-1])
    return files


