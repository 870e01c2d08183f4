"""The least-squares problem of an identification: residuals of the model against recordings.

:class:`FitProblem` holds the recordings, the fixed and free parameters and the measured
targets, and evaluates the weighted residual vector for the optimiser's variables: the free
parameters scaled by their initial values, then (for angle residuals) two nuisance angle
offsets per recording in units of :data:`OFFSET_SCALE`. It also checks the bounds and, from
the angle travel, the unit of the measured angles. See ``docs/identification.md`` for the
method and :func:`~stickslip.identify.fit.identify` for the driver.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, IntegrationError, ParameterError
from ..params import Parameters
from .response import DISCS, FitResponse, fit_percent

if TYPE_CHECKING:
    from ..simulation.inputs import InputSignal
    from .fit import FitOptions

#: scale of the nuisance angle offsets in the optimiser [rad]
OFFSET_SCALE = 1e-3

#: factors by which angles in a wrong unit travel further than in rad
UNIT_FACTORS: dict[str, float] = {"deg": 180.0 / math.pi, "rev": 1.0 / (2.0 * math.pi),
                                  "grad": 200.0 / math.pi}

#: parameters that may be negative (asymmetry terms); every other one is bounded below by 0
SIGNED: tuple[str, ...] = ("dT_su", "db_u")

#: residual of every sample when the parameters leave the valid set or the simulation fails
PENALTY = 1e3


class FitProblem:
    """Residuals of the model against one or more recordings.

    Parameters
    ----------
    data : list of Recording
        The recordings (columns t, u, theta_u, theta_l).
    initial : Parameters
        Fixed parameters and the starting (and scaling) values of the free ones.
    free : tuple of str
        Table-1 names of the estimated parameters.
    options : FitOptions
        ``fit_to`` ("velocities" or "angles"; "both" is run by the driver as the two in
        turn), ``weights`` and ``rtol`` are used here.
    x0 : array (3,), optional
        Initial state (alpha [rad], omega_u, omega_l [rad/s]) of every simulation; default:
        at rest with the recorded twist.

    Raises
    ------
    InputError
        If a recording lacks u, theta_u or theta_l.
    """

    def __init__(self, data: list[Any], initial: Parameters, free: tuple[str, ...],
                 options: FitOptions, x0: Any = None) -> None:
        from ..measurement import default_window, velocity_from_angle

        self.data = data
        self.initial = initial
        self.free = free
        self.options = options
        self.scale = np.array([abs(getattr(initial, n)) or 1.0 for n in free])
        self.evaluations = 0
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
        """Number of optimiser variables: free parameters plus angle offsets."""
        return len(self.free) + self.n_offsets

    @property
    def quantity(self) -> str:
        """What the residuals compare: ``"velocities"`` or ``"angles"``."""
        return "angles" if self.options.fit_to == "angles" else "velocities"

    def params_of(self, z: NDArray[np.float64]) -> Parameters:
        """The parameter set of the optimiser variables ``z`` (raises ParameterError outside
        the valid set)."""
        n = len(self.free)
        return self.initial.replace(**{name: float(v) for name, v in
                                       zip(self.free, z[:n] * self.scale, strict=True)})

    def set_offsets(self, z: NDArray[np.float64]) -> None:
        """Take the angle offsets [rad] from the optimiser variables ``z``."""
        self.offsets = z[len(self.free):] * OFFSET_SCALE

    # -- model response ---------------------------------------------------------------------
    def simulate(self, params: Parameters, rec: Any, k: int = 0
                 ) -> tuple[NDArray[np.float64], ...]:
        """Model response at recording k's times: (theta_u, theta_l [rad], omega_u, omega_l
        [rad/s]).

        The recorded input is held between its change points (zero-order hold); the initial
        state is ``x0``, or rest with the recorded twist and angle, corrected by the fitted
        offsets of recording k.

        Raises
        ------
        IntegrationError
            If the integrator stops before the last sample.
        """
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
        y = self._integrate(params, y0, signal, rec.t, rec.source)
        alpha, omega_u, omega_l, theta_u = (y[:, i] for i in range(4))
        return theta_u, alpha + theta_u, omega_u, omega_l

    def _integrate(self, params: Parameters, y0: NDArray[np.float64], signal: InputSignal,
                   t: NDArray[np.float64], source: str) -> NDArray[np.float64]:
        """The one call into the integrator: (alpha, omega_u, omega_l, theta_u) at ``t``.

        Kept alone so that it can switch to the flow front end of ``simulation/`` in one place.
        """
        from ..model import CompiledModel
        from ..simulation.engine import SolverOptions, run_kernel
        from ..vocabulary import Status

        res = run_kernel(CompiledModel.from_params(params), y0, float(t[0]), float(t[-1]),
                         signal, t, options=SolverOptions(rtol=self.options.rtol,
                                                          atol=self.options.rtol * 1e-3))
        self.evaluations += 1
        if res.status != 0 or res.y_out.shape[0] != t.size:
            why = (Status.describe(res.status) if res.status != 0
                   else f"{res.y_out.shape[0]} of {t.size} samples returned")
            raise IntegrationError(f"{source}: the simulation with these parameters stopped at "
                                   f"t = {res.t:.6g} s: {why}", res.status, res.t)
        y: NDArray[np.float64] = res.y_out
        return y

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

    def response(self, params: Parameters, k: int, role: str = "fit") -> FitResponse:
        """Measured and simulated response to recording k with ``params`` (one simulation,
        with the current offsets)."""
        from ..measurement import velocity_from_angle

        rec = self.data[k]
        theta_u, theta_l, omega_u, omega_l = self.simulate(params, rec, k)
        measured = np.array(self.targets[k])
        simulated = np.array(self.observed(k, theta_u, theta_l))
        angles = np.array([rec.theta_u, rec.theta_l])
        if self.quantity == "velocities":
            speeds = measured
        else:
            speeds = np.array([velocity_from_angle(rec.t, theta, window=window)
                               for theta, window in zip(angles, self.windows[k], strict=True)])
        return FitResponse(
            name=rec.source, role=role, quantity=self.quantity, t=np.asarray(rec.t),
            measured=measured, simulated=simulated,
            fit_percent={disc: fit_percent(measured[j], simulated[j])
                         for j, disc in enumerate(DISCS)},
            angles_measured=angles, angles_simulated=np.array([theta_u, theta_l]),
            speeds_measured=speeds, speeds_simulated=np.array([omega_u, omega_l]))

    # -- least squares ----------------------------------------------------------------------
    def residual(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """Weighted residuals (upper then lower disc, per recording) at the variables ``z``."""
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
        except (ParameterError, IntegrationError):
            # outside the valid set (|dT_su| < T_su, T_cl <= T_sl, ...) or a failed
            # simulation: a large, flat penalty steers the optimiser back
            n = sum(2 * rec.t.size for rec in self.data)
            return np.full(n, PENALTY)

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

    # -- checks -----------------------------------------------------------------------------
    def parameter_bounds(self, bounds: dict[str, tuple[float, float]] | None = None
                         ) -> dict[str, tuple[float, float]]:
        """Bounds of every free parameter, in its unit, checked.

        Parameters
        ----------
        bounds : dict, optional
            ``name -> (low, high)`` in the parameter's unit; default ``(0, inf)``, and
            ``(-inf, inf)`` for the asymmetry terms :data:`SIGNED`.

        Raises
        ------
        InputError
            For bounds of parameters that are not free, ``low >= high``, or an initial value
            outside its bounds.
        """
        bounds = dict(bounds or {})
        unknown = sorted(set(bounds) - set(self.free))
        if unknown:
            raise InputError(f"bounds for parameters that are not free: {', '.join(unknown)}")
        out: dict[str, tuple[float, float]] = {}
        for name in self.free:
            lo, hi = bounds.get(name, (-math.inf if name in SIGNED else 0.0, math.inf))
            if not lo < hi:
                raise InputError(f"bounds of {name}: low {lo!r} must be < high {hi!r}")
            value = getattr(self.initial, name)
            if not lo <= value <= hi:
                raise InputError(f"the initial {name} = {value!r} lies outside its bounds "
                                 f"[{lo!r}, {hi!r}]")
            out[name] = (lo, hi)
        return out

    def bounds(self, bounds: dict[str, tuple[float, float]] | None = None
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Lower and upper bounds of the optimiser variables (``bounds`` as in
        :meth:`parameter_bounds`, divided by the parameter scales; offsets unbounded)."""
        limits = self.parameter_bounds(bounds)
        lower = [limits[name][0] / scale for name, scale in zip(self.free, self.scale,
                                                                 strict=True)]
        upper = [limits[name][1] / scale for name, scale in zip(self.free, self.scale,
                                                                 strict=True)]
        lower += [-np.inf] * self.n_offsets
        upper += [np.inf] * self.n_offsets
        return np.array(lower), np.array(upper)

    def check_units(self) -> None:
        """Compare the measured angle travel with the initial model's.

        Angles in the wrong unit travel a factor of :data:`UNIT_FACTORS` further or less far
        than the model predicts; a ratio outside [1/4, 4] is refused, naming the likeliest
        unit.

        Raises
        ------
        InputError
            Naming the recording, the column, the ratio and the likely unit.
        """
        for k, rec in enumerate(self.data):
            theta_u, theta_l, _, _ = self.simulate(self.initial, rec, k)
            for name, measured, simulated in (("theta_u", rec.theta_u, theta_u),
                                              ("theta_l", rec.theta_l, theta_l)):
                model = float(np.sum(np.abs(np.diff(simulated))))
                travel = float(np.sum(np.abs(np.diff(measured))))
                if model <= 0.0:
                    continue
                ratio = travel / model
                if 0.25 <= ratio <= 4.0:
                    continue
                unit = min(UNIT_FACTORS, key=lambda u: abs(math.log(ratio / UNIT_FACTORS[u])))
                raise InputError(
                    f"{rec.source}: {name} travels {ratio:.3g} times as far as the model with "
                    f"the initial parameters predicts ({travel:.4g} rad against {model:.4g} "
                    f"rad); are the angles in {unit} rather than rad? Declare the unit when "
                    "loading (or give initial parameters closer to the rig, or "
                    "FitOptions(check_units=False))")
