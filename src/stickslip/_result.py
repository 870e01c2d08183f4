"""The interface every result of stickslip offers, defined once.

A result (trajectory, equilibria, branches, diagram, sweep, map, study, fit, record analysis,
experimental diagram, comparison, ...) is an immutable record with five methods of the same
names and meanings everywhere:

``to_dict()``
    Plain JSON types (NaN as ``None``), the content of its JSON file.
``to_json(path)``
    ``to_dict()`` written atomically as indented JSON.
``to_dataframe()``
    The result's main table as a pandas DataFrame.
``summary()``
    A few readable lines (what the CLI prints).
``plot(path=None, ...)``
    A matplotlib Figure, saved to ``path`` when given (keyword-only drawing options may follow,
    e.g. ``diagram=`` to draw over a bifurcation diagram). It only hands off to
    :mod:`stickslip.plots`; plots never compute (``tests/test_package.py`` checks the rule).

:class:`Result` is the protocol; :class:`ResultBase` provides ``to_json`` from ``to_dict`` so
that no result repeats it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from ._io import atomic_write_json

if TYPE_CHECKING:
    import pandas as pd

#: the methods of the result interface, in the order of the module docstring
RESULT_METHODS: tuple[str, ...] = ("to_dict", "to_json", "to_dataframe", "summary", "plot")


@runtime_checkable
class Result(Protocol):
    """What every stickslip result offers (see the module docstring)."""

    def to_dict(self) -> dict[str, Any]: ...

    def to_json(self, path: str | Path) -> None: ...

    def to_dataframe(self) -> pd.DataFrame: ...

    def summary(self) -> str: ...

    def plot(self, path: str | Path | None = None) -> Any: ...


class ResultBase:
    """Mixin: ``to_json`` written once, from the subclass's ``to_dict``."""

    __slots__ = ()

    def to_dict(self) -> dict[str, Any]:  # pragma: no cover - every result overrides it
        raise NotImplementedError

    def to_json(self, path: str | Path) -> None:
        """Write :meth:`to_dict` as indented JSON to ``path`` (atomically; NaN as null)."""
        atomic_write_json(Path(path), self.to_dict())
