"""Periodic orbits of the exact hybrid flow: shooting, Floquet multipliers, orbit records.

Shooting problem
----------------
Unknowns: the initial state x0 = (alpha0, omega_u0, omega_l0) [rad, rad/s, rad/s] and the
period T [s]. Equations: periodicity phi_T(x0) - x0 = 0 and the *phase condition*
s(x0) = domega_l/dt (x0) = 0: x0 lies where the lower-disc velocity is extremal, at the
extremum farthest from zero (the maximum for orbits with omega_l > 0, the minimum for
omega_l < 0). That extremum is always in slip, for small cycles around an equilibrium and for
stick-slip cycles alike, so this Poincare section stays valid when the orbit changes its
sequence of stick and slip phases, and x0 is always a point where the flow is smooth. Newton's
method uses the monodromy matrix M = d phi_T / d x0 from the variational equations with
saltation jumps::

    [ M - I      f(phi_T(x0)) ] [dx0]   [ -(phi_T(x0) - x0) ]
    [ grad s(x0)      0       ] [dT ] = [ -s(x0)            ]

Floquet multipliers are the eigenvalues of M, sorted by modulus; one is the trivial multiplier
1 (eigenvector f(x0)), checked on every orbit; during a stick phase the lower disc's velocity
direction collapses, so stick-slip orbits have a multiplier that is exactly zero. Stability is
decided by the others (all inside the unit circle).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._compat import renamed_fields
from .._validate import check_fields, finite_array
from ..errors import ConvergenceError, InputError
from ..simulation.flow import Flow, FlowResult
from ..simulation.options import SolverOptions
from ..system import SystemLike
from .floquet import periodic_eigenvalues


@renamed_fields(flow="solver")
@dataclass(frozen=True)
class ShootingOptions:
    """Newton settings of the shooting method.

    Attributes
    ----------
    tol : float
        Convergence when the periodicity error (scaled by 1 + |x0|) and the phase condition
        (scaled by the acceleration scale) are below ``tol``.
    max_iterations : int
    solver : SolverOptions
        Integrator tolerances for the flow and its monodromy (``flow`` in earlier versions).
    """

    tol: float = 1e-9
    max_iterations: int = 15
    solver: SolverOptions = field(default_factory=lambda: SolverOptions(rtol=1e-10, atol=1e-12))

    def __post_init__(self) -> None:
        check_fields(self)
        if self.tol <= 0 or self.max_iterations < 1:
            raise InputError(f"ShootingOptions: tol = {self.tol!r} must be > 0 and "
                             f"max_iterations = {self.max_iterations!r} >= 1")


@dataclass(frozen=True, eq=False)
class PeriodicOrbit:
    """A periodic orbit and its Floquet multipliers.

    Attributes
    ----------
    value : float
        Value of the parameter ``parameter`` at the orbit (the input voltage [V] for ``"u"``).
    x0 : array (2N - 1,)
        State at the extremum of the monitored speed farthest from zero (the section):
        (alpha, omega_u, omega_l) [rad, rad/s, rad/s] on the reference set-up.
    period : float
        [s].
    multipliers : complex array (2N - 1,)
        Floquet multipliers, decreasing modulus (a speed-driven top adds an exact zero).
    trivial_error : float
        Distance of the multiplier nearest 1 from 1 (a check of the monodromy).
    stable : bool
        All non-trivial multipliers strictly inside the unit circle.
    omega_l_min, omega_l_max, omega_u_min, omega_u_max : float
        Extremes over the orbit of the monitored inertia's speed (the lower disc, the bit)
        and the top's [rad/s].
    stick_duration_lower, stick_duration_upper : float
        Time per period the monitored inertia and the top stick [s].
    n_events : int
        Mode changes per period.
    newton_iterations : int
    residual : float
        Scaled residual at convergence.
    residual_history : tuple of float
        Scaled residual at every Newton iterate (for :func:`find_periodic_orbit`).
    omega_mean : float
        Mean speed over the period [rad/s], common to every inertia (the twists return):
        the top's angle advance over the period divided by the period.
    shooting : str
        ``"single"`` or ``"multiple"`` (:mod:`stickslip.analysis.multiple_shooting`): how the
        orbit was solved for.
    segments : int
        Segments of the period (1 for single shooting); with more, the multipliers come from
        the segment monodromies by the periodic method (:mod:`stickslip.analysis.floquet`).
    parameter : str
        The parameter path ``value`` belongs to (``"u"`` for the input voltage).
    section_curvature : float
        d^2 omega_l / dt^2 at x0 [rad/s^3]: of the sign opposite to omega_l0 where x0 is the
        extremum the phase condition intends. A branch followed through a Hopf point comes
        back with x0 at the other extremum; continuation stops there.
    """

    value: float
    x0: NDArray[np.float64]
    period: float
    multipliers: NDArray[np.complex128]
    trivial_error: float
    stable: bool
    omega_l_min: float
    omega_l_max: float
    omega_u_min: float
    omega_u_max: float
    stick_duration_lower: float
    stick_duration_upper: float
    n_events: int
    newton_iterations: int = 0
    residual: float = 0.0
    parameter: str = "u"
    section_curvature: float = math.nan
    residual_history: tuple[float, ...] = ()
    monitor: int = 2
    omega_mean: float = math.nan
    shooting: str = "single"
    segments: int = 1

    @property
    def severity(self) -> float:
        """Stick-slip severity (omega_max - omega_min) / (2 omega_mean) of the monitored
        (bit) speed over the orbit [-] (:mod:`stickslip.analysis.severity`; NaN without the
        mean speed)."""
        if not abs(self.omega_mean) > 0:
            return math.nan
        return (self.omega_l_max - self.omega_l_min) / (2.0 * abs(self.omega_mean))

    @property
    def u(self) -> float:
        """Deprecated alias of :attr:`value`."""
        return self.value

    @property
    def side(self) -> int:
        """+1 for orbits in omega_l > 0 (slip+), -1 for omega_l < 0 (the monitored speed,
        state index :attr:`monitor`)."""
        return 1 if self.x0[self.monitor] > 0 else -1

    @property
    def section_is_far_extremum(self) -> bool:
        """x0 is the extremum of omega_l farthest from zero, as the phase condition intends."""
        return not self.section_curvature * self.side > 0

    @property
    def sticks(self) -> bool:
        """True for stick-slip orbits (the lower disc sticks for a finite time)."""
        return self.stick_duration_lower > 0.0

    @functools.cached_property
    def nontrivial_multipliers(self) -> NDArray[np.complex128]:
        """The multipliers without the one nearest 1 (computed once: the test functions of
        bifurcations read it at every branch point)."""
        return _nontrivial(self.multipliers)

    @property
    def clearance(self) -> float:
        """Closest approach of omega_l to zero [rad/s] (min omega_l for side +1)."""
        return self.omega_l_min if self.side > 0 else -self.omega_l_max

    @property
    def grazing_function(self) -> float:
        """The clearance for orbits without stick, minus the stick time with stick: continuous
        across the onset of stick-slip (a grazing of omega_l = 0) and zero there."""
        return -self.stick_duration_lower if self.sticks else self.clearance

    @property
    def corner_coordinate(self) -> float:
        """Like :attr:`grazing_function`, but smooth in the distance to the grazing on both
        sides: the stick duration grows like the square root of that distance (the arrival
        acceleration does), so its signed square is used, scaled by amplitude (2 pi/T)^2 / 8
        to be in rad/s like min omega_l."""
        if not self.sticks:
            return self.clearance
        curvature = self.amplitude * (2.0 * math.pi / self.period) ** 2
        return -curvature * self.stick_duration_lower ** 2 / 8.0

    @property
    def amplitude(self) -> float:
        """omega_l_max - omega_l_min [rad/s]."""
        return self.omega_l_max - self.omega_l_min

    def to_dict(self) -> dict[str, Any]:
        return {
            self.parameter: self.value, "period": self.period, "omega_l_min": self.omega_l_min,
            "omega_l_max": self.omega_l_max, "omega_u_min": self.omega_u_min,
            "omega_u_max": self.omega_u_max, "sticks": self.sticks,
            "stick_duration": self.stick_duration_lower,
            "stick_fraction": self.stick_duration_lower / self.period,
            "upper_stick_duration": self.stick_duration_upper,
            "multipliers": [[m.real, m.imag] for m in self.multipliers],
            "trivial_multiplier_error": self.trivial_error, "stable": self.stable,
            "x0": self.x0.tolist(), "newton_iterations": self.newton_iterations,
            "omega_mean": self.omega_mean, "severity": self.severity,
            "shooting": self.shooting, "segments": self.segments,
        }


def _nontrivial(multipliers: NDArray[np.complex128]) -> NDArray[np.complex128]:
    i = int(np.argmin(np.abs(multipliers - 1.0)))
    return np.delete(multipliers, i)


def floquet_multipliers(monodromy: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Eigenvalues of the monodromy matrix, sorted by decreasing modulus."""
    shape = np.shape(np.asarray(monodromy, dtype=object))
    entries = finite_array("monodromy", np.ravel(np.asarray(monodromy, dtype=object)))
    if len(shape) != 2 or shape[0] != shape[1] or shape[0] == 0:
        raise InputError(f"monodromy must be a square matrix, not of shape {shape}")
    monodromy = entries.reshape(shape)
    vals = np.asarray(np.linalg.eigvals(monodromy), dtype=complex)
    return vals[np.argsort(-np.abs(vals), kind="stable")]


def monitor_index(flow: Flow) -> int:
    """State index of the monitored speed (the lowest inertia with friction: omega_l)."""
    return flow.model.omega_index(flow.model.monitored)


def section_modes(flow: Flow, x: NDArray[np.float64]) -> tuple[int, ...]:
    """The modes the phase condition is evaluated in: slip along nonzero speeds (the
    monitored inertia slips at the section), the rest rule for an inertia at rest."""
    modes = list(flow.model.initial_modes(x, flow.u))
    slip = flow.model.slip_modes(x)
    for j in range(flow.model.n):
        if j == 0 and flow.model.controlled:
            continue  # a top drive's mode is its clip state, inferred from the demand
        if x[flow.model.omega_index(j)] != 0.0:
            modes[j] = slip[j]
    return tuple(modes)


def section_value(flow: Flow, x: NDArray[np.float64]) -> float:
    """The phase condition s(x) = d omega_l / dt in slip [rad/s^2] (zero at the maximum of
    the monitored speed)."""
    return float(flow.vector_field(x, section_modes(flow, x))[monitor_index(flow)])


def section_gradient(flow: Flow, x: NDArray[np.float64]) -> NDArray[np.float64]:
    """d s / d x (the monitored inertia's row of the Jacobian)."""
    return flow.jacobian(x, section_modes(flow, x))[monitor_index(flow)].copy()


def orbit_from_flow(u: float, x0: NDArray[np.float64], period: float, result: FlowResult, *,
                    iterations: int = 0, residual: float = 0.0, parameter: str = "u",
                    section_curvature: float = math.nan, monitored: int = 1,
                    inertias: int | None = None,
                    segment_monodromies: Sequence[NDArray[np.float64]] | None = None
                    ) -> PeriodicOrbit:
    """The orbit record from a monodromy run (with extrema) over one period from x0;
    ``monitored`` is the inertia the diagram reports (1, the lower disc, on the reference
    set-up), the top is inertia 0; ``inertias`` the number N of inertias (default: from
    the size of x0 without controller states). A run without the monodromy gives NaN
    multipliers (and an orbit that is not stable): the extent and stick times of a
    difference quotient's run. With ``segment_monodromies`` (the monodromies of the
    consecutive segments of a multiple-shooting orbit) the multipliers come from them by the
    periodic eigenvalue method, never from their product, and the orbit is recorded as
    solved by multiple shooting."""
    segments = 1
    if segment_monodromies is not None and len(segment_monodromies) > 1:
        mult = periodic_eigenvalues(segment_monodromies).values
        trivial_error = float(np.min(np.abs(mult - 1.0)))
        segments = len(segment_monodromies)
    elif result.monodromy is None:
        mult = np.full(x0.size, np.nan, dtype=complex)
        trivial_error = math.nan
    else:
        mult = floquet_multipliers(result.monodromy)
        trivial_error = float(np.min(np.abs(mult - 1.0)))
    n = (x0.size + 1) // 2 if inertias is None else int(inertias)
    m_row, top_row = n - 1 + monitored, n - 1
    stick_l = result.stick_duration(monitored, period)
    stick_u = result.stick_duration(0, period)
    extremes: dict[int, list[float]] = {0: [x0[top_row], result.x[top_row]],
                                        1: [x0[m_row], result.x[m_row]]}
    for value, info in zip(result.extrema_values, result.extrema_info, strict=True):
        which = int(info[0])
        if which == monitored:
            extremes[1].append(float(value))
        if which == 0:
            extremes[0].append(float(value))
    if stick_u > 0:
        extremes[0].append(0.0)
    if stick_l > 0:
        extremes[1].append(0.0)
    return PeriodicOrbit(
        value=float(u), x0=np.array(x0, dtype=float), period=float(period), multipliers=mult,
        trivial_error=trivial_error, stable=bool(np.all(np.abs(_nontrivial(mult)) < 1.0)),
        omega_l_min=min(extremes[1]), omega_l_max=max(extremes[1]),
        omega_u_min=min(extremes[0]), omega_u_max=max(extremes[0]),
        stick_duration_lower=stick_l, stick_duration_upper=stick_u,
        n_events=int(result.event_times.size), newton_iterations=iterations,
        residual=residual, parameter=parameter, section_curvature=section_curvature,
        monitor=m_row, omega_mean=float(result.theta_u) / float(period),
        shooting="multiple" if segments > 1 else "single", segments=segments)


def shooting_system(flow: Flow, x0: NDArray[np.float64], period: float
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                               FlowResult, float]:
    """Residual G (n + 1), Jacobian dG/d(x0, T) ((n + 1) square), dG/du (n + 1), the flow run,
    and the section curvature d^2 omega_l/dt^2 at x0 (negative at a maximum); n = 2N - 1 the
    size of a state (3 on the reference set-up)."""
    result = flow.evolve_with_monodromy(x0, period, record_extrema=True)
    assert result.monodromy is not None and result.dx_du is not None
    nx = x0.size
    g = np.empty(nx + 1)
    g[:nx] = result.x - x0
    g[nx] = section_value(flow, x0)
    jac = np.zeros((nx + 1, nx + 1))
    jac[:nx, :nx] = result.monodromy - np.eye(nx)
    jac[:nx, nx] = flow.vector_field(result.x, result.modes)
    jac[nx, :nx] = section_gradient(flow, x0)
    dg_du = np.zeros(nx + 1)
    dg_du[:nx] = result.dx_du
    curvature = float(jac[nx, :nx] @ flow.vector_field(x0, section_modes(flow, x0)))
    return g, jac, dg_du, result, curvature


def scaled_residual(g: NDArray[np.float64], x0: NDArray[np.float64]) -> float:
    """max of the periodicity error relative to 1 + |x0| and the phase condition."""
    nx = x0.size
    return float(max(np.max(np.abs(g[:nx]) / (1.0 + np.abs(x0))), abs(g[nx])))


def find_periodic_orbit(params: SystemLike, u: float, x0: Any, period: float, *,
                        options: ShootingOptions = ShootingOptions()) -> PeriodicOrbit:
    """Newton's method for a periodic orbit at input u (voltage [V] on the reference set-up)
    from a guess (x0 (2N - 1 states), period [s]).

    Raises
    ------
    ConvergenceError
        If Newton does not converge in ``options.max_iterations`` (the message gives the
        residual history), or the iterates leave the region where the section is defined.
    """
    flow = Flow(params, u, options.solver)
    x = np.asarray(x0, dtype=float).copy()
    if x.shape != (flow.n_x,):
        raise InputError(f"x0 must hold {flow.n_x} numbers (twists, then speeds), not "
                         f"shape {x.shape}")
    T = float(period)
    m = monitor_index(flow)
    nx = flow.n_x
    history: list[float] = []
    for iteration in range(1, options.max_iterations + 1):
        if not (T > 0 and x[m] != 0):
            raise ConvergenceError(f"shooting at input {u:g} left the section's domain "
                                   f"(x0 = {x.tolist()}, T = {T:g} s); a better initial guess "
                                   "is needed")
        g, jac, _, result, curvature = shooting_system(flow, x, T)
        res = scaled_residual(g, x)
        history.append(res)
        if res < options.tol:
            orbit = orbit_from_flow(u, x, T, result, iterations=iteration - 1, residual=res,
                                    section_curvature=curvature,
                                    monitored=flow.model.monitored, inertias=flow.model.n)
            return dataclasses.replace(orbit, residual_history=tuple(history))
        step = np.linalg.solve(jac, -g)
        x = x + step[:nx]
        T = T + step[nx]
    raise ConvergenceError(f"shooting at u = {u:g} V did not converge in "
                           f"{options.max_iterations} Newton iterations; residuals "
                           f"{', '.join(f'{r:.2e}' for r in history)}")


def periodic_orbit_from_simulation(params: SystemLike, u: float, *,
                                   t_transient: float = 400.0,
                                   options: ShootingOptions = ShootingOptions()
                                   ) -> PeriodicOrbit:
    """Simulate at constant u [V] past the transient, then refine the steady cycle by shooting.

    Raises
    ------
    ConvergenceError
        If the steady state is not oscillating (no maxima of omega_l after the transient).
    """
    flow = Flow(params, u, options.solver)
    rest = np.zeros(flow.n_x)
    run = flow.evolve(rest, t_transient, record_extrema=True)
    times, values = run.maxima(flow.model.monitored)
    keep = times > 0.5 * t_transient
    times, values = times[keep], values[keep]
    if times.size < 3:
        raise ConvergenceError(f"no sustained oscillation of omega_l at input {u:g} after "
                               f"{t_transient:g} s of simulation")
    t_peak, period = _period_guess(times, values)
    guess = flow.evolve(rest, t_peak).x
    return find_periodic_orbit(flow.rig, u, guess, period, options=options)


def _period_guess(times: NDArray[np.float64], values: NDArray[np.float64]
                  ) -> tuple[float, float]:
    """(time of a maximum, period) of an oscillation from its maxima [s]: the highest of the
    last maxima and the time back to the earlier maximum nearest to it in height (a cycle may
    have several maxima of the monitored speed per period, as a field string under a top
    drive has, and a slowly settling one repeats them only roughly)."""
    recent = range(max(0, times.size - 8), times.size)
    k = max(recent, key=lambda i: values[i])
    earlier = list(range(k - 1, max(-1, k - 7), -1))  # latest first
    if not earlier:
        return float(times[-2]), float(times[-1] - times[-2])
    gaps = [abs(float(values[i] - values[k])) for i in earlier]
    tol = max(2.0 * min(gaps), 1e-3 * float(np.ptp(values[list(recent)])),
              1e-9 * abs(float(values[k])))
    j = next(i for i, gap in zip(earlier, gaps, strict=True) if gap <= tol)
    return float(times[k]), float(times[k] - times[j])


def state_at_section(flow: Flow, x0: NDArray[np.float64], period: float) -> NDArray[np.float64]:
    """The state where the orbit through x0 reaches the extremum of the monitored speed
    farthest from zero (the section of single shooting), found by one period of simulation
    with located extrema; x0 itself if the speed has no extremum (a state on a multiple
    shooting orbit, whose phase condition is a plane, is carried to the section this way)."""
    run = flow.evolve(x0, period, record_extrema=True)
    m = flow.model.monitored
    side = 1.0 if x0[monitor_index(flow)] >= 0 else -1.0
    times, values = run.maxima(m) if side > 0 else run.minima(m)
    if not times.size:
        return np.asarray(x0, dtype=float).copy()
    k = int(np.argmax(side * values))
    if times[k] <= 0.0:
        return np.asarray(x0, dtype=float).copy()
    return flow.evolve(x0, float(times[k])).x
