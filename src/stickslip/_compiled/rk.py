"""The Runge-Kutta pairs of the integrator: Dormand-Prince 5(4) and 8(5,3).

Two explicit pairs share one stage loop, one step-size controller and one dense-output
evaluator, chosen by the pair code (``PAIR_DP5``, ``PAIR_DP8`` of :mod:`stickslip._codes`):

* **DP5**: order 5 with an embedded order-4 error estimate, FSAL, and the order-4 continuous
  extension of Shampine (1986) (Hairer, Norsett & Wanner, *Solving ODEs I*, sec. II.6, code
  DOPRI5): 6 new stages a step;
* **DP8**: order 8 with the embedded 5th- and 3rd-order estimates combined as in Hairer's
  DOP853 (``err = |h| E5^2 / sqrt(E5^2 + 0.01 E3^2)``), FSAL, and the order-7 continuous
  extension that costs three more stages, evaluated only for a step whose dense output is
  read (an event, an extremum, an output time): 12 new stages a step (Hairer, Norsett &
  Wanner, sec. II.10; the coefficients are those of DOP853).

Layout of the stage array ``K`` (16 rows of n): row 0 is f(y) at the step start; stage s is
row s; the stage at the new point, f(y_new), is row :func:`end_row` (6 for DP5, 12 for DP8;
first same as last: it is row 0 of the next step); DP8's dense output adds rows 13-15.
``u_stage`` holds the input at the time of each row (``u_stage[end_row(pair)]``: at the step
end). Dense output coefficients ``rc`` (8 rows of n; :func:`dense_rows` of them used) are
evaluated in the one nested form both pairs share,
``rc0 + s (rc1 + s1 (rc2 + s (rc3 + s1 (rc4 + ...))))``, s the step fraction, s1 = 1 - s.

Step-size control on the 2N states (and, with sensitivities, on them too) with the RMS norm of
``e_i / (atol + rtol max(|y_i|, |y_new_i|))``, by a PI controller (Gustafsson's, in the form
of Hairer's codes: ``h_new / h = safety err^-(1/q - 0.75 beta) err_old^beta``, q the order of
the error estimate plus one, clipped, and never growing right after a rejection). The stages
call the vector field of :mod:`stickslip._compiled.model`; the driver is
:mod:`stickslip._compiled.hybrid`.
"""

from __future__ import annotations

import math

import numpy as np

from .._codes import EVENT, PAIR_DP5
from . import inlined, leaf
from .inputs import input_at
from .model import is_controlled, n_state, rhs, rhs_inlined, rhs_inlined_two

SAFETY = 0.9
#: rows of the stage array and of the dense-output coefficients
K_ROWS = 16
RC_ROWS = 8
#: the PI controller's beta per pair (Hairer's DOPRI5 default 0.04; DOP853's 0, a plain
#: controller, which is what its combined error estimate is tuned for)
_BETA = (0.04, 0.0)
#: exponent 1/q of the error in the step factor (q = 5 for DP5's order-4 estimate, 8 for DP8)
_EXPONENT = (0.2, 0.125)
#: the step factor's bounds per pair (Hairer's: DOPRI5 [0.2, 10], DOP853 [0.333, 6])
_FAC_MIN = (0.2, 0.333)
_FAC_MAX = (10.0, 6.0)

# -- Dormand-Prince 5(4) -------------------------------------------------------------------
_C5 = np.array([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0])
_A5 = np.zeros((7, 7))
_A5[1, 0] = 1.0 / 5.0
_A5[2, :2] = (3.0 / 40.0, 9.0 / 40.0)
_A5[3, :3] = (44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0)
_A5[4, :4] = (19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0)
_A5[5, :5] = (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
              -5103.0 / 18656.0)
_A5[6, :6] = (35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0)
# error coefficients b5 - b4 on rows 0..6
_E5 = np.array([71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0,
                22.0 / 525.0, -1.0 / 40.0])
# dense output (Shampine 1986, in Hairer's DOPRI5 form)
_D5 = np.array([-12715105075.0 / 11282082432.0, 0.0, 87487479700.0 / 32700410799.0,
                -10690763975.0 / 1880347072.0, 701980252875.0 / 199316789632.0,
                -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0])

# -- Dormand-Prince 8(5,3) (the coefficients of Hairer's DOP853) -----------------------------
_C8 = np.array([
    0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274, 0.2816496580927726,
    0.3333333333333333, 0.25, 0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571,
    1.0, 1.0, 0.1, 0.2, 0.7777777777777778])
_A8 = np.zeros((16, 16))
_A8[1, 0] = 0.05260015195876773
_A8[2, 0] = 0.0197250569845379
_A8[2, 1] = 0.0591751709536137
_A8[3, 0] = 0.02958758547680685
_A8[3, 2] = 0.08876275643042054
_A8[4, 0] = 0.2413651341592667
_A8[4, 2] = -0.8845494793282861
_A8[4, 3] = 0.924834003261792
_A8[5, 0] = 0.037037037037037035
_A8[5, 3] = 0.17082860872947386
_A8[5, 4] = 0.12546768756682242
_A8[6, 0] = 0.037109375
_A8[6, 3] = 0.17025221101954405
_A8[6, 4] = 0.06021653898045596
_A8[6, 5] = -0.017578125
_A8[7, 0] = 0.03709200011850479
_A8[7, 3] = 0.17038392571223998
_A8[7, 4] = 0.10726203044637328
_A8[7, 5] = -0.015319437748624402
_A8[7, 6] = 0.008273789163814023
_A8[8, 0] = 0.6241109587160757
_A8[8, 3] = -3.3608926294469414
_A8[8, 4] = -0.868219346841726
_A8[8, 5] = 27.59209969944671
_A8[8, 6] = 20.154067550477894
_A8[8, 7] = -43.48988418106996
_A8[9, 0] = 0.47766253643826434
_A8[9, 3] = -2.4881146199716677
_A8[9, 4] = -0.590290826836843
_A8[9, 5] = 21.230051448181193
_A8[9, 6] = 15.279233632882423
_A8[9, 7] = -33.28821096898486
_A8[9, 8] = -0.020331201708508627
_A8[10, 0] = -0.9371424300859873
_A8[10, 3] = 5.186372428844064
_A8[10, 4] = 1.0914373489967295
_A8[10, 5] = -8.149787010746927
_A8[10, 6] = -18.52006565999696
_A8[10, 7] = 22.739487099350505
_A8[10, 8] = 2.4936055526796523
_A8[10, 9] = -3.0467644718982196
_A8[11, 0] = 2.273310147516538
_A8[11, 3] = -10.53449546673725
_A8[11, 4] = -2.0008720582248625
_A8[11, 5] = -17.9589318631188
_A8[11, 6] = 27.94888452941996
_A8[11, 7] = -2.8589982771350235
_A8[11, 8] = -8.87285693353063
_A8[11, 9] = 12.360567175794303
_A8[11, 10] = 0.6433927460157636
_A8[12, 0] = 0.054293734116568765
_A8[12, 5] = 4.450312892752409
_A8[12, 6] = 1.8915178993145003
_A8[12, 7] = -5.801203960010585
_A8[12, 8] = 0.3111643669578199
_A8[12, 9] = -0.1521609496625161
_A8[12, 10] = 0.20136540080403034
_A8[12, 11] = 0.04471061572777259
_A8[13, 0] = 0.056167502283047954
_A8[13, 6] = 0.25350021021662483
_A8[13, 7] = -0.2462390374708025
_A8[13, 8] = -0.12419142326381637
_A8[13, 9] = 0.15329179827876568
_A8[13, 10] = 0.00820105229563469
_A8[13, 11] = 0.007567897660545699
_A8[13, 12] = -0.008298
_A8[14, 0] = 0.03183464816350214
_A8[14, 5] = 0.028300909672366776
_A8[14, 6] = 0.053541988307438566
_A8[14, 7] = -0.05492374857139099
_A8[14, 10] = -0.00010834732869724932
_A8[14, 11] = 0.0003825710908356584
_A8[14, 12] = -0.00034046500868740456
_A8[14, 13] = 0.1413124436746325
_A8[15, 0] = -0.42889630158379194
_A8[15, 5] = -4.697621415361164
_A8[15, 6] = 7.683421196062599
_A8[15, 7] = 4.06898981839711
_A8[15, 8] = 0.3567271874552811
_A8[15, 12] = -0.0013990241651590145
_A8[15, 13] = 2.9475147891527724
_A8[15, 14] = -9.15095847217987
_E8_3 = np.zeros(16)  # b8 - b3 on the rows of the 12 stages (Hairer's bhh)
_E8_3[0] = -0.18980075407240762
_E8_3[5] = 4.450312892752409
_E8_3[6] = 1.8915178993145003
_E8_3[7] = -5.801203960010585
_E8_3[8] = -0.4226823213237919
_E8_3[9] = -0.1521609496625161
_E8_3[10] = 0.20136540080403034
_E8_3[11] = 0.02265179219836082
_E8_5 = np.zeros(16)  # b8 - b5 (Hairer's er)
_E8_5[0] = 0.01312004499419488
_E8_5[5] = -1.2251564463762044
_E8_5[6] = -0.4957589496572502
_E8_5[7] = 1.6643771824549864
_E8_5[8] = -0.35032884874997366
_E8_5[9] = 0.3341791187130175
_E8_5[10] = 0.08192320648511571
_E8_5[11] = -0.022355307863886294
_D8 = np.zeros((4, 16))  # rows 4-7 of the order-7 dense output, per h
_D8[0, 0] = -8.428938276109013
_D8[0, 5] = 0.5667149535193777
_D8[0, 6] = -3.0689499459498917
_D8[0, 7] = 2.38466765651207
_D8[0, 8] = 2.117034582445028
_D8[0, 9] = -0.871391583777973
_D8[0, 10] = 2.2404374302607883
_D8[0, 11] = 0.6315787787694688
_D8[0, 12] = -0.08899033645133331
_D8[0, 13] = 18.148505520854727
_D8[0, 14] = -9.194632392478356
_D8[0, 15] = -4.436036387594894
_D8[1, 0] = 10.427508642579134
_D8[1, 5] = 242.28349177525817
_D8[1, 6] = 165.20045171727028
_D8[1, 7] = -374.5467547226902
_D8[1, 8] = -22.113666853125306
_D8[1, 9] = 7.733432668472264
_D8[1, 10] = -30.674084731089398
_D8[1, 11] = -9.332130526430229
_D8[1, 12] = 15.697238121770845
_D8[1, 13] = -31.139403219565178
_D8[1, 14] = -9.35292435884448
_D8[1, 15] = 35.81684148639408
_D8[2, 0] = 19.985053242002433
_D8[2, 5] = -387.0373087493518
_D8[2, 6] = -189.17813819516758
_D8[2, 7] = 527.8081592054236
_D8[2, 8] = -11.57390253995963
_D8[2, 9] = 6.8812326946963
_D8[2, 10] = -1.0006050966910838
_D8[2, 11] = 0.7777137798053443
_D8[2, 12] = -2.778205752353508
_D8[2, 13] = -60.19669523126412
_D8[2, 14] = 84.32040550667716
_D8[2, 15] = 11.99229113618279
_D8[3, 0] = -25.69393346270375
_D8[3, 5] = -154.18974869023643
_D8[3, 6] = -231.5293791760455
_D8[3, 7] = 357.6391179106141
_D8[3, 8] = 93.40532418362432
_D8[3, 9] = -37.45832313645163
_D8[3, 10] = 104.0996495089623
_D8[3, 11] = 29.8402934266605
_D8[3, 12] = -43.53345659001114
_D8[3, 13] = 96.32455395918828
_D8[3, 14] = -39.17726167561544
_D8[3, 15] = -149.72683625798564

# both pairs in one table, indexed by the pair code
_A = np.zeros((2, K_ROWS, K_ROWS))
_A[0, :7, :7] = _A5
_A[1] = _A8
_C = np.zeros((2, K_ROWS))
_C[0, :7] = _C5
_C[1] = _C8


@inlined
def end_row(pair):
    """Row of K (and u_stage) that holds f(y_new) and the input at the step end."""
    return 6 if pair == PAIR_DP5 else 12


@inlined
def dense_rows(pair):
    """Rows of the dense-output coefficients: 5 (order 4) or 8 (order 7)."""
    return 5 if pair == PAIR_DP5 else 8


@inlined
def order(pair):
    """Order of the propagated solution."""
    return 5 if pair == PAIR_DP5 else 8


@inlined
def step_factor(pair, err, err_old, rejected):
    """h_new / h after a step with error norm ``err`` (PI controller, see the module
    docstring): ``err_old`` is the norm of the last accepted step (Hairer's facold), and after
    a rejection the step does not grow."""
    beta = _BETA[pair]
    if err == 0.0:
        factor = _FAC_MAX[pair]
    else:
        # err ** -e as exp(-e log err), cheaper than pow
        factor = SAFETY * math.exp(-(_EXPONENT[pair] - 0.75 * beta) * math.log(err))
        if err <= 1.0 and beta != 0.0:
            factor *= math.exp(beta * math.log(max(err_old, 1e-4)))
    factor = min(_FAC_MAX[pair], max(_FAC_MIN[pair], factor))
    if rejected and factor > 1.0:
        factor = 1.0
    return factor


@inlined
def _stage_state(pair, s, y, h, K, n, y_tmp):
    """y_tmp[:n] = y + h sum_j A[s, j] K[j] (the state at stage s)."""
    for i in range(n):
        acc = 0.0
        for j in range(s):
            acc += _A[pair, s, j] * K[j, i]
        y_tmp[i] = y[i] + h * acc


@leaf
def rk_step(pair, y, h, K, u_stage, n, modes, rf, ri, lc, method, width, with_var,
            rtol, atol, y_new, y_tmp):
    """One step of the pair ``pair`` of length h from y (``K[0] = f(y)`` on entry).

    Fills the stage rows up to :func:`end_row` (which is f(y_new)) and ``y_new``; returns the
    RMS error norm of the 2N states (twists, speeds, top angle; <= 1 means acceptable), or
    with ``with_var`` the larger of it and the RMS error norm of the sensitivities (scale
    ``atol + rtol max(1, |S|)``): where the state barely moves (at an equilibrium, in a long
    stick phase) its own error allows steps far beyond what the variational equations
    resolve, and the monodromy would be off by tens of per cent.
    """
    end = end_row(pair)
    for s in range(1, end + 1):
        _stage_state(pair, s, y, h, K, n, y_tmp)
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
        y_new[i] = y_tmp[i]  # the last stage is evaluated at the new solution (FSAL)
    ns = n_state(ri)
    err = _error_norm(pair, y, y_new, K, h, 0, ns, rtol, atol, 0.0)
    if with_var and n > ns:
        err = max(err, _error_norm(pair, y, y_new, K, h, ns, n, rtol, atol, 1.0))
    return err


@inlined
def _error_norm(pair, y, y_new, K, h, lo, hi, rtol, atol, floor):
    """The error norm over components lo..hi-1 (scale atol + rtol max(floor, |y|, |y_new|))."""
    if pair == PAIR_DP5:
        acc = 0.0
        for i in range(lo, hi):
            e = 0.0
            for j in range(7):
                e += _E5[j] * K[j, i]
            scale = atol + rtol * max(floor, abs(y[i]), abs(y_new[i]))
            acc += (h * e / scale) ** 2
        return math.sqrt(acc / (hi - lo))
    err5 = 0.0
    err3 = 0.0
    for i in range(lo, hi):
        e5 = 0.0
        e3 = 0.0
        for j in range(12):
            e5 += _E8_5[j] * K[j, i]
            e3 += _E8_3[j] * K[j, i]
        scale = atol + rtol * max(floor, abs(y[i]), abs(y_new[i]))
        err5 += (e5 / scale) ** 2
        err3 += (e3 / scale) ** 2
    denominator = err5 + 0.01 * err3
    if denominator <= 0.0:
        return 0.0
    return abs(h) * err5 / math.sqrt((hi - lo) * denominator)


@leaf
def dense_coefficients(pair, t, y, y_new, K, h, ns, rc, modes, rf, ri, lc, u_times, u_values,
                       segment, method, width, y_tmp, rtol, atol):
    """Coefficients ``rc`` (:func:`dense_rows` x ns) of the continuous extension of the last
    step, for the ns states (the sensitivities have no dense output: events are located on
    the states and their steps recomputed), and the dense output's error norm (0 for DP5).

    DP8 evaluates its three extra stages here (rows 13-15 of K, with the vector field of the
    states alone) and checks its interpolant by its defect at mid-step, the RMS norm of
    ``h (f(y(1/2)) - y'(1/2)) / (atol + rtol max(|y|, |y_new|))``: where the step is
    limited by stability rather than accuracy (a fast, strongly damped mode, as the upper
    disc's viscous friction gives during a slow wind-up) the order-7 interpolant carries an
    error of the fast mode's direction far above the tolerances while the step's end is
    exact (1e-8 against rtol 1e-11, measured; it is DOP853's interpolant, scipy's included).
    The defect sees it (it is h |lambda| times that error); the caller rejects such a step
    (:data:`DENSE_LIMIT`).
    """
    end = end_row(pair)
    for i in range(ns):
        dy = y_new[i] - y[i]
        bspl = h * K[0, i] - dy
        rc[0, i] = y[i]
        rc[1, i] = dy
        rc[2, i] = bspl
        rc[3, i] = dy - h * K[end, i] - bspl
    if pair == PAIR_DP5:
        for i in range(ns):
            acc = 0.0
            for j in range(7):
                acc += _D5[j] * K[j, i]
            rc[4, i] = h * acc
        return 0.0
    for s in range(13, 16):
        _stage_state(pair, s, y, h, K, ns, y_tmp)
        u = input_at(t + _C8[s] * h, u_times, u_values, segment)
        rhs(y_tmp, modes, rf, ri, lc, u, method, width, np.bool_(False), K[s])
    for r in range(4):
        for i in range(ns):
            acc = 0.0
            for j in range(16):
                acc += _D8[r, j] * K[j, i]
            rc[4 + r, i] = h * acc
    # the defect at mid-step (K[13] is free again: rc holds what the extra stages gave)
    for i in range(ns):
        y_tmp[i] = dense_component(pair, rc, 0.5, i)[0]
    u = input_at(t + 0.5 * h, u_times, u_values, segment)
    rhs(y_tmp, modes, rf, ri, lc, u, method, width, np.bool_(False), K[13])
    acc = 0.0
    for i in range(ns):
        rate = dense_component(pair, rc, 0.5, i)[1]  # d/dtheta = h d/dt
        scale = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        acc += ((h * K[13, i] - rate) / scale) ** 2
    return math.sqrt(acc / ns)


@inlined
def dense_evaluations(pair):
    """Vector-field evaluations one dense output costs: none for DP5, the three extra stages
    and the defect's for DP8."""
    return 0 if pair == PAIR_DP5 else 4


#: a DP8 step whose dense output's defect norm exceeds this is rejected (the interpolant's
#: error is then above the tolerances; a step limited by accuracy stays far below it)
DENSE_LIMIT = 10.0


@leaf
def dense_eval(pair, rc, theta, n, out):
    """Dense output at fraction ``theta`` in [0, 1] of the step into ``out[:n]``."""
    m = dense_rows(pair)
    t1 = 1.0 - theta
    for i in range(n):
        acc = rc[m - 1, i]
        for k in range(m - 2, -1, -1):
            acc = rc[k, i] + (theta if k % 2 == 0 else t1) * acc
        out[i] = acc


@leaf
def dense_component(pair, rc, theta, i):
    """Dense output of component i at fraction theta, and its derivative d/dtheta."""
    m = dense_rows(pair)
    t1 = 1.0 - theta
    acc = rc[m - 1, i]
    rate = 0.0
    for k in range(m - 2, -1, -1):
        if k % 2 == 0:
            rate = acc + theta * rate
            acc = rc[k, i] + theta * acc
        else:
            rate = -acc + t1 * rate
            acc = rc[k, i] + t1 * acc
    return acc, rate


@leaf
def initial_step(pair, y, f, h_max, rtol, atol, n, modes, rf, ri, lc, u, method,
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
        # the order-5 estimate for both pairs: Hairer's formula with the 8th order's exponent
        # overshoots after a mode change (the step starts where the vector field jumped), and
        # DP8 then rejected about eight steps per event; the controller grows it in a step
        h1 = (0.01 / max(d1, d2)) ** 0.2
    return min(100.0 * h0, h1, h_max)


@leaf
def stage_inputs(pair, t, h, u_times, u_values, segment, u_stage):
    """Input at the stage times of a step of length h from t, rows 0 .. end_row(pair)."""
    end = end_row(pair)
    for s in range(end + 1):
        u_stage[s] = input_at(t + _C[pair, s] * h, u_times, u_values, segment)
