"""Physical parameters of the two-disc drill-string set-up.

The 13 numbers of Table 1 of Mihajlovic, van de Wouw, Nijmeijer et al., *Friction-induced
limit cycling in flexible rotor systems: an experimental drill-string set-up* (Nonlinear
Dynamics, about 2006), with validation on construction and TOML load/save.

Units are SI with radians throughout (N m, kg m^2/rad, rad/s, V). Parameters hold physics
only: no solver settings. Optional friction-law objects replace the paper's laws of either
disc (see :mod:`stickslip.friction`); by default the laws are built from the numbers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ._io import atomic_write_text, read_toml, toml_float, toml_value
from ._validate import finite_parameter
from .errors import InputError, ParameterError, WrongTypeError
from .friction import (
    AsymmetricCoulombViscousFriction,
    FrictionLaw,
    StribeckFriction,
    friction_law_from_dict,
)

#: The 13 parameters of Table 1 in the paper's order, with unit and meaning.
TABLE_1: tuple[tuple[str, str, str], ...] = (
    ("J_u", "kg m^2/rad", "inertia of the upper disc (motor side)"),
    ("k_m", "N m/V", "motor constant (torque per input voltage, amplifier included)"),
    ("T_su", "N m", "static friction level of the upper disc"),
    ("dT_su", "N m", "asymmetry of the upper static friction (+ for omega_u > 0)"),
    ("b_u", "N m s/rad", "viscous friction coefficient of the upper disc"),
    ("db_u", "N m s/rad", "asymmetry of the upper viscous coefficient"),
    ("k_theta", "N m/rad", "torsional stiffness of the string"),
    ("J_l", "kg m^2/rad", "inertia of the lower disc (brake side)"),
    ("T_sl", "N m", "static friction level of the lower disc"),
    ("T_cl", "N m", "Coulomb friction level of the lower disc"),
    ("omega_sl", "rad/s", "Stribeck velocity of the lower disc"),
    ("delta_sl", "-", "Stribeck shape exponent of the lower disc"),
    ("b_l", "N m s/rad", "viscous friction coefficient of the lower disc"),
)
TABLE_FIELDS: tuple[str, ...] = tuple(name for name, _, _ in TABLE_1)
UNITS: dict[str, str] = {name: unit for name, unit, _ in TABLE_1}

_LAW_FIELDS = ("upper_law", "lower_law")


@dataclass(frozen=True)
class Parameters:
    """Parameters of the drill-string model (Table 1 of the paper).

    Equations of motion, with alpha = theta_l - theta_u the twist of the string::

        J_u domega_u/dt - k_theta alpha + T_fu(omega_u) = k_m u
        J_l domega_l/dt + k_theta alpha + T_fl(omega_l) = 0
        dalpha/dt = omega_l - omega_u

    Attributes
    ----------
    J_u : float
        Upper-disc inertia [kg m^2/rad], > 0.
    k_m : float
        Motor constant [N m/V], > 0.
    T_su : float
        Upper static friction level [N m], > |dT_su|.
    dT_su : float
        Upper static friction asymmetry [N m]; T_cu(0+) = T_su + dT_su, T_cu(0-) = T_su - dT_su.
    b_u : float
        Upper viscous coefficient [N m s/rad], >= |db_u|.
    db_u : float
        Upper viscous asymmetry [N m s/rad]; b_u + db_u for omega_u > 0, b_u - db_u below.
    k_theta : float
        String stiffness [N m/rad], > 0.
    J_l : float
        Lower-disc inertia [kg m^2/rad], > 0.
    T_sl : float
        Lower static friction level [N m], >= T_cl.
    T_cl : float
        Lower Coulomb friction level [N m], >= 0.
    omega_sl : float
        Stribeck velocity [rad/s], > 0.
    delta_sl : float
        Stribeck shape exponent [-], > 0.
    b_l : float
        Lower viscous coefficient [N m s/rad], >= 0.
    upper_law, lower_law : FrictionLaw or None
        Friction laws replacing the paper's laws of the upper / lower disc. ``None`` (default)
        means the law built from the numbers above (:meth:`upper_friction`,
        :meth:`lower_friction`). When a law is given, the corresponding numbers still have to
        be valid but no longer enter the dynamics of that disc.

    Raises
    ------
    ParameterError
        On construction, naming the field, the value and the rule it breaks.
    """

    J_u: float
    k_m: float
    T_su: float
    dT_su: float
    b_u: float
    db_u: float
    k_theta: float
    J_l: float
    T_sl: float
    T_cl: float
    omega_sl: float
    delta_sl: float
    b_l: float
    upper_law: FrictionLaw | None = field(default=None, compare=True)
    lower_law: FrictionLaw | None = field(default=None, compare=True)

    def __post_init__(self) -> None:
        for name in TABLE_FIELDS:
            object.__setattr__(self, name, finite_parameter(name, getattr(self, name)))
        for name in ("J_u", "J_l", "k_m", "k_theta", "omega_sl", "delta_sl"):
            if not getattr(self, name) > 0.0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        if not abs(self.dT_su) < self.T_su:
            raise ParameterError(
                "dT_su", self.dT_su, f"|dT_su| must be < T_su = {self.T_su!r} "
                "(both static levels T_su +/- dT_su of the upper disc must be positive)")
        if not self.T_cl >= 0.0:
            raise ParameterError("T_cl", self.T_cl, "must be >= 0")
        if not self.T_sl >= self.T_cl:
            raise ParameterError(
                "T_sl", self.T_sl, f"must be >= T_cl = {self.T_cl!r} "
                "(static friction at least the Coulomb level)")
        if not self.b_u >= abs(self.db_u):
            raise ParameterError(
                "db_u", self.db_u, f"|db_u| must be <= b_u = {self.b_u!r} so that the upper "
                "viscous friction b_u +/- db_u stays dissipative in both directions")
        if not self.b_l >= 0.0:
            raise ParameterError("b_l", self.b_l, "must be >= 0 (dissipative viscous friction)")
        for name in _LAW_FIELDS:
            law = getattr(self, name)
            if law is not None and not isinstance(law, FrictionLaw):
                raise ParameterError(name, law, "must be a stickslip.friction.FrictionLaw or None")

    # -- named sets -------------------------------------------------------------------------
    @classmethod
    def nominal(cls) -> Parameters:
        """Table 1 of the paper: 20.5 N normal force, ondina oil 68, 25-30 degC.

        The first nine values and omega_sl are legible in the paper; T_sl, T_cl, delta_sl and
        b_l come from the same group's publications on this rig (see
        ``docs/model.md``). With them the linearised equilibria are unstable for
        omega_eq in about [0.061, 2.83] rad/s, as the paper states.
        """
        return cls(
            J_u=0.4765, k_m=4.3228, T_su=0.37975, dT_su=-0.00575, b_u=2.4245,
            db_u=-0.0084, k_theta=0.0775, J_l=0.0414, T_sl=0.2781, T_cl=0.0473,
            omega_sl=1.4302, delta_sl=2.0575, b_l=0.0105,
        )

    # -- friction laws ----------------------------------------------------------------------
    def upper_friction(self) -> FrictionLaw:
        """The friction law of the upper disc: ``upper_law`` or the paper's law (3)."""
        if self.upper_law is not None:
            return self.upper_law
        law = self.__dict__.get("_upper_cache")
        if law is None:  # built (and validated) once per parameter set
            law = AsymmetricCoulombViscousFriction(
                T_s=self.T_su, dT_s=self.dT_su, b=self.b_u, db=self.db_u)
            object.__setattr__(self, "_upper_cache", law)
        return law

    def lower_friction(self) -> FrictionLaw:
        """The friction law of the lower disc: ``lower_law`` or the paper's Stribeck law (4)."""
        if self.lower_law is not None:
            return self.lower_law
        law = self.__dict__.get("_lower_cache")
        if law is None:
            law = StribeckFriction(T_s=self.T_sl, T_c=self.T_cl, omega_s=self.omega_sl,
                                   delta=self.delta_sl, b=self.b_l)
            object.__setattr__(self, "_lower_cache", law)
        return law

    # -- changes and conversion -------------------------------------------------------------
    def replace(self, **changes: Any) -> Parameters:
        """A copy with some fields changed (validated again).

        Raises
        ------
        ParameterError
            For an unknown field name or an invalid value.
        """
        known = set(TABLE_FIELDS) | set(_LAW_FIELDS)
        for name in changes:
            if name not in known:
                raise ParameterError(name, changes[name], f"unknown parameter; known: "
                                     f"{', '.join(TABLE_FIELDS)}, {', '.join(_LAW_FIELDS)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a plain dict (laws as their own dicts, omitted when ``None``)."""
        out: dict[str, Any] = {name: getattr(self, name) for name in TABLE_FIELDS}
        for name in _LAW_FIELDS:
            law = getattr(self, name)
            if law is not None:
                out[name] = law.to_dict()
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "parameters") -> Parameters:
        """Build from a mapping; unknown or missing keys are errors.

        Parameters
        ----------
        data : mapping
            The 13 Table-1 names with numbers, optionally ``upper_law`` / ``lower_law`` tables.
        source : str
            What to name in error messages (e.g. the file name).
        """
        if not isinstance(data, Mapping):
            raise WrongTypeError(f"{source}: parameters are a table of the Table 1 names, not "
                                 f"{type(data).__name__}")
        unknown = sorted(map(str, set(data) - set(TABLE_FIELDS) - set(_LAW_FIELDS)))
        if unknown:
            raise InputError(f"{source}: unknown parameter(s) {', '.join(unknown)}; "
                             f"expected the Table 1 names {', '.join(TABLE_FIELDS)}")
        missing = [name for name in TABLE_FIELDS if name not in data]
        if missing:
            raise InputError(f"{source}: missing parameter(s) {', '.join(missing)}")
        values: dict[str, Any] = {name: data[name] for name in TABLE_FIELDS}
        for name in _LAW_FIELDS:
            if name in data:
                law_data = data[name]
                if not isinstance(law_data, Mapping):
                    raise InputError(f"{source}: {name} must be a table with a 'kind' key")
                values[name] = friction_law_from_dict(law_data, source=f"{source}: {name}")
        try:
            return cls(**values)
        except ParameterError as exc:
            raise ParameterError(exc.field, exc.value, f"{exc.rule} (in {source})") from None

    @classmethod
    def from_toml(cls, path: str | Path) -> Parameters:
        """Load from a TOML file written by :meth:`to_toml` (or by hand).

        Raises
        ------
        InputError
            If the file is missing, is not valid TOML, or has unknown/missing keys.
        ParameterError
            If a value breaks a validation rule.
        """
        path = Path(path)
        from .rig import Rig  # the rig layer builds on this one

        params = cls.from_dict(read_toml(path, "parameter file"), source=str(path))
        try:
            Rig.from_parameters(params).check_finite()
        except ParameterError as exc:
            raise ParameterError(exc.field, exc.value, f"{exc.rule} (in {path})") from None
        return params

    def to_toml(self, path: str | Path) -> None:
        """Write as TOML (atomically), with the unit of every value as a comment."""
        atomic_write_text(Path(path), self.to_toml_string())

    def to_toml_string(self) -> str:
        """The TOML text :meth:`to_toml` writes."""
        lines = ["# stickslip parameters (SI units, radians). Table 1 names of the paper.", ""]
        for name, unit, meaning in TABLE_1:
            lines.append(f"{name} = {toml_float(getattr(self, name))}  # [{unit}] {meaning}")
        for name in _LAW_FIELDS:
            law = getattr(self, name)
            if law is not None:
                lines += ["", f"[{name}]"]
                for key, value in law.to_dict().items():
                    lines.append(f"{key} = {toml_value(value)}")
        return "\n".join(lines) + "\n"

    def table(self) -> list[tuple[str, float, str, str]]:
        """Rows ``(name, value, unit, meaning)`` of Table 1 for display."""
        return [(name, getattr(self, name), unit, meaning) for name, unit, meaning in TABLE_1]
