"""Equilibria of the set-valued drill-string model and their local stability.

Two kinds of equilibria exist (Mihajlovic et al., section 4; Mihajlovic, PhD thesis 2005):

* the **equilibrium set**: both discs at rest, the twist alpha anywhere in the interval where
  both static frictions hold: ``k_m u + k_theta alpha`` in the upper static interval and
  ``-k_theta alpha`` in the lower one. It is non-empty for u between the two *sticking
  thresholds* ``-(|T_lo,u| + |T_lo,l|)/k_m`` and ``(T_hi,u + T_hi,l)/k_m`` and condenses to a
  point (the paper's point A) at the positive threshold;
* **isolated equilibria** with both discs turning at the same speed omega_u = omega_l = omega
  != 0 and alpha = -T_fl(omega)/k_theta, where ``k_m u = T_fu(omega) + T_fl(omega)``. The
  friction curve need not be monotone, so all roots are found (bracketed on a dense grid, then
  Brent's method to rounding).

Isolated equilibria lie in the smooth part of the phase space (both discs slipping), so their
local stability follows from the eigenvalues of the linearisation. The characteristic
polynomial is ``lambda^3 + a2 lambda^2 + a1 lambda + a0`` with (c_u, c_l the friction slopes
dT_f/domega at the equilibrium)::

    a2 = c_u/J_u + c_l/J_l,  a1 = c_u c_l/(J_u J_l) + k_theta/J_u + k_theta/J_l,
    a0 = k_theta (c_u + c_l)/(J_u J_l)

and Routh-Hurwitz (a2 > 0, a0 > 0, a2 a1 > a0) gives, for c_u > 0, the paper's condition
(5)-(6): stable iff ``c_l > delta`` with::

    delta = (-(J_l c_u^2 + k_theta J_u^2)
             + sqrt((J_l c_u^2 + k_theta J_u^2)^2 - 4 c_u^2 k_theta J_u J_l^2)) / (2 c_u J_u)

(a2 a1 - a0 is a quadratic in c_l with positive leading coefficient c_u/J_u; delta is its
larger root, or, where a2 > 0 and a0 > 0 bind harder or the quadratic has no real root, the
bound -c_u min(1, J_l/J_u) from those conditions).
Units: u [V], omega [rad/s], alpha [rad], slopes and delta [N m s/rad].

Every function here takes a :class:`~stickslip.rig.Rig` (:func:`equilibria`, the public
one, also the reference set-up's :class:`~stickslip.Parameters`, converted by
:func:`stickslip.system.as_rig`); the chain (:mod:`stickslip.analysis.chain`) gives the loads,
twists and Jacobian, of which the formulas above are the two-disc case. The Routh-Hurwitz
closed forms are methods of the chain's structure (:attr:`Chain.is_cubic`: two inertias, an
undamped spring, a torque or voltage drive): they give each equilibrium's ``threshold`` and
``closed_form_stable`` beside the eigenvalue verdict; other rigs have the eigenvalues only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from .._result import ResultBase
from .._validate import finite_number
from ..errors import InputError
from ..model import jacobian
from ..rig import Rig
from ..system import SystemLike, as_rig
from .chain import Chain

__all__ = ["jacobian"]  # the model Jacobian, re-exported here for compatibility

if TYPE_CHECKING:
    import pandas as pd

#: velocities above this [rad/s] are not searched for equilibria
OMEGA_SEARCH_LIMIT = 1e7


@dataclass(frozen=True)
class EquilibriumSet:
    """All inertias at rest, held by static friction: the first spring's twist anywhere in
    ``[alpha_min, alpha_max]`` [rad] (the reference set-up's alpha); ``twist_intervals`` the
    interval of every spring's twist over the set."""

    u: float
    alpha_min: float
    alpha_max: float
    twist_intervals: tuple[tuple[float, float], ...] = ()

    @property
    def width(self) -> float:
        """Length of the twist interval [rad]; zero at the sticking threshold (point A)."""
        return self.alpha_max - self.alpha_min

    def contains(self, alpha: float) -> bool:
        return self.alpha_min <= alpha <= self.alpha_max


@dataclass(frozen=True)
class Equilibrium:
    """An isolated equilibrium: every inertia at the common speed omega (omega_u = omega_l on
    the reference set-up, alpha = -T_fl(omega)/k_theta).

    Attributes
    ----------
    u : float
        Input (voltage [V] on the reference set-up).
    omega : float
        Common velocity [rad/s].
    alpha : float
        Twist of the first spring [rad].
    eigenvalues : complex array
        Of the linearisation, sorted by decreasing real part [1/s].
    stable : bool
        All eigenvalues in the open left half plane.
    slope_upper, slope_lower : float
        Load slopes of the top and the monitored (lowest friction) inertia at omega
        [N m s/rad] (dT_fu/domega, dT_fl/domega on the reference set-up).
    threshold : float
        The paper's delta (6) [N m s/rad]; NaN where the closed form does not apply
        (slope_upper <= 0, or a chain other than two inertias, an undamped spring and a
        torque or voltage drive, :attr:`~stickslip.analysis.chain.Chain.is_cubic`).
    closed_form_stable : bool
        Routh-Hurwitz: a2 > 0, a0 > 0, a2 a1 > a0 (the eigenvalue verdict on other chains).
    state : array (2N - 1,)
        Twists and speeds of the equilibrium.
    """

    u: float
    omega: float
    alpha: float
    eigenvalues: NDArray[np.complex128] = field(repr=False)
    stable: bool
    slope_upper: float
    slope_lower: float
    threshold: float
    closed_form_stable: bool
    state: NDArray[np.float64] | None = field(default=None, repr=False)

    @property
    def x(self) -> NDArray[np.float64]:
        """State (twists, speeds): ``(alpha, omega_u, omega_l)`` on the reference set-up."""
        if self.state is not None:
            return self.state
        return np.array([self.alpha, self.omega, self.omega])


@dataclass(frozen=True)
class Equilibria(ResultBase):
    """All equilibria at one input voltage ``u`` [V]: the set (or None) and isolated points."""

    u: float
    set: EquilibriumSet | None
    points: tuple[Equilibrium, ...]

    def to_dataframe(self) -> pd.DataFrame:
        """One row per equilibrium (the set as a row with kind ``"set"`` and omega = 0)."""
        import pandas as pd

        rows: list[dict[str, Any]] = []
        if self.set is not None:
            rows.append({"u": self.u, "kind": "set", "omega": 0.0, "alpha": math.nan,
                         "alpha_min": self.set.alpha_min, "alpha_max": self.set.alpha_max,
                         "stable": True})
        for eq in self.points:
            rows.append({"u": self.u, "kind": "point", "omega": eq.omega, "alpha": eq.alpha,
                         "alpha_min": eq.alpha, "alpha_max": eq.alpha, "stable": eq.stable,
                         "slope_lower": eq.slope_lower, "threshold": eq.threshold,
                         "max_real_eigenvalue": float(eq.eigenvalues[0].real)})
        return pd.DataFrame(rows)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``u``, ``set`` (twist bounds or null) and ``points`` (omega, alpha,
        stability, eigenvalues as [re, im])."""
        eq_set = None if self.set is None else {"alpha_min": self.set.alpha_min,
                                                "alpha_max": self.set.alpha_max}
        return {"u": self.u, "set": eq_set,
                "points": [{"omega": e.omega, "alpha": e.alpha, "stable": e.stable,
                            "closed_form_stable": e.closed_form_stable,
                            "slope_upper": e.slope_upper, "slope_lower": e.slope_lower,
                            "threshold": e.threshold,
                            "eigenvalues": [[ev.real, ev.imag] for ev in e.eigenvalues]}
                           for e in self.points]}

    def summary(self) -> str:
        lines = [f"equilibria at u = {self.u:g} V"]
        if self.set is not None:
            lines.append(f"  equilibrium set: both discs at rest for alpha in "
                         f"[{self.set.alpha_min:.6g}, {self.set.alpha_max:.6g}] rad")
        for e in self.points:
            lines.append(f"  omega = {e.omega:.8g} rad/s, alpha = {e.alpha:.6g} rad, "
                         f"{'stable' if e.stable else 'unstable'} (max Re lambda = "
                         f"{e.eigenvalues[0].real:.4g} 1/s)")
        if self.set is None and not self.points:
            lines.append("  none")
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None) -> Any:
        """Eigenvalues of every isolated equilibrium in the complex plane."""
        from ..plots.equilibria import plot_equilibria

        return plot_equilibria(self, path)


# -- the equilibrium set --------------------------------------------------------------------
def sticking_thresholds(rig: Rig) -> tuple[float, float]:
    """The inputs ``(u_neg, u_pos)`` between which the equilibrium set exists.

    ``u_pos = (T_hi,u + T_hi,l) / k_m`` is the paper's u_s (point A for u > 0); on a rig the
    sum of all scaled static limits over the drive gain.
    """
    return Chain.of(rig).sticking_thresholds()


def equilibrium_set(rig: Rig, u: float) -> EquilibriumSet | None:
    """The set of twists [rad] at which every inertia stays at rest at input u, or None."""
    intervals = Chain.of(rig).rest_twists(float(u))
    if intervals is None or any(lo > hi for lo, hi in intervals):
        return None
    alpha_min, alpha_max = intervals[0] if intervals else (math.nan, math.nan)
    return EquilibriumSet(float(u), float(alpha_min), float(alpha_max),
                          tuple((float(lo), float(hi)) for lo, hi in intervals))


# -- isolated equilibria --------------------------------------------------------------------
def balance_torque(rig: Rig, omega: Any) -> NDArray[np.float64]:
    """F(omega) = T_fu(omega) + T_fl(omega) [N m] (on a rig the sum of all loads): the drive
    torque that an isolated equilibrium at velocity omega != 0 [rad/s] needs."""
    return Chain.of(rig).balance(omega)


def balance_slope(rig: Rig, omega: Any) -> NDArray[np.float64]:
    """dF/domega [N m s/rad] (zero at a fold of the equilibrium branch)."""
    return Chain.of(rig).balance_slope(omega)


def velocity_grid(rig: Rig, omega_max: float, n: int = 4001
                  ) -> NDArray[np.float64]:
    """Positive velocities [rad/s] for bracketing roots: logarithmic near zero (where the
    Stribeck curve varies on the scale of its Stribeck velocity), linear beyond."""
    log_part = np.geomspace(1e-9, max(omega_max, 1e-6), n // 2)
    lin_part = np.linspace(0.0, omega_max, n - n // 2)[1:]
    return np.unique(np.concatenate([log_part, lin_part]))


def velocity_limit(rig: Rig, torque: float) -> float:
    """A velocity [rad/s] beyond which |F| exceeds ``torque`` (grows by doubling); inf if the
    friction cannot balance the torque at any speed (no viscous friction)."""
    chain = Chain.of(rig)
    omega = 10.0
    while omega < OMEGA_SEARCH_LIMIT:
        if chain.balance(omega) > torque and -chain.balance(-omega) > torque:
            return omega
        omega *= 2.0
    return math.inf


def _controlled_velocities(chain: Chain, u: float) -> list[float]:
    """The speeds [rad/s] of a controlled drive's equilibria at set-point u: the roots of
    u(omega) = u (omega = u for a controller with integral action), on both sides of 0."""
    if u == 0.0:
        return []
    limit = max(10.0, 4.0 * abs(u))
    roots: list[float] = []
    for side in (1.0, -1.0):
        grid = side * velocity_grid(chain.rig, limit)
        values = np.asarray(chain.steady_input(grid)) - u
        for i in np.flatnonzero(values[:-1] * values[1:] <= 0.0):
            a, b = grid[i], grid[i + 1]
            if values[i] == 0.0:
                roots.append(float(a))
            elif values[i + 1] != 0.0:
                roots.append(brentq(lambda w: float(chain.steady_input(w)) - u, a, b,
                                    xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=200))
    return sorted(set(roots))


def equilibrium_velocities(rig: Rig, u: float) -> list[float]:
    """All velocities omega != 0 [rad/s] of isolated equilibria at input u, sorted.

    Raises
    ------
    InputError
        If u is not finite.
    """
    u = float(u)
    if not math.isfinite(u):
        raise InputError(f"u = {u!r} must be finite")
    chain = Chain.of(rig)
    if chain.kinematic:
        return [u] if u != 0.0 else []
    if chain.controlled:
        return _controlled_velocities(chain, u)
    torque = chain.gain * u
    if torque == 0.0:
        return []
    side = 1.0 if torque > 0 else -1.0
    omega_max = velocity_limit(rig, abs(torque))
    if not math.isfinite(omega_max):
        omega_max = OMEGA_SEARCH_LIMIT
    grid = velocity_grid(rig, omega_max)

    def gap(w: float) -> float:
        return float(side * chain.balance(side * w) - abs(torque))

    values = side * chain.balance(side * grid) - abs(torque)
    roots: list[float] = []
    for i in np.flatnonzero(values[:-1] * values[1:] <= 0.0):
        a, b = grid[i], grid[i + 1]
        if values[i] == 0.0:
            roots.append(a)
        elif values[i + 1] != 0.0:
            roots.append(brentq(gap, a, b, xtol=1e-300, rtol=4 * np.finfo(float).eps,
                                maxiter=200))
    roots = sorted(set(roots))
    return [side * r for r in (roots if side > 0 else roots[::-1])]


def isolated_equilibrium(rig: Rig, u: float, omega: float) -> Equilibrium:
    """The isolated equilibrium at velocity omega [rad/s] (assumed to solve the balance at
    u)."""
    chain = Chain.of(rig)
    x = chain.state(float(omega))
    slopes = chain.load_slopes(float(omega))
    slope_upper = float(slopes[0])
    slope_lower = float(slopes[chain.monitored])
    eig = np.asarray(np.linalg.eigvals(chain.jacobian(x, u)), dtype=complex)
    eig = eig[np.argsort(-eig.real, kind="stable")]
    stable = bool(np.all(eig.real < 0.0))
    if chain.is_cubic:
        threshold = chain.stability_threshold(slope_upper)
        closed_form = chain.routh_hurwitz_stable(slope_upper, slope_lower)
    else:
        threshold, closed_form = math.nan, stable
    return Equilibrium(
        u=float(u), omega=float(omega), alpha=float(x[0]) if chain.n > 1 else math.nan,
        eigenvalues=eig, stable=stable, slope_upper=slope_upper, slope_lower=slope_lower,
        threshold=threshold, closed_form_stable=closed_form, state=x)


def equilibria(system: SystemLike, u: float) -> Equilibria:
    """All equilibria at input u (voltage [V] on the reference set-up): the equilibrium set
    and isolated equilibria.

    Examples
    --------
    >>> from stickslip import Parameters, equilibria
    >>> eq = equilibria(Parameters.nominal(), 4.0)
    >>> [round(e.omega, 4) for e in eq.points], eq.points[0].stable
    ([6.9521], True)
    """
    rig = as_rig(system)
    u = finite_number("u", u)
    points = tuple(isolated_equilibrium(rig, u, w) for w in equilibrium_velocities(rig, u))
    return Equilibria(float(u), equilibrium_set(rig, u), points)


def equilibrium_velocity_near(rig: Rig, u: float, omega_guess: float) -> float:
    """The isolated equilibrium velocity at u [V] closest to omega_guess [rad/s] (NaN if
    there is none)."""
    roots = equilibrium_velocities(rig, u)
    if not roots:
        return math.nan
    return min(roots, key=lambda w: abs(w - omega_guess))


def equilibrium_velocity_slope(rig: Rig, omega: float) -> float:
    """d omega_eq / d u = G / F'(omega_eq) (k_m / F' [rad/s per V] on the reference set-up;
    1 for a speed drive) along the equilibrium branch."""
    return 1.0 / Chain.of(rig).input_slope(omega)


#: earlier name of :class:`Equilibria` (kept for one release)
EquilibriumResult = Equilibria
