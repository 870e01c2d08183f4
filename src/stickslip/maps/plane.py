"""The plane of a stability map: two parameter paths, their ranges, and the fixed input.

A point of the plane is ``(x, y)``, the values of the paths ``x`` and ``y`` (SI units of each
path, e.g. V for the input of the reference set-up, 1 for ``lower.friction.scale``, N for
``bit.normal_force``). When neither path is the input, the input ``u`` is held fixed.
Continuation in the plane measures distance in *scaled* coordinates, in which each range has
length 1, so that a curve is resolved alike along both axes whatever their units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .._validate import finite_number
from ..errors import InputError
from ..paths import ParameterPath
from ..rig import Rig
from ..system import SystemLike, as_rig, axis_label


@dataclass(frozen=True)
class ParameterPlane:
    """Two parameter paths over a rectangle of values (see the module docstring).

    Attributes
    ----------
    system : Rig
    x, y : ParameterPath
        The horizontal and vertical axes.
    x_range, y_range : (float, float)
        Increasing, finite ranges (units of each path).
    u : float or None
        The fixed input when neither axis is the input.
    """

    system: Rig
    x: ParameterPath
    y: ParameterPath
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    u: float | None = None

    @classmethod
    def of(cls, system: SystemLike, x: str, x_range: Any, y: str, y_range: Any,
           u: float | None = None) -> ParameterPlane:
        """A validated plane.

        Raises
        ------
        InputError
            For an unknown path, identical paths, a range that is not finite and
            increasing, or neither path the input without a fixed input ``u``.
        """
        system = as_rig(system)
        px, py = ParameterPath.on(system, x), ParameterPath.on(system, y)
        if px == py or (px.is_input and py.is_input):
            raise InputError(f"the map's x and y paths must differ (both are {x!r})")
        ranges = []
        for name, value in (("x", x_range), ("y", y_range)):
            try:
                lo, hi = (float(v) for v in value)
            except (TypeError, ValueError):
                raise InputError(f"the {name} range must be two numbers, got {value!r}") \
                    from None
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise InputError(f"the {name} range [{lo:g}, {hi:g}] must be finite and "
                                 "increasing (not empty)")
            ranges.append((lo, hi))
        if not (px.is_input or py.is_input):
            if u is None:
                raise InputError(f"a map in {x} and {y} needs a fixed input u (neither axis "
                                 "is the input)")
            u = finite_number("u", u)
        plane = cls(system, px, py, ranges[0], ranges[1], u)
        for corner in ((ranges[0][0], ranges[1][0]), (ranges[0][1], ranges[1][1])):
            plane.at(*corner)  # the system's own rules reject e.g. a negative stiffness
        return plane

    # -- values --------------------------------------------------------------------------
    def at(self, x: float, y: float) -> tuple[Rig, float]:
        """The system and the input at the point (x, y) of the plane."""
        system, u = self.x.set(self.system, self.u, x)
        system, u = self.y.set(system, u, y)
        if u is None:
            raise InputError("the map has no input value (give u)")
        return system, float(u)

    def start_y(self) -> float:
        """Where the seed diagram is computed: the system's own value of y when it lies in
        the y range, else the middle of the range."""
        lo, hi = self.y_range
        try:
            own = self.y.get(self.system, self.u)
        except InputError:
            own = math.nan
        return own if lo <= own <= hi else 0.5 * (lo + hi)

    def line(self, y: float) -> tuple[Rig, str, float | None]:
        """The one-parameter problem in x at fixed y: ``(system, parameter, u)`` as the
        diagrams and cycle branches take them (``u`` None when x is the input)."""
        if self.x.is_input:
            system, _ = self.y.set(self.system, self.u, y)
            return system, "u", None
        system, u = self.y.set(self.system, self.u, y)
        return system, self.x.name, float(u)

    # -- geometry ------------------------------------------------------------------------
    @property
    def widths(self) -> tuple[float, float]:
        return (self.x_range[1] - self.x_range[0], self.y_range[1] - self.y_range[0])

    def scaled(self, x: float, y: float) -> tuple[float, float]:
        """(x, y) in coordinates where the map is the unit square."""
        return ((x - self.x_range[0]) / self.widths[0], (y - self.y_range[0]) / self.widths[1])

    def inside(self, x: float, y: float, margin: float = 0.0) -> bool:
        """True if (x, y) lies in the rectangle widened by ``margin`` (scaled units)."""
        sx, sy = self.scaled(x, y)
        return -margin <= sx <= 1 + margin and -margin <= sy <= 1 + margin

    def axis_label(self, axis: str) -> str:
        """The label of axis ``"x"`` or ``"y"`` (as the diagrams label theirs)."""
        return axis_label(self.system, self.x if axis == "x" else self.y)

    def to_dict(self) -> dict[str, Any]:
        return {"x": self.x.name, "y": self.y.name, "x_range": list(self.x_range),
                "y_range": list(self.y_range), "input": self.u,
                "x_unit": self.x.unit(self.system), "y_unit": self.y.unit(self.system)}
