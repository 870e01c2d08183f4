"""Families of lower-disc friction curves that change one characteristic and keep the others,
as in the paper's section 4.2 (Figures 8a, 9a, 10a). Each is built in closed form with
:class:`~stickslip.friction.ExtendedStribeckFriction` from the nominal Stribeck law:

``low-velocity`` (4.2.1)
    Only the very-low-velocity part changes, the static level stays: the term
    ``low_slope * x * exp(-(x / low_velocity)^2)`` adds positive (low_slope > 0) or negative
    damping near zero speed and vanishes for x >> low_velocity.
``negative-damping`` (4.2.2)
    The depth of the Stribeck drop T_s - T_c (hence the negative damping) changes while the
    static level T_s, the viscous coefficient b and the location of the minimum stay: for each
    new Coulomb level the Stribeck velocity is solved (Brent's method) so that the slope still
    vanishes at the nominal minimum.
``viscous`` (4.2.3)
    The viscous slope beyond the minimum changes, the curve up to the minimum is identical: a
    C2 viscous knee starting exactly at the nominal minimum.

The invariants are checked by :func:`invariant_errors` (and asserted in the tests).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq

from ..errors import InputError
from ..friction import ExtendedStribeckFriction, FrictionLaw, StribeckFriction
from ..params import Parameters
from .characteristics import FrictionCharacteristics, characteristics

STUDIES = ("low-velocity", "negative-damping", "viscous")

#: variant settings: (name, change) per study; change is interpreted by each builder
DEFAULT_VARIANTS: dict[str, tuple[tuple[str, float], ...]] = {
    # extra slope at zero speed [N m s/rad] over 0.1 rad/s
    "low-velocity": (("positive damping at low speed", 0.1),
                     ("negative damping at low speed", -0.02)),
    # factor on the Stribeck drop T_s - T_c
    "negative-damping": (("less negative damping", 0.7), ("more negative damping", 1.2)),
    # viscous slope beyond the minimum relative to the nominal b
    "viscous": (("lower viscous friction", 0.5), ("higher viscous friction", 2.0)),
}


@dataclass(frozen=True)
class StudyMember:
    """One friction curve of a study: a name, the law and the parameters using it."""

    name: str
    law: FrictionLaw
    params: Parameters

    @property
    def characteristics(self) -> FrictionCharacteristics:
        return characteristics(self.law)


def _nominal_law(params: Parameters) -> StribeckFriction:
    law = params.lower_friction()
    if not isinstance(law, StribeckFriction):
        raise InputError("the friction studies vary the paper's Stribeck law of the lower "
                         f"disc; these parameters use {type(law).__name__}")
    return law


def _low_velocity(base: StribeckFriction, low_slope: float) -> ExtendedStribeckFriction:
    return ExtendedStribeckFriction.from_stribeck(base, low_slope=low_slope, low_velocity=0.1)


def _negative_damping(base: StribeckFriction, factor: float) -> ExtendedStribeckFriction:
    w_min = characteristics(base).minimum_omega
    drop = factor * (base.T_s - base.T_c)
    if not 0 < drop <= base.T_s:
        largest = base.T_s / (base.T_s - base.T_c)
        raise InputError(f"a drop factor of {factor:g} gives a Coulomb level outside "
                         f"[0, T_s]; choose a factor in (0, {largest:.3g}]")

    def slope_at_min(omega_s: float) -> float:
        r = w_min / omega_s
        return -drop * base.delta / omega_s * r ** (base.delta - 1) * np.exp(-r ** base.delta) \
            + base.b

    # the slope at w_min as a function of omega_s is negative near the nominal value; bracket
    # the root on the side of the nominal Stribeck velocity that keeps a minimum there
    grid = np.geomspace(base.omega_s / 20, base.omega_s * 20, 2001)
    values = np.array([slope_at_min(w) for w in grid])
    roots = [brentq(slope_at_min, grid[i], grid[i + 1], xtol=1e-14)
             for i in np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))]
    if not roots:
        raise InputError(f"no Stribeck velocity keeps the minimum at {w_min:.4g} rad/s with "
                         f"drop factor {factor:g}")
    omega_s = min(roots, key=lambda w: abs(np.log(w / base.omega_s)))
    return ExtendedStribeckFriction(base.T_s, base.T_s - drop, omega_s, base.delta, base.b)


def _viscous(base: StribeckFriction, factor: float) -> ExtendedStribeckFriction:
    w_min = characteristics(base).minimum_omega
    return ExtendedStribeckFriction.from_stribeck(base, knee_slope=(factor - 1.0) * base.b,
                                                  knee_omega=w_min, knee_width=0.25 * w_min)


_BUILDERS = {"low-velocity": _low_velocity, "negative-damping": _negative_damping,
             "viscous": _viscous}


def study_family(params: Parameters, study: str,
                 variants: tuple[tuple[str, float], ...] | None = None) -> list[StudyMember]:
    """The nominal member and the variants of ``study`` (one of :data:`STUDIES`).

    Raises
    ------
    InputError
        For an unknown study, a lower-disc law that is not the Stribeck law, or a variant
        that cannot be built.
    """
    if study not in STUDIES:
        raise InputError(f"unknown study {study!r}; choose one of {', '.join(STUDIES)}")
    base = _nominal_law(params)
    members = [StudyMember("nominal", base, params)]
    for name, change in variants or DEFAULT_VARIANTS[study]:
        law = _BUILDERS[study](base, change)
        members.append(StudyMember(name, law, params.replace(lower_law=law)))
    return members


def invariant_errors(study: str, members: list[StudyMember]) -> dict[str, float]:
    """Largest deviation of each invariant the study must keep, over its members."""
    nominal = members[0]
    c0 = nominal.characteristics
    out: dict[str, float] = {"static": max(abs(m.characteristics.static - c0.static)
                                           for m in members)}
    if study == "low-velocity":
        # identical away from very low speeds
        x = np.linspace(1.0, 20.0, 2000)
        out["curve above 1 rad/s"] = max(float(np.max(np.abs(
            m.law.branch_arrays(x, 1)[0] - nominal.law.branch_arrays(x, 1)[0])))
            for m in members)
    elif study == "negative-damping":
        out["minimum_omega"] = max(abs(m.characteristics.minimum_omega - c0.minimum_omega)
                                   for m in members)
        out["viscous_slope"] = max(abs(m.characteristics.viscous_slope - c0.viscous_slope)
                                   for m in members)
    else:
        x = np.linspace(0.0, c0.minimum_omega, 2000)
        out["curve up to the minimum"] = max(float(np.max(np.abs(
            m.law.branch_arrays(x, 1)[0] - nominal.law.branch_arrays(x, 1)[0])))
            for m in members)
    return out


def describe(members: list[StudyMember]) -> list[dict[str, Any]]:
    """Name and characteristic numbers of each member (JSON-ready)."""
    return [{"name": m.name, **m.characteristics.to_dict()} for m in members]
