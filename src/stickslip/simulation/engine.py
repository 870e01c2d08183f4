"""Simulation of the drill-string model: options, the kernel call, and :func:`simulate`.

Three model variants share one compiled Dormand-Prince 5(4) integrator
(:mod:`stickslip._compiled.hybrid`):

``"event"`` (default)
    The exact set-valued model: each disc is in slip+, slip- or stick; mode changes are
    located as events to rounding error; stick holds the velocity at exactly zero.
``"switch"``
    Leine's switch model (Leine, van Campen, de Kraker, van den Steen, *Stick-slip vibrations
    induced by alternate friction models*, Nonlinear Dynamics 16 (1998) 41-54): in the band
    |omega| <= eps a disc sticks (zero acceleration) while the applied torque lies in the
    static interval, else it slips with the static torque; outside the band the slip law
    applies. The discontinuities are left to step-size control (no event location).
``"smooth"``
    The sign function replaced by tanh(omega / eps): the two branches of the law are blended
    with weights (1 +/- tanh(omega/eps)) / 2. Stiff for small eps (the explicit integrator
    then needs steps of order eps J / T_s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, IntegrationError
from ..model import CompiledModel
from ..params import Parameters
from .inputs import InputSignal, as_input
from .trajectory import STATUS_MESSAGES, Trajectory, make_events

METHODS: dict[str, int] = {"event": 0, "switch": 1, "smooth": 2}
COUNTER_NAMES = ("steps", "rejected", "rhs_evaluations", "events", "event_iterations",
                 "zero_duration_events")


@dataclass(frozen=True)
class SolverOptions:
    """Integrator settings (validated).

    Attributes
    ----------
    rtol, atol : float
        Relative and absolute tolerances of the local error (RMS norm over the states).
    h_max : float
        Largest step [s].
    max_steps : int
        Limit on accepted + rejected steps.
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    h_max: float = math.inf
    max_steps: int = 50_000_000

    def __post_init__(self) -> None:
        if not (isinstance(self.rtol, (int, float)) and 1e-15 <= self.rtol < 1):
            raise InputError(f"rtol = {self.rtol!r} must lie in [1e-15, 1)")
        if not (isinstance(self.atol, (int, float)) and 0 < self.atol < math.inf):
            raise InputError(f"atol = {self.atol!r} must be > 0 and finite")
        if not (isinstance(self.h_max, (int, float)) and self.h_max > 0):
            raise InputError(f"h_max = {self.h_max!r} must be > 0")
        if not (isinstance(self.max_steps, int) and self.max_steps > 0):
            raise InputError(f"max_steps = {self.max_steps!r} must be a positive integer")


class KernelResult(NamedTuple):
    """Raw output of one integrator run (see :func:`run_kernel`)."""

    status: int
    t: float
    y: NDArray[np.float64]
    modes: tuple[int, int]
    y_out: NDArray[np.float64]
    modes_out: NDArray[np.int8]
    ev_t: NDArray[np.float64]
    ev_info: NDArray[np.int8]
    counters: dict[str, int]
    ex_t: NDArray[np.float64]
    ex_value: NDArray[np.float64]
    ex_info: NDArray[np.int8]


def run_kernel(model: CompiledModel, y0: NDArray[np.float64], t0: float, t_end: float,
               signal: InputSignal, t_out: NDArray[np.float64], *, method: str = "event",
               eps: float = 0.0, options: SolverOptions = SolverOptions(),
               modes0: tuple[int, int] = (2, 2), with_var: bool = False,
               record_extrema: bool = False) -> KernelResult:
    """Run the compiled integrator (or its Python copy for a callable input).

    ``y0`` is ``(alpha, omega_u, omega_l, theta_u)``; ``modes0`` entries of 2 mean "infer";
    ``with_var`` adds the sensitivities to ``y`` (row-major 3 x 4 after the 4 states);
    ``record_extrema`` records the local extrema of both velocities.
    """
    from .._compiled.hybrid import integrate

    kernel: Any = integrate
    overrides: dict[str, Any] = {}
    if signal.is_callable:
        overrides["input_at"] = signal.checked_func()
    if model.has_python_law:
        from ..friction import python_branch_torque, python_static_limits

        overrides["branch_torque"] = python_branch_torque
        overrides["static_limits"] = python_static_limits
    if overrides:  # the same algorithm, run as Python (see _compiled/python_mode.py)
        from .._compiled.python_mode import python_version

        kernel = python_version(integrate, overrides)
    out = kernel(np.ascontiguousarray(y0, dtype=np.float64), float(t0), float(t_end),
                 int(modes0[0]), int(modes0[1]), *model.kernel_args(), signal.times,
                 signal.values, np.ascontiguousarray(t_out, dtype=np.float64),
                 float(options.rtol), float(options.atol), float(options.h_max),
                 int(options.max_steps), METHODS[method], float(eps), bool(with_var),
                 bool(record_extrema))
    (status, t, y, mode_u, mode_l, y_out, modes_out, n_out, ev_t, ev_info, _, counters, ex_t,
     ex_v, ex_info) = out
    return KernelResult(int(status), float(t), y, (int(mode_u), int(mode_l)), y_out[:n_out],
                        modes_out[:n_out], ev_t, ev_info,
                        dict(zip(COUNTER_NAMES, (int(c) for c in counters), strict=True)),
                        ex_t, ex_v, ex_info)


def simulate(params: Parameters, u: Any, t_end: float, *, x0: Any = None, t0: float = 0.0,
             method: str = "event", rtol: float = 1e-8, atol: float = 1e-10,
             rate: float | None = 100.0, eps: float = 1e-3, h_max: float = math.inf,
             max_steps: int = 50_000_000, raise_on_failure: bool = True) -> Trajectory:
    """Simulate the drill-string set-up driven by the input voltage ``u``.

    Parameters
    ----------
    params : Parameters
        Physical parameters (and friction laws).
    u : float, (t_k, u_k) samples, or callable
        Input voltage [V]: constant, zero-order-hold samples, or u(t) (see
        :mod:`stickslip.simulation.inputs`).
    t_end : float
        Final time [s], > t0.
    x0 : array (3,), optional
        Initial ``(alpha, omega_u, omega_l)`` [rad, rad/s, rad/s]; default rest (0, 0, 0),
        from which both discs stick until the input breaks them free. theta_u(t0) = 0 and
        theta_l(t0) = alpha(t0).
    t0 : float
        Initial time [s].
    method : {"event", "switch", "smooth"}
        Exact event-driven set-valued model (default), Leine's switch model, or the smoothed
        model; see :mod:`stickslip.simulation.engine`.
    rtol, atol : float
        Local error tolerances.
    rate : float or None
        Output sampling rate [Hz] (dense output); None for t0 and t_end only.
    eps : float
        Velocity band of the switch model / smoothing width [rad/s] (ignored by "event").
    h_max : float
        Largest step [s].
    max_steps : int
        Step limit.
    raise_on_failure : bool
        Raise :class:`IntegrationError` if the integrator stops early (default); otherwise
        return the partial trajectory with its ``status`` and ``message``.

    Returns
    -------
    Trajectory

    Raises
    ------
    InputError
        For invalid arguments (names the argument).
    IntegrationError
        If integration fails and ``raise_on_failure``.
    """
    if not isinstance(params, Parameters):
        raise InputError(f"params must be a stickslip.Parameters, not {type(params).__name__}")
    if method not in METHODS:
        raise InputError(f"method = {method!r} is not one of {', '.join(METHODS)}")
    t0 = _finite("t0", t0)
    t_end = _finite("t_end", t_end)
    if not t_end > t0:
        raise InputError(f"t_end = {t_end!r} s must be greater than t0 = {t0!r} s")
    if method != "event":
        eps = _finite("eps", eps)
        if not eps > 0:
            raise InputError(f"eps = {eps!r} rad/s must be > 0 for method {method!r}")
    options = SolverOptions(rtol=rtol, atol=atol, h_max=h_max, max_steps=max_steps)
    signal = as_input(u, t0)
    x = initial_state(x0)
    t_out = output_times(t0, t_end, rate)
    y0 = np.array([x[0], x[1], x[2], 0.0])

    res = run_kernel(CompiledModel.from_params(params), y0, t0, t_end, signal, t_out,
                     method=method, eps=eps, options=options)
    message = STATUS_MESSAGES.get(res.status, f"integrator status {res.status}")
    if res.status != 0 and raise_on_failure:
        raise IntegrationError(f"simulation stopped at t = {res.t:.9g} s of {t_end:g} s: "
                               f"{message}", status=res.status, t=res.t)
    n = res.y_out.shape[0]
    t_samples = t_out[:n]
    alpha = res.y_out[:, 0]
    omega_u = res.y_out[:, 1]
    omega_l = res.y_out[:, 2]
    theta_u = res.y_out[:, 3]
    if method == "event":
        mode_u = res.modes_out[:, 0].copy()
        mode_l = res.modes_out[:, 1].copy()
    else:
        mode_u = _band_modes(omega_u, eps)
        mode_l = _band_modes(omega_l, eps)
    return Trajectory(
        t=t_samples, alpha=alpha, theta_u=theta_u, theta_l=alpha + theta_u,
        omega_u=omega_u, omega_l=omega_l, mode_u=mode_u, mode_l=mode_l,
        u=signal.value(t_samples), events=make_events(res.ev_t, res.ev_info),
        x_final=res.y[:3].copy(), modes_final=res.modes, t_final=res.t, method=method,
        counters=res.counters, status=res.status, message=message,
    )


def initial_state(x0: Any) -> NDArray[np.float64]:
    """Validated ``(alpha, omega_u, omega_l)``; rest if None."""
    if x0 is None:
        return np.zeros(3)
    x = np.asarray(x0, dtype=float)
    if x.shape != (3,):
        raise InputError(f"x0 must be (alpha, omega_u, omega_l), three numbers; got shape "
                         f"{x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(f"x0 = {x.tolist()} must be finite")
    return x


def output_times(t0: float, t_end: float, rate: float | None) -> NDArray[np.float64]:
    """Sample times t0, t0 + 1/rate, ... and t_end [s]."""
    if rate is None:
        return np.array([t0, t_end])
    rate = _finite("rate", rate)
    if not rate > 0:
        raise InputError(f"rate = {rate!r} Hz must be > 0")
    n = int(math.floor((t_end - t0) * rate)) + 2
    if n > 200_000_000:
        raise InputError(f"rate = {rate:g} Hz over {t_end - t0:g} s gives {n} samples; "
                         "lower the rate")
    t = t0 + np.arange(n) / rate
    t = t[t <= t_end]
    if t_end - t[-1] <= 1e-9 / rate:
        t[-1] = t_end  # the last sample is t_end up to rounding
    else:
        t = np.append(t, t_end)
    return t


def _finite(name: str, value: Any) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} must be a number") from None
    if not math.isfinite(value):
        raise InputError(f"{name} = {value!r} must be finite")
    return value


def _band_modes(omega: NDArray[np.float64], eps: float) -> NDArray[np.int8]:
    return np.where(np.abs(omega) <= eps, 0, np.sign(omega)).astype(np.int8)
