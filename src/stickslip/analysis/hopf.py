"""Hopf points of the isolated equilibria and their first Lyapunov coefficient.

Along the branch of isolated equilibria (parametrised by their velocity omega), stability
changes where the Routh-Hurwitz margin ``m(omega) = a2 a1 - a0`` changes sign while a0 > 0
and a1 > 0: a pair of eigenvalues crosses the imaginary axis at ``+/- i sqrt(a1)`` (at m = 0
the characteristic polynomial factors as (lambda + a2)(lambda^2 + a1)). Where ``a0`` changes
sign a real eigenvalue crosses zero instead: a fold of the equilibrium branch (dF/domega = 0).

Near an isolated equilibrium both discs slip, so the vector field is smooth and the Hopf point
is classified by the first Lyapunov coefficient of its normal form (Kuznetsov, *Elements of
Applied Bifurcation Theory*, 3rd ed., eq. (3.20)):

    l1 = Re[<p, C(q,q,q*)> - 2 <p, B(q, A^-1 B(q,q*))> + <p, B(q*, (2 i w0 - A)^-1 B(q,q))>]
         / (2 w0)

with A q = i w0 q, A^T p = -i w0 p, <p, q> = conj(p) . q = 1. The model's only nonlinearity
is friction, so ``B(x, y) = (0, -T_fu'' x_1 y_1 / J_u, -T_fl'' x_2 y_2 / J_l)`` and ``C`` likewise
with third derivatives (states ordered alpha, omega_u, omega_l); on any rig B and C act on the
speed of every friction element alike, and the Hopf test function is the real part of the
critical eigenvalue pair (:mod:`stickslip.analysis.chain`). l1 < 0: supercritical (stable
cycles are born); l1 > 0: subcritical (unstable cycles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..rig import Rig
from .chain import Chain


@dataclass(frozen=True)
class HopfPoint:
    """A Hopf bifurcation of the isolated equilibria.

    Attributes
    ----------
    u : float
        Input voltage [V].
    omega : float
        Equilibrium velocity [rad/s].
    alpha : float
        Equilibrium twist [rad].
    frequency : float
        Imaginary part of the critical eigenvalue pair [rad/s] (cycles are born with period
        about 2 pi / frequency).
    lyapunov_coefficient : float
        First Lyapunov coefficient l1 [s^-1 per unit normal-form amplitude squared].
    crossing_speed : float
        d Re(lambda) / d u at the point [1/(s V)] (nonzero: a transversal crossing).
    """

    u: float
    omega: float
    alpha: float
    frequency: float
    lyapunov_coefficient: float
    crossing_speed: float

    @property
    def criticality(self) -> str:
        """``"subcritical"`` (l1 > 0) or ``"supercritical"`` (l1 < 0)."""
        return "subcritical" if self.lyapunov_coefficient > 0 else "supercritical"

    def to_dict(self) -> dict[str, Any]:
        return {"u": self.u, "omega": self.omega, "alpha": self.alpha,
                "frequency": self.frequency, "lyapunov_coefficient": self.lyapunov_coefficient,
                "criticality": self.criticality, "crossing_speed": self.crossing_speed}


def _roots(func: Any, grid: NDArray[np.float64]) -> list[float]:
    """Roots of a vectorised function, bracketed on ``grid`` and refined by Brent's method."""
    values = np.asarray(func(grid), dtype=float)
    roots = []
    for i in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0):
        roots.append(brentq(lambda w: float(func(w)), grid[i], grid[i + 1], xtol=1e-14,
                            rtol=4 * np.finfo(float).eps, maxiter=200))
    return roots


#: chains with at most this many dynamic states refine Hopf points on the bialternate
#: determinant (its size grows as the square)
DETERMINANT_SIZE = 16


def hopf_velocities(rig: Rig, grid: NDArray[np.float64]) -> list[float]:
    """Velocities [rad/s] (within the span of ``grid``, one sign) of Hopf points, to 1e-14.

    The test function is the real part of the critical complex eigenvalue pair of the chain
    (:meth:`~stickslip.analysis.chain.Chain.hopf_function`), bracketed on the grid (one
    batched eigenvalue call) and refined by Brent's method; on a two-inertia chain its roots
    are those of the Routh-Hurwitz margin a2 a1 - a0 (the paper's closed form,
    :meth:`~stickslip.analysis.chain.Chain.routh_hurwitz_margin`, which the tests hold it
    to).
    """
    chain = Chain.of(rig)
    values = np.asarray(chain.hopf_function(grid), dtype=float)
    roots = []
    for i in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0):
        a, b = grid[i], grid[i + 1]
        test = chain.hopf_function
        if chain.free.size <= DETERMINANT_SIZE:
            # the bialternate determinant is polynomial in the Jacobian: its root is located
            # to rounding, where the eigenvalues' real part is noisy at 1e-14
            det_a, det_b = chain.hopf_determinant(np.array([a, b]))
            if det_a * det_b < 0:
                test = chain.hopf_determinant
        roots.append(brentq(lambda w, f=test: float(f(w)), a, b, xtol=1e-14,
                            rtol=4 * np.finfo(float).eps, maxiter=200))
    return roots


def fold_velocities(rig: Rig, grid: NDArray[np.float64]) -> list[float]:
    """Velocities [rad/s] where dF/domega = 0: folds (saddle-nodes) of the equilibrium branch
    (none for a speed drive, whose equilibria are explicit in the input)."""
    chain = Chain.of(rig)
    if chain.kinematic:
        return []
    return _roots(chain.steady_input_slope if chain.controlled else chain.balance_slope,
                  grid)


def first_lyapunov_coefficient(rig: Rig, omega: float) -> tuple[float, float]:
    """``(l1, w0)`` at the isolated equilibrium of velocity omega [rad/s] (a Hopf point).

    Uses the eigenvalue pair closest to the imaginary axis (with positive imaginary part) as
    +/- i w0; at a Hopf point located to 1e-14 its real part is negligible. The only
    nonlinearity of a chain is its friction: B and C act on the speeds of the friction
    elements through the second and third derivatives of their scaled laws.
    """
    chain = Chain.of(rig)
    a = chain.equilibrium_jacobian(float(omega))
    vals, right = np.linalg.eig(a)
    candidates = np.flatnonzero(vals.imag > 0)
    if candidates.size == 0:
        return math.nan, math.nan
    i = candidates[np.argmin(np.abs(vals[candidates].real))]
    w0 = float(vals[i].imag)
    q = right[:, i]
    vals_t, left = np.linalg.eig(a.T)
    j = int(np.argmin(np.abs(vals_t - (-1j * w0))))
    p = left[:, j]
    p = p / np.conj(np.vdot(p, q))  # now <p, q> = conj(p) . q = 1

    d2, d3 = chain.friction_derivatives(float(omega))
    position = {int(k): r for r, k in enumerate(chain.free)}
    rows = [(position[chain.omega_index(m)], d2[m], d3[m], chain.rig.inertias[m].J)
            for m in range(chain.n) if d2[m] != 0.0 or d3[m] != 0.0]
    size = a.shape[0]

    def bilinear(x: Any, y: Any) -> Any:
        out = np.zeros(size, dtype=complex)
        for r, second, _, inertia in rows:
            out[r] = -second * x[r] * y[r] / inertia
        return out

    def trilinear(x: Any, y: Any, z: Any) -> Any:
        out = np.zeros(size, dtype=complex)
        for r, _, third, inertia in rows:
            out[r] = -third * x[r] * y[r] * z[r] / inertia
        return out

    qb = np.conj(q)
    term_c = np.vdot(p, trilinear(q, q, qb))
    term_1 = np.vdot(p, bilinear(q, np.linalg.solve(a, bilinear(q, qb))))
    term_2 = np.vdot(p, bilinear(qb, np.linalg.solve(2j * w0 * np.eye(size) - a,
                                                     bilinear(q, q))))
    return float((term_c - 2.0 * term_1 + term_2).real / (2.0 * w0)), w0


def hopf_point(rig: Rig, omega: float) -> HopfPoint:
    """The Hopf point at equilibrium velocity omega [rad/s] (a root of the test function)."""
    chain = Chain.of(rig)
    l1, w0 = first_lyapunov_coefficient(rig, omega)
    twists = chain.twists(float(omega))
    return HopfPoint(u=chain.input_at(float(omega)), omega=float(omega),
                     alpha=float(twists[0]) if twists.size else math.nan, frequency=w0,
                     lyapunov_coefficient=l1, crossing_speed=_crossing_speed(chain, omega))


def _crossing_speed(chain: Chain, omega: float) -> float:
    """d Re(lambda_critical)/du by central differences along the branch."""
    h = 1e-6 * max(abs(omega), 1e-3)
    w = np.array([omega + h, omega - h])
    re = chain.hopf_function(w)
    return float((re[0] - re[1]) / (chain.input_at(omega + h) - chain.input_at(omega - h)))


def hopf_start_guess(rig: Rig, hopf: HopfPoint, amplitude: float
                     ) -> tuple[float, NDArray[np.float64], float]:
    """First-order guess ``(u, x0, T)`` of the cycle born at a Hopf point, with an amplitude
    ``amplitude`` [rad/s] of the monitored inertia's speed (omega_l) about the equilibrium,
    from the critical eigenvector and the normal form r^2 = -mu / (l1 w0),
    mu = crossing_speed (u - u_H)."""
    chain = Chain.of(rig)
    xs = chain.state(hopf.omega)
    a = chain.equilibrium_jacobian(hopf.omega)
    vals, right = np.linalg.eig(a)
    i = int(np.argmax(vals.imag))
    q = np.zeros(chain.n_x, dtype=complex)
    q[chain.free] = right[:, i]
    m = chain.omega_index(chain.monitored)
    # monitored component real, pointing away from zero: the extremum farthest from zero
    q = q * np.exp(-1j * np.angle(q[m])) * (1.0 if hopf.omega > 0 else -1.0)
    r = amplitude / (2.0 * abs(q[m]))
    mu = -hopf.lyapunov_coefficient * hopf.frequency * r * r
    u = hopf.u + mu / hopf.crossing_speed
    return u, xs + 2.0 * r * q.real, 2.0 * math.pi / hopf.frequency
