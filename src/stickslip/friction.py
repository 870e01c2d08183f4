"""Set-valued friction laws of one disc.

A friction law gives, for a disc turning at angular velocity v [rad/s],

* for v != 0 the *slip torque* T_f(v) [N m] (signed: it opposes the motion) and its
  slope dT_f/dv [N m s/rad];
* for v = 0 the *static interval* [T_lo, T_hi] (T_lo <= 0 <= T_hi, N m) of torques the
  contact can transmit while the disc sticks.

The laws of the paper (eqs. (2)-(4)) are the upper disc's asymmetric Coulomb + viscous law
and the lower disc's Stribeck law; :class:`CoulombFriction` (static level above the
kinetic one) is the classical law of the spring-block oscillator.

Interface for new laws
----------------------
The simulator and every analysis use a law only through :meth:`FrictionLaw.compiled`, which
returns a law *kind* code and a float coefficient array evaluated by the compiled kernels in
:mod:`stickslip._compiled.friction`. Each slip direction (side +1 for v > 0, -1 for v < 0) is a
smooth *branch* that is also defined slightly across v = 0, so that the integrator's stages may
step past a velocity zero before the event is located. A new law kind adds its evaluation to
that module; the simulator is not touched.

Each law must satisfy: T_hi >= T_f(0+) >= 0 and T_lo <= T_f(0-) <= 0 (a disc released from
stick accelerates away from rest), and T_f(v) v >= 0 (dissipative).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError, ParameterError

#: kind code of the Stribeck family in the compiled kernels (see ``_compiled/friction.py``)
KIND_STRIBECK = 1


@dataclass(frozen=True)
class StribeckBranch:
    """One slip direction of a Stribeck-family law, as magnitudes for ``side * v > 0``.

    The branch torque at velocity v for side s (+1 or -1) is::

        T(v) = s * (coulomb + (zero - coulomb) * exp(-(|v| / v_s) ** delta)) + viscous * v

    Attributes
    ----------
    static : float
        Largest torque magnitude transmitted in stick in this direction [N m].
    zero : float
        Slip torque magnitude at v -> 0 on this side [N m], <= static.
    coulomb : float
        Slip torque magnitude the Stribeck part tends to at high speed [N m].
    v_s : float
        Stribeck velocity [rad/s] (irrelevant when zero == coulomb).
    delta : float
        Stribeck shape exponent [-].
    viscous : float
        Viscous coefficient on this side [N m s/rad], >= 0.
    """

    static: float
    zero: float
    coulomb: float
    v_s: float
    delta: float
    viscous: float

    def as_array(self) -> list[float]:
        return [self.static, self.zero, self.coulomb, self.v_s, self.delta, self.viscous]


class FrictionLaw(ABC):
    """A set-valued friction law (see the module docstring for the contract)."""

    #: name of the law in TOML parameter files (``kind = "..."``)
    kind: ClassVar[str]

    @abstractmethod
    def compiled(self) -> tuple[int, NDArray[np.float64]]:
        """Kind code and coefficient array for the compiled kernels."""

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """The law as a TOML-ready dict with a ``kind`` key."""

    def static_interval(self) -> tuple[float, float]:
        """Torques ``(T_lo, T_hi)`` [N m] transmittable while the disc sticks; T_lo <= 0 <= T_hi."""
        from ._compiled.friction import static_limits

        kind, coef = self.compiled()
        neg, pos = static_limits(kind, coef)
        return -float(neg), float(pos)

    def branch_torque(self, v: ArrayLike, side: int) -> NDArray[np.float64]:
        """Torque [N m] of the slip branch of direction ``side`` (+1/-1) at velocities ``v``.

        The branch is smooth and defined slightly across v = 0 (its continuation).
        """
        from ._compiled.friction import branch_torque_array

        kind, coef = self.compiled()
        if side not in (1, -1):
            raise InputError(f"side must be +1 or -1, not {side!r}")
        torque, _ = branch_torque_array(kind, coef, np.asarray(v, dtype=float).ravel(), side)
        return torque.reshape(np.shape(v))

    def slip_torque(self, v: ArrayLike) -> NDArray[np.float64]:
        """Slip torque T_f(v) [N m] for v != 0 (NaN at v == 0, where the law is set-valued)."""
        return self._by_sign(v, 0)

    def slope(self, v: ArrayLike) -> NDArray[np.float64]:
        """dT_f/dv [N m s/rad] for v != 0 (NaN at v == 0)."""
        return self._by_sign(v, 1)

    def higher_derivatives(self, v: float) -> tuple[float, float]:
        """Second and third derivatives of T_f at v != 0 [N m s^2/rad^2, N m s^3/rad^3].

        Richardson-extrapolated central differences of the analytic slope (error of order
        h^4 with h = 1e-3 max(|v|, 1e-3)); used by the normal-form (Lyapunov) coefficients.
        Laws with closed-form derivatives may override this.
        """
        v = float(v)
        if v == 0.0:
            raise InputError("friction derivatives are defined for v != 0 only")
        side = 1 if v > 0 else -1
        h = 1e-3 * max(abs(v), 1e-3)
        h = min(h, 0.5 * abs(v))  # stay on the branch of v

        def slope_at(w: float) -> float:
            from ._compiled.friction import branch_torque_array

            kind, coef = self.compiled()
            return float(branch_torque_array(kind, coef, np.array([w]), side)[1][0])

        def central(step: float) -> tuple[float, float]:
            s_plus, s_0, s_minus = slope_at(v + step), slope_at(v), slope_at(v - step)
            return (s_plus - s_minus) / (2 * step), (s_plus - 2 * s_0 + s_minus) / step ** 2

        d2_h, d3_h = central(h)
        d2_h2, d3_h2 = central(h / 2)
        return (4 * d2_h2 - d2_h) / 3, (4 * d3_h2 - d3_h) / 3

    def kinetic_limits(self) -> tuple[float, float]:
        """Slip torques at v -> 0- and v -> 0+ [N m]."""
        return float(self.branch_torque(0.0, -1)), float(self.branch_torque(0.0, 1))

    def _by_sign(self, v: ArrayLike, which: int) -> NDArray[np.float64]:
        from ._compiled.friction import branch_torque_array

        kind, coef = self.compiled()
        v_arr = np.asarray(v, dtype=float)
        flat = v_arr.ravel()
        pos = branch_torque_array(kind, coef, flat, 1)[which]
        neg = branch_torque_array(kind, coef, flat, -1)[which]
        out = np.where(flat > 0, pos, np.where(flat < 0, neg, np.nan))
        return out.reshape(v_arr.shape)


class _StribeckFamily(FrictionLaw):
    """Laws made of one :class:`StribeckBranch` per slip direction."""

    @abstractmethod
    def branches(self) -> tuple[StribeckBranch, StribeckBranch]:
        """``(positive, negative)`` branches."""

    def compiled(self) -> tuple[int, NDArray[np.float64]]:
        pos, neg = self.branches()
        return KIND_STRIBECK, np.array(pos.as_array() + neg.as_array(), dtype=np.float64)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, **asdict(self)}  # type: ignore[call-overload]

    def _validate(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
                    value):
                raise ParameterError(f"{self.kind}.{f.name}", value, "must be a finite number")
            object.__setattr__(self, f.name, float(value))
        for side, branch in zip(("positive", "negative"), self.branches(), strict=True):
            where = f"{self.kind} ({side} direction)"
            if branch.zero < 0 or branch.coulomb < 0:
                raise ParameterError(where, branch.as_array(),
                                     "slip torque levels must be >= 0 (dissipative)")
            if branch.static < branch.zero:
                raise ParameterError(where, branch.as_array(),
                                     "static level must be >= the slip torque at zero velocity")
            if branch.viscous < 0:
                raise ParameterError(where, branch.as_array(),
                                     "viscous coefficient must be >= 0 (dissipative)")
            if not (branch.v_s > 0 and branch.delta > 0):
                raise ParameterError(where, branch.as_array(),
                                     "Stribeck velocity and exponent must be > 0")


@dataclass(frozen=True)
class StribeckFriction(_StribeckFamily):
    """The paper's lower-disc law (4): Stribeck curve with viscous friction, symmetric.

    T_cl(v) = T_c + (T_s - T_c) exp(-|v/omega_s|^delta) + b |v|, T_f = T_cl(v) sgn(v),
    T_f(0) in [-T_s, T_s].

    Attributes
    ----------
    T_s : float
        Static friction level [N m].
    T_c : float
        Coulomb level [N m], 0 <= T_c <= T_s.
    omega_s : float
        Stribeck velocity [rad/s], > 0.
    delta : float
        Shape exponent [-], > 0.
    b : float
        Viscous coefficient [N m s/rad], >= 0.
    """

    kind: ClassVar[str] = "stribeck"
    T_s: float
    T_c: float
    omega_s: float
    delta: float
    b: float

    def __post_init__(self) -> None:
        self._validate()

    def branches(self) -> tuple[StribeckBranch, StribeckBranch]:
        branch = StribeckBranch(self.T_s, self.T_s, self.T_c, self.omega_s, self.delta, self.b)
        return branch, branch


@dataclass(frozen=True)
class AsymmetricCoulombViscousFriction(_StribeckFamily):
    """The paper's upper-disc law (3): asymmetric static + viscous friction.

    T_cu(v) = T_s + dT_s sgn(v) + b |v| + db v, T_f = T_cu(v) sgn(v),
    T_f(0) in [-(T_s - dT_s), T_s + dT_s].

    Attributes
    ----------
    T_s : float
        Mean static level [N m], > |dT_s|.
    dT_s : float
        Asymmetry of the static level [N m].
    b : float
        Mean viscous coefficient [N m s/rad], >= |db|.
    db : float
        Asymmetry of the viscous coefficient [N m s/rad].
    """

    kind: ClassVar[str] = "asymmetric_coulomb_viscous"
    T_s: float
    dT_s: float
    b: float
    db: float

    def __post_init__(self) -> None:
        self._validate()

    def branches(self) -> tuple[StribeckBranch, StribeckBranch]:
        up = self.T_s + self.dT_s
        down = self.T_s - self.dT_s
        return (StribeckBranch(up, up, up, 1.0, 1.0, self.b + self.db),
                StribeckBranch(down, down, down, 1.0, 1.0, self.b - self.db))


@dataclass(frozen=True)
class CoulombFriction(_StribeckFamily):
    """Coulomb friction with a static level above the kinetic one, plus viscous friction.

    T_f(v) = T_k sgn(v) + b v for v != 0, T_f(0) in [-T_s, T_s], T_s >= T_k.

    Attributes
    ----------
    static : float
        Static level T_s [N m].
    kinetic : float
        Kinetic level T_k [N m], <= static.
    viscous : float
        Viscous coefficient b [N m s/rad], >= 0.
    """

    kind: ClassVar[str] = "coulomb"
    static: float
    kinetic: float
    viscous: float = 0.0

    def __post_init__(self) -> None:
        self._validate()

    def branches(self) -> tuple[StribeckBranch, StribeckBranch]:
        branch = StribeckBranch(self.static, self.kinetic, self.kinetic, 1.0, 1.0, self.viscous)
        return branch, branch


_LAWS: dict[str, type[FrictionLaw]] = {
    cls.kind: cls for cls in (StribeckFriction, AsymmetricCoulombViscousFriction, CoulombFriction)
}


def friction_law_from_dict(data: Mapping[str, Any], *, source: str = "friction law") -> FrictionLaw:
    """Build a law from its dict (as written by ``to_dict``), e.g. a TOML table.

    Raises
    ------
    InputError
        For an unknown ``kind`` or unknown/missing keys.
    """
    kind = data.get("kind")
    if kind not in _LAWS:
        raise InputError(f"{source}: unknown friction law kind {kind!r}; "
                         f"known: {', '.join(sorted(_LAWS))}")
    cls = _LAWS[kind]
    names = [f.name for f in fields(cls)]  # type: ignore[arg-type]
    extra = sorted(set(data) - set(names) - {"kind"})
    if extra:
        raise InputError(f"{source}: unknown key(s) {', '.join(extra)} for kind {kind!r}; "
                         f"expected {', '.join(names)}")
    try:
        return cls(**{k: v for k, v in data.items() if k != "kind"})
    except TypeError as exc:
        raise InputError(f"{source}: {exc}") from None
