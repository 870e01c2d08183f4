"""Figures of an identification, drawn from the responses a fit stored: measured vs simulated
response of fitted and validation data, residuals, and the identified friction curves (the
paper's Figure 5 style). Nothing here simulates or filters: every curve is a field of
:class:`~stickslip.identify.response.FitResponse`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._io import make_directory
from ._common import new_figure, save_figure
from .friction import draw_friction_curves

if TYPE_CHECKING:
    from ..identify.fit import FitResult
    from ..identify.response import FitResponse

#: symbols of the fitted quantity per disc (upper, lower)
_SYMBOLS = {"velocities": (r"$\omega_u$", r"$\omega_l$"), "angles": (r"$\theta_u$", r"$\theta_l$")}
_DISC_NAMES = ("upper disc", "lower disc")
_MEASURED = {"color": "0.5", "lw": 1.2}
_SIMULATED = {"color": "tab:red", "lw": 0.8}


def plot_fit(result: FitResult, path: str | Path | None = None, **options: Any) -> Any:
    """One figure of the fit: a column for the fitted data and, if any, one for the validation
    data; rows: the fitted quantity of the upper disc, of the lower disc (measured grey,
    simulated red), and the residuals of both.

    Parameters
    ----------
    result : FitResult
        With its ``responses``.
    path : str or Path, optional
        Save the figure there (.png, .svg or .pdf).
    **options
        ``figsize`` (inches) overrides the default size.

    Returns
    -------
    matplotlib.figure.Figure
    """
    responses = result.responses
    roles = [role for role in ("fit", "validation") if any(r.role == role for r in responses)]
    if not roles:
        raise ValueError("the fit result holds no responses to draw (FitResult.responses is "
                         "empty)")
    figsize = options.get("figsize", (5.5 * len(roles) + 1.5, 8.0))
    fig, axes = new_figure(3, len(roles), sharex="col", squeeze=False, figsize=figsize)
    for col, role in enumerate(roles):
        group = [r for r in responses if r.role == role]
        fit = result.fit_percent if role == "fit" or result.validation is None \
            else result.validation["fit_percent"]
        _draw_role(axes[:, col], group, role, fit)
    fig.suptitle(f"Identification ({result.fit_to}): measured and simulated response",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def _draw_role(axes: Any, group: list[FitResponse], role: str, fit: dict[str, float]
               ) -> None:
    """The three axes of one column: both discs and the residuals of ``group``; ``fit`` is
    the normalised fit per disc [%] of the whole group."""
    quantity, unit = group[0].quantity, group[0].unit
    for response in group:
        tag = f" ({response.name})" if len(group) > 1 else ""
        for j in range(2):
            axes[j].plot(response.t, response.measured[j], label="measured" + tag, **_MEASURED)
            axes[j].plot(response.t, response.simulated[j], label="simulated, fitted model",
                         **_SIMULATED)
        for j, name in enumerate(_DISC_NAMES):
            axes[2].plot(response.t, response.residuals[j], lw=0.8, label=name + tag)
    percent = ", ".join(f"{disc} {value:.2f} %" for disc, value in fit.items())
    axes[0].set_title(f"{role} data: fit {percent}", fontsize=9)
    for j, symbol in enumerate(_SYMBOLS[quantity]):
        axes[j].set_ylabel(f"{symbol} [{unit}]")
    axes[2].set_ylabel(f"residual [{unit}]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)


def save_fit_figures(result: FitResult, directory: Path) -> list[Path]:
    """Write ``response.png``, ``residuals.png`` and ``friction.png`` into ``directory``.

    ``response.png``: measured and simulated angles theta_u, theta_l [rad] and speeds
    omega_u, omega_l [rad/s] of the fitted data; ``residuals.png``: the angle residuals
    [rad]; ``friction.png``: the fitted friction curves of both discs (the lower one with its
    minimum and steepest negative slope from ``result.friction_characteristics``). Returns
    the files.
    """
    make_directory(directory)
    data = [r for r in result.responses if r.role == "fit"]
    files = []
    fig, axes = new_figure(4, 1, sharex=True, figsize=(9, 9))
    fig_r, axes_r = new_figure(2, 1, sharex=True, figsize=(9, 5))
    for response in data:
        tag = f" ({response.name})" if len(data) > 1 else ""
        panels = ((axes[0], response.angles_measured[0], response.angles_simulated[0],
                   r"$\theta_u$ [rad]"),
                  (axes[1], response.angles_measured[1], response.angles_simulated[1],
                   r"$\theta_l$ [rad]"),
                  (axes[2], response.speeds_measured[0], response.speeds_simulated[0],
                   r"$\omega_u$ [rad/s]"),
                  (axes[3], response.speeds_measured[1], response.speeds_simulated[1],
                   r"$\omega_l$ [rad/s]"))
        for ax, meas, sim, name in panels:
            ax.plot(response.t, meas, label="measured" + tag, **_MEASURED)
            ax.plot(response.t, sim, label="simulated, fitted model", **_SIMULATED)
            ax.set_ylabel(name)
            ax.grid(alpha=0.3)
        axes_r[0].plot(response.t, response.angle_residuals[0], lw=0.8)
        axes_r[1].plot(response.t, response.angle_residuals[1], lw=0.8)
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
    params = result.params
    upper_law = getattr(params, "upper_friction", None)
    lower_law = getattr(params, "lower_friction", None)
    if upper_law is None or lower_law is None:  # save_figures converts or refuses rigs
        raise TypeError("the friction figure draws the reference set-up's two laws")
    draw_friction_curves(ax_u, {"upper disc (fitted)": upper_law()}, omega_max=3.0,
                         both_sides=True)
    lower = "lower disc (fitted)"
    marks = result.friction_characteristics.get("lower")
    draw_friction_curves(ax_l, {lower: lower_law()}, omega_max=8.0,
                         both_sides=True, marks={lower: marks} if marks is not None else None)
    ax_u.set_title("upper disc friction", fontsize=10)
    ax_l.set_title("lower disc friction", fontsize=10)
    fig_f.tight_layout()
    files.append(directory / "friction.png")
    save_figure(fig_f, files[-1])
    return files
