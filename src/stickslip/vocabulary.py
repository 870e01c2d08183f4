"""The words stickslip uses for its discrete states, defined once.

Every name that several layers share (the mode of a disc, the model variant, the status of an
integrator run, its counters, the regime of a steady state, the kind of a special point, the
reason a branch ended) is an enum here, built on the integer codes of :mod:`stickslip._codes`
where the compiled kernels use them. Code compares against these members, never against
literals or message prefixes. String enums compare equal to their values, so files and JSON keep
plain strings (``"stick_slip"``, ``"slip+"``, ...).

This module imports nothing of stickslip but :mod:`stickslip._codes`: any layer may use it.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, IntEnum, StrEnum

from . import _codes


class Mode(IntEnum):
    """Mode of a friction element: slipping forwards, backwards, or stuck (omega = 0 held)."""

    STICK = _codes.STICK
    SLIP_POS = _codes.SLIP_POS
    SLIP_NEG = _codes.SLIP_NEG
    #: a controlled top drive's motor torque held at its upper or lower limit (slot 0)
    CLIP_HIGH = _codes.CLIP_HIGH
    CLIP_LOW = _codes.CLIP_LOW

    @property
    def label(self) -> str:
        """``"stick"``, ``"slip+"`` or ``"slip-"``: the name in tables and files."""
        return MODE_NAMES[int(self)]

    @classmethod
    def from_label(cls, label: str) -> Mode:
        return cls(MODE_CODES[label])


MODE_NAMES: dict[int, str] = {_codes.SLIP_POS: "slip+", _codes.SLIP_NEG: "slip-",
                              _codes.STICK: "stick", _codes.CLIP_HIGH: "clip-high",
                              _codes.CLIP_LOW: "clip-low"}
MODE_CODES: dict[str, int] = {name: code for code, name in MODE_NAMES.items()}


class Method(StrEnum):
    """Model variant of a simulation (see :mod:`stickslip.simulation.engine`)."""

    EVENT = "event"
    SWITCH = "switch"
    SMOOTH = "smooth"

    @property
    def code(self) -> int:
        return METHOD_CODES[self.value]


METHOD_CODES: dict[str, int] = {"event": _codes.EVENT, "switch": _codes.SWITCH,
                                "smooth": _codes.SMOOTH}


class Pair(StrEnum):
    """Runge-Kutta pair of the integrator (see :mod:`stickslip._compiled.rk`): ``auto``
    chooses by tolerance (:func:`stickslip.simulation.options.choose_pair`)."""

    AUTO = "auto"
    DP5 = "dp5"
    DP8 = "dp8"


PAIR_CODES: dict[str, int] = {"dp5": _codes.PAIR_DP5, "dp8": _codes.PAIR_DP8}


class Status(IntEnum):
    """Outcome of one integrator run; :attr:`message` says it in words."""

    OK = _codes.OK
    MAX_STEPS = _codes.MAX_STEPS
    STEP_TOO_SMALL = _codes.STEP_TOO_SMALL
    NONFINITE = _codes.NONFINITE
    CHATTERING = _codes.CHATTERING

    @property
    def message(self) -> str:
        return _STATUS_MESSAGES[self]

    @classmethod
    def describe(cls, code: int) -> str:
        """The message of a status code (or a generic one for an unknown code)."""
        try:
            return cls(code).message
        except ValueError:
            return f"integrator status {code}"


_STATUS_MESSAGES: dict[Status, str] = {
    Status.OK: "integration reached t_end",
    Status.MAX_STEPS: "maximum number of steps reached",
    Status.STEP_TOO_SMALL: "step size underflow (the solution may be non-smooth beyond the "
                           "model's events, or the tolerances are too tight for double "
                           "precision)",
    Status.NONFINITE: "the state became NaN or infinite",
    Status.CHATTERING: f"chattering: more than {_codes.MAX_ZENO} zero-duration mode changes "
                       "in a row (Zeno behaviour)",
}

#: names of the integrator's counters, in the order of the compiled counter array
COUNTER_NAMES: tuple[str, ...] = ("steps", "rejected", "rhs_evaluations", "events",
                                  "event_iterations", "zero_duration_events")


class Regime(StrEnum):
    """Regime of a steady state, simulated (sweeps) or measured (experiments).

    ``STICKING``: the lower disc at rest, held by static friction; ``EQUILIBRIUM``: both discs
    at one constant speed; ``STICK_SLIP``: a cycle in which the lower disc sticks for a
    positive time; ``CYCLE``: a vibration without stick; ``UNSETTLED``: no steady state within
    the time or record available.
    """

    STICKING = "sticking"
    EQUILIBRIUM = "equilibrium"
    STICK_SLIP = "stick_slip"
    CYCLE = "cycle"
    UNSETTLED = "unsettled"


#: every regime name, in the order of :data:`REGIME_CODES`
REGIMES: tuple[str, ...] = tuple(r.value for r in Regime)
#: integer codes of the regimes (maps of regimes as arrays)
REGIME_CODES: dict[str, int] = {name: code for code, name in enumerate(REGIMES)}
#: settled vibrations: a limit cycle with or without stick
VIBRATING: tuple[str, ...] = (Regime.STICK_SLIP.value, Regime.CYCLE.value)
#: everything but a settled rest: vibrations and states that did not settle
NOT_AT_REST: tuple[str, ...] = VIBRATING + (Regime.UNSETTLED.value,)
#: rest states: no vibration
AT_REST: tuple[str, ...] = (Regime.STICKING.value, Regime.EQUILIBRIUM.value)


class PointKind(StrEnum):
    """Kind of a special point of a bifurcation diagram."""

    STICKING_THRESHOLD = "sticking_threshold"  # end of the equilibrium set (stick to slip)
    HOPF = "hopf"
    FOLD = "fold"  # fold (saddle-node) of equilibria
    DISCONTINUOUS_FOLD = "discontinuous_fold"  # a cycle branch turns at a grazing
    GRAZING = "grazing"  # the orbit touches omega = 0 and passes into stick-slip
    FOLD_CYCLE = "fold_cycle"  # smooth fold of cycles (a Floquet multiplier through +1)
    PERIOD_DOUBLING = "period_doubling"  # a Floquet multiplier through -1
    TORUS = "torus"  # a complex pair of Floquet multipliers through the unit circle
    NEIMARK_SACKER = "neimark_sacker"  # the name of TORUS before version 0.2 (read only)


class EndReason(StrEnum):
    """Why a continued branch ended."""

    MAX_POINTS = "max_points"  # the point budget was used up
    STEP_TOO_SMALL = "step_too_small"  # the corrector failed down to the smallest step
    LEFT_RANGE = "left_range"  # the parameter left the requested range
    HOPF = "hopf"  # the cycles shrank to an equilibrium through a Hopf point
    AMPLITUDE = "amplitude"  # the amplitude fell below what the tolerances resolve
    GRAZING_FAILED = "grazing_failed"  # a grazing corner could not be crossed

    @property
    def at_equilibrium(self) -> bool:
        """True if the branch of cycles ended on an equilibrium (a Hopf point, or the
        sticking threshold where stick-slip is born with zero amplitude)."""
        return self in (EndReason.HOPF, EndReason.AMPLITUDE)


@dataclass(frozen=True)
class Ending:
    """How a branch ended: a :class:`EndReason` and a sentence with the details."""

    reason: EndReason
    message: str

    def __str__(self) -> str:
        return self.message


class Severity(Enum):
    """How serious a finding of a data check is (see :class:`Problem`)."""

    FATAL = "fatal"
    WARNING = "warning"


@dataclass(frozen=True)
class Problem:
    """A finding of a data check: a short machine-readable ``code``, its severity and a
    sentence for the user (e.g. the excitation checks of identification)."""

    code: str
    message: str
    severity: Severity = Severity.WARNING

    @property
    def fatal(self) -> bool:
        return self.severity is Severity.FATAL

    def __str__(self) -> str:
        return self.message
