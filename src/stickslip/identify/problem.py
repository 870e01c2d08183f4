"""The least-squares problem of an identification: residuals of the model against recordings.

:class:`FitProblem` holds the recordings, the system (:class:`~stickslip.Parameters` or any
:class:`~stickslip.rig.Rig`) with its free parameter paths, and the measured targets, and
evaluates the weighted residual vector for the optimiser's variables: the free parameters
scaled by the magnitude of their initial values, then the nuisance offsets of the pieces the
recordings are simulated in (:mod:`.segments`: the measured start of each piece, refined;
the angle offsets of angle residuals), each in its unit of :data:`.segments.NUISANCE_SCALES`.
The residual holds both channels of every piece, then one row per measured start (offset over
its measurement error). The model runs through the flow front end
(:class:`~stickslip.simulation.flow.Flow`). It also checks the bounds and, from the angle
travel, the unit of the measured angles. See ``docs/identification.md`` for the method and
:func:`~stickslip.identify.fit.identify` for the driver.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._codes import OK
from .._validate import short_repr
from ..errors import InputError, IntegrationError, ParameterError, WrongTypeError
from ..measurement.differentiate import SavitzkyGolay
from ..measurement.noise import second_difference_noise
from ..paths import ParameterPath
from ..rig import TABLE_1_PATHS, Rig
from ..system import SystemLike, as_rig, table_names
from .covariance import ErrorBlock
from .response import DISCS, FitResponse, fit_percent
from .segments import (
    MONITORED_SPEED,
    MONITORED_ZERO,
    NUISANCE_SCALES,
    THETA,
    TOP_SPEED,
    TWIST,
    Piece,
    encoder_quantum,
    split_recording,
)

if TYPE_CHECKING:
    from ..simulation.inputs import InputSignal
    from .fit import FitOptions

#: finite-difference step of the nuisance offsets, in the optimiser's units (see jacobian)
NUISANCE_STEP = 1e-2
#: scale of the nuisance angle offsets in the optimiser [rad]
OFFSET_SCALE = NUISANCE_SCALES[TWIST]

#: factors by which angles in a wrong unit travel further than in rad
UNIT_FACTORS: dict[str, float] = {"deg": 180.0 / math.pi, "rev": 1.0 / (2.0 * math.pi),
                                  "grad": 200.0 / math.pi}

#: parameters that may be negative (asymmetry terms); every other one is bounded below by 0
SIGNED: tuple[str, ...] = ("dT_su", "db_u")
#: endings of the rig paths that may be negative (the asymmetry terms of a friction law)
SIGNED_ENDINGS: tuple[str, ...] = (".friction.dT_s", ".friction.db")

#: residual of every sample when the parameters leave the valid set or the simulation fails
PENALTY = 1e3



def is_signed(name: str) -> bool:
    """True for a parameter that may be negative (:data:`SIGNED`, :data:`SIGNED_ENDINGS`)."""
    return name in SIGNED or name.endswith(SIGNED_ENDINGS)


def canonical_path(system: Rig, name: str) -> str:
    """The rig path a name stands for: Table 1 names become their paths on the reference
    layout (``k_theta`` -> ``spring1.k``), other names stay."""
    aliases = TABLE_1_PATHS if table_names(system) else system.aliases()
    return aliases.get(name, name)


def chain_layout(system: Rig) -> tuple[int, int, tuple[str, ...]]:
    """(N, m, names): the number of inertias, the monitored inertia (the lowest with
    friction: the bit, the lower disc) and the inertias' names, top to bottom."""
    return system.n, system.monitored, system.names


def spring_stiffnesses(system: Rig) -> list[float]:
    """k_i [N m/rad] of the springs, top to bottom."""
    return [spring.k for spring in system.springs]


def apply_paths(system: Rig, paths: tuple[ParameterPath, ...], values: Any) -> Rig:
    """``system`` with every path set to its value, through :meth:`ParameterPath.set` one
    after another.

    A value that the intermediate system refuses while the final one would accept it (T_c
    raised above the old T_s while T_s rises too) is applied after the others; the checks are
    pairwise, so some order always works for a valid final set, and the result does not
    depend on the order.

    Raises
    ------
    ParameterError
        If the values leave the valid set.
    """
    pending = [(path, float(value)) for path, value in zip(paths, values, strict=True)]
    for path, value in pending:
        if not math.isfinite(value):
            raise ParameterError(path.name, value, "must be finite")
    while pending:
        refused: list[tuple[ParameterPath, float]] = []
        error: ParameterError | None = None
        for path, value in pending:
            try:
                system, _ = path.set(system, None, value)
            except ParameterError as exc:
                refused.append((path, value))
                error = exc
        if len(refused) == len(pending):
            assert error is not None
            raise error
        pending = refused
    return system


class FitProblem:
    """Residuals of the model against one or more recordings.

    Recording channels: ``theta_u`` (and ``omega_u``) is the TOP inertia of the chain (the
    upper disc on the reference set-up), ``theta_l`` (``omega_l``) the MONITORED inertia,
    the lowest one with friction (the lower disc; the bit of a drill string). The simulated
    angle of the monitored inertia m is theta_top + sum_{i<m} alpha_i. Channel 0 of every
    residual, response and statistic (``"upper"``) is the top, channel 1 (``"lower"``) the
    monitored inertia.

    Parameters
    ----------
    data : list of Recording
        The recordings (columns t, u, theta_u, theta_l; u in the drive's unit: [V] for a
        voltage drive, [N m] for a torque drive, [rad/s] for a speed drive).
    initial : Parameters or Rig
        Fixed parameters and the starting (and scaling) values of the free ones.
    free : tuple of str
        Parameter paths of the estimated parameters (Table 1 names on the reference set-up,
        rig paths such as ``bit.friction.T_s`` or ``spring3.k``; see :mod:`stickslip.paths`).
    options : FitOptions
        ``fit_to`` ("velocities" or "angles"; "both" is run by the driver as the two in
        turn), ``weights`` and ``rtol`` are used here.
    x0 : array (2N - 1,), optional
        Initial state (twists alpha_i [rad], then speeds [rad/s] top to bottom; (alpha,
        omega_u, omega_l) on the reference set-up) of every simulation; default: at rest,
        with the recorded total twist theta_l - theta_u shared by the springs above the
        monitored inertia in proportion to their compliances 1/k_i (springs in series
        carrying one torque), the springs below it untwisted. The fitted twist offset is
        shared in the same way, also by a given ``x0``.

    Raises
    ------
    InputError
        If a recording lacks u, theta_u or theta_l, a path is unknown or has no value, ``x0``
        does not hold 2N - 1 finite numbers, or the monitored inertia is the top one.
    """

    def __init__(self, data: list[Any], initial: SystemLike, free: tuple[str, ...],
                 options: FitOptions, x0: Any = None, stride: int = 1) -> None:
        from ..measurement import default_window

        initial = as_rig(initial)
        #: residuals compared at every ``stride``-th sample only (the coarse first pass of a
        #: long fit, see :func:`~stickslip.identify.fit.identify`); 1 for the fit itself
        self.stride = int(stride)

        self.data = data
        self.initial = initial
        self.free = tuple(free)
        self.paths = tuple(ParameterPath.on(initial, name) for name in self.free)
        values = [path.get(initial) for path in self.paths]
        for name, value in zip(self.free, values, strict=True):
            if not math.isfinite(value):
                raise InputError(f"{name} has no value in the initial system (it is not set); "
                                 "give it one before freeing it")
        self.options = options
        # the optimiser works on value / scale, about +/-1: the scale is the magnitude, so a
        # negative initial value (an asymmetry term) starts at -1, not at +1
        self.scale = np.array([abs(value) or 1.0 for value in values])
        self.n_inertias, self.monitored, names = chain_layout(initial)
        if self.monitored == 0:
            raise InputError(f"the monitored inertia (the lowest with friction) of rig "
                             f"{getattr(initial, 'name', '')!r} is its top inertia {names[0]!r}: "
                             "theta_l would repeat theta_u; identification needs friction on "
                             "an inertia below the top")
        #: the inertias of the two channels: (top, monitored)
        self.channels = (names[0], names[self.monitored])
        self.evaluations = 0
        self.windows = []
        #: what is simulated in one run: a whole recording, or a piece of a long one restarted
        #: from the measured state (see :mod:`.segments`)
        self.pieces: list[Piece] = []
        for k, rec in enumerate(data):
            if rec.u is None or rec.theta_u is None or rec.theta_l is None:
                raise InputError(f"{rec.source}: identification needs the columns u, theta_u "
                                 "and theta_l")
            windows = (default_window(rec.t, rec.theta_u), default_window(rec.t, rec.theta_l))
            self.windows.append(windows)
            # a restart needs the whole state measured: both inertias of a two-inertia
            # chain; on longer chains the inertias between the channels are not
            self.pieces += split_recording(rec, k, windows, options.segment
                                           if self.n_inertias == 2 else None,
                                           options.fit_to == "angles")
        self.targets = []
        self.filters: list[tuple[SavitzkyGolay, SavitzkyGolay]] = []
        self.slots: list[int] = []  # index of each piece's first nuisance among the nuisances
        self._first_piece: dict[int, int] = {}  # recording -> index of its first piece
        count = 0
        for piece in self.pieces:
            rec, rows = data[piece.record], piece.rows
            w_u, w_l = (min(w, piece.size - 1 + piece.size % 2) for w in
                        self.windows[piece.record])
            # the filters depend on the times only: prepared once, applied at every evaluation
            filters = (SavitzkyGolay(rec.t[rows], w_u), SavitzkyGolay(rec.t[rows], w_l))
            self.filters.append(filters)
            if options.fit_to == "angles":
                self.targets.append((rec.theta_u[rows], rec.theta_l[rows]))
            else:
                self.targets.append((filters[0](rec.theta_u[rows]),
                                     filters[1](rec.theta_l[rows])))
            self._first_piece.setdefault(piece.record, len(self.slots))
            self.slots.append(count)
            count += len(piece.nuisance)
        self.x0 = None if x0 is None else self._checked_state(x0)
        #: nuisance unknowns, per piece (see :mod:`.segments`): twist offset, top angle offset
        #: for angle residuals, the start speeds of a piece that starts in motion
        self.n_offsets = count
        self.offsets = np.zeros(self.n_offsets)
        self.nuisance_scale = np.array([NUISANCE_SCALES[kind] for piece in self.pieces
                                        for kind in piece.nuisance])
        #: standard deviation of the measured value each nuisance corrects (inf: unmeasured);
        #: the measured ones add a residual offset / prior each, after the data's rows
        self.prior = np.array([std for piece in self.pieces for std in piece.prior])
        self.prior_index = np.flatnonzero(np.isfinite(self.prior) & (self.prior > 0))
        #: the optimiser's start: the initial values over their scales, zero offsets
        self.start = np.concatenate([np.array(values) / self.scale, self.offsets])

    def _checked_state(self, x0: Any) -> NDArray[np.float64]:
        """``x0`` as 2N - 1 finite numbers, or an InputError naming the expected layout."""
        size = 2 * self.n_inertias - 1
        layout = ("(alpha [rad], omega_u, omega_l [rad/s])" if table_names(self.initial)
                  else f"({self.n_inertias - 1} twists [rad], then {self.n_inertias} speeds "
                       "[rad/s], top to bottom)")
        if isinstance(x0, (str, bytes)):
            raise InputError(f"x0 = {x0!r} must hold {size} numbers {layout}")
        try:
            state = np.asarray(x0, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise InputError(f"x0 = {short_repr(x0)} must hold {size} numbers {layout}") \
                from None
        if state.shape != (size,) or not np.all(np.isfinite(state)):
            raise InputError(f"x0 = {np.ravel(state).tolist()} must hold {size} finite numbers "
                             f"{layout}")
        return state

    @property
    def size(self) -> int:
        """Number of optimiser variables: free parameters plus angle offsets."""
        return len(self.free) + self.n_offsets

    @property
    def quantity(self) -> str:
        """What the residuals compare: ``"velocities"`` or ``"angles"``."""
        return "angles" if self.options.fit_to == "angles" else "velocities"

    def params_of(self, z: NDArray[np.float64]) -> Rig:
        """The system of the optimiser variables ``z``: the free values set through
        :meth:`ParameterPath.set` (raises ParameterError outside the valid set)."""
        n = len(self.free)
        return apply_paths(self.initial, self.paths, z[:n] * self.scale)

    def set_offsets(self, z: NDArray[np.float64]) -> None:
        """Take the nuisance offsets (rad, rad/s) from the optimiser variables ``z``."""
        self.offsets = z[len(self.free):] * self.nuisance_scale

    def _offset(self, piece: int, kind: str) -> float:
        """The fitted offset ``kind`` of piece ``piece`` (0 if it has none)."""
        kinds = self.pieces[piece].nuisance
        return float(self.offsets[self.slots[piece] + kinds.index(kind)]) if kind in kinds \
            else 0.0

    # -- model response ---------------------------------------------------------------------
    def twists(self, params: Rig, total: float) -> NDArray[np.float64]:
        """Twists alpha_i [rad] at rest that hold the total twist ``total`` [rad] between the
        top and the monitored inertia: shared by the springs above it in proportion to
        their compliances 1/k_i (one torque through springs in series), zero below it."""
        compliance = 1.0 / np.array(spring_stiffnesses(params)[:self.monitored])
        out = np.zeros(self.n_inertias - 1)
        out[:self.monitored] = total * (compliance / compliance.sum())
        return out

    def simulate(self, params: SystemLike, rec: Any, k: int = 0
                 ) -> tuple[NDArray[np.float64], ...]:
        """Model response at recording k's times: (theta_u, theta_l [rad], omega_u, omega_l
        [rad/s]) of the top and the monitored inertia, its pieces joined.

        The recorded input is held between its change points (zero-order hold); the initial
        state is ``x0``, or rest with the recorded twist and angle (see the class), corrected
        by the fitted offsets; a later piece of a long recording starts from the state measured
        there (:mod:`.segments`), corrected by its offsets.

        Raises
        ------
        IntegrationError
            If the integrator stops before the last sample.
        """
        params = as_rig(params)
        parts = [self.simulate_piece(params, j, rec) for j, piece in enumerate(self.pieces)
                 if piece.record == k]
        return tuple(np.concatenate([part[c] for part in parts]) for c in range(4))

    def simulate_piece(self, params: Rig, j: int, rec: Any = None
                       ) -> tuple[NDArray[np.float64], ...]:
        """The response over piece j alone (one simulation), as :meth:`simulate`."""
        piece = self.pieces[j]
        zero = self._offset(self._first_piece[piece.record], MONITORED_ZERO)
        return self._run(params, piece, rec, self._offset(j, THETA), self._offset(j, TWIST),
                         self._offset(j, TOP_SPEED), self._offset(j, MONITORED_SPEED), zero)

    def _run(self, params: Rig, piece: Piece, rec: Any, d_theta: float, d_alpha: float,
             d_top: float, d_low: float, zero: float) -> tuple[NDArray[np.float64], ...]:
        """One simulation over ``piece`` from its (measured) start corrected by the offsets:
        top angle, twist [rad], top and monitored speed [rad/s], monitored encoder zero
        [rad]."""
        from ..simulation.inputs import as_input, with_normal_forces

        rec = self.data[piece.record] if rec is None else rec
        t, u = rec.t[piece.rows], rec.u[piece.rows]
        change = np.flatnonzero(np.diff(u) != 0.0) + 1
        index = np.concatenate([[0], change])
        signal = as_input((t[index], u[index]), float(t[0]))
        if rec.normal_force is not None and not table_names(params):
            # the measured weight on bit is the monitored inertia's normal force, in time (the
            # reference set-up given as Parameters has torque laws that no weight scales)
            signal = with_normal_forces(signal, params, {
                self.channels[1]: (t, np.asarray(rec.normal_force[piece.rows]))})
        n, m = self.n_inertias, self.monitored
        if piece.first and self.x0 is not None:
            x0 = self.x0.copy()
            if d_alpha != 0.0:
                x0[:n - 1] += self.twists(params, d_alpha)
        else:  # the measured twist; at rest, or the measured speeds of a later piece
            top = piece.top_speed + d_top
            low = piece.monitored_speed + d_low
            # between the two channels the speeds are not measured: linear along the chain
            # (exact on two inertias); below the monitored inertia, its speed
            speeds = np.full(n, low)
            speeds[:m + 1] = np.linspace(top, low, m + 1)
            x0 = np.concatenate([self.twists(params, piece.twist + d_alpha), speeds])
        y = self._integrate(params, x0, piece.theta + d_theta, signal, t, rec.source)
        theta_top = y[:, 2 * n - 1]
        theta_m = theta_top + np.sum(y[:, :m], axis=1) + zero
        return theta_top, theta_m, y[:, n - 1], y[:, n - 1 + m]

    def _integrate(self, params: Rig, x0: NDArray[np.float64], theta0: float,
                   signal: InputSignal, t: NDArray[np.float64], source: str
                   ) -> NDArray[np.float64]:
        """The one call into the integrator, through the flow front end: the states (twists,
        speeds, top angle) at ``t`` from ``x0`` and the top angle ``theta0`` at t[0]."""
        from ..simulation.flow import Flow
        from ..simulation.options import SolverOptions
        from ..vocabulary import Status

        t0, t_last = float(t[0]), float(t[-1])
        span = t_last - t0
        while t0 + span < t_last:  # the last sample inside the run, whatever the rounding
            span = float(np.nextafter(span, math.inf))
        flow = Flow(params, signal, SolverOptions(rtol=self.options.rtol,
                                                  atol=self.options.rtol * 1e-3,
                                                  pair=self.options.pair))
        run = flow.evolve(x0, span, t0=t0, t_out=t, theta_u0=float(theta0),
                          raise_on_failure=False)
        self.evaluations += 1
        samples = run.states_out.shape[0]
        if run.status != OK or samples != t.size:
            why = (Status.describe(run.status) if run.status != OK
                   else f"{samples} of {t.size} samples returned")
            raise IntegrationError(f"{source}: the simulation with these parameters stopped at "
                                   f"t = {run.t_final:.6g} s: {why}", run.status, run.t_final)
        y: NDArray[np.float64] = run.states_out
        return y

    def observed(self, j: int, theta_u: NDArray[np.float64], theta_l: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """What is compared over piece j: the angles, or their filtered derivatives."""
        if self.options.fit_to == "angles":
            return theta_u, theta_l
        top, monitored = self.filters[j]
        return top(theta_u), monitored(theta_l)

    def response(self, params: SystemLike, k: int, role: str = "fit") -> FitResponse:
        """Measured and simulated response to recording k with ``params`` (one simulation
        per piece, with the current offsets), its pieces joined."""
        rec = self.data[k]
        params = as_rig(params)
        mine = [j for j, piece in enumerate(self.pieces) if piece.record == k]
        runs = [self.simulate_piece(params, j) for j in mine]
        theta_u, theta_l, omega_u, omega_l = (np.concatenate([run[c] for run in runs])
                                              for c in range(4))
        measured = np.concatenate([np.array(self.targets[j]) for j in mine], axis=1)
        simulated = np.concatenate([np.array(self.observed(j, run[0], run[1]))
                                    for j, run in zip(mine, runs, strict=True)], axis=1)
        angles = np.array([rec.theta_u, rec.theta_l])
        if self.quantity == "velocities":
            speeds = measured
        else:
            speeds = np.concatenate([np.array([differentiate(rec_angle[self.pieces[j].rows])
                                               for rec_angle, differentiate
                                               in zip(angles, self.filters[j], strict=True)])
                                     for j in mine], axis=1)
        return FitResponse(
            name=rec.source, role=role, quantity=self.quantity, t=np.asarray(rec.t),
            measured=measured, simulated=simulated,
            fit_percent={disc: fit_percent(measured[j], simulated[j])
                         for j, disc in enumerate(DISCS)},
            angles_measured=angles, angles_simulated=np.array([theta_u, theta_l]),
            speeds_measured=speeds, speeds_simulated=np.array([omega_u, omega_l]))

    # -- least squares ----------------------------------------------------------------------
    @property
    def piece_sizes(self) -> list[int]:
        """Residual entries per piece (its top then its monitored channel), in order."""
        return [2 * len(range(0, piece.size, self.stride)) for piece in self.pieces]

    def _piece_residual(self, params: Rig, j: int) -> NDArray[np.float64]:
        theta_u, theta_l, _, _ = self.simulate_piece(params, j)
        sim_u, sim_l = self.observed(j, theta_u, theta_l)
        target_u, target_l = self.targets[j]
        w_u, w_l = self.options.weights
        k = self.stride
        return np.concatenate([w_u * (sim_u - target_u)[::k], w_l * (sim_l - target_l)[::k]])

    def residual(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """Weighted residuals at the variables ``z``: per piece (a whole recording unless
        it is split, :mod:`.segments`), the top then the monitored inertia."""
        try:
            params = self.params_of(z)
            self.set_offsets(z)
            return np.concatenate([self._piece_residual(params, j)
                                   for j in range(len(self.pieces))] + [self._prior_rows()])
        except (ParameterError, IntegrationError):
            # outside the valid set (|dT_su| < T_su, T_c <= T_s, k > 0, ...) or a failed
            # simulation: a large, flat penalty steers the optimiser back
            return np.full(sum(self.piece_sizes) + self.prior_index.size, PENALTY)

    def _prior_rows(self) -> NDArray[np.float64]:
        """The measured starts as data: each measured nuisance offset over its prior."""
        rows: NDArray[np.float64] = self.offsets[self.prior_index] / self.prior[self.prior_index]
        return rows

    def jacobian(self, z: NDArray[np.float64], r0: NDArray[np.float64] | None = None,
                 step: float = 1e-6, central: bool = False) -> NDArray[np.float64]:
        """Forward (or central) differences in the scaled variables, relative ``step``. A
        nuisance of one piece moves that piece only: its column simulates the piece alone."""
        if r0 is None and not central:
            r0 = self.residual(z)
        n_free = len(self.free)
        bounds = np.cumsum([0] + self.piece_sizes)
        # the pieces a nuisance moves: its own, or (the encoder zero) its recording's
        owner = [[k for k, other in enumerate(self.pieces) if other.record == piece.record]
                 if kind == MONITORED_ZERO else [j]
                 for j, piece in enumerate(self.pieces) for kind in piece.nuisance]
        jac = np.zeros((int(bounds[-1]) + self.prior_index.size, z.size))
        prior_row = {int(k): int(bounds[-1]) + r for r, k in enumerate(self.prior_index)}
        for i in range(z.size):
            # a nuisance moves the angles by z * (1e-3 rad or 1e-2 rad/s): a relative step of
            # 1e-6 would move them by 1e-9 rad, below the integrator's own noise
            # (rtol |theta|), and the column would be noise; its effect is nearly linear, so a
            # step of 1e-2 (1e-5 rad) is both accurate and far above that noise
            h = step * max(1.0, abs(z[i])) if i < n_free else max(step, NUISANCE_STEP)
            if i < n_free:
                forward = self.residual(_moved(z, i, h))
                back = self.residual(_moved(z, i, -h)) if central else r0
                assert back is not None
            else:
                for j in owner[i - n_free]:
                    rows = slice(int(bounds[j]), int(bounds[j + 1]))
                    forward = self._nuisance_residual(_moved(z, i, h), j)
                    back = self._nuisance_residual(_moved(z, i, -h), j) if central \
                        else (r0[rows] if r0 is not None else None)
                    assert back is not None
                    jac[rows, i] = (forward - back) / ((1.0 + central) * h)
                k = i - n_free
                if k in prior_row:  # d(offset / prior)/dz, exact
                    jac[prior_row[k], i] = self.nuisance_scale[k] / self.prior[k]
                continue
            jac[:, i] = (forward - back) / ((1.0 + central) * h)
        self.set_offsets(z)
        return jac

    def _nuisance_residual(self, z: NDArray[np.float64], j: int) -> NDArray[np.float64]:
        """The residual rows of piece j at ``z`` (penalty rows where it fails)."""
        try:
            params = self.params_of(z)
            self.set_offsets(z)
            return self._piece_residual(params, j)
        except (ParameterError, IntegrationError):
            return np.full(self.piece_sizes[j], PENALTY)

    def error_blocks(self, params: Rig, quantum: float | None) -> list[ErrorBlock]:
        """How the measurement errors enter each channel of every piece, for the covariance
        (:func:`~stickslip.identify.covariance.measurement_covariance`): the filter from
        angles to residuals (velocities) or none (angles), and the model's angles (with
        ``params`` and the current offsets) for the encoder's quantisation. ``quantum``
        [rad]: the count; given, or declared by each recording (:func:`encoder_quantum`)."""
        counts = [quantum if quantum is not None else encoder_quantum(rec) for rec in self.data]
        blocks, row = [], 0
        for j, piece in enumerate(self.pieces):
            q = counts[piece.record]
            angles = self.simulate_piece(params, j)[:2]
            rec = self.data[piece.record]
            for channel, theta in enumerate(angles):
                operator = self.filters[j][channel] if self.quantity == "velocities" else None
                recorded = (rec.theta_u, rec.theta_l)[channel][piece.rows]
                blocks.append(ErrorBlock(slice(row, row + piece.size), channel, operator,
                                         theta, q, self.options.weights[channel],
                                         data_noise=second_difference_noise(recorded) ** 2))
                row += piece.size
        if self.prior_index.size:  # the measured starts, already divided by their std
            blocks.append(ErrorBlock(slice(row, row + self.prior_index.size), -1, None, None,
                                     None, 1.0, variance=1.0))
        return blocks

    # -- checks -----------------------------------------------------------------------------
    def parameter_bounds(self, bounds: dict[str, tuple[float, float]] | None = None
                         ) -> dict[str, tuple[float, float]]:
        """Bounds of every free parameter, in its unit, checked.

        Parameters
        ----------
        bounds : dict, optional
            ``name -> (low, high)`` in the parameter's unit; default ``(0, inf)``, and
            ``(-inf, inf)`` for the asymmetry terms (:data:`SIGNED`, rig paths ending in
            :data:`SIGNED_ENDINGS`).

        Raises
        ------
        InputError
            For bounds of parameters that are not free, ``low >= high``, or an initial value
            outside its bounds.
        """
        if bounds is not None and not isinstance(bounds, Mapping):
            raise WrongTypeError(f"bounds must be a dict name -> (low, high), not "
                                 f"{type(bounds).__name__}")
        bounds = dict(bounds or {})
        unknown = sorted(map(str, set(bounds) - set(self.free)))
        if unknown:
            raise InputError(f"bounds for parameters that are not free: {', '.join(unknown)}")
        out: dict[str, tuple[float, float]] = {}
        for name, path in zip(self.free, self.paths, strict=True):
            lo, hi = _bound_pair(name, bounds.get(name, (-math.inf if is_signed(name) else 0.0,
                                                          math.inf)))
            if not lo < hi:
                raise InputError(f"bounds of {name}: low {lo!r} must be < high {hi!r}")
            value = path.get(self.initial)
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
            # one run from the recording's start: restarts from measured states would carry
            # the wrong unit into the model and hide it
            whole = dataclasses.replace(self.pieces[self._first_piece[k]],
                                        rows=slice(0, rec.t.size))
            theta_u, theta_l, _, _ = self._run(self.initial, whole, rec, 0.0, 0.0, 0.0, 0.0,
                                               0.0)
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


def _moved(z: NDArray[np.float64], i: int, h: float) -> NDArray[np.float64]:
    moved = z.copy()
    moved[i] += h
    return moved


def _bound_pair(name: str, pair: Any) -> tuple[float, float]:
    """The bounds ``(low, high)`` of the free parameter ``name``: two real numbers (an
    infinity for no bound), or one error naming it."""
    if isinstance(pair, (str, bytes, Mapping)) or not hasattr(pair, "__iter__"):
        raise WrongTypeError(f"bounds of {name} = {short_repr(pair)} must be (low, high)")
    values = list(pair)
    if len(values) != 2 or any(isinstance(v, bool) or not isinstance(
            v, (int, float, np.integer, np.floating)) for v in values):
        raise WrongTypeError(f"bounds of {name} = {short_repr(pair)} must be two numbers "
                             "(low, high)")
    try:
        lo, hi = float(values[0]), float(values[1])
    except OverflowError:
        raise InputError(f"bounds of {name}: a number too large for a floating-point "
                         "number") from None
    if math.isnan(lo) or math.isnan(hi):
        raise InputError(f"bounds of {name} = {short_repr(pair)} must be numbers, not NaN")
    return lo, hi

