"""The controlled drive (issue 15): a top drive under a linear speed controller.

Reference values are independent of the integrator: closed forms of the linear closed loop
(second-order responses, clipped phases of a single inertia, the steady state of the integral
action), the tuning rules as printed in ``stickslip.control.controllers`` (Kyllingstad &
Nessjoen 2009; Dwars 2015), and central finite differences of the flow (which never use the
variational equations, the saltation jumps or the compiled Jacobian they check).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq, linear_sum_assignment

from helpers import chain_jacobian_by_hand
from stickslip import Rig, simulate
from stickslip.analysis.chain import Chain
from stickslip.analysis.periodic import find_periodic_orbit, periodic_orbit_from_simulation
from stickslip.control import Controller, pipe_impedance
from stickslip.errors import ConvergenceError, InputError, ParameterError
from stickslip.friction import StribeckFriction
from stickslip.model import CompiledModel
from stickslip.rig import Drive, Inertia, Spring
from stickslip.simulation.flow import Flow
from stickslip.simulation.options import SolverOptions
from stickslip.vocabulary import Mode

TOPDRIVE = "oilwell-4dof-topdrive"
#: the rig's 5 1/2 in x 4.778 in pipe [m] and steel (G = 79.3 GPa, rho = 7850 kg/m^3):
#: Z = I_p sqrt(G rho), I_p = pi (D^4 - d^4) / 32, evaluated here independently of the package
Z_TOPDRIVE = math.pi * (0.1397 ** 4 - 0.121361 ** 4) / 32.0 * math.sqrt(79.3e9 * 7850.0)
J_TD = 930.0  # the rotary table / top drive of oilwell-4dof [kg m^2/rad] (docs/rigs.md)


def _with_controller(rig: Rig, controller: Controller, **drive_changes) -> Rig:
    return dataclasses.replace(rig, drive=dataclasses.replace(rig.drive, controller=controller,
                                                              **drive_changes))


def _topdrive(kind: str) -> Rig:
    rig = Rig.builtin(TOPDRIVE)
    return rig if kind == "stiff" else _with_controller(rig, Controller(kind))


def _balance_topdrive(omega: float) -> float:
    """F(omega) [N m] of oilwell-4dof written out (docs/rigs.md): table damping 425, bit damping
    50, bit Stribeck law W R (mu_c + (mu_s - mu_c) exp(-gamma_b omega)) with W = 97347 N,
    R = 0.155575 m, mu_s = 0.8, mu_c = 0.5, gamma_b = 0.9 s/rad."""
    return 425.0 * omega + 50.0 * omega + 97347.0 * 0.155575 * (
        0.5 + 0.3 * math.exp(-0.9 * omega))


def _match(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pair two sets of eigenvalues by minimal total distance."""
    rows, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return a[rows], b[cols]


# -- 1. closed-loop equilibria ---------------------------------------------------------------
@pytest.mark.parametrize("kind", ["stiff", "soft", "ztorque"])
@pytest.mark.parametrize("omega", [2.0, 10.0])
def test_closed_loop_equilibrium_and_its_eigenvalues_by_simulation(kind, omega):
    rig = _topdrive(kind)
    chain = Chain(rig)
    model = chain.model
    x = chain.state(omega)
    u = chain.input_at(omega)
    # integral action on the speed error: the set-point of an equilibrium is its speed
    assert u == pytest.approx(omega, rel=1e-14, abs=0.0)
    # the vector field vanishes, relative to the size of its terms (|J| |x|)
    jac = chain.equilibrium_jacobian(omega)
    terms = np.abs(jac) @ np.abs(x) + 1.0
    assert np.all(np.abs(model.vector_field(x, u)) <= 1e-12 * terms)
    # the state in closed form: every speed omega, spring i carries the loads below it, the
    # motor supplies F(omega) with the integral state K_i z = F (the error is 0)
    F = _balance_topdrive(omega)
    bit = 50.0 * omega + 97347.0 * 0.155575 * (0.5 + 0.3 * math.exp(-0.9 * omega))
    k = (698.063, 1080.0, 907.48)
    np.testing.assert_allclose(x[:3], [-bit / k[0], -bit / k[1], -bit / k[2]], rtol=1e-12)
    np.testing.assert_allclose(x[3:7], omega, rtol=0, atol=0)
    k_i = {"stiff": 5.0 * J_TD, "soft": (2.0 * math.pi * 0.2) ** 2 * J_TD,
           "ztorque": 5.0 * J_TD}[kind]
    assert x[7] == pytest.approx(F / k_i, rel=1e-12)
    assert model.torque_demand(x, u) == pytest.approx(F, rel=1e-12)
    if kind == "ztorque":  # high-pass state = the top torque F - L_table, low-pass output 0
        assert x[8] == pytest.approx(F - 425.0 * omega, rel=1e-12)
        assert abs(x[9]) < 1e-9
    # the batched Jacobians of a branch are the same matrix
    np.testing.assert_allclose(chain.equilibrium_jacobians([omega])[0], jac, rtol=1e-12,
                               atol=1e-12 * np.abs(jac).max())

    # finite differences of the flow over dt approximate expm(J dt): perturb each component
    # by h, simulate dt with tight tolerances, difference (no variational equations involved)
    dt = 0.02
    n = x.size
    scale = np.maximum(1.0, np.abs(x))
    phi = np.empty((n, n))
    for i in range(n):
        h = 1e-3 * scale[i]
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        plus = simulate(rig, u, dt, x0=xp, rate=None, rtol=1e-13, atol=1e-13).x_final
        minus = simulate(rig, u, dt, x0=xm, rate=None, rtol=1e-13, atol=1e-13).x_final
        phi[:, i] = (plus - minus) / (2.0 * h)
    expected = scipy.linalg.expm(jac * dt)
    # in states scaled to their size (the ztorque filter states are in N m, ~1e4)
    scaled = np.diag(1.0 / scale)
    diff = scaled @ (phi - expected) @ np.diag(scale)
    assert np.abs(diff).max() <= 1e-7 * np.abs(scaled @ expected @ np.diag(scale)).max()
    # the eigenvalues: log(eig(Phi)) / dt against those of Chain (|Im lambda| dt << pi)
    from_flow, from_chain = _match(np.log(np.linalg.eigvals(phi).astype(complex)) / dt,
                                   chain.eigenvalues(omega))
    np.testing.assert_allclose(from_flow, from_chain, rtol=1e-5)


# -- 1b. every controller option in the closed loop of a four-inertia string ------------------
def _ztorque_step_response(t, TF, T_hp, T_lp, k_p, k_i, impedance):
    """ZTorque's states and demand after a unit step of the top torque tau_p (1 N m) from
    z = 0, in closed form from the law of the module docstring (high-pass tau_p - x_hp with
    x_hp' = (tau_p - x_hp) / T_hp, then low-pass x_lp' = (tau_hp - x_lp) / T_lp, integral of
    e = -TF x_lp / Z, demand K_p e + K_i int e):
    x_hp = 1 - exp(-t/T_hp), x_lp = T_hp (exp(-t/T_hp) - exp(-t/T_lp)) / (T_hp - T_lp),
    int e = -(TF/Z) T_hp (T_hp (1 - exp(-t/T_hp)) - T_lp (1 - exp(-t/T_lp))) / (T_hp - T_lp)."""
    g = TF / impedance
    e_hp, e_lp = np.exp(-t / T_hp), np.exp(-t / T_lp)
    x_hp = 1.0 - e_hp
    x_lp = T_hp * (e_hp - e_lp) / (T_hp - T_lp)
    integral = -g * T_hp * (T_hp * (1.0 - e_hp) - T_lp * (1.0 - e_lp)) / (T_hp - T_lp)
    return np.array([integral, x_hp, x_lp]), k_i * integral - k_p * g * x_lp


@pytest.mark.parametrize("T_hp, TF, T_lp", [(15.0, 0.25, 0.005), (15.0, 0.3, 0.01),
                                            (40.0, 0.25, 0.02)])
def test_ztorque_filter_step_response_is_the_closed_form_for_its_time_constants(T_hp, TF, T_lp):
    """The state-space realisation of ZTorque (Controller.state_space, what the compiled model
    and the chain both use) stepped by tau_p = 1 N m: its states z(t) = int_0^t expm(A s) ds B
    (the matrix exponential of the augmented system) against the closed form of the law
    (:func:`_ztorque_step_response`) at t = 5 ms to 60 s, to 1e-12; at t = T_hp the
    high-pass state is 1 - 1/e = 0.632121 (at 15 s for T_hp = 15 s). The mistake it
    catches: a filter built from the default time constant (T_hp = 20 s, T_lp = 5 ms) or
    factor (TF = 0.25) whatever the controller was given; every other ZTorque test uses the
    defaults."""
    controller = Controller("ztorque", TF=TF, T_hp=T_hp, T_lp=T_lp)
    a, b, c, d, j_comp = controller.state_space(J_TD, Z_TOPDRIVE)
    k_p, k_i = 50.0 * Z_TOPDRIVE, 5.0 * J_TD  # the stiff rule (module docstring)
    assert j_comp == 0.0 and d[2] == 0.0  # the top torque acts through the filters only
    m = a.shape[0]
    augmented = np.zeros((m + 1, m + 1))
    augmented[:m, :m] = a
    augmented[:m, m] = b[:, 2]  # the top-torque column
    for t in (0.005, 0.02, 1.0, T_hp, 60.0):
        z = scipy.linalg.expm(augmented * t)[:m, m]
        expected, demand = _ztorque_step_response(t, TF, T_hp, T_lp, k_p, k_i, Z_TOPDRIVE)
        np.testing.assert_allclose(z, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max(),
                                   err_msg=f"ZTorque states at t = {t} s")
        assert c @ z == pytest.approx(demand, rel=1e-11, abs=1e-12 * abs(k_p * TF / Z_TOPDRIVE))
    z_hp = scipy.linalg.expm(augmented * T_hp)[1, m]
    assert z_hp == pytest.approx(1.0 - math.exp(-1.0), rel=1e-12)  # 0.632121 at t = T_hp


def _law_by_hand(controller: Controller) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                   np.ndarray, float]:
    """(A, B, C, D, J_comp) of a controller on the signals (setpoint, top speed, top torque,
    bit speed), written out here from the module docstring's table (Kyllingstad & Nessjoen
    2009; Dwars 2015) with Z = Z_TOPDRIVE and J_TD = 930, not from Controller.state_space."""
    kind, z = controller.kind, Z_TOPDRIVE
    if kind == "linear":
        cols = [("setpoint", "top_speed", "top_torque", "bit_speed").index(s)
                for s in controller.inputs]
        a = np.array(controller.A, dtype=float)
        b = np.zeros((a.shape[0], 4))
        b[:, cols] = np.array(controller.B, dtype=float)
        d = np.zeros(4)
        d[cols] = np.array(controller.D, dtype=float)[0]
        return a, b, np.array(controller.C, dtype=float)[0], d, 0.0
    j_comp = controller.J_comp if kind == "soft" else 0.0
    rule_p, rule_i = ((4.0 * z, (2.0 * math.pi * controller.f_t) ** 2 * (J_TD - j_comp))
                      if kind == "soft" else (50.0 * z, 5.0 * J_TD))
    k_p = rule_p if controller.K_p is None else controller.K_p
    k_i = rule_i if controller.K_i is None else controller.K_i
    d = np.array([k_p, -k_p, 0.0, 0.0])  # K_p (omega_sp - omega_TD)
    if kind != "ztorque":  # z' = omega_sp - omega_TD, demand K_p e + K_i z (+ J_comp w')
        return np.zeros((1, 1)), np.array([[1.0, -1.0, 0.0, 0.0]]), np.array([k_i]), d, j_comp
    g, hp, lp = controller.TF / z, controller.T_hp, controller.T_lp
    # (int e, x_hp, x_lp): e = omega_sp - omega_TD - g x_lp, x_hp' = (tau_p - x_hp) / T_hp,
    # x_lp' = ((tau_p - x_hp) - x_lp) / T_lp
    a = np.array([[0.0, 0.0, -g], [0.0, -1.0 / hp, 0.0], [0.0, -1.0 / lp, -1.0 / lp]])
    b = np.array([[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0 / hp, 0.0], [0.0, 0.0, 1.0 / lp, 0.0]])
    return a, b, np.array([k_i, 0.0, -k_p * g]), d, 0.0


def _closed_loop_by_hand(rig: Rig, omega: float) -> np.ndarray:
    """The closed-loop Jacobian at the equilibrium of speed omega: the string from Newton's
    law (helpers.chain_jacobian_by_hand), the measured signals linearised (top speed omega_1,
    top torque tau_p = -(k_1 alpha_1 + c_1 (omega_2 - omega_1)), bit speed omega_4), the
    controller of :func:`_law_by_hand` and the top's (J_TD - J_comp) omega_1' = C z + D m -
    (table damping) omega_1 - tau_p."""
    mech = chain_jacobian_by_hand(rig, omega)
    n = rig.n
    a, b, c, d, j_comp = _law_by_hand(rig.drive.controller)
    size, m = mech.shape[0], a.shape[0]
    signals = np.zeros((4, size))  # d(signal)/d(state); the set-point is not a state
    top, bit = n - 1, 2 * n - 2
    spring = rig.springs[0]
    signals[1, top] = 1.0
    signals[2, 0], signals[2, top + 1], signals[2, top] = -spring.k, -spring.c, spring.c
    signals[3, bit] = 1.0
    out = np.zeros((size + m, size + m))
    out[:size, :size] = mech
    out[size:, :size] = b @ signals
    out[size:, size:] = a
    row = np.zeros(size + m)
    row[:size] = mech[top] * J_TD + d @ signals  # string, table damping and D m
    row[size:] = c
    out[top] = row / (J_TD - j_comp)
    return out


LOOPS = {
    "stiff": Controller("stiff"),
    "pi": Controller("pi", K_p=15_000.0, K_i=3_000.0),
    "soft": Controller("soft", f_t=0.3, J_comp=100.0),
    "soft-K_p": Controller("soft", K_p=900.0, f_t=0.25),
    "ztorque-15s": Controller("ztorque", TF=0.3, T_hp=15.0, T_lp=0.01),
    "ztorque-K_i": Controller("ztorque", K_i=2_000.0, T_hp=15.0),
    # integral action on the speed error, a filtered bit speed and a top-torque feedthrough
    "linear": Controller("linear", A=[[0.0, 0.0], [0.0, -2.0]],
                         B=[[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 2.0]],
                         C=[[5.0 * J_TD, -300.0]],
                         D=[[50.0 * Z_TOPDRIVE, -50.0 * Z_TOPDRIVE, 0.05, 0.0]],
                         inputs=("setpoint", "top_speed", "top_torque", "bit_speed"),
                         downhole=True),
}


@pytest.mark.parametrize("name", list(LOOPS))
def test_closed_loop_jacobian_of_every_controller_option_is_newtons_law(name):
    """The closed-loop Jacobian of oilwell-4dof under every controller kind, with options
    away from their defaults (gains given over the rules, f_t, J_comp, TF, T_hp, T_lp, a
    linear law on all four signals), at set-points 2 and 10 rad/s: the compiled one
    (Chain.equilibrium_jacobian) and the batched one (Chain.equilibrium_jacobians) against the
    matrix assembled here from Newton's law and the controllers' laws as published
    (:func:`_closed_loop_by_hand`), to 1e-11 entry by entry. The mistakes it catches: an
    option ignored for its default (ZTorque's T_hp, the SoftTorque f_t or J_comp, a given gain
    replaced by its rule), a signal read from the wrong state."""
    rig = _with_controller(Rig.builtin(TOPDRIVE), LOOPS[name])
    chain = Chain(rig)
    for omega in (2.0, 10.0):
        expected = _closed_loop_by_hand(rig, omega)
        scale = np.abs(expected).max()
        for what, jac in (("compiled", chain.equilibrium_jacobian(omega)),
                          ("batched", chain.equilibrium_jacobians([omega])[0])):
            np.testing.assert_allclose(jac, expected, rtol=1e-11, atol=1e-14 * scale,
                                       err_msg=f"{what} Jacobian of {name} at {omega} rad/s")


def test_ztorque_closed_loop_eigenvalues_move_with_T_hp():
    """ZTorque's slow filter mode sits near -1/T_hp: the closed-loop eigenvalues at T_hp = 15 s
    and 20 s (the default) differ, and each set is that of the matrix of
    :func:`_closed_loop_by_hand` with its own T_hp. A filter built from the default time
    constant gives the same eigenvalues for both."""
    spectra = {}
    for t_hp in (15.0, 20.0):
        rig = _with_controller(Rig.builtin(TOPDRIVE), Controller("ztorque", T_hp=t_hp))
        chain = Chain(rig)
        spectra[t_hp] = chain.eigenvalues(2.0)
        by_hand = np.linalg.eigvals(_closed_loop_by_hand(rig, 2.0))
        got, want = _match(spectra[t_hp], by_hand)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    got, want = _match(spectra[15.0], spectra[20.0])
    assert np.max(np.abs(got - want)) > 1e-3  # the filter's mode: ~ -1/15 vs -1/20 1/s


# -- 2. PI on a single inertia: the closed-form second-order response --------------------------
def _second_order(a: float, b: float, c: float, e0: float, de0: float, t: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """e(t), e'(t) of a e'' + b e' + c e = 0 from e(0) = e0, e'(0) = de0 (closed form)."""
    disc = b * b - 4.0 * a * c
    if disc < 0:
        sigma = b / (2.0 * a)
        wd = math.sqrt(-disc) / (2.0 * a)
        p, q = e0, (de0 + sigma * e0) / wd
        env = np.exp(-sigma * t)
        cos, sin = np.cos(wd * t), np.sin(wd * t)
        e = env * (p * cos + q * sin)
        de = env * ((q * wd - sigma * p) * cos - (p * wd + sigma * q) * sin)
        return e, de
    r1 = (-b + math.sqrt(disc)) / (2.0 * a)
    r2 = (-b - math.sqrt(disc)) / (2.0 * a)
    c1 = (de0 - r2 * e0) / (r1 - r2)
    c2 = e0 - c1
    return (c1 * np.exp(r1 * t) + c2 * np.exp(r2 * t),
            c1 * r1 * np.exp(r1 * t) + c2 * r2 * np.exp(r2 * t))


@pytest.mark.parametrize("kind, K_p, K_i, J_comp", [
    ("pi", 3.0, 20.0, 0.0),      # underdamped: (K_p + d)^2 < 4 J K_i
    ("pi", 10.0, 2.0, 0.0),      # overdamped
    ("soft", 3.0, 20.0, 0.5),    # SoftTorque's inertia compensation: J -> J - J_comp
])
def test_pi_step_response_of_a_single_inertia_is_the_closed_form(kind, K_p, K_i, J_comp):
    J, d, u = 2.0, 0.5, 1.5
    rig = Rig("one", (Inertia("top", J, damping=d),), (),
              Drive("controlled", controller=Controller(kind, K_p=K_p, K_i=K_i, J_comp=J_comp),
                    tau_max=1e12, tau_min=-1e12))
    tr = simulate(rig, u, 5.0, rate=100, rtol=1e-12, atol=1e-12)
    assert tr.events == ()
    # J w' = K_p (u - w) + K_i z - d w + J_comp w', z' = u - w, from rest: with e = w - u,
    # (J - J_comp) e'' + (K_p + d) e' + K_i e = 0, e(0) = -u, e'(0) = K_p u / (J - J_comp)
    a = J - J_comp
    e, de = _second_order(a, K_p + d, K_i, -u, K_p * u / a, tr.t)
    w = u + e
    np.testing.assert_allclose(tr.speeds[:, 0], w, rtol=0, atol=1e-7)
    z = (a * de + (K_p + d) * w - K_p * u) / K_i  # the first equation solved for z
    np.testing.assert_allclose(tr.controller[:, 0], z, rtol=0, atol=1e-7)
    tau = J * de + d * w  # Newton on the top: the motor torque
    np.testing.assert_allclose(tr.motor_torque, tau, rtol=0, atol=1e-7 * np.abs(tau).max())


# -- 3. saturation: clip events located exactly --------------------------------------------------
def _clipped(J: float, d: float, u: float, tau: float, w0: float, z0: float, s):
    """w, z a time s into a clipped phase (J w' = tau - d w, z' = u - w), closed form."""
    w_inf = tau / d
    decay = np.exp(-d * s / J)
    w = w_inf + (w0 - w_inf) * decay
    z = z0 + u * s - (w_inf * s + (w0 - w_inf) * (J / d) * (1.0 - decay))
    return w, z


def _first_root(f, lo: float, hi: float) -> float:
    """The first sign change of f on [lo, hi] (a fine scan), refined by Brent's method."""
    grid = np.linspace(lo, hi, 4001)
    values = np.array([f(s) for s in grid])
    k = int(np.flatnonzero(np.sign(values[1:]) != np.sign(values[:-1]))[0])
    return brentq(f, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15)


def test_windup_clips_high_then_low_at_closed_form_times():
    # a PI whose start demand K_p u = 500 N m is above tau_max = 100: clip-high from the start;
    # the integral winds up, the speed overshoots and the demand falls below tau_min = 0
    J, d, u, K_p, K_i, hi, lo = 10.0, 1.0, 10.0, 50.0, 40.0, 100.0, 0.0
    rig = Rig("one", (Inertia("top", J, damping=d),), (),
              Drive("controlled", controller=Controller("pi", K_p=K_p, K_i=K_i), tau_max=hi))

    def demand(w, z):
        return K_p * (u - w) + K_i * z

    # phase 1, clip-high from rest
    t1 = _first_root(lambda s: demand(*_clipped(J, d, u, hi, 0.0, 0.0, s)) - hi, 1e-6, 5.0)
    w1, z1 = _clipped(J, d, u, hi, 0.0, 0.0, t1)

    # phase 2, free: e = w - u solves J e'' + (K_p + d) e' + K_i e = 0 with the torque
    # continuous at the release (J w' = tau_max - d w1)
    def free(w0, tau0, s):
        e, de = _second_order(J, K_p + d, K_i, w0 - u, (tau0 - d * w0) / J, np.asarray(s))
        w = u + e
        return w, (J * de + (K_p + d) * w - K_p * u) / K_i

    t2 = t1 + _first_root(lambda s: demand(*free(w1, hi, s)) - lo, 1e-6, 3.0)
    w2, z2 = free(w1, hi, t2 - t1)
    # phase 3, clip-low (tau_m = 0) until the demand rises back to 0
    t3 = t2 + _first_root(lambda s: demand(*_clipped(J, d, u, lo, w2, z2, s)) - lo, 1e-6, 5.0)
    w3, z3 = _clipped(J, d, u, lo, w2, z2, t3 - t2)

    t_end = 8.0
    tr = simulate(rig, u, t_end, rate=1000, rtol=1e-12, atol=1e-12)
    assert [(e.disc, e.from_mode, e.to_mode) for e in tr.events] == [
        ("top", "clip-high", "slip+"), ("top", "slip+", "clip-low"), ("top", "clip-low", "slip+")]
    np.testing.assert_allclose([e.time for e in tr.events], [t1, t2, t3], rtol=0, atol=1e-9)

    # the dense output against the closed form of the three phases and the last free one
    t = tr.t
    w = np.empty_like(t)
    tau = np.empty_like(t)
    p1, p2, p3, p4 = t < t1, (t >= t1) & (t < t2), (t >= t2) & (t < t3), t >= t3
    w[p1] = _clipped(J, d, u, hi, 0.0, 0.0, t[p1])[0]
    tau[p1] = hi
    w[p2] = free(w1, hi, t[p2] - t1)[0]
    tau[p2] = demand(*free(w1, hi, t[p2] - t1))
    w[p3] = _clipped(J, d, u, lo, w2, z2, t[p3] - t2)[0]
    tau[p3] = lo
    w[p4] = free(w3, lo, t[p4] - t3)[0]
    tau[p4] = demand(*free(w3, lo, t[p4] - t3))
    np.testing.assert_allclose(tr.speeds[:, 0], w, rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr.motor_torque, tau, rtol=0, atol=1e-6)
    # tau_m within its limits everywhere, and the mode of each sample is what its demand says
    assert np.all((tr.motor_torque >= lo) & (tr.motor_torque <= hi))
    v = demand(tr.speeds[:, 0], tr.controller[:, 0])
    mode = tr.modes[:, 0]
    tol = 1e-6
    assert np.all(v[mode == Mode.CLIP_HIGH] >= hi - tol)
    assert np.all(v[mode == Mode.CLIP_LOW] <= lo + tol)
    free_mode = mode == Mode.SLIP_POS
    assert np.all((v[free_mode] >= lo - tol) & (v[free_mode] <= hi + tol))
    assert {int(m) for m in mode} == {Mode.CLIP_HIGH, Mode.SLIP_POS, Mode.CLIP_LOW}


def test_setpoint_step_down_clips_at_tau_min_until_a_closed_form_time():
    # running at the equilibrium of u0 = 10 rad/s (w = u0, K_i z = d u0 = 50 N m); the
    # set-point steps to 2 rad/s at t = 1 s: the demand K_p (2 - 10) + 50 < 0 clips at
    # tau_min = 0 at once, the top coasts down (J w' = -d w) until the demand returns to 0
    J, d, K_p, K_i, hi = 10.0, 5.0, 50.0, 40.0, 100.0
    u0, u1, t_step = 10.0, 2.0, 1.0
    rig = Rig("one", (Inertia("top", J, damping=d),), (),
              Drive("controlled", controller=Controller("pi", K_p=K_p, K_i=K_i), tau_max=hi))
    z0 = d * u0 / K_i

    def demand_after(s):
        w, z = _clipped(J, d, u1, 0.0, u0, z0, s)
        return K_p * (u1 - w) + K_i * z

    t_release = t_step + _first_root(demand_after, 1e-6, 20.0)
    tr = simulate(rig, (np.array([0.0, t_step]), np.array([u0, u1])), 15.0, x0=[u0, z0],
                  rate=200, rtol=1e-12, atol=1e-12)
    assert [(e.from_mode, e.to_mode) for e in tr.events] == [("slip+", "clip-low"),
                                                            ("clip-low", "slip+")]
    assert tr.events[0].time == t_step
    assert tr.events[1].time == pytest.approx(t_release, abs=1e-9)
    clipped = (tr.t > t_step) & (tr.t < t_release)
    np.testing.assert_allclose(tr.speeds[clipped, 0],
                               u0 * np.exp(-d * (tr.t[clipped] - t_step) / J), atol=1e-8)
    assert np.all(tr.motor_torque[clipped] == 0.0)
    assert np.all((tr.motor_torque >= 0.0) & (tr.motor_torque <= hi))
    np.testing.assert_allclose(tr.motor_torque[tr.t < t_step], d * u0, rtol=1e-10)


# -- 4. monodromy of a closed-loop stick-slip cycle -----------------------------------------
CYCLE_SET_POINT = 2.0  # rad/s: oilwell-4dof-topdrive sticks and slips (unstable equilibrium)


def _cycle_rig(case: str) -> Rig:
    base = Rig.builtin(TOPDRIVE)
    if case == "stiff":
        return base
    if case == "clipped":  # limits inside the cycle's torque range (3.3-15.2 kN m unclipped)
        return base.replace_path("drive.tau_max", 13000.0).replace_path("drive.tau_min", 4000.0)
    return _with_controller(base, Controller(case))


@functools.cache
def _cycle(case: str):
    """The steady stick-slip cycle: simulate 400 s from rest, then shoot with the package's
    Newton method (find_periodic_orbit) from the highest late maximum of the bit speed, the
    period guess the time between two such maxima (the cycle has two maxima per period)."""
    rig = _cycle_rig(case)
    flow = Flow(rig, CYCLE_SET_POINT)
    rest = np.zeros(flow.n_x)
    run = flow.evolve(rest, 400.0, record_extrema=True)
    times, values = run.maxima(rig.monitored)
    late = times > 250.0
    times, values = times[late], values[late]
    peaks = times[values >= np.median(values)]
    guess = flow.evolve(rest, float(peaks[-2])).x
    orbit = find_periodic_orbit(rig, CYCLE_SET_POINT, guess, float(peaks[-1] - peaks[-2]))
    return rig, orbit


@pytest.mark.parametrize("case, period", [("stiff", 24.5025), ("clipped", 20.6038),
                                          ("ztorque", 7.5554)])
def test_monodromy_of_a_closed_loop_stick_slip_cycle_matches_finite_differences(case, period):
    rig, orbit = _cycle(case)
    assert orbit.period == pytest.approx(period, abs=1e-3)  # this test's own earlier runs
    assert orbit.sticks and orbit.residual < 1e-9
    flow = Flow(rig, CYCLE_SET_POINT, SolverOptions(rtol=1e-12, atol=1e-12))
    run = flow.evolve_with_monodromy(orbit.x0, orbit.period)
    monodromy = run.monodromy
    if case == "clipped":  # the cycle enters and leaves clip-high once per period
        top = run.event_info[run.event_info[:, 0] == 0][:, 1:].tolist()
        assert sorted(top) == sorted([[Mode.SLIP_POS, Mode.CLIP_HIGH],
                                      [Mode.CLIP_HIGH, Mode.SLIP_POS]])
    # central differences of phi_T over exactly the period (no section, no variational eqs)
    x0 = orbit.x0
    scale = np.maximum(1.0, np.abs(x0))
    fd = np.empty_like(monodromy)
    for i in range(x0.size):
        h = 1e-6 * scale[i]
        xp, xm = x0.copy(), x0.copy()
        xp[i] += h
        xm[i] -= h
        fd[:, i] = (flow.evolve(xp, orbit.period).x - flow.evolve(xm, orbit.period).x) / (2 * h)
    weights = np.diag(1.0 / scale)
    err = np.abs(weights @ (fd - monodromy) @ np.diag(scale)).max()
    assert err <= 1e-4 * np.abs(weights @ monodromy @ np.diag(scale)).max()
    # Floquet: the trivial multiplier 1; the stuck bit's velocity direction collapses, an exact
    # 0 (the fast controller mode, rate about K_p / J_TD = 22 1/s, gives another ~exp(-22 T))
    mult = np.linalg.eigvals(monodromy)
    assert np.min(np.abs(mult - 1.0)) < 1e-6
    assert np.min(np.abs(mult)) < 1e-12
    assert np.min(np.abs(np.linalg.eigvals(fd))) < 1e-6
    np.testing.assert_allclose(np.sort(np.abs(mult))[::-1][:6],
                               np.sort(np.abs(orbit.multipliers))[::-1][:6], rtol=1e-5,
                               atol=1e-9)


def test_orbit_record_of_a_ztorque_cycle_reads_the_speeds_where_they_are():
    # regression: at commit aaeaeaa orbit_from_flow (analysis/periodic.py) took
    # N = (x0.size + 1) // 2, right only for M <= 1 controller states; ztorque has M = 3
    # (x0.size = 10 -> N = 5), so the top's speed was read at x0[4] (the pipe's speed:
    # omega_u_min 0.313 instead of 1.214 rad/s) and the monitor index was 7 (the integral
    # state z) instead of 6 (the bit's speed)
    rig, orbit = _cycle("ztorque")
    bit = CompiledModel.from_rig(rig).omega_index(rig.monitored)
    tr = simulate(rig, CYCLE_SET_POINT, orbit.period, x0=orbit.x0, rate=2000, rtol=1e-12,
                  atol=1e-12)
    assert orbit.omega_l_max == pytest.approx(tr.speeds[:, 3].max(), abs=1e-3)
    assert orbit.monitor == bit, (
        f"PeriodicOrbit.monitor = {orbit.monitor} (x0 = {orbit.x0[orbit.monitor]:.4g}, "
        f"a controller state) but the bit speed is state {bit}")
    assert orbit.omega_u_min == pytest.approx(tr.speeds[:, 0].min(), abs=1e-3), (
        f"omega_u_min = {orbit.omega_u_min:.6g} rad/s, the top's speed over the cycle "
        f"has minimum {tr.speeds[:, 0].min():.6g} (the pipe's speed was read)")


def test_periodic_orbit_from_simulation_finds_the_topdrive_cycle():
    # Regression: the period guess was once the time between the last two maxima of the bit
    # speed, but this stick-slip cycle has two maxima per period (7.18 and 6.40 rad/s, 5.2 s
    # and 19.3 s apart): Newton started from 5.23 s and left the section's domain. The
    # reference is the shooting above, started from the right guess (T = 24.5025 s).
    _, reference = _cycle("stiff")
    try:
        orbit = periodic_orbit_from_simulation(Rig.builtin(TOPDRIVE), CYCLE_SET_POINT,
                                               t_transient=400.0)
    except ConvergenceError as exc:
        pytest.fail(f"periodic_orbit_from_simulation failed on a stable cycle: {exc}")
    assert orbit.period == pytest.approx(reference.period, rel=1e-6)


# -- 5. files and paths ------------------------------------------------------------------------
def _round_trip_rigs() -> dict[str, Rig]:
    base = Rig.builtin(TOPDRIVE)
    linear = Controller("linear", A=[[-1.0, 0.0], [0.5, -2.0]],
                        B=[[1.0, -1.0, 0.0], [0.0, 0.0, 1e-3]], C=[[100.0, 3.0]],
                        D=[[2000.0, -2000.0, 0.1]],
                        inputs=("setpoint", "bit_speed", "top_torque"), downhole=True,
                        check_stable=True)
    return {
        "stiff": base,
        "soft": _with_controller(base, Controller("soft", J_comp=100.0, f_t=0.3)),
        "ztorque": _with_controller(base, Controller("ztorque", TF=0.3, T_hp=15.0)),
        "pi": _with_controller(base, Controller("pi", K_p=1000.0, K_i=500.0), tau_min=-1e3),
        "linear": _with_controller(base, linear),
        "linear-static": _with_controller(base, Controller("linear", D=[[2e4, -2e4]])),
    }


@pytest.mark.parametrize("name", list(_round_trip_rigs()))
def test_controlled_rig_toml_round_trip(name, tmp_path):
    rig = _round_trip_rigs()[name]
    path = tmp_path / f"{name}.toml"
    path.write_text(rig.to_toml_string())
    back = Rig.from_toml(path)
    assert back == rig
    assert back.drive.controller == rig.drive.controller
    # the same compiled model
    a, b = CompiledModel.from_rig(rig), CompiledModel.from_rig(back)
    np.testing.assert_array_equal(a.rf, b.rf)
    np.testing.assert_array_equal(a.ri, b.ri)


def test_drive_pipe_table_gives_the_impedance(tmp_path):
    text = Rig.builtin(TOPDRIVE).to_toml_string()
    head, tail = text.split("[[inertia]]", 1)
    head = "\n".join(line for line in head.splitlines() if not line.startswith("impedance"))
    path = tmp_path / "pipe.toml"
    path.write_text(head + "\n[drive.pipe]\nouter_diameter = 0.1397\n"
                    "inner_diameter = 0.121361\n\n[[inertia]]" + tail)
    rig = Rig.from_toml(path)
    assert rig.drive.impedance == pytest.approx(Z_TOPDRIVE, rel=1e-13)
    assert rig == Rig.builtin(TOPDRIVE)
    # written back as the impedance, read again to the same rig
    again = tmp_path / "again.toml"
    again.write_text(rig.to_toml_string())
    assert Rig.from_toml(again) == rig
    # both the impedance and the pipe: refused, naming the field
    both = tmp_path / "both.toml"
    both.write_text(text.replace("[[inertia]]", "[drive.pipe]\nouter_diameter = 0.1397\n"
                                 "inner_diameter = 0.121361\n\n[[inertia]]", 1))
    with pytest.raises(ParameterError, match="drive.pipe"):
        Rig.from_toml(both)


def test_paths_read_the_tuning_rules_and_f_t_moves_soft_K_i():
    stiff = Rig.builtin(TOPDRIVE)
    assert pipe_impedance(0.1397, 0.121361) == pytest.approx(Z_TOPDRIVE, rel=1e-13)
    assert stiff.get("drive.impedance") == pytest.approx(Z_TOPDRIVE, rel=1e-13)
    assert stiff.get("drive.K_p") == pytest.approx(50.0 * Z_TOPDRIVE, rel=1e-13)
    assert stiff.get("drive.K_i") == pytest.approx(5.0 * J_TD, rel=1e-15)
    assert {"drive.tau_max", "drive.tau_min", "drive.K_p", "drive.K_i"} <= set(stiff.paths())
    ztorque = _with_controller(stiff, Controller("ztorque"))
    assert ztorque.get("drive.K_p") == pytest.approx(50.0 * Z_TOPDRIVE, rel=1e-13)
    assert ztorque.get("drive.TF") == 0.25
    J_comp = 100.0
    soft = _with_controller(stiff, Controller("soft", J_comp=J_comp))
    assert soft.get("drive.K_p") == pytest.approx(4.0 * Z_TOPDRIVE, rel=1e-13)
    assert soft.get("drive.K_i") == pytest.approx((2 * math.pi * 0.2) ** 2 * (J_TD - J_comp),
                                                  rel=1e-13)
    moved = soft.replace_path("drive.f_t", 0.35)
    k_i = (2 * math.pi * 0.35) ** 2 * (J_TD - J_comp)
    assert moved.get("drive.K_i") == pytest.approx(k_i, rel=1e-13)
    assert moved.drive.controller.K_i is None  # still the rule
    # the compiled model uses it: at rest with no twist (T_rest = 0) and z = 1, the demand is
    # (J_TD K_i z) / (J_TD - J_comp) (the inertia compensation solved in closed form)
    model = CompiledModel.from_rig(moved)
    x = np.zeros(model.n_x)
    x[model.controller_slice] = 1.0
    assert model.torque_demand(x, 0.0) == pytest.approx(J_TD * k_i / (J_TD - J_comp),
                                                        rel=1e-13)
    # an explicit gain overrides the rule and survives further changes of f_t
    fixed = moved.replace_path("drive.K_i", 1234.0).replace_path("drive.f_t", 0.1)
    assert fixed.get("drive.K_i") == 1234.0
    assert stiff.replace_path("drive.tau_max", 2e4).drive.tau_max == 2e4
    with pytest.raises(InputError, match="drive.tau_max"):
        stiff.replace_path("drive.tau_max", -1.0)


# -- 6. bad input: one line naming the field -------------------------------------------------
def _stribeck() -> StribeckFriction:
    return StribeckFriction(T_s=1.0, T_c=0.5, omega_s=1.0, delta=1.0, b=0.0)


def _one(**drive) -> dict:
    return {"name": "bad", "drive": drive, "inertia": [{"name": "top", "J": 1.0}]}


BAD_INPUTS = {
    "negative K_p": ("drive.K_p", lambda: Controller("pi", K_p=-1.0, K_i=1.0)),
    "NaN K_i": ("drive.K_i", lambda: Controller("pi", K_p=1.0, K_i=math.nan)),
    "negative rule override": ("drive.K_i", lambda: Controller("stiff", K_i=-5.0)),
    "tau_max 0": ("drive.tau_max", lambda: Drive("controlled", controller=Controller("stiff"),
                                                 tau_max=0.0)),
    "tau_max < 0": ("drive.tau_max", lambda: Drive("controlled",
                                                   controller=Controller("stiff"),
                                                   tau_max=-10.0)),
    "tau_min >= tau_max": ("drive.tau_min", lambda: Drive(
        "controlled", controller=Controller("stiff"), tau_max=10.0, tau_min=10.0)),
    "controller on a torque drive (TOML)": ("drive.controller", lambda: Rig.from_dict(
        _one(kind="torque", controller="pi", K_p=1.0, K_i=1.0))),
    "tau_max on a torque drive (TOML)": ("drive.tau_max", lambda: Rig.from_dict(
        _one(kind="torque", tau_max=10.0))),
    "linear B columns": ("drive.B", lambda: Controller(
        "linear", A=[[-1.0]], B=[[1.0, 2.0, 3.0]], C=[[1.0]], D=[[0.0, 0.0]])),
    "linear D columns": ("drive.D", lambda: Controller(
        "linear", A=[[-1.0]], B=[[1.0, -1.0]], C=[[1.0]], D=[[0.0, 0.0, 1.0]])),
    "linear unstable A": ("drive.A", lambda: Controller(
        "linear", A=[[0.5]], B=[[1.0, -1.0]], C=[[1.0]], D=[[0.0, 0.0]], check_stable=True)),
    "linear unstable A (TOML)": ("drive.A", lambda: Rig.from_dict(_one(
        kind="controlled", tau_max=10.0, controller="linear", A=[[-1.0, 0.0], [0.0, 0.2]],
        B=[[1.0, -1.0], [0.0, 1.0]], C=[1.0, 0.0], D=[0.0, 0.0], check_stable=True))),
    "bit_speed without downhole": ("drive.inputs", lambda: Controller(
        "linear", A=[[-1.0]], B=[[1.0, -1.0]], C=[[1.0]], D=[[0.0, 0.0]],
        inputs=("setpoint", "bit_speed"))),
    "pi without K_i": ("drive.K_i", lambda: Controller("pi", K_p=1.0)),
    "pi without K_i (TOML)": ("drive.K_i", lambda: Rig.from_dict(
        _one(kind="controlled", controller="pi", K_p=1.0, tau_max=10.0))),
    "friction on the top drive": ("inertia 'top'.friction", lambda: Rig(
        "bad", (Inertia("top", 1.0, friction=_stribeck()), Inertia("bit", 1.0)),
        (Spring(1.0),), Drive("controlled", controller=Controller("pi", K_p=1.0, K_i=1.0),
                              tau_max=10.0))),
    "J_comp >= J_TD by the rule": ("drive.J_comp", lambda: Rig(
        "bad", (Inertia("top", 1.0),), (), Drive("controlled", controller=Controller(
            "soft", J_comp=2.0), tau_max=10.0, impedance=1.0)).get("drive.K_i")),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_controller_input_is_one_line_naming_the_field(case):
    field, build = BAD_INPUTS[case]
    with pytest.raises(InputError) as info:
        build()
    message = str(info.value)
    assert "\n" not in message
    assert field in message
    if isinstance(info.value, ParameterError):
        assert info.value.field == field


@pytest.mark.parametrize("J_comp", [1.0, 1.2])
def test_soft_J_comp_at_or_above_J_TD_with_given_gains_is_refused(J_comp):
    # Regression: J_comp < J_TD was once checked only when the rule computed K_i; with both
    # gains given the compiled demand (J v + J_comp T_rest) / (J - J_comp) divided by zero
    # (J_comp = J_TD) or flipped the sign of the loop (J_comp > J_TD: the top ran away).
    try:
        rig = Rig("bad", (Inertia("top", 1.0, damping=0.5),), (),
                  Drive("controlled", controller=Controller("soft", K_p=3.0, K_i=20.0,
                                                            J_comp=J_comp),
                        tau_max=1e9, tau_min=-1e9))
        tr = simulate(rig, 1.0, 2.0, raise_on_failure=False)
    except ParameterError as exc:
        assert exc.field == "drive.J_comp" and "\n" not in str(exc)
    except Exception as exc:  # noqa: BLE001 - the old failure was a bare Python error
        pytest.fail(f"soft J_comp = {J_comp} >= J_TD = 1 raised {type(exc).__name__}: "
                    f"{exc} instead of a ParameterError naming drive.J_comp")
    else:
        pytest.fail(f"soft J_comp = {J_comp} >= J_TD = 1 accepted; the closed loop ends "
                    f"at omega = {tr.x_final[0]:.4g} rad/s after 2 s (set-point 1 rad/s)")


def test_rule_without_impedance_is_one_line():
    rig = Rig("noZ", (Inertia("top", 1.0), Inertia("bit", 1.0)), (Spring(1.0),),
              Drive("controlled", controller=Controller("stiff"), tau_max=10.0))
    for call in (lambda: rig.get("drive.K_p"), lambda: simulate(rig, 1.0, 1.0)):
        with pytest.raises(InputError, match="impedance") as info:
            call()
        assert "\n" not in str(info.value)
