"""Observer-based LQR tracking controller of Cheng, Wu & Chen (2018) for a torque-driven chain.

Source: J. Cheng, M. Wu, L. Chen, "Observer-based tracking control for suppressing stick-slip
vibration of drillstring system", 37th Chinese Control Conference (2018), and its public MATLAB
code (repository ``alwaysuu/active-control-for-drill-string-systems``, files
``code/LQR_PolePlacement.m`` for the design and ``code/drillstring.m`` for the closed loop);
see ``docs/rigs.md`` section 1. The design is re-derived here from the rig's numbers; no code is
taken from the source.

Design model (as in the source): the rig's chain with its *linear* terms only, state
``x = (omega_1 .. omega_N, alpha_1 .. alpha_{N-1})`` (speeds top to bottom, then the twists
``alpha_i = phi_i - phi_{i+1}``), input the motor torque on the top inertia. Every friction
element (the bit-rock torque) is left out of the design model: the source treats it as an
unmeasured disturbance that neither the gains nor the observer know about. Viscous damping to
ground (``Inertia.damping``) and the springs' stiffness and damping are kept.

Controller (as in the source): an internal model (integrator) ``dz_i/dt = omega_ref - omega_1``
appended to the plant, state feedback ``tau = -K_x xhat - K_i z_i`` with ``K = (K_x, K_i)`` the
LQR gain of the augmented pair, and a full-order Luenberger observer of the plant state driven
by the measured top speed only, ``dxhat/dt = A xhat + B tau + L (omega_1 - C xhat)``. The
setpoint enters through the integrator alone: the source has no feedforward.

Units: SI with radians (speeds rad/s, torques N m, twists rad).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.linalg import solve_continuous_are
from scipy.signal import place_poles

from ..errors import InputError, ParameterError

#: observer poles of the source (``code/LQR_PolePlacement.m``), for the 4-inertia chain [1/s]
SOURCE_OBSERVER_POLES: tuple[complex, ...] = (
    -0.93, -2 + 0.84j, -2 - 0.84j, -1.5 + 1j, -1.5 - 1j, -3 + 1.95j, -3 - 1.95j)

#: the measured-signal vector of the package's controller convention, in order
MEASURED_SIGNALS: tuple[str, ...] = ("setpoint", "top_speed", "top_torque", "bit_speed")


def chain_model(rig: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear design model ``(A, B, C)`` of a rig's chain, friction elements left out.

    Parameters
    ----------
    rig : stickslip.Rig
        N >= 2 inertias, top to bottom; the motor torque acts on the top inertia.

    Returns
    -------
    A : ndarray, shape (2N-1, 2N-1)
        State matrix for ``x = (omega_1 .. omega_N, alpha_1 .. alpha_{N-1})`` [rad/s, rad].
    B : ndarray, shape (2N-1,)
        Input vector for the motor torque [N m]: ``1/J_1`` in the first row.
    C : ndarray, shape (2N-1,)
        Output row picking the top speed ``omega_1``.
    """
    inertias = rig.inertias
    springs = rig.springs
    n = len(inertias)
    if n < 2:
        raise ParameterError(f"rig {rig.name!r}.inertias", n, "the observer-based LQR needs a "
                             "chain of at least two inertias")
    size = 2 * n - 1
    A = np.zeros((size, size))
    for j, inertia in enumerate(inertias):
        A[j, j] -= inertia.damping
    for i, spring in enumerate(springs):
        # spring i joins inertia i (above) and i + 1 (below); twist alpha_i = phi_i - phi_{i+1}
        up, down, twist = i, i + 1, n + i
        A[up, up] -= spring.c
        A[up, down] += spring.c
        A[down, up] += spring.c
        A[down, down] -= spring.c
        A[up, twist] -= spring.k
        A[down, twist] += spring.k
        A[twist, up] = 1.0
        A[twist, down] = -1.0
    for j, inertia in enumerate(inertias):
        A[j, :] /= inertia.J
    B = np.zeros(size)
    B[0] = 1.0 / inertias[0].J
    C = np.zeros(size)
    C[0] = 1.0
    return A, B, C


def _poles(values: np.ndarray) -> list[list[float]]:
    """Poles as ``[re, im]`` pairs, sorted by real part then imaginary part."""
    ordered = sorted((complex(v) for v in values), key=lambda p: (p.real, p.imag))
    return [[float(p.real), float(p.imag)] for p in ordered]


def observer_lqr(rig: Any, *, q: Sequence[float] = (1, 1, 1, 10, 1, 1, 1, 1000),
                 r: float = 1e-3,
                 observer_poles: Sequence[complex] | None = None) -> dict[str, Any]:
    """Observer-based LQR speed-tracking controller of Cheng, Wu & Chen (2018).

    Designs the controller of ``code/LQR_PolePlacement.m`` for ``rig`` (module docstring) and
    returns it as a linear state-space system in the package's controller convention: state
    ``z`` (the observer's plant-state estimate, then the integrator), ``dz/dt = A z + B m`` and
    demanded motor torque ``tau = C z + D m``, with the measured-signal vector
    ``m = (setpoint [rad/s], top_speed [rad/s], top_torque [N m], bit_speed [rad/s])``. Only the
    setpoint and the top speed are used: columns 3 and 4 (top torque, bit speed) of ``B`` and
    ``D`` are zero, and ``D`` is zero altogether (no direct feedthrough, no feedforward).

    Parameters
    ----------
    rig : stickslip.Rig
        A chain of N >= 2 inertias driven by a torque on the top inertia (``torque`` drive; a
        ``voltage`` drive is accepted, ``tau`` is then the torque ``k_m u`` to be produced).
        Its friction elements are not part of the design model.
    q : sequence of float, length 2N
        Diagonal of the LQR state weight for ``(omega_1 .. omega_N, alpha_1 .. alpha_{N-1},
        z_i)``, ``z_i`` the integral of ``omega_ref - omega_1`` [rad]. Default: the source's
        ``diag(1, 1, 1, 10, 1, 1, 1, 1000)`` (weight 10 on the bit speed, 1000 on the integral).
    r : float
        LQR weight on the squared motor torque (cost ``x_a^T diag(q) x_a + r tau^2``, tau in
        N m), > 0. Default the source's 1e-3.
    observer_poles : sequence of complex, length 2N - 1, optional
        Poles of the observer error dynamics ``A - L C`` [1/s], closed under conjugation.
        Default: the source's ``-0.93, -2 +- 0.84i, -1.5 +- 1i, -3 +- 1.95i`` (N = 4 only;
        other chains must give their own).

    Returns
    -------
    dict
        ``"A"``: n_c x n_c list of lists, n_c = 2N (observer states in the design model's
        order, then ``z_i``); ``"B"``: n_c x 4; ``"C"``: length n_c; ``"D"``: length 4;
        ``"design"``: a dict documenting the design, with ``states`` (names of the augmented
        state), ``measured`` (:data:`MEASURED_SIGNALS`), ``A_plant``, ``B_plant``,
        ``C_plant`` (the design model), ``q``, ``r``, ``K`` (the LQR gain on the augmented
        state, ``tau = -K (xhat, z_i)``, length 2N), ``K_x``, ``K_i``, ``L`` (observer gain,
        length 2N - 1), ``riccati`` (the CARE solution P, 2N x 2N), ``state_feedback_poles``
        (eigenvalues of the augmented ``A - B K``), ``observer_poles`` (eigenvalues of
        ``A - L C``), ``controller_poles`` (eigenvalues of the returned ``A``) -- poles as
        ``[re, im]`` pairs, sorted -- and ``source``.

    Raises
    ------
    ParameterError
        A speed-driven rig, a chain of one inertia, a non-positive ``r``, weights that are not
        >= 0, or observer poles of the wrong number.
    InputError
        The design fails (no stabilising Riccati solution, poles that cannot be placed).

    Notes
    -----
    The integrator integrates ``omega_ref - omega_1`` (``dz_i/dt = setpoint - top_speed``), the
    source's sign; the gain on it, ``K_i``, is then negative. The LQR gain is
    ``K = B_a^T P / r`` with ``P`` the stabilising solution of the continuous algebraic Riccati
    equation of the augmented pair (what MATLAB's ``lqr`` returns); with one output the observer
    gain of a pole placement is unique, so ``L`` equals MATLAB's ``place(A', C', p)'``.
    """
    if rig.drive.kinematic:
        raise ParameterError(f"rig {rig.name!r}.drive", rig.drive.kind, "the observer-based "
                             "LQR acts through a torque on the top: a speed drive has none")
    A, B, C = chain_model(rig)
    n_x = A.shape[0]
    n_a = n_x + 1
    weights = np.asarray(q, dtype=float).ravel()
    if weights.shape != (n_a,) or not np.all(np.isfinite(weights)) or np.any(weights < 0):
        raise ParameterError("q", list(q), f"must be {n_a} finite weights >= 0 (the chain's "
                             f"{n_x} states, then the integral of the speed error)")
    r = float(r)
    if not (np.isfinite(r) and r > 0):
        raise ParameterError("r", r, "must be finite and > 0")
    if observer_poles is None:
        if n_x != len(SOURCE_OBSERVER_POLES):
            raise ParameterError("observer_poles", None, f"the source's poles are for a "
                                 f"4-inertia chain; a chain of {rig.n} inertias needs {n_x} "
                                 f"observer poles")
        observer_poles = SOURCE_OBSERVER_POLES
    poles = np.asarray(observer_poles, dtype=complex).ravel()
    if poles.shape != (n_x,):
        raise ParameterError("observer_poles", list(observer_poles),
                             f"must be {n_x} poles (one per state of the chain)")

    # augmented plant: x_a = (x, z_i), dz_i/dt = omega_ref - C x
    A_a = np.zeros((n_a, n_a))
    A_a[:n_x, :n_x] = A
    A_a[n_x, :n_x] = -C
    B_a = np.zeros((n_a, 1))
    B_a[:n_x, 0] = B
    Q = np.diag(weights)
    R = np.array([[r]])
    try:
        P = solve_continuous_are(A_a, B_a, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise InputError(f"observer LQR: no stabilising Riccati solution ({exc})") from None
    K = (B_a.T @ P / r).ravel()
    K_x, K_i = K[:n_x], K[n_x]

    try:
        placed = place_poles(A.T, C.reshape(-1, 1), poles)
    except ValueError as exc:
        raise InputError(f"observer LQR: observer poles cannot be placed ({exc})") from None
    L = placed.gain_matrix.ravel()

    # controller: z = (xhat, z_i), m = (setpoint, top_speed, top_torque, bit_speed)
    A_c = np.zeros((n_a, n_a))
    A_c[:n_x, :n_x] = A - np.outer(B, K_x) - np.outer(L, C)
    A_c[:n_x, n_x] = -B * K_i
    B_c = np.zeros((n_a, len(MEASURED_SIGNALS)))
    B_c[:n_x, 1] = L
    B_c[n_x, 0] = 1.0
    B_c[n_x, 1] = -1.0
    C_c = -K
    D_c = np.zeros(len(MEASURED_SIGNALS))

    names = ([f"omega_{j + 1}" for j in range(rig.n)]
             + [f"alpha_{i + 1}" for i in range(rig.n - 1)] + ["z_i"])
    design = {
        "source": "Cheng, Wu & Chen (2018), CCC; code/LQR_PolePlacement.m of "
                  "alwaysuu/active-control-for-drill-string-systems",
        "states": names,
        "measured": list(MEASURED_SIGNALS),
        "A_plant": A.tolist(),
        "B_plant": B.tolist(),
        "C_plant": C.tolist(),
        "q": weights.tolist(),
        "r": r,
        "K": K.tolist(),
        "K_x": K_x.tolist(),
        "K_i": float(K_i),
        "L": L.tolist(),
        "riccati": P.tolist(),
        "state_feedback_poles": _poles(np.linalg.eigvals(A_a - B_a @ K.reshape(1, -1))),
        "observer_poles": _poles(np.linalg.eigvals(A - np.outer(L, C))),
        "controller_poles": _poles(np.linalg.eigvals(A_c)),
    }
    return {"A": A_c.tolist(), "B": B_c.tolist(), "C": C_c.tolist(), "D": D_c.tolist(),
            "design": design}




def lqr_controller(rig: Any, **design: Any) -> Any:
    """The observer-based LQR of :func:`observer_lqr` as a ``linear``
    :class:`~stickslip.control.Controller` on the set-point and the top speed (the source
    measures nothing else); keywords go to :func:`observer_lqr`."""
    from .controllers import Controller

    system = observer_lqr(rig, **design)
    b = np.asarray(system["B"], dtype=float)[:, :2]
    d = np.asarray(system["D"], dtype=float)[:2]
    return Controller("linear", A=system["A"], B=b, C=system["C"], D=d,
                      inputs=("setpoint", "top_speed"))


__all__ = ["MEASURED_SIGNALS", "SOURCE_OBSERVER_POLES", "chain_model", "lqr_controller",
           "observer_lqr"]
