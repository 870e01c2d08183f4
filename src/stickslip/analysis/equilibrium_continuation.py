"""Continuation of isolated equilibria in any parameter (the input voltage or a Table-1 field).

In u the equilibrium branch is explicit (:mod:`stickslip.analysis.equilibrium_branch`); in any
other parameter p the equilibria solve ``F(omega; p) - k_m(p) u = 0`` with F the sum of both
slip torques, a zero problem in y = (omega, p) followed by the same pseudo-arclength code as
the cycles (:mod:`stickslip.analysis.continuation`). Hopf points (Routh-Hurwitz margin
a2 a1 - a0 = 0) and folds (dp/ds = 0) are located by bisection on the arclength.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..errors import InputError, ParameterError
from ..paths import ParameterPath
from ..rig import Rig
from ..system import SystemLike, as_rig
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

    def __init__(self, rig: Rig, parameter: str | ParameterPath, u: float) -> None:
        self.path = ParameterPath.on(rig, parameter)
        self.rig = rig
        self.parameter = self.path.name
        self.u = float(u)
        self._chains: dict[float, tuple[Chain, float]] = {}

    def at(self, p: float) -> tuple[Rig, float]:
        """The system and input for parameter value p."""
        return self.chain_at(p)[0].rig, self.chain_at(p)[1]

    def chain_at(self, p: float) -> tuple[Chain, float]:
        """The chain and input at parameter value p; the last few are kept (an evaluation
        and its difference quotients ask for the same values again)."""
        p = float(p)
        found = self._chains.get(p)
        if found is None:
            rig, u = self.path.set(self.rig, self.u, p)
            found = (Chain.of(rig), float(u))
            if len(self._chains) >= 8:
                self._chains.pop(next(iter(self._chains)))
            self._chains[p] = found
        return found

    def _residual(self, omega: float, p: float) -> float:
        chain, u = self.chain_at(p)
        return chain.equilibrium_gap(omega, u)

    def _residual_slope(self, omega: float, p: float, r: float) -> float:
        """d residual / dp by a central difference, one-sided at the edge of the parameter's
        domain (``string.f_rat`` = 1, a kinetic level equal to the static one: a range may end
        there, and the side beyond it is no system)."""
        h = 1e-7 * max(abs(p), 1e-3)
        try:
            above = self._residual(omega, p + h)
        except ParameterError:
            return (r - self._residual(omega, p - h)) / h
        try:
            below = self._residual(omega, p - h)
        except ParameterError:
            return (above - r) / h
        return (above - below) / (2 * h)

    def evaluate(self, y: NDArray[np.float64]) -> Evaluation:
        omega, p = float(y[0]), float(y[1])
        if omega == 0.0:
            raise InputError("continuation reached omega = 0 (the equilibrium set)")
        chain, u = self.chain_at(p)
        r = self._residual(omega, p)
        dr_dp = self._residual_slope(omega, p, r)
        slope = (float(chain.steady_input_slope(omega)) if chain.kinematic or chain.controlled
                 else float(chain.balance_slope(omega)))
        jac = np.array([[slope, dr_dp]])
        return Evaluation(np.array([r]), jac, isolated_equilibrium(chain.rig, u, omega))

    def residual_norm(self, y: NDArray[np.float64], residual: NDArray[np.float64]) -> float:
        chain, u = self.chain_at(float(y[1]))
        if chain.kinematic or chain.controlled:  # a speed residual [rad/s]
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


def continue_equilibria(params: SystemLike, parameter: str, p_range: tuple[float, float], *,
                        u: float, omega: float | None = None,
                        options: ContinuationOptions = ContinuationOptions(ds=0.01, ds_max=0.1)
                        ) -> EquilibriumContinuation:
    """Follow the isolated equilibrium at input u (the one nearest ``omega`` [rad/s], or
    the slowest) as ``parameter`` moves through ``p_range``, from its value in ``params`` (or
    from u itself when parameter is ``"u"``) in both directions.

    Raises
    ------
    InputError
        For an unknown parameter, an empty range, or no equilibrium to start from.
    """
    rig = as_rig(params)
    problem = EquilibriumProblem(rig, parameter, u)
    lo, hi = _range(p_range)
    p0 = problem.path.get(rig, u)
    if not lo <= p0 <= hi:
        raise InputError(f"the start value {parameter} = {p0:g} lies outside {p_range}")
    roots = equilibrium_velocities(*(problem.at(p0)[0], problem.at(p0)[1]))
    if not roots:
        raise InputError(f"no isolated equilibrium at u = {u:g} V to start from")
    w0 = roots[0] if omega is None else min(roots, key=lambda w: abs(w - omega))
    points, special, reasons = _follow(problem, w0, p0, lo, hi, options)
    return _branch(rig, problem, lo, hi, points, special, "; ".join(reasons))


def equilibria_along(params: SystemLike, parameter: str, p_range: tuple[float, float],
                     *, u: float, n_grid: int = 160,
                     options: ContinuationOptions = ContinuationOptions(ds=0.01, ds_max=0.1)
                     ) -> EquilibriumBranch:
    """Every equilibrium at the fixed input u for ``parameter`` in ``p_range``: the pieces of
    isolated equilibria (found at the values of a grid, each followed by pseudo-arclength
    continuation through its folds, Hopf points located on the way), the equilibrium set
    where the chain can rest, and the sticking thresholds where the set ends (the branch of a
    bifurcation diagram in any parameter).

    Raises
    ------
    InputError
        For an unknown parameter, an empty range, or a value of the range that makes the
        system invalid.
    """
    rig = as_rig(params)
    problem = EquilibriumProblem(rig, parameter, u)
    lo, hi = _range(p_range)
    if not (isinstance(n_grid, int) and n_grid >= 4):
        raise InputError(f"n_grid = {n_grid!r} must be an integer >= 4")
    grid = np.linspace(lo, hi, n_grid)
    if options.weights is None:
        # steps are in the parameter's units: scale its axis so that the range counts as 5
        # (the reference diagram's 0-5 V); newtons would otherwise crawl across thousands
        options = dataclasses.replace(options, weights=(1.0, 5.0 / (hi - lo)))
    points: list[BranchPoint] = []
    special: list[SpecialPoint] = []
    reasons: list[str] = []
    for p in grid:
        roots = equilibrium_velocities(*problem.at(float(p)))
        for w in roots:
            if _covered(points, float(p), w, roots):
                continue
            found, found_special, found_reasons = _follow(problem, w, float(p), lo, hi, options)
            points += found
            special += found_special
            reasons += found_reasons
    # the rest set and its ends (sticking thresholds) along the parameter
    rest = np.array([_rests(problem, float(p)) for p in grid])
    set_values = [float(p) for p, ok in zip(grid, rest, strict=True) if ok]
    for i in np.flatnonzero(rest[:-1] != rest[1:]):
        p_s = brentq(lambda q: _rest_margin(problem, q), grid[i], grid[i + 1], xtol=1e-13,
                     rtol=4 * np.finfo(float).eps, maxiter=200)
        set_values.append(float(p_s))
        special.append(SpecialPoint(
            PointKind.STICKING_THRESHOLD, float(p_s), 0.0, "",
            "set -> isolated equilibria" if rest[i] else "isolated equilibria -> set",
            {"parameter": problem.parameter}, parameter=problem.parameter))
    return _branch(rig, problem, lo, hi, points, _unique(special), "; ".join(reasons),
                   set_values=sorted(set_values))


def _unique(points: list[SpecialPoint]) -> list[SpecialPoint]:
    """Special points sorted by value, those located twice (to rounding) kept once."""
    out: list[SpecialPoint] = []
    for sp in sorted(points, key=lambda sp: sp.value):
        if any(q.kind == sp.kind and math.isclose(q.value, sp.value, rel_tol=1e-9, abs_tol=1e-12)
               and math.isclose(q.omega, sp.omega, rel_tol=1e-6, abs_tol=1e-9) for q in out):
            continue
        out.append(sp)
    return out


def _range(p_range: tuple[float, float]) -> tuple[float, float]:
    try:
        lo, hi = map(float, p_range)
    except (TypeError, ValueError):
        raise InputError(f"parameter range {p_range!r} must be two numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(f"parameter range {p_range!r} must be finite and increasing")
    return lo, hi


def _covered(points: list[BranchPoint], p: float, omega: float, roots: list[float]) -> bool:
    """The equilibrium (p, omega) lies on a piece already followed: some segment of it spans p
    and passes nearer to omega than to any other root at p (continuity along the piece)."""
    others = [w for w in roots if w != omega]
    gap = min((abs(w - omega) for w in others), default=math.inf)
    tol = 0.5 * gap if math.isfinite(gap) else 0.5 * abs(omega) + 1e-12
    for a, b in zip(points[:-1], points[1:], strict=False):
        (wa, pa), (wb, pb) = a.y, b.y
        if not min(pa, pb) <= p <= max(pa, pb):
            continue
        frac = 0.0 if pb == pa else (p - pa) / (pb - pa)
        if abs(wa + frac * (wb - wa) - omega) < tol:
            return True
    return any(pt.y[1] == p and abs(pt.y[0] - omega) < tol for pt in points)


def _rests(problem: EquilibriumProblem, p: float) -> bool:
    """The chain can rest at the input u for the parameter value p."""
    chain, u = problem.chain_at(p)
    return chain.rest_twists(u) is not None


def _rest_margin(problem: EquilibriumProblem, p: float) -> float:
    """How far inside the static capacity the drive torque is (zero at a sticking threshold;
    positive where the chain rests)."""
    chain, u = problem.chain_at(p)
    if chain.controlled:
        return -1.0  # no rest set computed (see stickslip.analysis.chain)
    lo, hi = chain.static_capacity()
    torque = chain.gain * u
    return min(torque - lo, hi - torque)


def _follow(problem: EquilibriumProblem, w0: float, p0: float, lo: float, hi: float,
            options: ContinuationOptions
            ) -> tuple[list[BranchPoint], list[SpecialPoint], list[str]]:
    """Continue the isolated equilibrium (w0, p0) both ways within [lo, hi]: the ordered
    points, the special points on them and why each direction ended."""
    parameter = problem.parameter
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
            if b.y[0] * a.y[0] <= 0:
                return Ending(EndReason.LEFT_RANGE, f"reached omega = 0 (the equilibrium set) "
                                                    f"at {parameter} = {b.y[1]:.6g}")
            return None

        try:
            points, ending = continue_branch(problem, start, options=options, stop=stop)
        except InputError as exc:  # the continuation reached omega = 0 or an invalid value
            points, ending = [start], Ending(EndReason.STEP_TOO_SMALL, str(exc))
        halves.append(points)
        reasons.append(ending.message)
    ordered = halves[1][::-1] + halves[0][1:]
    ordered = [pt for pt in ordered if lo <= pt.y[1] <= hi and pt.y[0] != 0.0]
    special.sort(key=lambda sp: sp.value)
    return ordered, special, reasons


def _branch(rig: Rig, problem: EquilibriumProblem, lo: float, hi: float,
            points: list[BranchPoint], special: list[SpecialPoint], end: str, *,
            set_values: list[float] | None = None) -> EquilibriumBranch:
    """The branch record of continued points (and the rest set at ``set_values``)."""
    eqs = tuple(pt.data for pt in points)
    nf = Chain.of(rig).free.size
    values = np.array([pt.y[1] for pt in points])
    omega_values = np.array([pt.y[0] for pt in points])
    alpha = np.array([e.alpha for e in eqs])
    stable = np.array([e.stable for e in eqs], dtype=bool)
    eig = np.array([e.eigenvalues for e in eqs]).reshape(len(eqs), nf)
    is_set = np.zeros(len(eqs), dtype=bool)
    alpha_min, alpha_max = alpha.copy(), alpha.copy()
    for p in set_values or ():
        chain, u = problem.chain_at(p)
        twists = chain.rest_twists(u)
        a_lo, a_hi = twists[0] if twists else (math.nan, math.nan)
        values = np.append(values, p)
        omega_values = np.append(omega_values, 0.0)
        alpha = np.append(alpha, math.nan)
        alpha_min = np.append(alpha_min, a_lo)
        alpha_max = np.append(alpha_max, a_hi)
        stable = np.append(stable, True)
        is_set = np.append(is_set, True)
        eig = np.vstack([eig, np.full((1, nf), np.nan, dtype=complex)])
    return EquilibriumBranch(
        rig=rig, u_min=lo, u_max=hi, values=values, omega=omega_values, alpha=alpha,
        alpha_min=alpha_min, alpha_max=alpha_max, is_set=is_set, eigenvalues=eig,
        stable=stable, hopf=(), special_points=tuple(special),
        sticking_thresholds=(math.nan, math.nan),
        unstable_omega_intervals=_unstable_intervals(omega_values[~is_set], stable[~is_set]),
        unstable_u_intervals=_unstable_intervals(values[~is_set], stable[~is_set]),
        parameter=problem.parameter, equilibria=eqs, end=end)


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
    rig, _ = problem.at(float(at.y[1]))
    l1, w0 = first_lyapunov_coefficient(rig, float(at.y[0]))
    return SpecialPoint(PointKind.HOPF, float(at.y[1]), float(at.y[0]), "", _change(a, b), {
        "parameter": problem.parameter, "frequency": w0, "lyapunov_coefficient": l1,
        "criticality": "subcritical" if l1 > 0 else "supercritical"},
        parameter=problem.parameter)
