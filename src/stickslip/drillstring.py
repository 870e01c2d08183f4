"""Drill strings described by their geometry, discretised into rigs.

A :class:`DrillString` is a well as a drilling engineer knows it: sections from the top
(length, outer and inner diameter, shear modulus and density or a named material), a survey
(inclination against measured depth), contact friction against the borehole along the whole
length (a friction factor mu with a Coulomb or Stribeck law per metre), distributed viscous
damping k_t, the bit (off bottom or a bit-rock law with its weight on bit) and the top drive.
Its continuous model is that of Aarsnes & Shor (2018), ``../shared/reference/strings.md``
section 1: torsional waves with contact friction per metre

    F_c(x) = mu sin(inc(x)) rho g A(x) r_o(x)        [N m/m],

set-valued at zero speed, weakening to f_rat F_c while slipping.

:meth:`DrillString.discretise` lumps it into a :class:`~stickslip.rig.Rig` every analysis
takes unchanged: nodes at the ends of elements (section boundaries are nodes), each node
carrying half of each adjacent element's inertia rho J_p h (lumped mass), springs G J_p / h,
damping to ground k_t times the node's string inertia, and on every node a friction element
whose static level is the node's share of F_c, the integral of F_c over the node's half
elements (exact, the survey's inclination being linear between stations), so that the shares
add up to the break-off torque int_0^L F_c. The top node is the top drive itself (its inertia
I_TD plus half the first element) and carries no friction (a controlled drive's top cannot):
its share goes to the node below, as the bottom node's share does to the node above when the
bit carries a bit-rock law. The rig keeps the description (:attr:`Rig.string`), so that
string-level numbers stay parameter paths (``string.mu``, ``string.f_rat``,
``string.omega_s``, ``string.k_t``, ``string.<section>.OD``, ...): setting one rebuilds every
node it feeds.

Numbers in files are SI; text values carry units and are parsed with pint (``"5.5 in"``,
``"8000 ft"``, ``"61 GPa"``, ``"60 rpm"``); inclinations are degrees unless a unit is given.
The closed forms of the paper's section 4 (break-off torque and twist, minimum torque,
period) and the continuous shaft's natural frequencies (a transfer matrix over the sections)
are methods here. See ``docs/strings.md``. Units: SI with radians.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ._io import read_text_file, read_toml, toml_float, toml_value
from .errors import InputError, ParameterError
from .friction import CoulombFriction, FrictionLaw, StribeckFriction, friction_law_from_dict
from .rig import (
    NAME_PATTERN,
    Drive,
    Inertia,
    Rig,
    Spring,
    as_table,
    check_keys,
    drive_from_dict,
    drive_to_dict,
    law_numbers,
)

#: gravity [m/s^2] (strings.md section 2)
GRAVITY = 9.81
#: named materials: shear modulus G [Pa] and density rho [kg/m^3] (steel: the values of
#: :func:`stickslip.control.pipe_impedance`)
MATERIALS: dict[str, tuple[float, float]] = {"steel": (79.3e9, 7850.0)}
#: elements of a string that chooses none
DEFAULT_ELEMENTS = 100
#: contact-friction laws per metre
CONTACT_LAWS: tuple[str, ...] = ("coulomb", "stribeck")
#: the name of the top node (the top drive) and of the bottom node (the bit)
TOP_NODE, BOTTOM_NODE = "top_drive", "bit"
#: the string-level numbers and their SI units (paths ``string.<name>``)
STRING_UNITS: dict[str, str] = {"mu": "-", "f_rat": "-", "omega_s": "rad/s", "k_t": "1/s",
                                "elements": "-", "g": "m/s^2", "element_damping": "-"}
#: default element damping zeta_h: each element's spring damper c = zeta_h Z of its section
DEFAULT_ELEMENT_DAMPING = 0.2
SECTION_UNITS: dict[str, str] = {"OD": "m", "ID": "m", "G": "Pa", "density": "kg/m^3",
                                 "length": "m"}
TOP_DRIVE_UNITS: dict[str, str] = {"J": "kg m^2/rad", "damping": "N m s/rad"}
BIT_UNITS: dict[str, str] = {"weight_on_bit": "N", "radius": "m"}
#: names a section may not take (they are string-level keys of the paths)
RESERVED = frozenset({*STRING_UNITS, "top_drive", "bit", "law", "survey", "friction"})
#: relative tolerance of "the sections add up to the survey's depth"
DEPTH_TOLERANCE = 1e-6

# pint units of the quantities a file may give as text: field -> (unit, what it must be)
_LENGTH = ("m", "a length")
_DIMENSIONS: dict[str, tuple[str, str]] = {
    "length": _LENGTH, "OD": _LENGTH, "ID": _LENGTH, "element_length": _LENGTH,
    "md": _LENGTH, "radius": _LENGTH,
    "G": ("Pa", "a pressure (shear modulus)"), "density": ("kg/m^3", "a density"),
    "inclination": ("deg", "an angle"), "omega_s": ("rad/s", "a speed"),
    "k_t": ("1/s", "a rate (1/s)"), "g": ("m/s^2", "an acceleration"),
    "J": ("kg m^2", "an inertia (kg m^2)"), "J_comp": ("kg m^2", "an inertia (kg m^2)"),
    "damping": ("N m s", "a damping (N m s/rad)"), "K_p": ("N m s", "a gain in N m s/rad"),
    "K_i": ("N m", "a gain in N m/rad"), "impedance": ("N m s", "an impedance (N m s/rad)"),
    "tau_max": ("N m", "a torque"), "tau_min": ("N m", "a torque"),
    "weight_on_bit": ("N", "a force"), "f_t": ("Hz", "a frequency"),
    "T_hp": ("s", "a time"), "T_lp": ("s", "a time"),
    "mu": ("", "a number"), "f_rat": ("", "a number"), "TF": ("", "a number"),
    "element_damping": ("", "a number"),
}
_MIXED_FRACTION = re.compile(r"^\s*[+-]?\d+(\.\d*)?\s+\d+\s*/\s*\d+")
_REGISTRY: Any = None


def _registry() -> Any:
    """pint's unit registry, built once on first use (pint loads only when text is parsed)."""
    global _REGISTRY
    if _REGISTRY is None:
        import pint

        _REGISTRY = pint.UnitRegistry()
    return _REGISTRY


def quantity(value: Any, name: str, where: str) -> float:
    """The SI number of field ``name`` (of ``where``, a file and row): a number as it is
    (SI; an inclination in degrees), text with a unit through pint, converted to the field's
    unit.

    Raises
    ------
    InputError
        One line naming ``where`` and ``name``: not a number, an unknown unit, a unit of the
        wrong kind ("a unit that is not a length"), a mixed fraction (``"5 1/2 in"``, which
        pint would read as 2.5 in).
    """
    unit, what = _DIMENSIONS.get(name, ("", "a number"))
    if isinstance(value, bool):
        raise InputError(f"{where}: {name} = {value!r} must be a number, not a boolean")
    if isinstance(value, (int, float)):
        number = float(value)
        if name == "inclination":
            number = math.radians(number)
    elif isinstance(value, str):
        if _MIXED_FRACTION.match(value):
            raise InputError(f"{where}: {name} = {value!r}: write a mixed fraction as a "
                             "decimal (e.g. \"5.5 in\")")
        import pint

        registry = _registry()
        try:
            parsed = registry.Quantity(value)
        except (pint.errors.PintError, ValueError, TypeError, SyntaxError, AttributeError,
                KeyError) as exc:
            raise InputError(f"{where}: {name} = {value!r} is not a number with a unit "
                             f"({type(exc).__name__}: {' '.join(str(exc).split())})") from None
        if isinstance(parsed, (int, float)) or parsed.unitless:  # text without a unit
            return quantity(float(getattr(parsed, "magnitude", parsed)), name, where)
        target = registry.Quantity(1.0, unit) if unit else registry.Quantity(1.0)
        if name == "inclination":
            target = registry.Quantity(1.0, "rad")
        if parsed.dimensionality != target.dimensionality:
            dim = str(parsed.dimensionality)
            raise InputError(f"{where}: {name} = {value!r} is not {what} (its unit is "
                             f"{'dimensionless' if dim == 'dimensionless' else dim}; "
                             f"expected a unit of {unit or '1'})")
        number = float(parsed.to(target.units).magnitude)
    else:
        raise InputError(f"{where}: {name} = {value!r} must be a number or a number with a "
                         "unit in quotes (e.g. \"5.5 in\")")
    if not math.isfinite(number):
        raise InputError(f"{where}: {name} = {value!r} must be finite")
    return number


def _check(condition: bool, field_name: str, value: Any, rule: str) -> None:
    if not condition:
        raise ParameterError(field_name, value, rule)


def _finite(field_name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(field_name, value, "must be a number")
    number = float(value)
    if not math.isfinite(number):
        raise ParameterError(field_name, value, "must be finite")
    return number


# -- the parts of a string --------------------------------------------------------------------
@dataclass(frozen=True)
class Section:
    """A section of the string (top to bottom), uniform along its length.

    Attributes
    ----------
    name : str
        A letter, then letters, digits and _ (the nodes are ``<name>_<k>``).
    length : float
        [m], > 0.
    OD, ID : float
        Outer and inner diameter [m], 0 <= ID < OD. The contact radius is OD / 2.
    G : float
        Shear modulus [Pa], > 0.
    density : float
        rho [kg/m^3], > 0.
    material : str or None
        The named material G and rho came from (kept for the file).
    elements, element_length : int or float or None
        This section's own refinement (a count, or an element length [m]); None for the
        string's.
    """

    name: str
    length: float
    OD: float
    ID: float
    G: float
    density: float
    material: str | None = None
    elements: int | None = None
    element_length: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not NAME_PATTERN.match(self.name):
            raise ParameterError("section.name", self.name, "must start with a letter and "
                                 "hold only letters, digits and _")
        if self.name in RESERVED:
            raise ParameterError("section.name", self.name, f"is reserved (the string's own "
                                 f"paths: {', '.join(sorted(RESERVED))})")
        where = f"string.{self.name}"
        for name in ("length", "OD", "ID", "G", "density"):
            object.__setattr__(self, name, _finite(f"{where}.{name}", getattr(self, name)))
        _check(self.length > 0, f"{where}.length", self.length, "must be > 0 m")
        _check(self.OD > 0, f"{where}.OD", self.OD, "must be > 0 m")
        _check(0 <= self.ID < self.OD, f"{where}.ID", self.ID,
               f"must be >= 0 and below the outer diameter OD = {self.OD:g} m")
        _check(self.G > 0, f"{where}.G", self.G, "must be > 0 Pa")
        _check(self.density > 0, f"{where}.density", self.density, "must be > 0 kg/m^3")
        if self.elements is not None:
            if isinstance(self.elements, bool) or not isinstance(self.elements, int) or \
                    self.elements < 1:
                raise ParameterError(f"{where}.elements", self.elements,
                                     "must be a whole number >= 1")
        if self.element_length is not None:
            value = _finite(f"{where}.element_length", self.element_length)
            _check(value > 0, f"{where}.element_length", value, "must be > 0 m")
            object.__setattr__(self, "element_length", value)
            _check(self.elements is None, f"{where}.element_length", value,
                   "give elements or element_length, not both")

    @property
    def area(self) -> float:
        """Cross-section A = pi (OD^2 - ID^2) / 4 [m^2]."""
        return math.pi * (self.OD ** 2 - self.ID ** 2) / 4.0

    @property
    def polar_moment(self) -> float:
        """Polar moment of area J_p = pi (OD^4 - ID^4) / 32 [m^4]."""
        return math.pi * (self.OD ** 4 - self.ID ** 4) / 32.0

    @property
    def wave_speed(self) -> float:
        """Torsional wave speed c = sqrt(G / rho) [m/s]."""
        return math.sqrt(self.G / self.density)

    @property
    def impedance(self) -> float:
        """Characteristic torsional impedance Z = J_p sqrt(G rho) [N m s/rad]."""
        return self.polar_moment * math.sqrt(self.G * self.density)

    @property
    def stiffness(self) -> float:
        """Torsional rigidity G J_p [N m^2/rad]."""
        return self.G * self.polar_moment

    @property
    def inertia_per_metre(self) -> float:
        """rho J_p [kg m^2/(rad m)]."""
        return self.density * self.polar_moment

    def contact_level(self, mu: float, g: float) -> float:
        """mu rho g A r_o [N m/m]: the contact friction per metre at 90 degrees."""
        return mu * self.density * g * self.area * self.OD / 2.0


@dataclass(frozen=True)
class Survey:
    """Inclination against measured depth: stations from the surface, linear between them.

    Attributes
    ----------
    md : tuple of float
        Measured depths [m], strictly increasing, the first 0.
    inclination : tuple of float
        Inclinations [rad] in [0, pi].
    """

    md: tuple[float, ...]
    inclination: tuple[float, ...]

    def __post_init__(self) -> None:
        md = tuple(_finite(f"survey.md[{k}]", v) for k, v in enumerate(self.md))
        inc = tuple(_finite(f"survey.inclination[{k}]", v)
                    for k, v in enumerate(self.inclination))
        object.__setattr__(self, "md", md)
        object.__setattr__(self, "inclination", inc)
        _check(len(md) == len(inc), "survey", f"{len(md)} depths, {len(inc)} inclinations",
               "needs one inclination per depth")
        _check(len(md) >= 2, "survey", f"{len(md)} station(s)", "needs at least two stations")
        _check(md[0] == 0.0, "survey.md[0]", md[0], "must be 0 (the survey starts at the "
               "surface)")
        for k in range(1, len(md)):
            _check(md[k] > md[k - 1], f"survey.md[{k}]", md[k],
                   f"must be deeper than the station above ({md[k - 1]:g} m)")
        for k, value in enumerate(inc):
            _check(0.0 <= value <= math.pi, f"survey.inclination[{k}]",
                   f"{math.degrees(value):g} deg", "must lie in [0, 180] degrees")

    @property
    def depth(self) -> float:
        """The deepest station [m]."""
        return self.md[-1]

    def at(self, x: Any) -> Any:
        """Inclination [rad] at measured depths x [m] (linear between stations)."""
        return np.interp(x, self.md, self.inclination)

    def sin_integral(self, a: float, b: float) -> float:
        """int_a^b sin(inc(x)) dx [m], exact (inc linear between stations)."""
        if b <= a:
            return 0.0
        cuts = [a, *[m for m in self.md if a < m < b], b]
        total = 0.0
        for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
            th_lo, th_hi = float(self.at(lo)), float(self.at(hi))
            half = 0.5 * (th_hi - th_lo)
            # int sin over a linear inclination: (hi - lo) sin(mid) sin(half) / half
            factor = 1.0 if half == 0.0 else math.sin(half) / half
            total += (hi - lo) * math.sin(th_lo + half) * factor
        return total


@dataclass(frozen=True)
class ContactFriction:
    """Contact friction per metre: static level F_c(x) (mu, the survey, the section), kinetic
    level f_rat F_c, a Coulomb drop or a Stribeck curve of speed omega_s (exponent 1, no
    viscous term; strings.md section 1).

    Attributes
    ----------
    mu : float
        Friction factor [-], >= 0.
    law : str
        ``coulomb`` or ``stribeck``.
    f_rat : float
        Kinetic over static level, 0 < f_rat <= 1.
    omega_s : float or None
        Stribeck speed [rad/s], > 0 (``stribeck``).
    """

    mu: float
    law: str = "stribeck"
    f_rat: float = 1.0
    omega_s: float | None = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", _finite("string.mu", self.mu))
        object.__setattr__(self, "f_rat", _finite("string.f_rat", self.f_rat))
        _check(self.mu >= 0, "string.mu", self.mu, "must be >= 0")
        _check(0 < self.f_rat <= 1, "string.f_rat", self.f_rat, "must lie in (0, 1]")
        _check(self.law in CONTACT_LAWS, "string.friction.law", self.law,
               f"must be one of {', '.join(CONTACT_LAWS)}")
        if self.law == "stribeck":
            _check(self.omega_s is not None, "string.omega_s", None,
                   "a stribeck law needs its speed omega_s [rad/s]")
            object.__setattr__(self, "omega_s", _finite("string.omega_s", self.omega_s))
            assert self.omega_s is not None
            _check(self.omega_s > 0, "string.omega_s", self.omega_s, "must be > 0 rad/s")
        elif self.omega_s is not None:
            object.__setattr__(self, "omega_s", None)

    def law_for(self, level: float) -> FrictionLaw:
        """The node's law of static level ``level`` [N m]."""
        if self.law == "coulomb":
            return CoulombFriction(static=level, kinetic=self.f_rat * level)
        assert self.omega_s is not None
        return StribeckFriction(T_s=level, T_c=self.f_rat * level, omega_s=self.omega_s,
                                delta=1.0, b=0.0)


@dataclass(frozen=True)
class Bit:
    """The bit: off bottom (``law`` None: the bottom end is free, tau(L) = 0) or on bottom
    with a friction law scaled by its weight on bit [N] and radius [m] (the law's levels are
    then coefficients, e.g. :class:`~stickslip.friction.BitRockFriction`)."""

    law: FrictionLaw | None = None
    weight_on_bit: float | None = None
    radius: float | None = None

    def __post_init__(self) -> None:
        if self.law is None:
            _check(self.weight_on_bit is None and self.radius is None, "string.bit",
                   "a weight on bit", "a bit off bottom has no weight on bit or radius")
            return
        _check(isinstance(self.law, FrictionLaw), "string.bit.friction", self.law,
               "must be a stickslip.friction law")
        for name in ("weight_on_bit", "radius"):
            value = getattr(self, name)
            _check(value is not None, f"string.bit.{name}", None,
                   "a bit on bottom needs its weight on bit [N] and radius [m]")
            value = _finite(f"string.bit.{name}", value)
            _check(value > 0, f"string.bit.{name}", value, "must be > 0")
            object.__setattr__(self, name, value)

    @property
    def on_bottom(self) -> bool:
        return self.law is not None


@dataclass(frozen=True)
class TopDrive:
    """The top drive: its inertia I_TD [kg m^2/rad] (>= 0, the top node adds half the first
    element), its damping to ground [N m s/rad] and the drive (:class:`~stickslip.rig.Drive`,
    typically ``controlled``: a speed controller whose set-point is the rig's input)."""

    drive: Drive
    J: float = 0.0
    damping: float = 0.0

    def __post_init__(self) -> None:
        _check(isinstance(self.drive, Drive), "string.top_drive.drive", self.drive,
               "must be a stickslip.rig.Drive")
        object.__setattr__(self, "J", _finite("string.top_drive.J", self.J))
        object.__setattr__(self, "damping", _finite("string.top_drive.damping", self.damping))
        _check(self.J >= 0, "string.top_drive.J", self.J, "must be >= 0")
        _check(self.damping >= 0, "string.top_drive.damping", self.damping, "must be >= 0")


@dataclass(frozen=True)
class Discretisation:
    """What :meth:`DrillString.discretise` made: node positions, per-section element counts
    and lengths, and each node's share of the contact friction (before and after the top's
    and the bit's shares moved to their neighbours)."""

    x: np.ndarray = field(repr=False)                 # node depths [m], N + 1
    elements: tuple[int, ...]                         # per section
    element_lengths: tuple[float, ...]                # per section [m]
    shares: np.ndarray = field(repr=False)            # static level per node [N m], as placed
    cell_shares: np.ndarray = field(repr=False)       # int of F_c over each node's half elements
    string_inertia: np.ndarray = field(repr=False)    # rho J_p of each node's half elements


# -- the string ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class DrillString:
    """A drill string by its geometry (see the module docstring).

    Attributes
    ----------
    name : str
    sections : tuple of Section
        Top to bottom; their lengths add up to the survey's depth.
    survey : Survey
    friction : ContactFriction
    top_drive : TopDrive
    k_t : float
        Distributed viscous damping rate [1/s], >= 0 (damping to ground k_t rho J_p per metre).
    bit : Bit
    elements : int or None
        Elements of the sections without their own choice, shared by length (default 100).
    element_length : float or None
        Instead of ``elements``: the longest element [m] of those sections.
    g : float
        Gravity [m/s^2].
    element_damping : float
        zeta_h >= 0: every element's spring gets the damper c = zeta_h Z (Z = J_p sqrt(G rho)
        of its section), which damps the chain's shortest waves (at its cut-off frequency
        2 c / h) with a ratio of about zeta_h and mode k with zeta_h omega_k h / (2 c): a
        numerical viscosity that vanishes linearly as the elements are refined (see
        ``docs/strings.md``: without it the lumped string's lattice modes, undamped by k_t,
        are pumped by the nodes' friction and the stick-slip cycle is chaotic).
    description : str
    """

    name: str
    sections: tuple[Section, ...]
    survey: Survey
    friction: ContactFriction
    top_drive: TopDrive
    k_t: float = 0.0
    bit: Bit = Bit()
    elements: int | None = None
    element_length: float | None = None
    g: float = GRAVITY
    element_damping: float = DEFAULT_ELEMENT_DAMPING
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "sections", tuple(self.sections))
        _check(len(self.sections) >= 1, "string.section", "none", "a string needs at least "
               "one section")
        names = [s.name for s in self.sections]
        dup = sorted({n for n in names if names.count(n) > 1})
        _check(not dup, "string.section", ", ".join(dup), "section names must be unique")
        object.__setattr__(self, "k_t", _finite("string.k_t", self.k_t))
        _check(self.k_t >= 0, "string.k_t", self.k_t, "must be >= 0 1/s")
        object.__setattr__(self, "g", _finite("string.g", self.g))
        _check(self.g > 0, "string.g", self.g, "must be > 0 m/s^2")
        object.__setattr__(self, "element_damping", _finite("string.element_damping",
                                                            self.element_damping))
        _check(self.element_damping >= 0, "string.element_damping", self.element_damping,
               "must be >= 0")
        if self.elements is not None:
            given: Any = self.elements
            if isinstance(given, float) and given.is_integer():
                object.__setattr__(self, "elements", int(given))
            _check(isinstance(self.elements, int) and not isinstance(self.elements, bool)
                   and self.elements >= 1, "string.elements", self.elements,
                   "must be a whole number >= 1")
        if self.element_length is not None:
            value = _finite("string.element_length", self.element_length)
            _check(value > 0, "string.element_length", value, "must be > 0 m")
            _check(self.elements is None, "string.element_length", value,
                   "give elements or element_length, not both")
            object.__setattr__(self, "element_length", value)
        total = self.length
        _check(abs(total - self.survey.depth) <= DEPTH_TOLERANCE * max(total, 1.0),
               "string.section", f"{total:.9g} m in all",
               f"the sections must add up to the survey's depth ({self.survey.depth:.9g} m)")
        if self.bit.on_bottom:
            _check(sum(self.section_elements()) >= 2, "string.elements", 1,
                   "a bit on bottom needs at least two elements")

    # -- geometry ----------------------------------------------------------------------------
    @property
    def length(self) -> float:
        """Measured depth L [m] (the sections' lengths added)."""
        return float(sum(s.length for s in self.sections))

    def bounds(self) -> list[tuple[float, float]]:
        """(top, bottom) depth [m] of every section."""
        out, top = [], 0.0
        for s in self.sections:
            out.append((top, top + s.length))
            top += s.length
        out[-1] = (out[-1][0], self.survey.depth)  # the last ends at the survey's depth
        return out

    def section_at(self, x: float) -> Section:
        for s, (_, bottom) in zip(self.sections, self.bounds(), strict=True):
            if x <= bottom:
                return s
        return self.sections[-1]

    def section_elements(self) -> tuple[int, ...]:
        """Elements per section: a section's own choice, else the string's element length,
        else the string's count (default 100) shared over the other sections by length
        (largest remainders, at least one each)."""
        out: list[int | None] = []
        for s in self.sections:
            if s.elements is not None:
                out.append(s.elements)
            elif s.element_length is not None:
                out.append(max(1, math.ceil(s.length / s.element_length - 1e-9)))
            elif self.element_length is not None:
                out.append(max(1, math.ceil(s.length / self.element_length - 1e-9)))
            else:
                out.append(None)
        free = [k for k, n in enumerate(out) if n is None]
        if free:
            total = DEFAULT_ELEMENTS if self.elements is None else self.elements
            total = max(total, len(free))
            lengths = np.array([self.sections[k].length for k in free])
            ideal = total * lengths / lengths.sum()
            counts = np.maximum(1, np.floor(ideal).astype(int))
            while counts.sum() < total:  # largest remainders first
                counts[int(np.argmax(ideal - counts))] += 1
            while counts.sum() > total:
                k = int(np.argmax(np.where(counts > 1, counts - ideal, -np.inf)))
                counts[k] -= 1
            for k, n in zip(free, counts, strict=True):
                out[k] = int(n)
        return tuple(int(n) for n in out if n is not None)

    # -- friction along the string -------------------------------------------------------------
    def friction_density(self, x: Any) -> Any:
        """F_c(x) = mu sin(inc(x)) rho g A r_o [N m/m] at depths x [m] (the section above a
        boundary at the boundary itself)."""
        xs = np.asarray(x, dtype=float)
        levels = np.array([s.contact_level(self.friction.mu, self.g) for s in self.sections])
        bottoms = np.array([b for _, b in self.bounds()])
        k = np.minimum(np.searchsorted(bottoms, xs, side="left"), len(levels) - 1)
        return levels[k] * np.sin(self.survey.at(xs))

    def friction_integral(self, a: float, b: float) -> float:
        """int_a^b F_c dx [N m], exact (split at section boundaries and survey stations)."""
        total = 0.0
        for s, (top, bottom) in zip(self.sections, self.bounds(), strict=True):
            lo, hi = max(a, top), min(b, bottom)
            if hi > lo:
                total += s.contact_level(self.friction.mu, self.g) * \
                    self.survey.sin_integral(lo, hi)
        return total

    def break_off_torque(self) -> float:
        """tau_bar(0) = int_0^L F_c dx [N m]: the largest surface torque the string holds
        before its bottom turns (strings.md section 3)."""
        return self.friction_integral(0.0, self.length)

    def break_off_twist(self) -> float:
        """phi_bar(0) = int_0^L tau_bar(x) / (G J_p(x)) dx [rad]: the top's wind-up before the
        whole string turns (strings.md section 3), tau_bar(x) = int_x^L F_c. Gauss-Legendre
        (20 points) on every piece between section boundaries and survey stations, where the
        integrand is smooth; tau_bar at each piece's bottom exactly."""
        nodes, weights = np.polynomial.legendre.leggauss(20)
        cuts = sorted({0.0, self.length, *[b for _, b in self.bounds()],
                       *[m for m in self.survey.md if 0 < m < self.length]})
        total = 0.0
        for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
            s = self.section_at(0.5 * (lo + hi))
            below = self.friction_integral(hi, self.length)
            # int_lo^hi tau_bar dx = below (hi - lo) + int_lo^hi (y - lo) F_c(y) dy
            y = 0.5 * (hi - lo) * nodes + 0.5 * (hi + lo)
            inner = 0.5 * (hi - lo) * float(np.sum(weights * (y - lo) *
                                                   self.friction_density(y)))
            total += (below * (hi - lo) + inner) / s.stiffness
        return total

    # -- continuous modes ------------------------------------------------------------------------
    def _end_torque(self, omega: float, top: str) -> float:
        """Torque at the bit of the continuous shaft vibrating at omega [rad/s] from the top
        state (theta, T) = (0, 1) (held) or (1, -I_TD omega^2) (free, the top drive's
        inertia), through the sections' transfer matrices."""
        theta, torque = (0.0, 1.0) if top == "held" else (1.0, -self.top_drive.J * omega ** 2)
        for s in self.sections:
            kl = omega * s.length / s.wave_speed
            z = omega * s.impedance  # G J_p kappa
            c, sn = math.cos(kl), math.sin(kl)
            theta, torque = theta * c + torque * sn / z, -z * theta * sn + torque * c
        return torque

    def continuous_frequencies(self, top: str = "held", count: int = 4) -> np.ndarray:
        """The lowest ``count`` natural frequencies [Hz] of the continuous string (top held
        fixed, or free with the top drive's inertia; bit off bottom, free; friction and
        damping left out; the rigid rotation of a free string left out): the roots of the
        torque at the bit (transfer matrices over the sections), bracketed on a grid finer
        than a tenth of the smallest spacing and refined by Brent's method."""
        from scipy.optimize import brentq

        _check(top in ("held", "free"), "top", top, "must be held or free")
        travel = sum(s.length / s.wave_speed for s in self.sections)
        # the roots of a free-free or fixed-free shaft lie at least about pi / (2 travel) apart
        # (the top drive's inertia only lowers the first free ones towards the held ones)
        step = math.pi / travel / 40.0
        out: list[float] = []
        w = step * 1e-3
        f_prev = self._end_torque(w, top)
        while len(out) < count:
            w_next = w + step
            f_next = self._end_torque(w_next, top)
            if f_prev == 0.0:
                out.append(w)
            elif f_prev * f_next < 0:
                out.append(brentq(self._end_torque, w, w_next, args=(top,), xtol=1e-14,
                                  rtol=1e-15))
            w, f_prev = w_next, f_next
        return np.array(out[:count]) / (2.0 * math.pi)

    # -- discretisation --------------------------------------------------------------------------
    @cached_property
    def discretisation(self) -> Discretisation:
        """The nodes, elements and friction shares of :meth:`discretise`."""
        counts = self.section_elements()
        xs = [0.0]
        lengths = []
        for n, (top, bottom) in zip(counts, self.bounds(), strict=True):
            h = (bottom - top) / n
            lengths.append(h)
            xs += [top + h * k for k in range(1, n)] + [bottom]
        x = np.array(xs)
        n_nodes = x.size
        cell = np.zeros(n_nodes)
        inertia = np.zeros(n_nodes)
        e = 0
        for s, n in zip(self.sections, counts, strict=True):
            for _ in range(n):
                a, b = x[e], x[e + 1]
                mid = 0.5 * (a + b)
                cell[e] += self.friction_integral(a, mid)
                cell[e + 1] += self.friction_integral(mid, b)
                half = 0.5 * (b - a) * s.inertia_per_metre
                inertia[e] += half
                inertia[e + 1] += half
                e += 1
        shares = cell.copy()
        shares[1] += shares[0]  # the top drive carries no friction element
        shares[0] = 0.0
        if self.bit.on_bottom:  # the bit's law takes the bottom node
            shares[-2] += shares[-1]
            shares[-1] = 0.0
        return Discretisation(x=x, elements=counts, element_lengths=tuple(lengths),
                              shares=shares, cell_shares=cell, string_inertia=inertia)

    def node_names(self) -> tuple[str, ...]:
        """``top_drive``, ``<section>_<k>`` for the nodes at the bottom of each element, the
        last one ``bit``."""
        names = [TOP_NODE]
        for s, n in zip(self.sections, self.section_elements(), strict=True):
            names += [f"{s.name}_{k}" for k in range(1, n + 1)]
        names[-1] = BOTTOM_NODE
        return tuple(names)

    @cached_property
    def _plain_rig(self) -> Rig:
        d = self.discretisation
        names = self.node_names()
        inertias = []
        for j, name in enumerate(names):
            J = d.string_inertia[j]
            damping = self.k_t * d.string_inertia[j]
            law = None
            normal_force = radius = None
            if j == 0:
                J += self.top_drive.J
                damping += self.top_drive.damping
            elif j == len(names) - 1 and self.bit.on_bottom:
                law = self.bit.law
                normal_force, radius = self.bit.weight_on_bit, self.bit.radius
            elif d.shares[j] > 0.0:
                law = self.friction.law_for(float(d.shares[j]))
            inertias.append(Inertia(name, float(J), damping=float(damping), friction=law,
                                    normal_force=normal_force, radius=radius))
        springs = []
        for s, n, h in zip(self.sections, d.elements, d.element_lengths, strict=True):
            springs += [Spring(s.stiffness / h, self.element_damping * s.impedance)] * n
        drive = self.top_drive.drive
        if drive.controlled and drive.impedance is None:
            drive = dataclasses.replace(drive, impedance=self.sections[0].impedance)
        return Rig(name=self.name, inertias=tuple(inertias), springs=tuple(springs),
                   drive=drive, description=self.description or self.summary_line())

    def discretise(self) -> Rig:
        """The string as a rig (see the module docstring); it carries this description
        (:attr:`Rig.string`), so that the string's numbers are parameter paths of it."""
        return dataclasses.replace(self._plain_rig, string=self)

    def summary_line(self) -> str:
        bit = "bit off bottom" if not self.bit.on_bottom else "bit on bottom"
        return (f"drill string of {len(self.sections)} section(s), {self.length:g} m, "
                f"{sum(self.section_elements())} elements, {bit}; input: "
                f"{self.top_drive.drive.input_unit}")

    # -- paths --------------------------------------------------------------------------------
    def paths(self) -> list[str]:
        """The string-level numbers (``string.<...>``): the friction (``mu``, ``f_rat``,
        ``omega_s`` of a Stribeck law), ``k_t``, ``elements`` (a whole number), ``g``,
        ``element_damping``, every
        section's ``OD``, ``ID``, ``G``, ``density``, the top drive's ``J`` and ``damping``,
        the bit's weight, radius and law coefficients when on bottom."""
        out = ["string.mu", "string.f_rat"]
        if self.friction.law == "stribeck":
            out.append("string.omega_s")
        out += ["string.k_t", "string.elements", "string.g", "string.element_damping"]
        for s in self.sections:
            out += [f"string.{s.name}.{name}" for name in ("OD", "ID", "G", "density")]
        out += ["string.top_drive.J", "string.top_drive.damping"]
        if self.bit.on_bottom:
            assert self.bit.law is not None
            out += ["string.bit.weight_on_bit", "string.bit.radius"]
            out += [f"string.bit.friction.{n}" for n in law_numbers(self.bit.law)]
        return out

    def unit(self, path: str) -> str:
        """SI unit of a string path."""
        parts = path.split(".")
        if len(parts) == 2:
            return STRING_UNITS.get(parts[1], "-")
        if parts[1] == "top_drive":
            return TOP_DRIVE_UNITS.get(parts[2], "-")
        if parts[1] == "bit":
            if parts[2] == "friction":
                from .rig import LAW_UNIT_KINDS

                kind = LAW_UNIT_KINDS.get(parts[-1], "level")
                return {"speed": "rad/s", "slope": "s/rad", "inverse speed": "s/rad",
                        "inverse speed squared": "s^2/rad^2"}.get(kind, "-")
            return BIT_UNITS.get(parts[2], "-")
        return SECTION_UNITS.get(parts[2], "-")

    def has_path(self, path: str) -> bool:
        return path in self.paths()

    def get(self, path: str) -> float:
        """The number at a string path."""
        self._known(path)
        parts = path.split(".")
        if len(parts) == 2:
            name = parts[1]
            if name in ("mu", "f_rat", "omega_s"):
                return float(getattr(self.friction, name))
            if name == "elements":
                return float(sum(self.section_elements()))
            return float(getattr(self, name))
        if parts[1] == "top_drive":
            return float(getattr(self.top_drive, parts[2]))
        if parts[1] == "bit":
            if parts[2] == "friction":
                return float(getattr(self.bit.law, parts[3]))
            return float(getattr(self.bit, parts[2]))
        section = next(s for s in self.sections if s.name == parts[1])
        return float(getattr(section, parts[2]))

    def replace_path(self, path: str, value: float) -> DrillString:
        """A copy with the string-level number at ``path`` set (validated again)."""
        self._known(path)
        parts = path.split(".")
        last = parts[-1]
        change: dict[str, Any] = {last: value}
        if len(parts) == 2:
            if last in ("mu", "f_rat", "omega_s"):
                return dataclasses.replace(self, friction=dataclasses.replace(self.friction,
                                                                              **change))
            if last == "elements":
                if not float(value).is_integer():
                    raise ParameterError(path, value, "must be a whole number >= 1")
                sections = tuple(dataclasses.replace(s, elements=None, element_length=None)
                                 for s in self.sections)
                return dataclasses.replace(self, sections=sections, elements=int(value),
                                           element_length=None)
            return dataclasses.replace(self, **change)
        if parts[1] == "top_drive":
            return dataclasses.replace(self, top_drive=dataclasses.replace(self.top_drive,
                                                                           **change))
        if parts[1] == "bit":
            if parts[2] == "friction":
                law: Any = self.bit.law
                return dataclasses.replace(self, bit=dataclasses.replace(
                    self.bit, law=dataclasses.replace(law, **change)))
            return dataclasses.replace(self, bit=dataclasses.replace(self.bit, **change))
        sections = tuple(dataclasses.replace(s, **change) if s.name == parts[1] else s
                         for s in self.sections)
        return dataclasses.replace(self, sections=sections)

    def with_drive(self, drive: Drive) -> DrillString:
        """A copy with another top-drive drive (e.g. a controller gain set)."""
        return dataclasses.replace(self, top_drive=dataclasses.replace(self.top_drive,
                                                                       drive=drive))

    def _known(self, path: str) -> None:
        if path not in self.paths():
            import difflib

            near = difflib.get_close_matches(path, self.paths(), n=3, cutoff=0.5)
            hint = f"; nearest: {', '.join(near)}" if near else ""
            if path.endswith(".length") and path.count(".") == 2:
                raise InputError(f"{path} is not a parameter path: the sections' lengths must "
                                 "add up to the survey's depth, change both in the file")
            raise InputError(f"unknown string path {path!r}{hint} (stickslip rig show lists "
                             "them)")

    # -- closed forms (strings.md section 3) -------------------------------------------------
    def closed_forms(self, omega_td: float | None = None) -> dict[str, Any]:
        """The paper's estimates (Aarsnes & Shor 2018, section 4; strings.md section 3) at the
        top-drive speed ``omega_td`` [rad/s]: ``break_off_torque`` tau_bar(0) [N m],
        ``twist`` phi_bar(0) [rad], ``t_fp`` the period [s] of the first mode with the top
        held, ``tau_min`` = tau_bar(0) (1 - 2 (1 - f_rat)) and ``delta_tau`` [N m],
        ``delta_phi`` = 2 (1 - f_rat) phi_bar(0) [rad] and, with a speed, ``period`` =
        delta_phi / omega_td + t_fp [s] and ``regime`` (inertia- or stick-dominated)."""
        tau = self.break_off_torque()
        phi = self.break_off_twist()
        f_rat = self.friction.f_rat
        t_fp = 1.0 / float(self.continuous_frequencies("held", 1)[0])
        out: dict[str, Any] = {"break_off_torque": tau, "twist": phi, "t_fp": t_fp,
                               "tau_min": tau * (1.0 - 2.0 * (1.0 - f_rat)),
                               "delta_tau": 2.0 * (1.0 - f_rat) * tau,
                               "delta_phi": 2.0 * (1.0 - f_rat) * phi}
        if omega_td is not None and omega_td > 0:
            stick = out["delta_phi"] / omega_td
            out["period"] = stick + t_fp
            out["regime"] = "inertia-dominated" if stick < t_fp else "stick-dominated"
        return out

    # -- files --------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "string",
                  base: Path | None = None, name: str = "string",
                  description: str = "") -> DrillString:
        """A string from its ``[string]`` table; every error one line naming ``source``, the
        row (section, survey station) and the field. ``base`` is the folder relative file
        names (a survey CSV) are read from."""
        where = f"{source}: [string]"
        data = as_table(data, where)
        check_keys(data, {"section", "survey", "friction", "k_t", "bit", "top_drive", "elements",
                     "element_length", "g", "element_damping"},
              {"section", "survey", "friction", "top_drive"}, where)
        base = Path(".") if base is None else base
        try:
            raw_sections = data["section"]
            if not isinstance(raw_sections, list) or not raw_sections:
                raise InputError(f"{where}: section must be an array of tables "
                                 "([[string.section]], top to bottom)")
            sections = [_section_from_dict(raw, f"{source}: section {k}")
                        for k, raw in enumerate(raw_sections, start=1)]
            survey = _survey_from(data["survey"], source, base)
            total = sum(s.length for s in sections)
            if abs(total - survey.depth) > DEPTH_TOLERANCE * max(total, 1.0):
                lengths = " + ".join(f"{s.length:g}" for s in sections)
                raise InputError(f"{source}: section lengths: the sections add up to "
                                 f"{total:.9g} m ({lengths}) but the survey ends at "
                                 f"{survey.depth:.9g} m: they must describe the same depth")
            friction = _friction_from_dict(data["friction"], f"{source}: [string.friction]")
            top = _top_drive_from_dict(data["top_drive"], f"{source}: [string.top_drive]")
            bit = _bit_from_dict(data.get("bit", {"kind": "off_bottom"}),
                                 f"{source}: [string.bit]")
            elements = data.get("elements")
            if elements is not None and (isinstance(elements, bool)
                                         or not isinstance(elements, int) or elements < 1):
                raise InputError(f"{where}: elements = {elements!r} must be a whole number "
                                 ">= 1")
            length = data.get("element_length")
            if length is not None:
                length = quantity(length, "element_length", where)
            return cls(name=name, sections=tuple(sections), survey=survey, friction=friction,
                       top_drive=top, k_t=quantity(data.get("k_t", 0.0), "k_t", where),
                       bit=bit, elements=elements, element_length=length,
                       g=quantity(data.get("g", GRAVITY), "g", where),
                       element_damping=quantity(data.get("element_damping",
                                                         DEFAULT_ELEMENT_DAMPING),
                                                "element_damping", where),
                       description=description)
        except ParameterError as exc:
            raise ParameterError(exc.field, exc.value, f"{exc.rule} (in {source})") from None

    def to_dict(self) -> dict[str, Any]:
        """The ``[string]`` table (SI numbers; the survey's inclinations in degrees)."""
        out: dict[str, Any] = {}
        if self.elements is not None:
            out["elements"] = self.elements
        if self.element_length is not None:
            out["element_length"] = self.element_length
        out["k_t"] = self.k_t
        out["element_damping"] = self.element_damping
        if self.g != GRAVITY:
            out["g"] = self.g
        sections = []
        for s in self.sections:
            item: dict[str, Any] = {"name": s.name, "length": s.length, "OD": s.OD, "ID": s.ID}
            if s.material is not None and MATERIALS.get(s.material) == (s.G, s.density):
                item["material"] = s.material
            else:
                item.update({"G": s.G, "density": s.density})
            if s.elements is not None:
                item["elements"] = s.elements
            if s.element_length is not None:
                item["element_length"] = s.element_length
            sections.append(item)
        out["section"] = sections
        out["survey"] = {"md": list(self.survey.md),
                         "inclination": [_degrees(v) for v in self.survey.inclination]}
        friction: dict[str, Any] = {"mu": self.friction.mu, "law": self.friction.law,
                                    "f_rat": self.friction.f_rat}
        if self.friction.omega_s is not None:
            friction["omega_s"] = self.friction.omega_s
        out["friction"] = friction
        if self.bit.on_bottom:
            assert self.bit.law is not None
            out["bit"] = {"kind": "on_bottom", "weight_on_bit": self.bit.weight_on_bit,
                          "radius": self.bit.radius, "friction": self.bit.law.to_dict()}
        else:
            out["bit"] = {"kind": "off_bottom"}
        top = {"J": self.top_drive.J, "damping": self.top_drive.damping}
        top.update(drive_to_dict(self.top_drive.drive))
        out["top_drive"] = top
        return out

    def to_toml_lines(self) -> list[str]:
        """The ``[string]`` part of a rig file, with units as comments."""
        d = self.to_dict()
        units = {"elements": "", "element_length": "m", "k_t": "1/s", "g": "m/s^2",
                 "element_damping": "-",
                 "length": "m", "OD": "m", "ID": "m", "G": "Pa", "density": "kg/m^3",
                 "mu": "-", "f_rat": "-", "omega_s": "rad/s", "J": "kg m^2/rad",
                 "damping": "N m s/rad", "weight_on_bit": "N", "radius": "m",
                 "tau_max": "N m", "tau_min": "N m", "impedance": "N m s/rad",
                 "K_p": "N m s/rad", "K_i": "N m/rad", "f_t": "Hz", "J_comp": "kg m^2/rad",
                 "T_hp": "s", "T_lp": "s"}

        def line(key: str, value: Any) -> str:
            if isinstance(value, int) and not isinstance(value, bool):
                text = str(value)
            else:
                text = toml_float(value) if isinstance(value, float) else toml_value(value)
            unit = units.get(key, "")
            return f"{key} = {text}" + (f"  # [{unit}]" if unit else "")

        lines = ["", "[string]  # sections top to bottom, a survey, contact friction, the bit, "
                 "the top drive", "# numbers are SI; text may carry units (\"5.5 in\", "
                 "\"8000 ft\", \"61 GPa\", \"60 rpm\")"]
        for key in ("elements", "element_length", "k_t", "element_damping", "g"):
            if key in d:
                lines.append(line(key, d[key]))
        lines += ["", "[string.survey]  # measured depth [m] -> inclination [deg]",
                  f"md = {toml_value(d['survey']['md'])}",
                  f"inclination = {toml_value(d['survey']['inclination'])}",
                  "", "[string.friction]  # contact friction per metre: "
                  "F_c = mu sin(inc) rho g A OD/2"]
        lines += [line(k, v) for k, v in d["friction"].items()]
        lines += ["", "[string.bit]", f"kind = {toml_value(d['bit']['kind'])}  # off_bottom "
                  "or on_bottom (weight_on_bit, radius, [string.bit.friction])"]
        if self.bit.on_bottom:
            lines += [line("weight_on_bit", d["bit"]["weight_on_bit"]),
                      line("radius", d["bit"]["radius"]), "", "[string.bit.friction]"]
            lines += [f"{k} = {toml_value(v)}" for k, v in d["bit"]["friction"].items()
                      if v is not None]
        lines += ["", "[string.top_drive]  # the top inertia I_TD and its drive"]
        lines += [line(k, v) for k, v in d["top_drive"].items()]
        for item in d["section"]:
            lines += ["", "[[string.section]]"]
            lines += [line(k, v) for k, v in item.items()]
        return lines

    def summary(self) -> str:
        """The string, its discretisation and the break-off closed forms, in lines."""
        d = self.discretisation
        lines = [f"string {self.name!r}: {len(self.sections)} section(s), {self.length:g} m "
                 f"measured depth, survey of {len(self.survey.md)} stations (inclination up "
                 f"to {math.degrees(max(self.survey.inclination)):.4g} deg)"]
        for s, (top, bottom), n, h in zip(self.sections, self.bounds(), d.elements,
                                          d.element_lengths, strict=True):
            lines.append(f"  {s.name:<10} {top:g}-{bottom:g} m: OD {1e3 * s.OD:.5g} mm, ID "
                         f"{1e3 * s.ID:.5g} mm, G {s.G / 1e9:.4g} GPa, rho {s.density:g} "
                         f"kg/m^3; c = {s.wave_speed:.6g} m/s, Z = {s.impedance:.5g} N m s/rad;"
                         f" {n} element(s) of {h:.6g} m")
        f = self.friction
        law = (f"stribeck (f_rat {f.f_rat:g}, omega_s {f.omega_s:g} rad/s)" if f.law ==
               "stribeck" else f"coulomb (f_rat {f.f_rat:g})")
        lines.append(f"  contact friction: mu {f.mu:g}, {law}; distributed damping k_t "
                     f"{self.k_t:g} 1/s; element damping zeta_h {self.element_damping:g}")
        if self.bit.on_bottom:
            assert self.bit.law is not None
            lines.append(f"  bit: on bottom, {self.bit.law.kind} law, weight on bit "
                         f"{self.bit.weight_on_bit:g} N, radius {self.bit.radius:g} m")
        else:
            lines.append("  bit: off bottom (free end)")
        lines.append(f"  top drive: I_TD {self.top_drive.J:g} kg m^2, {self.top_drive.drive.kind}"
                     " drive")
        n_friction = int(np.count_nonzero(d.shares))
        lines.append(f"  discretisation: {d.x.size} inertias (the top drive and "
                     f"{d.x.size - 1} nodes), {d.x.size - 1} springs, {n_friction} contact "
                     "friction elements" + (" and the bit's" if self.bit.on_bottom else ""))
        tau = self.break_off_torque()
        lines.append(f"  break-off torque tau_bar(0) = int F_c = {tau:.6g} N m (the nodes' "
                     f"static levels add up to {float(d.shares.sum()):.6g} N m); twist at "
                     f"break-off phi_bar(0) = {self.break_off_twist():.6g} rad")
        return "\n".join(lines)


def _degrees(angle: float) -> float:
    """An inclination [rad] in degrees for a file, to 12 significant digits (so that 60 deg
    read in as radians is written back as 60)."""
    return float(f"{math.degrees(angle):.12g}")


# -- reading the [string] table ---------------------------------------------------------------
def _section_from_dict(raw: Any, where: str) -> Section:
    item = as_table(raw, where)
    label = f"{where} ({item.get('name', '?')!s})"
    check_keys(item, {"name", "length", "OD", "ID", "G", "density", "material", "elements",
                 "element_length"}, {"name", "length", "OD", "ID"}, label)
    material = item.get("material")
    if material is not None:
        if material not in MATERIALS:
            raise InputError(f"{label}: material = {material!r} is not one of "
                             f"{', '.join(MATERIALS)} (or give G and density)")
        g_default, rho_default = MATERIALS[material]
    elif "G" not in item or "density" not in item:
        raise InputError(f"{label}: give G and density, or a material "
                         f"({', '.join(MATERIALS)})")
    else:
        g_default = rho_default = 0.0
    values = {name: quantity(item[name], name, label) for name in ("length", "OD", "ID")}
    G = quantity(item["G"], "G", label) if "G" in item else g_default
    rho = quantity(item["density"], "density", label) if "density" in item else rho_default
    if not values["ID"] < values["OD"]:
        raise InputError(f"{label}: ID = {values['ID']:g} m must be below OD = "
                         f"{values['OD']:g} m")
    elements = item.get("elements")
    if elements is not None and (isinstance(elements, bool) or not isinstance(elements, int)
                                 or elements < 1):
        raise InputError(f"{label}: elements = {elements!r} must be a whole number >= 1")
    length = item.get("element_length")
    if length is not None:
        length = quantity(length, "element_length", label)
    try:
        return Section(name=item["name"], G=G, density=rho, material=material,
                       elements=elements, element_length=length, **values)
    except ParameterError as exc:
        raise InputError(f"{label}: {exc.field.rsplit('.', 1)[-1]} = {exc.value!r}: "
                         f"{exc.rule}") from None


def _survey_from(raw: Any, source: str, base: Path) -> Survey:
    where = f"{source}: [string.survey]"
    item = as_table(raw, where)
    if "file" in item:
        check_keys(item, {"file"}, {"file"}, where)
        path = Path(str(item["file"]))
        path = path if path.is_absolute() else base / path
        return read_survey_csv(path)
    check_keys(item, {"md", "inclination"}, {"md", "inclination"}, where)
    md, inc = item["md"], item["inclination"]
    for name, values in (("md", md), ("inclination", inc)):
        if not isinstance(values, list):
            raise InputError(f"{where}: {name} must be a list (one entry per station)")
    if len(md) != len(inc):
        raise InputError(f"{where}: md has {len(md)} entries but inclination {len(inc)}")
    return _stations([(f"{where} row {k}", a, b) for k, (a, b) in
                      enumerate(zip(md, inc, strict=True), start=1)])


def _stations(rows: Sequence[tuple[str, Any, Any]]) -> Survey:
    """A survey from (where, md, inclination) rows, every error naming its row."""
    md: list[float] = []
    inc: list[float] = []
    for where, raw_md, raw_inc in rows:
        depth = quantity(raw_md, "md", where)
        angle = quantity(raw_inc, "inclination", where)
        if not md and depth != 0.0:
            raise InputError(f"{where}: md = {depth:g} m: the survey must start at the surface "
                             "(md = 0)")
        if md and not depth > md[-1]:
            raise InputError(f"{where}: md = {depth:g} m is not deeper than the row above "
                             f"({md[-1]:g} m): measured depths must increase")
        if not 0.0 <= angle <= math.pi:
            raise InputError(f"{where}: inclination = {math.degrees(angle):g} deg is outside "
                             "[0, 180] deg")
        md.append(depth)
        inc.append(angle)
    if len(md) < 2:
        where = rows[0][0] if rows else "survey"
        raise InputError(f"{where}: a survey needs at least two stations")
    return Survey(tuple(md), tuple(inc))


_HEADER = re.compile(r"^\s*([A-Za-z_ ]+?)\s*(?:[\[(]\s*([^\])]*)\s*[\])])?\s*$")


def read_survey_csv(path: str | Path) -> Survey:
    """A survey from a CSV file: a header naming the columns ``md`` and ``inclination``
    (others are ignored), each with an optional unit in brackets (``md [ft]``,
    ``inclination [deg]``; defaults m and degrees), then one station per line; ``#`` lines are
    comments. Errors name the file, the line and the field."""
    path = Path(path)
    text = read_text_file(path, "survey file")
    lines = [(k, line) for k, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"survey file {path}: no header and no stations")
    head_no, head = lines[0]
    header = next(csv.reader(io.StringIO(head)))
    columns: dict[str, tuple[int, str | None]] = {}
    for k, cell in enumerate(header):
        m = _HEADER.match(cell)
        if m:
            columns[m.group(1).strip().lower()] = (k, (m.group(2) or "").strip() or None)
    missing = [n for n in ("md", "inclination") if n not in columns]
    if missing:
        raise InputError(f"survey file {path}: line {head_no}: the header must name the "
                         f"columns md and inclination (missing: {', '.join(missing)})")
    rows = []
    for no, line in lines[1:]:
        cells = next(csv.reader(io.StringIO(line)))
        values = []
        for name in ("md", "inclination"):
            k, unit = columns[name]
            where = f"survey file {path}: line {no}"
            if k >= len(cells) or not cells[k].strip():
                raise InputError(f"{where}: {name} is missing")
            cell = cells[k].strip()
            try:
                number: Any = float(cell)
            except ValueError:
                raise InputError(f"{where}: {name} = {cell!r} is not a number") from None
            values.append(number if unit is None else f"{number!r} {unit}")
        rows.append((f"survey file {path}: line {no}", values[0], values[1]))
    return _stations(rows)


def _friction_from_dict(raw: Any, where: str) -> ContactFriction:
    item = as_table(raw, where)
    check_keys(item, {"mu", "law", "f_rat", "omega_s"}, {"mu", "law"}, where)
    law = item["law"]
    if law not in CONTACT_LAWS:
        raise InputError(f"{where}: law = {law!r} must be one of {', '.join(CONTACT_LAWS)}")
    if law == "coulomb" and "omega_s" in item:
        raise InputError(f"{where}: omega_s: a coulomb law has no Stribeck speed")
    omega_s = quantity(item.get("omega_s", 1.0), "omega_s", where) if law == "stribeck" \
        else None
    try:
        return ContactFriction(mu=quantity(item["mu"], "mu", where), law=law,
                               f_rat=quantity(item.get("f_rat", 1.0), "f_rat", where),
                               omega_s=omega_s)
    except ParameterError as exc:
        raise InputError(f"{where}: {exc.field.rsplit('.', 1)[-1]} = {exc.value!r}: "
                         f"{exc.rule}") from None


def _bit_from_dict(raw: Any, where: str) -> Bit:
    item = as_table(raw, where)
    kind = item.get("kind")
    if kind == "off_bottom":
        check_keys(item, {"kind"}, {"kind"}, where)
        return Bit()
    if kind != "on_bottom":
        raise InputError(f"{where}: kind = {kind!r} must be off_bottom or on_bottom")
    check_keys(item, {"kind", "weight_on_bit", "radius", "friction"},
          {"kind", "weight_on_bit", "radius", "friction"}, where)
    law = friction_law_from_dict(as_table(item["friction"], f"{where}.friction"),
                                 source=f"{where}.friction")
    try:
        return Bit(law=law, weight_on_bit=quantity(item["weight_on_bit"], "weight_on_bit",
                                                   where),
                   radius=quantity(item["radius"], "radius", where))
    except ParameterError as exc:
        raise InputError(f"{where}: {exc.field.rsplit('.', 1)[-1]} = {exc.value!r}: "
                         f"{exc.rule}") from None


def _top_drive_from_dict(raw: Any, where: str) -> TopDrive:
    item = dict(as_table(raw, where))
    J = quantity(item.pop("J", 0.0), "J", where)
    damping = quantity(item.pop("damping", 0.0), "damping", where)
    item.setdefault("kind", "controlled")
    for key, value in list(item.items()):
        if isinstance(value, str) and key in _DIMENSIONS:
            item[key] = quantity(value, key, where)
    drive = drive_from_dict(item, where)
    return TopDrive(drive=drive, J=J, damping=damping)


def string_from_rig_data(value: Any, *, source: str, name: str, description: str
                         ) -> DrillString:
    """The string of a rig file's ``string`` key: a ``[string]`` table, or the name of a file
    (relative to the rig file) holding one (as its ``[string]`` table or its top level)."""
    base = Path(source).parent
    if isinstance(value, str):
        path = Path(value)
        path = path if path.is_absolute() else base / path
        data = read_toml(path, "string file")
        table = data.get("string", data) if isinstance(data.get("string"), Mapping) else data
        return DrillString.from_dict(table, source=str(path), base=path.parent, name=name,
                                     description=description)
    return DrillString.from_dict(value, source=source, base=base, name=name,
                                 description=description)


# -- the reference well ---------------------------------------------------------------------
def well_a(elements: int = DEFAULT_ELEMENTS) -> DrillString:
    """The reference well "Well A" of Aarsnes & Shor (2018), strings.md section 2: 2270 m of
    5.769 in x 4.843 in drill pipe (G 61 GPa) over a 230 m bottom-hole assembly written as one
    equivalent section (OD 0.17815 m, ID 0.10919 m, G 67 GPa), rho 7850 kg/m^3; vertical to
    1500 m, building linearly to 60 deg at 2100 m, then tangent; mu 0.5, f_rat 0.5,
    omega_s 1 rad/s; k_t 0.1 1/s; bit off bottom; top drive I_TD 2900 kg m^2 under the
    paper's PI (K_p 38 000 N m s/rad, K_i 100 000 N m/rad). The paper's PI has no torque
    limits; the limits here (+-100 kN m, derived) lie far outside the torques it reaches."""
    from .control.controllers import Controller

    sections = (Section("pipe", 2270.0, 0.146529, 0.123024, 61e9, 7850.0),
                Section("bha", 230.0, 0.17815, 0.10919, 67e9, 7850.0))
    survey = Survey((0.0, 1500.0, 2100.0, 2500.0),
                    (0.0, 0.0, math.radians(60.0), math.radians(60.0)))
    drive = Drive("controlled", controller=Controller("pi", K_p=38000.0, K_i=100000.0),
                  tau_max=WELL_A_TAU_LIMIT, tau_min=-WELL_A_TAU_LIMIT)
    return DrillString(
        name="well-a", sections=sections, survey=survey,
        friction=ContactFriction(mu=0.5, law="stribeck", f_rat=0.5, omega_s=1.0),
        top_drive=TopDrive(drive=drive, J=2900.0), k_t=0.1, elements=elements,
        description="Well A of Aarsnes & Shor (2018): 2500 m, drill pipe and BHA, contact "
                    "friction along the string, bit off bottom, top drive under a PI; input: "
                    "set-point speed [rad/s]")


#: motor-torque limits of Well A's top drive [N m] (derived: the paper's PI is unlimited)
WELL_A_TAU_LIMIT = 100_000.0

__all__ = ["Bit", "ContactFriction", "DrillString", "MATERIALS", "Section", "Survey",
           "TopDrive", "quantity", "read_survey_csv", "well_a"]
