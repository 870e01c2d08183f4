"""The pseudo-arclength core on problems with known folds (closed forms), independent of the
drill-string model: fold location, tangent orientation, end reasons, both directions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stickslip.analysis.continuation import (
    BranchPoint,
    ContinuationOptions,
    Evaluation,
    continue_branch,
    locate_on_step,
    tangent_of,
)
from stickslip.vocabulary import Ending, EndReason


class Cubic:
    """F(x, p) = x^3 - x + p: an S-shaped branch p = x - x^3 with folds where 1 - 3x^2 = 0,
    i.e. at x = -+1/sqrt(3), p = -+2/(3 sqrt(3)) (closed form, p = x - x^3 there)."""

    def evaluate(self, y):
        x, p = y
        return Evaluation(np.array([x ** 3 - x + p]), np.array([[3 * x * x - 1.0, 1.0]]))

    def residual_norm(self, y, residual):
        return float(abs(residual[0]))


class Circle:
    """F(x, p) = x^2 + p^2 - 1: folds in p at (x, p) = (0, +-1) (closed form)."""

    def evaluate(self, y):
        x, p = y
        return Evaluation(np.array([x * x + p * p - 1.0]), np.array([[2 * x, 2 * p]]))

    def residual_norm(self, y, residual):
        return float(abs(residual[0]))


def _start(problem, y0, direction):
    y0 = np.asarray(y0, dtype=float)
    ev = problem.evaluate(y0)
    return BranchPoint(y0, tangent_of(ev.jacobian, np.asarray(direction, float), np.ones(2)),
                       None, 0.0, 0)


def _folds(problem, points, options):
    found = []
    for a, b in zip(points[:-1], points[1:], strict=False):
        if a.tangent[1] * b.tangent[1] < 0:
            found.append(locate_on_step(problem, a, b, lambda pt: float(pt.tangent[1]),
                                        options=options, xtol=1e-12))
    return found


def _stop_outside(limit):
    def stop(points):
        if abs(points[-1].y[0]) > limit:
            return Ending(EndReason.LEFT_RANGE, f"|x| > {limit}")
        return None
    return stop


def test_cubic_folds_at_the_closed_form_values():
    problem, options = Cubic(), ContinuationOptions(ds=0.05, ds_max=0.1, tol=1e-13)
    start = _start(problem, (-1.5, -(-1.5) ** 3 + -1.5), (1.0, 0.0))
    points, ending = continue_branch(problem, start, options=options, stop=_stop_outside(1.5))
    assert ending.reason is EndReason.LEFT_RANGE
    folds = _folds(problem, points, options)
    x_star = 1.0 / math.sqrt(3.0)
    p_star = 2.0 / (3.0 * math.sqrt(3.0))
    assert len(folds) == 2
    np.testing.assert_allclose([f.y[0] for f in folds], [-x_star, x_star], atol=1e-7)
    np.testing.assert_allclose([f.y[1] for f in folds], [-p_star, p_star], atol=1e-10)
    for point in points:  # every corrected point solves the problem
        assert abs(point.y[0] ** 3 - point.y[0] + point.y[1]) < 1e-12


def test_tangents_keep_their_orientation_through_a_fold():
    problem, options = Cubic(), ContinuationOptions(ds=0.05, ds_max=0.1, tol=1e-13)
    start = _start(problem, (-1.5, -(-1.5) ** 3 + -1.5), (1.0, 0.0))
    points, _ = continue_branch(problem, start, options=options, stop=_stop_outside(1.5))
    # x increases monotonically along the whole S although p turns twice
    assert np.all(np.diff([p.y[0] for p in points]) > 0)
    assert all(float(np.dot(a.tangent, b.tangent)) > 0.5
               for a, b in zip(points[:-1], points[1:], strict=False))


def test_circle_folds_and_both_directions_give_the_same_points():
    problem = Circle()
    options = ContinuationOptions(ds=0.05, ds_max=0.05, tol=1e-13, max_points=60)
    runs = []
    for direction in (1.0, -1.0):
        start = _start(problem, (1.0, 0.0), (0.0, direction))
        points, ending = continue_branch(problem, start, options=options)
        assert ending.reason is EndReason.MAX_POINTS
        runs.append(points)
        folds = _folds(problem, points, options)
        assert len(folds) >= 1
        np.testing.assert_allclose(abs(folds[0].y[1]), 1.0, atol=1e-12)
        assert abs(folds[0].y[0]) < 1e-5
    # the two directions trace the same circle (mirror images in p)
    up = np.array([p.y for p in runs[0][:20]])
    down = np.array([p.y for p in runs[1][:20]])
    np.testing.assert_allclose(np.hypot(up[:, 0], up[:, 1]), 1.0, atol=1e-12)
    np.testing.assert_allclose(up[:, 0], down[:, 0], atol=1e-9)
    np.testing.assert_allclose(up[:, 1], -down[:, 1], atol=1e-9)


def test_a_failing_corrector_ends_with_step_too_small():
    class Broken(Cubic):
        def evaluate(self, y):
            if y[0] > -1.0:
                from stickslip.errors import ConvergenceError
                raise ConvergenceError("no solution here")
            return super().evaluate(y)

    problem, options = Broken(), ContinuationOptions(ds=0.05, ds_max=0.1, ds_min=1e-4)
    start = _start(problem, (-1.5, -(-1.5) ** 3 + -1.5), (1.0, 0.0))
    points, ending = continue_branch(problem, start, options=options)
    assert ending.reason is EndReason.STEP_TOO_SMALL
    assert "ds_min" in ending.message and points[-1].y[0] <= -1.0


def test_rejects_invalid_step_settings():
    with pytest.raises(ValueError, match="ds_min <= ds <= ds_max"):
        ContinuationOptions(ds=1.0, ds_max=0.1)
