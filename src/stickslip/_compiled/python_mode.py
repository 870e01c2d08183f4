"""Run a compiled kernel as plain Python with some of its callees replaced.

The integrator reads the input voltage only through ``input_at`` (see
:mod:`stickslip._compiled.hybrid`). For an arbitrary Python callable u(t), which numba cannot
call, :func:`python_version` rebuilds the kernel as an ordinary Python function whose global
``input_at`` is the callable. Only functions that (transitively) reach an overridden name are
rebuilt; everything else stays compiled, so the slow part is the integrator's own loop.

This keeps a single source for the algorithm: the compiled and the Python paths run the same
code, and a test checks that they give the same trajectory.
"""

from __future__ import annotations

import types
from collections.abc import Callable, Mapping
from typing import Any

from numba.core.registry import CPUDispatcher


def python_version(kernel: Any, overrides: Mapping[str, Callable[..., Any]]
                   ) -> Callable[..., Any]:
    """A pure-Python copy of ``kernel`` in which the global names in ``overrides`` are replaced.

    Parameters
    ----------
    kernel : numba dispatcher
        A ``@njit`` function.
    overrides : mapping
        Global name -> Python callable, applied at every level of the call tree.
    """
    rebuilt: dict[Any, Callable[..., Any]] = {}

    def reaches_override(func: Any, seen: set[Any]) -> bool:
        py = func.py_func
        if py in seen:
            return False
        seen.add(py)
        for name in py.__code__.co_names:
            if name in overrides:
                return True
            obj = py.__globals__.get(name)
            if isinstance(obj, CPUDispatcher) and reaches_override(obj, seen):
                return True
        return False

    def rebuild(func: Any) -> Callable[..., Any]:
        py = func.py_func
        if py in rebuilt:
            return rebuilt[py]
        namespace = dict(py.__globals__)
        copy = types.FunctionType(py.__code__, namespace, py.__name__, py.__defaults__,
                                  py.__closure__)
        rebuilt[py] = copy
        for name in py.__code__.co_names:
            if name in overrides:
                namespace[name] = overrides[name]
                continue
            obj = namespace.get(name)
            if isinstance(obj, CPUDispatcher) and reaches_override(obj, set()):
                namespace[name] = rebuild(obj)
        return copy

    return rebuild(kernel)
