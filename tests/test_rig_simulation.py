"""Numerical evidence for the simulation of rigs (issue 13, "Evidence expected").

Every reference below is independent of the code under test: a closed form derived in the
test's docstring, an eigenvalue problem solved by scipy, a limit with a derived convergence
rate, a balance law integrated by quadrature, or a published figure (``../shared/reference/
rigs.md`` §1). Each docstring says which plausible wrong implementation the test catches.

Model conventions used in the derivations (``src/stickslip/_compiled/model.py``): states
x = (alpha_0 .. alpha_{N-2}, omega_0 .. omega_{N-1}) with alpha_i = theta_{i+1} - theta_i,

    J_j omega_j' = T_app,j - s_j T_f,j(omega_j)
    T_app,j = [j = 0] G u - d_j omega_j + k_j alpha_j + c_j (omega_{j+1} - omega_j)
              - k_{j-1} alpha_{j-1} - c_{j-1} (omega_j - omega_{j-1})

with s_j = W R scale; a stuck element has omega_j = 0 exactly while s_j T_lo <= T_app,j <=
s_j T_hi.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import simpson
from scipy.optimize import brentq

from stickslip import (
    AsymmetricCoulombViscousFriction,
    CoulombFriction,
    Parameters,
    StribeckFriction,
    TabulatedFriction,
    simulate,
)
from stickslip.model import CompiledModel
from stickslip.rig import Drive, Inertia, Rig, Spring
from stickslip.simulation.flow import Flow
from stickslip.simulation.options import SolverOptions

TIGHT = {"rtol": 1e-12, "atol": 1e-14}


# -- helpers ------------------------------------------------------------------------------------
def chain(name, inertias, springs, drive="torque"):
    return Rig(name, tuple(inertias), tuple(springs), Drive(drive))


def applied_torques(rig: Rig, twists, speeds, u):
    """T_app,j of every inertia at the samples, written out from the equations of the module
    docstring (numpy, independent of the kernel): shape (n, N)."""
    n = rig.n
    out = np.zeros_like(speeds)
    for j, inertia in enumerate(rig.inertias):
        t = -inertia.damping * speeds[:, j]
        if j == 0 and rig.drive.kind != "speed":
            t = t + rig.drive.gain * u
        if j < n - 1:
            s = rig.springs[j]
            t = t + s.k * twists[:, j] + s.c * (speeds[:, j + 1] - speeds[:, j])
        if j > 0:
            s = rig.springs[j - 1]
            t = t - s.k * twists[:, j - 1] - s.c * (speeds[:, j] - speeds[:, j - 1])
        out[:, j] = t
    return out


def intervals(mask):
    """(start, stop) index pairs of the runs of True in a boolean array (stop exclusive)."""
    padded = np.concatenate([[False], mask, [False]]).astype(int)
    d = np.diff(padded)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


# -- 1. the reference set-up through the rig path ---------------------------------------------
def hand_built_paper_rig(p: Parameters) -> Rig:
    """The reference set-up written out from Table 1 by hand (not via from_parameters)."""
    upper = AsymmetricCoulombViscousFriction(T_s=p.T_su, dT_s=p.dT_su, b=p.b_u, db=p.db_u)
    lower = StribeckFriction(T_s=p.T_sl, T_c=p.T_cl, omega_s=p.omega_sl, delta=p.delta_sl,
                             b=p.b_l)
    return Rig("paper", (Inertia("upper", p.J_u, friction=upper),
                         Inertia("lower", p.J_l, friction=lower)),
               (Spring(p.k_theta),), Drive("voltage", k_m=p.k_m))


@pytest.mark.parametrize("method", ["event", "switch", "smooth"])
@pytest.mark.parametrize("u", [1.0, ([0.0, 60.0, 150.0, 220.0], [1.0, 2.5, 0.3, 1.2])],
                         ids=["constant", "steps"])
def test_reference_setup_through_the_rig_path_equals_the_parameters_path(nominal, method, u):
    """simulate(Rig.from_parameters(p), u, 300) and a rig built by hand from Table 1 reproduce
    simulate(p, u, 300): states to 1e-10 (they run the same arithmetic, so in fact bit for
    bit), the same mode changes at the same times, the same counters, for the three model
    variants, with a constant input (1 V, the paper's stick-slip regime) and with sampled
    steps (zero-order hold, stepping through stick-slip, the stable equilibrium and back).

    Catches: a wrong mapping of Table 1 onto the rig (J_u and J_l or the two laws swapped,
    k_m not the drive gain, the asymmetric upper law's directions swapped), a Parameters path
    and a rig path that diverge (e.g. a kernel cached for one layout), a switch or smooth
    variant that ignores the rig's friction scale or drive gain.
    """
    p = nominal
    reference = simulate(p, u, 300.0, method=method)
    assert reference.success and reference.t.size > 30000
    if method == "event":
        assert len(reference.events) > 20  # stick-slip of the lower disc is in the window
    for rig in (Rig.from_parameters(p), hand_built_paper_rig(p)):
        traj = simulate(rig, u, 300.0, method=method)
        assert traj.success
        np.testing.assert_array_equal(traj.t, reference.t)
        for name in ("twists", "speeds", "angles", "input"):
            np.testing.assert_allclose(getattr(traj, name), getattr(reference, name),
                                       rtol=0, atol=1e-10, err_msg=name)
        np.testing.assert_array_equal(traj.modes, reference.modes)
        np.testing.assert_allclose(traj.x_final, reference.x_final, rtol=0, atol=1e-10)
        assert [(e.disc, e.from_mode, e.to_mode) for e in traj.events] == \
            [(e.disc, e.from_mode, e.to_mode) for e in reference.events]
        np.testing.assert_allclose([e.time for e in traj.events],
                                   [e.time for e in reference.events], rtol=0, atol=1e-10)
        assert traj.counters == reference.counters
        assert traj.names == ("upper", "lower")


def test_from_parameters_gives_back_the_parameters(nominal):
    """Rig.from_parameters(p).to_parameters() == p, and a by-hand rig equals it: the Table 1
    numbers are carried exactly (catches a rounded or swapped field)."""
    rig = Rig.from_parameters(nominal)
    assert rig.to_parameters() == nominal
    assert dataclasses.replace(hand_built_paper_rig(nominal), description=rig.description) == rig


# -- 2. N = 1: one inertia with Coulomb friction under a torque drive ------------------------
J1, TS1, TK1 = 2.5, 3.0, 2.0  # kg m^2/rad, N m, N m


def one_inertia() -> Rig:
    return chain("one", [Inertia("m", J1, friction=CoulombFriction(static=TS1, kinetic=TK1))],
                 [], "torque")


@pytest.mark.parametrize("torque", [4.0, -4.75])
def test_one_inertia_above_breakaway_accelerates_linearly(torque, pair):
    """From rest with |T| > T_s: slip from t = 0 in the direction of T with the constant
    acceleration (T - sgn(T) T_k) / J, so omega(t) = (T - sgn(T) T_k) t / J and theta(t) =
    omega(t) t / 2 (Newton's law with a constant kinetic torque). A polynomial of degree <= 2
    is integrated exactly by the Runge-Kutta scheme: errors are rounding (< 1e-13).

    Catches: a breakaway against the static instead of the kinetic level, a friction torque
    with the wrong sign in slip-, a drive gain other than 1 on a torque drive.
    """
    traj = simulate(one_inertia(), torque, 5.0, rate=100, **TIGHT, options=SolverOptions(pair=pair))
    side = 1 if torque > 0 else -1
    acc = (torque - side * TK1) / J1
    assert traj.events == ()
    assert np.all(traj.modes[:, 0] == side)
    np.testing.assert_allclose(traj.speed("m"), acc * traj.t, rtol=0, atol=1e-13)
    np.testing.assert_allclose(traj.angle("m"), 0.5 * acc * traj.t ** 2, rtol=0, atol=1e-12)


@pytest.mark.parametrize("torque", [2.9, -2.9, 0.0, 3.0])
def test_one_inertia_below_breakaway_stays_exactly_at_rest(torque):
    """|T| <= T_s = 3 N m (the limit included): the static interval holds the torque, the
    inertia stays stuck, speed and angle exactly 0.0, no mode change.

    Catches: a breakaway at the kinetic level (2 N m), a strict inequality at T = T_s, a
    stuck speed that drifts by rounding.
    """
    traj = simulate(one_inertia(), torque, 20.0, rate=50)
    assert traj.events == ()
    assert np.all(traj.modes == 0)
    assert np.all(traj.speeds == 0.0) and np.all(traj.angles == 0.0)


def test_one_inertia_sticks_after_a_torque_step_at_the_predicted_time(pair):
    """T = 4 N m from rest until t1 = 1.3 s, then T2 = 0.5 N m < T_k. Slip phase: omega(t1) =
    (T - T_k) t1 / J; after the step the inertia decelerates at (T_k - T2) / J and reaches
    rest at t_s = t1 + J omega(t1) / (T_k - T2) = 3.0333... s, where |T2| <= T_s holds it:
    stick for good, at the angle theta(t_s) = (T - T_k) t1^2 / (2J) + omega(t1)^2 J /
    (2 (T_k - T2)). Event time to 1e-9 relative (it is located to rounding: 3e-16 measured).

    Catches: no zero-order hold of the input step (the deceleration would start late), a
    stick that is not located (time off by a step), a stuck inertia that creeps.
    """
    t1, T, T2 = 1.3, 4.0, 0.5
    traj = simulate(one_inertia(), ([0.0, t1], [T, T2]), 10.0, rate=100, **TIGHT,
                    options=SolverOptions(pair=pair))
    w1 = (T - TK1) * t1 / J1
    t_stick = t1 + J1 * w1 / (TK1 - T2)
    theta_stick = 0.5 * (T - TK1) * t1 ** 2 / J1 + 0.5 * w1 ** 2 * J1 / (TK1 - T2)
    assert [(e.from_mode, e.to_mode) for e in traj.events] == [("slip+", "stick")]
    assert traj.events[0].time == pytest.approx(t_stick, rel=1e-9)
    after = traj.t > t_stick
    assert np.all(traj.speeds[after] == 0.0) and np.all(traj.modes[after] == 0)
    np.testing.assert_allclose(traj.angles[after, 0], theta_stick, rtol=1e-12)
    slowing = (traj.t > t1) & (traj.t < t_stick)
    np.testing.assert_allclose(traj.speeds[slowing, 0],
                               w1 - (TK1 - T2) * (traj.t[slowing] - t1) / J1, atol=1e-12)


def test_one_inertia_reverses_when_rest_cannot_hold_the_torque(pair):
    """As above with T2 = -3.5 N m (|T2| > T_s): at omega = 0, reached at t_0 = t1 + J
    omega(t1) / (T_k - T2), the static interval cannot hold T2, so the inertia reverses at
    once (slip+ -> slip-, no stick) and then accelerates at (T2 + T_k) / J.

    Catches: a rest rule that always sticks at zero speed.
    """
    t1, T, T2 = 1.3, 4.0, -3.5
    traj = simulate(one_inertia(), ([0.0, t1], [T, T2]), 4.0, rate=100, **TIGHT,
                    options=SolverOptions(pair=pair))
    w1 = (T - TK1) * t1 / J1
    t0 = t1 + J1 * w1 / (TK1 - T2)
    assert [(e.from_mode, e.to_mode) for e in traj.events] == [("slip+", "slip-")]
    assert traj.events[0].time == pytest.approx(t0, rel=1e-9)
    later = traj.t > t0
    np.testing.assert_allclose(traj.speeds[later, 0], (T2 + TK1) * (traj.t[later] - t0) / J1,
                               atol=1e-12)


# -- 3. N = 2: a mass dragged through a spring by an imposed speed (belt stick-slip) ---------
def test_speed_driven_spring_mass_stick_slip_closed_form(pair):
    """The top follows the imposed speed v (speed drive); a spring k joins it to a mass J with
    Coulomb friction (static T_s > kinetic T_k, no viscous part). With alpha = theta_mass -
    theta_top the spring torque on the mass is -k alpha.

    Stick: alpha' = -v, so from rest -k alpha = k v t reaches T_s at t_1 = T_s / (k v).
    Slip: with z = alpha + T_k / k, J z'' = J omega' = -k alpha - T_k = -k z, so z is
    harmonic with w = sqrt(k / J) about the kinetic equilibrium, from z(0) = -D, z'(0) = -v
    (D = (T_s - T_k) / k, tau the time since breakaway):

        z(tau) = -D cos(w tau) - (v / w) sin(w tau)
        omega(tau) = v + z' = v (1 - cos(w tau)) + D w sin(w tau)

    omega = v - R cos(w tau + phi) with R = hypot(v, D w), phi = atan(D w / v): the mass
    is at rest again at w tau + phi = 2 pi - phi, after the slip time (2 pi - 2 phi) / w, with
    z = +D, i.e. -k alpha = 2 T_k - T_s, which the static interval holds: stick. The next
    stick phase lasts until -k alpha is back at T_s: (T_s - (2 T_k - T_s)) / (k v) =
    2 (T_s - T_k) / (k v). The cycle then repeats exactly (the classic belt-driven
    stick-slip oscillator).

    Checked: ten cycles of event times to 1e-9 relative, the slip-phase speed and twist
    against the formulas above to 1e-9, the stuck speed exactly 0, the top exactly at v.

    Catches: a speed drive that does not hold the top at the input, a spring torque with the
    wrong sign on the lower neighbour, a breakaway or stick located at the wrong level.
    """
    k, J, v, T_s, T_k = 4.0, 0.5, 0.7, 3.0, 2.0
    rig = chain("belt", [Inertia("top", 1.0),
                         Inertia("mass", J, friction=CoulombFriction(static=T_s, kinetic=T_k))],
                [Spring(k)], "speed")
    traj = simulate(rig, v, 45.0, rate=200, **TIGHT, options=SolverOptions(pair=pair))
    w = math.sqrt(k / J)
    D = (T_s - T_k) / k
    phi = math.atan(D * w / v)
    t_1 = T_s / (k * v)
    t_slip = (2 * math.pi - 2 * phi) / w
    t_stick = 2 * (T_s - T_k) / (k * v)
    cycle = t_slip + t_stick
    starts = traj.event_times("mass", "slip+")
    stops = traj.event_times("mass", "stick")
    assert starts.size >= 10 and stops.size >= 10
    assert len(traj.events) == starts.size + stops.size
    np.testing.assert_allclose(starts[:10], t_1 + cycle * np.arange(10), rtol=1e-9)
    np.testing.assert_allclose(stops[:10], t_1 + t_slip + cycle * np.arange(10), rtol=1e-9)
    # the whole first cycle sample by sample
    t = traj.t
    assert np.all(traj.speed("top") == v)
    np.testing.assert_allclose(traj.angle("top"), v * t, rtol=1e-12, atol=1e-12)
    stuck = t < t_1
    assert np.all(traj.speed("mass")[stuck] == 0.0)
    np.testing.assert_allclose(traj.twists[stuck, 0], -v * t[stuck], atol=1e-12)
    slip = (t > t_1) & (t < t_1 + t_slip)
    tau = t[slip] - t_1
    z = -D * np.cos(w * tau) - (v / w) * np.sin(w * tau)
    np.testing.assert_allclose(traj.speed("mass")[slip],
                               v * (1 - np.cos(w * tau)) + D * w * np.sin(w * tau), atol=1e-9)
    np.testing.assert_allclose(traj.twists[slip, 0], z - T_k / k, atol=1e-9)
    second_stick = (t > t_1 + t_slip) & (t < t_1 + cycle)
    assert np.all(traj.speed("mass")[second_stick] == 0.0)
    assert np.all(traj.modes[second_stick, 1] == 0)
    np.testing.assert_allclose(traj.twists[second_stick, 0],
                               (T_s - 2 * T_k) / k - v * (t[second_stick] - t_1 - t_slip),
                               atol=1e-9)


# -- 4. natural frequencies of a free chain ----------------------------------------------------
FREE_CHAINS = {
    3: ([1.3, 0.7, 2.1], [5.0, 11.0]),
    4: ([930.0, 2782.25, 750.0, 471.9698], [698.063, 1080.0, 907.48]),  # oilwell-4dof's
    6: ([1.3, 0.7, 2.1, 0.45, 1.6, 0.9], [5.0, 11.0, 3.2, 7.7, 2.4]),
}


def free_chain(n: int) -> tuple[Rig, np.ndarray, np.ndarray]:
    """An undamped frictionless torque-driven chain, its stiffness matrix K (on the angles:
    the chain Laplacian with the spring stiffnesses) and inertia matrix M = diag(J)."""
    Js, ks = FREE_CHAINS[n]
    rig = chain(f"free{n}", [Inertia(f"i{j}", J) for j, J in enumerate(Js)],
                [Spring(k) for k in ks], "torque")
    K = np.zeros((n, n))
    for i, k in enumerate(ks):
        K[np.ix_([i, i + 1], [i, i + 1])] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return rig, K, np.diag(Js)


@pytest.mark.parametrize("n", sorted(FREE_CHAINS))
def test_free_chain_jacobian_has_the_natural_frequencies(n):
    """The undamped frictionless chain (zero input) is linear: M theta'' = -K theta. Its
    natural frequencies are omega_k = sqrt(lambda_k) for the generalized eigenvalues of
    (K, M) (scipy.linalg.eigh; lambda_0 = 0 is the rigid-body mode). In the rig's
    coordinates (N - 1 twists, N speeds) the rigid rotation leaves one zero eigenvalue, so the
    2N - 1 eigenvalues of the Jacobian are 0 and +/- i omega_k, k = 1 .. N - 1: compared to
    1e-10 relative (measured 2e-15).

    Catches: a spring coupling entered with the wrong sign or index (twist i acting on the
    wrong pair), J_j of the wrong inertia, a twist rate omega_i - omega_{i+1}.
    """
    rig, K, M = free_chain(n)
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    assert abs(lam[0]) < 1e-12 * lam[-1] and np.all(lam[1:] > 0)
    omega = np.sqrt(lam[1:])
    model = CompiledModel.from_rig(rig)
    A = model.jacobian(np.zeros(2 * n - 1), 0.0, (1,) * n)
    ev = np.linalg.eigvals(A)
    assert np.max(np.abs(ev.real)) < 1e-10 * omega[-1]
    positive = np.sort(ev.imag[ev.imag > 1e-8 * omega[0]])
    np.testing.assert_allclose(positive, omega, rtol=1e-10)
    np.testing.assert_allclose(np.sort(ev.imag[ev.imag < -1e-8 * omega[0]]), -omega[::-1],
                               rtol=1e-10)
    assert np.sum(np.abs(ev) < 1e-8 * omega[0]) == 1


@pytest.mark.parametrize("n", sorted(FREE_CHAINS))
def test_free_chain_vibrates_in_its_mode_shapes(n, pair):
    """Simulated free vibration: started at rest in the mode shape phi_k of eigh(K, M) (twists
    diff(phi_k)), every inertia follows theta_j(t) = phi_kj cos(omega_k t) exactly (the
    trajectory's top angle is counted from its start, hence the offset phi_k0); started with
    all speeds v and no twist, the chain turns rigidly, theta_j = v t. Compared to 1e-8 of
    the amplitude over 20 s (rtol 1e-12; measured 3e-12 on the 5-inertia version).

    Catches what the Jacobian test cannot: an error in the simulated vector field that the
    variational equations do not share (twist integration, the top angle, the samples).
    """
    rig, K, M = free_chain(n)
    lam, V = scipy.linalg.eigh(K, M)
    t_end = 20.0 * 2 * math.pi / math.sqrt(lam[1])  # 20 periods of the slowest mode
    for k in range(1, n):
        phi = V[:, k] / np.max(np.abs(V[:, k]))
        w = math.sqrt(lam[k])
        x0 = np.concatenate([np.diff(phi), np.zeros(n)])
        traj = simulate(rig, 0.0, t_end, x0=x0, rate=40 * w / (2 * math.pi), **TIGHT,
                        options=SolverOptions(pair=pair))
        c = np.cos(w * traj.t)[:, None]
        s = np.sin(w * traj.t)[:, None]
        np.testing.assert_allclose(traj.angles + phi[0], c * phi, rtol=0, atol=1e-8)
        np.testing.assert_allclose(traj.speeds, -w * s * phi, rtol=0, atol=1e-8 * w)
    v = 0.37
    traj = simulate(rig, 0.0, 10.0, x0=np.concatenate([np.zeros(n - 1), np.full(n, v)]),
                    rate=10, **TIGHT, options=SolverOptions(pair=pair))
    np.testing.assert_allclose(traj.angles, v * traj.t[:, None] * np.ones(n), atol=1e-12)


def test_free_chain_monodromy_is_the_matrix_exponential(pair):
    """For the linear free chain the monodromy over T is expm(A T) (A the Jacobian above)
    with eigenvalues 1 and exp(+/- i omega_k T): the variational equations of Flow integrated
    without any event, to 1e-8 at rtol 1e-12 (measured 2e-8 at rtol 1e-10)."""
    rig, K, M = free_chain(6)
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    A = CompiledModel.from_rig(rig).jacobian(np.zeros(11), 0.0, (1,) * 6)
    T = 3.0
    x0 = np.concatenate([np.linspace(0.1, -0.2, 5), np.linspace(0.3, 0.5, 6)])
    flow = Flow(rig, 0.0, SolverOptions(rtol=1e-12, atol=1e-14, pair=pair))
    res = flow.evolve_with_monodromy(x0, T)
    np.testing.assert_allclose(res.monodromy, scipy.linalg.expm(A * T), rtol=0, atol=1e-8)
    mu = np.linalg.eigvals(res.monodromy)
    expected = np.concatenate([[1.0], np.exp(1j * np.sqrt(lam[1:]) * T),
                               np.exp(-1j * np.sqrt(lam[1:]) * T)])
    for m in expected:
        assert np.min(np.abs(mu - m)) < 1e-8


# -- 5. a very stiff spring acts as a rigid joint ----------------------------------------------
STIFF_LAW = StribeckFriction(T_s=0.3, T_c=0.1, omega_s=0.5, delta=1.5, b=0.02)
SJ1, SJ2, SJ3, SD1, SK, STM = 0.3, 0.2, 0.05, 0.4, 0.1, 0.6


def test_stiff_spring_converges_to_one_inertia_at_rate_one_over_k():
    """Chain top (J1, damping d1, torque drive) -k- mid (J2) -k_s- bit (J3, Stribeck friction)
    against the reduced chain (J1 + J2, damping d1) -k_s- bit (J3): both stick-slip (10 bit
    stick phases in 60 s).

    Derivation of the rate: the stiff spring's twist q = theta_mid - theta_top obeys
    J_r q'' + k q = F(t) with J_r = J1 J2 / (J1 + J2) and F a smooth combination of the slow
    torques, so q = F / k + O(k^-2) on the slow manifold: the angles of the pair differ from
    the rigid body's by O(1/k), and so does the soft spring's torque on the bit; all slow
    quantities (bit speed, event times, the pair's momentum-weighted speed) converge like
    1/k. The fast mode (frequency sqrt(k / J_r)) would add an O(k^-1/2) velocity oscillation;
    it is not excited by the bit's events (the forces on the pair are continuous in time) and
    starting from q0 = J2 T_m / ((J1 + J2) k), the twist that gives both inertias the rigid
    body's initial acceleration T_m / (J1 + J2), removes it at t = 0.

    Checked for k = 1e2 .. 1e5 N m/rad (1e3 .. 1e6 times k_s): the same sequence of mode
    changes, and the errors of the bit speed, the pair's speed, the bit angle and the event
    times shrinking by a factor within [9, 11] per decade of k (first order; measured 9.68 ..
    10.08), the bit speed error below 1e-4 rad/s at k = 1e5 (measured 9.5e-5), and k times
    each error settling (within 2 % between the last two k; measured 0.4 %).

    Catches: an interior inertia (neither top nor bottom) coupled to one neighbour only, the
    spring torque applied with the spring of the wrong index, an O(1) error in how a
    frictionless inertia between springs is integrated.
    """
    reduced = chain("reduced", [Inertia("top", SJ1 + SJ2, damping=SD1),
                                Inertia("bit", SJ3, friction=STIFF_LAW)], [Spring(SK)])
    t_end = 60.0
    ref = simulate(reduced, STM, t_end, rate=20, **TIGHT)
    ref_events = [(e.disc, e.to_mode) for e in ref.events]
    assert len(ref.event_times("bit", "stick")) >= 8
    errors = []
    for k in (1e2, 1e3, 1e4, 1e5):
        rig = chain("stiff", [Inertia("top", SJ1, damping=SD1), Inertia("mid", SJ2),
                              Inertia("bit", SJ3, friction=STIFF_LAW)], [Spring(k), Spring(SK)])
        q0 = SJ2 * STM / ((SJ1 + SJ2) * k)
        traj = simulate(rig, STM, t_end, x0=[q0, 0.0, 0.0, 0.0, 0.0], rate=20, **TIGHT)
        assert [(e.disc, e.to_mode) for e in traj.events] == ref_events
        pair = (SJ1 * traj.speeds[:, 0] + SJ2 * traj.speeds[:, 1]) / (SJ1 + SJ2)
        errors.append([
            np.max(np.abs(traj.speed("bit") - ref.speed("bit"))),
            np.max(np.abs(pair - ref.speed("top"))),
            np.max(np.abs(traj.angle("bit") - ref.angle("bit"))),
            np.max(np.abs(np.array([e.time for e in traj.events])
                          - np.array([e.time for e in ref.events]))),
        ])
    errors = np.array(errors)
    ratios = errors[:-1] / errors[1:]
    assert np.all((ratios > 9.0) & (ratios < 11.0)), ratios
    assert errors[-1, 0] < 1e-4
    scaled = errors * np.array([1e2, 1e3, 1e4, 1e5])[:, None]
    np.testing.assert_allclose(scaled[-1], scaled[-2], rtol=0.02)


# -- 6. energy balance of a five-inertia chain with two friction elements --------------------
MID_LAW = CoulombFriction(static=0.3, kinetic=0.07, viscous=0.004)
BIT_LAW = StribeckFriction(T_s=0.3, T_c=0.1, omega_s=0.5, delta=1.5, b=0.02)


def five_chain() -> Rig:
    """Five inertias, torque drive, damping to ground on three of them, damped springs; a
    Coulomb element in the middle scaled by W R = 3 * 0.5 = 1.5 and a Stribeck element at the
    bottom. At T_m = 0.6 N m both elements stick and slip (8 and 14 stick phases in 80 s)."""
    return chain("five", [
        Inertia("top", 0.4, damping=0.4),
        Inertia("a", 0.1, damping=0.01),
        Inertia("mid", 0.15, friction=MID_LAW, normal_force=3.0, radius=0.5),
        Inertia("b", 0.08),
        Inertia("bit", 0.05, damping=0.005, friction=BIT_LAW),
    ], [Spring(0.5, 0.01), Spring(0.15, 0.005), Spring(0.2, 0.0), Spring(0.1, 0.005)])


def friction_power(rig: Rig, speeds: np.ndarray) -> np.ndarray:
    """sum_j s_j T_f,j(omega_j) omega_j from the laws (zero where omega_j == 0: stick)."""
    out = np.zeros(speeds.shape[0])
    for j, inertia in enumerate(rig.inertias):
        if inertia.friction is None:
            continue
        w = speeds[:, j]
        torque = np.where(w > 0, inertia.friction.branch_torque(w, 1),
                          np.where(w < 0, inertia.friction.branch_torque(w, -1), 0.0))
        out += inertia.torque_scale * torque * w
    return out


def test_energy_balance_of_a_five_inertia_chain_through_stick_and_slip():
    """W_in = Delta(E_kin + E_spring) + D over 80 s of stick-slip of both friction elements:

        W_in = int T_m omega_top dt
        E    = sum_j J_j omega_j^2 / 2 + sum_i k_i alpha_i^2 / 2   (pointwise, no quadrature)
        D    = int [sum_j d_j omega_j^2 + sum_i c_i (omega_{i+1} - omega_i)^2
                    + sum_j s_j T_f,j(omega_j) omega_j] dt          (friction: zero in stick)

    the power balance of the equations of motion (multiply J_j omega_j' by omega_j and sum).
    Integrated with composite Simpson on the 5000 Hz output grid (rtol 1e-11).

    Tolerance: the powers are smooth between mode changes, where Simpson's error is
    O(h^4); at the 45 mode changes they have kinks (jumps of slope), each contributing
    O(h^2) ~ 4e-8 times the slope jump. The test measures the quadrature error as the
    difference between Simpson on h and on 2h, |S_h - S_2h| (measured 4.4e-10 W_in; for an
    error C h^p it is 2^p - 1 times the error of S_h: an upper bound for any order p >= 1),
    and requires it below 1e-9 W_in; the balance must close to 1e-8 W_in (measured 1.8e-10
    W_in), leaving room for the integrator's error at rtol 1e-11.

    Catches: the friction scale W R = 1.5 of the interior element not applied in slip (the
    residual would be 1/3 of its friction work, 5.8 % of W_in; friction takes 40 %), a
    spring damper acting on the wrong pair, damping to ground on the wrong inertia, a stuck
    speed that is not exactly zero, a jump of the state at a mode change (energy jumps).
    """
    rig = five_chain()
    T_m = 0.6
    traj = simulate(rig, T_m, 80.0, rate=5000, rtol=1e-11, atol=1e-13)
    assert len(traj.event_times("mid", "stick")) >= 5
    assert len(traj.event_times("bit", "stick")) >= 5
    assert np.any(traj.modes[:, 2] == 0) and np.any(traj.modes[:, 4] == 0)
    t, w, a = traj.t, traj.speeds, traj.twists
    assert t.size % 2 == 1 and np.allclose(np.diff(t), 2e-4)  # even number of Simpson panels
    J = np.array([i.J for i in rig.inertias])
    d = np.array([i.damping for i in rig.inertias])
    k = np.array([s.k for s in rig.springs])
    c = np.array([s.c for s in rig.springs])
    p_in = T_m * w[:, 0]
    p_loss = (d * w ** 2).sum(1) + (c * np.diff(w, axis=1) ** 2).sum(1) \
        + friction_power(rig, w)
    energy = 0.5 * (J * w ** 2).sum(1) + 0.5 * (k * a ** 2).sum(1)
    net = p_in - p_loss
    w_in = simpson(p_in, x=t)
    quadrature = abs(simpson(net, x=t) - simpson(net[::2], x=t[::2]))
    assert quadrature < 1e-9 * w_in
    residual = simpson(net, x=t) - (energy[-1] - energy[0])
    assert abs(residual) < 1e-8 * w_in, residual / w_in
    # the friction work is a sizeable part of the balance (the test is sensitive to it)
    assert simpson(friction_power(rig, w), x=t) > 0.1 * w_in


# -- 7. two friction elements stuck at once -----------------------------------------------------
def check_stick_rule(rig: Rig, traj, u) -> None:
    """Every stuck sample has speed exactly 0.0 and an applied torque (from the equations,
    numpy) inside the scaled static interval."""
    torques = applied_torques(rig, traj.twists, traj.speeds, u)
    for j in rig.friction_indices:
        stuck = traj.modes[:, j] == 0
        assert np.all(traj.speeds[stuck, j] == 0.0)
        lo, hi = rig.inertias[j].friction.static_interval()
        s = rig.inertias[j].torque_scale
        assert np.all(torques[stuck, j] <= s * hi * (1 + 1e-9))
        assert np.all(torques[stuck, j] >= s * lo * (1 + 1e-9))


def test_two_elements_stuck_at_once_during_stick_slip():
    """In the stick-slip of the five-inertia chain both elements are in stick at the same time
    in at least five intervals of positive duration (read from the modes array at 1000 Hz,
    several samples long), with both stuck speeds exactly 0.0 there; the intervals agree with
    the mode changes (an element's stick phase runs from its event into stick to its event
    out of it); every stuck sample satisfies the stick rule with the applied torque written
    out independently, and each breakaway of the interior element happens where its applied
    torque reaches s T_s (to 1e-9 relative).

    Catches: one stuck element releasing the other (a single stuck-index in the kernel), a
    stuck speed that drifts, guards of an interior element that ignore one neighbour's spring
    or the friction scale.
    """
    rig = five_chain()
    traj = simulate(rig, 0.6, 80.0, rate=1000, rtol=1e-11, atol=1e-13)
    both = (traj.modes[:, 2] == 0) & (traj.modes[:, 4] == 0)
    runs = [(i, j) for i, j in intervals(both) if j - i >= 5]
    assert len(runs) >= 5
    for i, j in runs:
        assert np.all(traj.speeds[i:j, 2] == 0.0) and np.all(traj.speeds[i:j, 4] == 0.0)
    for j, name in ((2, "mid"), (4, "bit")):
        ins = traj.event_times(name, "stick")
        outs = traj.event_times(name, "slip+")
        stuck = np.zeros(traj.t.size, dtype=bool)
        for start in ins:
            later = outs[outs > start]
            stop = later[0] if later.size else np.inf
            stuck |= (traj.t > start) & (traj.t < stop)
        before_first = traj.t < outs[0]  # both stuck from rest until their first breakaway
        stuck |= before_first
        edge = np.zeros_like(stuck)
        for e in np.concatenate([ins, outs]):
            edge |= np.abs(traj.t - e) < 1e-9
        np.testing.assert_array_equal((traj.modes[:, j] == 0)[~edge], stuck[~edge])
    check_stick_rule(rig, traj, 0.6)
    # breakaway of the interior element at s T_s: the state at each breakaway time
    flow = Flow(rig, 0.6, SolverOptions(rtol=1e-11, atol=1e-13))
    mid = rig.inertias[2]
    for t_break in traj.event_times("mid", "slip+")[:3]:
        res = flow.evolve(np.zeros(9), float(t_break))
        tq = applied_torques(rig, res.x[None, :4], res.x[None, 4:], 0.6)[0, 2]
        assert tq == pytest.approx(mid.torque_scale * MID_LAW.static, rel=1e-9)


def test_two_elements_stuck_for_good_with_an_inertia_oscillating_between_them():
    """The drive torque steps from 0.6 to 0.1 N m at t = 40 s: the chain slows down, the bit
    sticks (42.2 s) and then the interior element (44.3 s); from then on both stay stuck to
    t = 100 s, speeds exactly 0.0 and no further mode change, while the frictionless inertia
    between them keeps oscillating (its spring to the interior element has no damper), so
    that both stuck elements feel time-varying torques inside their static intervals.

    Catches: a stuck element released by its neighbour's motion alone, a stuck speed
    integrated (drifting by rounding) instead of held.
    """
    rig = five_chain()
    traj = simulate(rig, ([0.0, 40.0], [0.6, 0.1]), 100.0, rate=200, rtol=1e-11, atol=1e-13)
    last = max(traj.event_times("mid", "stick")[-1], traj.event_times("bit", "stick")[-1])
    assert 40.0 < last < 60.0
    assert traj.events[-1].time == last
    after = traj.t > last
    assert np.all(traj.modes[after][:, [2, 4]] == 0)
    assert np.all(traj.speeds[after][:, [2, 4]] == 0.0)
    assert traj.modes_final[2] == 0 and traj.modes_final[4] == 0
    assert traj.x_final[4 + 2] == 0.0 and traj.x_final[4 + 4] == 0.0
    late = traj.t > 90.0
    assert np.ptp(traj.speed("b")[late]) > 1e-2  # the inertia between them still moves
    check_stick_rule(rig, traj, traj.input)


# -- 8. the oilwell-4dof rig --------------------------------------------------------------------
def test_oilwell_stick_slip_matches_the_published_figure():
    """oilwell-4dof at T_m = 10 kN m from rest (rigs.md §1, Cheng, Wu & Chen 2018, the
    figure of the open-loop case): the bit sticks and slips with a period of about 8 s and
    speed peaks of about 6.7 rad/s; the rotary table oscillates between about 0.3 and
    4.4 rad/s. The figure shows the first 100 s, where the cycle is still growing; the steady
    cycle is compared after 600 s (the periods of the last cycles agree to 1e-6 s: converged).

    Tolerances are the reading accuracy of "about" in a figure: period 8 +/- 0.8 s (measured
    8.309 s), bit peak 6.7 +/- 0.3 rad/s (6.688), table maximum 4.4 +/- 0.3 (4.392), table
    minimum 0.3 +/- 0.1 (0.246).

    Catches: the weight on bit or radius not scaling the law, the Stribeck decay applied as
    gamma_b instead of omega_s = v_f / gamma_b, a wrong damping placement (c_r at the table,
    c_b at the bit), a spring damper between the wrong neighbours.
    """
    rig = Rig.builtin("oilwell-4dof")
    traj = simulate(rig, 10000.0, 1000.0, rate=50, rtol=1e-10, atol=1e-12)
    sticks = traj.event_times("bit", "stick")
    late = sticks[sticks > 600.0]
    assert late.size >= 40
    periods = np.diff(late)
    assert np.ptp(periods) < 1e-6
    assert abs(periods.mean() - 8.0) <= 0.8
    window = traj.t > late[0]
    bit = traj.speed("bit")[window]
    table = traj.speed("table")[window]
    assert bit.min() == 0.0
    assert abs(bit.max() - 6.7) <= 0.3
    assert abs(table.max() - 4.4) <= 0.3
    assert abs(table.min() - 0.3) <= 0.1
    for start, stop in zip(late[:-1], late[1:], strict=True):  # a peak in every cycle
        cycle = (traj.t >= start) & (traj.t < stop)
        assert abs(traj.speed("bit")[cycle].max() - 6.7) <= 0.3


@pytest.mark.parametrize("T_m", [13000.0, 15000.0, 20000.0])
def test_oilwell_slipping_equilibrium(T_m):
    """Above the static capacity W R mu_s = 12 116 N m the bit breaks free and the chain
    settles on the slipping equilibrium: all inertias at one speed omega with

        T_m = (c_r + c_b) omega + W R [mu_c + (mu_s - mu_c) exp(-gamma_b omega / v_f)]

    (rigs.md §1: the damping to ground and the bit friction take the drive torque; the
    dampers between neighbours carry nothing at a common speed), solved by brentq, and
    twists alpha_i = -(T_m - c_r omega) / k_i (spring i carries the torque left after the
    table's damping). Simulated for 600 s: speeds and twists to 1e-8 relative (measured
    2e-10: the transient has decayed to the integrator's noise).

    Catches: friction coefficients not scaled by W R, damping to ground missing or doubled,
    a kinetic level read from the static field.
    """
    rig = Rig.builtin("oilwell-4dof")
    bit = rig.inertias[-1]
    W, R = bit.normal_force, bit.radius
    mu_s, mu_c, gamma_b, v_f = 0.8, 0.5, 0.9, 1.0  # rigs.md §1

    def balance(w):
        return T_m - (425.0 + 50.0) * w - W * R * (mu_c + (mu_s - mu_c) * math.exp(
            -gamma_b * w / v_f))

    assert T_m > W * R * mu_s
    omega = brentq(balance, 0.0, 1e3, xtol=1e-14, rtol=1e-15)
    traj = simulate(rig, T_m, 600.0, rate=1, rtol=1e-10, atol=1e-12)
    assert [(e.disc, e.to_mode) for e in traj.events] == [("bit", "slip+")]
    np.testing.assert_allclose(traj.x_final[3:], omega, rtol=1e-8)
    k = np.array([s.k for s in rig.springs])
    np.testing.assert_allclose(traj.x_final[:3], -(T_m - 425.0 * omega) / k, rtol=1e-8)


def test_rig_trajectory_csv_has_the_rig_columns(tmp_path):
    """The CSV of a rig run has t, input, then omega_<name>, theta_<name> per inertia and
    mode_<name> for the bit (the only friction element), in chain order, and the values of
    the trajectory (written with repr: read back to the last bit, 1e-15 relative)."""
    import pandas as pd

    rig = Rig.builtin("oilwell-4dof")
    traj = simulate(rig, 10000.0, 30.0, rate=5)
    path = tmp_path / "oilwell.csv"
    traj.to_csv(path)
    frame = pd.read_csv(path, comment="#")
    assert list(frame.columns) == [
        "t", "input", "omega_table", "theta_table", "omega_pipe", "theta_pipe",
        "omega_collar", "theta_collar", "omega_bit", "theta_bit", "mode_bit"]
    for column, values in (("omega_bit", traj.speed("bit")),
                           ("theta_collar", traj.angle("collar"))):
        np.testing.assert_allclose(frame[column].to_numpy(), values, rtol=1e-15, atol=0)
    assert set(frame["mode_bit"]) == {"stick", "slip+"}
    assert np.all(frame["input"] == 10000.0)


# -- 9. monodromy against finite differences on a 4-inertia rig -------------------------------
def oilwell_with_breakaway_jump() -> Rig:
    """oilwell-4dof with the bit's static coefficient raised from 0.8 to 0.9 above the same
    published slip curve mu(omega) = 0.5 + 0.3 exp(-0.9 omega), so that the friction jumps by
    0.1 W R at breakaway (the built-in Stribeck law is continuous there: its slip torque at
    0+ equals its static level). The curve is tabulated every 0.25 rad/s on 0 .. 20 rad/s
    with the C2 cubic spline (the bit stays below 10 rad/s); PCHIP would do, but its jumps of
    the second derivative at the knots, left out of the step-size control of the
    sensitivities, cost three digits of the monodromy (measured 3e-6 at rtol 1e-12)."""
    rig = Rig.builtin("oilwell-4dof")
    w = np.linspace(0.0, 20.0, 81)
    mu = 0.5 + 0.3 * np.exp(-0.9 * w)
    law = TabulatedFriction(tuple(np.append(w, 25.0)), tuple(np.append(mu, mu[-1] + 1e-3)),
                            static=0.9, interpolation="spline")
    bit = dataclasses.replace(rig.inertias[-1], friction=law)
    return dataclasses.replace(rig, inertias=rig.inertias[:-1] + (bit,))


def central_differences(flow: Flow, x0, T, h_rel, n_events):
    """Fourth-order (Richardson-extrapolated central) differences of phi_T and of the event
    times in each state, steps h_j = h_rel max(1, |x0_j|)."""
    n = x0.size
    jac = np.zeros((n, n))
    dtimes = np.zeros((n_events, n))
    for j in range(n):
        cols, times = [], []
        for scale in (1.0, 2.0):
            e = np.zeros(n)
            e[j] = scale * h_rel * max(1.0, abs(x0[j]))
            plus, minus = flow.evolve(x0 + e, T), flow.evolve(x0 - e, T)
            assert plus.event_times.size == minus.event_times.size == n_events
            cols.append((plus.x - minus.x) / (2 * e[j]))
            times.append((plus.event_times - minus.event_times) / (2 * e[j]))
        jac[:, j] = (4 * cols[0] - cols[1]) / 3
        dtimes[:, j] = (4 * times[0] - times[1]) / 3
    return jac, dtimes


@pytest.mark.parametrize("case", ["builtin", "breakaway_jump"])
def test_monodromy_through_stick_and_breakaway_against_finite_differences(case):
    """Flow(rig, 10 kN m).evolve_with_monodromy(x0, 9 s) on oilwell-4dof, from x0 = the
    state at t = 8 s from rest (the bit slipping), over a window that contains one stick and
    one breakaway of the bit, against fourth-order central differences of evolve with
    h = 1e-3 max(1, |x_j|) (truncation O(h^4) ~ 1e-12, integration noise ~ rtol / h ~ 1e-9
    at rtol 1e-12): agreement to 1e-6 (measured 1.3e-10 with the built-in law, 2.2e-8 with
    the tabulated one; the largest entries of M are 0.7 and 2.1). Also the sensitivity to the
    input, dx/du, against central differences in T_m (to 1e-9; |dx/du| ~ 1e-2).

    Sensitivity to the saltation: at a stick the jump of the vector field lies in the bit's
    speed row only, which stick sets to zero, so it is invisible; at breakaway it is the
    jump of the bit's acceleration, s (T_s - T_f(0+)) / J, zero for the built-in law (which
    therefore checks the stick rows and the reduced dynamics in stick) and 3.2 rad/s^2 for
    ``breakaway_jump``. There the saltation term Phi(T, t_b) (f- - f+) dt_b/dx0 (Phi from
    the state just after breakaway, dt_b/dx0 from the differences of the event times) is
    computed (largest entry 2.04, measured) and must exceed the tolerance a thousand times: a
    monodromy without the jump fails (checked by removing the jump from the kernel in a
    scratch copy: this case fails, the built-in one passes).

    Catches: a missing or mis-signed saltation jump, a stuck row not zeroed (perturbations
    of a stuck bit would propagate), event-time sensitivities taken at the wrong state.
    """
    rig = Rig.builtin("oilwell-4dof") if case == "builtin" else oilwell_with_breakaway_jump()
    T_m = 10000.0
    options = SolverOptions(rtol=1e-12, atol=1e-14)
    flow = Flow(rig, T_m, options)
    start = flow.evolve(np.zeros(7), 8.0)
    x0 = start.x
    assert start.modes == (1, 1, 1, 1)
    T = 9.0
    res = flow.evolve_with_monodromy(x0, T)
    assert [tuple(int(v) for v in row) for row in res.event_info] == [(3, 1, 0), (3, 0, 1)]
    M = res.monodromy
    fd, dtimes = central_differences(flow, x0, T, 1e-3, 2)
    tol = 1e-6
    np.testing.assert_allclose(M, fd, rtol=0, atol=tol)
    assert np.max(np.abs(M)) > 0.5  # the monodromy is not trivially small
    # d x(T) / d u against differences in the input
    # (Richardson-extrapolated central differences with h = 1 and 2 N m: the response is
    # strongly curved in T_m, plain central differences with h = 10 N m are off by 7e-6)
    du = []
    for h in (1.0, 2.0):
        plus = Flow(rig, T_m + h, options).evolve(x0, T).x
        minus = Flow(rig, T_m - h, options).evolve(x0, T).x
        du.append((plus - minus) / (2 * h))
    np.testing.assert_allclose(res.dx_du, (4 * du[0] - du[1]) / 3, rtol=0, atol=1e-9)
    if case == "breakaway_jump":
        t_b = float(res.event_times[1])
        bit = rig.inertias[-1]
        jump = np.zeros(7)
        jump[6] = bit.torque_scale * (0.9 - float(bit.friction.kinetic_limits()[1])) / bit.J
        assert jump[6] == pytest.approx(bit.torque_scale * 0.1 / bit.J, rel=1e-6)
        after = flow.evolve(x0, t_b + 1e-7)
        assert after.modes == (1, 1, 1, 1)
        tail = flow.evolve_with_monodromy(after.x, T - t_b - 1e-7, t0=t_b + 1e-7,
                                          modes0=after.modes)
        assert tail.event_times.size == 0
        saltation = np.outer(tail.monodromy @ jump, dtimes[1])
        assert np.max(np.abs(saltation)) > 1e3 * tol
        assert np.max(np.abs(M + saltation - fd)) > 1e3 * tol  # ... without the jump


def test_a_long_chain_records_every_breakaway_beyond_the_preallocated_event_rows():
    """Seventy inertias with Coulomb friction under a surface torque larger than their summed
    static levels break away one after another down the chain (the top slips from the start):
    a stick -> slip+ event for each of the 69 others (with the later mode changes more than the
    kernel's first 64 event rows; 70 inertias need more room than that before the first step),
    in chain order, each at a state where that inertia's applied torque (written out
    independently) reaches its static level.

    Catches: events lost or overwritten when the event arrays grow (the kernel loop pauses
    for room and resumes), a resumed loop that restarts from a stale time or step, breakaways
    out of order.
    """
    n = 70
    law = CoulombFriction(static=0.1, kinetic=0.1)
    rig = chain("long", [Inertia(f"m{j}", 1.0, friction=law) for j in range(n)],
                [Spring(100.0, 1.0)] * (n - 1))
    traj = simulate(rig, 10.0, 15.0, rate=200, rtol=1e-10, atol=1e-12)
    assert traj.success
    assert traj.modes[0, 0] == 1 and np.all(traj.modes[0, 1:] == 0)  # the top slips at once
    firsts = []
    for j in range(1, n):
        times = traj.event_times(f"m{j}", "slip+")
        assert times.size >= 1, f"m{j} never broke away"
        firsts.append(times[0])
    assert np.all(np.diff(firsts) > 0)
    assert len(traj.events) >= n - 1
    flow = Flow(rig, 10.0, SolverOptions(rtol=1e-10, atol=1e-12))
    for j in (1, 2, n // 2, n - 1):
        res = flow.evolve(np.zeros(2 * n - 1), float(firsts[j - 1]))
        tq = applied_torques(rig, res.x[None, :n - 1], res.x[None, n - 1:], 10.0)[0, j]
        assert tq == pytest.approx(0.1, rel=1e-8)
