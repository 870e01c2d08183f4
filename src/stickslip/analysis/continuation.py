"""Pseudo-arclength continuation of a zero problem F(y) = 0, y in R^(n+1), F: R^(n+1) -> R^n.

Any problem that can return its residual and Jacobian (periodic orbits by shooting, equilibria)
is continued by the same code (Keller's pseudo-arclength method; see Allgower & Georg,
*Introduction to Numerical Continuation Methods*, or Seydel, *Practical Bifurcation and
Stability Analysis*): a tangent predictor ``y + ds t`` and a Newton corrector on::

    F(y) = 0,   <t, y - y_k>_W = ds

with the weighted inner product <a, b>_W = sum w_i^2 a_i b_i. The step adapts to the number of
Newton iterations and halves on failure. Special points are located by
:func:`locate_on_step`: bisection in the arclength of a step on a test function.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from .._validate import check_fields
from ..errors import ConvergenceError, InputError, IntegrationError
from ..vocabulary import Ending, EndReason

#: points in a row at steps below 16 ds_min after which a branch is said to have stalled
_MAX_CREEP = 25
#: a window of points whose mean step below SLOW_FRACTION ds_max ends a branch as stalled
SLOW_WINDOW = 150
SLOW_FRACTION = 1e-3


class ZeroProblem(Protocol):
    """What continuation needs: residual and Jacobian at y, plus any data to keep."""

    def evaluate(self, y: NDArray[np.float64]) -> Evaluation: ...

    def residual_norm(self, y: NDArray[np.float64], residual: NDArray[np.float64]) -> float: ...


@dataclass(frozen=True, eq=False)
class Evaluation:
    """F(y) (n,), dF/dy (n x (n+1)) and problem data (e.g. the orbit record)."""

    residual: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    data: Any = None


@dataclass(frozen=True)
class ContinuationOptions:
    """Settings of the pseudo-arclength method.

    Attributes
    ----------
    ds, ds_min, ds_max : float
        Initial, smallest and largest step in the weighted arclength.
    max_points : int
        Points per branch at most.
    tol : float
        Newton tolerance on the problem's residual norm.
    max_newton : int
        Newton iterations per corrector at most.
    weights : tuple of float or None
        w in the inner product (None: all ones).
    """

    ds: float = 0.01
    ds_min: float = 1e-7
    ds_max: float = 0.25
    max_points: int = 2000
    tol: float = 1e-9
    max_newton: int = 8
    weights: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        if not (0 < self.ds_min <= self.ds <= self.ds_max):
            raise InputError(f"continuation steps must satisfy 0 < ds_min <= ds <= ds_max; got "
                             f"{self.ds_min}, {self.ds}, {self.ds_max}")
        if self.max_points < 2 or self.max_newton < 1:
            raise InputError("max_points must be >= 2 and max_newton >= 1")


@dataclass(frozen=True, eq=False)
class BranchPoint:
    """A converged point y with its unit tangent t, evaluation data and arclength s."""

    y: NDArray[np.float64]
    tangent: NDArray[np.float64]
    data: Any
    s: float
    newton_iterations: int


def _weights(options: ContinuationOptions, size: int) -> NDArray[np.float64]:
    if options.weights is None:
        return np.ones(size)
    w = np.asarray(options.weights, dtype=float)
    if w.shape != (size,):
        raise InputError(f"weights must have {size} entries, got {w.shape}")
    return w


def tangent_of(jacobian: NDArray[np.float64], previous: NDArray[np.float64] | None,
               w: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit (weighted) tangent: the null vector of the n x (n+1) Jacobian, oriented along
    ``previous`` (or with a positive last component when there is none)."""
    n = jacobian.shape[0]
    guide = previous if previous is not None else np.eye(n + 1)[-1]
    system = np.vstack([jacobian, guide * w * w])
    rhs = np.zeros(n + 1)
    rhs[-1] = 1.0
    try:
        t = np.linalg.solve(system, rhs)
    except np.linalg.LinAlgError:
        t = np.linalg.svd(jacobian)[2][-1]
    t = t / np.linalg.norm(w * t)
    if float(np.dot(w * w * t, guide)) < 0:
        t = -t
    return t


def correct(problem: ZeroProblem, y_pred: NDArray[np.float64], anchor: NDArray[np.float64],
            direction: NDArray[np.float64], ds: float, options: ContinuationOptions
            ) -> tuple[NDArray[np.float64], Evaluation, int]:
    """Newton on F(y) = 0, <direction, y - anchor>_W = ds from y_pred.

    Raises
    ------
    ConvergenceError
        If Newton does not converge (or the problem's evaluation fails).
    """
    w2 = _weights(options, y_pred.size) ** 2
    y = y_pred.copy()
    history = []
    for iteration in range(options.max_newton + 1):
        try:
            ev = problem.evaluate(y)
        except (IntegrationError, InputError, ConvergenceError) as exc:
            raise ConvergenceError(f"corrector evaluation failed: {exc}") from exc
        norm = problem.residual_norm(y, ev.residual)
        arc = float(np.dot(w2 * direction, y - anchor)) - ds
        history.append(norm)
        if norm < options.tol and abs(arc) < 1e-9 * max(1.0, abs(ds)):
            return y, ev, iteration
        if iteration == options.max_newton or not np.isfinite(norm):
            break
        system = np.vstack([ev.jacobian, w2 * direction])
        rhs = -np.concatenate([ev.residual, [arc]])
        try:
            y = y + np.linalg.solve(system, rhs)
        except np.linalg.LinAlgError as exc:
            raise ConvergenceError(f"singular corrector system: {exc}") from None
    raise ConvergenceError("corrector did not converge: residuals "
                           + ", ".join(f"{r:.1e}" for r in history))


def continue_branch(problem: ZeroProblem, start: BranchPoint, *,
                    options: ContinuationOptions = ContinuationOptions(),
                    stop: Callable[[list[BranchPoint]], Ending | None] = lambda points: None,
                    on_point: Callable[[BranchPoint], None] = lambda point: None,
                    accept: Callable[[BranchPoint, BranchPoint], bool] = lambda last, new: True,
                    ) -> tuple[list[BranchPoint], Ending]:
    """Follow the branch from ``start`` along its tangent until ``stop`` returns an ending.

    ``accept(last, new)`` may reject a corrected point (it is then treated like a failed
    corrector: the step is halved), e.g. a jump onto another solution family.
    Returns the points and how the branch ended (from ``stop``, or
    :attr:`EndReason.STEP_TOO_SMALL` / :attr:`EndReason.MAX_POINTS`).
    """
    w = _weights(options, start.y.size)
    points = [start]
    on_point(start)
    ds = options.ds
    failure = ""
    creeping = 0  # consecutive points taken at steps near the smallest
    while len(points) < options.max_points:
        last = points[-1]
        try:
            y, ev, iterations = correct(problem, last.y + ds * last.tangent, last.y,
                                        last.tangent, ds, options)
            t = tangent_of(ev.jacobian, last.tangent, w)
            if float(np.dot(w * w * t, last.tangent)) < 0.5 and ds > 16 * options.ds_min:
                raise ConvergenceError("tangent turned by more than 60 degrees")
            if not accept(last, BranchPoint(y, t, ev.data, last.s + ds, iterations)):
                raise ConvergenceError("corrected point rejected (jump to another branch)")
        except ConvergenceError as exc:
            failure = str(exc)
            ds *= 0.5
            if ds < options.ds_min:
                return points, Ending(
                    EndReason.STEP_TOO_SMALL,
                    f"step size fell below ds_min = {options.ds_min:g} at "
                    f"y = {np.array2string(last.y, precision=6)} (last failure: {failure})")
            continue
        point = BranchPoint(y, t, ev.data, last.s + ds, iterations)
        points.append(point)
        on_point(point)
        ending = stop(points)
        if ending is not None:
            return points, ending
        if len(points) > SLOW_WINDOW and point.s - points[-SLOW_WINDOW].s < \
                SLOW_WINDOW * SLOW_FRACTION * options.ds_max:
            # steps a thousandth of ds_max on average over hundreds of points: the branch
            # has stalled in slow motion (correctors that converge only for tiny steps)
            return points, Ending(
                EndReason.STEP_TOO_SMALL,
                f"the last {SLOW_WINDOW} steps averaged below {SLOW_FRACTION:g} ds_max "
                f"(slow correctors) at y = {np.array2string(points[-1].y, precision=6)}")
        creeping = creeping + 1 if ds <= 16 * options.ds_min else 0
        if creeping >= _MAX_CREEP:
            # correctors that converge, but only slowly, at the smallest step: the branch
            # creeps towards a singular point (a corner where a multiplier grows without
            # bound) and would use up its point budget there
            return points, Ending(
                EndReason.STEP_TOO_SMALL,
                f"{creeping} steps in a row within 16 ds_min = {16 * options.ds_min:g} "
                "(slow correctors) "
                f"at y = {np.array2string(points[-1].y, precision=6)}")
        if iterations <= 2:
            ds = min(ds * 1.5, options.ds_max)
        elif iterations >= 5:
            ds = max(ds * 0.6, options.ds_min)
    return points, Ending(EndReason.MAX_POINTS, f"reached max_points = {options.max_points}")


def locate_on_step(problem: ZeroProblem, a: BranchPoint, b: BranchPoint,
                   test: Callable[[BranchPoint], float], *,
                   options: ContinuationOptions = ContinuationOptions(),
                   xtol: float = 1e-10, max_iter: int = 60) -> BranchPoint:
    """The point between branch points a and b where ``test`` changes sign, by bisection on
    the arclength from a (each trial is a corrected point on the branch).

    ``test`` receives a BranchPoint (with its tangent). Returns the located point (the end of
    the final bracket on which the test has the sign of b).
    """
    w = _weights(options, a.y.size)
    ds_total = b.s - a.s
    f_a = test(a)
    lo, hi = 0.0, ds_total
    best = b
    for _ in range(max_iter):
        if hi - lo <= xtol * max(1.0, abs(ds_total)):
            break
        mid = 0.5 * (lo + hi)
        try:
            y, ev, iterations = correct(problem, a.y + mid * a.tangent, a.y, a.tangent, mid,
                                        options)
        except ConvergenceError:
            break
        point = BranchPoint(y, tangent_of(ev.jacobian, a.tangent, w), ev.data, a.s + mid,
                            iterations)
        f_mid = test(point)
        if np.sign(f_mid) == np.sign(f_a) and f_mid != 0:
            lo = mid
        else:
            hi = mid
            best = point
    return best
