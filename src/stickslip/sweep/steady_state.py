"""Steady states by simulation, as on the rig: hold the input, wait for the transient to die
out, then record statistics of the last part of the motion.

The integration runs in chunks (compiled); after each chunk the recorded local maxima of
omega_l decide convergence:

* **cycle**: the last ``n_check`` maxima and the time between them agree to ``cycle_rtol``,
  allowing
  orbits with up to four maxima per period (the maxima repeat with lag k, the period is the
  time over k maxima);
* **rest / constant velocity**: no extrema in the chunk (or their spread below ``rest_speed``)
  and the vector field at the end below ``rest_speed`` in every component (both discs stuck: the
  equilibrium set; both slipping at the same speed: an isolated equilibrium). The lower disc
  stuck while the upper one creeps to rest (it approaches the equilibrium set only
  asymptotically when static and kinetic levels coincide) counts as sticking once its
  velocity is below ``rest_speed``. An isolated equilibrium reached exactly but unstable (a chain
  that arrives from a neighbouring equilibrium) is nudged by ``nudge`` [rad/s], as the rig's
  noise would, and integration goes on;
* **decay to an equilibrium**: near a Hopf point the oscillation decays so slowly that it
  would outlast any practical ``t_max``; when the amplitudes of the last oscillations fall
  geometrically (constant ratio < 1, Aitken-extrapolated limit near zero), the state is
  classified as the equilibrium it converges to.

Regimes (:class:`stickslip.vocabulary.Regime`, the experimentalist's classes): ``"sticking"``
(equilibrium set), ``"equilibrium"`` (both
discs at one constant speed), ``"stick_slip"`` (cycle in which the lower disc sticks for a
finite time), ``"cycle"`` (vibration without stick), ``"unsettled"`` (no convergence within
``t_max``). Statistics are those of the paper's experiments: mean omega_l without vibration;
the mean (and spread) of the local maxima and of the local minima with vibration (a stick
phase counts as a minimum at 0), period and stick fraction. Mean velocities over whole
periods are exact: angle increments over time.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._codes import STICK
from .._compat import renamed_fields, warn_renamed
from .._validate import check_fields, finite_array, integer, of_type, short_repr
from ..analysis.chain import Chain
from ..errors import InputError, WrongTypeError
from ..rig import Rig
from ..simulation.flow import Flow, FlowResult
from ..simulation.options import SolverOptions
from ..system import SystemLike
from ..vocabulary import REGIMES, VIBRATING, Regime

#: the regime names (an earlier name of :data:`stickslip.vocabulary.REGIMES`)
CLASSES = REGIMES
TOP = 0  # the top inertia in flow records (the upper disc)


@renamed_fields(rtol="cycle_rtol", atol="rest_speed")
@dataclass(frozen=True)
class SteadyStateOptions:
    """Settings of :func:`settle`.

    Attributes
    ----------
    t_chunk : float
        Length of each integration chunk [s].
    t_min, t_max : float
        Shortest and longest simulated time before a verdict [s].
    cycle_rtol : float
        Relative agreement of successive maxima and periods for a converged cycle (``rtol``
        in earlier versions).
    rest_speed : float
        Velocity [rad/s] (and acceleration [rad/s^2]) below which motion has settled
        (``atol`` in earlier versions). The
        remaining error of a settled velocity is about atol / |Re lambda| (about 1e-6 rad/s
        for the nominal equilibria); much smaller values sit below what the integrator
        resolves at its tolerance (the numerical solution hovers ~rtol |omega| away from an
        equilibrium when error control, not stability, limits the step).
    n_check : int
        Maxima (per lag) that must agree.
    stat_periods : int
        Periods over which cycle statistics are taken (at least ``t_stat`` seconds).
    t_stat : float
        Window for the statistics of equilibria and the minimum window for cycles [s].
    nudge : float
        Velocity perturbation [rad/s] applied to an exactly reached unstable equilibrium.
    solver : SolverOptions
        Integrator tolerances.
    """

    t_chunk: float = 40.0
    t_min: float = 40.0
    t_max: float = 3000.0
    cycle_rtol: float = 1e-6
    rest_speed: float = 1e-7
    n_check: int = 3
    stat_periods: int = 5
    t_stat: float = 20.0
    nudge: float = 1e-4
    solver: SolverOptions = field(default_factory=lambda: SolverOptions(rtol=1e-9,
                                                                        atol=1e-11))

    def __post_init__(self) -> None:
        check_fields(self)
        if not (0 < self.t_chunk and 0 <= self.t_min <= self.t_max and self.t_stat > 0):
            raise InputError("steady-state times must satisfy t_chunk > 0, 0 <= t_min <= "
                             "t_max, t_stat > 0")
        if not (0 < self.cycle_rtol < 1 and self.rest_speed > 0 and self.n_check >= 2
                and self.stat_periods >= 1):
            raise InputError("steady-state tolerances must be positive, n_check >= 2, "
                             "stat_periods >= 1")


def _modes(modes: Any, n: int) -> tuple[int, ...]:
    """Initial modes of the ``n`` inertias: one of -1, 0, +1 or INFER_MODE (2) each.

    Raises
    ------
    InputError
        For anything else (a :class:`WrongTypeError` for non-integers).
    """
    if isinstance(modes, (str, bytes)) or not hasattr(modes, "__iter__"):
        raise WrongTypeError(f"modes0 = {short_repr(modes)} must be a sequence of modes "
                             "(-1, 0, 1, or 2 to infer)")
    out = tuple(integer(f"modes0[{k}]", m) for k, m in enumerate(modes))
    if any(m not in (-1, 0, 1, 2) for m in out) or len(out) != n:
        raise InputError(f"modes0 = {short_repr(modes)} must hold one mode per inertia: -1, "
                         "0, 1, or 2 to infer")
    return out


@dataclass(frozen=True)
class SteadyState:
    """The steady state reached at one input (or parameter value).

    Attributes
    ----------
    u : float
        Input voltage [V].
    regime : str
        A :class:`~stickslip.vocabulary.Regime` value (``class`` and ``regime`` in tables and
        JSON).
    converged : bool
    t_simulated : float
        Time simulated until the verdict [s] (the statistics window included).
    x, modes : final state ``(alpha, omega_u, omega_l)`` and modes (to chain the next run).
    omega_l_min, omega_l_max, omega_l_mean, omega_u_min, omega_u_max, omega_u_mean : float
        Over the statistics window [rad/s].
    mean_local_max, mean_local_min, std_local_max, std_local_min : float
        Mean and spread of the local maxima and minima of omega_l [rad/s] (NaN without
        vibration).
    period : float
        [s] (NaN without vibration).
    stick_fraction : float
        Fraction of the window the lower disc sticks.
    """

    u: float
    regime: str
    converged: bool
    t_simulated: float
    x: tuple[float, ...]
    modes: tuple[int, ...]
    omega_l_min: float
    omega_l_max: float
    omega_l_mean: float
    omega_u_min: float
    omega_u_max: float
    omega_u_mean: float
    mean_local_max: float
    mean_local_min: float
    std_local_max: float
    std_local_min: float
    period: float
    stick_fraction: float

    @property
    def klass(self) -> str:
        """Deprecated alias of :attr:`regime`."""
        warn_renamed("SteadyState.klass", "regime")
        return self.regime

    @property
    def severity(self) -> float:
        """Stick-slip severity (omega_max - omega_min) / (2 omega_mean) of the monitored
        (bit) speed over the statistics window [-] (0 at an equilibrium; NaN at rest;
        >= 0.8 is stick-slip by the Ritto-group criterion, see
        :mod:`stickslip.analysis.severity`)."""
        if not self.omega_l_mean > 0:
            return math.nan
        return (self.omega_l_max - self.omega_l_min) / (2.0 * self.omega_l_mean)

    @property
    def vibrating(self) -> bool:
        """A settled limit cycle (stick-slip or without stick)."""
        return self.regime in VIBRATING

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["class"] = data.pop("regime")  # the public key (tables, JSON, stores)
        data["x"] = list(self.x)
        data["modes"] = list(self.modes)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SteadyState:
        data = dict(data)
        data["regime"] = data.pop("class")
        data["x"] = tuple(float(v) for v in data["x"])
        data["modes"] = tuple(int(v) for v in data["modes"])
        values: dict[str, Any] = {k: (math.nan if v is None else v) for k, v in data.items()}
        return cls(**values)


@dataclass
class _Record:
    """Accumulated history of a run: extrema of the monitored speed (omega_l) with absolute
    times."""

    monitored: int = 1
    t: float = 0.0
    max_t: list[float] = field(default_factory=list)
    max_v: list[float] = field(default_factory=list)
    min_v: list[float] = field(default_factory=list)

    def add(self, run: FlowResult, t0: float) -> None:
        max_t, max_v = run.maxima(self.monitored)
        self.max_t += (max_t + t0).tolist()
        self.max_v += max_v.tolist()
        self.min_v += run.minima(self.monitored)[1].tolist()


def _decays_too_slowly(record: _Record, opts: SteadyStateOptions) -> bool:
    """The last oscillation amplitudes fall geometrically towards zero (without stick), but
    too slowly to reach ``rest_speed`` within ``t_max``: classify by the limit instead of
    waiting."""
    n = min(len(record.max_v), len(record.min_v))
    if n < 6:
        return False
    amp = np.asarray(record.max_v[-6:]) - np.asarray(record.min_v[-6:])
    if np.any(amp <= 0):
        return False
    ratios = amp[1:] / amp[:-1]
    if not (np.all(ratios < 1.0) and np.ptp(ratios) < 0.02 * np.mean(ratios)):
        return False
    d1, d2 = amp[-1] - amp[-2], amp[-2] - amp[-3]
    limit = amp[-1] - d1 * d1 / (d1 - d2) if d1 != d2 else amp[-1]
    if not abs(limit) < 0.05 * amp[-1]:
        return False
    period = (record.max_t[-1] - record.max_t[-6]) / 5.0
    ratio = float(np.mean(ratios))
    t_needed = period * math.log(opts.rest_speed / amp[-1]) / math.log(ratio)
    return bool(record.t + t_needed > opts.t_max)


def _cycle_lag(times: list[float], values: list[float], minima: list[float],
               opts: SteadyStateOptions) -> tuple[int, float] | None:
    """(lag k, period) if the last maxima repeat with lag k <= 4 to cycle_rtol, else None.

    Agreement is measured relative to the oscillation's amplitude (maxima minus the recent
    minima, or minus 0 when the disc sticks instead of reaching a minimum), so that a tiny,
    slowly growing oscillation around an equilibrium is not mistaken for a cycle.
    """
    v = np.asarray(values)
    t = np.asarray(times)
    for k in range(1, 5):
        need = k * opts.n_check + k + 1
        if v.size < need:
            return None
        tail_v = v[-need:]
        tail_t = t[-need:]
        floor = min(minima[-need:]) if len(minima) >= need else 0.0
        scale = max(float(np.max(tail_v)) - min(floor, float(np.min(tail_v))), opts.rest_speed)
        same_v = np.all(np.abs(tail_v[k:] - tail_v[:-k]) <= opts.cycle_rtol * scale)
        periods = tail_t[k:] - tail_t[:-k]
        same_p = np.ptp(periods) <= opts.cycle_rtol * max(1.0, float(np.mean(periods)))
        if same_v and same_p:
            return k, float(np.mean(periods))
    return None


def _settled(flow: Flow, run: FlowResult, opts: SteadyStateOptions) -> bool:
    """Rest or constant speed: no oscillation left and the vector field (nearly) zero."""
    monitored = flow.model.monitored
    extrema = np.concatenate([run.maxima(monitored)[1], run.minima(monitored)[1]])
    if extrema.size and np.ptp(extrema) > opts.rest_speed:
        return False
    f = flow.vector_field(run.x, run.modes)
    if np.all(np.abs(f) <= opts.rest_speed):
        return True
    # monitored element stuck, the others creeping towards rest: the equilibrium set,
    # approached asymptotically when static and kinetic levels coincide
    speeds = flow.model.omega_index(0) + np.arange(flow.model.n)
    return bool(run.modes[monitored] == STICK and np.all(np.abs(run.x[speeds]) <= opts.rest_speed)
                and np.all(np.abs(f[speeds]) <= opts.rest_speed))


def settle(params: SystemLike, u: float, x0: Any = None,
           modes0: tuple[int, ...] | None = None, *,
           options: SteadyStateOptions = SteadyStateOptions()) -> SteadyState:
    """Simulate at constant input u (voltage [V] on the reference set-up) from x0 (twists
    then speeds; default rest) until a steady state.

    Returns a :class:`SteadyState`; its regime is ``"unsettled"`` (``converged`` False) if no
    verdict within ``options.t_max``.
    """
    of_type("options", options, SteadyStateOptions)
    flow = Flow(params, u, options.solver)
    model = flow.model
    monitored = model.monitored
    x = np.zeros(model.n_x) if x0 is None else finite_array("x0", x0)
    if x.shape != (model.n_x,):
        raise InputError(f"x0 must be {model.n_x} finite numbers (the twists, then the "
                         "speeds)")
    modes = None if modes0 is None else _modes(modes0, model.n)
    record = _Record(monitored)
    verdict = "unsettled"
    lag_period: tuple[int, float] | None = None
    while record.t < options.t_max:
        span = min(options.t_chunk, options.t_max - record.t)
        run = flow.evolve(x, span, record_extrema=True, modes0=modes)
        record.add(run, record.t)
        record.t += span
        x, modes = run.x, run.modes
        if record.t < options.t_min:
            continue
        if _settled(flow, run, options):
            if _all_slipping(model, modes):  # one common speed: an isolated equilibrium
                if _unstable_equilibrium(flow.rig, x, float(u)):
                    x = x.copy()
                    x[model.omega_index(monitored)] += options.nudge  # what noise would do
                    continue
            verdict = "rest"
            break
        lag_period = _cycle_lag(record.max_t, record.max_v, record.min_v, options)
        if lag_period is not None:
            verdict = "cycle"
            break
        if (modes[monitored] != STICK and run.event_times.size == 0
                and _decays_too_slowly(record, options)):
            verdict = "rest"
            break
    return _statistics(flow, float(u), x, modes, record, verdict, lag_period, options)


def _all_slipping(model: Any, modes: tuple[int, ...] | None) -> bool:
    """Every friction element slips, all in one direction (an isolated equilibrium)."""
    if modes is None:
        return False
    slips = {m for j, m in enumerate(modes) if model.has_friction(j)}
    return len(slips) == 1 and STICK not in slips


def _unstable_equilibrium(rig: Rig, x: NDArray[np.float64], u: float) -> bool:
    eig = np.linalg.eigvals(Chain.of(rig).jacobian(x, u))
    return bool(np.max(eig.real) > 0.0)


def _statistics(flow: Flow, u: float, x: NDArray[np.float64], modes: tuple[int, ...] | None,
                record: _Record, verdict: str, lag_period: tuple[int, float] | None,
                opts: SteadyStateOptions) -> SteadyState:
    """Run the statistics window from the converged state and summarise it."""
    if verdict == "cycle" and lag_period is not None:
        period = lag_period[1]
        window = period * max(opts.stat_periods, math.ceil(opts.t_stat / period))
    else:
        period = math.nan
        window = opts.t_stat
    run = flow.evolve(x, window, record_extrema=True, modes0=modes)
    model = flow.model
    m = model.monitored
    w_m, w_top = model.omega_index(m), model.omega_index(TOP)
    # the monitored inertia turned by the top's angle plus the change of the twists above it
    theta_l = run.theta_u + float(np.sum(run.x[:m] - x[:m]))
    stuck = modes is not None and modes[m] == STICK
    stick_l = run.stick_duration(m, window, stuck_at_start=stuck)
    maxima = run.maxima(m)[1]
    minima = run.minima(m)[1]
    stick_phases = run.mode_changes(m, to_mode=STICK).size
    if stick_phases:
        minima = np.concatenate([minima, np.zeros(stick_phases)])
    lower_values = np.concatenate([maxima, run.minima(m)[1], [x[w_m], run.x[w_m]],
                                   [0.0] if stick_l > 0 else []])
    upper_values = np.concatenate([run.maxima(TOP)[1], run.minima(TOP)[1],
                                   [x[w_top], run.x[w_top]]])
    if verdict == "rest":
        regime = Regime.STICKING if stuck else Regime.EQUILIBRIUM
    elif verdict == "cycle":
        regime = Regime.STICK_SLIP if stick_l > 0 else Regime.CYCLE
    else:
        regime = Regime.UNSETTLED
    vibrating = regime != Regime.STICKING and regime != Regime.EQUILIBRIUM and maxima.size > 0
    return SteadyState(
        u=u, regime=regime.value, converged=verdict != "unsettled",
        t_simulated=record.t + window,
        x=tuple(float(v) for v in run.x),
        modes=tuple(int(v) for v in run.modes),
        omega_l_min=float(lower_values.min()), omega_l_max=float(lower_values.max()),
        omega_l_mean=float(theta_l / window), omega_u_min=float(upper_values.min()),
        omega_u_max=float(upper_values.max()), omega_u_mean=float(run.theta_u / window),
        mean_local_max=float(maxima.mean()) if vibrating else math.nan,
        mean_local_min=float(minima.mean()) if vibrating and minima.size else math.nan,
        std_local_max=float(maxima.std()) if vibrating else math.nan,
        std_local_min=float(minima.std()) if vibrating and minima.size else math.nan,
        period=period, stick_fraction=float(stick_l / window))
