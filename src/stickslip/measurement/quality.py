"""Is a recording informative enough for parameter identification?

:func:`excitation_problems` lists the problems of a recording as typed records
(:class:`~stickslip.vocabulary.Problem`: a code of :class:`ExcitationIssue`, a sentence and a
severity): a missing or constant input, an input that never breaks the static friction of the
upper disc, motion in one direction only, a disc that never moves, a record short compared to
the slowest time scale of the rig, or a sample rate low compared to the fastest. A problem is
``FATAL`` when no parameter of the model can be identified from the record at all (no input, a
constant input, no break-away, a disc that never moves); the others only make a fit weaker.
Code that acts on the problems (identification) decides on the codes and severities, never on
the sentences. :func:`check_excitation` gives the same sentences as plain strings.

Time scales come from the linearised slip dynamics with viscous damping only (the friction
slopes at :data:`REFERENCE_SPEED`, above the Stribeck region), state (alpha, omega_u, omega_l)::

    A = [[      0,         -1,          1],
         [ k/J_u,  -c_u / J_u,          0],
         [-k/J_l,           0, -c_l / J_l]]

Each eigenvalue lambda gives a decay time 1/|Re lambda| and, if complex, a period
2 pi/|Im lambda|. For Table 1 these are 0.198 s (upper disc), 7.05 s decay and 4.59 s period
(string and lower disc).
"""

from __future__ import annotations

import math
from enum import StrEnum
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..vocabulary import Problem, Severity

if TYPE_CHECKING:
    from ..params import Parameters
    from .recording import Recording

#: speed [rad/s] at which the friction slopes stand in for viscous damping
REFERENCE_SPEED = 10.0


class ExcitationIssue(StrEnum):
    """Codes of the problems :func:`excitation_problems` finds (see the module docstring)."""

    NO_INPUT = "no_input"  # fatal: no u column
    CONSTANT_INPUT = "constant_input"  # fatal
    NO_BREAKAWAY = "no_breakaway"  # fatal: k_m u never leaves the static interval
    NO_BACKWARD = "no_backward"  # the upper disc is never driven backwards
    NO_FORWARD = "no_forward"  # ... or never forwards
    NO_SIGN_CHANGE = "no_sign_change"  # without parameters: u never changes sign
    UPPER_STILL = "upper_still"  # fatal: the upper disc never moves
    LOWER_STILL = "lower_still"  # fatal: the lower disc never moves
    SHORT_RECORD = "short_record"  # shorter than a few slowest time scales
    LOW_SAMPLE_RATE = "low_sample_rate"  # too few samples per fastest time scale


_FATAL = Severity.FATAL


def time_scales(params: Parameters) -> tuple[float, float]:
    """Fastest and slowest time scales [s] of the rig's linearised slip dynamics.

    Parameters
    ----------
    params : Parameters

    Returns
    -------
    (float, float)
        The smallest and the largest of the decay times 1/|Re lambda| and periods
        2 pi/|Im lambda| of the eigenvalues lambda (see the module docstring). Undamped modes
        (Re lambda = 0) contribute their period only.
    """
    c_u = max(float(params.upper_friction().slope(REFERENCE_SPEED)), 0.0)
    c_l = max(float(params.lower_friction().slope(REFERENCE_SPEED)), 0.0)
    k = params.k_theta
    a = np.array([[0.0, -1.0, 1.0],
                  [k / params.J_u, -c_u / params.J_u, 0.0],
                  [-k / params.J_l, 0.0, -c_l / params.J_l]])
    scales: list[float] = []
    for lam in np.linalg.eigvals(a):
        if abs(lam.real) > 1e-12 * np.max(np.abs(a)):
            scales.append(1.0 / abs(lam.real))
        if abs(lam.imag) > 0:
            scales.append(2.0 * math.pi / abs(lam.imag))
    return min(scales), max(scales)


def check_excitation(recording: Recording, params: Parameters | None = None, *,
                     min_time_scales: float = 3.0, samples_per_time_scale: float = 20.0,
                     motion_threshold: float = 0.05) -> list[str]:
    """Problems that make ``recording`` weak or useless for identification, in words.

    The messages of :func:`excitation_problems` (same arguments and checks), for reading;
    code that acts on the problems uses :func:`excitation_problems` and their codes.

    Returns
    -------
    list of str
        Empty if nothing was found.
    """
    return [problem.message for problem in excitation_problems(
        recording, params, min_time_scales=min_time_scales,
        samples_per_time_scale=samples_per_time_scale, motion_threshold=motion_threshold)]


def excitation_problems(recording: Recording, params: Parameters | None = None, *,
                        min_time_scales: float = 3.0, samples_per_time_scale: float = 20.0,
                        motion_threshold: float = 0.05) -> list[Problem]:
    """Problems that make ``recording`` weak or useless for identification, as typed records.

    Parameters
    ----------
    recording : Recording
    params : Parameters, optional
        A parameter estimate (e.g. the nominal set); enables the checks that need the physics
        (break-away voltage, time scales).
    min_time_scales : float
        The record should last at least this many slowest time scales.
    samples_per_time_scale : float
        The fastest time scale should span at least this many samples.
    motion_threshold : float
        A disc whose angle spans less than this [rad] (or, for speed-only records, whose
        speed stays below this [rad/s]) counts as not moving.

    Returns
    -------
    list of Problem
        Empty if nothing was found; each with a code of :class:`ExcitationIssue` and a
        severity (``FATAL``: nothing can be identified from the record). Checks: input
        present; input not constant; (with ``params``) input breaks the static friction of the
        upper disc from rest, k_m u outside its static interval; motion in both directions
        (input changes sign, or with ``params`` drives the upper disc backwards); each disc
        moves; (with ``params``) duration and sample rate against the time scales of
        :func:`time_scales`.
    """
    for name, value in (("min_time_scales", min_time_scales),
                        ("samples_per_time_scale", samples_per_time_scale),
                        ("motion_threshold", motion_threshold)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InputError(f"{name} = {value!r} must be a positive number")
    problems: list[Problem] = []
    u = recording.u
    if u is None:
        problems.append(Problem(ExcitationIssue.NO_INPUT, "no input voltage column u: an "
                                "identification needs the input", _FATAL))
    else:
        u_lo, u_hi = float(np.min(u)), float(np.max(u))
        if u_hi - u_lo <= 1e-12 * max(1.0, abs(u_hi)):
            problems.append(Problem(
                ExcitationIssue.CONSTANT_INPUT, f"the input voltage is constant (u = {u_hi:g} "
                "V): a constant input cannot excite the dynamics", _FATAL))
        if params is not None:
            t_lo, t_hi = params.upper_friction().static_interval()
            km = params.k_m
            forward = km * u_hi > t_hi
            backward = km * u_lo < t_lo
            if not forward and not backward:
                problems.append(Problem(
                    ExcitationIssue.NO_BREAKAWAY,
                    f"the input never breaks the static friction of the upper disc: u stays in "
                    f"[{u_lo:g}, {u_hi:g}] V, but from rest the disc slips only for "
                    f"u > {t_hi / km:.4g} V or u < {t_lo / km:.4g} V (k_m u outside the static "
                    f"interval [{t_lo:.4g}, {t_hi:.4g}] N m)", _FATAL))
            elif not backward:
                problems.append(Problem(
                    ExcitationIssue.NO_BACKWARD,
                    f"the input never drives the upper disc backwards (u >= {u_lo:g} V, but "
                    f"u < {t_lo / km:.4g} V is needed): with motion in one direction only, the "
                    "asymmetry terms dT_su and db_u cannot be separated from T_su and b_u"))
            elif not forward:
                problems.append(Problem(
                    ExcitationIssue.NO_FORWARD,
                    f"the input never drives the upper disc forwards (u <= {u_hi:g} V, but "
                    f"u > {t_hi / km:.4g} V is needed): with motion in one direction only, the "
                    "asymmetry terms dT_su and db_u cannot be separated from T_su and b_u"))
        elif u_lo >= 0.0 or u_hi <= 0.0:
            problems.append(Problem(
                ExcitationIssue.NO_SIGN_CHANGE,
                "the input never changes sign: with motion in one direction only, the asymmetry "
                "terms dT_su and db_u cannot be separated from T_su and b_u"))
    for disc, angle, speed, still in (("upper", "theta_u", "omega_u", ExcitationIssue.UPPER_STILL),
                                      ("lower", "theta_l", "omega_l", ExcitationIssue.LOWER_STILL)):
        theta = getattr(recording, angle)
        omega = getattr(recording, speed)
        if theta is not None:
            span = float(np.ptp(theta))
            if span < motion_threshold:
                problems.append(Problem(
                    still, f"the {disc} disc never moves ({angle} spans {span:.3g} rad < "
                    f"{motion_threshold:g} rad): its friction cannot be identified", _FATAL))
        elif omega is not None:
            peak = float(np.max(np.abs(omega)))
            if peak < motion_threshold:
                problems.append(Problem(
                    still, f"the {disc} disc never moves (|{speed}| <= {peak:.3g} rad/s < "
                    f"{motion_threshold:g} rad/s): its friction cannot be identified", _FATAL))
    if params is not None:
        fastest, slowest = time_scales(params)
        if recording.duration < min_time_scales * slowest:
            problems.append(Problem(
                ExcitationIssue.SHORT_RECORD,
                f"the record is {recording.duration:.4g} s long, shorter than "
                f"{min_time_scales:g} x the slowest time scale {slowest:.4g} s of the linearised "
                "dynamics (string and lower disc): transients do not settle within it"))
        if recording.dt * samples_per_time_scale > fastest:
            problems.append(Problem(
                ExcitationIssue.LOW_SAMPLE_RATE,
                f"the sample rate {recording.sample_rate:.4g} Hz resolves the fastest time "
                f"scale {fastest:.4g} s with {fastest / recording.dt:.3g} samples, fewer than "
                f"{samples_per_time_scale:g}"))
    return problems
