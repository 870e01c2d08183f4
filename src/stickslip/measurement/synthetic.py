"""A measurement model: realistic synthetic recordings from any parameter set.

The rig is simulated with the exact event-driven model (:func:`stickslip.simulate`, method
``"event"``) driven by the zero-order-hold samples of an excitation, and the sampled truth is
passed through the sensors:

1. **Delay** ``d`` [s] between the input and the measured angles (amplifier and sensor
   latency): the angles recorded at t_i are those of the rig at t_i - d. Before t = d the
   sensors report the initial angles (theta_u = 0, theta_l = alpha_0; the rig's state before
   t = 0 is not modelled). The simulation is exact at the shifted times, also when d is not a
   multiple of the sample step (it is restarted on the shifted grid, see
   :func:`synthetic_recording`).
2. **Encoder quantisation** with counts_per_rev counts per revolution: theta -> floor(theta / q)
   q, q = 2 pi / counts_per_rev; the encoders are zeroed at t = 0 for theta_u (theta_l starts
   at the initial twist), and a count is lost to the floor, so the recorded angle lies in
   (theta - q, theta], i.e. within half a count of theta - q / 2.
3. **Additive Gaussian noise** of standard deviation ``noise_std`` [rad] on the angles (and
   ``speed_noise_std`` [rad/s] on velocities if they are recorded).

The ``u`` column is the input applied at the sample times (not delayed). The metadata records
the truth: the parameters (``Parameters.to_dict()``), the excitation, every measurement
setting, and the simulator's settings and counters.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._validate import finite_array, finite_number, integer
from ..errors import InputError
from ..rig import Rig
from ..system import SystemLike, as_rig, system_dict
from .excitation import Excitation
from .recording import Recording

#: most samples of one recording (guards against a duration given in ms by mistake)
MAX_SAMPLES = 50_000_000


def synthetic_recording(params: SystemLike, excitation: Any, duration: float, *,
                        sample_rate: float = 1000.0, counts_per_rev: float | None = None,
                        noise_std: float = 0.0, delay: float = 0.0, seed: int | None = None,
                        x0: Any = None, with_velocities: bool = False,
                        speed_noise_std: float = 0.0, rtol: float = 1e-8,
                        atol: float = 1e-10) -> Recording:
    """Simulate an identification experiment and measure it like the rig does.

    Parameters
    ----------
    params : Parameters or Rig
        The true system: the reference set-up's parameters or any rig (its channels: theta_u
        and omega_u the top inertia, theta_l and omega_l the monitored one, the lowest with
        friction, as :class:`~stickslip.identify.FitProblem` reads them).
    excitation : Excitation, (t_k, u_k) samples, or float
        Input (voltage [V] on the reference set-up): an excitation spec (:mod:`.excitation`,
        its ``samples(duration)`` are used), zero-order-hold samples starting at t = 0, or a
        constant.
    duration : float
        Length of the record [s]; samples at t_i = i / sample_rate <= duration.
    sample_rate : float
        Sampling rate of the measurement [Hz].
    counts_per_rev : float, optional
        Encoder resolution (counts per revolution as counted); None for unquantised angles.
    noise_std : float
        Standard deviation of additive Gaussian noise on the angles [rad], after quantisation.
    delay : float
        Delay of the measured angles (and velocities) behind the input [s], 0 <= delay <
        duration.
    seed : int, optional
        Seed of the noise generator (the excitation has its own seed).
    x0 : array (2N - 1,), optional
        Initial twists [rad], then speeds [rad/s] (``(alpha, omega_u, omega_l)`` on the
        reference set-up); default rest.
    with_velocities : bool
        Also record omega_u, omega_l [rad/s] (delayed, with ``speed_noise_std`` noise, not
        quantised), as from tachometers; by default only the encoder angles are recorded.
    speed_noise_std : float
        Standard deviation of the velocity noise [rad/s].
    rtol, atol : float
        Tolerances of the simulation.

    Returns
    -------
    Recording
        Columns t, u, theta_u, theta_l (and omega_u, omega_l); uniform sampling; metadata
        ``synthetic = True`` and ``truth`` (parameters, excitation, settings, simulator).

    Raises
    ------
    InputError
        For invalid arguments (names the argument).
    IntegrationError
        If the simulation fails.
    """
    from ..simulation import simulate
    from ..simulation.engine import initial_state
    from ..simulation.inputs import as_input

    rig = as_rig(params, "params")
    duration = _nonnegative("duration", duration)
    sample_rate = _nonnegative("sample_rate", sample_rate)
    if not (duration > 0 and sample_rate > 0):
        raise InputError(f"duration = {duration!r} s and sample_rate = {sample_rate!r} Hz must "
                         "be > 0")
    if not duration * sample_rate < MAX_SAMPLES:
        raise InputError(f"duration = {duration:g} s at {sample_rate:g} Hz gives "
                         f"{duration * sample_rate:.3g} samples; at most {MAX_SAMPLES} are "
                         "allowed")
    noise_std = _nonnegative("noise_std", noise_std)
    speed_noise_std = _nonnegative("speed_noise_std", speed_noise_std)
    delay = _nonnegative("delay", delay)
    q: float | None = None
    if counts_per_rev is not None:
        cpr = _nonnegative("counts_per_rev", counts_per_rev)
        if not cpr >= 1:
            raise InputError(f"counts_per_rev = {counts_per_rev!r} must be >= 1 (counts per "
                             "revolution of the encoder)")
        q = 2.0 * math.pi / cpr
    if seed is not None:
        seed = integer("seed", seed, low=0)
    top_speed, m = rig.n - 1, rig.monitored  # the layout of x: twists, then speeds
    if x0 is not None:
        x0 = finite_array("x0", x0)
    if not delay < duration:
        raise InputError(f"delay = {delay!r} s leaves fewer than 2 delayed samples in "
                         f"duration = {duration!r} s")
    x_init = initial_state(x0, 2 * rig.n - 1)

    if isinstance(excitation, Excitation):
        u_samples: Any = excitation.samples(duration)
        excitation_info: dict[str, Any] = excitation.to_dict()
    elif isinstance(excitation, (int, float, np.integer, np.floating)) \
            and not isinstance(excitation, bool):
        u_samples = finite_number("excitation", excitation)
        excitation_info = {"kind": "constant", "u": u_samples}
    else:
        u_samples = excitation
        excitation_info = {"kind": "samples"}
    signal = as_input(u_samples, 0.0)
    if signal.is_callable:
        raise InputError("synthetic_recording needs an excitation spec, samples (t_k, u_k) or a "
                         "constant, not a callable (samples keep the simulation compiled)")
    if excitation_info["kind"] == "samples":
        excitation_info["n_samples"] = int(signal.times.size)

    n = int(math.floor(duration * sample_rate + 1e-9)) + 1
    if n > MAX_SAMPLES:
        raise InputError(f"duration = {duration:g} s at {sample_rate:g} Hz gives {n} samples; "
                         f"at most {MAX_SAMPLES} are allowed")
    t = np.arange(n) / sample_rate
    # first sample at or after the delay; the rig is simulated on s0 + j / rate = t_i - delay
    i0 = int(math.ceil(delay * sample_rate - 1e-9))
    if i0 > n - 2:
        raise InputError(f"delay = {delay!r} s leaves fewer than 2 delayed samples in "
                         f"duration = {duration!r} s")
    s0 = i0 / sample_rate - delay
    if s0 * sample_rate < 1e-9:
        s0 = 0.0
    t_end = s0 + (n - 1 - i0) / sample_rate
    options: dict[str, Any] = {"rtol": rtol, "atol": atol}

    theta_offset = 0.0
    x_start = x_init
    if s0 > 0.0:  # advance to the shifted grid first (exact, no interpolation)
        lead = simulate(rig, signal, s0, x0=x_init, rate=None, **options)
        x_start, theta_offset = lead.x_final, float(lead.theta_u[-1])
    traj = simulate(rig, signal, t_end, t0=s0, x0=x_start, rate=sample_rate, **options)
    if traj.t.size != n - i0:  # output_times gives exactly this grid; guard the invariant
        raise RuntimeError(f"{traj.t.size} simulated samples for {n - i0} sample times")

    # before the delay the channels hold their initial values: the top at angle 0, the
    # monitored inertia at the twists above it
    theta_u = np.concatenate([np.zeros(i0), traj.angles[:, 0] + theta_offset])
    theta_l = np.concatenate([np.full(i0, float(np.sum(x_init[:m]))),
                              traj.angles[:, m] + theta_offset])
    omega_u = np.concatenate([np.full(i0, x_init[top_speed]), traj.speeds[:, 0]])
    omega_l = np.concatenate([np.full(i0, x_init[top_speed + m]), traj.speeds[:, m]])

    if q is not None:
        theta_u = np.floor(theta_u / q) * q
        theta_l = np.floor(theta_l / q) * q
    rng = np.random.default_rng(seed)
    if noise_std > 0:
        theta_u = theta_u + rng.normal(0.0, noise_std, n)
        theta_l = theta_l + rng.normal(0.0, noise_std, n)
    speeds: dict[str, Any] = {}
    if with_velocities:
        if speed_noise_std > 0:
            omega_u = omega_u + rng.normal(0.0, speed_noise_std, n)
            omega_l = omega_l + rng.normal(0.0, speed_noise_std, n)
        speeds = {"omega_u": omega_u, "omega_l": omega_l}

    truth = {
        "params": _system_dict(rig),
        "excitation": excitation_info,
        "x0": x_init.tolist(),
        "duration": duration,
        "sample_rate": sample_rate,
        "counts_per_rev": counts_per_rev,
        "quantum": q,
        "noise_std": noise_std,
        "speed_noise_std": speed_noise_std,
        "delay": delay,
        "seed": seed,
        "simulation": {"method": traj.method, "rtol": rtol, "atol": atol,
                       "events": len(traj.events), **traj.counters},
    }
    return Recording(t=t, u=signal.value(t), theta_u=theta_u, theta_l=theta_l,
                     source="synthetic", metadata={"synthetic": True, "truth": truth},
                     **speeds)


def _system_dict(rig: Rig) -> dict[str, Any]:
    try:
        return system_dict(rig)
    except Exception:  # a custom friction law may not serialise; keep the numbers
        if rig.parameters is None:
            return {"name": rig.name, "paths": {path: rig.get(path) for path in rig.paths()}}
        from ..params import TABLE_FIELDS

        return {name: getattr(rig.parameters, name) for name in TABLE_FIELDS}


def _nonnegative(name: str, value: Any) -> float:
    out = finite_number(name, value)
    if not out >= 0:
        raise InputError(f"{name} = {value!r} must be finite and >= 0")
    return out
