"""Parameter paths: one object that reads and sets any continued, swept or fitted number.

Every analysis that varies a number (continuation, sweeps, maps, identification) names it by
a *path* and reads or changes it only through :class:`ParameterPath` (BifurcationKit's lens):
no algorithm branches on ``if name == "u"``. On the reference set-up the paths are ``u`` (the
input voltage [V], also spelled ``input``) and the Table 1 names (``T_sl``, ``k_theta``, ...).

The input is not a field of :class:`~stickslip.params.Parameters` (it is the argument ``u``
of every analysis), so a path acts on the pair ``(params, u)``::

    path = ParameterPath.of("T_sl")
    params2, u2 = path.set(params, u, 0.3)     # dataclasses.replace underneath
    path.get(params2, u2)                      # 0.3
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Any

from ._validate import finite_number
from .errors import InputError
from .params import TABLE_FIELDS, UNITS, Parameters

#: names of the input path (``u`` is the paper's, ``input`` the generic one)
INPUT_NAMES: tuple[str, ...] = ("u", "input")


@dataclass(frozen=True)
class ParameterPath:
    """A validated path to one number of a system: the input or a parameter.

    Attributes
    ----------
    name : str
        ``"u"`` (or ``"input"``) for the input voltage, else a Table 1 field name.
    """

    name: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise TypeError(f"a parameter path is a string, not {type(self.name).__name__}")
        if self.name not in INPUT_NAMES and self.name not in TABLE_FIELDS:
            raise InputError(unknown_path_message(self.name))

    @classmethod
    def of(cls, path: str | ParameterPath) -> ParameterPath:
        """``path`` as a :class:`ParameterPath` (validated; an existing one is returned)."""
        return path if isinstance(path, ParameterPath) else cls(path)

    @property
    def is_input(self) -> bool:
        """True for the input (voltage) path."""
        return self.name in INPUT_NAMES

    @property
    def unit(self) -> str:
        """SI unit of the number the path points to."""
        return "V" if self.is_input else UNITS[self.name]

    @property
    def label(self) -> str:
        """Axis label, e.g. ``"u [V]"`` or ``"T_sl [N m]"``."""
        return f"{'u' if self.is_input else self.name} [{self.unit}]"

    def get(self, params: Parameters, u: float | None = None) -> float:
        """The value at ``(params, u)`` (``u`` is needed for the input path).

        Raises
        ------
        InputError
            For the input path without a numeric ``u``.
        """
        if self.is_input:
            if u is None:
                raise InputError("the input path needs a value of the input u")
            return float(u)
        return float(getattr(params, self.name))

    def set(self, params: Parameters, u: Any, value: float) -> tuple[Parameters, Any]:
        """``(params, u)`` with the path's number replaced by ``value`` (validated by
        :class:`~stickslip.params.Parameters` for a parameter).

        Raises
        ------
        InputError
            If ``value`` is not a finite number (or the new parameters are invalid).
        """
        value = finite_number(self.name, value)
        if self.is_input:
            return params, value
        return params.replace(**{self.name: value}), u


def unknown_path_message(name: str) -> str:
    """One line naming an unknown path and the nearest valid ones."""
    valid = [*INPUT_NAMES, *TABLE_FIELDS]
    near = difflib.get_close_matches(str(name), valid, n=3, cutoff=0.5)
    hint = f"; did you mean {', '.join(near)}?" if near else ""
    return (f"unknown parameter path {name!r}: neither 'u' nor a parameter name{hint} "
            f"(valid: {', '.join(valid)})")
