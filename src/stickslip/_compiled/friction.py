"""Compiled evaluation of friction-law branches, dispatched on the law's kind code.

Each law (see :mod:`stickslip.friction`) is a kind code plus a float coefficient array; every
function here is a numba kernel so that the integrator calls it without Python overhead.
Adding a law kind means adding a branch to :func:`branch_torque` and :func:`static_limits`.

Kind 1, Stribeck family: ``coef`` holds two blocks of six numbers, the positive direction
first, then the negative one: ``static, zero, coulomb, v_s, delta, viscous`` (N m, N m, N m,
rad/s, -, N m s/rad). The branch of direction s at velocity v [rad/s] is::

    T(v) = s * (coulomb + (zero - coulomb) * exp(-(|v| / v_s) ** delta)) + viscous * v
"""

from __future__ import annotations

import math

import numpy as np

from . import inlined, kernel

KIND_STRIBECK = 1
_BLOCK = 6


@inlined
def branch_torque(kind, coef, v, side):
    """Torque [N m] and slope [N m s/rad] of the slip branch ``side`` (+1/-1) at v [rad/s].

    The branch is smooth across v = 0 (its continuation to the other sign), as the
    integrator's stages may step slightly past a velocity zero. At v = 0 the slope is the
    one-sided value from the branch's own side.
    """
    if kind == KIND_STRIBECK:
        off = 0 if side > 0 else _BLOCK
        zero = coef[off + 1]
        coulomb = coef[off + 2]
        v_s = coef[off + 3]
        delta = coef[off + 4]
        viscous = coef[off + 5]
        drop = zero - coulomb
        s = 1.0 if side > 0 else -1.0
        if drop == 0.0:
            return s * coulomb + viscous * v, viscous
        x = abs(v) / v_s
        x_delta = x ** delta
        e = math.exp(-x_delta)
        # d|v|/dv is +1 on the branch's own side (and at v = 0), -1 on its continuation
        own = 1.0 if v * s >= 0.0 else -1.0
        if x > 0.0:
            de_dx = -delta * (x_delta / x) * e  # x^(delta-1) without a second pow
        else:
            de_dx = -delta * x ** (delta - 1.0)  # 0, -1 or -inf for delta >, =, < 1
        return s * (coulomb + drop * e) + viscous * v, own * drop * de_dx / v_s + viscous
    return math.nan, math.nan


@inlined
def static_limits(kind, coef):
    """Magnitudes ``(negative, positive)`` [N m] of the static interval [-neg, pos]."""
    if kind == KIND_STRIBECK:
        return coef[_BLOCK], coef[0]
    return math.nan, math.nan


@kernel
def branch_torque_array(kind, coef, v, side):
    """:func:`branch_torque` over an array of velocities; returns (torque, slope) arrays."""
    torque = np.empty(v.shape[0])
    slope = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        torque[i], slope[i] = branch_torque(kind, coef, v[i], side)
    return torque, slope
