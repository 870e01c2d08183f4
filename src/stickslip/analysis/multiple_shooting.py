"""Multiple shooting of hybrid periodic orbits, with a phase condition that follows the orbit.

Single shooting solves phi_T(x0) = x0 with the monodromy M in its Jacobian. On a strongly
unstable cycle (the Hopf-born cycles of ``oilwell-4dof`` have a multiplier of about 1500) the
map x0 -> phi_T(x0) is so expansive that Newton's basin shrinks with 1/|mu_max| and
pseudo-arclength creeps. Multiple shooting splits the period into m segments of fixed
fractions theta_k (sum 1) and solves for the states x_1, ..., x_m at their starts::

    phi_{theta_k T}(x_k) - x_{k+1} = 0,   k = 1..m  (x_{m+1} = x_1)
    <f_ref, x_1 - x_ref> = 0                        (phase condition)

with the block-cyclic Jacobian [M_k at (k, k), -I at (k, k+1), theta_k f(x_{k+1}) in the T
column, d phi / dp in the p column]; each M_k is a segment monodromy with its saltation jumps,
growing only like |mu_max|^(1/m) (Ascher, Mattheij & Russell, *Numerical Solution of Boundary
Value Problems for ODEs*, SIAM 1995, ch. 4; for hybrid orbits Dankowicz & Schilder, *Recipes
for Continuation*, SIAM 2013, ch. 9). The Floquet multipliers come from the segment monodromies
by the periodic method (:mod:`stickslip.analysis.floquet`), never from their product.

Segment boundaries lie at equal fractions of the period, each moved to the middle of the
nearest stretch in which every inertia slips and no event is near (a boundary inside a stick
phase would put a state on omega = 0, where the mode is not a function of the state); the
number is chosen from the largest multiplier (each segment grows by at most about 10) or set
by the user.

Phase condition: the plane through the previous orbit's x_1 orthogonal to the flow there
(the moving Poincare section of AUTO-style continuation, the integral phase condition
restricted to one point), renewed at every accepted point (:meth:`accept`), so that x_1
follows one point of the orbit from step to step instead of a maximum of a speed, which can
jump between the maxima of a multi-peak cycle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .._codes import STICK
from ..errors import ConvergenceError, InputError
from ..model import CompiledModel
from ..paths import ParameterPath
from ..rig import Rig
from ..simulation.flow import Flow, FlowResult
from ..system import SystemLike, as_rig
from .continuation import Evaluation
from .periodic import PeriodicOrbit, ShootingOptions, orbit_from_flow

#: growth of one segment's monodromy aimed at when the number of segments is automatic
SEGMENT_GROWTH = 10.0
#: most segments chosen automatically
MAX_AUTO_SEGMENTS = 32


def segments_for(multipliers: NDArray[np.complex128]) -> int:
    """Segments so that each grows by about :data:`SEGMENT_GROWTH` at most: ceil(log
    |mu_max| / log 10) + 1, at least 2."""
    largest = float(np.nanmax(np.abs(multipliers))) if multipliers.size else 1.0
    if not math.isfinite(largest) or largest <= SEGMENT_GROWTH:
        return 2
    count = math.ceil(math.log(largest) / math.log(SEGMENT_GROWTH)) + 1
    return int(min(max(count, 2), MAX_AUTO_SEGMENTS))


def slip_intervals(result: FlowResult, n_inertias: int, period: float
                   ) -> list[tuple[float, float]]:
    """Stretches of [0, period] in which no inertia sticks [s] (from a run that starts in
    slip)."""
    stuck: list[tuple[float, float]] = []
    for j in range(n_inertias):
        start: float | None = None
        for t, info in zip(result.event_times, result.event_info, strict=True):
            if int(info[0]) != j:
                continue
            if int(info[2]) == STICK:
                start = float(t)
            elif int(info[1]) == STICK and start is not None:
                stuck.append((start, float(t)))
                start = None
        if start is not None:
            stuck.append((start, period))
    stuck.sort()
    free: list[tuple[float, float]] = []
    t = 0.0
    for a, b in stuck:
        if a > t:
            free.append((t, a))
        t = max(t, b)
    if t < period:
        free.append((t, period))
    return free


def segment_fractions(result: FlowResult, n_inertias: int, period: float, count: int
                      ) -> tuple[float, ...]:
    """Fractions theta_k of the period (sum 1) for ``count`` segments starting at 0: the
    boundaries k T / count moved into the nearest stretch where every inertia slips, at
    least 1 % of the period from any event."""
    if count < 1:
        raise InputError(f"the number of segments must be >= 1, not {count}")
    events = np.asarray(result.event_times, dtype=float)
    margin = 0.01 * period
    free = [(a + margin, b - margin) for a, b in slip_intervals(result, n_inertias, period)
            if b - a > 2 * margin]
    bounds = [0.0]
    for k in range(1, count):
        target = k * period / count
        best = None
        for a, b in free:
            if a <= target <= b:
                candidate = target
            else:
                candidate = a if target < a else b
            # keep clear of mode changes that do not bound a stick phase (reversals)
            if events.size and np.min(np.abs(events - candidate)) < margin:
                candidate = 0.5 * (a + b)
            if best is None or abs(candidate - target) < abs(best - target):
                best = candidate
        if best is not None and bounds[-1] + margin < best < period - margin:
            bounds.append(float(best))
    bounds.append(period)
    return tuple(float(b - a) / period for a, b in zip(bounds[:-1], bounds[1:], strict=True))


class MultipleShootingProblem:
    """The multiple-shooting residual with the continuation parameter as unknown:
    y = (x_1, ..., x_m, T, p).

    Parameters
    ----------
    rig : Rig
    parameter : str or ParameterPath
        The continuation parameter (the input or any path, then at the fixed input ``u``).
    u : float or None
    fractions : sequence of float
        Segment durations as fractions of the period (sum 1).
    reference : array (2N - 1,)
        The point x_ref the phase plane passes through (renewed by :meth:`accept`).
    value : float
        The parameter's value at the reference orbit.
    options : ShootingOptions
    """

    shooting = "multiple"

    def __init__(self, rig: Rig, parameter: str | ParameterPath, u: float | None,
                 fractions: Sequence[float], reference: NDArray[np.float64], value: float,
                 options: ShootingOptions = ShootingOptions()) -> None:
        self.path = ParameterPath.on(rig, parameter)
        if not self.path.is_input and u is None:
            raise InputError(f"continuation in {self.path.name} needs a fixed input u")
        theta = np.asarray(fractions, dtype=float)
        if theta.ndim != 1 or theta.size < 1 or np.any(theta <= 0) or \
                abs(float(theta.sum()) - 1.0) > 1e-12:
            raise InputError(f"segment fractions must be positive and sum to 1, got "
                             f"{list(fractions)}")
        self.rig = rig
        self.parameter = self.path.name
        self.u = u
        self.options = options
        self.fractions = theta
        model = CompiledModel.of(rig)
        self.n_x = model.n_x
        self.n_inertias = model.n
        self.monitored = model.monitored
        self.monitor = model.omega_index(model.monitored)
        self.m = int(theta.size)
        self.reference = np.asarray(reference, dtype=float).copy()
        self.normal = self._flow_direction(self.reference, float(value))
        self._last_events: NDArray[np.float64] | None = None
        self.crowded = False

    @property
    def size(self) -> int:
        """Unknowns: m states, the period and the parameter."""
        return self.m * self.n_x + 2

    def flow_at(self, p: float) -> Flow:
        rig, u = self.path.set(self.rig, self.u, p)
        return Flow(rig, u, self.options.solver)

    def _flow_direction(self, x: NDArray[np.float64], p: float) -> NDArray[np.float64]:
        f = self.flow_at(p).vector_field(x)
        norm = float(np.linalg.norm(f))
        if not norm > 0:
            raise ConvergenceError("the flow vanishes at the phase condition's point (an "
                                   "equilibrium)")
        return f / norm

    def accept(self, y: NDArray[np.float64]) -> None:
        """Move the phase plane to the accepted orbit's x_1 (orthogonal to the flow there),
        and note whether a mode change came within 1 % of the period of a segment boundary
        on it (:attr:`crowded`: the boundaries should be placed again)."""
        self.reference = y[:self.n_x].copy()
        self.normal = self._flow_direction(self.reference, float(y[-1]))
        events = self._last_events
        if events is not None and events.size:
            period = float(y[-2])
            bounds = np.cumsum(self.fractions)[:-1] * period
            gaps = np.abs(events[:, None] - bounds[None, :])
            self.crowded = bool(gaps.size and np.min(gaps) < 0.01 * period)

    def states(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        return y[:self.m * self.n_x].reshape(self.m, self.n_x)

    def y_from_orbit(self, x0: NDArray[np.float64], period: float, p: float
                     ) -> NDArray[np.float64]:
        """y for the orbit through x0 (x_1 = x0, the others by integration)."""
        flow = self.flow_at(p)
        xs = [np.asarray(x0, dtype=float)]
        modes = None
        for theta in self.fractions[:-1]:
            run = flow.evolve(xs[-1], theta * period, modes0=modes)
            xs.append(run.x)
            modes = run.modes
        return np.concatenate([*xs, [period, p]])

    def _segments(self, flow: Flow, xs: NDArray[np.float64], period: float,
                  with_var: bool) -> list[FlowResult]:
        runs = []
        for k in range(self.m):
            tau = self.fractions[k] * period
            if with_var:
                run = flow.evolve_with_monodromy(xs[k], tau, record_extrema=True)
            else:
                run = flow.evolve(xs[k], tau)
            runs.append(run)
        return runs

    def evaluate(self, y: NDArray[np.float64]) -> Evaluation:
        nx, m = self.n_x, self.m
        xs = self.states(y)
        period, p = float(y[-2]), float(y[-1])
        if not period > 0:
            raise ConvergenceError(f"the period left (0, inf): T = {period:g} s")
        flow = self.flow_at(p)
        runs = self._segments(flow, xs, period, True)
        residual = np.empty(m * nx + 1)
        jac = np.zeros((m * nx + 1, m * nx + 2))
        for k, run in enumerate(runs):
            assert run.monodromy is not None and run.dx_du is not None
            nxt = (k + 1) % m
            if k < m - 1 and any(mode == STICK for mode in run.modes):
                raise ConvergenceError(f"a stick phase reached the start of segment {k + 2}"
                                       " (its boundary must lie in slip)")
            rows = slice(k * nx, (k + 1) * nx)
            residual[rows] = run.x - xs[nxt]
            jac[rows, k * nx:(k + 1) * nx] = run.monodromy
            jac[rows, nxt * nx:(nxt + 1) * nx] -= np.eye(nx)
            jac[rows, m * nx] = self.fractions[k] * flow.vector_field(run.x, run.modes)
            if self.path.is_input:
                jac[rows, m * nx + 1] = run.dx_du
        if not self.path.is_input:
            jac[:m * nx, m * nx + 1] = self._parameter_derivative(xs, period, p)
        residual[m * nx] = float(self.normal @ (xs[0] - self.reference))
        jac[m * nx, :nx] = self.normal
        orbit = self._orbit(flow, xs, period, p, runs, residual)
        offsets = np.concatenate([[0.0], np.cumsum(self.fractions)[:-1] * period])
        self._last_events = np.concatenate([r.event_times + off for r, off in
                                            zip(runs, offsets, strict=True)])
        return Evaluation(residual, jac, orbit)

    def _parameter_derivative(self, xs: NDArray[np.float64], period: float, p: float
                              ) -> NDArray[np.float64]:
        """d(segment ends)/dp by central differences (parameters other than the input)."""
        h = 1e-6 * max(abs(p), 1e-3)
        ends = []
        for q in (p + h, p - h):
            runs = self._segments(self.flow_at(q), xs, period, False)
            ends.append(np.concatenate([run.x for run in runs]))
        return (ends[0] - ends[1]) / (2 * h)

    def _orbit(self, flow: Flow, xs: NDArray[np.float64], period: float, p: float,
               runs: list[FlowResult], residual: NDArray[np.float64]) -> PeriodicOrbit:
        """The orbit record: the segments' runs joined into one period from x_1, the
        multipliers from the segment monodromies by the periodic method."""
        joined = join_runs(runs, self.fractions * period)
        orbit = orbit_from_flow(p, xs[0], period, joined,
                                residual=self.residual_norm(np.empty(0), residual),
                                parameter=self.parameter, monitored=self.monitored,
                                inertias=self.n_inertias,
                                segment_monodromies=[r.monodromy for r in runs
                                                     if r.monodromy is not None])
        return orbit

    def residual_norm(self, y: NDArray[np.float64], residual: NDArray[np.float64]) -> float:
        """Largest continuity error relative to 1 + |x| (of the state it should reach), and
        the phase condition's distance from the plane [state units]."""
        nx, m = self.n_x, self.m
        gaps = residual[:m * nx]
        if y.size:
            scale = 1.0 + np.abs(np.roll(self.states(y), -1, axis=0).ravel())
        else:
            scale = np.ones(m * nx)
        return float(max(np.max(np.abs(gaps) / scale), abs(residual[m * nx])))


def join_runs(runs: Sequence[FlowResult], durations: NDArray[np.float64]) -> FlowResult:
    """One FlowResult for consecutive runs (events and extrema shifted to the time of the
    whole, the monodromy and d x / d u composed, the top's angle summed)."""
    offsets = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
    mono = None
    dx_du = None
    if all(r.monodromy is not None and r.dx_du is not None for r in runs):
        mono = np.eye(runs[0].x.size)
        dx_du = np.zeros(runs[0].x.size)
        for r in runs:
            assert r.monodromy is not None and r.dx_du is not None
            mono = r.monodromy @ mono
            dx_du = r.monodromy @ dx_du + r.dx_du
    def cat(name: str, shift: bool) -> NDArray[np.float64]:
        parts = [getattr(r, name) + (off if shift else 0.0) for r, off in
                 zip(runs, offsets, strict=True) if getattr(r, name).size]
        if not parts:
            return getattr(runs[0], name)
        return np.concatenate(parts, axis=0)
    counters: dict[str, int] = {}
    for r in runs:
        for key, value in r.counters.items():
            counters[key] = counters.get(key, 0) + int(value)
    last = runs[-1]
    return FlowResult(last.x, last.modes, mono, dx_du, cat("event_times", True),
                      cat("event_info", False).astype(np.int32),
                      cat("extrema_times", True), cat("extrema_values", False),
                      cat("extrema_info", False).astype(np.int32), counters,
                      theta_u=float(sum(r.theta_u for r in runs)),
                      t_final=float(np.sum(durations)))


def find_periodic_orbit_multiple(params: SystemLike, u: float, x0: NDArray[np.float64],
                                 period: float, *, segments: int | None = None,
                                 reference: NDArray[np.float64] | None = None,
                                 options: ShootingOptions = ShootingOptions()
                                 ) -> PeriodicOrbit:
    """Newton's method for a periodic orbit at the input u by multiple shooting, from a guess
    (x0 (2N - 1 states), period [s]); the phase plane passes through ``reference`` (default
    x0) orthogonal to the flow there, so the orbit's x_1 is where the orbit crosses that
    plane.

    ``segments`` defaults to :func:`segments_for` of the guess's multipliers (one run of the
    monodromy over the guessed period).

    Raises
    ------
    ConvergenceError
        If Newton does not converge in ``options.max_iterations`` (with the residual
        history).
    """
    rig = as_rig(params)
    flow = Flow(rig, u, options.solver)
    x = np.asarray(x0, dtype=float).copy()
    probe = flow.evolve_with_monodromy(x, float(period))
    assert probe.monodromy is not None
    count = segments if segments is not None else segments_for(
        np.asarray(np.linalg.eigvals(probe.monodromy), dtype=complex))
    fractions = segment_fractions(probe, flow.model.n, float(period), int(count))
    plane = x if reference is None else np.asarray(reference, dtype=float)
    problem = MultipleShootingProblem(rig, "input", None, fractions, plane, float(u), options)
    y = problem.y_from_orbit(x, float(period), float(u))
    history = []
    for iteration in range(options.max_iterations + 1):
        ev = problem.evaluate(y)
        norm = problem.residual_norm(y, ev.residual)
        history.append(norm)
        if norm < options.tol:
            orbit: PeriodicOrbit = ev.data
            return orbit.__class__(**{**orbit.__dict__, "newton_iterations": iteration,
                                      "residual_history": tuple(history)})
        if iteration == options.max_iterations:
            break
        step = np.linalg.solve(ev.jacobian[:, :-1], -ev.residual)
        y = y.copy()
        y[:-1] += step
    raise ConvergenceError(f"multiple shooting at input {u:g} did not converge in "
                           f"{options.max_iterations} Newton iterations; residuals "
                           + ", ".join(f"{r:.2e}" for r in history))
