"""Special points of bifurcation diagrams, in one record shape for every analysis.

JSON form: ``{kind, value, omega, parameter, label, ...}`` with kind a
:class:`stickslip.vocabulary.PointKind` (``"sticking_threshold"``, ``"hopf"``, ``"fold"`` of
equilibria, ``"discontinuous_fold"``, ``"grazing"``, ``"fold_cycle"``, ``"period_doubling"``,
``"torus"``); the
keys ``u`` and ``omega_l`` of earlier versions carry the same numbers. The extra keys depend
on the kind (e.g. ``frequency``, ``lyapunov_coefficient`` and ``criticality`` for Hopf
points).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from ..vocabulary import PointKind

#: every kind name (see :class:`stickslip.vocabulary.PointKind`)
KINDS: tuple[str, ...] = tuple(kind.value for kind in PointKind)


@dataclass(frozen=True)
class SpecialPoint:
    """A located special point.

    Attributes
    ----------
    kind : str
        A :class:`~stickslip.vocabulary.PointKind` value.
    value : float
        Value of the continuation parameter ``parameter`` (input voltage [V] for ``"u"``).
    omega : float
        Lower-disc velocity at the point [rad/s] (the equilibrium velocity; for cycles the
        quantity plotted in the diagram, its maximum).
    label : str
        Short label for plots (the paper's letters A-E where they apply).
    stability_change : str
        E.g. ``"stable -> unstable"`` in the direction of increasing value, or ``""``.
    info : dict
        Kind-specific data (plain JSON types).
    parameter : str
        The parameter path ``value`` belongs to (``"u"`` for the input voltage).
    """

    kind: str
    value: float
    omega: float
    label: str = ""
    stability_change: str = ""
    info: dict[str, Any] = field(default_factory=dict)
    parameter: str = "u"

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"unknown special point kind {self.kind!r} (one of "
                             f"{', '.join(KINDS)})")
        object.__setattr__(self, "kind", PointKind(self.kind).value)

    @property
    def u(self) -> float:
        """Deprecated alias of :attr:`value` (the name from when only u was continued)."""
        return self.value

    @property
    def omega_l(self) -> float:
        """Alias of :attr:`omega` (the lower disc's velocity)."""
        return self.omega

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "u": self.value, "omega_l": self.omega, "label": self.label,
                "stability_change": self.stability_change, **self.info,
                "value": self.value, "omega": self.omega, "parameter": self.parameter}
