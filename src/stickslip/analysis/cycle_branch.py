"""Branches of periodic orbits, followed through the onset and end of stick-slip.

The unknowns are y = (alpha0, omega_u0, omega_l0, T, p) with p the continuation parameter (the
input voltage ``u`` by default, or any field of :class:`~stickslip.Parameters`). The shooting
residual of :mod:`stickslip.analysis.periodic` is the zero problem; the exact event-driven flow
supplies the monodromy with saltation jumps, so a branch crosses from cycles without stick to
stick-slip cycles without the user fixing any sequence of stick and slip segments.

Special points found along a branch (sign changes of test functions between consecutive
points, then bisection on the arclength):

``grazing``
    The orbit's minimum of omega_l touches zero (test: min omega_l without stick, minus the
    stick duration with stick; continuous and zero at the touching).
``discontinuous_fold``
    A grazing at which the branch turns back in p (du/ds changes sign at the non-smooth
    point) and a multiplier jumps through the unit circle: the paper's points D and E.
``fold_cycle``
    A smooth turning point (du/ds = 0 without grazing).
``period_doubling``, ``torus``
    A real non-trivial multiplier crosses -1; a complex pair crosses the unit circle
    (Neimark-Sacker).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._compat import deprecated_function, warn_renamed
from .._result import ResultBase
from ..errors import ConvergenceError, InputError, IntegrationError
from ..model import CompiledModel
from ..paths import ParameterPath
from ..rig import Rig
from ..simulation.flow import Flow
from ..system import SystemLike, as_rig
from ..vocabulary import Ending, EndReason, PointKind
from .chain import Chain
from .continuation import (
    SLOW_FRACTION,
    SLOW_WINDOW,
    BranchPoint,
    ContinuationOptions,
    Evaluation,
    continue_branch,
    locate_on_step,
    tangent_of,
)
from .equilibria import equilibrium_velocity_near, equilibrium_velocity_slope
from .hopf import HopfPoint, hopf_start_guess
from .periodic import (
    PeriodicOrbit,
    ShootingOptions,
    orbit_from_flow,
    scaled_residual,
    section_value,
    shooting_system,
    state_at_section,
)
from .special_points import SpecialPoint

if TYPE_CHECKING:
    import pandas as pd


class CycleProblem:
    """Shooting residual of periodic orbits with the continuation parameter as unknown.

    Parameters
    ----------
    rig : Rig
    parameter : str or ParameterPath
        The continuation parameter: the input ``"u"`` / ``"input"`` or any path.
    u : float
        The input (voltage [V] on the reference set-up) when the parameter is not the input.
    options : ShootingOptions
    """

    def __init__(self, rig: Rig, parameter: str | ParameterPath = "u",
                 u: float | None = None, options: ShootingOptions = ShootingOptions()) -> None:
        self.path = ParameterPath.on(rig, parameter)
        if not self.path.is_input and u is None:
            raise InputError(f"continuation in {self.path.name} needs a fixed input voltage u")
        self.rig = rig
        self.parameter = self.path.name
        self.u = u
        self.options = options
        model = CompiledModel.of(rig)
        self.n_x = model.n_x
        self.monitored = model.monitored
        self.monitor = model.omega_index(model.monitored)

    def flow_at(self, p: float) -> Flow:
        rig, u = self.path.set(self.rig, self.u, p)
        return Flow(rig, u, self.options.solver)

    def evaluate(self, y: NDArray[np.float64]) -> Evaluation:
        nx = self.n_x
        x0, period, p = y[:nx], float(y[nx]), float(y[nx + 1])
        if not (period > 0 and x0[self.monitor] != 0):
            raise ConvergenceError(f"left the section's domain at y = {y.tolist()}")
        flow = self.flow_at(p)
        g, jac, dg_du, result, curvature = shooting_system(flow, x0, period)
        full = np.zeros((nx + 1, nx + 2))
        full[:, :nx + 1] = jac
        if self.path.is_input:
            full[:, nx + 1] = dg_du
        else:
            full[:, nx + 1] = self._parameter_derivative(x0, period, p)
        orbit = orbit_from_flow(p, x0, period, result, residual=scaled_residual(g, x0),
                                parameter=self.parameter, section_curvature=curvature,
                                monitored=self.monitored, inertias=flow.model.n)
        return Evaluation(g, full, orbit)

    def _parameter_derivative(self, x0: NDArray[np.float64], period: float, p: float
                              ) -> NDArray[np.float64]:
        """dG/dp by central differences (parameters other than the input)."""
        h = 1e-6 * max(abs(p), 1e-3)
        values = []
        for q in (p + h, p - h):
            flow = self.flow_at(q)
            values.append(np.concatenate([flow.evolve(x0, period).x,
                                          [section_value(flow, x0)]]))
        return (values[0] - values[1]) / (2 * h)

    def residual_norm(self, y: NDArray[np.float64], residual: NDArray[np.float64]) -> float:
        return scaled_residual(residual, y[:self.n_x])

    @property
    def size(self) -> int:
        """Unknowns of the continuation: the state, the period and the parameter."""
        return self.n_x + 2


@dataclass(frozen=True, eq=False)
class CycleBranch(ResultBase):
    """A branch of periodic orbits.

    Attributes
    ----------
    parameter : str
        The continuation parameter (``"u"`` or a parameter name).
    orbits : tuple of PeriodicOrbit
        In the order of continuation.
    special_points : tuple of SpecialPoint
        Located on the branch (their ``omega_l`` is the orbit's maximum of omega_l).
    start, end : str
        How the branch started and why it ended (in words).
    end_reason : EndReason
        Why it ended, as data (code compares this, never the words).
    period_multiple : int
        1 for a branch of cycles, 2 for the branch switched onto at a period doubling of a
        branch of multiple 1 (its orbits' periods are about twice those there), and so on.
    """

    parameter: str
    orbits: tuple[PeriodicOrbit, ...]
    special_points: tuple[SpecialPoint, ...]
    start: str
    end: str
    arclength: NDArray[np.float64] = field(repr=False, default_factory=lambda: np.empty(0))
    end_reason: EndReason = EndReason.MAX_POINTS
    period_multiple: int = 1

    @property
    def values(self) -> NDArray[np.float64]:
        """The parameter's value at every orbit."""
        return np.array([o.value for o in self.orbits])

    @property
    def u(self) -> NDArray[np.float64]:
        """Deprecated alias of :attr:`values`."""
        return self.values

    @property
    def omega_l_max(self) -> NDArray[np.float64]:
        return np.array([o.omega_l_max for o in self.orbits])

    @property
    def omega_l_min(self) -> NDArray[np.float64]:
        return np.array([o.omega_l_min for o in self.orbits])

    @property
    def stable(self) -> NDArray[np.bool_]:
        return np.array([o.stable for o in self.orbits])

    @property
    def sticks(self) -> NDArray[np.bool_]:
        return np.array([o.sticks for o in self.orbits])

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "cycle", "parameter": self.parameter, "start": self.start,
                "end": self.end, "end_reason": self.end_reason.value,
                "period_multiple": self.period_multiple,
                "points": [o.to_dict() for o in self.orbits],
                "special_points": [sp.to_dict() for sp in self.special_points]}

    def to_dataframe(self) -> pd.DataFrame:
        """One row per orbit: parameter value, omega_l min/max [rad/s], period [s], stick
        duration [s], stable, sticks, largest non-trivial multiplier modulus."""
        import pandas as pd

        return pd.DataFrame([{
            self.parameter: o.value, "omega_l_min": o.omega_l_min,
            "omega_l_max": o.omega_l_max, "period": o.period,
            "stick_duration": o.stick_duration_lower, "stable": o.stable, "sticks": o.sticks,
            "max_multiplier": float(np.max(np.abs(o.nontrivial_multipliers)))}
            for o in self.orbits])

    def summary(self) -> str:
        lines = [f"cycle branch in {self.parameter}: {len(self.orbits)} orbits, from "
                 f"{self.start or 'a given orbit'}; ended: {self.end}"]
        for sp in self.special_points:
            lines.append(f"  {sp.label or '-':<4}{sp.kind:<20}{sp.value:>14.8g}"
                         f"{sp.omega:>14.6g}  {sp.stability_change}")
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None) -> Any:
        """Max and min of omega_l along the branch (stable solid, unstable dashed)."""
        from ..plots.bifurcation import plot_cycle_branch

        return plot_cycle_branch(self, path)


# -- test functions -------------------------------------------------------------------------
def _du_ds(point: BranchPoint) -> float:
    return float(point.tangent[-1])


def _grazing(point: BranchPoint) -> float:
    return float(point.data.grazing_function)


def _period_doubling(point: BranchPoint) -> float:
    """det(M + I) over the non-trivial multipliers, prod (mu + 1): a complex pair gives
    |mu + 1|^2 > 0, so the sign changes exactly where a real multiplier passes -1 (also
    when pairs meet on the real axis and part, which the earlier test, undefined with any
    complex multiplier, could not follow: no flip of a rig with a complex pair was seen)."""
    mult = point.data.nontrivial_multipliers
    if not np.all(np.isfinite(mult)):
        return math.nan
    return float(np.prod(mult + 1.0).real)


def _neimark_sacker(point: BranchPoint) -> float:
    """The bialternate test prod_{i<j} (mu_i mu_j - 1) over the non-trivial multipliers: zero
    where a complex pair reaches the unit circle (mu conj(mu) = 1); also where two real
    multipliers have product 1 (a neutral saddle), which :func:`_torus_pair` rejects at the
    located point. Real for conjugate-closed spectra."""
    mult = point.data.nontrivial_multipliers
    if not np.all(np.isfinite(mult)):
        return math.nan
    i, j = _pairs(mult.size)
    return float(np.prod(mult[i] * mult[j] - 1.0).real)


@functools.lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Index pairs i < j of n multipliers (cached: the test runs at every branch point)."""
    i, j = np.triu_indices(n, 1)
    return i, j


def _torus_pair(orbit: PeriodicOrbit, tol: float = 1e-3) -> complex | None:
    """The complex multiplier (Im > 0) on the unit circle at a located torus point, or None
    (the test vanished for a neutral saddle: real mu_i mu_j = 1)."""
    mult = orbit.nontrivial_multipliers
    pair = mult[(mult.imag > 1e-9 * np.maximum(1.0, np.abs(mult)))
                & (np.abs(np.abs(mult) - 1.0) < tol)]
    return complex(pair[0]) if pair.size else None


def _changes_sign(test: Callable[[BranchPoint], float], a: BranchPoint, b: BranchPoint) -> bool:
    fa, fb = test(a), test(b)
    return bool(np.isfinite(fa) and np.isfinite(fb) and fa * fb < 0)


def _special_point(kind: str, at: BranchPoint, before: BranchPoint, after: BranchPoint
                   ) -> SpecialPoint:
    orbit: PeriodicOrbit = at.data
    words = {True: "stable", False: "unstable"}
    change = ""
    if before.data.stable != after.data.stable:
        change = f"{words[before.data.stable]} -> {words[after.data.stable]}"
    info: dict[str, Any] = {
        "omega_l_min": orbit.omega_l_min, "omega_l_max": orbit.omega_l_max,
        "period": orbit.period, "stick_duration": orbit.stick_duration_lower,
        "multipliers_before": [[m.real, m.imag] for m in before.data.multipliers],
        "multipliers_after": [[m.real, m.imag] for m in after.data.multipliers],
        "multipliers": [[m.real, m.imag] for m in orbit.multipliers],
        "parameter": orbit.parameter}
    if kind in (PointKind.PERIOD_DOUBLING, PointKind.TORUS):
        info["x0"] = orbit.x0.tolist()  # the orbit at the point, to switch branches there
    if kind == PointKind.PERIOD_DOUBLING:
        mult = orbit.nontrivial_multipliers
        critical = mult[int(np.argmin(np.abs(mult + 1.0)))]
        info["critical_multiplier"] = [critical.real, critical.imag]
        # a flip through a smooth crossing has the multiplier at -1; one that jumps through
        # -1 at a change of the orbit's sequence of events (a grazing of another phase) does
        # not, and is a non-smooth period doubling
        info["smooth"] = bool(abs(critical + 1.0) < 1e-3)
    if kind == PointKind.TORUS:
        pair = _torus_pair(orbit)
        if pair is not None:
            info["critical_multiplier"] = [pair.real, pair.imag]
            info["rotation_number"] = float(np.angle(pair) / (2.0 * np.pi))
    sticking = [p.data for p in (before, after) if p.data.sticks]
    if kind in (PointKind.DISCONTINUOUS_FOLD, PointKind.GRAZING) and len(sticking) == 1:
        # which side of the point the stick-slip cycles of the branch lie on, in increasing
        # value: the role of the point (the paper's D begins stick-slip, E ends it) whatever
        # the direction the branch was followed in
        info["stick_slip"] = "ends" if sticking[0].value < orbit.value else "begins"
    return SpecialPoint(kind, orbit.value, orbit.omega_l_max, "", change, info,
                        parameter=orbit.parameter)


def detect_special_points(problem: CycleProblem, a: BranchPoint, b: BranchPoint,
                          options: ContinuationOptions) -> list[tuple[SpecialPoint, BranchPoint]]:
    """Special points between consecutive branch points a and b, located by bisection, with
    the located branch points (to be inserted into the branch)."""
    found: list[tuple[SpecialPoint, BranchPoint]] = []
    turns = _changes_sign(_du_ds, a, b)
    if _changes_sign(_grazing, a, b):
        at = locate_on_step(problem, a, b, _grazing, options=options)
        kind = PointKind.DISCONTINUOUS_FOLD if turns else PointKind.GRAZING
        found.append((_special_point(kind, at, a, b), at))
    elif turns:
        at = locate_on_step(problem, a, b, _du_ds, options=options)
        found.append((_special_point(PointKind.FOLD_CYCLE, at, a, b), at))
    for kind, test in ((PointKind.PERIOD_DOUBLING, _period_doubling),
                       (PointKind.TORUS, _neimark_sacker)):
        if _changes_sign(test, a, b):
            at = locate_on_step(problem, a, b, test, options=options)
            if kind == PointKind.TORUS and _torus_pair(at.data) is None:
                continue  # a neutral saddle, not a torus
            found.append((_special_point(kind, at, a, b), at))
    return found


# -- starting and following branches ---------------------------------------------------------
def start_point(problem: CycleProblem, orbit: PeriodicOrbit, direction: NDArray[np.float64],
                options: ContinuationOptions) -> BranchPoint:
    """A branch point at a converged orbit with its tangent oriented along ``direction``.

    The orbit's continuation parameter is its ``u`` when the problem continues in u, else
    the problem's current value of the parameter."""
    same = problem.parameter == orbit.parameter or (
        problem.path.is_input and ParameterPath(orbit.parameter).is_input)
    p0 = orbit.value if same else problem.path.get(problem.rig, problem.u)
    y = np.concatenate([orbit.x0, [orbit.period, p0]])
    ev = problem.evaluate(y)
    w = np.ones(problem.size) if options.weights is None else np.asarray(options.weights)
    t = tangent_of(ev.jacobian, direction, w)
    return BranchPoint(y, t, ev.data, 0.0, orbit.newton_iterations)


def hopf_cycle(params: SystemLike, hopf: HopfPoint, *, amplitude: float = 1e-3,
               options: ShootingOptions = ShootingOptions(), parameter: str = "u",
               u: float | None = None, value: float | None = None
               ) -> tuple[PeriodicOrbit, NDArray[np.float64]]:
    """The small cycle born at a Hopf point, with an amplitude ``amplitude`` [rad/s] of the
    monitored speed (omega_l) about the equilibrium, and the direction of growing amplitude
    in y-space.

    Solves the shooting system plus the amplitude condition omega_l0 - omega_eq(p) =
    amplitude for (x0, T, p), from the first-order guess of the critical eigenvector; p is
    the input (default) or the path ``parameter`` at the fixed input ``u``, ``value`` its
    value at the Hopf point (``hopf`` then describes the Hopf point of that system).
    """
    rig = as_rig(params)
    problem = CycleProblem(rig, parameter, u, options=options)
    path = problem.path
    if path.is_input:
        system_at_hopf = rig
        p_hopf = hopf.u
    else:
        if u is None or value is None:
            raise InputError(f"a Hopf cycle in {parameter} needs the input u and the Hopf "
                             "point's value")
        system_at_hopf = path.set(rig, u, value)[0]
        p_hopf = float(value)
    u_guess, x0, period = hopf_start_guess(system_at_hopf, hopf, amplitude)
    m, size = problem.monitor, problem.size
    side = 1.0 if hopf.omega > 0 else -1.0
    history = []

    def omega_eq(p: float) -> float:
        system, at_u = path.set(rig, u, p)
        return equilibrium_velocity_near(system, at_u, hopf.omega)

    if path.is_input:
        p_guess = u_guess
    else:
        # the normal form's offset mu = crossing_u (u_guess - u_H), carried over to the path
        # through its own crossing speed d Re(lambda) / dp
        def real_part(p: float) -> float:
            system = path.set(rig, u, p)[0]
            return float(Chain.of(system).hopf_function(omega_eq(p)))

        h = 1e-6 * max(abs(p_hopf), 1e-3)
        crossing_p = (real_part(p_hopf + h) - real_part(p_hopf - h)) / (2 * h)
        mu = (u_guess - hopf.u) * hopf.crossing_speed
        p_guess = p_hopf + (mu / crossing_p if crossing_p != 0 and math.isfinite(crossing_p)
                            else 0.0)
    y = np.concatenate([x0, [period, p_guess]])

    def slope(p: float) -> float:
        """d omega_eq / dp along the equilibrium branch."""
        if path.is_input:
            return equilibrium_velocity_slope(rig, omega_eq(p))
        h = 1e-6 * max(abs(p), 1e-3)
        return (omega_eq(p + h) - omega_eq(p - h)) / (2 * h)

    def grow(p: float) -> NDArray[np.float64]:
        """Gradient of the amplitude condition (monitored speed minus the equilibrium's)."""
        out = np.zeros(size)
        out[m] = 1.0
        out[-1] = -slope(p)
        return side * out

    for _ in range(options.max_iterations):
        ev = problem.evaluate(y)
        g = np.concatenate([ev.residual, [side * (y[m] - omega_eq(y[-1])) - amplitude]])
        norm = max(problem.residual_norm(y, ev.residual), abs(g[-1]))
        history.append(norm)
        jac = np.vstack([ev.jacobian, grow(y[-1])])
        try:
            if norm < options.tol:
                direction = np.linalg.solve(jac, np.eye(size)[-1])  # d(amplitude) direction
                return ev.data, direction
            y = y + np.linalg.solve(jac, -g)
        except np.linalg.LinAlgError:  # e.g. a degenerate Hopf point (zero crossing speed)
            history.append(math.inf)
            break
    raise ConvergenceError(f"no cycle of amplitude {amplitude:g} rad/s found near the Hopf "
                           f"point at {parameter} = {p_hopf:.6g}; residuals "
                           + ", ".join(f"{r:.1e}" for r in history))


def _no_collapse(last: BranchPoint, new: BranchPoint) -> bool:
    """Reject a corrector that fell onto the trivial solutions (an equilibrium, with any
    period, solves the shooting equations too): the amplitude may shrink gradually towards a
    Hopf point, but not collapse in one step."""
    return bool(new.data.amplitude > 1e-2 * last.data.amplitude)


def _stays_on_leg(last: BranchPoint, new: BranchPoint) -> bool:
    """Reject a pseudo-arclength step across a grazing (the sign of the grazing function
    changes): at the corner of a discontinuous fold the two legs meet at a small angle, and
    steps across it may land on either leg and zig-zag (at a lower friction scale the branch
    turned back at E this way); the step is halved until it stalls at the corner, which
    :func:`cross_grazing_corner` then crosses onto the other leg."""
    return bool(_no_collapse(last, new)
                and (new.data.grazing_function > 0) == (last.data.grazing_function > 0))


def _near_grazing(orbit: PeriodicOrbit) -> bool:
    """The orbit is close to touching omega_l = 0 (from either side)."""
    if orbit.sticks:
        return orbit.stick_duration_lower < 0.05 * orbit.period
    return 0.0 <= orbit.clearance < 0.05 * max(orbit.amplitude, 1e-12)


def solve_at_corner_level(problem: CycleProblem, y_guess: NDArray[np.float64], level: float,
                            options: ContinuationOptions) -> tuple[NDArray[np.float64],
                                                                   Evaluation]:
    """The branch point where the corner coordinate (a smooth version of the grazing
    function) equals ``level``: Newton on the shooting residual plus c(y) = level, with the
    gradient of c by forward differences."""
    y = y_guess.copy()
    history = []
    for _ in range(options.max_newton + 4):
        ev = problem.evaluate(y)
        g = ev.data.corner_coordinate
        norm = problem.residual_norm(y, ev.residual)
        history.append(max(norm, abs(g - level)))
        if norm < options.tol and abs(g - level) < 1e-9:
            return y, ev
        grad = np.empty(y.size)
        for i in range(y.size):
            h = 1e-7 * max(1.0, abs(y[i]))
            y_h = y.copy()
            y_h[i] += h
            grad[i] = (problem.evaluate(y_h).data.corner_coordinate - g) / h
        system = np.vstack([ev.jacobian, grad])
        y = y + np.linalg.solve(system, -np.concatenate([ev.residual, [g - level]]))
    raise ConvergenceError(f"no orbit at grazing level {level:g}; residuals "
                           + ", ".join(f"{r:.1e}" for r in history))


def cross_grazing_corner(problem: CycleProblem, last: BranchPoint, previous: BranchPoint,
                         options: ContinuationOptions) -> tuple[list[BranchPoint], SpecialPoint]:
    """Continue through a grazing where pseudo-arclength stalls (the branch reverses sharply,
    as at the paper's point E).

    Near a grazing the corner coordinate c (min omega_l without stick, minus a scaled squared
    stick duration with stick) is a monotone local coordinate of the branch through the
    corner, so the branch is followed by natural continuation in c: to c = 0 (the grazing
    orbit) and then to the other side, after which pseudo-arclength resumes. Returns the new
    points (the grazing orbit first) and the special point (``discontinuous_fold`` when u turns
    there, else ``grazing``).
    """
    w = np.ones(problem.size) if options.weights is None else np.asarray(options.weights)
    g_last = last.data.corner_coordinate
    g_prev = previous.data.corner_coordinate
    if g_last == g_prev:
        raise ConvergenceError("the corner coordinate does not change near the grazing")
    # the incoming leg is smooth up to the grazing: a secant guess for c = 0
    dg_dy = (last.y - previous.y) / (g_last - g_prev)
    y_g, ev_g = solve_at_corner_level(problem, last.y - g_last * dg_dy, 0.0, options)
    # then natural continuation in c onto the other leg, starting from the grazing orbit
    sign = 1.0 if g_last < 0 else -1.0
    step = 2e-3 * max(last.data.amplitude, 1e-9)
    points: list[BranchPoint] = []
    trail = [y_g]
    s = last.s + float(np.linalg.norm(w * (y_g - last.y)))
    for k in (1, 2, 3):
        guess = trail[-1] if len(trail) < 2 else 2 * trail[-1] - trail[-2]
        y_new, ev = solve_at_corner_level(problem, guess, sign * k * step, options)
        s += float(np.linalg.norm(w * (y_new - trail[-1])))
        points.append(BranchPoint(y_new, tangent_of(ev.jacobian, y_new - trail[-1], w), ev.data,
                                  s, 0))
        trail.append(y_new)
    at = BranchPoint(y_g, tangent_of(ev_g.jacobian, points[0].y - y_g, w), ev_g.data,
                     last.s + float(np.linalg.norm(w * (y_g - last.y))), 0)
    # c is monotone through the corner, so u turns there exactly when du/dc changes sign
    # between the two legs. (Comparing u on either side of u_g instead fails when the last
    # incoming point already sits at the corner: its u then differs from u_g by rounding, of
    # either sign, and a turn was reported as a grazing or back, depending on the pair.)
    slope_in = (last.y[-1] - previous.y[-1]) / (g_last - g_prev)
    slope_out = ((points[-1].y[-1] - y_g[-1])
                 / (points[-1].data.corner_coordinate - ev_g.data.corner_coordinate))
    turns = slope_in * slope_out < 0
    special = _special_point(PointKind.DISCONTINUOUS_FOLD if turns else PointKind.GRAZING, at,
                             last, points[-1])
    return [at, *points], special


def continue_cycles(params: SystemLike, orbit: PeriodicOrbit, direction: NDArray[np.float64],
                    *, parameter: str = "u", u: float | None = None,
                    p_range: tuple[float, float], start: str = "", min_amplitude: float = 0.0,
                    continuation: ContinuationOptions = ContinuationOptions(),
                    shooting: ShootingOptions = ShootingOptions(),
                    on_orbit: Callable[[PeriodicOrbit], None] = lambda orbit: None,
                    max_corners: int = 8, relative_amplitude: float = 1e-4,
                    options: ContinuationOptions | None = None, method: str = "auto",
                    segments: int | None = None, period_multiple: int = 1) -> CycleBranch:
    """Follow the branch of cycles through ``orbit`` in ``direction`` until it leaves
    ``p_range``, shrinks to an equilibrium (passes through a Hopf point, or its amplitude
    falls below ``min_amplitude`` [rad/s] or ``relative_amplitude`` times its largest), or
    ends.

    Where pseudo-arclength stalls at a grazing (a sharp corner of the non-smooth branch), the
    branch is carried through by :func:`cross_grazing_corner` and followed on. ``parameter``
    is a parameter path (``"u"`` or a Table 1 name, then at the fixed input ``u``);
    ``options`` is the deprecated name of ``continuation``.

    ``method`` chooses the shooting: ``"single"``, ``"multiple"``
    (:mod:`stickslip.analysis.multiple_shooting`, with ``segments`` segments, default from the
    largest multiplier) or ``"auto"``: single shooting while the largest multiplier stays
    below :data:`MULTIPLE_SHOOTING_ABOVE`, and multiple shooting from the first orbit beyond
    it, or from where single shooting stalls on an unstable cycle away from a grazing. Every
    orbit records how it was solved (``shooting``, ``segments``).

    A branch of ``period_multiple`` > 1 (switched onto at a period doubling) ends where it
    returns onto the cycles of half its period (half its period closes the orbit again: at
    another flip, or back through the one it started at), instead of following those.

    Raises
    ------
    InputError
        If the range is not finite and increasing, or ``method`` is unknown.
    """
    if options is not None:
        warn_renamed("continue_cycles(options=...)", "continuation=")
        continuation = options
    options = continuation
    if method not in ("auto", "single", "multiple"):
        raise InputError(f"method = {method!r} is not one of auto, single, multiple")
    lo, hi = p_range
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(f"parameter range {p_range!r} must be finite and increasing")
    rig = as_rig(params)
    single_problem = CycleProblem(rig, parameter, u, shooting)
    current: dict[str, Any] = {"problem": single_problem, "options": options,
                               "switch": False}
    first = start_point(single_problem, orbit, direction, options)
    if method == "multiple":
        first = _to_multiple(rig, parameter, u, shooting, options, current, first, None,
                             segments)
    special: list[SpecialPoint] = []
    peak = [first.data.amplitude]
    gaps: list[float] = []  # half-period gaps of a period-2 branch's orbits

    def half_gap(o: PeriodicOrbit) -> float:
        flow = single_problem.flow_at(o.value)
        return float(np.max(np.abs(flow.evolve(o.x0, 0.5 * o.period).x - o.x0)))

    if period_multiple > 1:
        gaps.append(half_gap(first.data))

    def left_range(value: float) -> Ending:
        return Ending(EndReason.LEFT_RANGE,
                      f"left the range [{lo:g}, {hi:g}] at {parameter} = {value:.6g}")

    def stop(points: list[BranchPoint]) -> Ending | None:
        a, b = points[-2], points[-1]
        o: PeriodicOrbit = b.data
        if o.shooting == "single" and not o.section_is_far_extremum:
            # x0 turned into the other extremum of omega_l: the branch passed through zero
            # amplitude, i.e. it reached a Hopf point; drop that point
            points.pop()
            return Ending(EndReason.HOPF, f"shrank to an equilibrium (Hopf point) near "
                                          f"{parameter} = {points[-1].data.value:.6g}")
        floor = max(min_amplitude, relative_amplitude * peak[0])
        if o.amplitude < floor and peak[0] > 10 * floor:
            # orbits this small are below what the tolerances resolve: the branch ends at
            # the equilibrium it shrinks to (a Hopf point, or the sticking threshold where
            # stick-slip is born with zero amplitude)
            return Ending(EndReason.AMPLITUDE,
                          f"amplitude shrank below {floor:.2g} rad/s (to an equilibrium) near "
                          f"{parameter} = {o.value:.6g}")
        if (o.shooting == "multiple" and _du_ds(a) * _du_ds(b) < 0
                and min(a.data.amplitude, o.amplitude) < 0.05 * peak[0]):
            # the plane phase condition carries the branch smoothly through zero amplitude,
            # where the parameter turns (p - p_H ~ a^2): that is the Hopf point
            points.pop()
            return Ending(EndReason.HOPF, f"shrank to an equilibrium (Hopf point) near "
                                          f"{parameter} = {points[-1].data.value:.6g}")
        returned = False
        for sp, at in detect_special_points(current["problem"], a, b, current["options"]):
            special.append(sp)
            if a.s < at.s < b.s:
                points.insert(len(points) - 1, at)  # the curve passes through the point
            if period_multiple > 1 and sp.kind == PointKind.FOLD_CYCLE and \
                    half_gap(at.data) < 0.05 * max(gaps):
                # the period-2 orbits turn where they close after half their period: the
                # branch folds at a flip of the cycles of half the period
                returned = True
        peak[0] = max(peak[0], o.amplitude)
        if period_multiple > 1:
            gaps.append(half_gap(o))
            if returned or (max(gaps) > 4.0 * gaps[0] and gaps[-1] < 0.05 * max(gaps)):
                return Ending(EndReason.PERIOD_DOUBLING,
                              f"returned onto the cycles of half the period (a period "
                              f"doubling) near {parameter} = {o.value:.6g}")
        if not lo <= o.value <= hi:
            return left_range(o.value)
        if method == "auto" and o.shooting == "single" and _too_unstable(o):
            current["switch"] = True
            return Ending(EndReason.MAX_POINTS, "switching to multiple shooting")
        if method == "auto" and o.shooting == "multiple" and _stable_enough(o):
            current["switch"] = True
            return Ending(EndReason.MAX_POINTS, "back to single shooting")
        if getattr(current["problem"], "crowded", False):
            current["resegment"] = True  # an event came close to a segment boundary
            return Ending(EndReason.MAX_POINTS, "placing the segment boundaries again")
        return None

    def on_point(point: BranchPoint) -> None:
        accept = getattr(current["problem"], "accept", None)
        if accept is not None:
            accept(point.y)  # the phase plane follows the orbit
        on_orbit(point.data)

    branch_points: list[BranchPoint] = []
    segment_start = first
    ending = Ending(EndReason.MAX_POINTS, "")
    corners = 0
    resegmented = 0
    while True:
        current["switch"] = False
        current["resegment"] = False
        points, ending = continue_branch(current["problem"], segment_start,
                                         options=current["options"], stop=stop,
                                         on_point=on_point, accept=_stays_on_leg)
        branch_points += points if not branch_points else points[1:]
        window = SLOW_WINDOW
        if ending.reason is EndReason.MAX_POINTS and len(branch_points) > window and \
                branch_points[-1].s - branch_points[-window].s < \
                window * SLOW_FRACTION * options.ds_max:
            # the same guard as continue_branch's, over the whole branch: hand-overs between
            # shootings and re-placed segment boundaries restart its window
            ending = Ending(EndReason.STEP_TOO_SMALL,
                            f"the last {window} steps averaged below {SLOW_FRACTION:g} ds_max "
                            f"(slow correctors) near {parameter} = "
                            f"{branch_points[-1].data.value:.6g}")
            break
        if len(branch_points) >= options.max_points:
            ending = Ending(EndReason.MAX_POINTS, f"reached max_points = {options.max_points}")
            break
        stalled = ending.reason is EndReason.STEP_TOO_SMALL
        last = branch_points[-1].data
        previous = branch_points[-2] if len(branch_points) >= 2 else None
        at_corner = (stalled and previous is not None and _near_grazing(last)
                     and corners < max_corners)
        change = None
        if at_corner:
            pass  # a grazing corner is crossed below, whatever the shooting
        elif current["switch"]:
            change = "single" if last.shooting == "multiple" else "multiple"
        elif stalled and method == "auto" and last.shooting == "single" and \
                not _near_grazing(last) and not last.stable and previous is not None:
            change = "multiple"
        elif current.get("resegment"):
            change = "multiple"
        elif stalled and last.shooting == "multiple" and resegmented < _MAX_RESEGMENT:
            # the segment boundaries were placed on an earlier orbit, and a stick phase may
            # have moved onto one: place them again on the last orbit
            change = "multiple"
            resegmented += 1
        if change is not None:
            try:
                if change == "multiple":
                    segment_start = _to_multiple(rig, parameter, u, shooting, options,
                                                 current, branch_points[-1], previous,
                                                 segments)
                else:
                    segment_start = _to_single(single_problem, options, current,
                                               branch_points[-1], previous)
            except (ConvergenceError, IntegrationError) as exc:
                ending = Ending(ending.reason if stalled else EndReason.STEP_TOO_SMALL,
                                f"{ending.message}; {change} shooting could not take over: "
                                f"{exc}")
                break
            if not stalled and previous is not None:
                # a hand-over, not a failure: go on with the step the branch had reached
                # (restarting from the initial ds at every re-placement of the segment
                # boundaries kept the steps tiny)
                o = current["options"]
                step = min(max(branch_points[-1].s - previous.s, o.ds_min), o.ds_max)
                current["options"] = dataclasses.replace(o, ds=step)
            continue
        if not at_corner:
            break
        corners += 1
        try:
            corner, sp = cross_grazing_corner(current["problem"], branch_points[-1],
                                              branch_points[-2], current["options"])
        except (ConvergenceError, IntegrationError, InputError) as exc:
            # (an InputError: the corner's Newton stepped to an invalid parameter value)
            ending = Ending(EndReason.GRAZING_FAILED,
                            f"{ending.message}; could not cross the grazing there: {exc}")
            break
        special.append(sp)
        for point in corner:
            on_point(point)
        branch_points += corner
        segment_start = corner[-1]
        if not lo <= corner[-1].data.value <= hi:
            ending = left_range(corner[-1].data.value)
            break
    return CycleBranch(parameter=parameter, orbits=tuple(p.data for p in branch_points),
                       special_points=tuple(special), start=start, end=ending.message,
                       arclength=np.array([p.s for p in branch_points]),
                       end_reason=ending.reason)


#: largest multiplier modulus up to which ``continue_cycles(method="auto")`` keeps single
#: shooting (the paper's two discs stay below 13; the Hopf-born cycles of oilwell-4dof reach
#: 1500, where single shooting creeps)
MULTIPLE_SHOOTING_ABOVE = 50.0


#: multiple shooting hands back to single shooting below this largest multiplier
SINGLE_SHOOTING_BELOW = MULTIPLE_SHOOTING_ABOVE / 5.0
#: re-placements of the segment boundaries per branch at most
_MAX_RESEGMENT = 8


def _stable_enough(orbit: PeriodicOrbit) -> bool:
    mult = np.abs(orbit.multipliers)
    return bool(np.all(np.isfinite(mult)) and np.max(mult) < SINGLE_SHOOTING_BELOW)


def _to_single(problem: CycleProblem, options: ContinuationOptions, current: dict[str, Any],
               last: BranchPoint, previous: BranchPoint | None) -> BranchPoint:
    """Hand the branch back to single shooting at ``last`` (an orbit of multiple shooting):
    its start carried to the section at the maximum of the monitored speed, the tangent
    oriented along the secant from ``previous`` carried there too."""
    def section_y(point: BranchPoint) -> NDArray[np.float64]:
        orbit: PeriodicOrbit = point.data
        p = float(point.y[-1])
        x = state_at_section(problem.flow_at(p), orbit.x0, orbit.period)
        return np.concatenate([x, [orbit.period, p]])

    y = section_y(last)
    ev = problem.evaluate(y)
    w = np.ones(problem.size) if options.weights is None else np.asarray(options.weights)
    guide = y - section_y(previous) if previous is not None else np.eye(problem.size)[-1] * \
        float(np.sign(last.tangent[-1]) or 1.0)
    current["problem"] = problem
    current["options"] = options
    return BranchPoint(y, tangent_of(ev.jacobian, guide, w), ev.data, last.s, 0)


def _too_unstable(orbit: PeriodicOrbit) -> bool:
    mult = np.abs(orbit.multipliers)
    return bool(np.all(np.isfinite(mult)) and np.max(mult) > MULTIPLE_SHOOTING_ABOVE)


def _to_multiple(rig: Rig, parameter: str, u: float | None, shooting: ShootingOptions,
                 options: ContinuationOptions, current: dict[str, Any], last: BranchPoint,
                 previous: BranchPoint | None, segments: int | None) -> BranchPoint:
    """Carry the branch over to multiple shooting at the (single-shooting) point ``last``:
    segments placed on its orbit, the phase plane through its x0, the tangent oriented along
    the secant from ``previous`` (or along ``last``'s parameter direction); sets the current
    problem and options."""
    from .multiple_shooting import MultipleShootingProblem, segment_fractions, segments_for

    orbit: PeriodicOrbit = last.data
    p = float(last.y[-1])
    probe = CycleProblem(rig, parameter, u, shooting).flow_at(p).evolve(
        orbit.x0, orbit.period)
    count = segments if segments is not None else segments_for(orbit.multipliers)
    fractions = segment_fractions(probe, CompiledModel.of(rig).n, orbit.period, count)
    problem = MultipleShootingProblem(rig, parameter, u, fractions, orbit.x0, p, shooting)
    m, nx = problem.m, problem.n_x
    w_single = (np.ones(nx + 2) if options.weights is None
                else np.asarray(options.weights, dtype=float))
    # the m copies of the state share the weight of one, so that a step of ds moves the
    # orbit as far as it did under single shooting
    weights = tuple([*np.repeat(w_single[:nx] / math.sqrt(m), m), w_single[nx],
                     w_single[nx + 1]])
    multiple_options = dataclasses.replace(options, weights=weights)
    y = problem.y_from_orbit(orbit.x0, orbit.period, p)
    ev = problem.evaluate(y)
    if previous is not None:
        guide = y - problem.y_from_orbit(previous.data.x0, previous.data.period,
                                         float(previous.y[-1]))
    else:
        guide = np.zeros(problem.size)
        guide[-1] = float(last.tangent[-1])
        guide[-2] = float(last.tangent[-2])
    tangent = tangent_of(ev.jacobian, guide, np.asarray(weights))
    current["problem"] = problem
    current["options"] = multiple_options
    return BranchPoint(y, tangent, ev.data, last.s, 0)


#: deprecated name of :func:`continue_cycles`
follow_cycles = deprecated_function(continue_cycles, "follow_cycles")
