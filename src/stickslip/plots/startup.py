"""Figure of a start-up study: surface torque and bit speed against time, with the closed
forms of the paper (break-off torque, minimum torque, set-point)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._common import new_figure, save_figure

if TYPE_CHECKING:
    from ..studies.startup import StartupStudy


def plot_startup(study: StartupStudy, path: str | Path | None = None) -> Any:
    """Two panels sharing time: the surface torque of every run with the closed-form
    break-off torque tau_bar(0) (dashed) and each run's closed-form minimum torque (dotted);
    the bit speed with each set-point (dotted); break-offs marked."""
    fig, (ax_t, ax_w) = new_figure(2, 1, figsize=(8.0, 6.5), sharex=True)
    tau = study.closed_forms["break_off_torque"]
    ax_t.axhline(tau / 1e3, color="k", ls="--", lw=1.0,
                 label=f"break-off torque (closed form) {tau / 1e3:.4g} kN m")
    for k, run in enumerate(study.runs):
        color = f"C{k}"
        ax_t.plot(run.t, run.surface / 1e3, color=color, lw=0.8, label=f"{run.rpm:g} rpm")
        tau_min = run.closed_form["tau_min"]
        if tau_min is not None and tau_min == tau_min:
            ax_t.axhline(tau_min / 1e3, color=color, ls=":", lw=1.0)
        ax_w.plot(run.t, run.bit, color=color, lw=0.8, label=f"{run.rpm:g} rpm ({run.regime})")
        ax_w.axhline(run.setpoint, color=color, ls=":", lw=1.0)
        if run.break_off_time is not None and run.break_off_torque is not None:
            ax_t.plot([run.break_off_time], [run.break_off_torque / 1e3], "o", color=color,
                      ms=4)
    ax_t.axvline(study.t_end / 2, color="0.7", lw=0.8)
    ax_w.axvline(study.t_end / 2, color="0.7", lw=0.8)
    ax_t.set_ylabel("surface torque [kN m]")
    ax_w.set_ylabel(f"{study.bottom} speed [rad/s]")
    ax_w.set_xlabel("time [s]")
    ax_t.set_title(f"start-up of {study.rig}: dotted lines closed-form minimum torque and "
                   "set-points", fontsize=9)
    ax_t.legend(fontsize=7, loc="lower right")
    ax_w.legend(fontsize=7, loc="upper right")
    return save_figure(fig, path)
