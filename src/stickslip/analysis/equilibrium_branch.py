"""The branch of equilibria over a range of input voltages, with its special points.

The branch consists of the equilibrium set (both discs at rest; between the sticking
thresholds) and the curves of isolated equilibria on either side. The isolated equilibria are
parametrised by their velocity omega, since u(omega) = F(omega)/k_m is explicit
(:func:`~stickslip.analysis.equilibria.balance_torque`); this follows folds of a non-monotone
friction curve without any continuation. Samples are spread uniformly in arclength of the
(u, omega) curve normalised to the plotted ranges; the special points (sticking threshold,
Hopf points, folds) are located by root finding to about 1e-14 in omega and inserted exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._result import ResultBase
from .._validate import finite_number, short_repr
from ..errors import InputError
from ..paths import ParameterPath
from ..rig import Rig
from ..system import SystemLike, as_rig, input_name, public_system, system_dict
from ..vocabulary import PointKind
from .chain import Chain
from .equilibria import (
    Equilibrium,
    equilibrium_set,
    equilibrium_velocities,
    isolated_equilibrium,
    sticking_thresholds,
    velocity_grid,
)
from .hopf import HopfPoint, fold_velocities, hopf_point, hopf_velocities
from .special_points import SpecialPoint

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True, eq=False)
class EquilibriumBranch(ResultBase):
    """A branch of equilibria along one parameter and its special points.

    The one result of both ways of computing equilibria: sampled explicitly in u
    (:func:`equilibrium_branch`, the set and the isolated points) or continued in any parameter
    path (:func:`~stickslip.analysis.equilibrium_continuation.continue_equilibria`, isolated
    points only).

    Attributes
    ----------
    rig : Rig
        The system (:attr:`params` as the user gave it).
    u_min, u_max : float
        The range of the parameter.
    values, omega, alpha : arrays (n,)
        Parameter value (the voltage [V] for ``parameter == "u"``; ``u`` is its alias),
        velocity [rad/s] (0 on the set) and twist [rad] (NaN on the set).
    alpha_min, alpha_max : arrays (n,)
        Bounds of the twist interval on the set [rad] (equal to alpha on isolated points).
    is_set : bool array (n,)
        True on the equilibrium set.
    eigenvalues : complex array (n, 3)
        Of the linearisation at isolated points (NaN on the set), decreasing real part.
    stable : bool array (n,)
        Local stability (the attracting equilibrium set counts as stable).
    hopf : tuple of HopfPoint
    special_points : tuple of SpecialPoint
        Sticking threshold(s), Hopf points and folds within the range, sorted by value.
    sticking_thresholds : (float, float)
        ``(u_neg, u_pos)`` [V] between which the equilibrium set exists (NaN for a branch
        continued in another parameter).
    unstable_omega_intervals, unstable_u_intervals : tuple of (float, float)
        Where isolated equilibria are unstable (within the range), as omega [rad/s] and
        parameter intervals.
    parameter : str
        The parameter path of ``values``.
    equilibria : tuple of Equilibrium
        The equilibrium records of a continued branch (empty for the sampled one).
    end : str
        Why a continued branch ended in each direction ("" for the sampled one).
    """

    rig: Rig
    u_min: float
    u_max: float
    values: NDArray[np.float64]
    omega: NDArray[np.float64]
    alpha: NDArray[np.float64]
    alpha_min: NDArray[np.float64]
    alpha_max: NDArray[np.float64]
    is_set: NDArray[np.bool_]
    eigenvalues: NDArray[np.complex128]
    stable: NDArray[np.bool_]
    hopf: tuple[HopfPoint, ...]
    special_points: tuple[SpecialPoint, ...]
    sticking_thresholds: tuple[float, float]
    unstable_omega_intervals: tuple[tuple[float, float], ...]
    unstable_u_intervals: tuple[tuple[float, float], ...]
    parameter: str = "u"
    equilibria: tuple[Equilibrium, ...] = ()
    end: str = ""

    @property
    def params(self) -> Any:
        """The system as given: :class:`~stickslip.Parameters` or the rig."""
        return public_system(self.rig)

    @property
    def u(self) -> NDArray[np.float64]:
        """Alias of :attr:`values` (the voltage for a branch in u)."""
        return self.values

    @property
    def sticking_threshold_u(self) -> float:
        """The positive sticking threshold u_s [V] (the paper's point A)."""
        return self.sticking_thresholds[1]

    @property
    def unstable_omega_interval(self) -> tuple[float, float] | None:
        """The first interval of positive velocities with unstable equilibria, or None."""
        positive = [iv for iv in self.unstable_omega_intervals if iv[0] >= 0.0]
        return positive[0] if positive else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (see the CLI ``stickslip equilibria --json``)."""
        interval = self.unstable_omega_interval
        rows = []
        for i in range(self.u.size):
            rows.append({
                "u": self.u[i], "omega": self.omega[i], "alpha": self.alpha[i],
                "alpha_min": self.alpha_min[i], "alpha_max": self.alpha_max[i],
                "kind": "set" if self.is_set[i] else "point", "stable": self.stable[i],
                "eigenvalues": [[ev.real, ev.imag] for ev in self.eigenvalues[i]],
            })
        return {
            "u_range": [self.u_min, self.u_max],
            "sticking_threshold_u": self.sticking_threshold_u,
            "sticking_threshold_u_negative": self.sticking_thresholds[0],
            "unstable_omega_interval": list(interval) if interval else None,
            "unstable_omega_intervals": [list(iv) for iv in self.unstable_omega_intervals],
            "unstable_u_intervals": [list(iv) for iv in self.unstable_u_intervals],
            "hopf": [h.to_dict() for h in self.hopf],
            "special_points": [sp.to_dict() for sp in self.special_points],
            "branch": rows,
            "parameters": system_dict(self.rig),
            "kind": "equilibrium", "parameter": self.parameter, "end": self.end,
            "points": [{self.parameter: p, "omega": w, "alpha": a, "stable": s}
                       for p, w, a, s in zip(self.values, self.omega, self.alpha, self.stable,
                                             strict=True)],
        }

    def to_dataframe(self) -> pd.DataFrame:
        """One row per sample (u, omega, alpha, alpha_min, alpha_max, kind, stable, eig)."""
        import pandas as pd

        return pd.DataFrame({
            "u": self.u, "omega": self.omega, "alpha": self.alpha,
            "alpha_min": self.alpha_min, "alpha_max": self.alpha_max,
            "kind": np.where(self.is_set, "set", "point"), "stable": self.stable,
            "max_real_eigenvalue": self.eigenvalues[:, 0].real,
        })

    def plot(self, path: str | Path | None = None) -> Any:
        """Branch in the (u, omega_l) plane, stable solid, unstable dashed, points labelled."""
        from ..plots.equilibria import plot_equilibrium_branch

        return plot_equilibrium_branch(self, path)

    def summary(self) -> str:
        """A readable table of the special points."""
        path = ParameterPath(self.parameter)
        name = path.name
        if path.is_input:
            name = input_name(self.rig)
        unit = path.unit(self.rig)
        lines = [f"equilibria for {name} in [{self.u_min:g}, {self.u_max:g}] {unit} "
                 f"({self.values.size} samples)"]
        if path.is_input:
            lines.append(f"  equilibrium set for {name} in "
                         f"[{self.sticking_thresholds[0]:.10g}, "
                         f"{self.sticking_thresholds[1]:.10g}] {unit} (sticking threshold "
                         f"u_s = {self.sticking_threshold_u:.10g} {unit})")
        if self.end:
            lines.append(f"  continued until: {self.end}")
        if self.unstable_omega_intervals:
            for (w0, w1), (u0, u1) in zip(self.unstable_omega_intervals,
                                          self.unstable_u_intervals, strict=True):
                lines.append(f"  unstable equilibria for omega in [{w0:.6g}, {w1:.6g}] rad/s, "
                             f"{name} in [{u0:.6g}, {u1:.6g}] {unit}")
        elif not self.end:
            lines.append("  all isolated equilibria in range are stable")
        lines.append("  special points:")
        head = f"{name} [{unit}]"
        lines.append(f"    {'label':<6}{'kind':<20}{head:>16}{'omega_l [rad/s]':>18}  details")
        for sp in self.special_points:
            extra = ""
            if sp.kind == PointKind.HOPF:
                extra = (f"{sp.info['criticality']}, frequency {sp.info['frequency']:.6g} rad/s,"
                         f" l1 = {sp.info['lyapunov_coefficient']:.4g}")
            lines.append(f"    {sp.label:<6}{sp.kind:<20}{sp.value:>16.10g}{sp.omega:>18.10g}  "
                         f"{extra}")
        return "\n".join(lines)


def equilibrium_branch(params: SystemLike, u_min: float = 0.0, u_max: float = 5.0, *,
                       n_points: int = 400) -> EquilibriumBranch:
    """Equilibria for inputs u in [u_min, u_max] (voltage [V] on the reference set-up),
    sampled with about ``n_points`` points.

    Raises
    ------
    InputError
        For a non-finite or empty range, or too few points.
    """
    u_min, u_max = finite_number("u_min", u_min), finite_number("u_max", u_max)
    if not (math.isfinite(u_min) and math.isfinite(u_max) and u_min < u_max):
        raise InputError(f"u range [{u_min!r}, {u_max!r}] V must be finite with u_min < u_max")
    if not (isinstance(n_points, int) and 10 <= n_points <= 10_000_000):
        raise InputError(f"n_points = {short_repr(n_points)} must be an integer in "
                         "[10, 1e7]")
    rig = as_rig(params)
    chain = Chain.of(rig)
    u_neg, u_pos = sticking_thresholds(rig)
    rows: list[dict[str, Any]] = []
    special: list[SpecialPoint] = []
    hopf_all: list[HopfPoint] = []
    unstable_w: list[tuple[float, float]] = []
    unstable_u: list[tuple[float, float]] = []

    n_set = max(2, n_points // 10)
    set_lo, set_hi = max(u_min, u_neg), min(u_max, u_pos)
    if set_lo <= set_hi:
        for u in np.linspace(set_lo, set_hi, n_set):
            eq_set = equilibrium_set(rig, float(u))
            if eq_set is not None:
                rows.append(_set_row(chain, float(u), eq_set.alpha_min, eq_set.alpha_max))
    for u_s, label in ((u_pos, "A"), (u_neg, "A-")):
        if u_min <= u_s <= u_max:
            eq_set = equilibrium_set(rig, u_s)
            alpha = eq_set.alpha_min if eq_set is not None else math.nan
            special.append(SpecialPoint("sticking_threshold", u_s, 0.0, label,
                                        "set -> isolated equilibria" if u_s > 0 else
                                        "isolated equilibria -> set", {"alpha": alpha}))

    for side in (1, -1):
        piece = _slip_piece(chain, side, u_min, u_max, n_points)
        if piece is None:
            continue
        piece_rows, piece_special, piece_hopf, w_intervals, u_intervals = piece
        rows += piece_rows
        special += piece_special
        hopf_all += piece_hopf
        unstable_w += w_intervals
        unstable_u += u_intervals

    rows.sort(key=lambda r: (r["omega"], r["u"]))
    special.sort(key=lambda sp: sp.value)
    if not rows:
        raise InputError(f"no equilibria for u in [{u_min:g}, {u_max:g}] V")
    eig = np.array([r["eig"] for r in rows])
    return EquilibriumBranch(
        rig=rig, u_min=u_min, u_max=u_max,
        values=np.array([r["u"] for r in rows]), omega=np.array([r["omega"] for r in rows]),
        alpha=np.array([r["alpha"] for r in rows]),
        alpha_min=np.array([r["alpha_min"] for r in rows]),
        alpha_max=np.array([r["alpha_max"] for r in rows]),
        is_set=np.array([r["is_set"] for r in rows]), eigenvalues=eig,
        stable=np.array([r["stable"] for r in rows]),
        hopf=tuple(sorted(hopf_all, key=lambda h: h.u)), special_points=tuple(special),
        sticking_thresholds=(u_neg, u_pos),
        unstable_omega_intervals=tuple(sorted(unstable_w)),
        unstable_u_intervals=tuple(sorted(unstable_u)),
    )


def _set_row(chain: Chain, u: float, alpha_min: float, alpha_max: float) -> dict[str, Any]:
    return {"u": u, "omega": 0.0, "alpha": math.nan, "alpha_min": alpha_min,
            "alpha_max": alpha_max, "is_set": True, "stable": True,
            "eig": np.full(chain.free.size, np.nan, dtype=complex)}


def _point_row(chain: Chain, omega: float) -> dict[str, Any]:
    u = chain.input_at(omega)
    eq = isolated_equilibrium(chain.rig, u, omega)
    return {"u": u, "omega": omega, "alpha": eq.alpha, "alpha_min": eq.alpha,
            "alpha_max": eq.alpha, "is_set": False, "stable": eq.stable, "eig": eq.eigenvalues}


def _slip_piece(chain: Chain, side: int, u_min: float, u_max: float, n_points: int
                ) -> tuple[list[dict[str, Any]], list[SpecialPoint], list[HopfPoint],
                           list[tuple[float, float]], list[tuple[float, float]]] | None:
    """Isolated equilibria with sign(omega) = side inside the u range (None if there are none)."""
    rig = chain.rig
    u_end = u_max if side > 0 else u_min
    if side * u_end <= 0.0:
        return None
    onset = side * chain.input_at(side * 1e-12)  # |u| at omega -> 0
    roots_end = equilibrium_velocities(rig, u_end)
    roots_end = [w for w in roots_end if w * side > 0]
    if not roots_end:
        return None
    w_b = max(abs(w) for w in roots_end)
    u_start = u_min if side > 0 else u_max
    if side * u_start <= onset:
        w_a = 1e-9 * max(w_b, 1.0)
    else:
        starts = [abs(w) for w in equilibrium_velocities(rig, u_start) if w * side > 0]
        w_a = min(starts) if starts else 1e-9 * max(w_b, 1.0)

    grid = velocity_grid(rig, w_b, n=8001)
    grid = grid[(grid >= w_a) & (grid <= w_b)]
    grid = np.unique(np.concatenate([[w_a], grid, [w_b]]))
    signed = side * grid

    def in_range(u: float) -> bool:
        return u_min - 1e-12 <= u <= u_max + 1e-12

    u_grid = np.asarray(chain.steady_input(signed), dtype=float)
    # samples uniform in normalised arclength of (u, omega)
    du = np.diff(u_grid) / max(u_max - u_min, 1e-300)
    dw = np.diff(grid) / max(w_b - w_a, 1e-300)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(du, dw))])
    targets = np.linspace(0.0, s[-1], n_points)
    sample_w = np.interp(targets, s, grid)

    hopf_w = [w for w in hopf_velocities(rig, signed) if in_range(chain.input_at(w))]
    fold_w = [w for w in fold_velocities(rig, signed) if in_range(chain.input_at(w))]
    sample_w = np.unique(np.concatenate([sample_w, np.abs(hopf_w), np.abs(fold_w)]))
    rows = [_point_row(chain, side * float(w)) for w in sample_w]
    rows = [r for r in rows if in_range(r["u"])]

    # stability between consecutive stability boundaries (Hopf points and folds)
    bounds = sorted({w_a, w_b, *np.abs(hopf_w), *np.abs(fold_w)})
    w_intervals: list[tuple[float, float]] = []
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        mid = side * 0.5 * (lo + hi)
        if not _point_row(chain, mid)["stable"]:
            if w_intervals and math.isclose(w_intervals[-1][1], lo, rel_tol=0, abs_tol=1e-15):
                w_intervals[-1] = (w_intervals[-1][0], hi)
            else:
                w_intervals.append((lo, hi))
    signed_w = [tuple(sorted((side * lo, side * hi))) for lo, hi in w_intervals]
    u_intervals = [tuple(sorted((chain.input_at(a), chain.input_at(b)))) for a, b in signed_w]

    hopf = [hopf_point(rig, w) for w in hopf_w]
    special: list[SpecialPoint] = []
    letters = iter("BC") if side > 0 and len(hopf) <= 2 else iter(())
    for k, h in enumerate(sorted(hopf, key=lambda h: h.u)):
        label = next(letters, f"H{k + 1}") + ("" if side > 0 else "-")
        special.append(SpecialPoint("hopf", h.u, h.omega, label,
                                    _stability_change(chain, h.omega), h.to_dict()))
    for k, w in enumerate(fold_w):
        alpha = float(chain.twists(w)[0]) if chain.n > 1 else math.nan
        special.append(SpecialPoint("fold", chain.input_at(w), w,
                                    f"F{k + 1}" + ("" if side > 0 else "-"),
                                    _stability_change(chain, w), {"alpha": alpha}))
    return rows, special, hopf, signed_w, u_intervals  # type: ignore[return-value]


def _stability_change(chain: Chain, omega: float) -> str:
    """``"stable -> unstable"`` or the reverse, in the direction of increasing u."""
    eps = 1e-6 * max(abs(omega), 1e-3)
    before, after = _point_row(chain, omega - eps), _point_row(chain, omega + eps)
    if before["u"] > after["u"]:
        before, after = after, before
    words = {True: "stable", False: "unstable"}
    return f"{words[before['stable']]} -> {words[after['stable']]}"
