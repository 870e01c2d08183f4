"""The Dormand-Prince 5(4) stepper: tableau, one step, dense output, starting step.

Explicit Runge-Kutta pair of Dormand & Prince (1980), order 5 with an embedded order-4 error
estimate, FSAL, and the order-4 continuous extension of Shampine (1986) as given by Hairer,
Norsett & Wanner, *Solving ODEs I*, sec. II.6 (code DOPRI5). Step-size control on the 2N
states (not the sensitivities) with the RMS norm of
``e_i / (atol + rtol max(|y_i|, |y_new_i|))``. The stages call the vector field of
:mod:`stickslip._compiled.model`; the driver is :mod:`stickslip._compiled.hybrid`.
"""

from __future__ import annotations

import math

import numpy as np

from .._codes import EVENT
from . import inlined, leaf
from .inputs import input_at
from .model import is_controlled, n_state, rhs, rhs_inlined, rhs_inlined_two

SAFETY = 0.9
FAC_MIN = 0.2
FAC_MAX = 10.0

# Dormand-Prince 5(4) tableau
_C2, _C3, _C4, _C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
_A21 = 1.0 / 5.0
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0
_A64, _A65 = 49.0 / 176.0, -5103.0 / 18656.0
_A71, _A73, _A74 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0
_A75, _A76 = -2187.0 / 6784.0, 11.0 / 84.0
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [_A21, 0.0, 0.0, 0.0, 0.0, 0.0],
    [_A31, _A32, 0.0, 0.0, 0.0, 0.0],
    [_A41, _A42, _A43, 0.0, 0.0, 0.0],
    [_A51, _A52, _A53, _A54, 0.0, 0.0],
    [_A61, _A62, _A63, _A64, _A65, 0.0],
    [_A71, 0.0, _A73, _A74, _A75, _A76],
])
# error coefficients b5 - b4
_E1, _E3, _E4 = 71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0
_E5, _E6, _E7 = -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0
_E = np.array([_E1, 0.0, _E3, _E4, _E5, _E6, _E7])
# dense output (Shampine 1986, in Hairer's DOPRI5 form)
_D1 = -12715105075.0 / 11282082432.0
_D3 = 87487479700.0 / 32700410799.0
_D4 = -10690763975.0 / 1880347072.0
_D5 = 701980252875.0 / 199316789632.0
_D6 = -1453857185.0 / 822651844.0
_D7 = 69997945.0 / 29380423.0


@inlined
def step_factor(err):
    """Factor on the step size after a step with error norm ``err`` (order-5 controller,
    clipped to [FAC_MIN, FAC_MAX]); err ** -0.2 as exp(-0.2 log err), cheaper than pow."""
    if err == 0.0:
        return FAC_MAX
    return min(FAC_MAX, max(FAC_MIN, SAFETY * math.exp(-0.2 * math.log(err))))


@leaf
def dp5_step(y, h, K, u_stage, n, modes, rf, ri, lc, method, width, with_var,
             rtol, atol, y_new, y_tmp):
    """One Dormand-Prince step of length h from y (``K[0] = f(y)`` on entry).

    Fills ``K[1:7]`` (``K[6] = f(y_new)``, first-same-as-last) and ``y_new``; returns the
    RMS error norm of the 2N states (twists, speeds, top angle; <= 1 means acceptable), or
    with ``with_var`` the larger of it and the RMS error norm of the sensitivities (scale
    ``atol + rtol max(1, |S|)``): where the state barely moves (at an equilibrium, in a long
    stick phase) its own error allows steps far beyond what the variational equations
    resolve, and the monodromy would be off by tens of per cent.
    """
    for s in range(1, 7):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            y_tmp[i] = y[i] + h * acc
        # one call site per copy of the inlined vector field (each is compiled once); a
        # controlled top drive takes the called one (the hot copies carry no controller)
        if is_controlled(ri):
            rhs(y_tmp, modes, rf, ri, lc, u_stage[s], method, width, with_var, K[s])
        elif ri[0] == 2 and method == EVENT and not with_var:
            rhs_inlined_two(y_tmp, modes, rf, ri, lc, u_stage[s], method, width, with_var,
                            K[s])
        else:
            rhs_inlined(y_tmp, modes, rf, ri, lc, u_stage[s], method, width, with_var, K[s])
    for i in range(n):
        y_new[i] = y_tmp[i]  # the last stage is evaluated at the 5th-order solution (FSAL)
    acc = 0.0
    ns = n_state(ri)
    for i in range(ns):
        e = 0.0
        for j in range(7):
            e += _E[j] * K[j, i]
        scale = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        acc += (h * e / scale) ** 2
    err = math.sqrt(acc / ns)
    if with_var and n > ns:
        acc = 0.0
        for i in range(ns, n):
            e = 0.0
            for j in range(7):
                e += _E[j] * K[j, i]
            scale = atol + rtol * max(1.0, abs(y[i]), abs(y_new[i]))
            acc += (h * e / scale) ** 2
        err = max(err, math.sqrt(acc / (n - ns)))
    return err


@leaf
def dense_coefficients(y, y_new, K, h, n, rc):
    """Coefficients ``rc`` (5 x n) of the order-4 continuous extension of the last step."""
    for i in range(n):
        dy = y_new[i] - y[i]
        bspl = h * K[0, i] - dy
        rc[0, i] = y[i]
        rc[1, i] = dy
        rc[2, i] = bspl
        rc[3, i] = dy - h * K[6, i] - bspl
        rc[4, i] = h * (_D1 * K[0, i] + _D3 * K[2, i] + _D4 * K[3, i] + _D5 * K[4, i]
                        + _D6 * K[5, i] + _D7 * K[6, i])


@leaf
def dense_eval(rc, theta, n, out):
    """Dense output at fraction ``theta`` in [0, 1] of the step into ``out[:n]``."""
    t1 = 1.0 - theta
    for i in range(n):
        out[i] = rc[0, i] + theta * (rc[1, i] + t1 * (rc[2, i] + theta * (rc[3, i]
                                                                         + t1 * rc[4, i])))


@leaf
def dense_component(rc, theta, i):
    """Dense output of component i at fraction theta, and its derivative d/dtheta."""
    t1 = 1.0 - theta
    r = rc[3, i] + t1 * rc[4, i]
    q = rc[2, i] + theta * r
    p = rc[1, i] + t1 * q
    dq = r - theta * rc[4, i]
    dp = -q + t1 * dq
    return rc[0, i] + theta * p, p + theta * dp


@leaf
def initial_step(y, f, h_max, rtol, atol, n, modes, rf, ri, lc, u, method,
                 width, with_var, y_tmp, f_tmp):
    """Starting step size (Hairer, Norsett & Wanner, sec. II.4)."""
    d0 = 0.0
    d1 = 0.0
    ns = n_state(ri)
    for i in range(ns):
        scale = atol + rtol * abs(y[i])
        d0 += (y[i] / scale) ** 2
        d1 += (f[i] / scale) ** 2
    d0 = math.sqrt(d0 / ns)
    d1 = math.sqrt(d1 / ns)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, h_max)
    for i in range(n):
        y_tmp[i] = y[i] + h0 * f[i]
    rhs(y_tmp, modes, rf, ri, lc, u, method, width, with_var, f_tmp)
    d2 = 0.0
    for i in range(ns):
        scale = atol + rtol * abs(y[i])
        d2 += ((f_tmp[i] - f[i]) / scale) ** 2
    d2 = math.sqrt(d2 / ns) / h0
    if max(d1, d2) <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.2
    return min(100.0 * h0, h1, h_max)


@leaf
def stage_inputs(t, h, u_times, u_values, segment, u_stage):
    """Input at the seven stage times of a step of length h from t (stage 7 = end)."""
    u_stage[0] = input_at(t, u_times, u_values, segment)
    u_stage[1] = input_at(t + _C2 * h, u_times, u_values, segment)
    u_stage[2] = input_at(t + _C3 * h, u_times, u_values, segment)
    u_stage[3] = input_at(t + _C4 * h, u_times, u_values, segment)
    u_stage[4] = input_at(t + _C5 * h, u_times, u_values, segment)
    u_stage[5] = input_at(t + h, u_times, u_values, segment)
    u_stage[6] = u_stage[5]

