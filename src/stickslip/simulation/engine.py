"""Simulation of the drill-string model: options, the kernel call, and :func:`simulate`.

Three model variants share one compiled Dormand-Prince 5(4) integrator
(:mod:`stickslip._compiled.hybrid`), reached through :class:`~stickslip.simulation.flow.Flow`:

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
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._codes import OK
from .._validate import finite_number, of_type
from ..errors import InputError, IntegrationError
from ..system import SystemLike, as_rig, table_names
from ..vocabulary import METHOD_CODES, Status
from ._kernel import KernelResult, run_kernel
from .flow import Flow
from .inputs import as_input, with_normal_forces
from .options import SolverOptions
from .trajectory import PAPER_LAYOUT, RIG_LAYOUT, Trajectory, make_events

__all__ = ["METHODS", "KernelResult", "SolverOptions", "initial_state", "output_times",
           "run_kernel", "simulate"]

#: method name -> kernel code (kept for compatibility; the vocabulary is
#: :class:`stickslip.vocabulary.Method`)
METHODS: dict[str, int] = METHOD_CODES


def simulate(params: SystemLike, u: Any, t_end: float, *, x0: Any = None,
             t0: float = 0.0,
             method: str = "event", rate: float | None = 100.0, eps: float = 1e-3,
             options: SolverOptions | None = None, rtol: float | None = None,
             atol: float | None = None, h_max: float | None = None,
             max_steps: int | None = None, raise_on_failure: bool = True,
             normal_force: Any = None) -> Trajectory:
    """Simulate a rig (the reference set-up by default) driven by the input ``u``.

    Parameters
    ----------
    params : Parameters or Rig
        The reference set-up's parameters (and friction laws), or any rig.
    u : float, (t_k, u_k) samples, or callable
        The input: voltage [V], torque [N m] or imposed top speed [rad/s] by the drive;
        constant, zero-order-hold samples, or u(t) (see :mod:`stickslip.simulation.inputs`).
    t_end : float
        Final time [s], > t0.
    x0 : array (2N - 1,), optional
        Initial twists [rad] then speeds [rad/s] (``(alpha, omega_u, omega_l)`` on the
        reference set-up); default rest, from which the friction elements stick until the
        input breaks them free (a speed drive's top starts at the input). The top's angle is 0
        at t0.
    t0 : float
        Initial time [s].
    method : {"event", "switch", "smooth"}
        Exact event-driven set-valued model (default), Leine's switch model, or the smoothed
        model; see :mod:`stickslip.simulation.engine`.
    rate : float or None
        Output sampling rate [Hz] (dense output); None for t0 and t_end only.
    eps : float
        Velocity band of the switch model / smoothing width [rad/s] (ignored by "event").
    options : SolverOptions, optional
        Integrator settings (default ``SolverOptions()``: rtol 1e-8, atol 1e-10).
    rtol, atol, h_max, max_steps : optional
        Shorthand for the fields of ``options`` (local error tolerances, largest step [s],
        step limit); given ones replace those of ``options``.
    raise_on_failure : bool
        Raise :class:`IntegrationError` if the integrator stops early (default); otherwise
        return the partial trajectory with its ``status`` and ``message``.
    normal_force : dict, optional
        Normal forces that vary in time, by inertia name: zero-order-hold samples
        ``(t_k, W_k)`` [s, N] (a measured weight on bit) or a constant [N], replacing the
        rig's ``normal_force`` of that inertia (:func:`~stickslip.simulation.inputs.
        with_normal_forces`).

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
    rig = as_rig(params)
    method = of_type("method", method, str, "text")
    if method not in METHOD_CODES:
        raise InputError(f"method = {method!r} is not one of {', '.join(METHOD_CODES)}")
    t0 = finite_number("t0", t0)
    t_end = finite_number("t_end", t_end)
    if not t_end > t0:
        raise InputError(f"t_end = {t_end!r} s must be greater than t0 = {t0!r} s")
    eps = finite_number("eps", eps)  # read by every method's flow, used by the smooth ones
    if method != "event":
        if not eps > 0:
            raise InputError(f"eps = {eps!r} rad/s must be > 0 for method {method!r}")
    options = _solver_options(options, rtol=rtol, atol=atol, h_max=h_max, max_steps=max_steps)
    signal = with_normal_forces(as_input(u, t0), rig, normal_force)
    flow = Flow(rig, signal, options, method=method, eps=eps)
    model = flow.model
    x = initial_state(x0, model.n_x)
    t_out = output_times(t0, t_end, rate)

    run = flow.evolve(x, t_end - t0, t0=t0, t_out=t_out, raise_on_failure=False)
    message = Status.describe(run.status)
    if run.status != OK and raise_on_failure:
        raise IntegrationError(f"simulation stopped at t = {run.t_final:.9g} s of {t_end:g} s: "
                               f"{flow.diagnose(run.status, run.x, run.modes)}",
                               status=run.status, t=run.t_final)
    n = model.n
    t_samples = run.t_out
    twists = run.states_out[:, :n - 1]
    speeds = run.states_out[:, n - 1:2 * n - 1]
    top = run.states_out[:, model.n_x]
    controller = run.states_out[:, model.controller_slice]
    angles = np.empty((t_samples.shape[0], n))  # theta_0 = top, theta_j = top + sum of twists
    angles[:, 0] = top
    if n > 1:
        np.cumsum(twists, axis=1, out=angles[:, 1:])
        angles[:, 1:] += top[:, None]
    if method == "event":
        modes = run.modes_out.copy()
    else:
        modes = _band_modes(speeds, eps)
        for j in range(n):
            if not model.has_friction(j):
                modes[:, j] = np.where(speeds[:, j] >= 0, 1, -1)
    paper = table_names(rig)
    return Trajectory(
        t=t_samples, twists=twists, speeds=speeds, angles=angles, modes=modes,
        input=signal.value(t_samples),
        events=make_events(run.event_times, run.event_info, model.names),
        x_final=run.x, modes_final=run.modes, t_final=run.t_final, method=method,
        counters=run.counters, status=run.status, message=message, names=model.names,
        friction=tuple(model.has_friction(j) for j in range(n)),
        layout=PAPER_LAYOUT if paper else RIG_LAYOUT,
        input_unit=rig.input_unit,
        controller=controller,
        motor_torque=_motor_torques(model, run.states_out, modes, signal.value(t_samples)),
        controller_names=rig.drive.controller.state_names() if rig.drive.controlled else (),
        controller_units=rig.drive.controller.state_units() if rig.drive.controlled else (),
    )


def _motor_torques(model: Any, states: NDArray[np.float64], modes: NDArray[np.int8],
                   inputs: NDArray[np.float64]) -> NDArray[np.float64]:
    """A controlled top drive's motor torque [N m] at the samples (its demand clipped to the
    limits); an empty array without a controller."""
    if not model.controlled:
        return np.empty(0)
    return model.motor_torques(states[:, :model.n_x], inputs)


def _solver_options(options: SolverOptions | None, **fields: Any) -> SolverOptions:
    """``options`` (default ``SolverOptions()``) with the given shorthand fields replaced."""
    import dataclasses

    base = SolverOptions() if options is None else options
    if not isinstance(base, SolverOptions):
        raise InputError(f"options must be a SolverOptions, not {type(base).__name__}")
    given = {name: value for name, value in fields.items() if value is not None}
    return dataclasses.replace(base, **given) if given else base


def initial_state(x0: Any, n_x: int = 3) -> NDArray[np.float64]:
    """Validated initial state of ``n_x`` numbers (twists, then speeds); rest if None."""
    if x0 is None:
        return np.zeros(n_x)
    try:
        x = np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"x0 = {x0!r} must be numbers") from None
    if x.shape != (n_x,):
        what = ("(alpha, omega_u, omega_l), three numbers" if n_x == 3 else
                f"{n_x} numbers (the twists, then the speeds)")
        raise InputError(f"x0 must be {what}; got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(f"x0 = {x.tolist()} must be finite")
    return x


def output_times(t0: float, t_end: float, rate: float | None) -> NDArray[np.float64]:
    """Sample times t0, t0 + 1/rate, ... and t_end [s]."""
    if rate is None:
        return np.array([t0, t_end])
    rate = finite_number("rate", rate)
    if not rate > 0:
        raise InputError(f"rate = {rate!r} Hz must be > 0")
    samples = (t_end - t0) * rate  # a float first: it may overflow to infinity
    if not samples <= 200_000_000:
        raise InputError(f"rate = {rate:g} Hz over {t_end - t0:g} s gives {samples:.3g} "
                         "samples (at most 2e8); lower the rate or t_end")
    n = int(math.floor(samples)) + 2
    t = t0 + np.arange(n) / rate
    t = t[t <= t_end]
    if t_end - t[-1] <= 1e-9 / rate:
        t[-1] = t_end  # the last sample is t_end up to rounding
    else:
        t = np.append(t, t_end)
    return t


def _band_modes(omega: NDArray[np.float64], eps: float) -> NDArray[np.int8]:
    """Diagnostic modes of the switch and smoothed models: stick where |omega| <= eps."""
    return np.where(np.abs(omega) <= eps, 0, np.sign(omega)).astype(np.int8)
