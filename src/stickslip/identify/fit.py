"""Parameter identification: fit the exact set-valued model to measured angles.

As on the paper's rig (section 3): apply a persistently exciting voltage, measure both disc
angles, and choose the parameters that make the simulated response match the measurement in a
least-squares sense. Here:

* the model is simulated with the recorded input (zero-order hold at its change points) from
  rest (or a given ``x0``), sampled at the recorded times; the initial angles of both discs are
  estimated along with the parameters (two nuisance offsets per recording), since the first
  measured sample carries its own quantisation and noise error (a floor encoder reads q/2 low
  on average) that would otherwise bias every parameter;
* residuals are the weighted velocity errors of both discs [rad/s] (default): the measured and
  the simulated angles differentiated by the same Savitzky-Golay filter
  (:func:`~stickslip.measurement.velocity_from_angle` with one fixed window), so that the
  filter's smoothing of the stick-slip kinks cancels instead of biasing the fit; or the angle
  errors [rad] (``fit_to="angles"``), or velocities then angles (``"both"``). Angle errors
  accumulate (a small parameter error shifts the stick-slip timing and the residual keeps
  growing), which makes the angle cost very rough on long records. Measured on synthetic
  records of rigs ~10 % off Table 1, started from Table 1, 80 s of +/-3 V random steps,
  4000-count encoders: the velocity fit recovered all 12 free parameters (|z| < 0.15), the
  angle fit fell into a wrong minimum (91 % fit) and so did the angle refinement of "both" even
  from the velocity solution. With 1e-3 rad white noise on a 0..3 V record the angle fit was
  exact and the velocity fit stopped at a poor minimum: excitations that dwell in voltage
  ranges with coexisting attractors (stick-slip and constant speed) make either cost
  multimodal; use several starts and excitations that reverse;
* scipy's bounded trust-region least squares (``least_squares(method="trf")``) on parameters
  scaled by their initial values, with forward-difference Jacobians (each column one
  simulation; the flow is piecewise smooth in the parameters);
* several starts (the first at ``initial``, the others log-uniformly around it) keep the best.

Identifiability is checked before and after fitting from the singular values of the
sensitivity matrix with columns scaled by the parameter values. With only voltage and angles
measured, multiplying every torque-like parameter and both inertias by one factor leaves the
angles unchanged (divide the equations of motion by that factor): if all of them are free, the
matrix has a null vector across them, and :class:`~stickslip.errors.IdentifiabilityError`
names the parameters and asks for one of them to be fixed (a measured inertia, a motor constant
from its data sheet) instead of returning arbitrary numbers.

Standard errors come from the Jacobian at the optimum. For white measurement noise the
classical cov = s^2 (J^T J)^-1 (s^2 the residual variance per degree of freedom) is right, but
encoder quantisation is not white: while a disc sticks or turns slowly its angle stays on one
count for many samples, and the classical errors come out too small (measured: estimates 4 to
14 standard errors off on the test rig). The covariance is therefore the Newey-West
heteroscedasticity- and autocorrelation-consistent sandwich
(J^T J)^-1 S (J^T J)^-1 with S = sum over lags l <= L of Bartlett weights (1 - l/(L+1)) times
sum_t r_t r_(t-l) (J_t J_(t-l)^T + J_(t-l) J_t^T) (l = 0 counted once), L the lag at which the
residual autocorrelation has fallen below 0.05. For white errors it reduces to the classical
one (checked: z-scores of repeated angle fits to white-noise data have unit spread). For
velocity residuals the same estimator is conservative: over 10 noise realisations the
z-scores spread 0.3 (white noise) to 0.1 (quantised angles), i.e. the reported errors are
about three times the actual scatter; a sandwich on the underlying angle errors instead
underestimated it threefold (the optimiser's landing point on the non-smooth residual adds
scatter no linearisation captures), so the conservative estimate is kept.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from .._io import atomic_write_json
from ..errors import IdentifiabilityError, InputError, ParameterError
from ..params import TABLE_FIELDS, UNITS, Parameters

#: scale of the nuisance angle offsets in the optimiser [rad]
OFFSET_SCALE = 1e-3

#: parameters that scale together with the torque scale (see the module docstring)
TORQUE_SCALE_GROUP = ("J_u", "k_m", "T_su", "dT_su", "b_u", "db_u", "k_theta", "J_l", "T_sl",
                      "T_cl", "b_l")


@dataclass(frozen=True)
class FitOptions:
    """Settings of :func:`identify`.

    Attributes
    ----------
    fit_to : {"velocities", "angles", "both"}
        Residuals on velocities from the angles (default), on the angles, or both in turn.
    weights : (float, float)
        Weights of the upper and lower disc residuals.
    starts : int
        Number of starts (the first at the initial parameters).
    spread : float
        Log-uniform spread of the other starts around the initial values (factor exp(+/-)).
    rank_tol : float
        Relative singular value below which the sensitivity matrix counts as rank deficient.
    max_evaluations : int
        Budget of residual evaluations per start.
    rtol : float
        Integrator tolerance of the simulations.
    seed : int
        Seed of the multi-start generator.
    check_units : bool
        Refuse data whose angles travel more than 4 times further (or less than a quarter as
        far) than the initial model predicts: the sign of angles in the wrong unit.
    """

    fit_to: str = "velocities"
    weights: tuple[float, float] = (1.0, 1.0)
    starts: int = 1
    spread: float = 0.3
    rank_tol: float = 1e-5
    max_evaluations: int = 400
    rtol: float = 1e-9
    seed: int = 0
    check_units: bool = True

    def __post_init__(self) -> None:
        if self.fit_to not in ("both", "angles", "velocities"):
            raise InputError(f"fit_to = {self.fit_to!r} must be 'both', 'angles' or "
                             "'velocities'")
        if self.starts < 1 or self.max_evaluations < 10 or not self.rank_tol > 0:
            raise InputError("starts >= 1, max_evaluations >= 10 and rank_tol > 0 required")
        if any(w < 0 for w in self.weights) or not any(w > 0 for w in self.weights):
            raise InputError(f"weights {self.weights} must be >= 0 and not all zero")


@dataclass(frozen=True, eq=False)
class FitResult:
    """Estimates, their uncertainty and how well the model fits.

    Attributes
    ----------
    params : Parameters
        The fitted parameter set (free parameters estimated, the rest as initial).
    free : tuple of str
    estimates, standard_errors : dict
        Per free parameter (units of Table 1).
    correlation : array (n, n)
        Correlation matrix of the estimates (order of ``free``).
    residual_rms : dict
        RMS error per channel [rad or rad/s] on the fitting data.
    fit_percent : dict
        100 (1 - |y - y_sim| / |y - mean y|) per channel on the fitting data.
    validation : dict or None
        ``residual_rms`` and ``fit_percent`` on the validation data.
    singular_values : array
        Of the column-scaled sensitivity matrix at the optimum (identifiability).
    cost : float
        Half the sum of squared residuals at the optimum.
    starts : tuple of dict
        Cost and status of every start.
    evaluations : int
        Residual evaluations (simulations) in total.
    message : str
    """

    params: Parameters
    free: tuple[str, ...]
    estimates: dict[str, float]
    standard_errors: dict[str, float]
    correlation: NDArray[np.float64]
    residual_rms: dict[str, float]
    fit_percent: dict[str, float]
    validation: dict[str, dict[str, float]] | None
    singular_values: NDArray[np.float64]
    cost: float
    starts: tuple[dict[str, Any], ...]
    evaluations: int
    elapsed: float
    message: str
    fit_to: str = "angles"
    residual_dof: int = 0
    _data: Any = field(default=None, repr=False)
    _validate_data: Any = field(default=None, repr=False)

    def confidence_interval(self, name: str, z: float = 1.96) -> tuple[float, float]:
        """Approximate interval estimate +/- z standard errors."""
        est, se = self.estimates[name], self.standard_errors[name]
        return est - z * se, est + z * se

    def to_dict(self) -> dict[str, Any]:
        return {"estimates": self.estimates, "standard_errors": self.standard_errors,
                "units": {n: UNITS[n] for n in self.free},
                "correlation": {"names": list(self.free), "matrix": self.correlation},
                "residual_rms": self.residual_rms, "fit_percent": self.fit_percent,
                "validation": self.validation, "singular_values": self.singular_values,
                "cost": self.cost, "residual_dof": self.residual_dof, "fit_to": self.fit_to,
                "starts": list(self.starts), "evaluations": self.evaluations,
                "elapsed_seconds": self.elapsed, "message": self.message,
                "parameters": self.params.to_dict()}

    def to_json(self, path: str | Path) -> None:
        atomic_write_json(Path(path), self.to_dict())

    def summary(self) -> str:
        lines = [f"identification ({self.fit_to}): {self.message}; {self.evaluations} "
                 f"simulations in {self.elapsed:.1f} s"]
        for name in self.free:
            lo, hi = self.confidence_interval(name)
            lines.append(f"  {name:<9} = {self.estimates[name]:>12.6g} +/- "
                         f"{self.standard_errors[name]:.2g} {UNITS[name]:<11} "
                         f"(95% ~ [{lo:.6g}, {hi:.6g}])")
        lines.append("  fit: " + ", ".join(f"{k} {v:.4f}%" for k, v in self.fit_percent.items())
                     + "; rms " + ", ".join(f"{k} {v:.3g}" for k, v in self.residual_rms.items()))
        if self.validation:
            lines.append("  validation: " + ", ".join(
                f"{k} {v:.4f}%" for k, v in self.validation["fit_percent"].items()))
        return "\n".join(lines)

    def plot(self, directory: str | Path) -> list[Path]:
        """Figures into ``directory``: measured vs simulated response, residuals, and the
        identified friction curves (the paper's Figure 5 style). Returns the files."""
        from ..plots.identification import plot_fit

        return plot_fit(self, Path(directory))


class _Problem:
    """Residuals of the model against one or more recordings."""

    def __init__(self, data: list[Any], initial: Parameters, free: tuple[str, ...],
                 options: FitOptions, x0: Any) -> None:
        from ..measurement import velocity_from_angle

        self.data = data
        self.initial = initial
        self.free = free
        self.options = options
        self.scale = np.array([abs(getattr(initial, n)) or 1.0 for n in free])
        self.evaluations = 0
        from ..measurement import default_window

        self.targets = []
        self.windows = []
        for rec in data:
            if rec.u is None or rec.theta_u is None or rec.theta_l is None:
                raise InputError(f"{rec.source}: identification needs the columns u, theta_u "
                                 "and theta_l")
            windows = (default_window(rec.t, rec.theta_u), default_window(rec.t, rec.theta_l))
            self.windows.append(windows)
            if options.fit_to == "angles":
                self.targets.append((rec.theta_u, rec.theta_l))
            else:
                self.targets.append((velocity_from_angle(rec.t, rec.theta_u, window=windows[0]),
                                     velocity_from_angle(rec.t, rec.theta_l, window=windows[1])))
        self.x0 = x0
        # nuisance unknowns: offsets of theta_u(t0) and alpha(t0) per recording [rad]
        self.n_offsets = 2 * len(data) if options.fit_to == "angles" else 0
        self.offsets = np.zeros(self.n_offsets)

    @property
    def size(self) -> int:
        return len(self.free) + self.n_offsets

    def params_of(self, z: NDArray[np.float64]) -> Parameters:
        n = len(self.free)
        return self.initial.replace(**{name: float(v) for name, v in
                                       zip(self.free, z[:n] * self.scale, strict=True)})

    def set_offsets(self, z: NDArray[np.float64]) -> None:
        self.offsets = z[len(self.free):] * OFFSET_SCALE

    def simulate(self, params: Parameters, rec: Any, k: int = 0
                 ) -> tuple[NDArray[np.float64], ...]:
        """Model response at recording k's times: (theta_u, theta_l, omega_u, omega_l)."""
        from ..model import CompiledModel
        from ..simulation.engine import SolverOptions, run_kernel
        from ..simulation.inputs import as_input

        change = np.flatnonzero(np.diff(rec.u) != 0.0) + 1
        index = np.concatenate([[0], change])
        signal = as_input((rec.t[index], rec.u[index]), float(rec.t[0]))
        d_theta, d_alpha = (self.offsets[2 * k], self.offsets[2 * k + 1]) if self.n_offsets \
            else (0.0, 0.0)
        if self.x0 is not None:
            x0 = np.asarray(self.x0, dtype=float)
        else:  # at rest, with the recorded twist
            x0 = np.array([rec.theta_l[0] - rec.theta_u[0] + d_alpha, 0.0, 0.0])
        y0 = np.array([x0[0], x0[1], x0[2], rec.theta_u[0] + d_theta])
        res = run_kernel(CompiledModel.from_params(params), y0, float(rec.t[0]),
                         float(rec.t[-1]), signal, rec.t,
                         options=SolverOptions(rtol=self.options.rtol,
                                               atol=self.options.rtol * 1e-3))
        self.evaluations += 1
        if res.status != 0 or res.y_out.shape[0] != rec.t.size:
            raise ParameterError("simulation", res.status, "failed for these parameters")
        alpha, omega_u, omega_l, theta_u = (res.y_out[:, i] for i in range(4))
        return theta_u, alpha + theta_u, omega_u, omega_l

    def residual(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        try:
            params = self.params_of(z)
            self.set_offsets(z)
            parts = []
            for k, (rec, (target_u, target_l)) in enumerate(zip(self.data, self.targets,
                                                                strict=True)):
                theta_u, theta_l, _, _ = self.simulate(params, rec, k)
                sim_u, sim_l = self.observed(k, theta_u, theta_l)
                w_u, w_l = self.options.weights
                parts += [w_u * (sim_u - target_u), w_l * (sim_l - target_l)]
            return np.concatenate(parts)
        except ParameterError:
            # outside the valid set (|dT_su| < T_su, T_cl <= T_sl, ...): a large, flat penalty
            n = sum(2 * rec.t.size for rec in self.data)
            return np.full(n, 1e3)

    def observed(self, k: int, theta_u: NDArray[np.float64], theta_l: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """What is compared with recording k: the angles, or their filtered derivatives."""
        if self.options.fit_to == "angles":
            return theta_u, theta_l
        from ..measurement import velocity_from_angle

        t = self.data[k].t
        w_u, w_l = self.windows[k]
        return (velocity_from_angle(t, theta_u, window=w_u),
                velocity_from_angle(t, theta_l, window=w_l))

    def jacobian(self, z: NDArray[np.float64], r0: NDArray[np.float64] | None = None,
                 step: float = 1e-6, central: bool = False) -> NDArray[np.float64]:
        """Forward (or central) differences in the scaled parameters, relative ``step``."""
        if r0 is None and not central:
            r0 = self.residual(z)
        cols = []
        for i in range(z.size):
            h = step * max(1.0, abs(z[i]))
            zi = z.copy()
            zi[i] += h
            if central:
                zj = z.copy()
                zj[i] -= h
                cols.append((self.residual(zi) - self.residual(zj)) / (2 * h))
            else:
                assert r0 is not None
                cols.append((self.residual(zi) - r0) / h)
        return np.column_stack(cols)


def _probe(problem: _Problem, z: NDArray[np.float64], direction: NDArray[np.float64],
           scale: float, step: float = 1e-2) -> float:
    """How much the residual changes along ``direction`` (central difference, relative to
    ``scale``, the largest singular value). Zero to the integrator's accuracy on a true null
    direction, whatever the accuracy of the individual Jacobian columns."""
    full = np.zeros(z.size)
    full[:direction.size] = direction / np.linalg.norm(direction)
    change = problem.residual(z + step * full) - problem.residual(z - step * full)
    return float(np.linalg.norm(change) / (2 * step) / scale)


def check_identifiability(problem: _Problem, z: NDArray[np.float64], options: FitOptions
                          ) -> NDArray[np.float64]:
    """Singular values of the scaled sensitivity matrix; raise if a direction of the free
    parameters leaves the residual unchanged.

    The Jacobian columns of a non-smooth model are inaccurate (a parameter moves the stick
    and slip events, and a residual sampled at fixed times is only piecewise smooth in it):
    on the test rig the exact torque-scale invariance showed as a singular value of 2e-4
    relative, the same size as genuinely weak directions. Small singular directions are
    therefore only candidates; each is probed by simulating along it (a change below
    ``rank_tol`` relative is a null direction), and so is the torque scale whenever all its
    parameters are free.
    """
    free = problem.free
    jac = problem.jacobian(z, step=1e-3, central=True)[:, :len(free)]  # not the offsets
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    if sv[0] == 0 or not np.all(np.isfinite(sv)):
        raise IdentifiabilityError("the measured angles do not depend on the free parameters "
                                   "at all (no excitation?)", [])
    if set(TORQUE_SCALE_GROUP) <= set(free):
        direction = np.array([1.0 if n in TORQUE_SCALE_GROUP else 0.0 for n in free])
        change = _probe(problem, z, direction, sv[0])
        if change < options.rank_tol:
            raise IdentifiabilityError(
                "the data cannot tell these parameters apart: "
                f"{', '.join(n for n in free if n in TORQUE_SCALE_GROUP)} (scaling them all by "
                f"one factor changes the residual by {change:.1e} relative); with only voltage "
                "and angles measured, scaling every torque-like parameter and both inertias "
                "leaves the angles unchanged: fix one of them (a measured inertia J_u or J_l, "
                "or the motor constant k_m from its data sheet)",
                [n for n in free if n in TORQUE_SCALE_GROUP])
    for k in np.flatnonzero(sv / sv[0] < 1e-2)[::-1]:
        change = _probe(problem, z, vt[k], sv[0])
        if change < options.rank_tol:
            involved = [free[i] for i in np.flatnonzero(np.abs(vt[k]) > 0.1)]
            raise IdentifiabilityError(
                "the data cannot tell these parameters apart: "
                f"{', '.join(involved)} (a combination of them changes the residual by "
                f"{change:.1e} relative); fix one of them, or record a richer excitation",
                involved)
    return sv


def _correlation_lag(series: NDArray[np.float64], limit: int) -> int:
    """First lag at which the autocorrelation of ``series`` falls below 0.05."""
    x = series - series.mean()
    n = x.size
    spectrum = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spectrum * np.conj(spectrum))[:n]
    if acf[0] <= 0:
        return 0
    acf /= acf[0]
    below = np.flatnonzero(acf[1:limit + 1] < 0.05)
    return int(below[0]) + 1 if below.size else limit


def hac_covariance(jac: NDArray[np.float64], residual: NDArray[np.float64],
                   segment_sizes: list[int], dof: int) -> tuple[NDArray[np.float64], int]:
    """Newey-West covariance of least-squares estimates for autocorrelated residuals.

    ``jac`` and ``residual`` stack time series (each recording's upper-disc then lower-disc
    channel, ``segment_sizes`` entries per recording); lags never cross a channel boundary.
    Returns the covariance (in the optimiser's variables) and the lag L used.
    """
    n, p = jac.shape
    bread = np.linalg.inv(jac.T @ jac)
    channels: list[slice] = []
    start = 0
    for size in segment_sizes:
        half = size // 2
        channels += [slice(start, start + half), slice(start + half, start + size)]
        start += size
    lag = max(_correlation_lag(residual[c], max((c.stop - c.start) // 4, 1)) for c in channels)
    scores = jac * residual[:, None]
    meat = scores.T @ scores
    for ell in range(1, lag + 1):
        weight = 1.0 - ell / (lag + 1.0)
        cross = np.zeros((p, p))
        for c in channels:
            a = scores[c]
            if a.shape[0] > ell:
                cross += a[ell:].T @ a[:-ell]
        meat += weight * (cross + cross.T)
    scale = n / dof  # small-sample correction, as s^2 uses n - p
    return scale * bread @ meat @ bread, lag


def _stats(problem: _Problem, params: Parameters, data: list[Any], *, fitted_offsets: bool = True
           ) -> dict[str, dict[str, float]]:
    rms: dict[str, float] = {}
    fit: dict[str, float] = {}
    if not fitted_offsets:
        problem.offsets = np.zeros(problem.n_offsets)
    observed = []
    for k, rec in enumerate(data):
        theta_u, theta_l, _, _ = problem.simulate(params, rec, k if fitted_offsets else 0)
        observed.append(problem.observed(k, theta_u, theta_l))
    for j, name in enumerate(("upper", "lower")):
        y = np.concatenate([target[j] for target in problem.targets])
        s = np.concatenate([obs[j] for obs in observed])
        err = s - y
        rms[name] = float(np.sqrt(np.mean(err ** 2)))
        spread = np.linalg.norm(y - y.mean())
        fit[name] = float(100.0 * (1.0 - np.linalg.norm(err) / spread)) if spread > 0 else 0.0
    return {"residual_rms": rms, "fit_percent": fit}


def identify(data: Any, *, free: Any, initial: Parameters | None = None,
             bounds: dict[str, tuple[float, float]] | None = None, validate: Any = None,
             steady_states: Any = None, x0: Any = None,
             options: FitOptions = FitOptions()) -> FitResult:
    """Fit the free parameters of ``initial`` to recordings (see the module docstring).

    Parameters
    ----------
    data : Recording or list of Recording
        Dynamic identification experiments (columns t, u, theta_u, theta_l).
    free : sequence of str
        Table-1 names to estimate; the others keep their values in ``initial``.
    initial : Parameters, optional
        Starting values and fixed parameters (default: Table 1).
    bounds : dict, optional
        ``name -> (low, high)`` in the parameter's unit (default: positive parameters > 0).
    validate : Recording or list, optional
        Separate data on which the fitted model is evaluated (not fitted).
    steady_states : list of Recording, optional
        Two-stage identification: the lower-disc friction (T_sl, T_cl, omega_sl, delta_sl,
        b_l among the free parameters) is first fitted to constant-velocity steady states
        (:func:`~stickslip.identify.steady_friction.lower_friction_points`), then the other
        free parameters to the dynamic data with that friction fixed.
    x0 : array (3,), optional
        Initial state of every simulation (default: rest with the recorded twist).
    options : FitOptions

    Raises
    ------
    IdentifiabilityError
        If the free parameters cannot be told apart from the data.
    InputError
        For unknown names, bad bounds or unusable data.
    """
    import dataclasses

    if options.fit_to != "both":
        return _identify_once(data, free=free, initial=initial, bounds=bounds,
                              validate=validate, steady_states=steady_states, x0=x0,
                              options=options)
    began = time.perf_counter()
    first = _identify_once(data, free=free, initial=initial, bounds=bounds, validate=None,
                           steady_states=steady_states, x0=x0,
                           options=dataclasses.replace(options, fit_to="velocities"))
    second = _identify_once(data, free=first.free, initial=first.params, bounds=bounds,
                            validate=validate, x0=x0,
                            options=dataclasses.replace(options, fit_to="angles", starts=1))
    return dataclasses.replace(
        second, evaluations=first.evaluations + second.evaluations,
        elapsed=time.perf_counter() - began,
        message=f"velocities: {first.message}; then angles: {second.message}")


def _identify_once(data: Any, *, free: Any, initial: Parameters | None = None,
             bounds: dict[str, tuple[float, float]] | None = None, validate: Any = None,
             steady_states: Any = None, x0: Any = None,
             options: FitOptions = FitOptions()) -> FitResult:
    """One fit with one kind of residual (see :func:`identify`)."""
    from ..measurement import Recording

    began = time.perf_counter()
    records = [data] if isinstance(data, Recording) else list(data)
    if not records:
        raise InputError("no data to fit")
    initial = initial or Parameters.nominal()
    free = tuple(free)
    unknown = [n for n in free if n not in TABLE_FIELDS]
    if unknown or not free or len(set(free)) != len(free):
        raise InputError(f"free parameters must be distinct Table-1 names; got {list(free)} "
                         f"(unknown: {unknown})")
    messages = []
    if steady_states is not None:
        from .steady_friction import fit_lower_friction

        friction_names = [n for n in ("T_sl", "T_cl", "omega_sl", "delta_sl", "b_l") if n in free]
        if friction_names:
            stage1 = fit_lower_friction(steady_states, initial, friction_names)
            initial = stage1
            free = tuple(n for n in free if n not in friction_names)
            messages.append(f"stage 1: {', '.join(friction_names)} from "
                            f"{len(list(steady_states))} steady states")
            if not free:
                raise InputError("after the steady-state stage no free parameters are left "
                                 "for the dynamic data")
    _check_data(records, initial)
    problem = _Problem(records, initial, free, options, x0)
    if options.check_units:
        _check_scale(problem)
    lower, upper = _bounds(problem, bounds)
    z0 = np.concatenate([np.ones(len(free)), np.zeros(problem.n_offsets)])
    check_identifiability(problem, z0, options)
    rng = np.random.default_rng(options.seed)
    runs = []
    best = None
    for k in range(options.starts):
        start = z0.copy()
        if k > 0:
            start[:len(free)] = np.clip(
                np.exp(rng.uniform(-options.spread, options.spread, len(free))),
                lower[:len(free)] + 1e-12, upper[:len(free)] - 1e-12)
        sol = least_squares(problem.residual, start, jac=lambda z: problem.jacobian(z),
                            bounds=(lower, upper), method="trf", x_scale="jac",
                            max_nfev=options.max_evaluations, xtol=1e-12, ftol=1e-14,
                            gtol=1e-12)
        runs.append({"start": k, "cost": float(sol.cost), "status": int(sol.status),
                     "message": str(sol.message)})
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None
    jac = problem.jacobian(best.x, best.fun)
    sv = np.asarray(np.linalg.svd(jac, compute_uv=False), dtype=float)
    dof = max(best.fun.size - problem.size, 1)
    sizes = [2 * rec.t.size for rec in records]
    try:
        cov_z, _ = hac_covariance(jac, best.fun, sizes, dof)
    except np.linalg.LinAlgError:
        raise IdentifiabilityError("the sensitivity matrix at the optimum is singular",
                                   list(free)) from None
    n = len(free)
    cov = cov_z[:n, :n] * np.outer(problem.scale, problem.scale)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    corr = cov / np.outer(np.where(se > 0, se, 1.0), np.where(se > 0, se, 1.0))
    fitted = problem.params_of(best.x)
    problem.set_offsets(best.x)
    stats = _stats(problem, fitted, records)
    validation = None
    if validate is not None:
        val = [validate] if isinstance(validate, Recording) else list(validate)
        validation = _stats(_Problem(val, fitted, free, options, x0), fitted, val,
                            fitted_offsets=False)
    best_run = runs[int(np.argmin(np.array([r["cost"] for r in runs], dtype=float)))]
    messages.append(f"best of {options.starts} start(s): {best_run['message']}")
    return FitResult(
        params=fitted, free=free,
        estimates={n: float(getattr(fitted, n)) for n in free},
        standard_errors={n: float(v) for n, v in zip(free, se, strict=True)},
        correlation=corr, residual_rms=stats["residual_rms"],
        fit_percent=stats["fit_percent"], validation=validation, singular_values=sv,
        cost=float(best.cost), starts=tuple(runs), evaluations=problem.evaluations,
        elapsed=time.perf_counter() - began, message="; ".join(messages),
        fit_to=options.fit_to, residual_dof=dof, _data=records,
        _validate_data=validate)


#: problems of :func:`~stickslip.measurement.check_excitation` that make a fit meaningless
_FATAL = ("no input voltage", "input voltage is constant", "never breaks the static friction",
          "never moves")


def _check_data(records: list[Any], initial: Parameters) -> None:
    """Refuse data that cannot excite the dynamics; warn about weak data."""
    import warnings

    from ..measurement import MeasurementWarning, check_excitation

    for rec in records:
        missing = [c for c in ("u", "theta_u", "theta_l") if getattr(rec, c) is None]
        if missing:
            raise InputError(f"{rec.source}: identification needs the columns u, theta_u and "
                             f"theta_l; missing: {', '.join(missing)}")
        problems = check_excitation(rec, initial)
        fatal = [p for p in problems if any(key in p for key in _FATAL)]
        if fatal:
            raise InputError(f"{rec.source} cannot identify the model: " + "; ".join(fatal))
        for problem in problems:
            warnings.warn(f"{rec.source}: {problem}", MeasurementWarning, stacklevel=3)


#: factors by which angles in a wrong unit travel further than in rad
_UNIT_FACTORS = {"deg": 180.0 / math.pi, "rev": 1.0 / (2.0 * math.pi), "grad": 200.0 / math.pi}


def _check_scale(problem: _Problem) -> None:
    """Compare the measured angle travel with the initial model's (units, see FitOptions)."""
    for k, rec in enumerate(problem.data):
        theta_u, theta_l, _, _ = problem.simulate(problem.initial, rec, k)
        for name, measured, simulated in (("theta_u", rec.theta_u, theta_u),
                                          ("theta_l", rec.theta_l, theta_l)):
            model = float(np.sum(np.abs(np.diff(simulated))))
            travel = float(np.sum(np.abs(np.diff(measured))))
            if model <= 0.0:
                continue
            ratio = travel / model
            if 0.25 <= ratio <= 4.0:
                continue
            unit = min(_UNIT_FACTORS, key=lambda u: abs(math.log(ratio / _UNIT_FACTORS[u])))
            raise InputError(
                f"{rec.source}: {name} travels {ratio:.3g} times as far as the model with the "
                f"initial parameters predicts ({travel:.4g} rad against {model:.4g} rad); are "
                f"the angles in {unit} rather than rad? Declare the unit when loading (or give "
                "initial parameters closer to the rig, or FitOptions(check_units=False))")


def _bounds(problem: _Problem, bounds: dict[str, tuple[float, float]] | None
            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    bounds = dict(bounds or {})
    unknown = sorted(set(bounds) - set(problem.free))
    if unknown:
        raise InputError(f"bounds for parameters that are not free: {', '.join(unknown)}")
    lower, upper = [], []
    for name, scale in zip(problem.free, problem.scale, strict=True):
        lo, hi = bounds.get(name, (-math.inf if name in ("dT_su", "db_u") else 0.0, math.inf))
        if not lo < hi:
            raise InputError(f"bounds of {name}: low {lo!r} must be < high {hi!r}")
        value = getattr(problem.initial, name)
        if not lo <= value <= hi:
            raise InputError(f"the initial {name} = {value!r} lies outside its bounds "
                             f"[{lo!r}, {hi!r}]")
        lower.append(lo / scale)
        upper.append(hi / scale)
    lower += [-np.inf] * problem.n_offsets
    upper += [np.inf] * problem.n_offsets
    return np.array(lower), np.array(upper)
