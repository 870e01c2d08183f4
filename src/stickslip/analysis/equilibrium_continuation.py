"""Continuation of isolated equilibria in any parameter (the input voltage or a Table-1 field).

In u the equilibrium branch is explicit (:mod:`stickslip.analysis.equilibrium_branch`); in any
other parameter p the equilibria solve ``F(omega; p) - k_m(p) u = 0`` with F the sum of both
slip torques, a zero problem in y = (omega, p) followed by the same pseudo-arclength code as
the cycles (:mod:`stickslip.analysis.continuation`). Hopf points (Routh-Hurwitz margin
a2 a1 - a0 = 0) and folds (dp/ds = 0) are located by bisection on the arclength.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..params import Parameters
from ..paths import ParameterPath
from ..rig import Rig
from ..vocabulary import Ending, EndReason, PointKind
from .chain import Chain
from .continuation import (
    BranchPoint,
    ContinuationOptions,
    Evaluation,
    continue_branch,
    locate_on_step,
    tangent_of,
)
from .equilibria import equilibrium_velocities, isolated_equilibrium
from .equilibrium_branch import EquilibriumBranch
from .hopf import DETERMINANT_SIZE, first_lyapunov_coefficient
from .special_points import SpecialPoint


class EquilibriumProblem:
    """Zero problem of isolated equilibria in y = (omega [rad/s], p): F(omega; p) = G(p) u
    for a torque or voltage drive, omega = u for a speed drive
    (:mod:`stickslip.analysis.chain`)."""

    def __init__(self, params: Parameters | Rig, parameter: str | ParameterPath,
                 u: float) -> None:
        self.path = ParameterPath.on(params, parameter)
        self.params = params
        self.parameter = self.path.name
        self.u = float(u)

    def at(self, p: float) -> tuple[Parameters | Rig, float]:
        """The system and input for parameter value p."""
        params, u = self.path.set(self.params, self.u, p)
        return params, float(u)

    def chain_at(self, p: float) -> tuple[Chain, float]:
        params, u = self.at(p)
        return Chain(params), u

    def _residual(self, omega: float, p: float) -> float:
        chain, u = self.chain_at(p)
        if chain.kinematic:
            return omega - u
        return float(chain.balance(omega)) - chain.gain * u

    def evaluate(self, y: NDArray[np.float64]) -> Evaluation:
        omega, p = float(y[0]), float(y[1])
        if omega == 0.0:
            raise InputError("continuation reached omega = 0 (the equilibrium set)")
        chain, u = self.chain_at(p)
        r = self._residual(omega, p)
        h = 1e-7 * max(abs(p), 1e-3)
        dr_dp = (self._residual(omega, p + h) - self._residual(omega, p - h)) / (2 * h)
        slope = 1.0 if chain.kinematic else float(chain.balance_slope(omega))
        jac = np.array([[slope, dr_dp]])
        return Evaluation(np.array([r]), jac, isolated_equilibrium(chain.system, u, omega))

    def residual_norm(self, y: NDArray[np.float64], residual: NDArray[np.float64]) -> float:
        chain, u = self.chain_at(float(y[1]))
        if chain.kinematic:
            return float(abs(residual[0])) / max(1.0, abs(u))
        lo, hi = chain.static_capacity()
        # the scale of the torques involved: |G u| plus the mean static capacity (T_su + T_sl
        # on the reference set-up)
        return float(abs(residual[0])) / (abs(chain.gain * u) + 0.5 * (hi - lo) + 1e-300)


#: the result of :func:`continue_equilibria` (one branch type for both algorithms)
EquilibriumContinuation = EquilibriumBranch


def _margin(problem: EquilibriumProblem, point: BranchPoint) -> float:
    """The Hopf test function at a branch point: the bialternate determinant (minus the
    Routh-Hurwitz margin on the reference set-up) for chains of moderate size, else the
    critical eigenvalue pair's real part."""
    chain, _ = problem.chain_at(float(point.y[1]))
    if chain.free.size <= DETERMINANT_SIZE:
        return float(chain.hopf_determinant(float(point.y[0])))
    return float(chain.hopf_function(float(point.y[0])))


def continue_equilibria(params: Parameters | Rig, parameter: str, p_range: tuple[float, float], *,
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
    p0 = problem.path.get(params, u)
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

        def stop(points: list[BranchPoint]) -> Ending | None:
            a, b = points[-2], points[-1]
            if _margin(problem, a) * _margin(problem, b) < 0:
                at = locate_on_step(problem, a, b, lambda pt: _margin(problem, pt),
                                    options=options, xtol=1e-13)
                special.append(_hopf(problem, at, a, b))
            if a.tangent[1] * b.tangent[1] < 0:
                at = locate_on_step(problem, a, b, lambda pt: float(pt.tangent[1]),
                                    options=options, xtol=1e-13)
                special.append(SpecialPoint(PointKind.FOLD, float(at.y[1]), float(at.y[0]), "",
                                            _change(a, b), {"parameter": problem.parameter},
                                            parameter=problem.parameter))
            if not lo <= b.y[1] <= hi:
                return Ending(EndReason.LEFT_RANGE,
                              f"left [{lo:g}, {hi:g}] at {parameter} = {b.y[1]:.6g}")
            return None

        points, ending = continue_branch(problem, start, options=options, stop=stop)
        halves.append(points)
        reasons.append(ending.message)
    ordered = halves[1][::-1] + halves[0][1:]
    ordered = [pt for pt in ordered if lo <= pt.y[1] <= hi]
    eqs = tuple(pt.data for pt in ordered)
    special.sort(key=lambda sp: sp.value)
    values = np.array([pt.y[1] for pt in ordered])
    omega_values = np.array([pt.y[0] for pt in ordered])
    alpha = np.array([e.alpha for e in eqs])
    stable = np.array([e.stable for e in eqs], dtype=bool)
    return EquilibriumBranch(
        params=params, u_min=lo, u_max=hi, values=values, omega=omega_values, alpha=alpha,
        alpha_min=alpha.copy(),
        alpha_max=alpha.copy(), is_set=np.zeros(len(eqs), dtype=bool),
        eigenvalues=np.array([e.eigenvalues for e in eqs]).reshape(
            len(eqs), Chain(params).free.size),
        stable=stable, hopf=(), special_points=tuple(special),
        sticking_thresholds=(math.nan, math.nan),
        unstable_omega_intervals=_unstable_intervals(omega_values, stable),
        unstable_u_intervals=_unstable_intervals(values, stable), parameter=problem.parameter,
        equilibria=eqs, end="; ".join(reasons))


def _unstable_intervals(values: NDArray[np.float64], stable: NDArray[np.bool_]
                        ) -> tuple[tuple[float, float], ...]:
    """Parameter intervals (between samples) where the continued equilibria are unstable."""
    intervals: list[tuple[float, float]] = []
    start: float | None = None
    for value, ok in zip(values, stable, strict=True):
        if not ok and start is None:
            start = float(value)
        elif ok and start is not None:
            intervals.append((start, float(value)))
            start = None
    if start is not None:
        intervals.append((start, float(values[-1])))
    return tuple(tuple(sorted(iv)) for iv in intervals)  # type: ignore[misc]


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
    return SpecialPoint(PointKind.HOPF, float(at.y[1]), float(at.y[0]), "", _change(a, b), {
        "parameter": problem.parameter, "frequency": w0, "lyapunov_coefficient": l1,
        "criticality": "subcritical" if l1 > 0 else "supercritical"},
        parameter=problem.parameter)
