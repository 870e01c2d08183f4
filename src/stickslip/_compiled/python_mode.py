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


# -- Python callable controllers (a controlled drive's slow path) -------------------------------
#: Python controllers by registry key (held strongly: a rig may be rebuilt from its arrays)
_PYTHON_CONTROLLERS: dict[int, Callable[..., Any]] = {}
#: relative step of the central differences of a Python controller's Jacobians
_CONTROLLER_STEP = 1e-6


def register_python_controller(function: Callable[..., Any]) -> int:
    """The registry key of a Python controller function (registered on first use)."""
    key = id(function)
    _PYTHON_CONTROLLERS[key] = function
    return key


def _controller_parts(y: NDArray[np.float64], u: float, rf: NDArray[np.float64],
                      ri: NDArray[np.int64]) -> tuple[Callable[..., Any], NDArray[np.float64],
                                                      NDArray[np.float64]]:
    """(function, z, m) of the Python controller at state y, input u."""
    from .model import measured_signals

    n = int(ri[0])
    m = int(ri[2 + 2 * n])
    base = 5 * n - 1
    function = _PYTHON_CONTROLLERS[int(rf[base + 3])]
    z = np.array(y[2 * n - 1:2 * n - 1 + m], dtype=float)
    signals = np.array(measured_signals.py_func(y, u, rf, ri), dtype=float)
    return function, z, signals


def _evaluate(function: Callable[..., Any], z: NDArray[np.float64], signals: NDArray[np.float64]
              ) -> tuple[NDArray[np.float64], float]:
    """(dz/dt, demand) of the controller, checked (a wrong shape or NaN is an InputError)."""
    from ..errors import InputError

    out = function(z.copy(), signals.copy())
    try:
        dz, demand = out
        dz = np.asarray(dz, dtype=float).reshape(z.shape)
        demand = float(demand)
    except (TypeError, ValueError):
        raise InputError(f"a python controller must return (dz, demand) with dz of "
                         f"{z.size} numbers; it returned {out!r}") from None
    if not (np.all(np.isfinite(dz)) and np.isfinite(demand)):
        raise InputError(f"the python controller returned a non-finite value at z = "
                         f"{z.tolist()}, m = {signals.tolist()}")
    return dz, demand


def _linearised(function: Callable[..., Any], z: NDArray[np.float64],
                signals: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """(A, B, C, D) of the controller at (z, m) by central differences."""
    values = np.concatenate([z, signals])
    m = z.size
    columns_f = []
    columns_g = []
    for i in range(values.size):
        h = _CONTROLLER_STEP * max(1.0, abs(values[i]))
        up, down = values.copy(), values.copy()
        up[i] += h
        down[i] -= h
        f_up, g_up = _evaluate(function, up[:m], up[m:])
        f_dn, g_dn = _evaluate(function, down[:m], down[m:])
        columns_f.append((f_up - f_dn) / (2 * h))
        columns_g.append((g_up - g_dn) / (2 * h))
    jac_f = np.array(columns_f).T.reshape(m, values.size)
    jac_g = np.array(columns_g)
    return jac_f[:, :m], jac_f[:, m:], jac_g[:m], jac_g[m:]


def python_torque_demand(y: NDArray[np.float64], u: float, rf: NDArray[np.float64],
                         ri: NDArray[np.int64]) -> float:
    """``torque_demand`` of a Python controller."""
    function, z, signals = _controller_parts(y, u, rf, ri)
    return _evaluate(function, z, signals)[1]


def python_torque_demand_gradient(y: NDArray[np.float64], u: float, rf: NDArray[np.float64],
                                  ri: NDArray[np.int64], grad: NDArray[np.float64]) -> float:
    """``torque_demand_gradient`` of a Python controller (its Jacobian by differences)."""
    function, z, signals = _controller_parts(y, u, rf, ri)
    _, _, c, d = _linearised(function, z, signals)
    n = int(ri[0])
    m = z.size
    w0 = n - 1
    grad[:2 * n - 1 + m] = 0.0
    grad[2 * n - 1:2 * n - 1 + m] = c
    grad[w0] += d[1]
    if n > 1:
        grad[0] -= d[2] * rf[1 + 2 * n]
        grad[w0 + 1] -= d[2] * rf[3 * n]
        grad[w0] += d[2] * rf[3 * n]
    grad[w0 + int(ri[4 + 2 * n])] += d[3]
    return float(d[0])


def python_controller_rows(y: NDArray[np.float64], modes: NDArray[np.int64],
                           rf: NDArray[np.float64], ri: NDArray[np.int64], u: float,
                           method: int, with_var: bool, dy: NDArray[np.float64]) -> None:
    """``controller_rows`` of a Python controller: dz/dt from the function and, with
    ``with_var``, the sensitivity rows of its local linearisation."""
    from .._codes import CLIP_HIGH, CLIP_LOW, EVENT
    from .model import signal_sensitivities

    function, z, signals = _controller_parts(y, u, rf, ri)
    dz, demand = _evaluate(function, z, signals)
    n = int(ri[0])
    m = z.size
    z0 = 2 * n - 1
    dy[z0:z0 + m] = dz
    if not with_var:
        return
    a, b, c, d = _linearised(function, z, signals)
    nx = 2 * n - 1 + m
    ns = nx + 1
    base = 5 * n - 1
    x = np.asarray(y[ns:ns + nx * (nx + 1)]).reshape(nx, nx + 1)
    dm = np.array([signal_sensitivities.py_func(col, y, rf, ri) for col in range(nx + 1)]).T
    rows = a @ x[z0:z0 + m] + b @ dm
    out = dy[ns:ns + nx * (nx + 1)].reshape(nx, nx + 1)
    out[z0:z0 + m] = rows
    free = (modes[0] not in (CLIP_HIGH, CLIP_LOW) if method == EVENT
            else rf[base] <= demand <= rf[base + 1])
    if free:
        out[n - 1] += (c @ x[z0:z0 + m] + d @ dm) / rf[1]


#: the overrides that run a Python controller (see :meth:`stickslip.model.CompiledModel.dispatch`)
PYTHON_CONTROLLER_OVERRIDES: dict[str, Callable[..., Any]] = {
    "torque_demand": python_torque_demand,
    "torque_demand_gradient": python_torque_demand_gradient,
    "controller_rows": python_controller_rows,
}
