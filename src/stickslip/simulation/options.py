"""Integrator settings: one frozen, validated record shared by every algorithm."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._validate import finite_number, short_repr
from ..errors import InputError
from ..vocabulary import PAIR_CODES, Pair


@dataclass(frozen=True)
class SolverOptions:
    """Integrator settings (validated).

    Attributes
    ----------
    rtol, atol : float
        Relative and absolute tolerances of the local error (RMS norm over the states).
    h_max : float
        Largest step [s].
    max_steps : int
        Limit on accepted + rejected steps; every run is also held to the step budget
        ``STEP_BUDGET_BASE + STEP_BUDGET_RATE * T`` for T seconds of model time (100 000 +
        200 000 per second: a stiff rig fails in a fraction of a second, with a diagnosis,
        instead of running for an hour; the reference set-up takes about 20 steps per second).
    pair : str
        The Runge-Kutta pair: ``"dp5"`` (Dormand-Prince 5(4)), ``"dp8"`` (Dormand-Prince
        8(5,3), DOP853's) or ``"auto"`` (default): dp8 at ``rtol`` <= :data:`DP8_RTOL`, where
        its order pays, dp5 above (:func:`choose_pair`).
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    h_max: float = math.inf
    max_steps: int = 50_000_000
    pair: str = "auto"

    def __post_init__(self) -> None:
        # numbers as floats first: an integer beyond the float range (10**400) is no tolerance
        for name in ("rtol", "atol", "h_max"):
            value = getattr(self, name)
            if not (name == "h_max" and value == math.inf):
                object.__setattr__(self, name, finite_number(f"SolverOptions.{name}", value))
        if not (isinstance(self.rtol, (int, float)) and 1e-15 <= self.rtol < 1):
            raise InputError(f"rtol = {self.rtol!r} must lie in [1e-15, 1)")
        if not (isinstance(self.atol, (int, float)) and 0 < self.atol < math.inf):
            raise InputError(f"atol = {self.atol!r} must be > 0 and finite")
        if not (isinstance(self.h_max, (int, float)) and self.h_max > 0):
            raise InputError(f"h_max = {self.h_max!r} must be > 0")
        if not (isinstance(self.max_steps, int) and 0 < self.max_steps < 2**63):
            raise InputError(f"max_steps = {short_repr(self.max_steps)} must be a positive "
                             "integer below 2**63")
        if self.pair not in [p.value for p in Pair]:
            raise InputError(f"pair = {self.pair!r} must be one of "
                             f"{', '.join(p.value for p in Pair)}")

    def pair_code(self, smooth: bool = True) -> int:
        """The kernel's code of the pair these options choose for a rig whose vector field is
        ``smooth`` or not (:func:`choose_pair`)."""
        return PAIR_CODES[choose_pair(self.pair, self.rtol, smooth)]


#: the tolerance at and below which ``pair="auto"`` takes the 8th-order pair
DP8_RTOL = 1e-9


def choose_pair(pair: str, rtol: float, smooth: bool = True) -> str:
    """The pair ``pair`` names: itself, or for ``"auto"`` dp8 at rtol <= :data:`DP8_RTOL` on
    a rig whose friction laws are smooth while they slip, dp5 otherwise.

    Measured (``bench/bench_simulate.py``, ``tests/test_pairs.py``): at rtol 1e-9 the
    8th-order pair takes a third of the steps and 15-50 % fewer evaluations on the reference
    set-up and ``oilwell-4dof``; at 1e-8 and looser, where steps are long against the events,
    the 5th-order pair does less work per event. A tabulated law (cubic pieces meeting with a
    jump in a derivative at every knot) costs the 8th order its order: its monodromy was 80
    times less accurate than the 5th order's at rtol 1e-12.
    """
    if pair != Pair.AUTO:
        return pair
    return Pair.DP8.value if smooth and rtol <= DP8_RTOL else Pair.DP5.value


#: the step budget of a run over T seconds of model time: STEP_BUDGET_BASE + STEP_BUDGET_RATE T
STEP_BUDGET_BASE = 100_000
STEP_BUDGET_RATE = 200_000.0


def step_budget(options: SolverOptions, span: float) -> int:
    """The step limit of a run over ``span`` seconds: ``options.max_steps`` or the budget,
    whichever is smaller."""
    budget = STEP_BUDGET_BASE + STEP_BUDGET_RATE * max(float(span), 0.0)
    return int(min(float(options.max_steps), budget))
