"""Plain scipy reference implementation of the event-driven torsional chain, for any rig.

The baseline the benchmarks measure stickslip against: what a careful user would write with
scipy alone. It shares no numerics with stickslip: it reads the numbers of a
:class:`stickslip.rig.Rig` (inertias, damping, friction laws and their torque scales,
springs, the drive) and integrates the same set-valued model (see the docstring of
``src/stickslip/_compiled/model.py``) with ``scipy.integrate.solve_ivp``:

* state ``y = (alpha_0 .. alpha_{N-2}, omega_0 .. omega_{N-1}, z_0 .. z_{M-1}, theta_0)`` (z
  the M states of a controlled drive's speed controller, M = 0 otherwise; the top angle is
  integrated too, as stickslip does, so that both control the error of the same states);
* ``J_j domega_j/dt = T_app,j - s_j T_f,j(omega_j)`` while element j slips, with
  ``T_app,j = [j = 0] G u - d_j omega_j + k_j alpha_j + c_j (omega_{j+1} - omega_j)
  - k_{j-1} alpha_{j-1} - c_{j-1} (omega_j - omega_{j-1})``; a stuck element is held at
  exactly zero speed (reduced dynamics); a speed drive's top follows the input;
* a controlled drive (a top drive under a speed controller): the controller's state space
  ``(A, B, C, D, J_comp)`` on the signals m = (set-point u, top speed omega_0, top torque
  tau_p = -(k_0 alpha_0 + c_0 (omega_1 - omega_0)), monitored speed) from
  ``Controller.state_space``, ``dz/dt = A z + B m``, motor torque ``tau_m = v`` with the
  demand ``v = C z + D m`` (with J_comp: ``(J_0 v + J_comp T_rest) / (J_0 - J_comp)``) while
  free, held at the limit tau_max or tau_min while clipped: the clipping is the top's mode
  (free, clip-high, clip-low), with terminal events ``tau_max - v`` and ``v - tau_min`` when
  free and ``v - tau_max`` (``tau_min - v``) when clipped;
* terminal events on the guards of the current modes only (a slipping element: its speed
  reaching zero; a stuck one: T_app leaving ``[-s |T_lo|, s T_hi]``), solve_ivp restarted
  after every mode change with the same transition rule as stickslip (a slipping element at
  rest sticks if its scaled static interval holds T_app, else reverses; a stuck one breaks
  away in the direction of the guard it crossed);
* optionally the local extrema of the speeds by non-terminal events on the accelerations.

Friction values: the laws of the built-in rigs (Stribeck, asymmetric Coulomb + viscous) and
the Coulomb law are written here as plain Python formulas reading the law's fields (their
documented formulas, continued smoothly across zero speed as each slip branch is). Any other
law is evaluated through its public Python methods ``law.branch_torque(v, side)`` and
``law.static_interval()``; those call a compiled function per call (about 10 us each), which
would make the baseline slower than a hand-written formula, so the built-in rigs never use
them.

The right-hand side is scalar Python over ``y.tolist()``: for the chains benchmarked against
scipy (N = 2 and 4) it is faster than numpy-vectorised code, whose per-call overhead of small
arrays dominates there.

Constant inputs only (the benchmarks need nothing else). The vector field of a rig without a
controlled drive is the same closure whether or not this module knows controllers (the
controlled one is a separate closure), so the benchmarks of uncontrolled rigs time the same
code.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from stickslip import Parameters
from stickslip.friction import (
    AsymmetricCoulombViscousFriction,
    CoulombFriction,
    FrictionLaw,
    StribeckFriction,
)
from stickslip.rig import Rig

METHODS = ("RK45", "DOP853")
STICK, SLIP_POS, SLIP_NEG, INFER = 0, 1, -1, 2  # modes as stickslip numbers them
CLIP_HIGH, CLIP_LOW = 3, 4  # a controlled top's motor torque at tau_max / tau_min (free: +1)
MAXIMUM, MINIMUM = 1, -1
_HELD = object()  # a stuck element in the terms of the vector field


def plain_friction(law: FrictionLaw) -> tuple[Callable[[float, int], float], float, float]:
    """``(branch, neg, pos)``: the slip torque [N m] of branch ``side`` at speed v (smooth
    across v = 0), and the static interval ``[-neg, pos]`` [N m] of ``law``."""
    if type(law) is StribeckFriction:
        t_s, t_c, w_s, delta, b = law.T_s, law.T_c, law.omega_s, law.delta, law.b
        drop = t_s - t_c

        def stribeck(v: float, side: int) -> float:
            return side * (t_c + drop * math.exp(-abs(v / w_s) ** delta)) + b * v
        return stribeck, t_s, t_s
    if type(law) is AsymmetricCoulombViscousFriction:
        up, down = law.T_s + law.dT_s, law.T_s - law.dT_s
        b_up, b_down = law.b + law.db, law.b - law.db

        def asymmetric(v: float, side: int) -> float:
            return up + b_up * v if side > 0 else -down + b_down * v
        return asymmetric, down, up
    if type(law) is CoulombFriction:
        t_s, t_k, b = law.static, law.kinetic, law.viscous

        def coulomb(v: float, side: int) -> float:
            return side * t_k + b * v
        return coulomb, t_s, t_s

    def through_law(v: float, side: int) -> float:  # slow: a compiled call per value
        return float(law.branch_torque(v, side))
    lo, hi = law.static_interval()
    return through_law, -lo, hi


class ChainModel:
    """The vector field, guards and transition rule of a rig under a constant input ``u``
    (voltage [V], torque [N m], top speed or set-point [rad/s] by the drive), in plain
    Python."""

    def __init__(self, system: Parameters | Rig, u: float) -> None:
        rig = Rig.from_parameters(system) if isinstance(system, Parameters) else system
        self.rig = rig
        self.u = float(u)
        self.n = n = rig.n
        self.w0 = n - 1  # index of omega_0 in the state
        self.kinematic = rig.drive.kinematic
        self.drive = 0.0 if self.kinematic else rig.drive.gain * self.u
        self.J = [i.J for i in rig.inertias]
        self.d = [i.damping for i in rig.inertias]
        self.k = [s.k for s in rig.springs]
        self.c = [s.c for s in rig.springs]
        self.branch: list[Callable[[float, int], float] | None] = []
        self.scale: list[float] = []
        self.limits: list[tuple[float, float]] = []  # scaled (neg, pos) [N m]
        for inertia in rig.inertias:
            if inertia.friction is None:
                self.branch.append(None)
                self.scale.append(0.0)
                self.limits.append((math.inf, math.inf))
                continue
            branch, neg, pos = plain_friction(inertia.friction)
            s = inertia.torque_scale
            self.branch.append(branch)
            self.scale.append(s)
            self.limits.append((s * neg, s * pos))
        self.friction = [j for j in range(n) if self.branch[j] is not None]
        self.controlled = rig.drive.controlled
        self.m = 0  # controller states
        if self.controlled:
            a, b, c, d, j_comp = rig.drive.controller.state_space(self.J[0],
                                                                  rig.drive.impedance)
            self.m = a.shape[0]
            # the nonzero entries only: (column, coefficient) per row of A and B, of C and D
            self.ctrl_a = [[(q, float(g)) for q, g in enumerate(row) if g != 0] for row in a]
            self.ctrl_b = [[(q, float(g)) for q, g in enumerate(row) if g != 0] for row in b]
            self.ctrl_c = [(q, float(g)) for q, g in enumerate(c) if g != 0]
            self.ctrl_d = [(q, float(g)) for q, g in enumerate(d) if g != 0]
            self.j_comp = float(j_comp)
            self.tau_lo, self.tau_hi = float(rig.drive.tau_min), float(rig.drive.tau_max)
            self.monitored = rig.monitored
        self.z0 = 2 * n - 1  # index of the first controller state (and of theta_0 if M = 0)

    # -- torques and the vector field -----------------------------------------------------
    def applied(self, j: int, y: Any) -> float:
        """T_app,j [N m]: drive, springs and damping (no friction) on inertia j at y."""
        w0, n = self.w0, self.n
        w = y[w0 + j]
        t = -self.d[j] * w
        if j == 0:
            t += self.drive
        if j < n - 1:
            t += self.k[j] * y[j] + self.c[j] * (y[w0 + j + 1] - w)
        if j > 0:
            t -= self.k[j - 1] * y[j - 1] + self.c[j - 1] * (w - y[w0 + j - 1])
        return float(t)

    def signals(self, y: Any) -> tuple[float, float, float, float]:
        """A controller's measured signals m = (set-point, top speed, top torque, monitored
        speed) at y."""
        w0 = self.w0
        top_torque = (-(self.k[0] * y[0] + self.c[0] * (y[w0 + 1] - y[w0])) if self.n > 1
                      else 0.0)
        return self.u, float(y[w0]), float(top_torque), float(y[w0 + self.monitored])

    def demand(self, y: Any) -> float:
        """A controlled top's unclipped motor torque [N m] at y."""
        sig = self.signals(y)
        v = sum(g * float(y[self.z0 + q]) for q, g in self.ctrl_c)
        v += sum(g * sig[q] for q, g in self.ctrl_d)
        if self.j_comp:
            j0 = self.J[0]
            v = (j0 * v + self.j_comp * self.applied(0, y)) / (j0 - self.j_comp)
        return v

    def motor_torque(self, y: Any, mode: int) -> float:
        """A controlled top's motor torque [N m] at y in its clip mode."""
        if mode == CLIP_HIGH:
            return self.tau_hi
        if mode == CLIP_LOW:
            return self.tau_lo
        return self.demand(y)

    def clip_mode(self, y: Any) -> int:
        """The clip mode the demand at y calls for: free inside the limits, else clipped."""
        v = self.demand(y)
        if v > self.tau_hi:
            return CLIP_HIGH
        if v < self.tau_lo:
            return CLIP_LOW
        return SLIP_POS

    def acceleration(self, j: int, y: Any, mode: int) -> float:
        """domega_j/dt [rad/s^2] at y in the given mode of inertia j (a controlled top's mode
        is its clip mode)."""
        if j == 0 and self.kinematic:
            return 0.0
        branch = self.branch[j]
        if branch is None:
            t_app = self.applied(j, y)
            if j == 0 and self.controlled:
                t_app += self.motor_torque(y, mode)
            return t_app / self.J[j]
        if mode == STICK:
            return 0.0
        w = float(y[self.w0 + j])
        return (self.applied(j, y) - self.scale[j] * branch(w, mode)) / self.J[j]

    def field(self, modes: Sequence[int]) -> Callable[[float, np.ndarray], list[float]]:
        """The right-hand side ``f(t, y)`` in fixed modes (what solve_ivp integrates)."""
        if self.controlled:
            return self._controlled_field(modes)
        n, w0 = self.n, self.w0
        drive, J, d, k, c = self.drive, self.J, self.d, self.k, self.c
        kinematic = self.kinematic
        # per inertia: None (no friction: free), _HELD (stuck) or (branch, scale, mode)
        terms: list[Any] = []
        for j in range(n):
            branch = self.branch[j]
            if branch is None:
                terms.append(None)
            elif modes[j] == STICK:
                terms.append(_HELD)
            else:
                terms.append((branch, self.scale[j], modes[j]))

        def f(t: float, y: np.ndarray) -> list[float]:
            v = y.tolist()
            w = v[w0:w0 + n]
            tau = [k[i] * v[i] + c[i] * (w[i + 1] - w[i]) for i in range(n - 1)]
            out = [w[i + 1] - w[i] for i in range(n - 1)]
            for j in range(n):
                term = terms[j]
                if term is _HELD or (j == 0 and kinematic):
                    out.append(0.0)
                    continue
                t_app = -d[j] * w[j]
                if j == 0:
                    t_app += drive
                if j < n - 1:
                    t_app += tau[j]
                if j > 0:
                    t_app -= tau[j - 1]
                if term is not None:
                    branch, scale, mode = term
                    t_app -= scale * branch(w[j], mode)
                out.append(t_app / J[j])
            out.append(w[0])
            return out
        return f

    def _controlled_field(self, modes: Sequence[int]) -> Callable[[float, np.ndarray],
                                                                     list[float]]:
        """:meth:`field` of a controlled drive: the motor torque of the top's clip mode and
        the controller's rows (the top has no friction element)."""
        n, w0, m, z0 = self.n, self.w0, self.m, self.z0
        u, J, d, k, c = self.u, self.J, self.d, self.k, self.c
        ctrl_a, ctrl_b, ctrl_c, ctrl_d = self.ctrl_a, self.ctrl_b, self.ctrl_c, self.ctrl_d
        j_comp, j_top, mon = self.j_comp, self.J[0], self.monitored
        clip = modes[0]
        held = self.tau_hi if clip == CLIP_HIGH else self.tau_lo if clip == CLIP_LOW else None
        terms: list[Any] = [None]
        for j in range(1, n):
            branch = self.branch[j]
            if branch is None:
                terms.append(None)
            elif modes[j] == STICK:
                terms.append(_HELD)
            else:
                terms.append((branch, self.scale[j], modes[j]))

        def f(t: float, y: np.ndarray) -> list[float]:
            v = y.tolist()
            w = v[w0:w0 + n]
            z = v[z0:z0 + m]
            tau = [k[i] * v[i] + c[i] * (w[i + 1] - w[i]) for i in range(n - 1)]
            out = [w[i + 1] - w[i] for i in range(n - 1)]
            top_spring = tau[0] if n > 1 else 0.0
            sig = (u, w[0], -top_spring, w[mon])
            if held is None:
                torque = 0.0
                for q, g in ctrl_c:
                    torque += g * z[q]
                for q, g in ctrl_d:
                    torque += g * sig[q]
                if j_comp:
                    torque = ((j_top * torque + j_comp * (top_spring - d[0] * w[0]))
                              / (j_top - j_comp))
            else:
                torque = held
            for j in range(n):
                term = terms[j]
                if term is _HELD:
                    out.append(0.0)
                    continue
                t_app = -d[j] * w[j]
                if j == 0:
                    t_app += torque
                if j < n - 1:
                    t_app += tau[j]
                if j > 0:
                    t_app -= tau[j - 1]
                if term is not None:
                    branch, scale, mode = term
                    t_app -= scale * branch(w[j], mode)
                out.append(t_app / J[j])
            for i in range(m):
                acc = 0.0
                for q, g in ctrl_a[i]:
                    acc += g * z[q]
                for q, g in ctrl_b[i]:
                    acc += g * sig[q]
                out.append(acc)
            out.append(w[0])
            return out
        return f

    # -- modes and transitions ------------------------------------------------------------
    def rest_mode(self, j: int, y: Any) -> int:
        """Mode of friction element j at zero speed: stick if the static interval holds."""
        neg, pos = self.limits[j]
        t_app = self.applied(j, y)
        if t_app > pos:
            return SLIP_POS
        if t_app < -neg:
            return SLIP_NEG
        return STICK

    def initial_modes(self, y: Any, modes0: Sequence[int] | None) -> list[int]:
        """Given modes, or (INFER) slip in the direction of the speed, or the rest rule (a
        controlled top: the given clip mode, or the one its demand calls for)."""
        modes = []
        for j in range(self.n):
            w = float(y[self.w0 + j])
            given = INFER if modes0 is None else int(modes0[j])
            if j == 0 and self.controlled:
                modes.append(given if given in (SLIP_POS, CLIP_HIGH, CLIP_LOW)
                             else self.clip_mode(y))
            elif self.branch[j] is None or (j == 0 and self.kinematic):
                modes.append(SLIP_POS if w >= 0 else SLIP_NEG)
            elif given != INFER:
                modes.append(given)
            elif w != 0.0:
                modes.append(SLIP_POS if w > 0 else SLIP_NEG)
            else:
                modes.append(self.rest_mode(j, y))
        return modes

    def guards(self, modes: Sequence[int]) -> list[tuple[Callable[..., float], int, int | None]]:
        """Terminal events ``(g, inertia, mode after)`` of the current modes (``None``: the
        speed reached zero, the rest rule decides); a controlled top's clip guards first."""
        out: list[tuple[Callable[..., float], int, int | None]] = []
        if self.controlled:
            hi, lo, clip = self.tau_hi, self.tau_lo, modes[0]

            def to_high(t: float, y: np.ndarray) -> float:
                return hi - self.demand(y)

            def to_low(t: float, y: np.ndarray) -> float:
                return self.demand(y) - lo

            def from_high(t: float, y: np.ndarray) -> float:
                return self.demand(y) - hi

            def from_low(t: float, y: np.ndarray) -> float:
                return lo - self.demand(y)
            if clip == CLIP_HIGH:
                out.append((from_high, 0, SLIP_POS))
            elif clip == CLIP_LOW:
                out.append((from_low, 0, SLIP_POS))
            else:
                out += [(to_high, 0, CLIP_HIGH), (to_low, 0, CLIP_LOW)]
        for j in self.friction:
            mode = modes[j]
            if mode != STICK:
                idx = self.w0 + j

                def speed_zero(t: float, y: np.ndarray, idx: int = idx, m: int = mode) -> float:
                    return m * y[idx]
                out.append((speed_zero, j, None))
                continue
            neg, pos = self.limits[j]

            def break_pos(t: float, y: np.ndarray, j: int = j, pos: float = pos) -> float:
                return pos - self.applied(j, y)

            def break_neg(t: float, y: np.ndarray, j: int = j, neg: float = neg) -> float:
                return self.applied(j, y) + neg
            out.append((break_pos, j, SLIP_POS))
            out.append((break_neg, j, SLIP_NEG))
        for g, _, _ in out:
            g.terminal = True  # type: ignore[attr-defined]
            g.direction = -1  # type: ignore[attr-defined]
        return out

    def extremum_events(self, modes: Sequence[int]) -> list[tuple[Callable[..., float], int]]:
        """Non-terminal events on the accelerations of the moving inertias."""
        out: list[tuple[Callable[..., float], int]] = []
        for j in range(self.n):
            if (j == 0 and self.kinematic) or (self.branch[j] is not None
                                               and modes[j] == STICK):
                continue

            def acc(t: float, y: np.ndarray, j: int = j, m: int = modes[j]) -> float:
                return self.acceleration(j, y, m)
            acc.terminal = False  # type: ignore[attr-defined]
            acc.direction = 0  # type: ignore[attr-defined]
            out.append((acc, j))
        return out


@dataclass
class ScipyRun:
    """What :func:`integrate` returns."""

    x: np.ndarray  # final twists, speeds and controller states (2N - 1 + M)
    theta_top: float  # angle of the top at the end [rad], from 0 at the start
    modes: tuple[int, ...]
    t_final: float
    event_times: np.ndarray
    event_info: np.ndarray  # rows (inertia, from, to)
    extrema_times: np.ndarray
    extrema_values: np.ndarray
    extrema_info: np.ndarray  # rows (inertia, MAXIMUM / MINIMUM)
    nfev: int
    segments: int
    t_out: np.ndarray = field(default_factory=lambda: np.empty(0))
    states_out: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))


def integrate(system: Parameters | Rig, u: float, t_end: float, x0: Any = None, *,
              method: str = "DOP853", rtol: float = 1e-9, atol: float = 1e-12,
              t_eval: Any = None, modes0: Sequence[int] | None = None,
              record_extrema: bool = False, max_zero_duration: int = 50) -> ScipyRun:
    """Integrate the event-driven chain from x0 (twists, then speeds, then a controlled
    drive's controller states; default rest) over [0, t_end] [s] with ``solve_ivp(method)``
    and restarts at every mode change.

    ``t_eval`` asks for samples (sorted times in [0, t_end]); ``modes0`` gives the starting
    modes (``INFER`` = 2 for any element: choose from the speed and the rest rule).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, not {method!r}")
    model = ChainModel(system, u)
    nx = 2 * model.n - 1 + model.m  # the states but the top angle
    y = np.zeros(nx + 1)
    if x0 is not None:
        y[:nx] = np.asarray(x0, dtype=float)
    if model.kinematic:
        y[model.w0] = model.u
    modes = model.initial_modes(y, modes0)
    for j in model.friction:
        if modes[j] == STICK:
            y[model.w0 + j] = 0.0
    t = 0.0
    ev_t: list[float] = []
    ev_info: list[tuple[int, int, int]] = []
    ex_t: list[float] = []
    ex_v: list[float] = []
    ex_i: list[tuple[int, int]] = []
    samples_t: list[np.ndarray] = []
    samples_y: list[np.ndarray] = []
    t_eval = None if t_eval is None else np.asarray(t_eval, dtype=float)
    end_asked = t_eval is not None and bool(np.any(t_eval == t_end))
    nfev = segments = zero_duration = 0
    first_step: float | None = None
    while t < t_end:
        guards = model.guards(modes)
        extrema = model.extremum_events(modes) if record_extrema else []
        events = [g for g, _, _ in guards] + [g for g, _ in extrema]
        te = None
        if t_eval is not None:  # this segment's samples (t_end last, for the final state)
            later = t_eval[(t_eval >= t) if segments == 0 else (t_eval > t)]
            te = np.unique(np.append(later[later <= t_end], t_end))
        # after a reversal the element's speed guard starts at exactly zero: a first step long
        # enough for the speed to swing back would report a root at the segment's start (a
        # spurious zero-duration event, repeated forever), so the first step is short then
        extra = {} if first_step is None else {"first_step": first_step}
        sol = solve_ivp(model.field(modes), (t, t_end), y, method=method, rtol=rtol,
                        atol=atol, events=events or None, t_eval=te, **extra)
        first_step = None
        nfev += sol.nfev
        segments += 1
        if sol.status == -1:
            raise RuntimeError(f"solve_ivp failed at t = {sol.t[-1]:.9g} s: {sol.message}")
        if te is not None:
            keep = sol.t < t_end if sol.status == 0 and not end_asked else sol.t <= t_end
            samples_t.append(sol.t[keep])
            samples_y.append(sol.y[:, keep].T)
        for k, (_, j) in enumerate(extrema):
            mode = modes[j]
            for t_e, y_e in zip(sol.t_events[len(guards) + k],
                                sol.y_events[len(guards) + k], strict=True):
                if t_e == t:  # an acceleration that starts at zero (released from stick,
                    continue  # T_app = s T_hi = s T_f(0+)) is a mode change, not an extremum
                # the sign of the acceleration just after the root: a minimum if it rises
                f = np.asarray(model.field(modes)(t_e, y_e))
                later_acc = model.acceleration(j, y_e + 1e-7 * f, mode)
                ex_t.append(float(t_e))
                ex_v.append(float(y_e[model.w0 + j]))
                ex_i.append((j, MINIMUM if later_acc > 0 else MAXIMUM))
        if sol.status == 0:
            y = sol.y[:, -1].copy()
            t = t_end
            break
        hit = next(k for k in range(len(guards)) if sol.t_events[k].size)
        _, j, to = guards[hit]
        t_hit = float(sol.t_events[hit][0])
        zero_duration = zero_duration + 1 if t_hit == t else 0
        if zero_duration > max_zero_duration:
            raise RuntimeError(f"chattering: {zero_duration} mode changes at t = {t:.9g} s")
        t, y = t_hit, sol.y_events[hit][0].copy()
        old = modes[j]
        if to is None:  # the speed reached zero: stick, or reverse
            y[model.w0 + j] = 0.0
            to = model.rest_mode(j, y)
            if to != STICK:  # a reversal: its speed guard starts at zero (see above)
                first_step = min(1e-9 * max(1.0, abs(t)), 0.5 * (t_end - t))
        modes[j] = to
        ev_t.append(t)
        ev_info.append((j, old, to))
    order = np.argsort(ex_t, kind="stable")  # in time (they were found per event function)
    t_out = np.concatenate(samples_t) if samples_t else np.empty(0)
    states_out = np.concatenate(samples_y) if samples_y else np.empty((0, nx + 1))
    return ScipyRun(
        x=y[:nx].copy(), theta_top=float(y[nx]), modes=tuple(modes),
        t_final=t, event_times=np.array(ev_t),
        event_info=np.array(ev_info, dtype=np.int32).reshape(-1, 3),
        extrema_times=np.array(ex_t)[order], extrema_values=np.array(ex_v)[order],
        extrema_info=np.array(ex_i, dtype=np.int32).reshape(-1, 2)[order], nfev=nfev,
        segments=segments, t_out=t_out, states_out=states_out)


class ScipyFlow:
    """``stickslip.simulation.flow.Flow`` (``evolve`` and ``vector_field``) on
    :func:`integrate`, so that stickslip's own algorithms (steady states, sweeps) can run on
    the scipy baseline. Constant input only.

    Parameters
    ----------
    system : Parameters or Rig
    u : float
    options : SolverOptions, optional
        rtol and atol are used (default rtol 1e-10, atol 1e-12, as Flow).
    method : {"RK45", "DOP853"}
    """

    method = "RK45"

    def __init__(self, system: Parameters | Rig, u: float, options: Any = None, *,
                 method: str | None = None) -> None:
        self.params = self.system = system
        self.u = float(u)
        self.rtol = 1e-10 if options is None else options.rtol
        self.atol = 1e-12 if options is None else options.atol
        if method is not None:
            self.method = method
        self.chain = ChainModel(system, self.u)
        self.signal = type("Signal", (), {"values": np.array([self.u])})()
        # the layout only (sizes, indices, which inertias have friction), which the steady-
        # state algorithm reads; the integration stays scipy's
        from stickslip.model import CompiledModel
        from stickslip.system import as_rig

        self.rig = as_rig(system)
        self.model = CompiledModel.of(self.rig)

    @classmethod
    def using(cls, method: str) -> type[ScipyFlow]:
        """This class with another solve_ivp method (to stand in for Flow by name)."""
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, not {method!r}")
        return type(f"ScipyFlow{method}", (cls,), {"method": method})

    def vector_field(self, x: Any, modes: Any = None) -> np.ndarray:
        """dx/dt (twists and speeds) at x in the given (or inferred) modes."""
        y = np.append(np.asarray(x, dtype=float), 0.0)
        modes = self.chain.initial_modes(y, modes)
        return np.asarray(self.chain.field(modes)(0.0, y))[:-1]

    def evolve(self, x0: Any, T: float, *, record_extrema: bool = False,
               modes0: Any = None, **_: Any) -> Any:
        """phi_T(x0) as a ``stickslip.simulation.flow.FlowResult``."""
        from stickslip.simulation.flow import FlowResult

        run = integrate(self.system, self.u, T, x0, method=self.method, rtol=self.rtol,
                        atol=self.atol, modes0=modes0, record_extrema=record_extrema)
        return FlowResult(run.x, run.modes, None, None, run.event_times, run.event_info,
                          run.extrema_times, run.extrema_values, run.extrema_info,
                          {"rhs_evaluations": run.nfev}, run.theta_top)
