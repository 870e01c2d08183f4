"""Parameter identification: fit the exact set-valued model to measured angles.

As on the paper's rig (section 3): apply a persistently exciting voltage,
measure both disc angles, and choose the parameters that make the simulated response match the
measurement in a least-squares sense. The system is the reference set-up
(:class:`~stickslip.Parameters`) or any :class:`~stickslip.rig.Rig`, with any subset of its
parameter paths free; on a rig the recording's ``theta_u`` is the top inertia and ``theta_l``
the monitored one (the lowest with friction, the bit). :func:`identify` simulates the model
with the recorded input (zero-order hold) from rest or a given ``x0``, compares the
Savitzky-Golay velocities of measured and simulated angles (default; or the angles, or
velocities then angles), simulates long recordings in pieces restarted from the measured state
(:mod:`~stickslip.identify.segments`, the starts refined as nuisance unknowns), and minimises
with scipy's bounded trust-region least squares (``least_squares(method="trf")``) from one or
several starts, after a coarse pass for long recordings. Before and after fitting,
identifiability is checked (:mod:`~stickslip.identify.identifiability`); standard errors come
from the structure of the measurement errors (white noise, encoder quantisation, the velocity
filter; Newey-West where the residuals show model misfit; :mod:`~stickslip.identify.covariance`).

The pieces: :class:`~stickslip.identify.problem.FitProblem` (residuals, bounds, unit check),
:mod:`.identifiability`, :mod:`.covariance`, :class:`~stickslip.identify.response.FitResponse`
(the fitted responses a :class:`FitResult` keeps for its figures). The method, its choices and
what they gave on synthetic rigs are in ``docs/identification.md``.

References: Mihajlović, van de Wouw, Nijmeijer et al., "Friction-induced limit cycling in
flexible rotor systems: an experimental drill-string set-up", Nonlinear Dynamics (the paper
of this package, see the README); W. K. Newey, K. D. West, "A simple, positive semi-definite,
heteroskedasticity and autocorrelation consistent covariance matrix", Econometrica 55 (1987).
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from .._result import ResultBase
from .._validate import check_fields, of_type
from ..errors import IdentifiabilityError, InputError, WrongTypeError
from ..measurement.units import positive_number
from ..params import Parameters
from ..paths import ParameterPath
from ..rig import Rig
from ..system import SystemLike, as_rig, public_system, system_dict, table_names
from .covariance import MISFIT_LIMIT, hac_covariance, measurement_covariance, misfit_ratio
from .identifiability import TORQUE_SCALE_GROUP, check_identifiability
from .problem import OFFSET_SCALE, FitProblem, canonical_path, chain_layout, is_signed
from .response import DISCS, FitResponse, fit_percent

if TYPE_CHECKING:
    import pandas as pd

    from ..studies.characteristics import FrictionCharacteristics

__all__ = ["OFFSET_SCALE", "TORQUE_SCALE_GROUP", "FitOptions", "FitProblem", "FitResponse",
           "FitResult", "check_identifiability", "hac_covariance", "identify"]

#: suffixes that name a figure file; any other ``plot()`` path counts as a directory (old use)
_FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


@dataclass(frozen=True)
class FitOptions:
    """Settings of :func:`identify`.

    Attributes
    ----------
    fit_to : {"velocities", "angles", "both"}
        Residuals on velocities from the angles (default), on the angles, or both in turn.
    weights : (float, float)
        Weights of the upper and lower disc residuals (on a rig: the top and the monitored
        inertia).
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
    pair : str
        Runge-Kutta pair of the simulations (see :class:`~stickslip.SolverOptions`): the
        5th-order pair by default. The fit's Jacobian is a difference quotient of simulations
        and its covariance follows from it, which needs the simulated response to vary
        smoothly with the parameters; the 8th-order pair's fewer, longer steps (and the
        checks of its dense output at 500-2000 samples a second) switch the step sequence
        with the parameters, and its 95 % intervals held the truth in 85 % of 20 repeated
        recordings for dT_su, against 100 % with the 5th order
        (``tests/test_identify_noise.py``).
    seed : int
        Seed of the multi-start generator.
    check_units : bool
        Refuse data whose angles travel more than 4 times further (or less than a quarter as
        far) than the initial model predicts: the sign of angles in the wrong unit.
    segment : float or None
        Length [s] of the pieces a long recording is simulated in, each restarted from the
        state measured at its start and refined by the fit (:mod:`.segments`; boundaries
        moved into rest phases of the monitored inertia where possible). Records up to 1.5
        segments stay one simulation; None: always one. Only on two-inertia systems (the
        reference set-up, a top and a bit), whose whole state the two channels measure; on
        longer chains every recording is one simulation. One simulation over a long record is
        hypersensitive to the parameters (the phase of a limit cycle drifts, holds in the
        unstable range amplify noise), and the fit then stalls far from the truth.
    quantum : float or None
        Encoder count [rad] for the quantisation term of the standard errors
        (:func:`~stickslip.identify.covariance.quantisation_meat`); default: declared by the
        recording's metadata, else found in its angles, else none.
    covariance : {"measurement", "newey-west"}
        How the standard errors treat correlated residuals: from the structure of the
        measurement errors (white angle noise estimated per channel, the encoder's
        quantisation, the Savitzky-Golay filter of velocity residuals;
        :func:`~stickslip.identify.covariance.measurement_covariance`, the default), or
        Newey-West from the residuals' own autocorrelation (robust to other error structures,
        conservative for velocities: about five times the actual spread). The measurement
        covariance is used only where the model fits to the noise: residuals with more than
        4 times the power the measurement noise explains (a wrong law, a parameter held at a
        wrong value) get Newey-West, and the fit's message says so.
    """

    fit_to: str = "velocities"
    weights: tuple[float, float] = (1.0, 1.0)
    starts: int = 1
    spread: float = 0.3
    rank_tol: float = 1e-5
    max_evaluations: int = 400
    rtol: float = 1e-9
    pair: str = "dp5"
    seed: int = 0
    check_units: bool = True
    segment: float | None = 20.0
    quantum: float | None = None
    covariance: str = "measurement"

    def __post_init__(self) -> None:
        check_fields(self)
        if self.fit_to not in ("both", "angles", "velocities"):
            raise InputError(f"fit_to = {self.fit_to!r} must be 'both', 'angles' or "
                             "'velocities'")
        if self.starts < 1 or self.max_evaluations < 10 or not self.rank_tol > 0:
            raise InputError("starts >= 1, max_evaluations >= 10 and rank_tol > 0 required")
        if any(w < 0 for w in self.weights) or not any(w > 0 for w in self.weights):
            raise InputError(f"weights {self.weights} must be >= 0 and not all zero")
        if self.segment is not None:
            positive_number("FitOptions.segment [s]", self.segment)
        if self.covariance not in ("measurement", "newey-west"):
            raise InputError(f"covariance = {self.covariance!r} must be 'measurement' or "
                             "'newey-west'")
        if self.quantum is not None:
            positive_number("FitOptions.quantum [rad]", self.quantum)
        from ..vocabulary import Pair

        if self.pair not in [p.value for p in Pair]:
            raise InputError(f"pair = {self.pair!r} must be one of "
                             f"{', '.join(p.value for p in Pair)}")


@dataclass(frozen=True, eq=False)
class FitResult(ResultBase):
    """Estimates, their uncertainty and how well the model fits.

    Attributes
    ----------
    rig : Rig
        The fitted system (free parameters estimated, the rest as initial). :attr:`params`
        gives it as the user gave it: :class:`~stickslip.Parameters` when Parameters were
        fitted in Table 1 names, else the rig (also for a rig path freed on Parameters);
        ``params.to_toml(path)`` writes either.
    free : tuple of str
        The free parameter paths, as given (Table 1 names or rig paths).
    estimates, standard_errors : dict
        Per free parameter (in its unit, see ``units``).
    correlation : array (n, n)
        Correlation matrix of the estimates (order of ``free``).
    residual_rms : dict
        RMS error per channel (``"upper"``, ``"lower"``: the top and the monitored inertia,
        see ``channels``) on the fitting data, in the unit of the fitted quantity [rad/s or
        rad].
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
    elapsed : float
        Wall-clock time of the identification [s].
    message : str
    fit_to : {"velocities", "angles", "both"}
        The residuals used, as requested in :class:`FitOptions`; for ``"both"`` the
        statistics and responses are those of the final (angle) stage.
    residual_dof : int
        Residual degrees of freedom (residuals minus optimiser variables).
    responses : tuple of FitResponse
        Measured and simulated response to every fitted recording (role ``"fit"``) and every
        validation recording (role ``"validation"``), with the final estimates.
    initial : dict
        Starting value of every free parameter (in its unit).
    bounds : dict
        ``name -> (low, high)`` of every free parameter (in its unit).
    friction_characteristics : dict
        ``"upper"``/``"lower"`` (on a rig: the name of every inertia with friction) ->
        characteristic numbers of the fitted friction laws
        (:func:`stickslip.studies.characteristics.characteristics`: minimum, steepest negative
        slope, ...; of the law itself, in friction coefficients when the law is scaled by a
        normal force), marked in the friction figure.
    units : dict
        SI unit of every free parameter (Table 1 units for Table 1 names, else
        :meth:`ParameterPath.unit`).
    channels : dict
        ``"upper"``/``"lower"`` -> the name of the inertia of that channel: the top and the
        monitored inertia (``upper``, ``lower`` on the reference set-up).
    """

    rig: Rig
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
    fit_to: str
    residual_dof: int = 0
    responses: tuple[FitResponse, ...] = field(default=(), repr=False)
    initial: dict[str, float] = field(default_factory=dict)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    friction_characteristics: dict[str, FrictionCharacteristics] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    channels: dict[str, str] = field(default_factory=lambda: dict(zip(DISCS, DISCS,
                                                                       strict=True)))

    @property
    def params(self) -> Any:
        """The fitted system as given: :class:`~stickslip.Parameters` or the rig."""
        return public_system(self.rig)

    def unit(self, name: str) -> str:
        """SI unit of the free parameter ``name``."""
        if name in self.units:
            return self.units[name]
        return parameter_unit(self.rig, name)

    def confidence_interval(self, name: str, z: float = 1.96) -> tuple[float, float]:
        """Approximate interval estimate +/- z standard errors (in the parameter's unit)."""
        est, se = self.estimates[name], self.standard_errors[name]
        return est - z * se, est + z * se

    def to_dict(self) -> dict[str, Any]:
        """Estimates, errors, statistics and the fitted system, whole (the JSON file):
        ``parameters`` (its Table 1 dict, or the rig's table), ``system`` (which of the two:
        ``"parameters"`` or ``"rig"``) and ``rig`` (the fitted rig's table either way, its
        layout and every number, fixed or fitted); a rig's adds ``channels``. Everything read
        from the file (``uncertainty --fit``) comes from this system, not from defaults."""
        out = {"estimates": self.estimates, "standard_errors": self.standard_errors,
                "units": {n: self.unit(n) for n in self.free},
                "correlation": {"names": list(self.free), "matrix": self.correlation},
                "residual_rms": self.residual_rms, "fit_percent": self.fit_percent,
                "validation": self.validation, "singular_values": self.singular_values,
                "cost": self.cost, "residual_dof": self.residual_dof, "fit_to": self.fit_to,
                "starts": list(self.starts), "evaluations": self.evaluations,
                "elapsed_seconds": self.elapsed, "message": self.message,
                "initial": self.initial,
                "bounds": {n: list(b) for n, b in self.bounds.items()},
                "responses": [r.to_dict() for r in self.responses],
                "friction_characteristics": {disc: c.to_dict() for disc, c in
                                             self.friction_characteristics.items()},
                "parameters": system_dict(self.rig),
                "system": "parameters" if table_names(self.rig) else "rig",
                "rig": self.rig.to_dict()}
        if not table_names(self.rig):
            out["channels"] = dict(self.channels)
        return out

    def to_dataframe(self) -> pd.DataFrame:
        """One row per free parameter: ``parameter``, ``unit``, ``estimate``,
        ``standard_error``, ``initial``, ``lower``, ``upper`` (in the parameter's unit; NaN
        where a value was not recorded)."""
        import pandas as pd

        nan = float("nan")
        return pd.DataFrame(
            [{"parameter": n, "unit": self.unit(n), "estimate": self.estimates[n],
              "standard_error": self.standard_errors[n], "initial": self.initial.get(n, nan),
              "lower": self.bounds.get(n, (nan, nan))[0],
              "upper": self.bounds.get(n, (nan, nan))[1]} for n in self.free],
            columns=["parameter", "unit", "estimate", "standard_error", "initial", "lower",
                     "upper"])

    def summary(self) -> str:
        """The estimates with 95 % intervals and the fit, as a few lines."""
        lines = [f"identification ({self.fit_to}): {self.message}; {self.evaluations} "
                 f"simulations in {self.elapsed:.1f} s"]
        if not table_names(self.rig):
            lines.append(f"  rig {self.rig.name!r}: channel upper = top inertia "
                         f"{self.channels['upper']!r}, lower = monitored inertia "
                         f"{self.channels['lower']!r}")
        width = max([9, *(len(name) for name in self.free)])
        for name in self.free:
            lo, hi = self.confidence_interval(name)
            lines.append(f"  {name:<{width}} = {self.estimates[name]:>12.6g} +/- "
                         f"{self.standard_errors[name]:.2g} {self.unit(name):<11} "
                         f"(95% ~ [{lo:.6g}, {hi:.6g}])")
        lines.append("  fit: " + ", ".join(f"{k} {v:.4f}%" for k, v in self.fit_percent.items())
                     + "; rms " + ", ".join(f"{k} {v:.3g}" for k, v in self.residual_rms.items()))
        if self.validation:
            lines.append("  validation: " + ", ".join(
                f"{k} {v:.4f}%" for k, v in self.validation["fit_percent"].items()))
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None, **options: Any) -> Any:
        """One figure: measured and simulated fitted quantity over time for both discs, the
        fitted data and the validation data side by side, residuals below (see
        :func:`stickslip.plots.identification.plot_fit`); saved to ``path`` when given.

        Deprecated: a ``path`` that is an existing directory, or has no suffix, writes the
        report figures as :meth:`save_figures` does and returns the list of files.
        """
        if path is not None and (Path(path).is_dir() or not Path(path).suffix):
            warnings.warn("FitResult.plot(directory) is deprecated: use "
                          "FitResult.save_figures(directory); plot(path) draws one figure",
                          DeprecationWarning, stacklevel=2)
            return self.save_figures(path)
        from ..plots.identification import plot_fit

        return plot_fit(self, path, **options)

    def save_figures(self, directory: str | Path) -> list[Path]:
        """Write ``response.png`` (measured vs simulated angles and speeds), ``residuals.png``
        (angle residuals) and ``friction.png`` (the identified friction curves, the paper's
        Figure 5 style) into ``directory`` (created if missing). Returns the files.

        The friction figure draws the reference set-up's two laws: a rig of the reference
        layout is drawn as its :class:`Parameters`; other rigs raise :class:`InputError`
        (use :meth:`plot`)."""
        from ..plots.identification import save_fit_figures

        result = self
        if not table_names(self.rig):
            try:
                result = dataclasses.replace(
                    self, rig=Rig.named_by_table(self.rig.to_parameters()))
            except InputError:
                raise InputError(f"the report figures draw the two friction laws of the "
                                 f"reference set-up; rig {self.rig.name!r} has another "
                                 "layout: use FitResult.plot(path) for its response") from None
        return save_fit_figures(result, Path(directory))


def identify(data: Any, *, free: Any, initial: SystemLike | None = None,
             bounds: dict[str, tuple[float, float]] | None = None, validate: Any = None,
             steady_states: Any = None, x0: Any = None,
             options: FitOptions = FitOptions()) -> FitResult:
    """Fit the free parameters of ``initial`` to recordings (see the module docstring).

    Parameters
    ----------
    data : Recording or list of Recording
        Dynamic identification experiments (columns t [s], u [V] (the drive's unit on a rig:
        [N m] for a torque drive, [rad/s] for a speed drive), theta_u, theta_l [rad]). On a
        rig, theta_u is the top inertia and theta_l the monitored one (the lowest with
        friction: the bit).
    free : sequence of str
        Parameter paths to estimate: Table-1 names on Parameters and on a rig of the
        reference layout, rig paths (``bit.friction.T_s``, ``spring1.k``, ``bit.J``,
        ``lower.friction.scale``, ...) on rigs and on Parameters; the others keep their
        values in ``initial``.
    initial : Parameters or Rig, optional
        Starting values and fixed parameters (default: Table 1).
    bounds : dict, optional
        ``name -> (low, high)`` in the parameter's unit (default ``(0, inf)``; the asymmetry
        terms dT_su, db_u and rig paths ending in ``.friction.dT_s``, ``.friction.db`` are
        unbounded).
    validate : Recording or list, optional
        Separate data on which the fitted model is evaluated (not fitted).
    steady_states : list of Recording, optional
        Two-stage identification: the lower-disc friction (T_sl, T_cl, omega_sl, delta_sl,
        b_l among the free parameters) is first fitted to constant-velocity steady states
        (:func:`~stickslip.identify.steady_friction.lower_friction_points`), then the other
        free parameters to the dynamic data with that friction fixed. The reference layout
        only (Parameters, or a rig with inertias ``upper`` and ``lower``).
    x0 : array (2N - 1,), optional
        Initial state of every simulation: twists [rad], then speeds [rad/s], top to bottom
        ((alpha, omega_u, omega_l) on the reference set-up); default: rest with the recorded
        twist (on a rig shared by the springs above the monitored inertia in proportion to
        their compliances 1/k_i).
    options : FitOptions

    Returns
    -------
    FitResult
        With the fitted and validation responses in ``responses``.

    Raises
    ------
    IdentifiabilityError
        If the free parameters cannot be told apart from the data.
    InputError
        For unknown paths (naming the nearest valid ones), bad bounds, an ``x0`` of the wrong
        size, steady states on a rig that is not of the reference layout, or unusable data.
    IntegrationError
        If the model cannot be simulated with the initial or the fitted parameters.
    """
    of_type("options", options, FitOptions)
    if steady_states is not None:
        steady_states = _recordings("steady_states", steady_states)
    if validate is not None:
        validate = _recordings("validate", validate)
        if not validate:
            raise InputError("validate holds no recording (give None for no validation)")
    if options.fit_to != "both":
        return _identify_once(data, free=free, initial=initial, bounds=bounds,
                              validate=validate, steady_states=steady_states, x0=x0,
                              options=options)
    began = time.perf_counter()
    first = _identify_once(data, free=free, initial=initial, bounds=bounds, validate=None,
                           steady_states=steady_states, x0=x0,
                           options=dataclasses.replace(options, fit_to="velocities"))
    second = _identify_once(data, free=first.free, initial=first.rig, bounds=bounds,
                            validate=validate, x0=x0,
                            options=dataclasses.replace(options, fit_to="angles", starts=1))
    return dataclasses.replace(
        second, evaluations=first.evaluations + second.evaluations,
        elapsed=time.perf_counter() - began, fit_to="both", initial=first.initial,
        message=f"velocities: {first.message}; then angles: {second.message}")


def _identify_once(data: Any, *, free: Any, initial: SystemLike | None = None,
                   bounds: dict[str, tuple[float, float]] | None = None, validate: Any = None,
                   steady_states: Any = None, x0: Any = None,
                   options: FitOptions = FitOptions()) -> FitResult:
    """One fit with one kind of residual (see :func:`identify`)."""
    from ..measurement import Recording

    began = time.perf_counter()
    of_type("options", options, FitOptions)
    records = _recordings("data", data)
    if not records:
        raise InputError("no data to fit")
    try:
        system = as_rig(Parameters.nominal() if initial is None else initial)
    except InputError:
        raise InputError(f"initial must be a stickslip.Parameters or stickslip.Rig, not "
                         f"{type(initial).__name__}") from None
    free = _checked_free(system, free)
    messages = []
    if steady_states is not None:
        from .steady_friction import (
            LOWER_FRICTION_PATHS,
            check_reference_layout,
            fit_lower_friction,
        )

        check_reference_layout(system)
        # in the order of LOWER_FRICTION_PATHS (T_s, T_c, omega_s, delta, b)
        friction_names = sorted(
            (n for n in free if canonical_path(system, n) in LOWER_FRICTION_PATHS),
            key=lambda n: LOWER_FRICTION_PATHS.index(canonical_path(system, n)))
        if friction_names:
            stage1 = fit_lower_friction(steady_states, system, friction_names)
            system = stage1
            free = tuple(n for n in free if n not in friction_names)
            messages.append(f"stage 1: {', '.join(friction_names)} from "
                            f"{len(list(steady_states))} steady states")
            if not free:
                raise InputError("after the steady-state stage no free parameters are left "
                                 "for the dynamic data")
    # weak data warn, and the warnings change what the estimates mean: they also go into the
    # fit's message (in its JSON), so that they survive --quiet and a log without stderr
    messages += [f"data: {w}" for w in _check_data(records, system, free)]
    problem = FitProblem(records, system, free, options, x0)
    if options.check_units:
        problem.check_units()
    limits = problem.parameter_bounds(bounds)
    lower, upper = problem.bounds(limits)
    z0 = problem.start.copy()  # the initial values (signed), zero angle offsets
    check_identifiability(problem, z0, options)
    rng = np.random.default_rng(options.seed)
    runs = []
    best = None
    for k in range(options.starts):
        start = z0.copy()
        if k > 0:
            start[:len(free)] = np.clip(
                z0[:len(free)] * np.exp(rng.uniform(-options.spread, options.spread,
                                                    len(free))),
                lower[:len(free)] + 1e-12, upper[:len(free)] - 1e-12)
        if len(problem.pieces) > len(records):
            start[:len(free)] = _coarse_start(records, system, free, options, x0, limits,
                                              start[:len(free)], problem)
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
    n = len(free)
    # a nuisance the data do not see (the twist of a piece in which nothing slips) has a zero
    # column: it is left out of the covariance instead of making it singular
    norms = np.linalg.norm(jac, axis=0)
    seen = np.concatenate([np.ones(n, dtype=bool), norms[n:] > 1e-9 * norms[:n].max()])
    try:
        robust = options.covariance == "newey-west"
        if not robust:
            problem.set_offsets(best.x)
            blocks = problem.error_blocks(problem.params_of(best.x), options.quantum)
            ratio = misfit_ratio(best.fun, blocks)
            robust = ratio > MISFIT_LIMIT
            if robust:
                messages.append(f"the residuals carry {ratio:.3g} times the power of the "
                                "measurement noise (model misfit): standard errors by "
                                "Newey-West")
            else:
                cov_z = measurement_covariance(jac[:, seen], best.fun, blocks, dof)
        if robust:
            cov_z, _ = hac_covariance(jac[:, seen], best.fun, problem.piece_sizes, dof)
    except np.linalg.LinAlgError:
        raise IdentifiabilityError("the sensitivity matrix at the optimum is singular",
                                   list(free)) from None
    cov = cov_z[:n, :n] * np.outer(problem.scale, problem.scale)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    corr = cov / np.outer(np.where(se > 0, se, 1.0), np.where(se > 0, se, 1.0))
    fitted = problem.params_of(best.x)
    problem.set_offsets(best.x)
    # the responses are simulated once, here, for the statistics and for every figure
    responses = [problem.response(fitted, k, "fit") for k in range(len(records))]
    stats = _stats(responses)
    validation = None
    if validate is not None:
        val = [validate] if isinstance(validate, Recording) else list(validate)
        # the validation data are not fitted: no angle offsets (they stay zero)
        checking = FitProblem(val, fitted, free, options, x0)
        val_responses = [checking.response(fitted, k, "validation") for k in range(len(val))]
        validation = _stats(val_responses)
        responses += val_responses
    best_run = runs[int(np.argmin(np.array([r["cost"] for r in runs], dtype=float)))]
    if len(problem.pieces) > len(records):
        messages.append(f"simulated in {len(problem.pieces)} pieces of about "
                        f"{options.segment:g} s, each from the state measured at its start")
    messages.append(f"best of {options.starts} start(s): {best_run['message']}")
    return FitResult(
        rig=fitted, free=free,
        estimates={n: path.get(fitted) for n, path in zip(free, problem.paths, strict=True)},
        standard_errors={n: float(v) for n, v in zip(free, se, strict=True)},
        correlation=corr, residual_rms=stats["residual_rms"],
        fit_percent=stats["fit_percent"], validation=validation, singular_values=sv,
        cost=float(best.cost), starts=tuple(runs), evaluations=problem.evaluations,
        elapsed=time.perf_counter() - began, message="; ".join(messages),
        fit_to=options.fit_to, residual_dof=dof, responses=tuple(responses),
        initial={n: path.get(system) for n, path in zip(free, problem.paths, strict=True)},
        bounds=limits, friction_characteristics=_friction_characteristics(fitted),
        units={n: parameter_unit(system, n) for n in free},
        channels=dict(zip(DISCS, problem.channels, strict=True)))


#: the coarse pass of a long fit: pieces this many times shorter, every COARSE_STRIDE-th
#: sample, loose tolerances and at most COARSE_EVALUATIONS residuals
COARSE_DIVISOR, COARSE_STRIDE, COARSE_EVALUATIONS = 4.0, 5, 40


def _coarse_start(records: list[Any], system: Rig, free: tuple[str, ...],
                  options: FitOptions, x0: Any, limits: dict[str, tuple[float, float]],
                  start: NDArray[np.float64], problem: FitProblem) -> NDArray[np.float64]:
    """Free parameters (scaled as in ``problem``) from a quick fit on pieces four times
    shorter, at a fifth of the samples: the start of the fit of a long recording.

    Even a 20-s piece can hold a hold in the unstable range or a coexistence of attractors
    where, from 10 % off, the model's motion differs in kind from the measured one; the fit
    then stalls (measured: 2 of 3 random 200-s records at 500 Hz). Pieces of 5 s keep every
    simulation close to the measurement; this pass brings the parameters near enough for the
    full fit to converge (a few per cent), at about a third of its cost."""
    assert options.segment is not None  # only long recordings split into pieces get here
    coarse = FitProblem(records, system, free,
                        dataclasses.replace(options, segment=options.segment / COARSE_DIVISOR),
                        x0, stride=COARSE_STRIDE)
    low, high = coarse.bounds(limits)
    z = coarse.start.copy()
    z[:len(free)] = start
    sol = least_squares(coarse.residual, z, jac=lambda v: coarse.jacobian(v),
                        bounds=(low, high), method="trf", x_scale="jac",
                        max_nfev=COARSE_EVALUATIONS, xtol=1e-6, ftol=1e-6, gtol=1e-8)
    problem.evaluations += coarse.evaluations
    values: NDArray[np.float64] = np.clip(sol.x[:len(free)], low[:len(free)],
                                          high[:len(free)])
    return values


def _stats(responses: list[FitResponse]) -> dict[str, dict[str, float]]:
    """RMS error and normalised fit per disc over all the responses together."""
    rms: dict[str, float] = {}
    fit: dict[str, float] = {}
    for j, name in enumerate(DISCS):
        y = np.concatenate([r.measured[j] for r in responses])
        s = np.concatenate([r.simulated[j] for r in responses])
        rms[name] = float(np.sqrt(np.mean((s - y) ** 2)))
        fit[name] = fit_percent(y, s)
    return {"residual_rms": rms, "fit_percent": fit}


def parameter_unit(system: Rig, name: str) -> str:
    """SI unit of the parameter ``name`` on ``system`` (:meth:`ParameterPath.unit`: Table 1's
    for a Table 1 name)."""
    return ParameterPath(name).unit(system)


def _recordings(name: str, data: Any) -> list[Any]:
    """``data`` (a Recording or a sequence of them) as a list of recordings, or one
    :class:`WrongTypeError` naming ``name``."""
    from ..measurement import Recording

    if isinstance(data, Recording):
        return [data]
    if isinstance(data, (str, bytes)) or not hasattr(data, "__iter__"):
        raise WrongTypeError(f"{name} must be a Recording or a list of them (load_recording), "
                             f"not {type(data).__name__}")
    records = list(data)
    for k, rec in enumerate(records):
        if not isinstance(rec, Recording):
            raise WrongTypeError(f"{name}[{k}] must be a Recording, not {type(rec).__name__}")
    return records


def _checked_free(initial: Rig, free: Any) -> tuple[str, ...]:
    """The free parameter paths as a tuple of names, each checked to exist on ``initial``
    (:meth:`ParameterPath.on`), none the input, none twice (also not as a Table 1 name and
    its rig path)."""
    if isinstance(free, str):
        free = [n.strip() for n in free.split(",") if n.strip()]
    if isinstance(free, bytes) or not hasattr(free, "__iter__"):
        raise WrongTypeError(f"free parameters must be parameter paths (a list of names), not "
                             f"{type(free).__name__}")
    names = tuple(free)
    if not names or not all(isinstance(n, str) for n in names) \
            or len(set(names)) != len(names):
        raise InputError(f"free parameters must be distinct parameter paths (Table-1 names or "
                         f"rig paths); got {list(names)}")
    for name in names:
        try:
            path = ParameterPath.on(initial, name)
        except InputError as exc:
            raise InputError(f"free parameters: {exc}") from None
        if path.is_input:
            raise InputError(f"free parameters: {name!r} is the input, which the recording "
                             "holds (column u); it is not fitted")
    seen: dict[str, str] = {}
    for name in names:
        target = canonical_path(initial, name)
        if target in seen:
            raise InputError(f"free parameters: {seen[target]!r} and {name!r} are the same "
                             f"number ({target}); free it once")
        seen[target] = name
    return names


def _friction_characteristics(system: Rig) -> dict[str, FrictionCharacteristics]:
    """Characteristic numbers of the fitted friction laws, by the name of every inertia with
    friction (``upper``/``lower`` on the reference set-up). A law whose numbers cannot be
    found (the search for the Stribeck minimum fails on a law without a viscous term) is
    left out: the figure then draws it without marks."""
    from ..studies.characteristics import characteristics

    laws = {inertia.name: inertia.friction for inertia in system.inertias
            if inertia.friction is not None}
    out: dict[str, FrictionCharacteristics] = {}
    for name, law in laws.items():
        try:
            out[name] = characteristics(law)
        except (ValueError, ArithmeticError):
            continue
    return out


def _check_data(records: list[Any], initial: Rig, free: tuple[str, ...] = ()
                ) -> list[str]:
    """Refuse data that cannot excite the dynamics (fatal excitation problems); warn about
    weak data, and return the warnings' texts. The checks that need the physics (break-away,
    time scales) run on the reference layout only; on other rigs only those of the data
    themselves, and the warning that the input never changes sign only if an asymmetry term
    is free."""
    from ..measurement import ExcitationIssue, MeasurementWarning, excitation_problems

    reference: Parameters | None
    try:
        reference = initial.to_parameters()
    except InputError:
        reference = None
    weak: list[str] = []
    for rec in records:
        missing = [c for c in ("u", "theta_u", "theta_l") if getattr(rec, c) is None]
        if missing:
            where = ""
            if not table_names(initial):
                _, monitored, names = chain_layout(initial)
                where = (f" (on rig {initial.name!r}: theta_u is the top inertia "
                         f"{names[0]!r}, theta_l the monitored inertia {names[monitored]!r})")
            raise InputError(f"{rec.source}: identification needs the columns u, theta_u and "
                             f"theta_l; missing: {', '.join(missing)}{where}")
        problems = excitation_problems(rec, reference)
        if reference is None and not any(map(is_signed, free)):
            problems = [p for p in problems if p.code != ExcitationIssue.NO_SIGN_CHANGE]
        fatal = [p.message for p in problems if p.fatal]
        if fatal:
            raise InputError(f"{rec.source} cannot identify the model: " + "; ".join(fatal))
        for problem in problems:
            warnings.warn(f"{rec.source}: {problem.message}", MeasurementWarning, stacklevel=3)
            weak.append(f"{rec.source}: {problem.message}")
    return weak
