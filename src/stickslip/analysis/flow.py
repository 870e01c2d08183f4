"""The flow of the exact set-valued model: the seam between simulation and analysis.

``Flow(params, u).evolve(x0, T)`` returns phi_T(x0); ``evolve_with_monodromy`` also returns
the monodromy (sensitivity) matrix d phi_T / d x0, integrated alongside the state with the
saltation jumps at every mode change, and the sensitivity to the (constant) input voltage.
Shooting, Floquet and continuation code use only this interface and never see events
(BifurcationKit's ``AbstractFlow`` is the model). States are x = (alpha, omega_u, omega_l)
[rad, rad/s, rad/s]; times [s]; u [V].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, IntegrationError
from ..model import CompiledModel
from ..params import Parameters
from ..simulation.engine import SolverOptions, run_kernel
from ..simulation.inputs import InputSignal, as_input
from ..simulation.trajectory import STATUS_MESSAGES


@dataclass(frozen=True, eq=False)
class FlowResult:
    """phi_T(x0) and what the integration saw on the way.

    Attributes
    ----------
    x : array (3,)
        State at T.
    modes : (int, int)
        Modes of the discs at T.
    monodromy : array (3, 3) or None
        d x(T) / d x0 (with saltation jumps), if requested.
    dx_du : array (3,) or None
        d x(T) / d u for a constant offset of the input [per V], if requested.
    event_times, event_info : arrays
        Mode changes (rows ``disc, from, to``).
    extrema_times, extrema_values, extrema_info : arrays
        Local extrema of omega_u and omega_l (rows ``disc, +1 max / -1 min``).
    counters : dict
    theta_u : float
        Angle turned by the upper disc over [0, T] [rad] (theta_l = theta_u + alpha - alpha0).
    """

    x: NDArray[np.float64]
    modes: tuple[int, int]
    monodromy: NDArray[np.float64] | None
    dx_du: NDArray[np.float64] | None
    event_times: NDArray[np.float64]
    event_info: NDArray[np.int8]
    extrema_times: NDArray[np.float64]
    extrema_values: NDArray[np.float64]
    extrema_info: NDArray[np.int8]
    counters: dict[str, int]
    theta_u: float = 0.0

    def stick_duration(self, disc: int, t_end: float, *, stuck_at_start: bool = False) -> float:
        """Total time [s] disc (0 upper, 1 lower) spent in stick on [0, t_end]."""
        total = 0.0
        start: float | None = 0.0 if stuck_at_start else None
        for t, info in zip(self.event_times, self.event_info, strict=True):
            if int(info[0]) != disc:
                continue
            if int(info[2]) == 0:
                start = float(t)
            elif int(info[1]) == 0 and start is not None:
                total += float(t) - start
                start = None
        if start is not None:
            total += t_end - start
        return total


class Flow:
    """The event-driven flow of ``params`` under a constant (or given) input ``u``.

    Parameters
    ----------
    params : Parameters
    u : float or input signal
        Input voltage [V].
    options : SolverOptions
        Integrator tolerances (default rtol 1e-10, atol 1e-12, suited to shooting).
    """

    def __init__(self, params: Parameters, u: Any,
                 options: SolverOptions = SolverOptions(rtol=1e-10, atol=1e-12)) -> None:
        self.params = params
        self.model = CompiledModel.from_params(params)
        self.signal: InputSignal = as_input(u)
        if self.signal.is_callable:
            raise InputError("the flow interface needs a constant or sampled input, not a "
                             "callable")
        self.options = options

    def _run(self, x0: Any, T: float, with_var: bool, record_extrema: bool,
             modes0: tuple[int, int]) -> FlowResult:
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (3,) or not np.all(np.isfinite(x0)):
            raise InputError(f"x0 = {x0.tolist()} must be three finite numbers")
        if not (np.isfinite(T) and T >= 0):
            raise InputError(f"T = {T!r} s must be finite and >= 0")
        y0 = np.array([x0[0], x0[1], x0[2], 0.0])
        res = run_kernel(self.model, y0, 0.0, float(T), self.signal, np.empty(0),
                         options=self.options, modes0=modes0, with_var=with_var,
                         record_extrema=record_extrema)
        if res.status != 0:
            raise IntegrationError(f"flow over T = {T:.6g} s stopped at t = {res.t:.6g} s: "
                                   f"{STATUS_MESSAGES.get(res.status, res.status)}",
                                   status=res.status, t=res.t)
        monodromy = dx_du = None
        if with_var:
            sens = res.y[4:16].reshape(3, 4)
            monodromy = sens[:, :3].copy()
            dx_du = sens[:, 3].copy()
        return FlowResult(res.y[:3].copy(), res.modes, monodromy, dx_du, res.ev_t, res.ev_info,
                          res.ex_t, res.ex_value, res.ex_info, res.counters, float(res.y[3]))

    def evolve(self, x0: Any, T: float, *, record_extrema: bool = False,
               modes0: tuple[int, int] = (2, 2)) -> FlowResult:
        """phi_T(x0): the state after time T [s] from x0 (modes inferred unless given; pass
        the previous run's final modes to continue a run exactly)."""
        return self._run(x0, T, False, record_extrema, modes0)

    def evolve_with_monodromy(self, x0: Any, T: float, *, record_extrema: bool = False,
                              modes0: tuple[int, int] = (2, 2)) -> FlowResult:
        """phi_T(x0) with the monodromy d phi_T/d x0 and d phi_T/d u."""
        return self._run(x0, T, True, record_extrema, modes0)

    def vector_field(self, x: Any, modes: tuple[int, int] | None = None) -> NDArray[np.float64]:
        """dx/dt at x under the (first) input value, in the given or default modes."""
        return self.model.vector_field(np.asarray(x, dtype=float),
                                       float(self.signal.values[0]), modes)
