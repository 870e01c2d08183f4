"""First-order sensitivities of a diagram's special points to its parameters (issue 17, item 2).

Every special point of a bifurcation diagram (the sticking threshold, Hopf points, folds,
grazings and discontinuous folds, folds of cycles, period doublings) solves an extended system
F(z, u, theta) = 0: the equations of its equilibrium or periodic orbit plus its defining
condition (:mod:`stickslip.maps.defining`, the same systems the stability maps continue). By
the implicit-function theorem its input value u* moves with a parameter theta as

    d(z, u*)/d theta = -[F_z  F_u]^-1 F_theta,

one linear solve per point and parameter at the point itself: no diagram is recomputed. The
Jacobian columns are those of the maps' extended systems (difference quotients of the
algebraic conditions, the exact monodromy with saltation jumps for the cycles). Grazing points
(discontinuous folds, grazings) are differentiated by central differences of the point itself,
re-solved on its extended system at theta +- h: their condition is not differentiable across
the touch of omega = 0, and its difference-quotient Jacobian is good to a few per cent only.

:func:`linear_propagation` turns the sensitivities and a parameter covariance into the
standard deviations and correlations of the special points (first order). Units: the input's
per the parameter's (e.g. V per N m/rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ConvergenceError, InputError
from ..paths import ParameterPath

#: half-width of the plane's parameter range around its value (relative), only for the
#: difference quotients' scale: the sensitivities are evaluated at the point itself
_PLANE_HALF_WIDTH = 0.1


@dataclass(frozen=True)
class PointSensitivity:
    """The sensitivities of one special point.

    Attributes
    ----------
    label, kind : str
    value : float
        The point's input value u* (its diagram's parameter unit).
    sensitivities : dict
        Parameter path -> du*/dtheta (unit of u* per unit of theta); NaN where the extended
        system is singular at the point (the point is degenerate there).
    """

    label: str
    kind: str
    value: float
    sensitivities: dict[str, float]

    def to_dict(self) -> dict[str, Any]:
        return {"label": self.label, "kind": self.kind, "value": self.value,
                "sensitivities": dict(self.sensitivities)}


def special_point_sensitivities(system: Any, diagram: Any, paths: Any, *,
                                shooting: Any = None) -> list[PointSensitivity]:
    """du*/dtheta of every special point of ``diagram`` (computed for ``system``) for every
    parameter path in ``paths``, by the implicit-function theorem on the point's extended
    system (module docstring).

    Raises
    ------
    InputError
        For an unknown path, the diagram's own parameter among ``paths``, or a diagram in a
        parameter other than the input.
    """
    from ..analysis.periodic import ShootingOptions
    from ..maps.curves import FAMILIES, seed_problem
    from ..maps.plane import ParameterPlane

    if getattr(diagram, "parameter", "u") not in ("u", "input"):
        raise InputError("sensitivities are taken of diagrams in the input (u); this diagram "
                         f"is in {diagram.parameter!r}")
    names = [str(p) for p in paths]
    for name in names:
        path = ParameterPath.on(system, name)
        if path.is_input:
            raise InputError(f"{name!r} is the diagram's own parameter (the input), not a "
                             "parameter of the system")
    shooting = shooting or ShootingOptions()
    u_range = (float(diagram.u_min), float(diagram.u_max))
    if not u_range[0] < u_range[1]:
        raise InputError("the diagram's input range is empty")
    out: list[PointSensitivity] = []
    for sp in diagram.special_points:
        if FAMILIES.get(sp.kind) is None:
            continue
        values: dict[str, float] = {}
        for name in names:
            theta = ParameterPath.on(system, name).get(system)
            width = _PLANE_HALF_WIDTH * max(abs(theta), 1e-12)
            plane = ParameterPlane.of(system, "u", u_range, name,
                                      (theta - width, theta + width))
            try:
                problem, z = seed_problem(plane, diagram, sp, theta, shooting)
                if FAMILIES[sp.kind] == "grazing":
                    values[name] = _secant_derivative(problem, z, width)
                else:
                    values[name] = _implicit_derivative(problem, z)
            except (ConvergenceError, np.linalg.LinAlgError):
                values[name] = math.nan
        out.append(PointSensitivity(sp.label, sp.kind, float(sp.value), values))
    return out


#: Newton steps that put the diagram's point exactly on its extended system first
_CORRECTIONS = 4
#: relative step (of the plane's half-width) of the grazing points' central differences
_SECANT_STEP = 1e-3


def _corrected(problem: Any, z: NDArray[np.float64], tol: float = 1e-10
               ) -> NDArray[np.float64]:
    """z moved onto the extended system at its own y by Newton's method."""
    z = np.asarray(z, dtype=float).copy()
    for _ in range(3 * _CORRECTIONS):
        ev = problem.evaluate(z)
        jac = np.asarray(ev.jacobian, dtype=float)
        step = np.linalg.solve(jac[:, :-1], -np.asarray(ev.residual, dtype=float))
        z[:-1] += step
        if np.max(np.abs(step) / (1.0 + np.abs(z[:-1]))) < tol:
            return z
    raise ConvergenceError("the special point's extended system did not converge")


def _secant_derivative(problem: Any, z: NDArray[np.float64], width: float) -> float:
    """dx/dy of a grazing point by central differences of the point itself, solved on its
    extended system at y +- h (Newton's method converges to the exact zero whatever the
    accuracy of its matrix). Used where the orbit touches omega = 0: the grazing condition is
    not differentiable across the touch, so its difference-quotient Jacobian gives the
    implicit-function derivative only to about 3 % (E of the reference set-up in k_theta),
    while the points themselves are exact."""
    h = _SECANT_STEP * width
    ends = []
    for sign in (1.0, -1.0):
        moved = np.asarray(z, dtype=float).copy()
        moved[-1] += sign * h
        ends.append(_corrected(problem, moved))
    return float((ends[0][-2] - ends[1][-2]) / (2.0 * h))


def _implicit_derivative(problem: Any, z: NDArray[np.float64]) -> float:
    """dx/dy on the solution curve of ``problem`` through z: [F_(state, x)] dz = -F_y, after
    Newton's method at fixed y has put z on the curve (a diagram's point meets its own
    tolerances, not the extended system's: a grazing point's orbit is the nearest orbit of
    its branch)."""
    z = np.asarray(z, dtype=float).copy()
    for _ in range(_CORRECTIONS):
        ev = problem.evaluate(z)
        jac = np.asarray(ev.jacobian, dtype=float)
        a = jac[:, :-1]
        if a.shape[0] != a.shape[1]:
            raise np.linalg.LinAlgError(f"extended system of shape {jac.shape} is not "
                                        "square in its unknowns")
        step = np.linalg.solve(a, -np.asarray(ev.residual, dtype=float))
        z[:-1] += step
        if np.max(np.abs(step) / (1.0 + np.abs(z[:-1]))) < 1e-12:
            break
    jac = np.asarray(problem.evaluate(z).jacobian, dtype=float)
    dz = np.linalg.solve(jac[:, :-1], -jac[:, -1])
    return float(dz[-1])


def linear_propagation(points: list[PointSensitivity], paths: list[str],
                       covariance: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """First-order standard deviations (one per point, the unit of u*) and the correlation
    matrix of the special points from the parameters' ``covariance`` (order of ``paths``):
    Sigma_u = S Sigma_theta S^T with S the sensitivities.

    Raises
    ------
    InputError
        For a covariance of the wrong shape, or one that is not symmetric positive
        semi-definite.
    """
    cov = np.asarray(covariance, dtype=float)
    n = len(paths)
    if cov.shape != (n, n) or not np.all(np.isfinite(cov)):
        raise InputError(f"the parameter covariance must be a finite {n} x {n} matrix, not "
                         f"shape {cov.shape}")
    if not np.allclose(cov, cov.T, rtol=1e-10, atol=0.0):
        raise InputError("the parameter covariance is not symmetric")
    eig = np.linalg.eigvalsh(cov)
    if eig.min() < -1e-10 * max(1.0, float(eig.max())):
        raise InputError(f"the parameter covariance is not positive semi-definite (eigenvalue "
                         f"{eig.min():.3g})")
    s = np.array([[p.sensitivities.get(name, math.nan) for name in paths] for p in points])
    sigma = s @ cov @ s.T
    std = np.sqrt(np.maximum(np.diag(sigma), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = sigma / np.outer(std, std)
    return std, corr


__all__ = ["PointSensitivity", "linear_propagation", "special_point_sensitivities"]
