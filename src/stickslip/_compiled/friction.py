"""Compiled evaluation of friction-law branches, dispatched on the law's kind code.

Each law (see :mod:`stickslip.friction`) is a kind code plus a float coefficient array; every
function here is a numba kernel so that the integrator calls it without Python overhead.
Adding a law kind means adding a branch to :func:`branch_torque` and :func:`static_limits`.

A branch of direction s (+1 or -1) is described by its *magnitude curve* M(x) in the own-side
coordinate x = s v (x > 0 on the branch's side, x < 0 its continuation across v = 0):
the torque is T(v) = s M(s v) and the slope dT/dv = M'(s v).

Kind 1, Stribeck family (two blocks of 11 numbers, positive direction first)::

    static, zero, coulomb, v_s, delta, viscous, low_slope, low_velocity,
    knee_slope, knee_omega, knee_width

    M(x) = coulomb + (zero - coulomb) exp(-(|x| / v_s)^delta) + viscous x
           + low_slope x exp(-(x / low_velocity)^2) + knee_slope h(x - knee_omega)

with h the C2 ramp h(y) = 0 (y <= 0), w (z^3 - z^4 / 2) (z = y / w <= 1), y - w / 2 beyond:
the low-velocity term changes the damping near zero speed only (same static level), the knee
adds viscous slope beyond knee_omega only (the curve below is unchanged).

Kind 2, tabulated (monotone cubic Hermite, PCHIP, per direction)::

    static, n, x_0..x_{n-1}, M_0..M_{n-1}, d_0..d_{n-1}   (then the negative block)

with knots x_0 = 0 < x_1 < ..., magnitudes M_i and knot slopes d_i; linear extension with the
end slopes beyond the table (x > x_{n-1}: viscous; x < 0: the continuation).

Kind 3, the bit-rock law of field models (one block, symmetric)::

    static, a, b1, b2, b3

    M(x) = a [tanh(b1 x) + b2 x / (1 + b3 x^2)]

(zero at x = 0; ``static`` bounds the static interval [-static, static]).

Kind 99: a Python law (coefficient 0 is its registry index); evaluated only by the Python-mode
integrator (see :mod:`stickslip._compiled.python_mode`).

Every function takes the law's coefficients as ``(coef, off)``: the block starts at
``coef[off]``, so that the laws of all friction elements of a rig live in one flat array.
"""

from __future__ import annotations

import math

import numpy as np

from .._codes import LAW_BIT_ROCK, LAW_PYTHON, LAW_STRIBECK, LAW_TABULATED, STRIBECK_BLOCK
from . import inlined, kernel, leaf

# the kind codes under their historical names here (one definition, in stickslip._codes)
KIND_STRIBECK = LAW_STRIBECK
KIND_TABULATED = LAW_TABULATED
KIND_BIT_ROCK = LAW_BIT_ROCK
KIND_PYTHON = LAW_PYTHON


@inlined
def _ramp(y, w):
    """C2 ramp h(y) and h'(y): 0 below 0, cubic-quartic over [0, w], slope 1 beyond."""
    if y <= 0.0:
        return 0.0, 0.0
    if y >= w:
        return y - 0.5 * w, 1.0
    z = y / w
    return w * (z ** 3 - 0.5 * z ** 4), 3.0 * z * z - 2.0 * z ** 3


@inlined
def _power(r, delta):
    """r ** delta for r >= 0, delta > 0: exact for the common exponents 1 and 2, else
    exp(delta log r) (pow is the most expensive operation of the vector field)."""
    if delta == 1.0:
        return r
    if delta == 2.0:
        return r * r
    if r == 0.0:
        return 0.0
    return math.exp(delta * math.log(r))


@inlined
def _stribeck_magnitude(coef, off, x):
    """M(x) and M'(x) of a Stribeck-family block starting at ``off``."""
    zero = coef[off + 1]
    coulomb = coef[off + 2]
    v_s = coef[off + 3]
    delta = coef[off + 4]
    viscous = coef[off + 5]
    low_slope = coef[off + 6]
    low_velocity = coef[off + 7]
    knee_slope = coef[off + 8]
    knee_omega = coef[off + 9]
    knee_width = coef[off + 10]
    m = coulomb + viscous * x
    dm = viscous
    drop = zero - coulomb
    if drop != 0.0:
        r = abs(x) / v_s
        r_delta = _power(r, delta)
        e = math.exp(-r_delta)
        # d|x|/dx = sign(x); at x = 0 the one-sided slope of the own side
        sign = 1.0 if x >= 0.0 else -1.0
        if r > 0.0:
            de = -delta * (r_delta / r) * e / v_s
        else:
            de = -delta * r ** (delta - 1.0) / v_s  # 0, -1/v_s or -inf for delta >, =, < 1
        m += drop * e
        dm += drop * de * sign
    if low_slope != 0.0:
        q = x / low_velocity
        g = math.exp(-q * q)
        m += low_slope * x * g
        dm += low_slope * g * (1.0 - 2.0 * q * q)
    if knee_slope != 0.0:
        h, dh = _ramp(x - knee_omega, knee_width)
        m += knee_slope * h
        dm += knee_slope * dh
    return m, dm


@inlined
def _tabulated_magnitude(coef, off, x):
    """M(x), M'(x) of a tabulated block at ``off`` (cubic Hermite on the knots)."""
    n = int(coef[off + 1])
    xs = off + 2
    ms = xs + n
    ds = ms + n
    if x <= 0.0:
        return coef[ms] + coef[ds] * x, coef[ds]
    last = n - 1
    if x >= coef[xs + last]:
        return coef[ms + last] + coef[ds + last] * (x - coef[xs + last]), coef[ds + last]
    lo = 0
    hi = last
    while hi - lo > 1:  # bisection for the knot interval
        mid = (lo + hi) // 2
        if coef[xs + mid] <= x:
            lo = mid
        else:
            hi = mid
    h = coef[xs + hi] - coef[xs + lo]
    t = (x - coef[xs + lo]) / h
    y0 = coef[ms + lo]
    y1 = coef[ms + hi]
    d0 = coef[ds + lo]
    d1 = coef[ds + hi]
    t2 = t * t
    t3 = t2 * t
    m = ((2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * h * d0 + (-2 * t3 + 3 * t2) * y1
         + (t3 - t2) * h * d1)
    dm = ((6 * t2 - 6 * t) * y0 / h + (3 * t2 - 4 * t + 1) * d0 + (-6 * t2 + 6 * t) * y1 / h
          + (3 * t2 - 2 * t) * d1)
    return m, dm


@inlined
def _tabulated_negative_offset(coef, off):
    return off + 2 + 3 * int(coef[off + 1])


@inlined
def _bit_rock_magnitude(coef, off, x):
    """M(x), M'(x) of the bit-rock law a [tanh(b1 x) + b2 x / (1 + b3 x^2)] (odd in x)."""
    a = coef[off + 1]
    b1 = coef[off + 2]
    b2 = coef[off + 3]
    b3 = coef[off + 4]
    th = math.tanh(b1 * x)
    q = 1.0 + b3 * x * x
    m = a * (th + b2 * x / q)
    dm = a * (b1 * (1.0 - th * th) + b2 * (1.0 - b3 * x * x) / (q * q))
    return m, dm


@leaf
def branch_torque(kind, coef, off, v, side):
    """Torque [N m] and slope [N m s/rad] of the slip branch ``side`` (+1/-1) at v [rad/s]
    of the law whose coefficients start at ``coef[off]``.

    The branch is smooth and defined slightly across v = 0 (its continuation to the other
    sign), as the integrator's stages may step past a velocity zero.
    """
    s = 1.0 if side > 0 else -1.0
    x = s * v
    if kind == KIND_STRIBECK:
        m, dm = _stribeck_magnitude(coef, off if side > 0 else off + STRIBECK_BLOCK, x)
        return s * m, dm
    if kind == KIND_TABULATED:
        m, dm = _tabulated_magnitude(coef, off if side > 0 else
                                     _tabulated_negative_offset(coef, off), x)
        return s * m, dm
    if kind == KIND_BIT_ROCK:
        m, dm = _bit_rock_magnitude(coef, off, x)
        return s * m, dm
    return math.nan, math.nan


@leaf
def static_limits(kind, coef, off):
    """Magnitudes ``(negative, positive)`` [N m] of the static interval [-neg, pos]."""
    if kind == KIND_STRIBECK:
        return coef[off + STRIBECK_BLOCK], coef[off]
    if kind == KIND_TABULATED:
        return coef[_tabulated_negative_offset(coef, off)], coef[off]
    if kind == KIND_BIT_ROCK:
        return coef[off], coef[off]
    return math.nan, math.nan


@inlined
def branch_torque_hot(kind, coef, off, v, side):
    """:func:`branch_torque` for the hot path (the Runge-Kutta stages, see _compiled/__init__):
    the Stribeck family (the laws of the built-in rigs) inlined, other kinds called, which
    keeps the inlined code and its compilation small."""
    if kind == KIND_STRIBECK:
        s = 1.0 if side > 0 else -1.0
        m, dm = _stribeck_magnitude(coef, off if side > 0 else off + STRIBECK_BLOCK, s * v)
        return s * m, dm
    return branch_torque(kind, coef, off, v, side)


# the static limits inlined where every step evaluates them (all guards after each step)
static_limits_inlined = inlined(static_limits.py_func)


@kernel
def branch_torque_array(kind, coef, v, side):
    """:func:`branch_torque` of one law (coefficients from 0) over an array of velocities;
    returns (torque, slope) arrays."""
    torque = np.empty(v.shape[0])
    slope = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        torque[i], slope[i] = branch_torque(kind, coef, 0, v[i], side)
    return torque, slope


@kernel
def static_limits_of(kind, coef):
    """:func:`static_limits` of one law (coefficients from 0), callable from Python."""
    return static_limits(kind, coef, 0)
