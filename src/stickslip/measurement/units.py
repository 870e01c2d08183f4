"""Unit conversion of measured signals to the package's internal units (SI, radians).

Rigs log angles in radians, degrees, revolutions or raw encoder counts, and speeds in rad/s,
rpm, deg/s or rev/s; everything inside stickslip is s, rad, rad/s, V and N m. This module
holds the conversion factors (to SI: ``value_si = value * factor``) and one dispatcher,
:func:`column_to_si`, that converts a column of a :class:`~stickslip.measurement.Recording`
by the physical quantity the column holds.

Unit names are matched case-insensitively after removing blanks and the characters ``*`` and
``.`` between factors (so ``"N m"``, ``"Nm"`` and ``"N*m"`` are the same unit); a few common
spellings are aliases (``"degrees"``, ``"rev/min"``, ``"cnt"``, ...).

Encoder counts need the number of counts per revolution of the encoder *as counted* (for a
quadrature decoder that is 4 x the number of lines): one count is ``2 pi / counts_per_rev``
rad.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_number
from ..errors import InputError

TWO_PI = 2.0 * math.pi

#: angle units -> rad per unit ("counts" depends on counts_per_rev, see angle_factor)
ANGLE_UNITS: dict[str, float] = {"rad": 1.0, "deg": math.pi / 180.0, "rev": TWO_PI,
                                 "counts": math.nan}
#: angular-speed units -> rad/s per unit ("counts/s" depends on counts_per_rev)
SPEED_UNITS: dict[str, float] = {"rad/s": 1.0, "rpm": TWO_PI / 60.0, "deg/s": math.pi / 180.0,
                                 "rev/s": TWO_PI, "counts/s": math.nan}
#: time units -> s per unit
TIME_UNITS: dict[str, float] = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
#: voltage units -> V per unit
VOLTAGE_UNITS: dict[str, float] = {"V": 1.0, "mV": 1e-3}
#: torque units -> N m per unit
TORQUE_UNITS: dict[str, float] = {"N m": 1.0, "mN m": 1e-3, "N mm": 1e-3}
#: force units -> N per unit (a normal force, the weight on bit)
FORCE_UNITS: dict[str, float] = {"N": 1.0, "kN": 1e3, "lbf": 4.4482216152605}

# spellings accepted besides the canonical names (keys are normalised, see _normalise)
_ALIASES: dict[str, str] = {
    "rad": "rad", "radian": "rad", "radians": "rad",
    "deg": "deg", "degree": "deg", "degrees": "deg", "°": "deg",
    "rev": "rev", "revolution": "rev", "revolutions": "rev", "turn": "rev", "turns": "rev",
    "counts": "counts", "count": "counts", "cnt": "counts", "cnts": "counts",
    "rad/s": "rad/s", "rad/sec": "rad/s", "rads^-1": "rad/s", "rads-1": "rad/s",
    "rpm": "rpm", "rev/min": "rpm", "r/min": "rpm", "1/min": "rpm",
    "deg/s": "deg/s", "deg/sec": "deg/s", "°/s": "deg/s",
    "rev/s": "rev/s", "rps": "rev/s", "r/s": "rev/s",
    "counts/s": "counts/s", "count/s": "counts/s", "cnt/s": "counts/s", "cps": "counts/s",
    "s": "s", "sec": "s", "second": "s", "seconds": "s", "ms": "ms", "us": "us", "µs": "us",
    "v": "V", "volt": "V", "volts": "V", "mv": "mV",
    "nm": "N m", "newtonmetre": "N m", "newtonmeter": "N m", "mnm": "mN m", "nmm": "N mm",
    "n": "N", "newton": "N", "newtons": "N", "kn": "kN", "lbf": "lbf",
}

#: the physical quantity of each recording column
COLUMN_QUANTITIES: dict[str, str] = {
    "t": "time", "u": "voltage", "theta_u": "angle", "theta_l": "angle",
    "omega_u": "speed", "omega_l": "speed", "torque": "torque", "normal_force": "force",
}
_TABLES: dict[str, dict[str, float]] = {
    "time": TIME_UNITS, "voltage": VOLTAGE_UNITS, "angle": ANGLE_UNITS, "speed": SPEED_UNITS,
    "torque": TORQUE_UNITS, "force": FORCE_UNITS,
}
#: the internal (SI) unit of each quantity
SI_UNITS: dict[str, str] = {"time": "s", "voltage": "V", "angle": "rad", "speed": "rad/s",
                            "torque": "N m", "force": "N"}


def _normalise(unit: str) -> str:
    return "".join(ch for ch in unit.strip().lower() if ch not in " *.\t")


def canonical_unit(unit: Any, quantity: str) -> str:
    """The canonical name of ``unit`` for a physical ``quantity``.

    Parameters
    ----------
    unit : str
        A unit name as written in a file or by a user (``"RPM"``, ``"degrees"``, ``"N*m"``).
    quantity : {"time", "voltage", "angle", "speed", "torque", "force"}

    Returns
    -------
    str
        The key of the quantity's unit table (``"rpm"``, ``"deg"``, ``"N m"``, ...).

    Raises
    ------
    InputError
        For an unknown quantity, or a unit that is not a unit of that quantity (the message
        lists the known units).
    """
    table = _TABLES.get(quantity)
    if table is None:
        raise InputError(f"unknown quantity {quantity!r}; known: {', '.join(_TABLES)}")
    if not isinstance(unit, str):
        raise InputError(f"{quantity} unit must be a string, not {unit!r}")
    name = _ALIASES.get(_normalise(unit))
    if name is None or name not in table:
        raise InputError(f"unknown {quantity} unit {unit!r}; known: {', '.join(table)}")
    return name


def positive_number(name: str, value: Any) -> float:
    """``value`` as a positive finite float; :class:`InputError` naming ``name`` otherwise
    (booleans are not numbers here). The one check of the measurement layer's arguments."""
    out = finite_number(name, value)
    if not (math.isfinite(out) and out > 0):
        raise InputError(f"{name} = {value!r} must be a positive finite number")
    return out


def _counts_quantum(counts_per_rev: Any, unit: str) -> float:
    if counts_per_rev is None:
        raise InputError(f"unit {unit!r} needs counts_per_rev (encoder counts per revolution, "
                         "as counted: 4 x lines for a quadrature decoder)")
    cpr = positive_number("counts_per_rev", counts_per_rev)
    return TWO_PI / cpr


def angle_factor(unit: str, counts_per_rev: float | None = None) -> float:
    """Radians per ``unit``: ``rad``, ``deg``, ``rev`` or ``counts``.

    Parameters
    ----------
    unit : str
        Angle unit (aliases accepted, see the module docstring).
    counts_per_rev : float, optional
        Encoder counts per revolution; required for ``counts`` (one count is
        2 pi / counts_per_rev rad).

    Raises
    ------
    InputError
        For an unknown unit, or ``counts`` without a valid ``counts_per_rev``.
    """
    name = canonical_unit(unit, "angle")
    if name == "counts":
        return _counts_quantum(counts_per_rev, unit)
    return ANGLE_UNITS[name]


def speed_factor(unit: str, counts_per_rev: float | None = None) -> float:
    """(rad/s) per ``unit``: ``rad/s``, ``rpm``, ``deg/s``, ``rev/s`` or ``counts/s``.

    Raises
    ------
    InputError
        For an unknown unit, or ``counts/s`` without a valid ``counts_per_rev``.
    """
    name = canonical_unit(unit, "speed")
    if name == "counts/s":
        return _counts_quantum(counts_per_rev, unit)
    return SPEED_UNITS[name]


def unit_factor(unit: str, quantity: str, counts_per_rev: float | None = None) -> float:
    """SI units per ``unit`` of a ``quantity`` (time, voltage, angle, speed, torque,
    force)."""
    if quantity == "angle":
        return angle_factor(unit, counts_per_rev)
    if quantity == "speed":
        return speed_factor(unit, counts_per_rev)
    return _TABLES[quantity][canonical_unit(unit, quantity)]


def angle_to_rad(values: ArrayLike, unit: str, *, counts_per_rev: float | None = None
                 ) -> NDArray[np.float64]:
    """Angles in ``unit`` -> rad (float array of the input's shape)."""
    return np.asarray(values, dtype=float) * angle_factor(unit, counts_per_rev)


def angle_from_rad(values: ArrayLike, unit: str, *, counts_per_rev: float | None = None
                   ) -> NDArray[np.float64]:
    """Angles in rad -> ``unit`` (the inverse of :func:`angle_to_rad`)."""
    return np.asarray(values, dtype=float) / angle_factor(unit, counts_per_rev)


def speed_to_rad_s(values: ArrayLike, unit: str, *, counts_per_rev: float | None = None
                   ) -> NDArray[np.float64]:
    """Angular speeds in ``unit`` -> rad/s."""
    return np.asarray(values, dtype=float) * speed_factor(unit, counts_per_rev)


def speed_from_rad_s(values: ArrayLike, unit: str, *, counts_per_rev: float | None = None
                     ) -> NDArray[np.float64]:
    """Angular speeds in rad/s -> ``unit`` (the inverse of :func:`speed_to_rad_s`)."""
    return np.asarray(values, dtype=float) / speed_factor(unit, counts_per_rev)


def column_to_si(column: str, values: ArrayLike, unit: str, *,
                 counts_per_rev: float | None = None) -> NDArray[np.float64]:
    """Convert a recording column (``t``, ``u``, ``theta_u``, ...) from ``unit`` to SI.

    Parameters
    ----------
    column : str
        One of :data:`COLUMN_QUANTITIES` (decides the quantity: time, voltage, angle, ...).
    values : array_like
        The values in ``unit``.
    unit : str
        Declared unit of the column.
    counts_per_rev : float, optional
        Needed for encoder counts.

    Returns
    -------
    array
        Values in s, V, rad, rad/s or N m.

    Raises
    ------
    InputError
        For an unknown column, an unknown unit or missing ``counts_per_rev``.
    """
    quantity = COLUMN_QUANTITIES.get(column)
    if quantity is None:
        raise InputError(f"unknown column {column!r}; known: {', '.join(COLUMN_QUANTITIES)}")
    return np.asarray(values, dtype=float) * unit_factor(unit, quantity, counts_per_rev)
