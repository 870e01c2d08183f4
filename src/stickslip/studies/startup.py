"""Start-up of a drill string from rest to a set-point speed, against the paper's closed forms.

For each set-point the rig (a top drive under speed control, or a speed-driven top) starts
from rest, with the set-point stepped at t = 0 or ramped over ``ramp`` seconds, and is
simulated exactly (every node's stick and slip located) to ``t_end``. Reported per run:

* the **break-off**: the first time the bottom (the rig's lowest friction element, the bit)
  starts to turn, and the surface torque and the twist (top angle minus bottom angle) at that
  instant, taken from a second simulation that ends exactly there;
* over the **settled second half** ``[t_end / 2, t_end]``: ``stick_slip`` if the bottom sticks
  there, else ``steady``; the cycle's period (the first peak of the surface torque's
  autocorrelation over that half, refined by a parabola through the samples: a bottom node
  may stick several times within one cycle, so break-away spacings would not be the cycle;
  ``periodicity`` is the autocorrelation there, 1 for an exactly periodic signal), the range
  of the surface torque (the first spring's torque) and of the bit speed (samples at
  ``rate``), and the fraction of time the bit is stuck (from the event times, exactly);
* next to them the closed forms of Aarsnes & Shor (2018), section 4 (strings.md section 3):
  the break-off torque tau_bar(0) = int F_c, the twist phi_bar(0), the minimum torque
  tau_min = tau_bar(0) (1 - 2 (1 - f_rat)) and the period t_p = 2 (1 - f_rat) phi_bar(0) /
  omega_TD + t_fp. On a rig made from a drill string they are the continuous string's; on any
  other rig their discrete analogues (the sum of the static levels, the twists that hold
  them, the chain's first mode with the top held; f_rat of the bottom element's law).

Units: SI with radians (set-points given in rpm are converted); torques N m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._result import ResultBase
from .._validate import finite_number
from ..errors import InputError
from ..rig import Rig
from ..system import SystemLike, as_rig

RPM = math.pi / 30.0  # rad/s per rpm
#: samples per second of a ramped set-point (a staircase, zero-order hold)
RAMP_RATE = 100.0


@dataclass(frozen=True, eq=False)
class StartupRun:
    """One start-up (see the module docstring). Times [s], torques [N m], speeds [rad/s]."""

    rpm: float
    setpoint: float
    break_off_time: float | None
    break_off_torque: float | None
    break_off_twist: float | None
    regime: str
    period: float | None
    surface_torque: tuple[float, float]
    bit_speed: tuple[float, float]
    stuck_fraction: float
    closed_form: dict[str, float | None]
    periodicity: float | None = None
    t: NDArray[np.float64] = field(default_factory=lambda: np.empty(0), repr=False)
    surface: NDArray[np.float64] = field(default_factory=lambda: np.empty(0), repr=False)
    bit: NDArray[np.float64] = field(default_factory=lambda: np.empty(0), repr=False)
    top: NDArray[np.float64] = field(default_factory=lambda: np.empty(0), repr=False)
    steps: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {"rpm": self.rpm, "setpoint": self.setpoint,
                "break_off_time": self.break_off_time,
                "break_off_torque": self.break_off_torque,
                "break_off_twist": self.break_off_twist, "regime": self.regime,
                "period": self.period, "periodicity": self.periodicity,
                "surface_torque": {"min": self.surface_torque[0],
                                   "max": self.surface_torque[1]},
                "bit_speed": {"min": self.bit_speed[0], "max": self.bit_speed[1]},
                "stuck_fraction": self.stuck_fraction, "closed_form": dict(self.closed_form),
                "steps": self.steps}


@dataclass(frozen=True, eq=False)
class StartupStudy(ResultBase):
    """Start-ups of one rig at several set-points (see the module docstring).

    Attributes
    ----------
    rig : str
    closed_forms : dict
        ``break_off_torque`` [N m], ``twist`` [rad], ``t_fp`` [s], ``f_rat``, ``delta_tau``
        [N m], ``delta_phi`` [rad], and ``source`` (``continuous string`` or ``discrete
        chain``).
    runs : tuple of StartupRun
    ramp : float or None
        Ramp time [s] of the set-point (None: a step).
    t_end : float
    bottom : str
        The inertia whose break-off and speed are reported.
    """

    rig: str
    closed_forms: dict[str, Any]
    runs: tuple[StartupRun, ...]
    ramp: float | None
    t_end: float
    bottom: str

    def to_dict(self) -> dict[str, Any]:
        return {"rig": self.rig, "closed_forms": dict(self.closed_forms),
                "ramp": self.ramp, "t_end": self.t_end, "bottom": self.bottom,
                "runs": [r.to_dict() for r in self.runs]}

    def to_dataframe(self) -> Any:
        import pandas as pd

        rows = []
        for r in self.runs:
            rows.append({"rpm": r.rpm, "break_off_time": r.break_off_time,
                         "break_off_torque": r.break_off_torque, "regime": r.regime,
                         "period": r.period, "surface_torque_min": r.surface_torque[0],
                         "surface_torque_max": r.surface_torque[1],
                         "bit_speed_min": r.bit_speed[0], "bit_speed_max": r.bit_speed[1],
                         "stuck_fraction": r.stuck_fraction,
                         "closed_form_tau_min": r.closed_form["tau_min"],
                         "closed_form_period": r.closed_form["period"]})
        return pd.DataFrame(rows)

    def summary(self) -> str:
        cf = self.closed_forms
        start = "a step" if self.ramp is None else f"a ramp of {self.ramp:g} s"
        lines = [f"start-up of {self.rig!r} from rest ({start} to the set-point, {self.t_end:g}"
                 f" s; settled half from {self.t_end / 2:g} s); closed forms "
                 f"({cf['source']}): break-off torque {cf['break_off_torque']:.6g} N m, twist "
                 f"{cf['twist']:.6g} rad, first mode (top held) {cf['t_fp']:.4g} s"]
        for r in self.runs:
            if r.break_off_time is None:
                head = "the bottom never broke free"
            else:
                head = (f"break-off at {r.break_off_time:.4g} s, {r.break_off_torque:.6g} N m, "
                        f"twist {r.break_off_twist:.5g} rad")
            lines.append(f"  {r.rpm:g} rpm: {head}; {r.regime.replace('_', '-')}")
            period = "-" if r.period is None else f"{r.period:.4g} s"
            cf_period = r.closed_form["period"]
            lines.append(f"     period {period} (closed form "
                         f"{'-' if cf_period is None else f'{cf_period:.4g} s'}), surface "
                         f"torque {r.surface_torque[0]:.5g} .. {r.surface_torque[1]:.5g} N m "
                         f"(closed-form minimum {r.closed_form['tau_min']:.5g}), bit speed "
                         f"{r.bit_speed[0]:.4g} .. {r.bit_speed[1]:.4g} rad/s, stuck "
                         f"{100 * r.stuck_fraction:.3g} % of the time")
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None) -> Any:
        from ..plots.startup import plot_startup

        return plot_startup(self, path)


def closed_forms(rig: Rig) -> dict[str, Any]:
    """The set-point-free closed forms of a rig's start-up: the continuous string's
    (:meth:`~stickslip.drillstring.DrillString.closed_forms`) on a rig made from a drill
    string, else the discrete chain's: tau_bar(0) the sum of the static levels [N m] (upper
    ends of the static intervals), phi_bar(0) = sum_i tau_i / k_i with tau_i the static levels
    below spring i [rad], t_fp the period of the chain's first mode with the top held [s],
    f_rat the kinetic over static level of the bottom element (NaN, and no tau_min, without
    a Stribeck or Coulomb law there)."""
    if rig.string is not None:
        out = rig.string.closed_forms()
        out["f_rat"] = rig.string.friction.f_rat
        out["source"] = "continuous string"
        return out
    from ..analysis.modes import natural_modes

    levels = np.zeros(rig.n)
    for j, inertia in enumerate(rig.inertias):
        if inertia.friction is not None:
            levels[j] = inertia.torque_scale * inertia.friction.static_interval()[1]
    below = np.cumsum(levels[::-1])[::-1]  # static levels from inertia i down
    twist = float(sum(below[i + 1] / rig.springs[i].k for i in range(rig.n - 1)))
    tau = float(levels.sum())
    f_rat = _kinetic_ratio(rig.inertias[rig.monitored].friction)
    t_fp = float(natural_modes(rig, top="held", count=1).periods[0]) if rig.n > 1 else math.nan
    return {"break_off_torque": tau, "twist": twist, "t_fp": t_fp,
            "tau_min": tau * (1.0 - 2.0 * (1.0 - f_rat)),
            "delta_tau": 2.0 * (1.0 - f_rat) * tau, "delta_phi": 2.0 * (1.0 - f_rat) * twist,
            "f_rat": f_rat, "source": "discrete chain"}


def _kinetic_ratio(law: Any) -> float:
    """Kinetic over static level of a Stribeck or Coulomb law (NaN for other laws)."""
    from ..friction import CoulombFriction, StribeckFriction

    if isinstance(law, StribeckFriction) and law.T_s > 0:
        return float(law.T_c / law.T_s)
    if isinstance(law, CoulombFriction) and law.static > 0:
        return float(law.kinetic / law.static)
    return math.nan


def setpoint_input(setpoint: float, ramp: float | None) -> Any:
    """The input of a start-up: the set-point [rad/s] as a constant (a step at t = 0), or a
    staircase of :data:`RAMP_RATE` steps per second rising linearly to it over ``ramp``
    seconds (each step at the ramp's mid-step value), held after."""
    if ramp is None:
        return setpoint
    n = max(1, int(math.ceil(ramp * RAMP_RATE)))
    dt = ramp / n
    times = dt * np.arange(n + 1)
    values = setpoint * np.minimum((times + 0.5 * dt) / ramp, 1.0)
    values[-1] = setpoint
    return times, values


def surface_torque(rig: Rig, twists: NDArray[np.float64],
                   speeds: NDArray[np.float64]) -> NDArray[np.float64]:
    """The first spring's torque on the top [N m] (positive when the string resists the
    drive): -(k_1 alpha_1 + c_1 (omega_2 - omega_1))."""
    spring = rig.springs[0]
    return -(spring.k * twists[..., 0] + spring.c * (speeds[..., 1] - speeds[..., 0]))


def startup_study(system: SystemLike, rpm: Sequence[float], *, ramp: float | None = None,
                  t_end: float = 80.0, rate: float = 50.0, options: Any = None,
                  ) -> StartupStudy:
    """Start-ups from rest to each set-point (see the module docstring).

    Parameters
    ----------
    system : Rig
        A rig with a controlled (top drive) or speed drive: its input is a speed [rad/s].
    rpm : sequence of float
        Set-points [rpm], > 0.
    ramp : float, optional
        Ramp time [s] of the set-point, > 0 (default: a step at t = 0).
    t_end : float
        Simulated time [s], > 0 (the second half is taken as settled).
    rate : float
        Samples per second of the torque and speed ranges and the figure [Hz].
    options : SolverOptions, optional

    Returns
    -------
    StartupStudy

    Raises
    ------
    InputError
        For a rig whose input is not a speed, no or non-positive set-points, a bad ramp or
        t_end.
    """
    from ..simulation import simulate

    rig = as_rig(system)
    if rig.input_unit != "rad/s":
        raise InputError(f"a start-up sets a speed: rig {rig.name!r} has a {rig.drive.kind} "
                         "drive (use a controlled top drive or a speed drive)")
    if rig.n < 2:
        raise InputError(f"rig {rig.name!r} has no string below its top")
    values = [finite_number("rpm", v) for v in rpm]
    if not values or any(v <= 0 for v in values):
        raise InputError(f"rpm = {list(rpm)!r}: give one or more set-points > 0 rpm")
    t_end = finite_number("t_end", t_end)
    if not t_end > 0:
        raise InputError(f"t_end = {t_end:g} s must be > 0")
    if ramp is not None:
        ramp = finite_number("ramp", ramp)
        if not 0 < ramp < t_end:
            raise InputError(f"ramp = {ramp:g} s must be > 0 and below t_end = {t_end:g} s")
    forms = closed_forms(rig)
    bottom = rig.monitored
    name = rig.names[bottom]
    runs = []
    for value in values:
        setpoint = value * RPM
        u = setpoint_input(setpoint, ramp)
        traj = simulate(rig, u, t_end, rate=rate, options=options)
        runs.append(_run(rig, traj, u, value, setpoint, bottom, name, t_end, forms, options))
    return StartupStudy(rig=rig.name, closed_forms=forms, runs=tuple(runs), ramp=ramp,
                        t_end=t_end, bottom=name)


def _run(rig: Rig, traj: Any, u: Any, rpm: float, setpoint: float, bottom: int, name: str,
         t_end: float, forms: dict[str, Any], options: Any) -> StartupRun:
    from ..simulation import simulate

    events = [e for e in traj.events if e.disc == name]
    breaks = [e.time for e in events if e.from_mode == "stick" and e.to_mode != "stick"]
    t_b = torque_b = twist_b = None
    if breaks:
        t_b = float(breaks[0])
        at = simulate(rig, u, t_b, rate=None, options=options) if t_b > 0 else None
        if at is not None:
            n = rig.n
            x = at.x_final
            twists, speeds = x[:n - 1], x[n - 1:2 * n - 1]
            torque_b = float(surface_torque(rig, twists[None, :], speeds[None, :])[0])
            twist_b = float(-np.sum(twists[:bottom]))
    half = 0.5 * t_end
    late = traj.t >= half
    surface = surface_torque(rig, traj.twists, traj.speeds)
    bit = traj.speeds[:, bottom]
    stuck = _stuck_time(events, traj.modes[0, bottom] == 0, half, t_end) / (t_end - half)
    sticks = stuck > 0.0 or any(e.time >= half for e in events if e.to_mode == "stick")
    period, periodicity = autocorrelation_period(traj.t[late], surface[late])
    cf_period = None
    if forms.get("t_fp") is not None and math.isfinite(forms["t_fp"]):
        cf_period = forms["delta_phi"] / setpoint + forms["t_fp"]
    return StartupRun(
        rpm=rpm, setpoint=setpoint, break_off_time=t_b, break_off_torque=torque_b,
        break_off_twist=twist_b, regime="stick_slip" if sticks else "steady",
        period=period if sticks else None, periodicity=periodicity if sticks else None,
        surface_torque=(float(surface[late].min()), float(surface[late].max())),
        bit_speed=(float(bit[late].min()), float(bit[late].max())), stuck_fraction=stuck,
        closed_form={"tau_min": forms["tau_min"], "period": cf_period},
        t=traj.t, surface=surface, bit=bit, top=traj.speeds[:, 0],
        steps=int(traj.counters.get("steps", 0)))


def autocorrelation_period(t: NDArray[np.float64], y: NDArray[np.float64]
                           ) -> tuple[float | None, float | None]:
    """The period [s] of a sampled signal: the lag of the largest autocorrelation after its
    first zero crossing, within half the span, refined by a parabola through the three
    samples around it (of the autocorrelation normalised by each lag's overlap), and that
    autocorrelation there (the signal's periodicity, 1 for a periodic one); (None, None)
    without a zero crossing. Samples uniform but possibly the last."""
    if t.size < 8:
        return None, None
    dt = float(np.median(np.diff(t)))
    keep = np.abs(np.diff(t, prepend=t[0] - dt) - dt) <= 1e-6 * dt  # drop a short last step
    z = y[keep] - np.mean(y[keep])
    m = z.size
    spectrum = np.fft.rfft(z, 2 * m)
    acf = np.fft.irfft(spectrum * np.conj(spectrum))[:m]
    if not acf[0] > 0:
        return None, None
    acf = acf / acf[0]  # biased: the search is not misled by the noisy long lags
    below = np.flatnonzero(acf[: m // 2] < 0)
    if below.size == 0:
        return None, None
    start = int(below[0])
    k = start + int(np.argmax(acf[start: m // 2]))
    if k <= start or k + 1 >= m:
        return None, None
    # refined on the unbiased autocorrelation (each lag by its overlap), whose peak does not
    # lean towards zero lag
    a, b, c = acf[k - 1: k + 2] * m / (m - np.arange(k - 1, k + 2))
    curvature = a - 2 * b + c
    shift = min(max(0.5 * (a - c) / curvature, -1.0), 1.0) if curvature < 0 else 0.0
    return float((k + shift) * dt), float(b - 0.25 * (a - c) * shift)


def _stuck_time(events: Sequence[Any], stuck_at_start: bool, t0: float, t1: float) -> float:
    """Time [s] within [t0, t1] the inertia of ``events`` (its mode changes in time order)
    spends stuck, from the exact event times."""
    total = 0.0
    stuck = bool(stuck_at_start)
    since = 0.0
    for e in events:
        now_stuck = e.to_mode == "stick"
        if now_stuck == stuck:
            continue
        if stuck:  # a stuck interval [since, e.time] ends
            total += max(0.0, min(e.time, t1) - max(since, t0))
        since = e.time
        stuck = now_stuck
    if stuck:
        total += max(0.0, t1 - max(since, t0))
    return total


__all__ = ["StartupRun", "StartupStudy", "autocorrelation_period", "closed_forms",
           "startup_study"]
