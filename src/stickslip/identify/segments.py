"""Pieces of a recording that the identification simulates one by one, each from the state
measured at its start (multiple shooting without continuity constraints).

Why: one simulation over a long record is hypersensitive to the parameters. On a limit cycle
the phase is neutral, so a period that is off by a fraction of a standard error shifts every
later stick and slip event further and further; a hold in the unstable range amplifies the
noise of the initial twist; and where two attractors coexist a tiny change can send the model
to the other one. The least-squares cost of a 200-s record is then so rough at the scale of
one standard error that the optimiser stalls far from the truth (measured: from 10 % off Table
1 a 40-s record converges, a 100-s or 200-s record does not, even with the true initial
state; docs/identification.md). Restarting the model every ``segment`` seconds from the
measured state keeps each simulation short enough for the cost to be smooth, and costs nothing
in speed: the pieces together are as long as the record.

Where a piece starts, the measured state is taken from the whole record's Savitzky-Golay
estimates (angles smoothed by the same local fit as the velocities, so twist and speeds
carry the filter's small noise, not the raw samples'). A boundary is put inside a rest phase
of the monitored inertia where one lies near the nominal boundary: there its speed is exactly
zero and the model starts stuck, as the rig is. The measured start of every piece is refined
by the fit: a twist offset always, the top speed where the top turns at the boundary, the
monitored speed where it turns, and for angle residuals the top angle (nuisance parameters
whose Jacobian columns simulate their piece only); angle residuals also fit the zero of the
monitored channel once per recording.

Units: s, rad, rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import savgol_coeffs

from ..measurement.differentiate import DEFAULT_RESOLUTION, SavitzkyGolay, estimate_quantum
from ..measurement.noise import second_difference_noise

#: nuisance kinds: top angle offset, total twist offset [rad], top and monitored speed
#: [rad/s], and the zero of the monitored channel's encoder [rad] (one per recording, held
#: by its first piece: a constant error of the measured angle, which the twist offset cannot
#: stand for, since the twist drives the dynamics; quantisation by floor() alone gives
#: -q/2, and fitting angles without it biased the estimates by several standard errors)
THETA, TWIST, TOP_SPEED, MONITORED_SPEED = "theta", "twist", "top_speed", "monitored_speed"
MONITORED_ZERO = "monitored_zero"
#: how a nuisance enters the optimiser: value = z * scale
NUISANCE_SCALES = {THETA: 1e-3, TWIST: 1e-3, TOP_SPEED: 1e-2, MONITORED_SPEED: 1e-2,
                   MONITORED_ZERO: 1e-3}
#: shortest rest phase [s] in which a piece may start with a disc at rest
REST_MIN_DURATION = 1.0
#: records up to this many segment lengths stay one piece
ONE_PIECE_UP_TO = 1.5


@dataclass(frozen=True)
class Piece:
    """Samples ``rows`` of recording ``record`` simulated in one run.

    Attributes
    ----------
    record : int
        Index of the recording.
    rows : slice
        Its samples.
    first : bool
        True for the recording's first piece (the start of the recording: at rest, or the
        given x0).
    twist, top_speed, monitored_speed, theta : float
        Measured state at the piece's start: total twist between the top and the monitored
        inertia [rad], their speeds [rad/s] (exactly 0 where at rest), top angle [rad].
    nuisance : tuple of str
        The refinements fitted for this piece (see the module docstring).
    prior : tuple of float
        Standard deviation of the measured value each refinement corrects ([rad] or
        [rad/s]; inf for the encoder zero and the top angle, which the data do not measure):
        the measurement enters the fit as one more residual, offset / prior, so that a
        refinement moves the start only as far as the measured state allows (left free, the
        twist of a piece that starts at rest wandered by a radian, traded against the
        lower-disc torque scale, and biased it by 7 standard errors).
    """

    record: int
    rows: slice
    first: bool
    twist: float
    top_speed: float
    monitored_speed: float
    theta: float
    nuisance: tuple[str, ...]
    prior: tuple[float, ...] = ()

    @property
    def size(self) -> int:
        """Number of samples."""
        return int(self.rows.stop - self.rows.start)


def split_recording(rec: Any, index: int, windows: tuple[int, int], segment: float | None,
                    angles: bool, resolution: float = DEFAULT_RESOLUTION) -> list[Piece]:
    """The pieces of one recording.

    Parameters
    ----------
    rec : Recording
        With t, theta_u (top) and theta_l (monitored inertia).
    index : int
        Its index among the fitted recordings.
    windows : (int, int)
        Savitzky-Golay windows of the two channels.
    segment : float or None
        Nominal piece length [s]; None, or a record no longer than 1.5 segments: one piece.
    angles : bool
        Angle residuals (the top angle is then refined too).
    resolution : float
        Speed [rad/s] below which a measured speed counts as rest (the worst-case error the
        default windows are designed for).

    Returns
    -------
    list of Piece
        Consecutive, covering every sample once.
    """
    t = np.asarray(rec.t, dtype=float)
    n = t.size
    kinds_everywhere = ((THETA,) if angles else ()) + (TWIST,)
    first_kinds = kinds_everywhere + ((MONITORED_ZERO,) if angles else ())
    quantum = encoder_quantum(rec)
    q2 = 0.0 if quantum is None else quantum ** 2
    noise = [second_difference_noise(rec.theta_u) ** 2, second_difference_noise(rec.theta_l) ** 2]
    starts = [0]
    smooth = None
    if segment is not None and t[-1] - t[0] > ONE_PIECE_UP_TO * segment:
        smooth = _smoothed_state(rec, windows)
        # still within two counts and six noise standard deviations: at rest
        tolerance = [2.0 * math.sqrt(q2) + 6.0 * math.sqrt(v) for v in noise]
        top_rest = _rest_phases(t, smooth[1], smooth[3], resolution, min(windows),
                                tolerance[0])
        monitored_rest = _rest_phases(t, smooth[2], smooth[3] + smooth[0], resolution,
                                      min(windows), tolerance[1])
        starts = _boundaries(t, monitored_rest, segment, min(windows))
    h = float(np.median(np.diff(t)))
    # how well the measurement knows each start (module docstring): raw samples for the
    # first piece; smoothed angles and filtered speeds later (the quantisation of an angle at
    # rest is not averaged away, so it is kept whole)
    raw_twist = math.sqrt(noise[0] + noise[1] + q2 / 6.0)
    smooth_gain = [float(np.sum(savgol_coeffs(w, 2, use="dot") ** 2)) for w in windows]
    slope_gain = [float(np.sum(savgol_coeffs(w, 2, deriv=1, delta=h, use="dot") ** 2))
                  for w in windows]
    smooth_twist = math.sqrt(noise[0] * smooth_gain[0] + noise[1] * smooth_gain[1] + q2 / 6.0)
    # the quantisation error of a filtered speed is deterministic along the angle and not
    # white: it lies within the worst case B = (q/2) sum|w|, taken as spread uniformly over
    # [-B, B] (std B / sqrt 3); as white q^2/12 it was too small, by 1.25 in rms over one
    # record's starts, enough to bias the lower-disc torque scale by 4 standard errors
    slope_bound = [float(np.sum(np.abs(savgol_coeffs(w, 2, deriv=1, delta=h, use="dot"))))
                   for w in windows]
    speed_prior = [math.sqrt(noise[c] * slope_gain[c] + q2 / 12.0 * slope_bound[c] ** 2)
                   for c in (0, 1)]
    free = math.inf
    pieces = []
    for j, start in enumerate(starts):
        stop = starts[j + 1] if j + 1 < len(starts) else n
        if j == 0:
            priors = {THETA: free, TWIST: raw_twist, MONITORED_ZERO: free}
            pieces.append(Piece(index, slice(0, stop), True, float(rec.theta_l[0]
                                                                    - rec.theta_u[0]),
                                0.0, 0.0, float(rec.theta_u[0]), first_kinds,
                                tuple(priors[kind] for kind in first_kinds)))
            continue
        assert smooth is not None
        twist, top, monitored, theta = (float(s[start]) for s in smooth)
        top = 0.0 if top_rest[start] else top
        monitored = 0.0 if monitored_rest[start] else monitored
        kinds = kinds_everywhere + ((TOP_SPEED,) if not top_rest[start] else ()) \
            + ((MONITORED_SPEED,) if not monitored_rest[start] else ())
        priors = {THETA: free, TWIST: smooth_twist, TOP_SPEED: speed_prior[0],
                  MONITORED_SPEED: speed_prior[1]}
        pieces.append(Piece(index, slice(start, stop), False, twist, top, monitored, theta,
                            kinds, tuple(priors[kind] for kind in kinds)))
    return pieces


def encoder_quantum(rec: Any) -> float | None:
    """The encoder count [rad] a recording declares in its metadata (``quantum``, or
    ``truth.quantum`` of a synthetic recording), else the count found in its angles
    (:func:`~stickslip.measurement.estimate_quantum`; None for angles with noise on top)."""
    meta = rec.metadata or {}
    truth = meta.get("truth")
    for value in (meta.get("quantum"), truth.get("quantum") if isinstance(truth, dict)
                  else None):
        if isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0 \
                and math.isfinite(value):
            return float(value)
    found = [estimate_quantum(rec.theta_u), estimate_quantum(rec.theta_l)]
    return max(q for q in found if q is not None) if all(q is not None for q in found) \
        else None


def _rest_phases(t: NDArray[np.float64], speed: NDArray[np.float64],
                 angle: NDArray[np.float64], resolution: float, window: int,
                 angle_tolerance: float) -> NDArray[np.bool_]:
    """Samples inside a rest phase: the measured speed within ``resolution`` of zero for at
    least :data:`REST_MIN_DURATION` and two filter windows, and the smoothed angle moving by no
    more than ``angle_tolerance`` over the phase; its first and last half window excluded
    (where the filter still sees the motion). A disc that reverses through zero crosses the
    speed band in a few samples; one that creeps at a few hundredths of a rad/s stays in the
    band but drifts (taken for rest, it started a piece stuck and biased a fit by 13 standard
    errors); a stuck one stays still."""
    band = np.abs(speed) <= resolution
    edges = np.flatnonzero(np.diff(np.concatenate([[0], band.astype(np.int8), [0]])))
    inside = np.zeros(speed.size, dtype=bool)
    for begin, end in edges.reshape(-1, 2):
        if end - begin < 2 * window or t[end - 1] - t[begin] < REST_MIN_DURATION:
            continue
        if float(np.ptp(angle[begin:end])) > angle_tolerance:
            continue
        inside[begin + window // 2:end - window // 2] = True
    return inside


def _smoothed_state(rec: Any, windows: tuple[int, int]) -> tuple[NDArray[np.float64], ...]:
    """(twist, top speed, monitored speed, top angle) at every sample: Savitzky-Golay values
    and derivatives of the measured angles."""
    from scipy.signal import savgol_filter

    theta_u = np.asarray(rec.theta_u, dtype=float)
    theta_l = np.asarray(rec.theta_l, dtype=float)
    top_speed = SavitzkyGolay(rec.t, windows[0])(theta_u)
    monitored_speed = SavitzkyGolay(rec.t, windows[1])(theta_l)
    # smoothed angles (degree 2, the same windows); relative to the first sample so that the
    # smoothing does not round many turns
    top = theta_u[0] + savgol_filter(theta_u - theta_u[0], windows[0], 2, mode="interp")
    low = theta_l[0] + savgol_filter(theta_l - theta_l[0], windows[1], 2, mode="interp")
    return low - top, top_speed, monitored_speed, top


def _boundaries(t: NDArray[np.float64], monitored_rest: NDArray[np.bool_], segment: float,
                window: int) -> list[int]:
    """Start samples of the pieces: near t0 + j segment, in the middle of the rest phase of
    the monitored inertia (:func:`_rest_phases`) closest to it within half a segment (if
    any), every piece at least half a segment and a window long."""
    rest = monitored_rest
    edges = np.flatnonzero(np.diff(np.concatenate([[0], rest.astype(np.int8), [0]])))
    runs = edges.reshape(-1, 2)  # [begin, end) of every rest phase
    middles = (runs[:, 0] + runs[:, 1] - 1) // 2
    starts = [0]
    target = t[0] + segment
    while target < t[-1] - 0.5 * segment:
        near = middles[(np.abs(t[middles] - target) <= 0.5 * segment)
                       & (t[middles] >= t[starts[-1]] + 0.5 * segment)]
        start = int(near[np.argmin(np.abs(t[near] - target))]) if near.size \
            else int(np.searchsorted(t, target))
        if start - starts[-1] > window and t.size - start > window:
            starts.append(start)
            target = t[start] + segment
        else:
            target += segment
    return starts
