"""Branch switching at a period doubling: onto the branch of cycles of twice the period.

At a flip of a cycle of period T (a Floquet multiplier at -1, eigenvector v of the monodromy
M) the shooting problem over 2T has two branches through the point (a pitchfork in the doubled
problem): the period-1 cycles, counted twice, with tangent t1, and the period-2 cycles, which
leave along (v, 0, 0) in (x0, T, p) (Kuznetsov, *Elements of Applied Bifurcation Theory*,
3rd ed., §10.3; Doedel, *Lecture notes on numerical analysis of nonlinear equations*, the
branch switching of AUTO at PD points). The first period-2 orbit solves the doubled shooting
equations with the condition <d, x0 - x0_PD> = h on the states, d the part of v orthogonal to
the states' part of t1, so that the corrector does not return to the period-1 branch: that
meets the hyperplane only at a distance of order sqrt(h) in the parameter, the period-2 branch
at order h^2. v is moved onto the phase condition's
section along the flow (a shift of the start along the orbit), and the converged orbit is
checked not to be the period-1 cycle: half its period must not close it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ConvergenceError, InputError
from ..system import SystemLike, as_rig
from .continuation import ContinuationOptions, correct, tangent_of
from .cycle_branch import CycleProblem
from .periodic import PeriodicOrbit, ShootingOptions, section_modes, state_at_section
from .special_points import SpecialPoint


@dataclass(frozen=True, eq=False)
class PeriodTwoStart:
    """The first orbit of a period-2 branch and the direction to follow it in.

    Attributes
    ----------
    orbit : PeriodicOrbit
        A converged orbit of period about 2 T near the flip.
    direction : array
        In y = (x0, T, p): away from the flip.
    critical_vector : array (2N - 1,)
        The eigenvector of the monodromy for the multiplier nearest -1, on the section.
    separation : float
        max |phi_{T/2}(x0) - x0| of the new orbit (its half period does not close it) [rad,
        rad/s].
    """

    orbit: PeriodicOrbit
    direction: NDArray[np.float64]
    critical_vector: NDArray[np.float64]
    separation: float


def period_two_start(params: SystemLike, point: SpecialPoint, *, parameter: str = "u",
                     u: float | None = None, shooting: ShootingOptions = ShootingOptions(),
                     continuation: ContinuationOptions = ContinuationOptions(),
                     relative_step: float = 3e-4) -> PeriodTwoStart:
    """The period-2 orbit next to the period doubling ``point`` (a ``period_doubling``
    special point of a cycle branch, with its ``x0`` and ``period`` in ``info``).

    ``relative_step`` sets h, the offset along the critical vector, relative to the cycle's
    amplitude of the monitored speed.

    Raises
    ------
    InputError
        If the point carries no orbit (``x0``, ``period``).
    ConvergenceError
        If no period-2 orbit is found (the corrector fails or falls back onto the period-1
        cycle).
    """
    if "x0" not in point.info or "period" not in point.info:
        raise InputError("the period-doubling point carries no orbit (info x0 and period)")
    rig = as_rig(params)
    problem = CycleProblem(rig, parameter, u, shooting)
    nx = problem.n_x
    period = float(point.info["period"])
    # the point may come from multiple shooting, whose x0 lies on a plane: carry it to the
    # section of single shooting used here
    x0 = state_at_section(problem.flow_at(point.value),
                          np.asarray(point.info["x0"], dtype=float), period)
    w = (np.ones(problem.size) if continuation.weights is None
         else np.asarray(continuation.weights, dtype=float))
    single = problem.evaluate(np.concatenate([x0, [period, point.value]]))
    monodromy = single.jacobian[:nx, :nx] + np.eye(nx)
    values, vectors = np.linalg.eig(monodromy)
    k = int(np.argmin(np.abs(values + 1.0)))
    if abs(values[k].imag) > 1e-9 or abs(values[k] + 1.0) > 1e-2:
        raise ConvergenceError(f"no multiplier at -1 at the period doubling (nearest "
                               f"{values[k]:.6g}): not a smooth flip to switch at")
    v = vectors[:, k].real
    flow = problem.flow_at(point.value)
    f = flow.vector_field(x0, section_modes(flow, x0))
    grad = single.jacobian[nx, :nx]
    if abs(grad @ f) > 0:
        v = v - (grad @ v) / (grad @ f) * f  # back onto the section along the orbit
    v = v / np.max(np.abs(v))
    # the constraint's direction: v made orthogonal to the period-1 branch's direction, in
    # the states alone (neither the period nor the parameter, whose weight in the
    # continuation metric may be tiny, enters it)
    t1 = tangent_of(single.jacobian, None, w)[:nx]
    d = v.copy()
    if float(np.dot(t1, t1)) > 0:
        d = d - float(np.dot(d, t1)) / float(np.dot(t1, t1)) * t1
    d = d / np.linalg.norm(d)
    direction = np.concatenate([d, [0.0, 0.0]])
    tangent = np.concatenate([v, [0.0, 0.0]]) / float(np.dot(d, v))  # <direction, .> = 1
    y_flip = np.concatenate([x0, [2.0 * period, point.value]])
    # the predictor moves the states by relative_step times the amplitude at most
    h = relative_step * max(float(single.data.amplitude), 1e-9) / float(
        np.max(np.abs(tangent)))
    failures = []
    for sign in (1.0, -1.0):
        try:
            # predictor along the period-2 tangent (v, 0, 0); the corrector holds
            # <d, x0 - x0_flip> = h, d the part of v orthogonal to the period-1 branch
            y, ev, _ = correct(problem, y_flip + sign * h * tangent, y_flip,
                               sign * direction, h, continuation)
        except ConvergenceError as exc:
            failures.append(str(exc))
            continue
        half = problem.flow_at(float(y[-1])).evolve(y[:nx], 0.5 * float(y[nx])).x
        separation = float(np.max(np.abs(half - y[:nx])))
        scale = 1e3 * shooting.tol * (1.0 + float(np.max(np.abs(y[:nx]))))
        if not separation > scale:
            failures.append(f"fell back onto the period-1 cycle (half-period gap "
                            f"{separation:.1e})")
            continue
        return PeriodTwoStart(ev.data, y - y_flip, v, separation)
    raise ConvergenceError(f"no period-2 orbit found at the period doubling at "
                           f"{parameter} = {point.value:.10g}: " + "; ".join(failures))


def half_period_gap(params: SystemLike, orbit: PeriodicOrbit, *, parameter: str = "u",
                    u: float | None = None, shooting: ShootingOptions = ShootingOptions()
                    ) -> float:
    """max |phi_{T/2}(x0) - x0| of an orbit [rad, rad/s]: zero for a period-1 cycle counted
    twice, of the order of the period-2 orbit's splitting otherwise."""
    problem = CycleProblem(as_rig(params), parameter, u, shooting)
    flow = problem.flow_at(orbit.value)
    half = flow.evolve(orbit.x0, 0.5 * orbit.period).x
    gap = float(np.max(np.abs(half - orbit.x0)))
    return gap if math.isfinite(gap) else math.nan
