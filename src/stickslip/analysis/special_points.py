"""Special points of bifurcation diagrams, in one record shape for every analysis.

JSON form: ``{kind, u, omega_l, label, ...}`` with kind among ``"sticking_threshold"``,
``"hopf"``, ``"fold"``, ``"discontinuous_fold"``, ``"grazing"``, ``"period_doubling"``,
``"neimark_sacker"``; the extra keys depend on the kind (e.g. ``frequency``,
``lyapunov_coefficient`` and ``criticality`` for Hopf points).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

KINDS = ("sticking_threshold", "hopf", "fold", "discontinuous_fold", "grazing",
         "period_doubling", "neimark_sacker")


@dataclass(frozen=True)
class SpecialPoint:
    """A located special point.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    u : float
        Value of the continuation parameter (input voltage [V] unless stated).
    omega_l : float
        Lower-disc velocity at the point [rad/s] (the equilibrium velocity; for cycles the
        quantity plotted in the diagram, e.g. its maximum).
    label : str
        Short label for plots (the paper's letters A-E where they apply).
    stability_change : str
        E.g. ``"stable -> unstable"`` in the direction of increasing u, or ``""``.
    info : dict
        Kind-specific data (plain JSON types).
    """

    kind: str
    u: float
    omega_l: float
    label: str = ""
    stability_change: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown special point kind {self.kind!r}")

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "u": self.u, "omega_l": self.omega_l, "label": self.label,
                "stability_change": self.stability_change, **self.info}
