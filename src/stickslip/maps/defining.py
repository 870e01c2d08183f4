"""Extended systems of codimension-one points, as zero problems in the plane of a map.

Each problem's unknowns end with the two plane coordinates (x, y); its equations are those
of the solution (equilibrium or periodic orbit) plus the defining condition of the point, so
the solutions form a curve in the plane, followed by pseudo-arclength continuation
(:mod:`stickslip.analysis.continuation`):

``sticking_threshold``  z = (x, y)
    (G u - T_hi) / T_scale = 0: the drive torque reaches the sum of the static levels
    (the end of the equilibrium set, the paper's point A).
``hopf``  z = (omega, x, y)
    the equilibrium condition F(omega) = G u and Re(lambda) / Im(lambda) = 0 for the critical
    complex pair of the equilibrium's Jacobian (the point is lost where the pair turns real).
``fold``  z = (omega, x, y)
    F(omega) = G u and dF/domega = 0 (a saddle-node of equilibria).
``grazing``  z = (x0, T, x, y)
    the shooting equations of :mod:`stickslip.analysis.periodic` and the corner coordinate
    of the orbit (min omega_l without stick, minus a scaled squared stick time with stick)
    equal to zero: the orbit touches omega_l = 0. Discontinuous folds (the paper's D and E)
    and plain grazings both lie on such curves; which one a point is follows from the
    one-parameter branch through it (:func:`grazing_turns`).
``fold_cycle``, ``period_doubling``  z = (x0, T, x, y)
    the shooting equations and a bordered test function g of dG/d(x0, T) (a multiplier at
    +1), or of M + I (a multiplier at -1): [[A, b], [c^T, 0]] [v; g] = [0; 1] (Govaerts,
    *Numerical Methods for Bifurcations of Dynamical Equilibria*, SIAM 2000, ch. 3), b and c
    the singular vectors at the seed.

Derivatives with respect to the plane are central differences for the algebraic problems,
forward differences of whole shooting evaluations for the cycles (whose dG/d(x0, T) is the
exact monodromy with saltation jumps).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..analysis.chain import Chain
from ..analysis.continuation import ContinuationOptions, Evaluation
from ..analysis.cycle_branch import CycleProblem, solve_at_corner_level
from ..analysis.hopf import first_lyapunov_coefficient
from ..analysis.periodic import (
    PeriodicOrbit,
    ShootingOptions,
    orbit_from_flow,
    scaled_residual,
    section_value,
    shooting_system,
)
from ..errors import ConvergenceError, InputError
from ..simulation.flow import Flow
from ..vocabulary import PointKind
from .plane import ParameterPlane

#: relative step of the difference quotients in the plane coordinates
_PLANE_STEP = 1e-6


def _step(value: float, width: float) -> float:
    return _PLANE_STEP * max(abs(value), width, 1e-3)


class PlaneProblem:
    """Common part: the plane, the size of z, and the continuation weights."""

    kind: str = ""
    n_state: int = 0

    def __init__(self, plane: ParameterPlane) -> None:
        self.plane = plane

    @property
    def size(self) -> int:
        return self.n_state + 2

    def evaluate(self, z: NDArray[np.float64]) -> Evaluation:  # pragma: no cover - abstract
        raise NotImplementedError

    def plane_point(self, z: NDArray[np.float64]) -> tuple[float, float]:
        return float(z[-2]), float(z[-1])

    def weights(self, z: NDArray[np.float64]) -> tuple[float, ...]:
        """Unit range per plane axis; the state counts a little (0.05 / (1 + |z_i|)) so that
        a curve that turns in the state where it stands still in the plane is still
        followed."""
        wx, wy = self.plane.widths
        state = [0.05 / (1.0 + abs(float(v))) for v in z[:self.n_state]]
        return (*state, 1.0 / wx, 1.0 / wy)

    def residual_norm(self, z: NDArray[np.float64], residual: NDArray[np.float64]) -> float:
        return float(np.max(np.abs(residual)))

    def vanishes(self, data: Any, seed: Any) -> str:
        """Why the point is gone at a curve point with ``data`` (the seed's ``seed``), or ""
        while it is there."""
        return ""

    def record(self, z: NDArray[np.float64], data: Any) -> dict[str, Any]:
        """The JSON record of a curve point: ``x``, ``y`` and ``state``, the solution's own
        unknowns (omega [rad/s] of an equilibrium; x0 (twists [rad], speeds [rad/s]) and the
        period [s] of an orbit), from which the curve can be taken up again."""
        x, y = self.plane_point(z)
        return {"x": x, "y": y, "state": [float(v) for v in z[:self.n_state]]}


def _torque_scale(chain: Chain, u: float) -> float:
    """The torques involved at (system, u): |G u| plus half the static capacity [N m]."""
    lo, hi = chain.static_capacity()
    return abs(chain.gain * u) + 0.5 * abs(hi - lo) + 1e-12


# -- equilibria ---------------------------------------------------------------------------
class ThresholdProblem(PlaneProblem):
    """The sticking threshold: G u = T_hi (see the module docstring)."""

    kind = PointKind.STICKING_THRESHOLD.value
    n_state = 0

    def __init__(self, plane: ParameterPlane, seed: tuple[float, float]) -> None:
        super().__init__(plane)
        chain = Chain.of(plane.at(*seed)[0])
        if chain.kinematic or chain.controlled:
            raise InputError(f"a {chain.rig.drive.kind} drive has no sticking threshold to "
                             "follow (its rest set exists at input 0 only)")
        self.scale = _torque_scale(chain, plane.at(*seed)[1])

    def _value(self, x: float, y: float) -> float:
        system, u = self.plane.at(x, y)
        chain = Chain.of(system)
        return (chain.gain * u - chain.static_capacity()[1]) / self.scale

    def evaluate(self, z: NDArray[np.float64]) -> Evaluation:
        x, y = self.plane_point(z)
        hx, hy = _step(x, self.plane.widths[0]), _step(y, self.plane.widths[1])
        jac = np.array([[(self._value(x + hx, y) - self._value(x - hx, y)) / (2 * hx),
                         (self._value(x, y + hy) - self._value(x, y - hy)) / (2 * hy)]])
        return Evaluation(np.array([self._value(x, y)]), jac, None)


class _EquilibriumCurve(PlaneProblem):
    """z = (omega, x, y): the equilibrium condition plus one more scalar condition."""

    n_state = 1

    def __init__(self, plane: ParameterPlane, seed: NDArray[np.float64]) -> None:
        super().__init__(plane)
        chain, u = self._chain(seed)
        self.side = 1.0 if float(seed[0]) > 0 else -1.0
        self.scale = _torque_scale(chain, u)
        self.slope_scale = float(np.sum(np.abs(chain.load_slopes(float(seed[0]))))) + 1e-12

    def _chain(self, z: NDArray[np.float64]) -> tuple[Chain, float]:
        system, u = self.plane.at(float(z[1]), float(z[2]))
        return Chain.of(system), u

    def _balance(self, chain: Chain, u: float, omega: float) -> float:
        if chain.kinematic or chain.controlled:  # a speed residual [rad/s]
            return chain.equilibrium_gap(omega, u) / max(1.0, abs(u))
        return chain.equilibrium_gap(omega, u) / self.scale

    def _condition(self, chain: Chain, omega: float) -> float:
        raise NotImplementedError

    def _residual(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        omega = float(z[0])
        if not omega * self.side > 0:
            # beyond lies the mirror image (speeds of the other sign): the point is lost
            raise ConvergenceError("the equilibrium speed reached 0: the curve ends on the "
                                   "equilibrium set")
        chain, u = self._chain(z)
        return np.array([self._balance(chain, u, omega), self._condition(chain, omega)])

    def evaluate(self, z: NDArray[np.float64]) -> Evaluation:
        r = self._residual(z)
        if not np.all(np.isfinite(r)):
            raise ConvergenceError(f"the {self.kind} condition is undefined at "
                                   f"omega = {z[0]:.6g} rad/s")
        jac = np.empty((2, 3))
        widths = (max(abs(float(z[0])), 1e-3), *self.plane.widths)
        for i in range(3):
            h = _step(float(z[i]), widths[i])
            up, down = z.copy(), z.copy()
            up[i] += h
            down[i] -= h
            jac[:, i] = (self._residual(up) - self._residual(down)) / (2 * h)
        return Evaluation(r, jac, None)

    def record(self, z: NDArray[np.float64], data: Any) -> dict[str, Any]:
        return {**super().record(z, data), "omega": float(z[0])}


class HopfProblem(_EquilibriumCurve):
    """Hopf points: Re(lambda) / |Im(lambda)| of the critical pair is zero."""

    kind = PointKind.HOPF.value

    def _condition(self, chain: Chain, omega: float) -> float:
        vals = np.linalg.eigvals(chain.equilibrium_jacobians(np.array([omega]))[0])
        scale = max(1.0, float(np.max(np.abs(vals))))
        pair = vals[vals.imag > 1e-9 * scale]
        if pair.size == 0:
            return math.nan  # no complex pair: the Hopf point is lost (a neutral saddle)
        critical = pair[np.argmin(np.abs(pair.real))]
        return float(critical.real / critical.imag)

    def record(self, z: NDArray[np.float64], data: Any) -> dict[str, Any]:
        system, _ = self.plane.at(float(z[1]), float(z[2]))
        l1, w0 = first_lyapunov_coefficient(system, float(z[0]))
        return {**super().record(z, data), "frequency": w0 / (2 * math.pi),
                "lyapunov_coefficient": l1,
                "criticality": "subcritical" if l1 > 0 else "supercritical"}


class FoldProblem(_EquilibriumCurve):
    """Folds of equilibria: dF/domega = 0."""

    kind = PointKind.FOLD.value

    def _condition(self, chain: Chain, omega: float) -> float:
        if chain.kinematic:
            return 1.0  # omega = u: never a fold
        if chain.controlled:
            return float(chain.steady_input_slope(omega))
        return float(chain.balance_slope(omega)) / self.slope_scale


# -- cycles ---------------------------------------------------------------------------------
class CycleCurveProblem(PlaneProblem):
    """z = (x0, T, x, y): shooting equations plus the condition of ``kind`` (see the
    module docstring)."""

    def __init__(self, plane: ParameterPlane, kind: str, seed: NDArray[np.float64],
                 shooting: ShootingOptions = ShootingOptions()) -> None:
        super().__init__(plane)
        if kind not in (PointKind.GRAZING, PointKind.FOLD_CYCLE, PointKind.PERIOD_DOUBLING):
            raise InputError(f"no cycle curve of kind {kind!r}")
        self.kind = str(kind)
        self.shooting = shooting
        self.n_state = seed.size - 2
        self.nx = self.n_state - 1
        self.border: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self._cache: tuple[NDArray[np.float64], bool, NDArray[np.float64]] | None = None
        if self.kind != PointKind.GRAZING:
            _, jac, _ = self._shoot(seed)
            u_, _, vt = np.linalg.svd(self._test_matrix(jac))
            self.border = (u_[:, -1], vt[-1])

    def _test_matrix(self, jac: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.kind == PointKind.FOLD_CYCLE:
            return jac[:, :self.nx + 1]
        return jac[:self.nx, :self.nx] + 2.0 * np.eye(self.nx)  # (M - I) + 2 I = M + I

    def _bordered(self, jac: NDArray[np.float64]) -> float:
        assert self.border is not None
        b, c = self.border
        a = self._test_matrix(jac)
        m = a.shape[0]
        system = np.zeros((m + 1, m + 1))
        system[:m, :m] = a
        system[:m, m] = b
        system[m, :m] = c
        rhs = np.zeros(m + 1)
        rhs[m] = 1.0
        return float(np.linalg.solve(system, rhs)[m])

    def _flow(self, z: NDArray[np.float64]) -> tuple[Flow, float]:
        nx = self.nx
        system, u = self.plane.at(*self.plane_point(z))
        flow = Flow(system, u, self.shooting.solver)
        if not (float(z[nx]) > 0 and z[flow.model.omega_index(flow.model.monitored)] != 0):
            raise ConvergenceError(f"left the section's domain at z = {z.tolist()}")
        return flow, u

    def _shoot(self, z: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], PeriodicOrbit]:
        """Shooting residual, its Jacobian in (x0, T, input) and the orbit at z."""
        nx = self.nx
        x0, period = z[:nx], float(z[nx])
        flow, u = self._flow(z)
        g, jac, dg_du, result, curvature = shooting_system(flow, x0, period)
        orbit = orbit_from_flow(u, x0, period, result, residual=scaled_residual(g, x0),
                                parameter=self.plane.x.name, section_curvature=curvature,
                                monitored=flow.model.monitored, inertias=flow.model.n)
        return g, np.column_stack([jac, dg_du]), orbit

    def _shoot_plain(self, z: NDArray[np.float64]
                     ) -> tuple[NDArray[np.float64], PeriodicOrbit]:
        """The shooting residual and the orbit's extent at z, without the monodromy (the
        difference quotients of the grazing condition need no more)."""
        nx = self.nx
        x0, period = z[:nx], float(z[nx])
        flow, u = self._flow(z)
        result = flow.evolve(x0, period, record_extrema=True)
        g = np.concatenate([result.x - x0, [section_value(flow, x0)]])
        orbit = orbit_from_flow(u, x0, period, result, monitored=flow.model.monitored,
                                inertias=flow.model.n)
        return g, orbit

    def _condition(self, jac: NDArray[np.float64], orbit: PeriodicOrbit) -> float:
        if self.kind == PointKind.GRAZING:
            return orbit.corner_coordinate / max(orbit.amplitude, 1e-12)
        return self._bordered(jac)

    def _perturbed(self, z: NDArray[np.float64]) -> tuple[NDArray[np.float64], float, bool]:
        """Residual, condition and stick flag at a perturbed z (the bordered tests need the
        monodromy, the grazing condition does not)."""
        if self.kind == PointKind.GRAZING:
            g, orbit = self._shoot_plain(z)
            return g, self._condition(np.empty((0, 0)), orbit), orbit.sticks
        g, jac, orbit = self._shoot(z)
        return g, self._condition(jac, orbit), orbit.sticks

    def evaluate(self, z: NDArray[np.float64]) -> Evaluation:
        nx = self.nx
        g, jac, orbit = self._shoot(z)
        c = self._condition(jac, orbit)
        full = self._differences(z, g, c, orbit)
        full[:nx + 1, :nx + 1] = jac[:, :nx + 1]
        # the input's column is exact (the flow's sensitivity to u)
        for i, path in ((nx + 1, self.plane.x), (nx + 2, self.plane.y)):
            if path.is_input:
                full[:nx + 1, i] = jac[:, nx + 1]
        return Evaluation(np.concatenate([g, [c]]), full, orbit)

    def _differences(self, z: NDArray[np.float64], g: NDArray[np.float64], c: float,
                     orbit: PeriodicOrbit) -> NDArray[np.float64]:
        """The difference-quotient part of the Jacobian (the condition's row, the plane's
        columns), reused while z stays within 1e-3 (relative) of where it was computed and
        on the same side of the grazing: the corrector's later iterations move z that little,
        so they run as a chord method (one shooting each instead of n + 4) and still converge
        to the same point, since the residual is exact."""
        cached = self._cache
        if cached is not None:
            z_ref, sticks_ref, columns = cached
            if sticks_ref == orbit.sticks and np.all(
                    np.abs(z - z_ref) <= 1e-3 * np.maximum(1.0, np.abs(z_ref))):
                return columns.copy()
        full = self._difference_columns(z, g, c, orbit)
        self._cache = (z.copy(), orbit.sticks, full.copy())
        return full

    def _difference_columns(self, z: NDArray[np.float64], g: NDArray[np.float64], c: float,
                            orbit: PeriodicOrbit) -> NDArray[np.float64]:
        nx = self.nx
        full = np.zeros((nx + 2, z.size))
        for i in range(z.size):
            h = 1e-7 * max(1.0, abs(float(z[i]))) if i <= nx else \
                _step(float(z[i]), self.plane.widths[i - nx - 1])
            g_h, c_h, sticks_h = self._perturbed(_shifted(z, i, h))
            if sticks_h != orbit.sticks:
                # the step crossed the grazing, where the flow has a corner: difference on
                # the side of z, so that the Jacobian is that of z's own smooth piece and
                # Newton converges quadratically onto the corner
                h = -h
                g_h, c_h, sticks_h = self._perturbed(_shifted(z, i, h))
            full[nx + 1, i] = (c_h - c) / h
            if i > nx:
                full[:nx + 1, i] = (g_h - g) / h
        return full

    def vanishes(self, data: Any, seed: Any) -> str:
        """The cycles shrink to an equilibrium (below 2 % of the seed's amplitude): the curve
        ends at a Hopf point of the equilibria (a fold of cycles at a generalised Hopf point),
        where shooting degenerates."""
        if data.amplitude < 0.02 * seed.amplitude:
            return (f"the cycles shrink to an equilibrium (amplitude {data.amplitude:.2g} "
                    "rad/s): the curve ends on a Hopf point")
        if self.kind != PointKind.GRAZING and data.sticks != seed.sticks:
            # past the grazing the orbit is of the other kind, and its fold (or period
            # doubling) belongs to another smooth system: the curve ends on the grazing
            return ("the orbit reaches omega_l = 0: the curve ends on a grazing (a grazing "
                    "fold)" if not seed.sticks else "the orbit stops sticking: the curve "
                    "ends on a grazing")
        return ""

    def residual_norm(self, z: NDArray[np.float64], residual: NDArray[np.float64]) -> float:
        # the grazing condition is computed to about 1e-8 of the amplitude near its zero (its
        # stick-time part comes from located events and the difference quotients switch
        # sides there), so it counts a tenth: a corrector at tol 1e-9 would stall on its noise
        weight = 0.1 if self.kind == PointKind.GRAZING else 1.0
        return max(scaled_residual(residual[:-1], z[:self.nx]),
                   weight * abs(float(residual[-1])))

    def record(self, z: NDArray[np.float64], data: Any) -> dict[str, Any]:
        orbit: PeriodicOrbit = data
        return {**super().record(z, data), "omega": orbit.omega_l_max,
                "omega_l_min": orbit.omega_l_min, "period": orbit.period,
                "stable": bool(orbit.stable)}


def _shifted(z: NDArray[np.float64], i: int, h: float) -> NDArray[np.float64]:
    out = z.copy()
    out[i] += h
    return out


def grazing_turns(problem: CycleCurveProblem, z: NDArray[np.float64],
                  options: ContinuationOptions, relative: float = 1e-5) -> float:
    """At a grazing orbit z: positive if the one-parameter branch in x (y fixed) turns back
    there (a discontinuous fold), negative if it passes on (a plain grazing).

    The branch is solved at corner coordinates +/- eps (eps = ``relative`` times the
    amplitude) on both sides of the grazing; the product of the two offsets in x, scaled
    by eps^2, is returned (continuous, and it changes sign where a smooth fold of cycles
    meets the grazing)."""
    plane = problem.plane
    nx = problem.nx
    x, y = problem.plane_point(z)
    system, parameter, u = plane.line(y)
    line = CycleProblem(system, parameter, u, problem.shooting)
    guess = np.concatenate([z[:nx + 1], [x]])
    orbit = line.evaluate(guess).data
    eps = relative * max(orbit.amplitude, 1e-9)
    offsets = []
    for level in (eps, -eps):
        y_level, _ = solve_at_corner_level(line, guess, level, options)
        offsets.append(float(y_level[-1]) - x)
    return offsets[0] * offsets[1] / (eps * eps)
