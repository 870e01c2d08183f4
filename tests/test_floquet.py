"""Floquet multipliers from segment monodromies by the periodic eigenvalue method.

Reference (closed form): the linear 1-periodic system x' = A(t) x with A(t) = R(t) B R(t)^T,
R(t) = exp(Omega t) a rotation in three planes (at pi, 2 pi and 4 pi rad/s, so R(t + 1) =
R(t) diag(-1, -1, 1, 1, 1, 1) and A is 1-periodic). In y = R^T x the system is y' = (B - Omega)
y, constant, so the transition matrix is Phi(t, s) = R(t) exp(C (t - s)) R(s)^T with C =
B - Omega, and the monodromy is R(1) exp(C). With C = blockdiag(S1 diag(c1, c2) S1^-1,
S2 diag(c3..c6) S2^-1) the Floquet multipliers are -exp(c1), -exp(c2), exp(c3), ..., exp(c6):
chosen as -1e6, -1e-10, 1e3, 1, 1e-3, 1e-6. The segment monodromies are the closed-form
Phi(t_k+1, t_k) (matrix exponentials of moderate norm, accurate to rounding).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import block_diag, expm

from stickslip.analysis.floquet import periodic_eigenvalues, product_multipliers

MULTIPLIERS = np.array([-1e6, -1e-10, 1e3, 1.0, 1e-3, 1e-6])
REFERENCE = MULTIPLIERS[np.argsort(-np.abs(MULTIPLIERS))]


def _rotation(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def _frame(t: float) -> np.ndarray:
    return block_diag(_rotation(np.pi * t), _rotation(2 * np.pi * t), _rotation(4 * np.pi * t))


def _segments(m: int) -> list[np.ndarray]:
    rng = np.random.default_rng(3)
    c = np.log(np.abs(MULTIPLIERS))
    s1 = np.array([[1.0, 0.7], [0.3, 1.0]])
    s2 = np.eye(4) + 0.4 * rng.standard_normal((4, 4))
    gen = block_diag(s1 @ np.diag(c[:2]) @ np.linalg.inv(s1),
                     s2 @ np.diag(c[2:]) @ np.linalg.inv(s2))
    times = np.linspace(0.0, 1.0, m + 1)
    return [_frame(b) @ expm(gen * (b - a)) @ _frame(a).T
            for a, b in zip(times[:-1], times[1:], strict=True)]


@pytest.mark.parametrize("m", [5, 20, 100])
def test_periodic_method_keeps_small_multipliers_the_plain_product_loses(m: int) -> None:
    factors = _segments(m)
    result = periodic_eigenvalues(factors)
    assert result.method == "periodic"
    relative = np.abs(result.values - REFERENCE) / np.abs(REFERENCE)
    assert np.max(relative) < 1e-10, relative
    product = np.eye(6)
    for a in factors:
        product = a @ product
    plain = np.linalg.eigvals(product)
    plain = plain[np.argsort(-np.abs(plain))]
    # the plain product has no correct digit in the smallest multiplier (rounding eps ||M||)
    assert abs(plain[-1] - REFERENCE[-1]) / abs(REFERENCE[-1]) > 1e-3
    assert np.allclose(product_multipliers(factors), result.values, rtol=0, atol=0)


def test_equal_moduli_are_solved_in_blocks() -> None:
    """+1 and -1 (a period doubling beside the trivial multiplier), a complex pair and a
    small real multiplier, spread over factors that are orthogonal except the last: the
    multipliers of equal modulus stay in one block and come out to rounding of the factor."""
    rng = np.random.default_rng(5)
    n = 6
    d = block_diag(np.array([[-1.0]]), np.array([[1.0]]), 0.5 * _rotation(1.0),
                   np.array([[1e-8]]), np.array([[1e4]]))
    v = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    chain = [np.linalg.qr(rng.standard_normal((n, n)))[0] for _ in range(7)]
    closing = np.eye(n)
    for q in chain:
        closing = q @ closing
    factors = [closing.T, *chain[:-1], v @ d @ np.linalg.inv(v) @ chain[-1]]
    got = periodic_eigenvalues(factors, plain_up_to=0.0).values
    expected = np.array([1e4, 1.0, -1.0, 0.5 * np.exp(1j), 0.5 * np.exp(-1j), 1e-8])
    for value in expected:
        assert np.min(np.abs(got - value)) < 1e-10 * max(1.0, abs(value))


def test_one_factor_or_small_spread_is_the_plain_eigenvalue_problem() -> None:
    a = np.array([[0.5, 1.0], [0.0, -0.25]])
    result = periodic_eigenvalues([a])
    assert result.method == "eig"
    assert np.allclose(result.values, [0.5, -0.25])
    assert periodic_eigenvalues([a, a]).method == "eig"  # multipliers 0.25 and 0.0625


def test_a_stuck_segment_gives_an_exact_zero() -> None:
    """A stick phase collapses a direction (a zero row of its saltation matrix): the product
    method returns the zero multiplier exactly (the diagonal of a triangular factor)."""
    stick = np.diag([1.0, 0.0, 1.0])
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 2.0]])
    got = periodic_eigenvalues([rot, stick, rot.T], plain_up_to=0.0).values
    assert got[-1] == 0.0
