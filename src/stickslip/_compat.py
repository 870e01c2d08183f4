"""Old names kept for one release: they work, and say once what to use instead.

A renamed function keeps its old name through :func:`deprecated_function`; a renamed field of
a frozen options dataclass keeps its old keyword and attribute through :func:`renamed_fields`.
Both emit :class:`DeprecationWarning` naming the new spelling.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])
C = TypeVar("C", bound=type)


def warn_renamed(old: str, new: str) -> None:
    """Emit the deprecation warning of a renamed name (at the caller's caller)."""
    warnings.warn(f"{old} is deprecated; use {new}", DeprecationWarning, stacklevel=3)


def deprecated_function(func: F, old: str) -> F:
    """``func`` under its old name ``old``: the same call, with a deprecation warning."""

    @functools.wraps(func)
    def alias(*args: Any, **kwargs: Any) -> Any:
        warn_renamed(old, func.__name__)
        return func(*args, **kwargs)

    alias.__name__ = old
    alias.__doc__ = f"Deprecated alias of :func:`{func.__name__}`."
    return alias  # type: ignore[return-value]


def renamed_fields(**renames: str) -> Callable[[C], C]:
    """Class decorator for a dataclass whose fields were renamed (``old="new"``).

    The old keyword is accepted by the constructor and the old attribute reads the new field,
    both with a deprecation warning; ``dataclasses.replace`` uses the new names only.
    """

    def decorate(cls: C) -> C:
        init = cls.__init__  # type: ignore[misc]

        @functools.wraps(init)
        def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
            for old, new in renames.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{cls.__name__}() got both {old!r} (deprecated) and "
                                        f"{new!r}")
                    warn_renamed(f"{cls.__name__}({old}=...)", f"{new}=")
                    kwargs[new] = kwargs.pop(old)
            init(self, *args, **kwargs)

        cls.__init__ = __init__  # type: ignore[misc]
        for old, new in renames.items():
            def getter(self: Any, _old: str = old, _new: str = new) -> Any:
                warn_renamed(f"{type(self).__name__}.{_old}", _new)
                return getattr(self, _new)

            setattr(cls, old, property(getter, doc=f"Deprecated alias of ``{new}``."))
        return cls

    return decorate
