"""Parameter paths: one object that reads and sets any continued, swept or fitted number.

Every analysis that varies a number (continuation, sweeps, maps, identification) names it by
a *path* and reads or changes it only through :class:`ParameterPath` (BifurcationKit's lens):
no algorithm branches on ``if name == "u"``. Paths:

* ``input`` (also ``u``): the drive's value, the input of every analysis (voltage [V] on the
  reference set-up, torque [N m] or speed [rad/s] on other rigs);
* on a :class:`~stickslip.rig.Rig`: ``<inertia>.J``, ``<inertia>.damping``,
  ``<inertia>.normal_force``, ``<inertia>.radius``, ``<inertia>.friction.<coefficient>``,
  ``<inertia>.friction.scale``, ``spring<i>.k``, ``spring<i>.c``, ``drive.<field>``;
* the Table 1 names (``T_sl``, ``k_theta``, ...) on the reference set-up, given as
  :class:`~stickslip.Parameters` or as a rig of the reference layout.

The input is not part of the system (it is the argument ``u`` of every analysis), so a path
acts on the pair ``(system, u)``::

    path = ParameterPath.on(params, "T_sl")
    params2, u2 = path.set(params, u, 0.3)     # Parameters.replace underneath
    path.get(params2, u2)                      # 0.3

A rig path on :class:`~stickslip.Parameters` (e.g. ``lower.friction.scale``) turns the system
into the equivalent :class:`~stickslip.rig.Rig`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ._validate import finite_number
from .errors import InputError, WrongTypeError
from .params import TABLE_FIELDS, Parameters
from .rig import Rig, unknown_path
from .system import SystemLike, as_rig, given_as, parameter_name

#: names of the input path (``u`` is the paper's, ``input`` the generic one)
INPUT_NAMES: tuple[str, ...] = ("u", "input")


@dataclass(frozen=True)
class ParameterPath:
    """A path to one number of a system: the input or a parameter.

    Attributes
    ----------
    name : str
        ``"u"`` or ``"input"`` for the input, a Table 1 name, or a rig path.
    """

    name: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise WrongTypeError(f"a parameter path is a string, not "
                                 f"{type(self.name).__name__}")

    @classmethod
    def of(cls, path: str | ParameterPath) -> ParameterPath:
        """``path`` as a :class:`ParameterPath`, validated against the reference set-up's
        names (use :meth:`on` to validate against a given system)."""
        if isinstance(path, ParameterPath):
            return path
        result = cls(path)
        if not result.is_input and result.name not in TABLE_FIELDS:
            rig = Rig.from_parameters(Parameters.nominal())
            if result.name not in rig.paths():
                raise InputError(unknown_path_message(result.name))
        return result

    @classmethod
    def on(cls, system: SystemLike, path: str | ParameterPath) -> ParameterPath:
        """``path`` as a :class:`ParameterPath`, checked to exist on ``system``.

        Raises
        ------
        InputError
            For a path the system does not have (naming the nearest valid ones).
        """
        result = path if isinstance(path, ParameterPath) else cls(path)
        result.validate(system)
        return result

    def validate(self, system: SystemLike) -> None:
        """Raise :class:`InputError` if the path does not exist on ``system``."""
        if self.is_input:
            return
        as_rig(system).validate_path(self.name)  # raises with the nearest paths

    @property
    def is_input(self) -> bool:
        """True for the input path."""
        return self.name in INPUT_NAMES

    def unit(self, system: SystemLike | None = None) -> str:
        """SI unit of the number the path points to (on the reference set-up if no system
        is given)."""
        rig = as_rig(Parameters.nominal() if system is None else system)
        return rig.input_unit if self.is_input else rig.unit(self.name)

    def label(self, system: SystemLike | None = None) -> str:
        """Axis label, e.g. ``"u [V]"`` or ``"bit.normal_force [N]"``."""
        rig = as_rig(Parameters.nominal() if system is None else system)
        return f"{parameter_name(rig, self)} [{self.unit(rig)}]"

    def get(self, params: SystemLike, u: float | None = None) -> float:
        """The value at ``(system, u)`` (``u`` is needed for the input path).

        Raises
        ------
        InputError
            For the input path without a numeric ``u``, or an unknown path.
        """
        if self.is_input:
            if u is None:
                raise InputError("the input path needs a value of the input u")
            return float(u)
        return as_rig(params).get(self.name)

    def set(self, params: SystemLike, u: Any, value: float) -> tuple[Any, Any]:
        """``(system, u)`` with the path's number replaced by ``value`` (validated by the
        system's own rules). The system comes back in the type it was given while it can:
        :class:`Parameters` for a Table 1 name, a :class:`Rig` for any other path.

        Raises
        ------
        InputError
            If ``value`` is not a finite number, the path is unknown, or the new system is
            invalid.
        """
        value = finite_number(self.name, value)
        if self.is_input:
            return params, value
        return given_as(params, as_rig(params).replace_path(self.name, value)), u


def unknown_path_message(name: str) -> str:
    """One line naming an unknown path of the reference set-up and the nearest valid ones."""
    return unknown_path(name, Rig.named_by_table(Parameters.nominal()))
