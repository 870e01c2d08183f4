"""Integrator settings: one frozen, validated record shared by every algorithm."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError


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
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    h_max: float = math.inf
    max_steps: int = 50_000_000

    def __post_init__(self) -> None:
        if not (isinstance(self.rtol, (int, float)) and 1e-15 <= self.rtol < 1):
            raise InputError(f"rtol = {self.rtol!r} must lie in [1e-15, 1)")
        if not (isinstance(self.atol, (int, float)) and 0 < self.atol < math.inf):
            raise InputError(f"atol = {self.atol!r} must be > 0 and finite")
        if not (isinstance(self.h_max, (int, float)) and self.h_max > 0):
            raise InputError(f"h_max = {self.h_max!r} must be > 0")
        if not (isinstance(self.max_steps, int) and self.max_steps > 0):
            raise InputError(f"max_steps = {self.max_steps!r} must be a positive integer")


#: the step budget of a run over T seconds of model time: STEP_BUDGET_BASE + STEP_BUDGET_RATE T
STEP_BUDGET_BASE = 100_000
STEP_BUDGET_RATE = 200_000.0


def step_budget(options: SolverOptions, span: float) -> int:
    """The step limit of a run over ``span`` seconds: ``options.max_steps`` or the budget,
    whichever is smaller."""
    budget = STEP_BUDGET_BASE + STEP_BUDGET_RATE * max(float(span), 0.0)
    return int(min(float(options.max_steps), budget))
