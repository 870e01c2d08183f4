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


def integer(name: str, value: Any, low: int | None = None) -> int:
    """``value`` as an int (a whole number: an int or numpy integer, not a boolean, text or a
    float), at least ``low`` when given and below 2**63, or one error naming ``name``."""
    import numpy as np

    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise WrongTypeError(f"{name} = {short_repr(value)} must be a whole number")
    number = int(value)
    if abs(number) >= 2**63:
        raise InputError(f"{name} = {short_repr(value)} is too large (a whole number below "
                         "2^63)")
    if low is not None and number < low:
        raise InputError(f"{name} = {number} must be >= {low}")
    return number


def of_type(name: str, value: Any, kind: type | tuple[type, ...], what: str = "") -> Any:
    """``value`` if it is an instance of ``kind``, else a :class:`WrongTypeError` naming
    ``name`` and what it must be (``what``, default the type's name)."""
    if not isinstance(value, kind):
        expected = what or (kind.__name__ if isinstance(kind, type) else
                            " or ".join(k.__name__ for k in kind))
        raise WrongTypeError(f"{name} must be {expected}, not {type(value).__name__}")
    return value


def numbers(name: str, values: Any, length: int | None = None) -> tuple[float, ...]:
    """``values`` as a tuple of finite floats (of ``length`` when given), or one error naming
    ``name`` (text and other non-numbers are a :class:`WrongTypeError`)."""
    from collections.abc import Mapping

    if isinstance(values, (str, bytes, Mapping)) or not hasattr(values, "__iter__"):
        raise WrongTypeError(f"{name} = {short_repr(values)} must be a sequence of numbers")
    try:
        items = list(values)
    except TypeError:
        raise WrongTypeError(f"{name} = {short_repr(values)} must be a sequence of numbers") \
            from None
    out = tuple(finite_number(f"{name}[{k}]", v) for k, v in enumerate(items))
    if length is not None and len(out) != length:
        raise InputError(f"{name} = {short_repr(values)} must hold {length} numbers")
    return out


def check_fields(obj: Any, *, number: Any = None, prefix: str | None = None) -> None:
    """Check every field of the frozen dataclass ``obj`` against its annotation, in place:
    ``float`` (``number``, default :func:`finite_number`: text is a :class:`WrongTypeError`,
    NaN, infinities and integers too large for a float an :class:`InputError`), ``int``
    (:func:`integer`), ``bool``, ``str``, tuples of floats (``tuple[float, ...]``,
    ``tuple[float, float]``), ``X | None`` and fields whose annotation names a class (an
    option nested in an option: an instance of it). Other annotations are left to the class.
    Numbers are stored as ``float``/``int``. The one place the option types validate their
    fields' types, so that a wrong type never reaches the arithmetic (a bare ``TypeError``)
    and NaN is never accepted silently.
    """
    import dataclasses
    import sys

    check = number or finite_number
    owner = prefix if prefix is not None else type(obj).__name__
    module = sys.modules.get(type(obj).__module__)
    scope = vars(module) if module is not None else {}
    for f in dataclasses.fields(obj):
        if not f.init:
            continue
        value = getattr(obj, f.name)
        annotation = f.type.__name__ if isinstance(f.type, type) else str(f.type)
        checked = _by_annotation(f"{owner}.{f.name}", value, annotation, check, scope)
        if checked is not value:
            object.__setattr__(obj, f.name, checked)


def _by_annotation(name: str, value: Any, annotation: str, check: Any,
                   scope: dict[str, Any]) -> Any:
    """``value`` checked (and converted) by the annotation text (see :func:`check_fields`)."""
    import numpy as np

    text = annotation.replace(" ", "")
    alternatives = text.split("|")
    if "None" in alternatives:
        if value is None:
            return None
        alternatives = [a for a in alternatives if a != "None"]
    if len(alternatives) != 1:
        return value  # a union of several types: the class decides
    kind = alternatives[0]
    if kind == "float":
        return check(name, value)
    if kind == "int":
        return integer(name, value)
    if kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise WrongTypeError(f"{name} = {short_repr(value)} must be True or False")
        return bool(value)
    if kind == "str":
        return of_type(name, value, str, "text")
    if kind == "tuple[float,...]":
        return tuple(check(f"{name}[{k}]", v) for k, v in
                     enumerate(numbers(name, value)))
    if kind == "tuple[float,float]":
        return numbers(name, value, 2)
    target = scope.get(kind) if kind.isidentifier() and kind not in ("Any", "object") else None
    if isinstance(target, type):
        return of_type(name, value, target)
    return value


def path_argument(name: str, value: Any) -> Any:
    """``value`` as a :class:`~pathlib.Path` (text or an ``os.PathLike``; not bytes, not
    empty), or one :class:`WrongTypeError`/:class:`InputError` naming ``name``."""
    import os
    from pathlib import Path

    if not isinstance(value, (str, os.PathLike)) or isinstance(value, bytes):
        raise WrongTypeError(f"{name} = {short_repr(value)} must be a file path (text or a "
                             "Path)")
    text = os.fspath(value)
    if not isinstance(text, str) or not text:
        raise InputError(f"{name} = {short_repr(value)} must be a non-empty file path")
    return Path(text)


def names(name: str, values: Any) -> tuple[str, ...]:
    """``values`` (one text, or a sequence of texts) as a tuple of texts, or one
    :class:`WrongTypeError` naming ``name``."""
    from collections.abc import Mapping

    if isinstance(values, str):
        return (values,)
    if isinstance(values, (bytes, Mapping)) or not hasattr(values, "__iter__"):
        raise WrongTypeError(f"{name} = {short_repr(values)} must be a name or a list of names")
    out = tuple(values)
    if not all(isinstance(v, str) for v in out):
        raise WrongTypeError(f"{name} = {short_repr(values)} must hold names (text)")
    return out
