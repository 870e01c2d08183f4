"""The equilibria of a torsional chain in closed form along its common speed.

At an isolated equilibrium every inertia of a chain turns at one speed omega (the springs
would wind up otherwise), every friction element slips, and the torques balance:

* each inertia carries its *load* L_j(omega) = d_j omega + s_j T_f,j(omega) (damping to
  ground and scaled friction; spring dampers carry nothing at a common speed);
* spring i carries everything below it: ``k_i alpha_i = -sum_{j > i} L_j(omega)``;
* a torque or voltage drive balances the total load: ``G u = F(omega) = sum_j L_j(omega)``
  (G = k_m for a voltage, 1 for a torque), so the input of the equilibrium at speed omega is
  explicit, u(omega) = F(omega) / G, and the branch is parametrised by omega (which follows
  its folds); a speed drive imposes omega = u.

At rest (omega = 0) the friction elements hold torques f_j within their scaled static
intervals, with ``sum_j f_j = G u``: the *equilibrium set* exists while G u lies in the sum of
the static intervals (the paper's sticking thresholds, point A) and spring i's twist ranges
over an interval.

For the reference set-up (inertias upper, lower) F = T_fu + T_fl and alpha = -T_fl / k_theta:
the paper's closed forms (:mod:`stickslip.analysis.equilibria`) are this module's N = 2 case.
A speed-driven top is kinematic: its speed is not a state of the dynamics, so the Jacobian of
the chain is reduced by it (:meth:`Chain.jacobian`).

A *controlled* top (a top drive under a speed controller, :mod:`stickslip.control`) adds the
controller's states z to the state. At an equilibrium the motor torque supplies F(omega), and
the controller is at rest: ``A z + B m = 0`` and ``C z + D m = F(omega)`` with the measured
signals m = (u, omega, tau_p(omega), omega) (tau_p = F - L_0 the string's torque on the top).
These are M + 1 linear equations in (z, u), so the set-point of the equilibrium at speed omega
is explicit again (u = omega for any controller with integral action on the speed error).
Equilibria are taken with the motor torque inside its limits; the rest set of a controlled
drive is not computed (at a positive set-point the integral action winds the torque up until
the bit breaks free or the torque clips).
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..model import CompiledModel
from ..rig import Rig


class Chain:
    """An analysis view of a rig: its loads, equilibrium states and Jacobian.

    Build it with :meth:`of`, once per rig (the structure, the compiled model and the cached
    matrices are then shared by every analysis of that rig).

    Parameters
    ----------
    rig : Rig
    """

    def __init__(self, rig: Rig) -> None:
        if not isinstance(rig, Rig):
            raise InputError(f"expected a stickslip.Rig, not {type(rig).__name__}")
        self.rig = rig
        self.model = CompiledModel.of(rig)

    @classmethod
    def of(cls, rig: Rig) -> Chain:
        """The chain of ``rig``, built once per rig object (see :meth:`CompiledModel.of`)."""
        cached = rig.__dict__.get("_chain")
        if cached is None:
            cached = cls(rig)
            object.__setattr__(rig, "_chain", cached)
        return cached

    # -- structure ----------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return self.rig.n

    @property
    def n_x(self) -> int:
        """States of the dynamics' state vector (twists, speeds, controller states)."""
        return self.model.n_x

    @property
    def controlled(self) -> bool:
        """True for a top drive under a speed controller."""
        return self.rig.drive.controlled

    @property
    def gain(self) -> float:
        """Torque on the top per unit input (k_m, 1, or 0 for a speed drive)."""
        return self.rig.drive.gain

    @property
    def kinematic(self) -> bool:
        return self.rig.drive.kinematic

    @property
    def monitored(self) -> int:
        """The inertia diagrams report (the lowest with friction)."""
        return self.rig.monitored

    def omega_index(self, j: int) -> int:
        return self.n - 1 + j

    @cached_property
    def free(self) -> NDArray[np.int64]:
        """Indices of the dynamic states: all but a kinematic top's speed."""
        idx = np.arange(self.n_x)
        return idx[idx != self.omega_index(0)] if self.kinematic else idx

    # -- loads --------------------------------------------------------------------------------
    def loads(self, omega: Any) -> NDArray[np.float64]:
        """L_j(omega) [N m] of every inertia at the common speed omega != 0 [rad/s]; shape
        (N,) + shape(omega). A kinematic top's own load is carried by the drive."""
        w = np.asarray(omega, dtype=float)
        out = np.zeros((self.n, *w.shape))
        for j, inertia in enumerate(self.rig.inertias):
            if j == 0 and self.kinematic:
                continue
            load = inertia.damping * w  # the damping to ground (0.0 * w on the paper's discs)
            if inertia.friction is not None:
                load = load + inertia.torque_scale * inertia.friction.slip_torque(w)
            out[j] = load
        return out

    def load_slopes(self, omega: Any) -> NDArray[np.float64]:
        """dL_j/domega [N m s/rad] of every inertia at omega != 0."""
        w = np.asarray(omega, dtype=float)
        out = np.zeros((self.n, *w.shape))
        for j, inertia in enumerate(self.rig.inertias):
            if j == 0 and self.kinematic:
                continue
            slope = inertia.damping + 0.0 * w
            if inertia.friction is not None:
                slope = slope + inertia.torque_scale * inertia.friction.slope(w)
            out[j] = slope
        return out

    def balance(self, omega: Any) -> NDArray[np.float64]:
        """F(omega) = sum_j L_j(omega) [N m]: the drive torque an equilibrium at omega needs."""
        loads = self.loads(omega)
        total = loads[0]
        for j in range(1, self.n):
            total = total + loads[j]
        return np.asarray(total)

    def balance_slope(self, omega: Any) -> NDArray[np.float64]:
        """dF/domega [N m s/rad] (zero at a fold of the equilibrium branch)."""
        slopes = self.load_slopes(omega)
        total = slopes[0]
        for j in range(1, self.n):
            total = total + slopes[j]
        return np.asarray(total)

    def input_at(self, omega: float) -> float:
        """The input of the isolated equilibrium at common speed omega: F(omega) / G, omega
        itself for a speed drive, the set-point of a controlled drive."""
        return float(self.steady_input(float(omega)))

    def input_slope(self, omega: float) -> float:
        """du/domega along the branch of isolated equilibria (1 for a speed drive)."""
        return float(self.steady_input_slope(float(omega)))

    def steady_input(self, omega: Any) -> Any:
        """:meth:`input_at`, vectorised over omega."""
        if self.kinematic:
            return np.asarray(omega, dtype=float) * 1.0
        if self.controlled:
            return self._controller_steady_state(omega)[1]
        return self.balance(omega) / self.gain

    def steady_input_slope(self, omega: Any) -> Any:
        """:meth:`input_slope`, vectorised over omega (zero at a fold of the branch)."""
        if self.kinematic:
            return np.ones_like(np.asarray(omega, dtype=float))
        if self.controlled:
            return self._controller_steady_state(omega, derivative=True)[1]
        return self.balance_slope(omega) / self.gain

    def equilibrium_gap(self, omega: float, u: float) -> float:
        """The residual of the equilibrium condition at speed omega and input u, zero on the
        branch: omega - u (speed drive), u(omega) - u (controlled drive, rad/s) or
        F(omega) - G u (torque and voltage drives, N m)."""
        if self.kinematic or self.controlled:
            return float(self.steady_input(float(omega))) - float(u)
        return float(self.balance(omega)) - self.gain * float(u)

    @cached_property
    def _controller_matrices(self) -> tuple[NDArray[np.float64], ...]:
        """(A, B, C, D) of the controller and the (M + 1) square matrix of its steady state
        in (z, u)."""
        drive = self.rig.drive
        a, b, c, d, _ = drive.controller.state_space(self.rig.inertias[0].J, drive.impedance)
        m = a.shape[0]
        steady = np.zeros((m + 1, m + 1))
        steady[:m, :m] = a
        steady[:m, m] = b[:, 0]
        steady[m, :m] = c
        steady[m, m] = d[0]
        if np.linalg.matrix_rank(steady) < m + 1:
            raise InputError("the controller has no steady state that the set-point decides "
                             "(its steady-state matrix [[A, B_setpoint], [C, D_setpoint]] is "
                             "singular)")
        return a, b, c, d, steady

    def _controller_steady_state(self, omega: Any, derivative: bool = False
                                 ) -> tuple[NDArray[np.float64], Any]:
        """(z, u) of a controlled drive's equilibrium at speed omega (or their derivatives by
        omega), vectorised: z has shape (M,) + shape(omega)."""
        w = np.asarray(omega, dtype=float)
        a, b, c, d, steady = self._controller_matrices
        m = a.shape[0]
        flat = w.ravel()
        if derivative:
            total = np.atleast_1d(self.balance_slope(flat))
            top = np.atleast_1d(self.load_slopes(flat)[0])
            signals = np.stack([np.zeros_like(flat), np.ones_like(flat), total - top,
                                np.ones_like(flat)])
        else:
            total = np.atleast_1d(self.balance(flat))
            top = np.atleast_1d(self.loads(flat)[0])
            signals = np.stack([np.zeros_like(flat), flat, total - top, flat])
        rhs = np.vstack([-(b[:, 1:] @ signals[1:]), total - d[1:] @ signals[1:]])
        sol = np.linalg.solve(steady, rhs)
        z = sol[:m].reshape((m, *w.shape))
        u = sol[m].reshape(w.shape)
        return z, (float(u) if w.ndim == 0 else u)

    def twists(self, omega: float) -> NDArray[np.float64]:
        """The spring twists [rad] of the isolated equilibrium at common speed omega."""
        loads = self.loads(float(omega))
        out = np.empty(self.n - 1)
        below = 0.0
        for i in range(self.n - 2, -1, -1):
            below = below + loads[i + 1]
            out[i] = -below / self.rig.springs[i].k
        return out

    def state(self, omega: float) -> NDArray[np.float64]:
        """The state (twists, speeds, controller states) of the isolated equilibrium at
        common speed omega."""
        parts = [self.twists(omega), np.full(self.n, float(omega))]
        if self.controlled:
            parts.append(self._controller_steady_state(float(omega))[0])
        return np.concatenate(parts)

    # -- stability ----------------------------------------------------------------------------
    def jacobian(self, x: Any, u: float) -> NDArray[np.float64]:
        """The Jacobian at a state where every friction element slips, reduced to the
        dynamic states (a kinematic top's speed is not one)."""
        x = np.asarray(x, dtype=float)
        full = self.model.jacobian(x, u, self.model.slip_modes(x))
        return full[np.ix_(self.free, self.free)]

    @cached_property
    def _structure(self) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
        """The linear part of the dynamics (springs, dampers, damping to ground) as a full
        (2N - 1) square matrix, the rows of the speeds, and 1/J: at an isolated equilibrium the
        Jacobian is this minus the friction slopes s_j T_f,j'(omega) / J_j on the diagonal."""
        rig, n = self.rig, self.n
        if self.controlled:
            return self._closed_loop_structure()
        a0 = np.zeros((self.n_x, self.n_x))
        for i in range(n - 1):
            a0[i, self.omega_index(i + 1)] = 1.0
            a0[i, self.omega_index(i)] = -1.0
        inv_j = np.array([1.0 / inertia.J for inertia in rig.inertias])
        for j, inertia in enumerate(rig.inertias):
            row = self.omega_index(j)
            if j == 0 and self.kinematic:
                continue
            a0[row, row] -= inertia.damping * inv_j[j]
            if j < n - 1:
                k, c = rig.springs[j].k, rig.springs[j].c
                a0[row, j] += k * inv_j[j]
                a0[row, self.omega_index(j + 1)] += c * inv_j[j]
                a0[row, row] -= c * inv_j[j]
            if j > 0:
                k, c = rig.springs[j - 1].k, rig.springs[j - 1].c
                a0[row, j - 1] -= k * inv_j[j]
                a0[row, row] -= c * inv_j[j]
                a0[row, self.omega_index(j - 1)] += c * inv_j[j]
        rows = np.array([self.omega_index(j) for j in range(n)])
        return a0, rows, inv_j

    def _closed_loop_structure(self) -> tuple[NDArray[np.float64], NDArray[np.int64],
                                              NDArray[np.float64]]:
        """:attr:`_structure` of a controlled drive: the closed loop is linear but for the
        friction (motor torque inside its limits), so its linear part is the compiled Jacobian
        at any slipping state with the friction slopes added back."""
        n = self.n
        x = np.concatenate([np.zeros(n - 1), np.ones(n), np.zeros(self.model.n_controller)])
        a0 = self.model.jacobian(x, 0.0, (1,) * n)
        inv_j = np.array([1.0 / inertia.J for inertia in self.rig.inertias])
        rows = np.array([self.omega_index(j) for j in range(n)])
        for j, inertia in enumerate(self.rig.inertias):
            if inertia.friction is not None:
                slope = inertia.torque_scale * float(inertia.friction.slope(1.0))
                a0[rows[j], rows[j]] += slope * inv_j[j]
        return a0, rows, inv_j

    def equilibrium_jacobians(self, omega: Any) -> NDArray[np.float64]:
        """The (reduced) Jacobians at the isolated equilibria of speeds omega (1-D), stacked
        (m, n, n); built from the linear structure and the friction slopes, so that a whole
        branch costs one batched eigenvalue call."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        a0, rows, inv_j = self._structure
        out = np.repeat(a0[None, :, :], w.size, axis=0)
        for j, inertia in enumerate(self.rig.inertias):
            if inertia.friction is None or (j == 0 and self.kinematic):
                continue
            slope = inertia.torque_scale * np.asarray(inertia.friction.slope(w), dtype=float)
            out[:, rows[j], rows[j]] -= slope * inv_j[j]
        return out[np.ix_(np.arange(w.size), self.free, self.free)]

    def equilibrium_jacobian(self, omega: float) -> NDArray[np.float64]:
        """The (reduced) Jacobian at the isolated equilibrium of speed omega, from the
        compiled variational equations (the simulator's own linearisation)."""
        return self.jacobian(self.state(omega), self.input_at(omega))

    def eigenvalues(self, omega: float) -> NDArray[np.complex128]:
        """Eigenvalues of the isolated equilibrium at omega, by decreasing real part."""
        vals = np.asarray(np.linalg.eigvals(self.equilibrium_jacobian(omega)), dtype=complex)
        return vals[np.argsort(-vals.real, kind="stable")]

    def hopf_function(self, omega: Any) -> Any:
        """The largest real part among eigenvalues with nonzero imaginary part: a continuous
        test function of Hopf points (zero where a complex pair crosses the imaginary axis;
        NaN without complex eigenvalues). Vectorised over omega."""
        w = np.asarray(omega, dtype=float)
        vals = np.linalg.eigvals(self.equilibrium_jacobians(w.ravel()))
        scale = np.maximum(1.0, np.max(np.abs(vals), axis=1, keepdims=True))
        complex_part = np.abs(vals.imag) > 1e-12 * scale
        real = np.where(complex_part, vals.real, -np.inf).max(axis=1)
        real = np.where(np.isfinite(real), real, np.nan)
        return float(real[0]) if w.ndim == 0 else real.reshape(w.shape)

    @cached_property
    def _bialternate_entries(self) -> tuple[NDArray[np.int64], ...]:
        """Index arrays of the bialternate product 2A (.) I of the reduced Jacobian: entry
        (row, col) of it is the sum of sign * A[i, j] over the listed terms."""
        n = self.free.size
        pairs = [(p, q) for p in range(1, n) for q in range(p)]
        rows, cols, ii, jj, signs = [], [], [], [], []
        for a, (p, q) in enumerate(pairs):
            for b, (r, s) in enumerate(pairs):
                # (A e_r) ^ e_s + e_r ^ (A e_s) on the basis e_p ^ e_q (p > q)
                for cond, i, j, sign in ((s == q, p, r, 1), (s == p, q, r, -1),
                                         (r == p, q, s, 1), (r == q, p, s, -1)):
                    if cond:
                        rows.append(a)
                        cols.append(b)
                        ii.append(i)
                        jj.append(j)
                        signs.append(sign)
        return (np.array(rows, dtype=np.int64), np.array(cols, dtype=np.int64),
                np.array(ii, dtype=np.int64), np.array(jj, dtype=np.int64),
                np.array(signs, dtype=np.int64))

    def hopf_determinant(self, omega: Any) -> Any:
        """det(2A (.) I) = prod_{i<j} (lambda_i + lambda_j) at the isolated equilibria of
        speeds omega (Govaerts' bialternate product): polynomial in the Jacobian's entries,
        so it is computed accurately near its zeros (Hopf points, and neutral saddles where
        two real eigenvalues sum to zero). On the reference set-up it is -(a2 a1 - a0), the
        Routh-Hurwitz margin. Vectorised over omega; for chains of moderate size."""
        w = np.asarray(omega, dtype=float)
        jac = self.equilibrium_jacobians(w.ravel())
        n = self.free.size
        size = n * (n - 1) // 2
        rows, cols, ii, jj, signs = self._bialternate_entries
        bi = np.zeros((jac.shape[0], size, size))
        values = signs * jac[:, ii, jj]
        for k in range(rows.size):  # entries may repeat (the diagonal sums two terms)
            bi[:, rows[k], cols[k]] += values[:, k]
        det = np.linalg.det(bi) if size else np.ones(jac.shape[0])
        return float(det[0]) if w.ndim == 0 else det.reshape(w.shape)

    def friction_derivatives(self, omega: float) -> tuple[NDArray[np.float64],
                                                          NDArray[np.float64]]:
        """Second and third derivatives of every inertia's load at omega != 0 (zero where
        there is no friction; damping is linear)."""
        d2 = np.zeros(self.n)
        d3 = np.zeros(self.n)
        for j, inertia in enumerate(self.rig.inertias):
            if inertia.friction is None or (j == 0 and self.kinematic):
                continue
            a, b = inertia.friction.higher_derivatives(omega)
            d2[j] = inertia.torque_scale * a
            d3[j] = inertia.torque_scale * b
        return d2, d3

    # -- the two-inertia closed forms ----------------------------------------------------------
    @property
    def is_cubic(self) -> bool:
        """True for two inertias joined by an undamped spring under a torque or voltage drive
        (the reference set-up's structure): the linearisation at an isolated equilibrium is
        then 3 x 3 with a characteristic polynomial lambda^3 + a2 lambda^2 + a1 lambda + a0
        whose Routh-Hurwitz conditions are closed forms in the two load slopes
        (Mihajlovic et al., eqs. (5)-(6); :mod:`stickslip.analysis.equilibria`)."""
        return (self.n == 2 and self.rig.springs[0].c == 0.0 and not self.kinematic
                and not self.controlled)

    def characteristic_coefficients(self, slope_top: Any, slope_bottom: Any
                                    ) -> tuple[Any, Any, Any]:
        """``(a2, a1, a0)`` of det(lambda I - A) at an isolated equilibrium of a cubic chain
        (:attr:`is_cubic`), from the load slopes c_u, c_l [N m s/rad] of the top and bottom
        inertias: a2 = c_u/J_u + c_l/J_l, a1 = c_u c_l/(J_u J_l) + k/J_u + k/J_l,
        a0 = k (c_u + c_l)/(J_u J_l). Vectorised."""
        if not self.is_cubic:
            raise InputError("the closed-form characteristic polynomial is that of two "
                             "inertias, an undamped spring and a torque or voltage drive")
        j_u, j_l = self.rig.inertias[0].J, self.rig.inertias[1].J
        k = self.rig.springs[0].k
        cu, cl = slope_top / j_u, slope_bottom / j_l
        return cu + cl, cu * cl + k / j_u + k / j_l, k * (slope_top + slope_bottom) / (j_u * j_l)

    def stability_threshold(self, slope_top: float) -> float:
        """The paper's delta, eq. (6) [N m s/rad]: on a cubic chain an isolated equilibrium
        is stable iff the bottom inertia's load slope exceeds it. NaN where it does not apply
        (not :attr:`is_cubic`, or slope_top <= 0).

        It is the largest of the larger root of the Routh-Hurwitz quadratic a2 a1 - a0 = 0 in
        c_l and the bounds from a2 > 0 and a0 > 0 (which the quadratic root dominates for
        realistic parameters).
        """
        c = float(slope_top)
        if not (self.is_cubic and c > 0.0):
            return math.nan
        j_u, j_l = self.rig.inertias[0].J, self.rig.inertias[1].J
        k = self.rig.springs[0].k
        s = j_l * c * c + k * j_u * j_u
        discriminant = s * s - 4.0 * c * c * k * j_u * j_l * j_l
        # no real root: a2 a1 - a0 > 0 for every c_l, only a2 > 0 and a0 > 0 bound it
        root = (-s + math.sqrt(discriminant)) / (2.0 * c * j_u) if discriminant >= 0 \
            else -math.inf
        return max(root, -c * j_l / j_u, -c)

    def routh_hurwitz_stable(self, slope_top: float, slope_bottom: float) -> bool:
        """Closed-form stability of a cubic chain's isolated equilibrium: a2 > 0, a0 > 0 and
        a2 a1 > a0."""
        a2, a1, a0 = self.characteristic_coefficients(slope_top, slope_bottom)
        return bool(a2 > 0.0 and a0 > 0.0 and a2 * a1 > a0)

    def routh_hurwitz_margin(self, omega: Any) -> Any:
        """``a2 a1 - a0`` at the isolated equilibria of speeds omega [rad/s] of a cubic
        chain (zero at a Hopf point). Vectorised."""
        slopes = self.load_slopes(omega)
        a2, a1, a0 = self.characteristic_coefficients(slopes[0], slopes[1])
        return a2 * a1 - a0

    # -- rest -----------------------------------------------------------------------------
    def static_capacity(self) -> tuple[float, float]:
        """``(T_lo, T_hi)`` [N m]: the sums of the scaled static intervals of all friction
        elements (the drive torques the chain can hold at rest)."""
        lo = hi = 0.0
        for inertia in self.rig.inertias:
            if inertia.friction is not None:
                a, b = inertia.friction.static_interval()
                lo += inertia.torque_scale * a
                hi += inertia.torque_scale * b
        return lo, hi

    def sticking_thresholds(self) -> tuple[float, float]:
        """The inputs between which the chain can rest (the paper's u_s is the second); for a
        speed drive the set exists at input 0 only."""
        if self.kinematic or self.controlled:
            return 0.0, 0.0
        lo, hi = self.static_capacity()
        return lo / self.gain, hi / self.gain

    def rest_twists(self, u: float) -> list[tuple[float, float]] | None:
        """The interval of every spring's twist [rad] over the equilibrium set at input u
        (all inertias at rest, the friction elements within their static intervals), or None
        if there is no rest state (nor for a controlled drive, see the module docstring)."""
        if self.controlled:
            return None
        intervals = []
        for inertia in self.rig.inertias:
            if inertia.friction is None:
                intervals.append((0.0, 0.0))
            else:
                a, b = inertia.friction.static_interval()
                intervals.append((inertia.torque_scale * a, inertia.torque_scale * b))
        if self.kinematic:
            if u != 0.0:
                return None
            intervals[0] = (-math.inf, math.inf)  # the imposed top supplies any torque
            torque = None
        else:
            torque = self.gain * float(u)
            if not (sum(a for a, _ in intervals) <= torque <= sum(b for _, b in intervals)):
                return None
        out = []
        for i in range(self.n - 1):
            above = intervals[:i + 1]
            below = intervals[i + 1:]
            lo_below = sum(a for a, _ in below)
            hi_below = sum(b for _, b in below)
            if torque is not None:
                # the part above holds torque - (what is below): both must fit
                lo_below = max(lo_below, torque - sum(b for _, b in above))
                hi_below = min(hi_below, torque - sum(a for a, _ in above))
            k = self.rig.springs[i].k
            out.append((-hi_below / k, -lo_below / k))
        return out
