"""Set-valued friction laws of one disc.

A friction law gives, for a disc turning at angular velocity v [rad/s],

* for v != 0 the *slip torque* T_f(v) [N m] (signed: it opposes the motion) and its
  slope dT_f/dv [N m s/rad];
* for v = 0 the *static interval* [T_lo, T_hi] (T_lo <= 0 <= T_hi, N m) of torques the
  contact can transmit while the disc sticks.

Laws provided
-------------
* :class:`StribeckFriction`: the paper's lower-disc law (4); :class:`AsymmetricCoulombViscous`
  ``Friction``: the paper's upper-disc law (3); :class:`CoulombFriction`: static above kinetic.
* :class:`BreakawayStribeckFriction`: the Stribeck law with a static level above the slip
  curve's limit at 0+ (a breakaway excess).
* :class:`ExtendedStribeckFriction`: the Stribeck law with an adjustable low-velocity part
  (positive or negative damping near zero speed at the same static level) and a viscous knee
  (more or less viscous friction beyond a speed, the curve below unchanged): the families of
  the paper's section 4.2 in closed form.
* :class:`TabulatedFriction`: a measured steady-state friction curve, interpolated with a
  shape-preserving (monotone, PCHIP) cubic, with its own static level.
* :class:`BitRockFriction`: the bit-rock law of field models, a [tanh(b1 v) + b2 v/(1 + b3 v^2)],
  with a static level.
* :class:`CustomFriction`: user-defined laws in Python (subclass it; see its docstring).

Contract for every law: T_hi >= T_f(0+) >= 0 and T_lo <= T_f(0-) <= 0 (a disc released from
stick accelerates away from rest), and T_f(v) v >= 0 (dissipative).

How laws reach the compiled code
--------------------------------
The simulator and every analysis use a law through :meth:`FrictionLaw.compiled`, a kind code
and a coefficient array evaluated by :mod:`stickslip._compiled.friction`. Each slip direction
(side +1 for v > 0, -1 for v < 0) is a smooth *branch* also defined slightly across v = 0, so
that the integrator's stages may step past a velocity zero before the event is located.
:class:`CustomFriction` laws have no compiled form: the integrator then runs the same algorithm
as Python (:mod:`stickslip._compiled.python_mode`), exactly but more slowly; convert them with
:meth:`FrictionLaw.tabulated` for speed.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._codes import LAW_BIT_ROCK, LAW_PYTHON, LAW_STRIBECK, LAW_TABULATED
from ._validate import check_fields, finite_parameter, short_repr
from .errors import InputError, ParameterError

#: kind codes of the compiled kernels (defined once in ``stickslip._codes``; layouts in
#: ``_compiled/friction.py``)
KIND_STRIBECK = LAW_STRIBECK
KIND_TABULATED = LAW_TABULATED
KIND_BIT_ROCK = LAW_BIT_ROCK
KIND_PYTHON = LAW_PYTHON


@dataclass(frozen=True)
class StribeckBranch:
    """One slip direction of a Stribeck-family law, as magnitudes in x = side * v > 0::

        M(x) = coulomb + (zero - coulomb) exp(-(x / v_s)^delta) + viscous x
               + low_slope x exp(-(x / low_velocity)^2) + knee_slope h(x - knee_omega)

    with h a C2 ramp of width knee_width (0 below, slope 1 beyond the width).

    Attributes
    ----------
    static : float
        Largest torque magnitude transmitted in stick in this direction [N m].
    zero : float
        Slip torque magnitude at v -> 0 on this side [N m], <= static.
    coulomb : float
        Level the Stribeck part tends to at high speed [N m].
    v_s, delta : float
        Stribeck velocity [rad/s] and shape exponent [-].
    viscous : float
        Viscous coefficient [N m s/rad].
    low_slope, low_velocity : float
        Extra damping at very low speed [N m s/rad] and its velocity scale [rad/s].
    knee_slope, knee_omega, knee_width : float
        Extra viscous slope [N m s/rad] beyond knee_omega [rad/s], ramped in over knee_width.
    """

    static: float
    zero: float
    coulomb: float
    v_s: float
    delta: float
    viscous: float
    low_slope: float = 0.0
    low_velocity: float = 1.0
    knee_slope: float = 0.0
    knee_omega: float = 0.0
    knee_width: float = 1.0

    def as_array(self) -> list[float]:
        return [self.static, self.zero, self.coulomb, self.v_s, self.delta, self.viscous,
                self.low_slope, self.low_velocity, self.knee_slope, self.knee_omega,
                self.knee_width]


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

    # -- evaluation (compiled kinds; CustomFriction overrides) ------------------------------
    def branch_arrays(self, v: NDArray[np.float64], side: int
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Torque [N m] and slope [N m s/rad] of branch ``side`` at the velocities v (1-D)."""
        from ._compiled.friction import branch_torque_array

        kind, coef = self.compiled()
        return branch_torque_array(kind, coef, np.ascontiguousarray(v, dtype=float), side)

    def static_interval(self) -> tuple[float, float]:
        """Torques ``(T_lo, T_hi)`` [N m] transmittable while the disc sticks; T_lo <= 0 <= T_hi."""
        from ._compiled.friction import static_limits_of

        kind, coef = self.compiled()
        neg, pos = static_limits_of(kind, coef)
        return -float(neg), float(pos)

    # -- derived quantities -----------------------------------------------------------------
    def branch_torque(self, v: ArrayLike, side: int) -> NDArray[np.float64]:
        """Torque [N m] of the slip branch of direction ``side`` (+1/-1) at velocities ``v``.

        The branch is smooth and defined slightly across v = 0 (its continuation).
        """
        if side not in (1, -1):
            raise InputError(f"side must be +1 or -1, not {side!r}")
        v_arr = np.asarray(v, dtype=float)
        torque, _ = self.branch_arrays(v_arr.ravel(), side)
        return torque.reshape(v_arr.shape)

    def slip_torque(self, v: ArrayLike) -> NDArray[np.float64]:
        """Slip torque T_f(v) [N m] for v != 0 (NaN at v == 0, where the law is set-valued)."""
        return self._by_sign(v, 0)

    def slope(self, v: ArrayLike) -> NDArray[np.float64]:
        """dT_f/dv [N m s/rad] for v != 0 (NaN at v == 0)."""
        return self._by_sign(v, 1)

    def kinetic_limits(self) -> tuple[float, float]:
        """Slip torques at v -> 0- and v -> 0+ [N m]."""
        return float(self.branch_torque(0.0, -1)), float(self.branch_torque(0.0, 1))

    def higher_derivatives(self, v: float) -> tuple[float, float]:
        """Second and third derivatives of T_f at v != 0 [N m s^2/rad^2, N m s^3/rad^3].

        Richardson-extrapolated central differences of the analytic slope (error of order
        h^4 with h = 1e-3 max(|v|, 1e-3)); used by the normal-form (Lyapunov) coefficients.
        """
        v = float(v)
        if v == 0.0:
            raise InputError("friction derivatives are defined for v != 0 only")
        side = 1 if v > 0 else -1
        h = min(1e-3 * max(abs(v), 1e-3), 0.5 * abs(v))  # stay on the branch of v

        def central(step: float) -> tuple[float, float]:
            s_plus, s_0, s_minus = self.branch_arrays(np.array([v + step, v, v - step]),
                                                      side)[1]
            return (s_plus - s_minus) / (2 * step), (s_plus - 2 * s_0 + s_minus) / step ** 2

        d2_h, d3_h = central(h)
        d2_h2, d3_h2 = central(h / 2)
        return (4 * d2_h2 - d2_h) / 3, (4 * d3_h2 - d3_h) / 3

    def tabulated(self, omega_max: float = 20.0, n: int = 600) -> TabulatedFriction:
        """This law sampled on ``n`` knots per direction up to ``omega_max`` [rad/s] as a
        :class:`TabulatedFriction` (fast compiled evaluation, C2 spline through the samples):
        a third of the knots spaced
        geometrically below 1 rad/s (the Stribeck and low-velocity features), the rest evenly
        above (the slope near the curve's minimum decides the upper Hopf point)."""
        n_low = max(n // 3, 2)
        low = np.geomspace(1e-4, min(1.0, omega_max), n_low)
        high = np.linspace(min(1.0, omega_max), omega_max, max(n - n_low, 2))
        knots = np.unique(np.concatenate([[0.0], low, high]))
        lo, hi = self.static_interval()
        pos = self.branch_arrays(knots, 1)[0]
        neg = -self.branch_arrays(-knots, -1)[0]
        return TabulatedFriction(tuple(knots), tuple(pos), static=hi,
                                 negative_omega=tuple(knots), negative_torque=tuple(neg),
                                 negative_static=-lo, interpolation="spline")

    def _by_sign(self, v: ArrayLike, which: int) -> NDArray[np.float64]:
        v_arr = np.asarray(v, dtype=float)
        flat = v_arr.ravel()
        pos = self.branch_arrays(flat, 1)[which]
        neg = self.branch_arrays(flat, -1)[which]
        out = np.where(flat > 0, pos, np.where(flat < 0, neg, np.nan))
        return out.reshape(v_arr.shape)


def _finite_fields(law: Any) -> None:
    """Coerce dataclass fields to float and check finiteness and types by their annotations
    (:func:`stickslip._validate.check_fields`; names the field)."""
    check_fields(law, number=finite_parameter, prefix=law.kind)


def _non_negative(law: Any, *names: str) -> None:
    """Friction levels must be >= 0 (checked by name, before the branches are built)."""
    for name in names:
        value = getattr(law, name)
        if value < 0:
            raise ParameterError(f"{law.kind}.{name}", value, "must be >= 0 (a friction level)")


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
        _finite_fields(self)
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
            if not (branch.low_velocity > 0 and branch.knee_width > 0):
                raise ParameterError(where, branch.as_array(),
                                     "low_velocity and knee_width must be > 0")
            if branch.viscous + branch.knee_slope < 0:
                raise ParameterError(where, branch.as_array(), "the viscous slope beyond the "
                                     "knee (viscous + knee_slope) must be >= 0")
            if branch.low_slope < 0:  # the only term that can make the torque change sign
                _check_dissipative(self, side)


def _check_dissipative(law: FrictionLaw, side: str) -> None:
    """M(x) >= 0 on a dense grid up to 1e3 rad/s (the slip torque opposes the motion)."""
    s = 1 if side == "positive" else -1
    x = np.concatenate([np.geomspace(1e-6, 1e3, 2000), [0.0]])
    magnitude = s * law.branch_arrays(s * x, s)[0]
    if np.any(magnitude < -1e-12):
        raise ParameterError(f"{law.kind} ({side} direction)", float(x[np.argmin(magnitude)]),
                             "the slip torque must oppose the motion (it changes sign at "
                             "this speed [rad/s]); reduce the negative low-velocity slope")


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
        _finite_fields(self)
        _non_negative(self, "T_s", "T_c")
        if not self.T_s >= self.T_c:
            raise ParameterError("stribeck.T_s", self.T_s, f"must be >= T_c = {self.T_c!r} "
                                 "(static friction at least the Coulomb level, as T_sl >= "
                                 "T_cl of Table 1)")
        self._validate()

    def branches(self) -> tuple[StribeckBranch, StribeckBranch]:
        branch = StribeckBranch(self.T_s, self.T_s, self.T_c, self.omega_s, self.delta, self.b)
        return branch, branch


@dataclass(frozen=True)
class BreakawayStribeckFriction(_StribeckFamily):
    """The Stribeck law (4) with a static level above the slip curve's limit at 0+.

    T_cl(v) = T_c + (T_s - T_c) exp(-|v/omega_s|^delta) + b |v|, T_f = T_cl(v) sgn(v),
    T_f(0) in [-(T_s + breakaway), T_s + breakaway].

    A stuck contact holds up to T_s + breakaway; once it slips the torque drops at once to
    T_s (the curve at 0+) and follows the curve: the breakaway excess of a contact whose
    static friction exceeds the kinetic one at vanishing speed (as :class:`CoulombFriction`
    with a Stribeck curve). breakaway = 0 is :class:`StribeckFriction`.

    Attributes
    ----------
    T_s, T_c, omega_s, delta, b : float
        As :class:`StribeckFriction` [N m, N m, rad/s, -, N m s/rad]; T_s is the slip curve's
        limit at 0+.
    breakaway : float
        Static level above T_s [N m], >= 0.
    """

    kind: ClassVar[str] = "breakaway_stribeck"
    T_s: float
    T_c: float
    omega_s: float
    delta: float
    b: float
    breakaway: float = 0.0

    def __post_init__(self) -> None:
        _finite_fields(self)
        _non_negative(self, "T_s", "T_c", "breakaway")
        if not self.T_s >= self.T_c:
            raise ParameterError("breakaway_stribeck.T_s", self.T_s,
                                 f"must be >= T_c = {self.T_c!r}")
        self._validate()

    def branches(self) -> tuple[StribeckBranch, StribeckBranch]:
        branch = StribeckBranch(self.T_s + self.breakaway, self.T_s, self.T_c, self.omega_s,
                                self.delta, self.b)
        return branch, branch


@dataclass(frozen=True)
class ExtendedStribeckFriction(_StribeckFamily):
    """The Stribeck law (4) with an adjustable low-velocity part and a viscous knee.

    T_cl(x) = T_c + (T_s - T_c) exp(-(x/omega_s)^delta) + b x
              + low_slope x exp(-(x/low_velocity)^2) + knee_slope h(x - knee_omega)

    for x = |v|, symmetric. ``low_slope`` > 0 adds positive damping at very low speed, < 0
    negative damping, without changing the static level T_s or the curve well above
    ``low_velocity``; ``knee_slope`` changes the viscous slope beyond ``knee_omega`` only (h is
    a C2 ramp of width ``knee_width``; the curve below knee_omega is unchanged).

    Attributes
    ----------
    T_s, T_c, omega_s, delta, b : float
        As :class:`StribeckFriction` [N m, N m, rad/s, -, N m s/rad].
    low_slope : float
        Extra slope at zero speed [N m s/rad].
    low_velocity : float
        Its velocity scale [rad/s], > 0.
    knee_slope : float
        Extra viscous slope beyond the knee [N m s/rad] (b + knee_slope >= 0).
    knee_omega, knee_width : float
        Start [rad/s] and ramp width [rad/s] (> 0) of the knee.
    """

    kind: ClassVar[str] = "extended_stribeck"
    T_s: float
    T_c: float
    omega_s: float
    delta: float
    b: float
    low_slope: float = 0.0
    low_velocity: float = 0.05
    knee_slope: float = 0.0
    knee_omega: float = 0.0
    knee_width: float = 0.5

    def __post_init__(self) -> None:
        self._validate()

    def branches(self) -> tuple[StribeckBranch, StribeckBranch]:
        branch = StribeckBranch(self.T_s, self.T_s, self.T_c, self.omega_s, self.delta, self.b,
                                self.low_slope, self.low_velocity, self.knee_slope,
                                self.knee_omega, self.knee_width)
        return branch, branch

    @classmethod
    def from_stribeck(cls, law: StribeckFriction, **changes: float) -> ExtendedStribeckFriction:
        """The same curve as ``law``, with changes (e.g. ``low_slope=0.05``)."""
        return cls(law.T_s, law.T_c, law.omega_s, law.delta, law.b, **changes)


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
        _finite_fields(self)
        _non_negative(self, "static", "kinetic")
        self._validate()

    def branches(self) -> tuple[StribeckBranch, StribeckBranch]:
        branch = StribeckBranch(self.static, self.kinetic, self.kinetic, 1.0, 1.0, self.viscous)
        return branch, branch


@dataclass(frozen=True)
class BitRockFriction(FrictionLaw):
    """The bit-rock law of field drill-string models, set-valued at zero speed.

    mu(v) = a [tanh(b1 |v|) + b2 |v| / (1 + b3 v^2)] sgn(v) for v != 0, mu(0) in
    [-static, static]: the steady bit-rock friction coefficient of the UFRJ group's lumped
    string models (see ``docs/rigs.md``; torque = W R mu on a friction element with a normal
    force W [N] and radius R [m], or mu itself in N m without them). It vanishes at zero speed;
    ``static`` is the largest coefficient the contact holds without slipping (default: the
    peak of the curve, so that the bit breaks away where the slip curve is highest).

    Attributes
    ----------
    a : float
        Level [-, or N m without scaling], >= 0.
    b1 : float
        Rise rate of the tanh term [s/rad], > 0.
    b2 : float
        Weight of the low-speed hump [s/rad], >= 0.
    b3 : float
        Decay of the hump [s^2/rad^2], >= 0.
    static : float or None
        Static level [same unit as a]; None (default) for the peak of the slip curve.
    """

    kind: ClassVar[str] = "bit_rock"
    a: float
    b1: float
    b2: float
    b3: float
    static: float | None = None

    def __post_init__(self) -> None:
        check_fields(self, number=finite_parameter, prefix=self.kind)
        if self.a < 0 or self.b2 < 0 or self.b3 < 0:
            raise ParameterError(self.kind, (self.a, self.b2, self.b3),
                                 "a, b2 and b3 must be >= 0 (the torque opposes the motion)")
        if not self.b1 > 0:
            raise ParameterError(f"{self.kind}.b1", self.b1, "must be > 0")
        peak = self._peak()
        if self.static is None:
            object.__setattr__(self, "static", peak)
        else:
            static = self.static
            if isinstance(static, bool) or not isinstance(static, (int, float)) or \
                    not math.isfinite(static) or static < 0:
                raise ParameterError(f"{self.kind}.static", static,
                                     "must be a finite number >= 0")
            object.__setattr__(self, "static", float(static))

    def _magnitude(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.a * (np.tanh(self.b1 * x) + self.b2 * x / (1.0 + self.b3 * x * x))

    def _peak(self) -> float:
        """The largest value of the slip curve over x >= 0 (dense grid, then refined)."""
        from scipy.optimize import minimize_scalar

        x = np.concatenate([[0.0], np.geomspace(1e-6, 1e4, 4001)])
        m = self._magnitude(x)
        i = int(np.argmax(m))
        if 0 < i < x.size - 1:
            res = minimize_scalar(lambda v: -float(self._magnitude(np.array([v]))[0]),
                                  bounds=(x[i - 1], x[i + 1]), method="bounded",
                                  options={"xatol": 1e-12})
            return float(max(-res.fun, m[i]))
        return float(m[i])

    def compiled(self) -> tuple[int, NDArray[np.float64]]:
        return KIND_BIT_ROCK, np.array([self.static, self.a, self.b1, self.b2, self.b3],
                                       dtype=np.float64)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "a": self.a, "b1": self.b1, "b2": self.b2, "b3": self.b3,
                "static": self.static}


@dataclass(frozen=True)
class TabulatedFriction(FrictionLaw):
    """A measured steady-state friction curve: torque magnitudes at speeds, interpolated by a
    cubic through the data, linearly extended with the end slope beyond the table.

    ``interpolation="pchip"`` (default): the shape-preserving monotone cubic of Fritsch and
    Carlson (scipy's PCHIP): no overshoot, no extrema the data do not have; it is C1 only, and
    the jumps of its second derivative at every knot make cycle continuation noisy (Newton
    stalls near 1e-7 relative on the nominal rig with 600 knots, measured). ``"spline"``: the
    C2 not-a-knot cubic spline through the same data; smooth enough for continuation to
    converge fully, but it may overshoot between sparse or sharply bending data. Sampled smooth
    laws (:meth:`FrictionLaw.tabulated`) use the spline.

    Attributes
    ----------
    omega : tuple of float
        Speeds [rad/s], starting at 0, strictly increasing (at least 2).
    torque : tuple of float
        Slip torque magnitudes [N m] at those speeds (>= 0); torque[0] is the kinetic level
        at 0+.
    static : float or None
        Static level [N m] (>= torque[0]); default torque[0].
    negative_omega, negative_torque, negative_static : optional
        A different curve for v < 0 (as magnitudes); default: symmetric.
    interpolation : {"pchip", "spline"}
        See above.
    """

    kind: ClassVar[str] = "tabulated"
    omega: tuple[float, ...]
    torque: tuple[float, ...]
    static: float | None = None
    negative_omega: tuple[float, ...] | None = None
    negative_torque: tuple[float, ...] | None = None
    negative_static: float | None = None
    interpolation: str = "pchip"
    _coef: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.interpolation not in ("pchip", "spline"):
            raise ParameterError("tabulated.interpolation", self.interpolation,
                                 "must be 'pchip' or 'spline'")
        for name in ("static", "negative_static"):
            if getattr(self, name) is not None:
                value = finite_parameter(f"tabulated.{name}", getattr(self, name))
                object.__setattr__(self, name, value)
        for name in ("omega", "torque", "negative_omega", "negative_torque"):
            values = getattr(self, name)
            if values is None:
                continue
            if isinstance(values, (str, bytes, Mapping)) or not hasattr(values, "__iter__"):
                raise ParameterError(f"tabulated.{name}", short_repr(values),
                                     "must be a list of numbers")
            object.__setattr__(self, name, tuple(finite_parameter(f"tabulated.{name}[{i}]", v)
                                                 for i, v in enumerate(values)))
        blocks = []
        for name, x, y, s in (("positive", self.omega, self.torque, self.static),
                              ("negative", self.negative_omega or self.omega,
                               self.negative_torque or self.torque,
                               self.negative_static if self.negative_static is not None
                               else self.static)):
            blocks.append(_hermite_block(f"tabulated ({name} direction)", x, y, s,
                                         self.interpolation))
        object.__setattr__(self, "omega", tuple(float(v) for v in self.omega))
        object.__setattr__(self, "torque", tuple(float(v) for v in self.torque))
        object.__setattr__(self, "_coef", np.concatenate(blocks))

    def compiled(self) -> tuple[int, NDArray[np.float64]]:
        return KIND_TABULATED, self._coef

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"kind": self.kind, "omega": list(self.omega),
                               "torque": list(self.torque)}
        if self.static is not None:
            out["static"] = float(self.static)
        if self.negative_omega is not None:
            out["negative_omega"] = list(self.negative_omega)
        if self.negative_torque is not None:
            out["negative_torque"] = list(self.negative_torque)
        if self.negative_static is not None:
            out["negative_static"] = float(self.negative_static)
        out["interpolation"] = self.interpolation
        return out


def _hermite_block(where: str, omega: Any, torque: Any, static: float | None,
                   interpolation: str) -> NDArray[np.float64]:
    """Coefficients of one direction: static level, knots, values and knot slopes."""
    from scipy.interpolate import CubicSpline, PchipInterpolator

    try:
        x = np.asarray(omega, dtype=float)
        y = np.asarray(torque, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(where, omega, "speeds and torques must be numbers") from None
    if x.ndim != 1 or x.shape != y.shape or x.size < 2:
        raise ParameterError(where, (x.shape, y.shape), "need two equal-length 1-D lists of "
                             "at least 2 speeds [rad/s] and torques [N m]")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ParameterError(where, "non-finite entry", "speeds and torques must be finite")
    if x[0] != 0.0 or not np.all(np.diff(x) > 0):
        raise ParameterError(where, x.tolist()[:4], "speeds must start at 0 and increase "
                             "strictly")
    if np.any(y < 0):
        raise ParameterError(where, float(y.min()), "torque magnitudes must be >= 0")
    s = float(y[0]) if static is None else float(static)
    if not (math.isfinite(s) and s >= y[0]):
        raise ParameterError(where, s, f"static level must be >= the torque at 0 ({y[0]!r})")
    if interpolation == "pchip" or x.size < 4:
        d = PchipInterpolator(x, y).derivative()(x)
    else:
        d = CubicSpline(x, y, bc_type="not-a-knot").derivative()(x)
    if d[-1] < 0:
        raise ParameterError(where, float(d[-1]), "the curve must not fall at its last point "
                             "(the extension beyond the table would become non-dissipative)")
    return np.concatenate([[s, float(x.size)], x, y, d])


class CustomFriction(FrictionLaw):
    """Base class for user-defined friction laws written in Python.

    Implement two methods (velocities [rad/s], torques [N m])::

        def branch(self, v: float, side: int) -> tuple[float, float]:
            '''Torque and slope dT/dv of the slip branch of direction ``side`` (+1 for v > 0,
            -1 for v < 0) at v. Must be smooth, defined slightly across v = 0, and give a
            torque of the sign of ``side`` on its own side.'''

        def static_limits(self) -> tuple[float, float]:
            '''Magnitudes (negative, positive) of the static interval [-neg, pos], each at
            least the slip torque magnitude at zero speed on that side.'''

    Every analysis accepts such a law; the integrator then runs as Python (same algorithm,
    slower). For speed, use ``law.tabulated()``. Custom laws cannot be written to TOML.
    """

    kind: ClassVar[str] = "custom"

    @abstractmethod
    def branch(self, v: float, side: int) -> tuple[float, float]:
        """Torque [N m] and slope [N m s/rad] of the branch ``side`` at v [rad/s]."""

    @abstractmethod
    def static_limits(self) -> tuple[float, float]:
        """Magnitudes (negative, positive) [N m] of the static interval."""

    def compiled(self) -> tuple[int, NDArray[np.float64]]:
        from ._compiled.python_mode import register_python_law

        return KIND_PYTHON, np.array([float(register_python_law(self))])

    def to_dict(self) -> dict[str, Any]:
        raise InputError(f"{type(self).__name__} is a Python law and cannot be written to a "
                         "parameter file; write law.tabulated() instead")

    def branch_arrays(self, v: NDArray[np.float64], side: int
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pairs = [self.branch(float(x), side) for x in np.ravel(v)]
        torque = np.array([p[0] for p in pairs], dtype=float)
        slope = np.array([p[1] for p in pairs], dtype=float)
        return torque, slope

    def static_interval(self) -> tuple[float, float]:
        neg, pos = self.static_limits()
        return -float(neg), float(pos)


_LAWS: dict[str, type[FrictionLaw]] = {
    cls.kind: cls for cls in (StribeckFriction, BreakawayStribeckFriction,
                              ExtendedStribeckFriction,
                              AsymmetricCoulombViscousFriction, CoulombFriction,
                              TabulatedFriction, BitRockFriction)
}


#: speeds [rad/s] at which :func:`check_finite` probes a law (both directions)
_PROBE_SPEEDS = np.concatenate([[0.0], np.geomspace(1e-9, 1e4, 40)])


def check_finite(law: FrictionLaw, where: str) -> None:
    """Refuse a law whose torque, slope or static levels are not finite numbers at the speeds
    a rig meets (0 to 1e4 rad/s, both directions): valid coefficients can still overflow
    (a Stribeck exponent of 1e308), and every analysis would then fail deep inside.

    Raises
    ------
    ParameterError
        Naming ``where`` and the first speed at which the law is not finite.
    """
    lo, hi = law.static_interval()
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ParameterError(where, (lo, hi), "gives static levels that are not finite")
    for side in (1, -1):
        with np.errstate(all="ignore"):
            torque, slope = law.branch_arrays(_PROBE_SPEEDS, side)
        bad = ~(np.isfinite(torque) & np.isfinite(slope))
        if np.any(bad):
            omega = float(side * _PROBE_SPEEDS[int(np.argmax(bad))])
            raise ParameterError(where, law.kind, f"gives a friction torque or slope that is "
                                 f"not finite at omega = {omega:g} rad/s (coefficients too "
                                 "extreme for double precision)")


def friction_law_from_dict(data: Mapping[str, Any], *, source: str = "friction law") -> FrictionLaw:
    """Build a law from its dict (as written by ``to_dict``), e.g. a TOML table.

    Raises
    ------
    InputError
        For an unknown ``kind`` or unknown/missing keys.
    """
    if not isinstance(data, Mapping):
        raise InputError(f"{source}: a friction law is a table with a 'kind' and its "
                         f"coefficients, not {type(data).__name__} {short_repr(data)}")
    kind = data.get("kind")
    if not isinstance(kind, str) or kind not in _LAWS:
        raise InputError(f"{source}: unknown friction law kind {short_repr(kind)}; "
                         f"known: {', '.join(sorted(_LAWS))}")
    cls = _LAWS[kind]
    names = [f.name for f in fields(cls) if f.init]  # type: ignore[arg-type]
    extra = sorted(set(data) - set(names) - {"kind"})
    if extra:
        raise InputError(f"{source}: unknown key(s) {', '.join(extra)} for kind {kind!r}; "
                         f"expected {', '.join(names)}")
    missing = [f.name for f in fields(cls) if f.init  # type: ignore[arg-type]
               and f.default is dataclasses.MISSING and f.name not in data]
    if missing:
        raise InputError(f"{source}: missing key(s) {', '.join(missing)} for kind {kind!r}")
    values = {k: (tuple(v) if isinstance(v, list) else v) for k, v in data.items() if k != "kind"}
    try:
        return cls(**values)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc.field}", exc.value, exc.rule) from None
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"{source}: {exc}") from None
