"""Validation of numbers given by users (arguments, options, file fields), in one place.

Every number that enters stickslip from outside passes through these checks, so that a bad
value gives one :class:`~stickslip.errors.InputError` naming the field and the value, never an
untyped error from deep inside (an ``OverflowError`` from an integer too large for a float, a
``ValueError`` from a string).
"""

from __future__ import annotations

import math
import sys
from typing import Any

from .errors import InputError, ParameterError, WrongTypeError


def finite_number(name: str, value: Any) -> float:
    """``value`` as a finite float, or an :class:`InputError` naming ``name``.

    Booleans are refused (``True`` is not a measurement); integers too large for a float are
    reported as such.
    """
    if isinstance(value, bool):
        raise WrongTypeError(f"{name} = {value!r} must be a number, not a boolean")
    if isinstance(value, (str, bytes)):
        raise WrongTypeError(f"{name} = {short_repr(value)} must be a number, not text")
    try:
        number = float(value)
    except OverflowError:
        raise InputError(f"{name} = {short_repr(value)} is too large for a floating-point "
                         "number") from None
    except (TypeError, ValueError):
        raise WrongTypeError(f"{name} = {short_repr(value)} must be a number") from None
    if not math.isfinite(number):
        raise InputError(f"{name} = {short_repr(value)} must be finite")
    return number


def short_repr(value: Any, limit: int = 60) -> str:
    """``repr(value)``, shortened for one-line messages (a 400-digit integer, a long list)."""
    try:
        text = repr(value)
    except ValueError:  # ints beyond the interpreter's str-conversion limit
        return f"<{type(value).__name__} too long to print>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def finite_array(name: str, values: Any) -> Any:
    """``values`` as a 1-D float array of finite numbers, or one error naming ``name``
    (:class:`WrongTypeError` for text or other non-numbers, :class:`InputError` for NaN or
    infinite entries)."""
    import numpy as np

    if isinstance(values, (str, bytes)):
        raise WrongTypeError(f"{name} = {short_repr(values)} must be numbers, not text")
    try:
        array = np.asarray(values, dtype=float)
    except OverflowError:
        raise InputError(f"{name}: a value is too large for a floating-point number") from None
    except (TypeError, ValueError):
        raise WrongTypeError(f"{name} = {short_repr(values)} must be numbers") from None
    array = np.atleast_1d(array)
    if array.ndim != 1 or not np.all(np.isfinite(array)):
        raise InputError(f"{name} must be a 1-D list of finite numbers")
    return array


def finite_parameter(name: str, value: Any) -> float:
    """A physical parameter ``value`` as a finite float, or a :class:`ParameterError` naming
    ``name``: booleans, text and other non-numbers, NaN and infinities, and integers too large
    for a float (numpy scalars are numbers)."""
    import numpy as np

    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(name, value if isinstance(value, (str, bool)) else
                             short_repr(value), "must be a real number")
    try:
        number = float(value)
    except OverflowError:
        raise ParameterError(name, "<an integer>", "is too large for a floating-point "
                             "number") from None
    if not math.isfinite(number):
        raise ParameterError(name, number, "must be finite (not NaN or infinite)")
    if number != 0.0 and abs(number) < TINY:
        raise ParameterError(name, number, SUBNORMAL)
    return number


#: the smallest normal double: a nonzero physical number below it is subnormal, has lost
#: precision, and its reciprocal (a rate such as k / J) overflows
TINY = sys.float_info.min
SUBNORMAL = (f"is subnormal (nonzero but below {TINY:.3g}): too small to compute with; its "
             "rates overflow (use 0 where the number vanishes, or change the units)")
