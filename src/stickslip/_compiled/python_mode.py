"""Run a compiled kernel as plain Python with some of its callees replaced.

The integrator reads the input voltage only through ``input_at`` (see
:mod:`stickslip._compiled.hybrid`). For an arbitrary Python callable u(t), which numba cannot
call, :func:`python_version` rebuilds the kernel as an ordinary Python function whose global
``input_at`` is the callable. Only functions that (transitively) reach an overridden name are
rebuilt; everything else stays compiled, so the slow part is the integrator's own loop.

This keeps a single source for the algorithm: the compiled and the Python paths run the same
code, and a test checks that they give the same trajectory.

Python friction laws (:class:`stickslip.friction.CustomFriction`) reach the kernels as the kind
code ``LAW_PYTHON`` with a registry key as their only coefficient; :func:`python_branch_torque`
and :func:`python_static_limits` replace the compiled ``branch_torque`` and ``static_limits``
in the Python copy, look the law up and call it.
"""

from __future__ import annotations

import types
import weakref
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from numba.core.registry import CPUDispatcher
from numpy.typing import NDArray

from .._codes import LAW_PYTHON

#: Python laws known to the Python-mode integrator, by ``id``; held weakly where the law allows
#: it (an id is reused only after its law is gone, and then its entry is gone too)
_PYTHON_LAWS: weakref.WeakValueDictionary[int, Any] = weakref.WeakValueDictionary()
_STRONG_LAWS: dict[int, Any] = {}


def register_python_law(law: Any) -> int:
    """The registry key of a Python friction law (registered on first use)."""
    key = id(law)
    try:
        _PYTHON_LAWS[key] = law
    except TypeError:  # not weakly referenceable (__slots__ without __weakref__)
        _STRONG_LAWS[key] = law
    return key


def _python_law(coef: NDArray[np.float64], off: int) -> Any:
    key = int(coef[off])
    law = _PYTHON_LAWS.get(key)
    return law if law is not None else _STRONG_LAWS[key]


def python_branch_torque(kind: int, coef: NDArray[np.float64], off: int, v: float, side: int
                         ) -> tuple[float, float]:
    """``branch_torque`` for the Python-mode integrator: Python laws by registry, others
    through the compiled kernel."""
    if kind == LAW_PYTHON:
        torque, slope = _python_law(coef, off).branch(float(v), int(side))
        return float(torque), float(slope)
    from .friction import branch_torque

    return branch_torque(kind, coef, off, v, side)


def python_static_limits(kind: int, coef: NDArray[np.float64], off: int
                         ) -> tuple[float, float]:
    """``static_limits`` for the Python-mode integrator."""
    if kind == LAW_PYTHON:
        neg, pos = _python_law(coef, off).static_limits()
        return float(neg), float(pos)
    from .friction import static_limits

    return static_limits(kind, coef, off)


def python_version(kernel: Any, overrides: Mapping[str, Callable[..., Any]]
                   ) -> Callable[..., Any]:
    """A pure-Python copy of ``kernel`` in which the global names in ``overrides`` are replaced.

    Parameters
    ----------
    kernel : numba dispatcher
        A ``@njit`` function.
    overrides : mapping
        Name -> Python callable, applied at every level of the call tree to the globals of
        that name and to every compiled function of that name, whatever it is bound to.
    """
    rebuilt: dict[Any, Callable[..., Any]] = {}

    def replacement(name: str, obj: Any) -> Callable[..., Any] | None:
        # by the global name, or by the compiled function's own name: a hot copy of a
        # function bound under another name (e.g. an inlined friction branch) is overridden too
        if name in overrides:
            return overrides[name]
        if isinstance(obj, CPUDispatcher) and obj.py_func.__name__ in overrides:
            return overrides[obj.py_func.__name__]
        return None

    def reaches_override(func: Any, seen: set[Any]) -> bool:
        py = func.py_func
        if py in seen:
            return False
        seen.add(py)
        for name in py.__code__.co_names:
            obj = py.__globals__.get(name)
            if replacement(name, obj) is not None:
                return True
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
            obj = namespace.get(name)
            override = replacement(name, obj)
            if override is not None:
                namespace[name] = override
                continue
            if isinstance(obj, CPUDispatcher) and reaches_override(obj, set()):
                namespace[name] = rebuild(obj)
        return copy

    return rebuild(kernel)
