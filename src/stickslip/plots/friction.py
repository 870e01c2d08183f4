"""Friction curves with their characteristic numbers (the paper's Figure 5 style), and the
friction studies: curves (Figures 8a/9a/10a) beside the overlaid diagrams (8b/9b/10b)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import new_figure, save_figure
from .bifurcation import draw_cycle_branch
from .equilibria import draw_equilibrium_branch

if TYPE_CHECKING:
    from ..friction import FrictionLaw
    from ..studies.characteristics import FrictionCharacteristics
    from ..studies.friction_study import StudyResult

COLORS = ("k", "tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple")


def draw_friction_curves(ax: Any, laws: dict[str, FrictionLaw], *, omega_max: float = 8.0,
                         both_sides: bool = False,
                         marks: dict[str, FrictionCharacteristics] | None = None) -> None:
    """Slip torque against speed for each law; the static interval as a vertical bar at 0;
    for the laws in ``marks`` (computed by :func:`stickslip.studies.characteristics`), the
    minimum and the point of steepest negative slope marked."""
    marks = marks or {}
    for (name, law), color in zip(laws.items(), COLORS * 4, strict=False):
        w = np.linspace(1e-6, omega_max, 800)
        ax.plot(w, law.branch_torque(w, 1), color=color, lw=1.4, label=name)
        if both_sides:
            ax.plot(-w, law.branch_torque(-w, -1), color=color, lw=1.4)
        lo, hi = law.static_interval()
        ax.plot([0, 0], [lo if both_sides else 0.0, hi], color=color, lw=3, alpha=0.6)
        c = marks.get(name)
        if c is not None:
            if 0 < c.minimum_omega <= omega_max:
                ax.plot(c.minimum_omega, c.minimum_torque, "o", color=color, mfc="white")
            if c.max_negative_slope < 0 and c.max_negative_slope_omega <= omega_max:
                ax.plot(c.max_negative_slope_omega,
                        float(law.branch_torque(c.max_negative_slope_omega, 1)), "v",
                        color=color)
    ax.set_xlim(-omega_max * 1.02 if both_sides else -0.02 * omega_max, omega_max * 1.02)
    ax.set_xlabel(r"$\omega$ [rad/s]")
    ax.set_ylabel("friction torque [N m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def plot_disc_friction(upper: FrictionLaw, lower: FrictionLaw,
                       lower_marks: FrictionCharacteristics | None = None,
                       path: str | Path | None = None) -> Any:
    """The paper's Figure 5: (a) the upper disc's law, (b) the lower disc's law with its
    minimum and steepest negative slope marked (if ``lower_marks`` is given)."""
    fig, (ax_u, ax_l) = new_figure(1, 2, figsize=(11, 4))
    draw_friction_curves(ax_u, {"upper disc T_fu": upper}, omega_max=3.0, both_sides=True)
    name = "lower disc T_fl"
    draw_friction_curves(ax_l, {name: lower}, omega_max=8.0, both_sides=True,
                         marks={name: lower_marks} if lower_marks is not None else None)
    ax_u.set_title("(a) upper disc friction", fontsize=10)
    ax_l.set_title("(b) lower disc friction (o minimum, v steepest negative slope)",
                   fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_study(result: StudyResult, path: str | Path | None = None) -> Any:
    """(a) the family of curves, (b) the members' diagrams overlaid (max/min omega_l of the
    cycles, stable solid, unstable dashed; equilibria thin); for the low-velocity study also
    (c) a zoom on small u, where the curves differ."""
    low = result.study == "low-velocity"
    fig, axes = new_figure(1, 3 if low else 2, figsize=(20 if low else 14, 4.8))
    laws = {m.name: m.law for m in result.members}
    marks = {m.name: c for m, c in zip(result.members, result.characteristics, strict=True)}
    top = 0.6 if low else max(max(c.minimum_omega for c in result.characteristics) * 2.0, 4.0)
    draw_friction_curves(axes[0], laws, omega_max=top, marks=marks)
    axes[0].set_title(f"(a) friction curves: {result.study} study", fontsize=10)
    _draw_diagrams(axes[1], result)
    axes[1].set_title("(b) bifurcation diagrams (stable solid, unstable dashed)", fontsize=10)
    if low:
        _draw_diagrams(axes[2], result)
        u_s = result.diagrams[0].equilibria.sticking_threshold_u
        axes[2].set_xlim(u_s - 0.01, u_s + 0.12)
        axes[2].set_ylim(-0.05, 1.5)
        axes[2].set_title("(c) small input voltages", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def _draw_diagrams(ax: Any, result: StudyResult) -> None:
    """The members' diagrams overlaid, one colour each."""
    for (m, d), color in zip(zip(result.members, result.diagrams, strict=True), COLORS * 4,
                             strict=False):
        draw_equilibrium_branch(ax, d.equilibria, color=color, label=None, lw=0.6,
                                set_lw=2.5, alpha=0.6)
        for branch in d.cycles:
            draw_cycle_branch(ax, branch, color=color, lw=1.2)
        ax.plot([], [], color=color, label=m.name)
        for sp in d.special_points:
            ax.plot(sp.value, sp.omega, "o", ms=4, color=color, mfc="white")
    ax.set_xlabel("input voltage u [V]")
    ax.set_ylabel(r"$\omega_l$ [rad/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
