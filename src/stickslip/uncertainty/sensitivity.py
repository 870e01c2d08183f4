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
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ConvergenceError, InputError
from ..paths import ParameterPath
from ..system import as_rig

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
        Parameter path -> du*/dtheta (unit of u* per unit of theta); NaN where it could not
        be computed (see ``failures``).
    failures : dict
        Parameter path -> why its sensitivity is NaN (the extended system is singular at the
        point, or the point re-solved for a central difference did not converge); empty
        when all were computed.
    """

    label: str
    kind: str
    value: float
    sensitivities: dict[str, float]
    failures: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out = {"label": self.label, "kind": self.kind, "value": self.value,
               "sensitivities": dict(self.sensitivities)}
        if self.failures:
            out["failures"] = dict(self.failures)
        return out


@dataclass(frozen=True)
class PointTangent:
    """A special point's unknowns and their derivatives: the Monte Carlo's starting guesses.

    Attributes
    ----------
    label, kind : str
    value : float
        The point's input value u* (its diagram's parameter unit).
    z : ndarray
        The point's unknowns without the plane's parameter (see
        :func:`stickslip.maps.curves.problem_for`: ``(u*)``, ``(omega, u*)`` or
        ``(x0, T, u*)``), corrected onto its extended system.
    tangents : ndarray, shape (z.size, n_paths)
        dz/dtheta for each parameter path (NaN columns where they could not be computed).
    failures : dict
        Parameter path -> why its column is NaN (empty when none is).
    """

    label: str
    kind: str
    value: float
    z: NDArray[np.float64]
    tangents: NDArray[np.float64]
    failures: dict[str, str] = field(default_factory=dict)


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
    names = [str(p) for p in paths]
    if not names:
        return []
    return sensitivities_of(point_tangents(as_rig(system), diagram, names, shooting=shooting),
                            names)


def sensitivities_of(tangents: list[PointTangent], paths: list[str]) -> list[PointSensitivity]:
    """The sensitivities du*/dtheta (the input's row of each point's tangents)."""
    return [PointSensitivity(t.label, t.kind, t.value,
                             {name: float(t.tangents[-1, j]) for j, name in enumerate(paths)},
                             dict(t.failures))
            for t in tangents]


def point_tangents(system: Any, diagram: Any, paths: list[str], *,
                   shooting: Any = None) -> list[PointTangent]:
    """The unknowns of every special point of ``diagram`` with a defining system and their
    derivatives in every path (:class:`PointTangent`; the module docstring says how)."""
    from ..analysis.periodic import ShootingOptions
    from ..maps.curves import FAMILIES, seed_problem
    from ..maps.plane import ParameterPlane

    if getattr(diagram, "parameter", "u") not in ("u", "input"):
        raise InputError("sensitivities are taken of diagrams in the input (u); this diagram "
                         f"is in {diagram.parameter!r}")
    for name in paths:
        if ParameterPath.on(system, name).is_input:
            raise InputError(f"{name!r} is the diagram's own parameter (the input), not a "
                             "parameter of the system")
    shooting = shooting or ShootingOptions()
    u_range = (float(diagram.u_min), float(diagram.u_max))
    if not u_range[0] < u_range[1]:
        raise InputError("the diagram's input range is empty")
    out: list[PointTangent] = []
    for sp in diagram.special_points:
        if FAMILIES.get(sp.kind) is None:
            continue
        z_point: NDArray[np.float64] | None = None
        on_system = False
        columns: list[NDArray[np.float64]] = []
        failures: dict[str, str] = {}
        for name in paths:
            theta = ParameterPath.on(system, name).get(system)
            width = _PLANE_HALF_WIDTH * max(abs(theta), 1e-12)
            plane = ParameterPlane.of(system, "u", u_range, name,
                                      (theta - width, theta + width))
            problem, z = seed_problem(plane, diagram, sp, theta, shooting)
            try:
                if FAMILIES[sp.kind] == "grazing":
                    z, dz = _secant_derivative(problem, z, width)
                else:
                    z, dz = _implicit_derivative(problem, z)
                if not on_system:  # the first corrected point is the point's unknowns
                    z_point, on_system = np.asarray(z[:-1], dtype=float), True
            except (ConvergenceError, np.linalg.LinAlgError) as exc:
                failures[name] = str(exc) or type(exc).__name__
                dz = np.full(z.size - 1, math.nan)
                z_point = np.asarray(z[:-1], dtype=float) if z_point is None else z_point
            columns.append(dz)
        assert z_point is not None  # paths is not empty
        tangents = np.column_stack(columns)
        out.append(PointTangent(sp.label, sp.kind, float(sp.value), z_point, tangents,
                                failures))
    return out


#: Newton steps that put the diagram's point exactly on its extended system first
_CORRECTIONS = 4
#: the largest relative Newton step :func:`corrected` takes before it gives up
_MAX_NEWTON_STEP = 0.5
#: relative step (of the plane's half-width) of the grazing points' central differences
_SECANT_STEP = 1e-3


def corrected(problem: Any, z: NDArray[np.float64], tol: float = 1e-10,
              max_iterations: int = 3 * _CORRECTIONS) -> tuple[NDArray[np.float64], Any]:
    """z moved onto the extended system at its own y by Newton's method, and the last
    evaluation (its Jacobian, within the step of z; its data, e.g. the orbit).

    Raises
    ------
    ConvergenceError
        When the steps do not fall below ``tol`` (relative) within ``max_iterations``.
    """
    z = np.asarray(z, dtype=float).copy()
    for _ in range(max_iterations):
        ev = problem.evaluate(z)
        jac = np.asarray(ev.jacobian, dtype=float)
        a = jac[:, :-1]
        if a.shape[0] != a.shape[1]:
            raise np.linalg.LinAlgError(f"extended system of shape {jac.shape} is not "
                                        "square in its unknowns")
        step = np.linalg.solve(a, -np.asarray(ev.residual, dtype=float))
        if not np.all(np.isfinite(step)):
            raise ConvergenceError("the special point's extended system is singular")
        relative = float(np.max(np.abs(step) / (1.0 + np.abs(z[:-1]))))
        if relative > _MAX_NEWTON_STEP:
            # from a point this close Newton's method takes small steps; a large one leaves
            # for another solution or none (and a shooting over a huge period costs minutes)
            raise ConvergenceError(f"Newton's method diverges (a step of {relative:.2g} "
                                   "relative)")
        z[:-1] += step
        if relative < tol:
            return z, ev
    raise ConvergenceError("the special point's extended system did not converge")


def _secant_derivative(problem: Any, z: NDArray[np.float64], width: float
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """dz/dy of a grazing point by central differences of the point itself, solved on its
    extended system at y +- h (Newton's method converges to the exact zero whatever the
    accuracy of its matrix), and the point itself. Used where the orbit touches omega = 0:
    the grazing condition is not differentiable across the touch, so its difference-quotient
    Jacobian gives the implicit-function derivative only to about 3 % (E of the reference
    set-up in k_theta), while the points themselves are exact."""
    h = _SECANT_STEP * width
    ends = []
    for sign in (1.0, -1.0):
        moved = np.asarray(z, dtype=float).copy()
        moved[-1] += sign * h
        ends.append(corrected(problem, moved)[0])
    z0 = 0.5 * (ends[0] + ends[1])
    z0[-1] = z[-1]
    return z0, (ends[0][:-1] - ends[1][:-1]) / (2.0 * h)


def _implicit_derivative(problem: Any, z: NDArray[np.float64]
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """dz/dy on the solution curve of ``problem`` through z, [F_(state, x)] dz = -F_y, and
    the point: Newton's method at fixed y first puts z on the curve (a diagram's point meets
    its own tolerances, not the extended system's)."""
    z = np.asarray(z, dtype=float).copy()
    for _ in range(_CORRECTIONS):
        ev = problem.evaluate(z)
        step = np.linalg.solve(np.asarray(ev.jacobian, dtype=float)[:, :-1],
                               -np.asarray(ev.residual, dtype=float))
        z[:-1] += step
        if np.max(np.abs(step) / (1.0 + np.abs(z[:-1]))) < 1e-12:
            break
    jac = np.asarray(problem.evaluate(z).jacobian, dtype=float)
    return z, np.linalg.solve(jac[:, :-1], -jac[:, -1])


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


__all__ = ["PointSensitivity", "PointTangent", "corrected", "linear_propagation",
           "point_tangents", "sensitivities_of", "special_point_sensitivities"]
