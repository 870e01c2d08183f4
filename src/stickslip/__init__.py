"""stickslip: bifurcation analysis of friction-induced stick-slip in flexible rotor systems.

The public API is listed once, in ``__init__.pyi`` (read by type checkers and IDEs); the names
resolve lazily from it on first use, so that ``import stickslip`` stays fast (numba and
matplotlib load only when a simulation runs or a figure is drawn). Every stage exports its
verb, its options and its result.

Units are SI with radians throughout: time [s], angles [rad], angular velocities [rad/s],
torques [N m], inertias [kg m^2/rad], input voltage [V].
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path
from typing import Any

from ._version import __version__ as __version__


def _read_exports() -> dict[str, str]:
    """Exported name -> absolute module, from the ``from .x import N as N`` lines of the
    stub ``__init__.pyi`` beside this file."""
    tree = ast.parse((Path(__file__).with_suffix(".pyi")).read_text(encoding="utf-8"))
    exports: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            for alias in node.names:
                exports[alias.asname or alias.name] = f"{__name__}.{node.module}"
    return exports


_EXPORTS = _read_exports()
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'stickslip' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
