"""The flow of the drill-string model: the one way into the compiled integrator.

``Flow(system, u).evolve(x0, T)`` returns phi_T(x0); ``evolve_with_monodromy`` also returns
the monodromy (sensitivity) matrix d phi_T / d x0, integrated alongside the state with the
saltation jumps at every mode change, and the sensitivity to the (constant) input.
Simulation (:func:`stickslip.simulate`), shooting, Floquet and continuation code, sweeps and
identification all run the model through this interface and never see events
(BifurcationKit's ``AbstractFlow`` is the model). The system is a :class:`~stickslip.Parameters`
set or any :class:`~stickslip.rig.Rig`; states are x = (twists [rad], speeds [rad/s]) top to
bottom, (alpha, omega_u, omega_l) on the reference set-up; times [s]; the input in the
drive's unit (u [V] on the reference set-up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._codes import MAXIMUM, MINIMUM, OK, STICK
from ..errors import InputError, IntegrationError
from ..model import CompiledModel
from ..system import SystemLike, as_rig
from ..vocabulary import METHOD_CODES, Status
from ._kernel import run_kernel
from .inputs import InputSignal, as_input, with_normal_forces
from .options import STEP_BUDGET_BASE, STEP_BUDGET_RATE, SolverOptions

_NO_SAMPLES = np.empty(0)


@dataclass(frozen=True, eq=False)
class FlowResult:
    """phi_T(x0) and what the integration saw on the way.

    Attributes
    ----------
    x : array (2N - 1,)
        State at the end.
    modes : tuple of int (N)
        Modes of the inertias at the end.
    monodromy : array (2N - 1, 2N - 1) or None
        d x(T) / d x0 (with saltation jumps), if requested.
    dx_du : array (2N - 1,) or None
        d x(T) / d u for a constant offset of the input [per input unit], if requested.
    event_times, event_info : arrays
        Mode changes (rows ``inertia, from, to``); see :meth:`mode_changes`.
    extrema_times, extrema_values, extrema_info : arrays
        Local extrema of the speeds (rows ``inertia, MAXIMUM / MINIMUM``); see
        :meth:`maxima` and :meth:`minima`.
    counters : dict
    theta_u : float
        Angle of the top inertia at the end [rad] (the upper disc on the reference set-up),
        counted from its value at the start (theta_j follows from the twists).
    t_out, states_out, modes_out : arrays
        Samples at the requested output times (``(n,)``, ``(n, 2N)`` with the twists, speeds
        and the top angle, and ``(n, N)``); empty if none were asked.
    status : int
        :class:`stickslip.vocabulary.Status` code (OK unless the run was allowed to fail).
    t_final : float
        Time at which the integration stopped [s].
    """

    x: NDArray[np.float64]
    modes: tuple[int, ...]
    monodromy: NDArray[np.float64] | None
    dx_du: NDArray[np.float64] | None
    event_times: NDArray[np.float64]
    event_info: NDArray[np.int32]
    extrema_times: NDArray[np.float64]
    extrema_values: NDArray[np.float64]
    extrema_info: NDArray[np.int32]
    counters: dict[str, int]
    theta_u: float = 0.0
    t_out: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    states_out: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 4)))
    modes_out: NDArray[np.int8] = field(default_factory=lambda: np.empty((0, 2), np.int8))

    @property
    def theta_top(self) -> float:
        """Angle of the top inertia at the end [rad] (alias of ``theta_u``)."""
        return self.theta_u
    status: int = OK
    t_final: float = 0.0

    @property
    def success(self) -> bool:
        return self.status == OK

    @property
    def message(self) -> str:
        return Status.describe(self.status)

    def stick_duration(self, disc: int, t_end: float, *, stuck_at_start: bool = False) -> float:
        """Total time [s] inertia ``disc`` (0 the top; 0 upper, 1 lower on the reference
        set-up) spent in stick until ``t_end`` [s]."""
        total = 0.0
        start: float | None = 0.0 if stuck_at_start else None
        for t, info in zip(self.event_times, self.event_info, strict=True):
            if int(info[0]) != disc:
                continue
            if int(info[2]) == STICK:
                start = float(t)
            elif int(info[1]) == STICK and start is not None:
                total += float(t) - start
                start = None
        if start is not None:
            total += t_end - start
        return total

    def mode_changes(self, disc: int | None = None, *, to_mode: int | None = None
                     ) -> NDArray[np.float64]:
        """Times [s] of the mode changes of ``disc`` (all discs if None), optionally only
        those into ``to_mode`` (e.g. ``STICK``: the starts of stick phases)."""
        keep = np.ones(self.event_times.shape[0], dtype=bool)
        if disc is not None:
            keep &= self.event_info[:, 0] == disc
        if to_mode is not None:
            keep &= self.event_info[:, 2] == to_mode
        return self.event_times[keep] if self.event_times.size else self.event_times

    def _extrema(self, disc: int, which: int) -> tuple[NDArray[np.float64],
                                                        NDArray[np.float64]]:
        if not self.extrema_times.size:
            return self.extrema_times, self.extrema_values
        keep = (self.extrema_info[:, 0] == disc) & (self.extrema_info[:, 1] == which)
        return self.extrema_times[keep], self.extrema_values[keep]

    def maxima(self, disc: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Times [s] and values [rad/s] of the local maxima of the velocity of ``disc``."""
        return self._extrema(disc, MAXIMUM)

    def minima(self, disc: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Times [s] and values [rad/s] of the local minima of the velocity of ``disc``."""
        return self._extrema(disc, MINIMUM)


class Flow:
    """The flow of a system under the input ``u``.

    Parameters
    ----------
    system : Parameters or Rig
        The reference set-up's parameters, or any rig.
    u : float, samples or callable
        Input (see :mod:`stickslip.simulation.inputs`): voltage [V], torque [N m] or speed
        [rad/s] by the drive.
    options : SolverOptions
        Integrator tolerances (default rtol 1e-10, atol 1e-12, suited to shooting).
    method : {"event", "switch", "smooth"}
        Model variant (see :mod:`stickslip.simulation.engine`); the monodromy is defined for
        "event" and "smooth".
    eps : float
        Band / smoothing width [rad/s] of the "switch" and "smooth" variants.
    normal_force : dict, optional
        Normal forces varying in time, by inertia name (as in
        :func:`~stickslip.simulation.engine.simulate`).
    """

    def __init__(self, system: SystemLike, u: Any,
                 options: SolverOptions = SolverOptions(rtol=1e-10, atol=1e-12), *,
                 method: str = "event", eps: float = 0.0, normal_force: Any = None) -> None:
        if method not in METHOD_CODES:
            raise InputError(f"method = {method!r} is not one of {', '.join(METHOD_CODES)}")
        self.rig = as_rig(system)
        self.model = CompiledModel.of(self.rig)
        signal = u if isinstance(u, InputSignal) else as_input(u)
        self.signal: InputSignal = with_normal_forces(signal, self.rig, normal_force)
        self.options = options
        self.method = method
        self.eps = float(eps)

    @property
    def n_x(self) -> int:
        """Size of a state (2N - 1: twists, then speeds)."""
        return self.model.n_x

    def _run(self, x0: Any, T: float, *, with_var: bool, record_extrema: bool,
             modes0: Any, t0: float, t_out: Any, theta_u0: float,
             raise_on_failure: bool) -> FlowResult:
        x0 = np.asarray(x0, dtype=float)
        nx = self.model.n_x
        if x0.shape != (nx,) or not np.all(np.isfinite(x0)):
            raise InputError(f"x0 = {x0.tolist()} must be {nx} finite numbers (twists, then "
                             "speeds)")
        if not (np.isfinite(T) and T >= 0):
            raise InputError(f"T = {T!r} s must be finite and >= 0")
        samples = _NO_SAMPLES if t_out is None else np.asarray(t_out, dtype=float)
        y0 = np.append(x0, theta_u0)
        t_end = float(t0) + float(T)
        res = run_kernel(self.model, y0, float(t0), t_end, self.signal, samples,
                         method=self.method, eps=self.eps, options=self.options,
                         modes0=modes0, with_var=with_var, record_extrema=record_extrema)
        if res.status != OK and raise_on_failure:
            raise IntegrationError(f"flow over T = {T:.6g} s stopped at t = {res.t:.6g} s: "
                                   f"{self.diagnose(res.status, res.y[:nx], res.modes)}",
                                   status=res.status, t=res.t)
        monodromy = dx_du = None
        ns = self.model.n_state
        if with_var:
            sens = res.y[ns:ns + nx * (nx + 1)].reshape(nx, nx + 1)
            monodromy = sens[:, :nx].copy()
            dx_du = sens[:, nx].copy()
        n = res.y_out.shape[0]
        return FlowResult(res.y[:nx].copy(), res.modes, monodromy, dx_du, res.ev_t,
                          res.ev_info, res.ex_t, res.ex_value, res.ex_info, res.counters,
                          float(res.y[ns - 1]), samples[:n], res.y_out, res.modes_out,
                          res.status, res.t)

    def diagnose(self, status: int, x: Any, modes: Any) -> str:
        """What a failed run's status means, and for a step budget used up, why: the fastest
        rate of the linearisation at the state where it stopped (an explicit integrator's
        steps stay below about 3 / rate), or tight tolerances if the rig is not stiff."""
        message = Status.describe(status)
        if status != Status.MAX_STEPS:
            return message
        try:
            rates = np.abs(np.linalg.eigvals(self.jacobian(x, modes)))
            fastest = float(np.max(rates[np.isfinite(rates)])) if rates.size else math.nan
        except (np.linalg.LinAlgError, ValueError, InputError):
            fastest = math.nan
        budget = (f"the step budget ({STEP_BUDGET_BASE:.0e} + {STEP_BUDGET_RATE:.0e} steps "
                  "per second of model time, or max_steps) ran out")
        if math.isfinite(fastest) and fastest > 1e4:
            return (f"{message}: {budget}; the rig is stiff, its fastest rate is "
                    f"{fastest:.3g} 1/s (steps below about {3 / fastest:.2g} s): soften its "
                    "stiffest spring or raise its smallest inertia, or shorten the run")
        return (f"{message}: {budget} at rtol = {self.options.rtol:g}, atol = "
                f"{self.options.atol:g}; loosen the tolerances or shorten the run")

    def evolve(self, x0: Any, T: float, *, t0: float = 0.0, t_out: Any = None,
               record_extrema: bool = False, modes0: Any = None, theta_u0: float = 0.0,
               raise_on_failure: bool = True) -> FlowResult:
        """phi_T(x0): the state after time T [s] from x0 at time t0 [s].

        Modes are inferred from x0 unless given (``modes0``, one per inertia; pass a previous
        run's final modes to continue it exactly). ``t_out`` (sorted times in [t0, t0 + T])
        asks for dense samples; ``record_extrema`` for the local velocity extrema. On failure
        the run raises :class:`IntegrationError`, or with ``raise_on_failure=False`` returns
        what it reached with its ``status``. A speed drive's top follows the input whatever
        its speed in x0.
        """
        return self._run(x0, T, with_var=False, record_extrema=record_extrema, modes0=modes0,
                         t0=t0, t_out=t_out, theta_u0=theta_u0,
                         raise_on_failure=raise_on_failure)

    def evolve_with_monodromy(self, x0: Any, T: float, *, t0: float = 0.0,
                              record_extrema: bool = False, modes0: Any = None) -> FlowResult:
        """phi_T(x0) with the monodromy d phi_T/d x0 and d phi_T/d u."""
        return self._run(x0, T, with_var=True, record_extrema=record_extrema, modes0=modes0,
                         t0=t0, t_out=None, theta_u0=0.0, raise_on_failure=True)

    @property
    def u(self) -> float:
        """The (first) input value."""
        return float(self.signal.values[0])

    def vector_field(self, x: Any, modes: Any = None) -> NDArray[np.float64]:
        """dx/dt at x under the (first) input value, in the given or default modes."""
        return self.model.vector_field(np.asarray(x, dtype=float), self.u, modes)

    def jacobian(self, x: Any, modes: Any) -> NDArray[np.float64]:
        """d(dx/dt)/dx at x under the (first) input value, in the given modes."""
        return self.model.jacobian(np.asarray(x, dtype=float), self.u, modes)
