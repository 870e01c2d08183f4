"""Continuation of isolated equilibria in any parameter (the input voltage or a Table-1 field).

In u the equilibrium branch is explicit (:mod:`stickslip.analysis.equilibrium_branch`); in any
other parameter p the equilibria solve ``F(omega; p) - k_m(p) u = 0`` with F the sum of both
slip torques, a zero problem in y = (omega, p) followed by the same pseudo-arclength code as
the cycles (:mod:`stickslip.analysis.continuation`). Hopf points (Routh-Hurwitz margin
a2 a1 - a0 = 0) and folds (dp/ds = 0) are located by bisection on the arclength.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..params import TABLE_FIELDS, Parameters
from .continuation import (
    BranchPoint,
    ContinuationOptions,
    Evaluation,
    continue_branch,
    locate_on_step,
    tangent_of,
)
from .equilibria import (
    Equilibrium,
    balance_slope,
    balance_torque,
    equilibrium_velocities,
    isolated_equilibrium,
)
from .hopf import first_lyapunov_coefficient, routh_hurwitz_margin
from .special_points import SpecialPoint


class EquilibriumProblem:
    """Zero problem of isolated equilibria in y = (omega [rad/s], p)."""

    def __init__(self, params: Parameters, parameter: str, u: float) -> None:
        if parameter != "u" and parameter not in TABLE_FIELDS:
            raise InputError(f"continuation parameter {parameter!r} is neither 'u' nor a "
                             f"parameter name ({', '.join(TABLE_FIELDS)})")
        self.params = params
        self.parameter = parameter
        self.u = float(u)

    def at(self, p: float) -> tuple[Parameters, float]:
        """Parameters and voltage for parameter value p."""
        if self.parameter == "u":
            return self.params, float(p)
        return self.params.replace(**{self.parameter: float(p)}), self.u

    def _residual(self, omega: float, p: float) -> float:
        params, u = self.at(p)
        return float(balance_torque(params, omega)) - params.k_m * u

    def evaluate(self, y: NDArray[np.float64]) -> Evaluation:
        omega, p = float(y[0]), float(y[1])
        if omega == 0.0:
            raise InputError("continuation reached omega = 0 (the equilibrium set)")
        params, u = self.at(p)
        r = self._residual(omega, p)
        h = 1e-7 * max(abs(p), 1e-3)
        dr_dp = (self._residual(omega, p + h) - self._residual(omega, p - h)) / (2 * h)
        jac = np.array([[float(balance_slope(params, omega)), dr_dp]])
        return Evaluation(np.array([r]), jac, isolated_equilibrium(params, u, omega))

    def residual_norm(self, y: NDArray[np.float64], residual: NDArray[np.float64]) -> float:
        params, u = self.at(float(y[1]))
        return float(abs(residual[0])) / (abs(params.k_m * u) + params.T_su + params.T_sl)


@dataclass(frozen=True, eq=False)
class EquilibriumContinuation:
    """Isolated equilibria along a parameter.

    Attributes
    ----------
    parameter : str
    values, omega, alpha : arrays
        Parameter value, equilibrium velocity [rad/s] and twist [rad].
    stable : bool array
    equilibria : tuple of Equilibrium
    special_points : tuple of SpecialPoint
        Hopf points (with ``lyapunov_coefficient`` and ``criticality``) and folds; their ``u``
        field holds the parameter value.
    end : str
        Why each direction ended.
    """

    parameter: str
    values: NDArray[np.float64]
    omega: NDArray[np.float64]
    alpha: NDArray[np.float64]
    stable: NDArray[np.bool_]
    equilibria: tuple[Equilibrium, ...]
    special_points: tuple[SpecialPoint, ...]
    end: str

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "equilibrium", "parameter": self.parameter, "end": self.end,
                "points": [{self.parameter: p, "omega": w, "alpha": a, "stable": s}
                           for p, w, a, s in zip(self.values, self.omega, self.alpha,
                                                 self.stable, strict=True)],
                "special_points": [sp.to_dict() for sp in self.special_points]}


def _margin(problem: EquilibriumProblem, point: BranchPoint) -> float:
    params, _ = problem.at(float(point.y[1]))
    return float(routh_hurwitz_margin(params, float(point.y[0])))


def continue_equilibria(params: Parameters, parameter: str, p_range: tuple[float, float], *,
                        u: float, omega: float | None = None,
                        options: ContinuationOptions = ContinuationOptions(ds=0.01, ds_max=0.1)
                        ) -> EquilibriumContinuation:
    """Follow the isolated equilibrium at voltage u [V] (the one nearest ``omega`` [rad/s], or
    the slowest) as ``parameter`` moves through ``p_range``, from its value in ``params`` (or
    from u itself when parameter is ``"u"``) in both directions.

    Raises
    ------
    InputError
        For an unknown parameter, an empty range, or no equilibrium to start from.
    """
    problem = EquilibriumProblem(params, parameter, u)
    lo, hi = map(float, p_range)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(f"parameter range {p_range!r} must be finite and increasing")
    p0 = float(u) if parameter == "u" else float(getattr(params, parameter))
    if not lo <= p0 <= hi:
        raise InputError(f"the start value {parameter} = {p0:g} lies outside {p_range}")
    roots = equilibrium_velocities(*(problem.at(p0)[0], problem.at(p0)[1]))
    if not roots:
        raise InputError(f"no isolated equilibrium at u = {u:g} V to start from")
    w0 = roots[0] if omega is None else min(roots, key=lambda w: abs(w - omega))
    y0 = np.array([w0, p0])
    ev0 = problem.evaluate(y0)
    special: list[SpecialPoint] = []
    halves: list[list[BranchPoint]] = []
    reasons = []
    for direction in (1.0, -1.0):
        t0 = tangent_of(ev0.jacobian, np.array([0.0, direction]), np.ones(2))
        start = BranchPoint(y0, t0, ev0.data, 0.0, 0)

        def stop(points: list[BranchPoint]) -> str | None:
            a, b = points[-2], points[-1]
            if _margin(problem, a) * _margin(problem, b) < 0:
                at = locate_on_step(problem, a, b, lambda pt: _margin(problem, pt),
                                    options=options, xtol=1e-13)
                special.append(_hopf(problem, at, a, b))
            if a.tangent[1] * b.tangent[1] < 0:
                at = locate_on_step(problem, a, b, lambda pt: float(pt.tangent[1]),
                                    options=options, xtol=1e-13)
                special.append(SpecialPoint("fold", float(at.y[1]), float(at.y[0]), "",
                                            _change(a, b), {"parameter": parameter}))
            if not lo <= b.y[1] <= hi:
                return f"left [{lo:g}, {hi:g}] at {parameter} = {b.y[1]:.6g}"
            return None

        points, reason = continue_branch(problem, start, options=options, stop=stop)
        halves.append(points)
        reasons.append(reason)
    ordered = halves[1][::-1] + halves[0][1:]
    ordered = [pt for pt in ordered if lo <= pt.y[1] <= hi]
    eqs = tuple(pt.data for pt in ordered)
    special.sort(key=lambda sp: sp.u)
    return EquilibriumContinuation(
        parameter=parameter, values=np.array([pt.y[1] for pt in ordered]),
        omega=np.array([pt.y[0] for pt in ordered]), alpha=np.array([e.alpha for e in eqs]),
        stable=np.array([e.stable for e in eqs]), equilibria=eqs,
        special_points=tuple(special), end="; ".join(reasons))


def _change(a: BranchPoint, b: BranchPoint) -> str:
    """Stability change in the direction of increasing parameter."""
    if a.y[1] > b.y[1]:
        a, b = b, a
    words = {True: "stable", False: "unstable"}
    if a.data.stable == b.data.stable:
        return ""
    return f"{words[a.data.stable]} -> {words[b.data.stable]}"


def _hopf(problem: EquilibriumProblem, at: BranchPoint, a: BranchPoint, b: BranchPoint
          ) -> SpecialPoint:
    params, _ = problem.at(float(at.y[1]))
    l1, w0 = first_lyapunov_coefficient(params, float(at.y[0]))
    return SpecialPoint("hopf", float(at.y[1]), float(at.y[0]), "", _change(a, b), {
        "parameter": problem.parameter, "frequency": w0, "lyapunov_coefficient": l1,
        "criticality": "subcritical" if l1 > 0 else "supercritical"})
