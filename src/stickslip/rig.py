"""Rigs: any torsional chain of inertias, friction on any of them, a drive on the top.

A :class:`Rig` is data: N >= 1 inertias from top to bottom (each with an inertia J, optional
viscous damping to ground and an optional set-valued friction element), N - 1 springs between
neighbours (stiffness and damping), and a drive on the top inertia whose value is the rig's
*input*:

* ``voltage``: torque k_m u on the top (the reference set-up's DC motor), u [V];
* ``torque``: torque T_m = u on the top, u [N m];
* ``speed``: the top follows the imposed speed u [rad/s] (kinematic; a measured top speed);
* ``controlled``: a top drive under speed control with set-point u [rad/s]: the motor torque
  comes from a controller (:mod:`stickslip.control`: stiff PI, SoftTorque, ZTorque, your own
  state-space system), clipped to [tau_min, tau_max]; the controller's states join the state.

A friction element's torque is ``W R scale mu(omega)`` with ``mu`` any law of
:mod:`stickslip.friction`, W the normal force [N] and R the radius [m] when given (the law's
levels are then friction coefficients) and ``scale`` a dimensionless factor (default 1, the
simplest model of a changed normal force).

Every number of a rig is addressed by a *parameter path* (:mod:`stickslip.paths`):
``<inertia>.J``, ``<inertia>.damping``, ``<inertia>.normal_force``, ``<inertia>.radius``,
``<inertia>.friction.<coefficient>``, ``<inertia>.friction.scale``, ``spring<i>.k``,
``spring<i>.c`` (i = 1 .. N - 1, top to bottom), ``drive.<field>`` (``drive.k_m``; on a
controlled drive ``drive.tau_max``, ``drive.impedance`` and the controller's gains
``drive.K_p``, ``drive.K_i``, ``drive.f_t``, ...), and ``input``. On the
reference layout (inertias ``upper`` and ``lower``) the Table 1 names are aliases.

Rigs are read from and written to TOML (``Rig.from_toml``, ``Rig.to_toml``); built-in rigs are
``paper`` (Table 1), ``oilwell-4dof`` and ``oilwell-4dof-topdrive`` (``docs/rigs.md``), and
``well-a``, a drill string described by its geometry (:mod:`stickslip.drillstring`,
``docs/strings.md``), whose string-level numbers are paths ``string.<...>`` too.
Units: SI with radians.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._io import atomic_write_text, read_toml, toml_float, toml_value
from ._validate import SUBNORMAL, TINY, check_fields, finite_parameter
from .errors import InputError, ParameterError
from .friction import (
    AsymmetricCoulombViscousFriction,
    FrictionLaw,
    StribeckFriction,
    friction_law_from_dict,
)
from .params import UNITS as PARAMETER_UNITS
from .params import Parameters

if TYPE_CHECKING:
    from .drillstring import DrillString

DRIVE_KINDS: tuple[str, ...] = ("voltage", "torque", "speed", "controlled")
#: unit of the input for each drive kind
INPUT_UNITS: dict[str, str] = {"voltage": "V", "torque": "N m", "speed": "rad/s",
                               "controlled": "rad/s"}
NAME_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")

#: Table 1 name -> rig path on the reference layout (see :meth:`Rig.aliases`)
TABLE_1_PATHS: dict[str, str] = {
    "J_u": "upper.J", "k_m": "drive.k_m", "T_su": "upper.friction.T_s",
    "dT_su": "upper.friction.dT_s", "b_u": "upper.friction.b", "db_u": "upper.friction.db",
    "k_theta": "spring1.k", "J_l": "lower.J", "T_sl": "lower.friction.T_s",
    "T_cl": "lower.friction.T_c", "omega_sl": "lower.friction.omega_s",
    "delta_sl": "lower.friction.delta", "b_l": "lower.friction.b",
}

#: what a friction-law coefficient measures, by name (for its unit); others are levels
LAW_UNIT_KINDS: dict[str, str] = {
    "omega_s": "speed", "v_s": "speed", "low_velocity": "speed", "knee_omega": "speed",
    "knee_width": "speed", "delta": "none", "b": "slope", "db": "slope", "viscous": "slope",
    "low_slope": "slope", "knee_slope": "slope", "b1": "inverse speed",
    "b2": "inverse speed", "b3": "inverse speed squared"}

_UNITS: dict[str, str] = {"J": "kg m^2/rad", "damping": "N m s/rad", "normal_force": "N",
                          "radius": "m", "scale": "-", "k": "N m/rad", "c": "N m s/rad",
                          "k_m": "N m/V", "tau_max": "N m", "tau_min": "N m",
                          "impedance": "N m s/rad", "K_p": "N m s/rad", "K_i": "N m/rad",
                          "f_t": "Hz", "J_comp": "kg m^2/rad", "TF": "-", "T_hp": "s",
                          "T_lp": "s"}


def _number(where: str, name: str, value: Any) -> float:
    """A finite float for field ``name`` of ``where`` (one-line error naming both)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            import numpy as np

            if not isinstance(value, np.floating | np.integer):
                raise TypeError
        except TypeError:
            raise ParameterError(f"{where}.{name}", value, "must be a number") from None
    try:
        number = float(value)
    except OverflowError:
        raise ParameterError(f"{where}.{name}", "an integer too large", "must fit a "
                             "floating-point number") from None
    if not math.isfinite(number):
        raise ParameterError(f"{where}.{name}", value, "must be finite")
    if number != 0.0 and abs(number) < TINY:
        raise ParameterError(f"{where}.{name}", number, SUBNORMAL)
    return number


@dataclass(frozen=True)
class Inertia:
    """One inertia of the chain.

    Attributes
    ----------
    name : str
        Unique name (output columns, parameter paths): a letter, then letters, digits, _.
    J : float
        Inertia [kg m^2/rad], > 0.
    damping : float
        Viscous damping to ground [N m s/rad], >= 0.
    friction : FrictionLaw or None
        The friction element's set-valued law, if any.
    normal_force, radius : float or None
        W [N] and R [m], > 0, scaling the law (torque = W R scale mu); None for 1.
    friction_scale : float
        Dimensionless factor on the friction torque (default 1), >= 0.
    """

    name: str
    J: float
    damping: float = 0.0
    friction: FrictionLaw | None = None
    normal_force: float | None = None
    radius: float | None = None
    friction_scale: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not NAME_PATTERN.match(self.name):
            raise ParameterError("inertia.name", self.name, "must start with a letter and "
                                 "hold only letters, digits and _")
        where = f"inertia {self.name!r}"
        object.__setattr__(self, "J", _number(where, "J", self.J))
        object.__setattr__(self, "damping", _number(where, "damping", self.damping))
        object.__setattr__(self, "friction_scale",
                           _number(where, "friction_scale", self.friction_scale))
        if not self.J > 0:
            raise ParameterError(f"{where}.J", self.J, "must be > 0")
        if not self.damping >= 0:
            raise ParameterError(f"{where}.damping", self.damping, "must be >= 0 (dissipative)")
        if not self.friction_scale >= 0:
            raise ParameterError(f"{where}.friction.scale", self.friction_scale, "must be >= 0")
        for name in ("normal_force", "radius"):
            value = getattr(self, name)
            if value is not None:
                value = _number(where, name, value)
                if not value > 0:
                    raise ParameterError(f"{where}.{name}", value, "must be > 0")
                object.__setattr__(self, name, value)
        if self.friction is not None and not isinstance(self.friction, FrictionLaw):
            raise ParameterError(f"{where}.friction", self.friction,
                                 "must be a stickslip.friction law")

    @property
    def torque_scale(self) -> float:
        """W R scale: the factor from the law's values to the friction torque [N m]."""
        w = 1.0 if self.normal_force is None else self.normal_force
        r = 1.0 if self.radius is None else self.radius
        return w * r * self.friction_scale


@dataclass(frozen=True)
class Spring:
    """A torsional spring between two neighbours: stiffness ``k`` [N m/rad] > 0 and damping
    ``c`` [N m s/rad] >= 0."""

    k: float
    c: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", _number("spring", "k", self.k))
        object.__setattr__(self, "c", _number("spring", "c", self.c))
        if not self.k > 0:
            raise ParameterError("spring.k", self.k, "must be > 0")
        if not self.c >= 0:
            raise ParameterError("spring.c", self.c, "must be >= 0 (dissipative)")


@dataclass(frozen=True)
class Drive:
    """The drive on the top inertia: ``kind`` in :data:`DRIVE_KINDS`.

    Attributes
    ----------
    kind : str
        ``voltage``, ``torque``, ``speed`` or ``controlled`` (see the module docstring).
    k_m : float or None
        Motor constant [N m/V] of a ``voltage`` drive.
    controller : stickslip.control.Controller or None
        The speed controller of a ``controlled`` drive (a top drive).
    tau_max, tau_min : float
        The motor torque's limits [N m] (``controlled``): tau_max > 0, tau_min < tau_max
        (default 0: the motor does not brake).
    impedance : float or None
        Characteristic torsional impedance Z of the drill pipe [N m s/rad] (``controlled``;
        from a pipe's geometry with :func:`stickslip.control.pipe_impedance`); the tuning
        rules of the stiff, soft and ztorque controllers need it.
    """

    kind: str
    k_m: float | None = None
    controller: Any = None
    tau_max: float | None = None
    tau_min: float = 0.0
    impedance: float | None = None

    def __post_init__(self) -> None:
        check_fields(self, number=finite_parameter, prefix="drive")
        if self.kind not in DRIVE_KINDS:
            raise ParameterError("drive.kind", self.kind, f"must be one of "
                                 f"{', '.join(DRIVE_KINDS)}")
        if self.kind == "voltage":
            if self.k_m is None:
                raise ParameterError("drive.k_m", None, "a voltage drive needs its motor "
                                     "constant k_m [N m/V]")
            object.__setattr__(self, "k_m", _number("drive", "k_m", self.k_m))
            if not self.k_m > 0:
                raise ParameterError("drive.k_m", self.k_m, "must be > 0")
        elif self.k_m is not None:
            raise ParameterError("drive.k_m", self.k_m, f"only a voltage drive has a motor "
                                 f"constant, not a {self.kind} drive")
        if self.kind != "controlled":
            for name in ("controller", "tau_max", "impedance"):
                if getattr(self, name) is not None:
                    raise ParameterError(f"drive.{name}", getattr(self, name),
                                         f"only a controlled drive (a top drive under speed "
                                         f"control) has it, not a {self.kind} drive")
            return
        from .control.controllers import Controller

        if not isinstance(self.controller, Controller):
            raise ParameterError("drive.controller", self.controller, "a controlled drive "
                                 "needs a stickslip.control.Controller (pi, stiff, soft, "
                                 "ztorque or linear)")
        if self.tau_max is None:
            raise ParameterError("drive.tau_max", None, "a controlled drive needs the motor "
                                 "torque limit tau_max [N m]")
        object.__setattr__(self, "tau_max", _number("drive", "tau_max", self.tau_max))
        object.__setattr__(self, "tau_min", _number("drive", "tau_min", self.tau_min))
        assert self.tau_max is not None
        if not self.tau_max > 0:
            raise ParameterError("drive.tau_max", self.tau_max, "must be > 0")
        if not self.tau_min < self.tau_max:
            raise ParameterError("drive.tau_min", self.tau_min, f"must be below tau_max = "
                                 f"{self.tau_max:g} N m")
        if self.impedance is not None:
            object.__setattr__(self, "impedance", _number("drive", "impedance",
                                                          self.impedance))
            if not self.impedance > 0:
                raise ParameterError("drive.impedance", self.impedance, "must be > 0")

    @property
    def gain(self) -> float:
        """Torque on the top per unit of input: k_m (voltage), 1 (torque), 0 (speed; and a
        controlled drive, whose torque comes from its controller)."""
        if self.kind == "voltage":
            assert self.k_m is not None
            return self.k_m
        return 1.0 if self.kind == "torque" else 0.0

    @property
    def kinematic(self) -> bool:
        """True if the top follows the input (a speed drive)."""
        return self.kind == "speed"

    @property
    def controlled(self) -> bool:
        """True for a top drive under a speed controller."""
        return self.kind == "controlled"

    @property
    def input_unit(self) -> str:
        return INPUT_UNITS[self.kind]

    def fields(self) -> tuple[str, ...]:
        """The numeric fields of this drive (parameter paths ``drive.<field>``)."""
        if self.kind == "voltage":
            return ("k_m",)
        if self.kind == "controlled":
            own = ("tau_max", "tau_min") + (("impedance",) if self.impedance is not None
                                            else ())
            return own + self.controller.tuning_fields()
        return ()

    def value(self, name: str, J_top: float) -> float:
        """The number in effect at ``drive.<name>`` (a controller gain given by its tuning
        rule included; ``J_top`` the top inertia [kg m^2/rad])."""
        if self.kind == "controlled" and name in self.controller.tuning_fields():
            return self.controller.value(name, J_top, self.impedance)
        return float(getattr(self, name))

    def with_value(self, name: str, value: float) -> Drive:
        """A copy with ``drive.<name>`` set (a controller gain set explicitly)."""
        if self.kind == "controlled" and name in self.controller.tuning_fields():
            return dataclasses.replace(self, controller=dataclasses.replace(
                self.controller, **{name: value}))
        changes: dict[str, Any] = {name: value}
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Rig:
    """A torsional chain, top to bottom (see the module docstring).

    Attributes
    ----------
    name : str
    inertias : tuple of Inertia
        N >= 1, top first, unique names.
    springs : tuple of Spring
        N - 1, spring i joins inertias i - 1 and i (1-based, top to bottom).
    drive : Drive
    description : str
    parameters : Parameters or None
        The reference set-up's :class:`~stickslip.Parameters` this rig stands for where a
        public function was given Parameters (the one conversion at the public boundary,
        :func:`stickslip.system.as_rig`), else None. It is the naming layer's mark
        (:mod:`stickslip.system`): results of such a rig are written with the Table 1 names
        (``u``, ``T_sl``, ``omega_l``, ...), and its Table 1 paths set the parameters exactly
        as :meth:`Parameters.replace` does. Not part of the rig's value: equal rigs compare
        equal whatever their naming, and files do not carry it.

    Raises
    ------
    ParameterError
        On construction, naming the element and field.
    """

    name: str
    inertias: tuple[Inertia, ...]
    springs: tuple[Spring, ...]
    drive: Drive
    description: str = ""
    parameters: Parameters | None = field(default=None, compare=False, repr=False)
    string: DrillString | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "inertias", tuple(self.inertias))
        object.__setattr__(self, "springs", tuple(self.springs))
        if not self.inertias:
            raise ParameterError(f"rig {self.name!r}", "no inertia", "a rig needs at least one "
                                 "inertia")
        for item in self.inertias:
            if not isinstance(item, Inertia):
                raise ParameterError(f"rig {self.name!r}.inertias", item, "must be Inertia")
        names = [i.name for i in self.inertias]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ParameterError(f"rig {self.name!r}.inertias", ", ".join(dup),
                                 "inertia names must be unique")
        if len(self.springs) != len(self.inertias) - 1:
            raise ParameterError(f"rig {self.name!r}.springs", len(self.springs),
                                 f"a chain of {len(self.inertias)} inertias needs "
                                 f"{len(self.inertias) - 1} springs")
        for spring in self.springs:
            if not isinstance(spring, Spring):
                raise ParameterError(f"rig {self.name!r}.springs", spring, "must be Spring")
        if not isinstance(self.drive, Drive):
            raise ParameterError(f"rig {self.name!r}.drive", self.drive, "must be a Drive")
        if (self.drive.controlled and self.drive.controller.kind == "soft"
                and not self.drive.controller.J_comp < self.inertias[0].J):
            raise ParameterError("drive.J_comp", self.drive.controller.J_comp,
                                 f"must be below the top-drive inertia J_TD = "
                                 f"{self.inertias[0].J:g} kg m^2/rad (the loop's effective "
                                 "inertia J_TD - J_comp must stay positive)")
        if self.drive.controlled and self.inertias[0].friction is not None:
            raise ParameterError(f"inertia {self.inertias[0].name!r}.friction", "a law",
                                 "the top of a controlled drive is the top drive itself: put "
                                 "friction on the inertias below it")
        if self.drive.kinematic:
            if len(self.inertias) < 2:
                raise ParameterError(f"rig {self.name!r}.drive", "speed",
                                     "a speed drive needs at least two inertias (the driven "
                                     "top and what it drives)")
            if self.inertias[0].friction is not None:
                raise ParameterError(f"inertia {self.inertias[0].name!r}.friction", "a law",
                                     "the top follows the imposed speed of a speed drive: a "
                                     "friction element there has no effect")
        if self.string is not None:
            # the description stays only with the chain it makes: a rig changed by hand
            # (dataclasses.replace of its inertias, springs or drive) is a plain rig
            plain = self.string._plain_rig
            if (self.inertias, self.springs, self.drive) != (plain.inertias, plain.springs,
                                                             plain.drive):
                object.__setattr__(self, "string", None)
        self._check_rates()

    def _check_rates(self) -> None:
        """Refuse numbers that are finite but make the rig's rates overflow: a stiffness,
        damping, friction torque or drive gain divided by its inertia beyond the floating-point
        range (an inertia so small, or a number so large, that the equations of motion hold
        infinities)."""
        for j, inertia in enumerate(self.inertias):
            near = [s for i, s in enumerate(self.springs) if i in (j - 1, j)]
            law = inertia.friction
            levels = [abs(float(getattr(law, name))) for name in law_numbers(law)
                      if LAW_UNIT_KINDS.get(name, "level") in ("level", "slope")] \
                if law is not None else []
            torque = max(levels, default=0.0)
            terms = [("spring stiffness", sum(s.k for s in near)),
                     ("damping", inertia.damping + sum(s.c for s in near)),
                     ("friction level", torque * inertia.torque_scale)]
            if j == 0:
                terms.append(("drive gain", self.drive.gain))
            for what, value in terms:
                if not math.isfinite(value) or not math.isfinite(value / inertia.J):
                    raise ParameterError(f"inertia {inertia.name!r}.J", inertia.J,
                                         f"is too small for its {what} {value:.3g}: their "
                                         "ratio, a rate of the equations of motion, overflows "
                                         "the floating-point range")

    def __getstate__(self) -> dict[str, Any]:
        # the compiled structures cached on a rig (CompiledModel.of, Chain.of) stay in their
        # process: a Python friction law's registry key means nothing in another one
        return {k: v for k, v in self.__dict__.items() if not k.startswith("_")}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    # -- structure ----------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of inertias N."""
        return len(self.inertias)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(i.name for i in self.inertias)

    def index(self, name: str) -> int:
        """Position of the inertia ``name`` in the chain (0 = top)."""
        try:
            return self.names.index(name)
        except ValueError:
            raise InputError(f"rig {self.name!r} has no inertia {name!r} (inertias: "
                             f"{', '.join(self.names)})") from None

    @property
    def friction_indices(self) -> tuple[int, ...]:
        """Indices of the inertias with a friction element, top to bottom."""
        return tuple(j for j, i in enumerate(self.inertias) if i.friction is not None)

    @property
    def monitored(self) -> int:
        """The inertia whose speed diagrams and sweeps report: the lowest with friction (the
        bit, the lower disc), else the bottom one."""
        idx = self.friction_indices
        return idx[-1] if idx else self.n - 1

    @property
    def input_unit(self) -> str:
        return self.drive.input_unit

    # -- paths --------------------------------------------------------------------------------
    def aliases(self) -> dict[str, str]:
        """Table 1 names usable as paths on this rig: those of the reference layout (inertias
        ``upper`` and ``lower``, a voltage drive, the paper's law types), else none."""
        if (self.names != ("upper", "lower") or self.drive.kind != "voltage"
                or not isinstance(self.inertias[0].friction, AsymmetricCoulombViscousFriction)
                or not isinstance(self.inertias[1].friction, StribeckFriction)):
            return {}
        return dict(TABLE_1_PATHS)

    def paths(self) -> list[str]:
        """Every number's path (without ``input`` and the Table 1 aliases); on a rig made
        from a drill string (:attr:`string`) the string's own paths ``string.<...>`` first."""
        out: list[str] = [] if self.string is None else self.string.paths()
        for inertia in self.inertias:
            out += [f"{inertia.name}.J", f"{inertia.name}.damping"]
            if inertia.friction is not None:
                out += [f"{inertia.name}.normal_force", f"{inertia.name}.radius",
                        f"{inertia.name}.friction.scale"]
                out += [f"{inertia.name}.friction.{name}"
                        for name in law_numbers(inertia.friction)]
        for i in range(1, self.n):
            out += [f"spring{i}.k", f"spring{i}.c"]
        out += [f"drive.{name}" for name in self.drive.fields()]
        return out

    def unit(self, path: str) -> str:
        """SI unit of the number at ``path`` (a friction coefficient's by its kind: a torque
        level in N m, or a dimensionless coefficient when the element is scaled by a normal
        force and radius; speeds in rad/s; slopes per rad/s)."""
        if self.parameters is not None and path in TABLE_1_PATHS:
            return PARAMETER_UNITS[path]
        if self.string is not None and path.startswith("string."):
            return self.string.unit(path)
        path = self.aliases().get(path, path)
        last = path.rsplit(".", 1)[-1]
        if path.startswith(tuple(f"{n}.friction." for n in self.names)) and last != "scale":
            inertia = self.inertias[self.index(path.split(".")[0])]
            scaled = inertia.normal_force is not None or inertia.radius is not None
            level = "-" if scaled else "N m"
            kind = LAW_UNIT_KINDS.get(last, "level")
            return {"level": level, "speed": "rad/s", "none": "-",
                    "slope": f"{level} s/rad" if scaled else "N m s/rad",
                    "inverse speed": "s/rad", "inverse speed squared": "s^2/rad^2"}[kind]
        return _UNITS.get(last, "-")

    def get(self, path: str) -> float:
        """The number at ``path`` (see the module docstring)."""
        if self.parameters is not None and path in TABLE_1_PATHS:
            return float(getattr(self.parameters, path))
        if self._string_path(path):
            assert self.string is not None
            return self.string.get(path)
        target, name, sub = self._resolve(path)
        if isinstance(target, Inertia):
            if name == "friction":
                law = target.friction
                assert law is not None
                if sub == "scale":
                    return target.friction_scale
                return float(getattr(law, sub))
            value = getattr(target, name)
            return math.nan if value is None else float(value)
        if isinstance(target, Drive):
            return target.value(name, self.inertias[0].J)
        return float(getattr(target, name))

    def replace_path(self, path: str, value: float) -> Rig:
        """A copy with the number at ``path`` set to ``value`` (validated again).

        Raises
        ------
        InputError
            For an unknown path (naming the nearest valid ones) or an invalid value.
        """
        value = _number("path", path, value)
        if self.parameters is not None and path in TABLE_1_PATHS:
            # a Table 1 name of the reference set-up: exactly Parameters.replace (which also
            # holds for a disc whose law replaces the paper's, where the number is inert)
            return Rig.named_by_table(self.parameters.replace(**{path: value}))
        if self._string_path(path):
            # a string-level number: the string rebuilt, every node it feeds updated
            assert self.string is not None
            return self.string.replace_path(path, value).discretise()
        target, name, sub = self._resolve(path)
        if self.parameters is not None:
            # any other number: the rig is no longer a Parameters set (e.g. a friction scale)
            return dataclasses.replace(self, parameters=None).replace_path(path, value)
        if self.string is not None:
            if isinstance(target, Drive):  # the top drive's: the description keeps it
                string = self.string
                return string.with_drive(string.top_drive.drive.with_value(name, value)
                                         ).discretise()
            # one node's number: the rig is no longer the string's discretisation
            return dataclasses.replace(self, string=None).replace_path(path, value)
        if isinstance(target, Inertia):
            j = self.inertias.index(target)
            if name == "friction":
                if sub == "scale":
                    new = dataclasses.replace(target, friction_scale=value)
                else:
                    law: Any = target.friction
                    new = dataclasses.replace(target, friction=dataclasses.replace(law,
                                                                                   **{sub: value}))
            else:
                changes: dict[str, Any] = {name: value}
                new = dataclasses.replace(target, **changes)
            inertias = self.inertias[:j] + (new,) + self.inertias[j + 1:]
            return dataclasses.replace(self, inertias=inertias)
        if isinstance(target, Spring):
            i = self.springs.index(target)
            springs = (self.springs[:i] + (dataclasses.replace(target, **{name: value}),)
                       + self.springs[i + 1:])
            return dataclasses.replace(self, springs=springs)
        return dataclasses.replace(self, drive=target.with_value(name, value))

    def differences(self, other: Rig, *, rtol: float = 1e-9) -> list[str]:
        """How ``other`` differs from this rig as a system (names and descriptions aside):
        ``"a different layout: ..."`` when their parameter paths differ, else one entry
        ``"PATH = VALUE here, OTHER there"`` per number further apart than ``rtol`` (relative),
        else a difference the paths do not show (a law's kind or table, a controller); empty
        when they are the same system."""
        mine, theirs = self.paths(), other.paths()
        if mine != theirs:
            extra = [p for p in theirs if p not in mine] or [p for p in mine if p not in theirs]
            return [f"a different layout (inertias {', '.join(self.names)} here, "
                    f"{', '.join(other.names)} there; first different path: "
                    f"{(extra or [theirs[0] if theirs else '?'])[0]})"]
        out = []
        for path in mine:
            a, b = self.get(path), other.get(path)
            if not (_close(a, b, rtol) or (math.isnan(a) and math.isnan(b))):
                out.append(f"{path} = {a!r} here, {b!r} there")
        if not out:
            where = _structure_difference(self.to_dict(), other.to_dict(), rtol, "")
            if where is not None:
                out.append(f"{where or 'the rig'} differs")
        return out

    def validate_path(self, path: str) -> None:
        """Raise :class:`InputError` (naming the nearest paths) unless ``path`` is a number of
        this rig; the Table 1 names are numbers of a rig built from
        :class:`~stickslip.Parameters` whatever its laws."""
        if self.parameters is not None and path in TABLE_1_PATHS:
            return
        if self._string_path(path):
            return
        self._resolve(path)

    def _string_path(self, path: Any) -> bool:
        """True for a string-level path of a rig made from a drill string (an unknown
        ``string.`` path raises, naming the nearest)."""
        if self.string is None or not isinstance(path, str) or not path.startswith("string."):
            return False
        self.string._known(path)
        return True

    def _resolve(self, path: str) -> tuple[Any, str, str]:
        """(element, field, sub-field) of a path, or an InputError with the nearest paths."""
        original = path
        path = self.aliases().get(path, path)
        parts = path.split(".") if isinstance(path, str) else []
        try:
            if len(parts) == 2 and parts[0] == "drive" and parts[1] in self.drive.fields():
                return self.drive, parts[1], ""
            m = re.fullmatch(r"spring(\d+)", parts[0]) if parts else None
            if m and len(parts) == 2 and parts[1] in ("k", "c"):
                i = int(m.group(1))
                if 1 <= i < self.n:
                    return self.springs[i - 1], parts[1], ""
            if parts and parts[0] in self.names:
                inertia = self.inertias[self.names.index(parts[0])]
                if len(parts) == 2 and parts[1] in ("J", "damping"):
                    return inertia, parts[1], ""
                if inertia.friction is not None:
                    if len(parts) == 2 and parts[1] in ("normal_force", "radius"):
                        return inertia, parts[1], ""
                    if len(parts) == 3 and parts[1] == "friction" and (
                            parts[2] == "scale" or parts[2] in law_numbers(inertia.friction)):
                        return inertia, "friction", parts[2]
        except (TypeError, AttributeError):
            pass
        raise InputError(unknown_path(original, self))

    # -- conversion and files -----------------------------------------------------------------
    @classmethod
    def from_parameters(cls, params: Parameters) -> Rig:
        """The reference set-up as a rig: inertias ``upper`` and ``lower``, one spring, a
        voltage drive, the laws of ``params`` (its Table 1 names remain valid paths)."""
        if not isinstance(params, Parameters):
            raise InputError(f"expected stickslip.Parameters, not {type(params).__name__}")
        return cls(name="paper",
                   inertias=(Inertia("upper", params.J_u, friction=params.upper_friction()),
                             Inertia("lower", params.J_l, friction=params.lower_friction())),
                   springs=(Spring(params.k_theta),), drive=Drive("voltage", k_m=params.k_m),
                   description="the experimental drill-string set-up (Table 1 of the paper)")

    @classmethod
    def named_by_table(cls, params: Parameters) -> Rig:
        """:meth:`from_parameters` with ``params`` attached (:attr:`parameters`): the rig
        that stands for ``params`` where they were given, named by Table 1 in results (used
        by :func:`stickslip.system.as_rig`)."""
        return dataclasses.replace(cls.from_parameters(params), parameters=params)

    def to_parameters(self) -> Parameters:
        """The :class:`Parameters` of a rig with the reference layout (see :meth:`aliases`).

        Raises
        ------
        InputError
            If the rig does not have the reference layout, damping to ground, spring damping
            or scaled friction.
        """
        if self.parameters is not None:
            return self.parameters
        aliases = self.aliases()
        plain = all(i.damping == 0 and i.torque_scale == 1.0 for i in self.inertias)
        if not aliases or not plain or self.springs[0].c != 0:
            raise InputError(f"rig {self.name!r} does not have the reference layout of "
                             "stickslip.Parameters")
        values: dict[str, Any] = {name: self.get(name) for name in aliases}
        return Parameters(**values)

    @classmethod
    def builtin(cls, name: str) -> Rig:
        """A built-in rig: ``paper`` or ``oilwell-4dof`` (see :data:`BUILTIN_RIGS`)."""
        if name not in BUILTIN_RIGS:
            raise InputError(f"unknown built-in rig {name!r}; built-in rigs: "
                             f"{', '.join(BUILTIN_RIGS)} (or give a rig TOML file)")
        return BUILTIN_RIGS[name]()

    @classmethod
    def load(cls, spec: str | Path) -> Rig:
        """A built-in rig by name, or a rig TOML file."""
        text = str(spec)
        if text in BUILTIN_RIGS:
            return cls.builtin(text)
        if not Path(text).exists() and not text.endswith(".toml"):
            raise InputError(f"{text!r} is neither a built-in rig ({', '.join(BUILTIN_RIGS)}) "
                             "nor a rig file")
        return cls.from_toml(text)

    def to_dict(self) -> dict[str, Any]:
        """The rig as a plain dict (the content of its TOML file; a rig made from a drill string
        as its ``string`` table)."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        if self.string is not None:
            out["string"] = self.string.to_dict()
            return out
        out["drive"] = drive_to_dict(self.drive)
        items = []
        for i in self.inertias:
            item: dict[str, Any] = {"name": i.name, "J": i.J}
            if i.damping:
                item["damping"] = i.damping
            for key in ("normal_force", "radius"):
                if getattr(i, key) is not None:
                    item[key] = getattr(i, key)
            if i.friction_scale != 1.0:
                item["friction_scale"] = i.friction_scale
            if i.friction is not None:
                item["friction"] = i.friction.to_dict()
            items.append(item)
        out["inertia"] = items
        out["spring"] = [{"k": s.k, "c": s.c} for s in self.springs]
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "rig") -> Rig:
        """Build from a mapping (a parsed TOML file); unknown, missing or misspelt keys and
        invalid values are one-line errors naming ``source``, the element and the field."""
        source = str(source)
        if not isinstance(data, Mapping):
            raise InputError(f"{source}: a rig is a table, not {type(data).__name__}")
        if "string" in data:  # a drill string by its geometry (or the file holding one)
            from .drillstring import string_from_rig_data

            check_keys(data, {"name", "description", "string"}, {"string"}, source)
            return string_from_rig_data(
                data["string"], source=source, name=str(data.get("name", Path(source).stem)),
                description=str(data.get("description", ""))).discretise()
        check_keys(data, {"name", "description", "drive", "inertia", "spring", "string"},
              {"drive", "inertia"}, source)
        try:
            drive = drive_from_dict(as_table(data["drive"], f"{source}: [drive]"),
                                     f"{source}: [drive]")
            inertias = []
            for k, raw in enumerate(_array_of_tables(data, "inertia", source), start=1):
                item = as_table(raw, f"{source}: inertia {k}")
                label = f"{source}: inertia {k} ({item.get('name', '?')!s})"
                check_keys(item, {"name", "J", "damping", "friction", "normal_force", "radius",
                             "friction_scale"}, {"name", "J"}, label)
                law = None
                if "friction" in item:
                    law = friction_law_from_dict(as_table(item["friction"], f"{label}: friction"),
                                                 source=f"{label}: friction")
                inertias.append(Inertia(
                    name=item["name"], J=item["J"], damping=item.get("damping", 0.0),
                    friction=law, normal_force=item.get("normal_force"),
                    radius=item.get("radius"),
                    friction_scale=item.get("friction_scale", 1.0)))
            springs = []
            for k, raw in enumerate(_array_of_tables(data, "spring", source), start=1):
                item = as_table(raw, f"{source}: spring {k}")
                check_keys(item, {"k", "c"}, {"k"}, f"{source}: spring {k}")
                try:
                    springs.append(Spring(item["k"], item.get("c", 0.0)))
                except ParameterError as exc:  # name the spring, not just the field
                    raise ParameterError(exc.field.replace("spring", f"spring{k}", 1),
                                         exc.value, exc.rule) from None
            return cls(name=str(data.get("name", Path(source).stem)), inertias=tuple(inertias),
                       springs=tuple(springs), drive=drive,
                       description=str(data.get("description", "")))
        except ParameterError as exc:
            raise ParameterError(exc.field, exc.value, f"{exc.rule} (in {source})") from None

    @classmethod
    def from_toml(cls, path: str | Path) -> Rig:
        """Load a rig file (see :meth:`to_toml` for the format)."""
        path = Path(path)
        rig = cls.from_dict(read_toml(path, "rig file"), source=str(path))
        rig.check_finite()
        return rig

    def check_finite(self) -> None:
        """Refuse a rig whose friction laws overflow at the speeds it meets
        (:func:`stickslip.friction.check_finite`; run on every rig read from a file or
        changed by the CLI, not on each of the thousands built inside a continuation)."""
        from .friction import check_finite

        for inertia in self.inertias:
            if inertia.friction is not None:
                check_finite(inertia.friction, f"inertia {inertia.name!r}.friction")

    def to_toml_string(self) -> str:
        """The rig as an editable TOML text, with units as comments."""
        if self.string is not None:
            lines = [f"# stickslip rig {self.name!r} (SI units, radians): a drill string by its "
                     "geometry, discretised when read", f"name = {toml_value(self.name)}"]
            if self.description:
                lines.append(f"description = {toml_value(self.description)}")
            return "\n".join(lines + self.string.to_toml_lines()) + "\n"
        lines = [f"# stickslip rig {self.name!r} (SI units, radians): inertias top to bottom,",
                 "# springs between neighbours top to bottom, a drive on the top inertia.",
                 f"name = {toml_value(self.name)}"]
        if self.description:
            lines.append(f"description = {toml_value(self.description)}")
        lines += ["", "[drive]", f"kind = {toml_value(self.drive.kind)}  # voltage (input u "
                  "[V]), torque (input [N m]), speed or controlled (input [rad/s])"]
        for key, value in drive_to_dict(self.drive).items():
            if key == "kind":
                continue
            unit = _UNITS.get(key)
            note = f"  # [{unit}]" if unit else ""
            text = toml_float(value) if isinstance(value, float) else toml_value(value)
            lines.append(f"{key} = {text}{note}")
        for i in self.inertias:
            lines += ["", "[[inertia]]", f"name = {toml_value(i.name)}",
                      f"J = {toml_float(i.J)}  # [kg m^2/rad]",
                      f"damping = {toml_float(i.damping)}  # [N m s/rad] to ground"]
            if i.normal_force is not None:
                lines.append(f"normal_force = {toml_float(i.normal_force)}  # [N]")
            if i.radius is not None:
                lines.append(f"radius = {toml_float(i.radius)}  # [m]")
            if i.friction_scale != 1.0:
                lines.append(f"friction_scale = {toml_float(i.friction_scale)}  # [-]")
            if i.friction is not None:
                lines.append("[inertia.friction]")
                for key, value in i.friction.to_dict().items():
                    if value is not None:
                        lines.append(f"{key} = {toml_value(value)}")
        for s in self.springs:
            lines += ["", "[[spring]]", f"k = {toml_float(s.k)}  # [N m/rad]",
                      f"c = {toml_float(s.c)}  # [N m s/rad]"]
        return "\n".join(lines) + "\n"

    def _drive_line(self) -> str:
        """The drive's line of :meth:`summary` ("" for a torque or speed drive)."""
        if self.drive.k_m is not None:
            return f"  drive: k_m = {self.drive.k_m:g} N m/V"
        if not self.drive.controlled:
            return ""
        c = self.drive.controller
        gains = ", ".join(f"{name} = {self.get('drive.' + name):g} {_UNITS.get(name, '-')}"
                          for name in c.tuning_fields())
        z = "" if self.drive.impedance is None else \
            f", pipe impedance Z = {self.drive.impedance:g} N m s/rad"
        return (f"  drive: {c.kind} speed controller ({len(c.state_names())} "
                f"state(s)){': ' + gains if gains else ''}; motor torque in "
                f"[{self.drive.tau_min:g}, {self.drive.tau_max:g}] N m{z}")

    def to_toml(self, path: str | Path) -> None:
        """Write the rig as TOML (atomically)."""
        atomic_write_text(Path(path), self.to_toml_string())

    def summary(self) -> str:
        """A readable description: the chain, its springs and the drive (a rig made from a
        drill string: the string and its discretisation)."""
        if self.string is not None:
            return (f"rig {self.name!r}: {self.n} inertia(s), {self.drive.kind} drive (input "
                    f"[{self.input_unit}])" + (f"; {self.description}" if self.description
                                               else "") + "\n" + self.string.summary()
                    + "\n" + self._drive_line())
        lines = [f"rig {self.name!r}: {self.n} inertia(s), {self.drive.kind} drive "
                 f"(input [{self.input_unit}])" + (f"; {self.description}"
                                                   if self.description else "")]
        drive = self._drive_line()
        if drive:
            lines.append(drive)
        for j, i in enumerate(self.inertias):
            text = f"  {j}: {i.name:<10} J = {i.J:g} kg m^2/rad"
            if i.damping:
                text += f", damping {i.damping:g} N m s/rad"
            if i.friction is not None:
                law = i.friction.to_dict() if i.friction.kind != "custom" else {"kind": "custom"}
                text += f", friction {law.get('kind')}"
                if i.torque_scale != 1.0:
                    text += f" x {i.torque_scale:g}"
            lines.append(text)
            if j < len(self.springs):
                s = self.springs[j]
                lines.append(f"     spring{j + 1}: k = {s.k:g} N m/rad, c = {s.c:g} N m s/rad")
        return "\n".join(lines)


def drive_from_dict(data: Mapping[str, Any], where: str) -> Drive:
    """A drive from its ``[drive]`` table (a controlled drive's controller keys included;
    a ``[drive.pipe]`` table gives the impedance from the pipe's geometry)."""
    from .control.controllers import CONTROLLER_KEYS, Controller, pipe_impedance

    own = {"kind", "k_m", "tau_max", "tau_min", "impedance", "pipe"}
    check_keys(data, own | set(CONTROLLER_KEYS), {"kind"}, where)
    kind = str(data["kind"])
    has_controller = [k for k in data if k not in ("kind", "k_m")]
    if kind != "controlled":
        if has_controller:
            raise ParameterError(f"drive.{has_controller[0]}", data[has_controller[0]],
                                 f"only a controlled drive (a top drive under speed control) "
                                 f"has it, not a {kind} drive")
        return Drive(kind, data.get("k_m"))
    impedance = data.get("impedance")
    if "pipe" in data:
        if impedance is not None:
            raise ParameterError("drive.pipe", "a pipe", "give the impedance or the pipe, "
                                 "not both")
        pipe = as_table(data["pipe"], f"{where}.pipe")
        check_keys(pipe, {"outer_diameter", "inner_diameter", "shear_modulus", "density"},
              {"outer_diameter", "inner_diameter"}, f"{where}.pipe")
        impedance = pipe_impedance(**pipe)
    if "controller" not in data:
        raise ParameterError("drive.controller", None, "a controlled drive needs a controller "
                             "(pi, stiff, soft, ztorque or linear)")
    controller = Controller.from_dict(data, where)
    return Drive(kind, data.get("k_m"), controller=controller, tau_max=data.get("tau_max"),
                 tau_min=data.get("tau_min", 0.0), impedance=impedance)


def drive_to_dict(drive: Drive) -> dict[str, Any]:
    """The ``[drive]`` table of a drive (the inverse of :func:`drive_from_dict`)."""
    out: dict[str, Any] = {"kind": drive.kind}
    if drive.k_m is not None:
        out["k_m"] = drive.k_m
    if drive.controlled:
        out["tau_max"] = drive.tau_max
        if drive.tau_min != 0.0:
            out["tau_min"] = drive.tau_min
        if drive.impedance is not None:
            out["impedance"] = drive.impedance
        out.update(drive.controller.to_dict())
    return out


def _close(a: float, b: float, rtol: float) -> bool:
    return a == b or abs(a - b) <= rtol * max(abs(a), abs(b))


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _structure_difference(a: Any, b: Any, rtol: float, where: str) -> str | None:
    """Where two rig tables (:meth:`Rig.to_dict`) differ in what the parameter paths do not
    cover (kinds, names, tables of numbers), or None; scalar numbers of tables are left to the
    paths (a default such as zero damping is omitted from a table)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key in ("name", "description") and not where:
                continue
            va, vb = a.get(key), b.get(key)
            if (va is None or _is_number(va)) and (vb is None or _is_number(vb)):
                continue
            found = _structure_difference(va, vb, rtol, f"{where}.{key}" if where else key)
            if found is not None:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return where
        for k, (va, vb) in enumerate(zip(a, b, strict=True)):
            found = _structure_difference(va, vb, rtol, f"{where}[{k}]")
            if found is not None:
                return found
        return None
    if _is_number(a) and _is_number(b):
        return None if _close(float(a), float(b), rtol) else where
    return None if a == b else where


def law_numbers(law: FrictionLaw) -> list[str]:
    """The scalar coefficients of a law (its paths ``<inertia>.friction.<name>``)."""
    if not dataclasses.is_dataclass(law):
        return []
    return [f.name for f in fields(law) if f.init
            and isinstance(getattr(law, f.name), (int, float))
            and not isinstance(getattr(law, f.name), bool)]


def unknown_path(path: Any, rig: Rig) -> str:
    """One line naming an unknown path on ``rig`` and the nearest valid ones (on the
    reference set-up named by Table 1, the Table 1 names first)."""
    if rig.parameters is not None:
        valid = ["u", "input", *TABLE_1_PATHS, *rig.paths()]
        near = difflib.get_close_matches(str(path), valid, n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(near)}?" if near else ""
        return (f"unknown parameter path {path!r}: neither 'u' nor a parameter name{hint} "
                f"(valid: u, input, {', '.join(TABLE_1_PATHS)} and the rig paths upper.J, "
                "lower.friction.scale, ...)")
    valid = ["input", *rig.paths(), *rig.aliases()]
    near = difflib.get_close_matches(str(path), valid, n=3, cutoff=0.4)
    hint = f"; nearest: {', '.join(near)}" if near else ""
    return (f"unknown parameter path {path!r} on rig {rig.name!r}{hint} (stickslip rig show "
            f"{rig.name} lists them)")


def _array_of_tables(data: Mapping[str, Any], key: str, source: str) -> list[Any]:
    """The ``[[key]]`` sections of a rig file (an empty list when absent)."""
    value = data.get(key, [])
    if not isinstance(value, list):
        raise InputError(f"{source}: {key} must be an array of tables ([[{key}]] sections)")
    return value


def as_table(value: Any, where: str) -> Mapping[str, Any]:
    """``value`` if it is a TOML table, else an InputError naming ``where``."""
    if not isinstance(value, Mapping):
        raise InputError(f"{where} must be a table, not {type(value).__name__}")
    return value


def check_keys(data: Mapping[str, Any], allowed: set[str], required: set[str],
               where: str) -> None:
    """One line naming ``where`` for an unknown key (with the nearest allowed one) or a
    missing required key of a file's table."""
    for key in data:
        if not isinstance(key, str) or key not in allowed:
            near = difflib.get_close_matches(str(key), sorted(allowed), n=1, cutoff=0.6)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise InputError(f"{where}: unknown key {key!r}{hint}; expected "
                             f"{', '.join(sorted(allowed))}")
    missing = sorted(required - set(data))
    if missing:
        raise InputError(f"{where}: missing key(s) {', '.join(missing)}")


# -- built-in rigs ------------------------------------------------------------------------------
def _paper() -> Rig:
    # a rig like any other (named by its paths); Parameters.nominal() is the same set-up
    # named by Table 1
    return Rig.from_parameters(Parameters.nominal())


def _oilwell_4dof() -> Rig:
    """Four-inertia oilwell string of Navarro-Lopez & Cortes (2007) as coded by Cheng, Wu &
    Chen (2018), see ``docs/rigs.md``: rotary table, drill pipes, drill collars, bit; the bit
    law Stribeck in friction coefficients (mu_s 0.8, mu_c 0.5, decay gamma_b = 0.9 with
    v_f = 1 rad/s, i.e. omega_s = v_f / gamma_b, delta 1) scaled by W_ob R_b."""
    bit_law = StribeckFriction(T_s=0.8, T_c=0.5, omega_s=1.0 / 0.9, delta=1.0, b=0.0)
    return Rig(
        name="oilwell-4dof",
        inertias=(Inertia("table", 930.0, damping=425.0),
                  Inertia("pipe", 2782.25),
                  Inertia("collar", 750.0),
                  Inertia("bit", 471.9698, damping=50.0, friction=bit_law,
                          normal_force=97347.0, radius=0.155575)),
        springs=(Spring(698.063, 139.6126), Spring(1080.0, 190.0), Spring(907.48, 181.49)),
        drive=Drive("torque"),
        description="4-DOF oilwell drill string (Navarro-Lopez & Cortes 2007; Cheng, Wu & "
                    "Chen 2018); input: surface torque T_m [N m]")


#: pipe of the top-drive variant: 5 1/2 in x 4.778 in (21.9 lb/ft) steel drill pipe [m]
TOPDRIVE_PIPE = {"outer_diameter": 0.1397, "inner_diameter": 0.121361}
#: its motor torque limit [N m]: a typical continuous rating of a top drive for 5 1/2 in pipe
#: (derived, not published with the rig; the LQR of the reference peaks at 18.7 kN m)
TOPDRIVE_TAU_MAX = 50_000.0


def _oilwell_4dof_topdrive() -> Rig:
    """``oilwell-4dof`` under a top drive: the rotary table (J_TD = 930 kg m^2, its damping
    425 N m s/rad) driven by a stiff PI speed controller (K_p = 50 Z, K_i = 5 J_TD, Z of a
    5 1/2 in pipe), motor torque clipped to [0, 50 kN m]; input: the set-point [rad/s]."""
    from .control.controllers import Controller, pipe_impedance

    base = _oilwell_4dof()
    drive = Drive("controlled", controller=Controller("stiff"), tau_max=TOPDRIVE_TAU_MAX,
                  impedance=pipe_impedance(**TOPDRIVE_PIPE))
    return dataclasses.replace(
        base, name="oilwell-4dof-topdrive", drive=drive,
        description="4-DOF oilwell drill string under a top drive with a stiff PI speed "
                    "controller (Z of a 5 1/2 in pipe); input: set-point speed [rad/s]")


def _well_a() -> Rig:
    """Well A of Aarsnes & Shor (2018) (strings.md section 2) in 100 elements
    (:func:`stickslip.drillstring.well_a`)."""
    from .drillstring import well_a

    return well_a().discretise()


BUILTIN_RIGS = {"paper": _paper, "oilwell-4dof": _oilwell_4dof,
                "oilwell-4dof-topdrive": _oilwell_4dof_topdrive, "well-a": _well_a}

__all__ = ["BUILTIN_RIGS", "DRIVE_KINDS", "Drive", "Inertia", "Rig", "Spring", "TABLE_1_PATHS"]
