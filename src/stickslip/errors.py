"""Typed errors of stickslip.

Every failure a user can act on raises a subclass of :class:`StickslipError` with a message
that names what is wrong. The command-line interface turns these into one line on stderr and
exit code 2 (bad input) or 1 (a computation that failed); nothing below the CLI prints.
"""

from __future__ import annotations


class StickslipError(Exception):
    """Base class of all errors raised deliberately by stickslip."""

    #: exit code the CLI uses for this kind of error
    exit_code = 1


class InputError(StickslipError, ValueError):
    """An argument, option or file content that cannot be used as given."""

    exit_code = 2


class ParameterError(InputError):
    """A physical parameter violates a rule (finite, positive, ordering, dissipativity).

    Attributes
    ----------
    field : str
        Name of the offending parameter.
    value : object
        The rejected value.
    rule : str
        The rule it breaks, in words.
    """

    def __init__(self, field: str, value: object, rule: str):
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(f"parameter {field} = {value!r} is invalid: {rule}")


class WrongTypeError(InputError, TypeError):
    """An argument of the wrong type (a string where a number belongs, None for a system):
    both an :class:`InputError` (one line, exit 2 from the CLI) and a ``TypeError``."""


class DataError(InputError):
    """A data file that is malformed or inconsistent (names the file, column and row)."""


class IntegrationError(StickslipError, RuntimeError):
    """The hybrid integrator could not continue (step size underflow, chattering, NaN).

    Attributes
    ----------
    status : int
        The integrator's status code (see :mod:`stickslip.simulation.trajectory`).
    t : float
        Time [s] at which integration stopped.
    """

    def __init__(self, message: str, status: int = -1, t: float = float("nan")):
        self.status = status
        self.t = t
        super().__init__(message)


class OutputError(StickslipError, OSError):
    """An output that could not be written to the end (a full disk, a file-size limit, an
    input/output error): a failure of the environment, not of the input; nothing of it is
    left behind (exit code 1 from the CLI)."""


class ConvergenceError(StickslipError, RuntimeError):
    """An iterative method (Newton, root finding, continuation) did not converge."""


class IdentifiabilityError(InputError):
    """The data cannot determine some parameter combination (rank-deficient sensitivities).

    Attributes
    ----------
    parameters : list of str
        The parameters involved; fix one of them (or record richer data).
    """

    def __init__(self, message: str, parameters: list[str]):
        self.parameters = list(parameters)
        super().__init__(message)
