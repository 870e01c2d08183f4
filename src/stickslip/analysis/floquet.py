"""Floquet multipliers of a product of segment monodromies, by a periodic eigenvalue method.

A periodic orbit split into segments has the monodromy M = A_m ... A_2 A_1, A_k the
monodromy (with saltation jumps) of segment k. Forming M and calling ``eig`` loses every
multiplier much smaller than the largest: the rounding of the product alone is eps ||M||, so a
multiplier of 1e-10 beside one of 1e6 has no correct digit. A periodic eigenvalue method never
forms M: it finds orthogonal Q_1, ..., Q_m (Q_{m+1} = Q_1) with every Q_{k+1}^T A_k Q_k upper
(block) triangular, the *periodic Schur form*, so that the multipliers are the products of the
diagonal entries (or of the small diagonal blocks) of the factors, each computed from
backward-stable operations on its own factor. The computed multipliers are then the exact
multipliers of A_k + E_k with ||E_k|| <= c eps ||A_k|| for every k: small multipliers keep
their relative accuracy whenever the factors themselves are well conditioned (Fairgrieve &
Jepson, *O.K. Floquet multipliers*, SIAM J. Numer. Anal. 28 (1991) 1446-1462; Bojanczyk,
Golub & Van Dooren, *The periodic Schur decomposition*, Proc. SPIE 1770 (1992); Lust,
*Improved numerical Floquet multipliers*, Int. J. Bifurcation Chaos 11 (2001) 2389-2410).

The form is reached here by orthogonal (subspace) iteration carried factor by factor,
Q_{k+1} R_k = A_k Q_k (QR of each factor applied to the previous basis), started from the
ordered eigenvectors of the plain product, which are accurate for the dominant subspaces. After
a sweep the mismatch Z = Q_1^T Q_{m+1} is (block) diagonal where the iteration has converged;
an entry of Z below a block boundary smaller than a few eps is a backward perturbation of the
last factor of that relative size, so the boundary deflates stably (the criterion of the
periodic QR algorithm). Blocks of multipliers of about equal modulus (complex pairs, or +1 and
-1 near a period doubling), which subspace iteration cannot split, are solved as products of
their small diagonal blocks, where no cancellation occurs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

#: a deflation threshold of a few units of rounding
_DEFLATE = 8.0 * np.finfo(float).eps
#: the largest stagnant coupling deflated (see :func:`periodic_eigenvalues`)
_STAGNANT = 1e-8


@dataclass(frozen=True)
class PeriodicEigenvalues:
    """Multipliers of a product of factors and how they were computed.

    Attributes
    ----------
    values : complex array (n,)
        The eigenvalues of A_m ... A_1, by decreasing modulus.
    method : str
        ``"eig"`` (one factor, or a product whose eigenvalues span less than the accuracy
        limit of the plain product) or ``"periodic"`` (the periodic Schur iteration).
    sweeps : int
        Sweeps of the periodic iteration (0 for ``"eig"``).
    blocks : tuple of int
        Sizes of the diagonal blocks the multipliers were taken from.
    """

    values: NDArray[np.complex128]
    method: str
    sweeps: int = 0
    blocks: tuple[int, ...] = ()


def _sorted(values: NDArray[np.complex128]) -> NDArray[np.complex128]:
    values = np.asarray(values, dtype=complex)
    return values[np.argsort(-np.abs(values), kind="stable")]


def _start_basis(product: NDArray[np.float64]) -> NDArray[np.float64]:
    """An orthogonal basis whose leading columns span approximations of the dominant
    invariant subspaces of ``product`` (its eigenvectors by decreasing modulus, real and
    imaginary parts of complex pairs side by side, orthogonalised)."""
    n = product.shape[0]
    try:
        values, vectors = np.linalg.eig(product)
    except np.linalg.LinAlgError:
        return np.eye(n)
    if not np.all(np.isfinite(vectors)):
        return np.eye(n)
    order = np.argsort(-np.abs(values), kind="stable")
    columns: list[NDArray[np.float64]] = []
    taken = np.zeros(n, dtype=bool)
    for i in order:
        if taken[i]:
            continue
        taken[i] = True
        v = vectors[:, i]
        if abs(values[i].imag) > 0:
            columns += [v.real, v.imag]
            # its conjugate partner spans the same real plane
            partner = [j for j in order if not taken[j]
                       and np.isclose(values[j], np.conj(values[i]), rtol=1e-12, atol=0)]
            if partner:
                taken[partner[0]] = True
        else:
            columns.append(v.real)
    basis = np.column_stack(columns[:n]) if columns else np.eye(n)
    if basis.shape[1] < n:  # a pair without its partner: complete the basis
        basis = np.column_stack([basis, np.eye(n)[:, :n - basis.shape[1]]])
    q, _ = np.linalg.qr(basis)
    return np.asarray(q)


def _lower_left(z: NDArray[np.float64]) -> NDArray[np.float64]:
    """For every candidate block boundary i = 1 .. n - 1, max |z[r, c]| over r >= i, c < i
    (what deflating at i would drop)."""
    a = np.abs(np.tril(z, -1))
    # accumulate from the bottom over rows, then from the left over columns
    below = np.maximum.accumulate(a[::-1], axis=0)[::-1]
    lower_left = np.maximum.accumulate(below, axis=1)
    n = z.shape[0]
    return np.array([lower_left[i, i - 1] for i in range(1, n)])


def periodic_eigenvalues(factors: Sequence[NDArray[np.float64]], *, max_sweeps: int = 80,
                         spread: float = 1e3, plain_up_to: float = 1e3
                         ) -> PeriodicEigenvalues:
    """Eigenvalues of the product A_m ... A_2 A_1 of ``factors`` = (A_1, ..., A_m), without
    forming the product (see the module docstring).

    Parameters
    ----------
    factors : sequence of (n, n) arrays
        In the order they act (A_1 first: segment monodromies along the orbit).
    max_sweeps : int
        Sweeps of the periodic iteration at most; each costs one QR per factor.
    spread : float
        Largest ratio of moduli accepted inside one diagonal block (eigenvalues of a block are
        accurate relative to its largest one: to about ``spread * eps`` for the smallest).
    plain_up_to : float
        The plain product's eigenvalues are kept while its largest modulus is at most this:
        its rounding, eps times that, then leaves every multiplier near the unit circle (the
        ones stability and the test functions of bifurcations read) with 12 digits, and
        the periodic iteration (a few QR sweeps) is spent only where multipliers are large.
        0 always iterates (multipliers far below 1 to full relative accuracy).

    Returns
    -------
    PeriodicEigenvalues
        The eigenvalues by decreasing modulus and the method used.
    """
    mats = [np.asarray(a, dtype=float) for a in factors]
    if not mats:
        raise InputError("periodic_eigenvalues needs at least one factor")
    n = mats[0].shape[0]
    if any(a.shape != (n, n) for a in mats):
        raise InputError("the factors must all be square of one size, got "
                         + ", ".join(str(a.shape) for a in mats))
    if not all(np.all(np.isfinite(a)) for a in mats):
        return PeriodicEigenvalues(np.full(n, np.nan, dtype=complex), "eig")
    product = mats[0]
    for a in mats[1:]:
        product = a @ product
    plain = _sorted(np.linalg.eigvals(product))
    moduli = np.abs(plain)
    if len(mats) == 1 or moduli[0] <= spread * moduli[-1] or moduli[0] <= plain_up_to:
        # one factor, or every multiplier within ``spread`` of the largest: the plain
        # product's rounding (eps times the largest) is negligible for all of them
        return PeriodicEigenvalues(plain, "eig", 0, (n,))
    q1 = _start_basis(product)
    values = plain
    blocks: list[tuple[int, int]] = [(0, n)]
    previous: NDArray[np.float64] | None = None
    sweeps = 0
    while sweeps < max_sweeps:
        sweeps += 1
        q = q1
        rs = []
        for a in mats:
            q_next, r = np.linalg.qr(a @ q)
            signs = np.where(np.diag(r) < 0, -1.0, 1.0)  # a unique factorisation
            rs.append(signs[:, None] * r)
            q = q_next * signs
        z = q1.T @ q  # Q_1^T A_m ... A_1 Q_1 = Z R_m ... R_1
        coupling = _lower_left(z)
        accept = coupling <= _DEFLATE
        if previous is not None:
            # a coupling that no longer shrinks sits at the rounding level of the factors
            # (an ill-conditioned factor's own noise): dropping it perturbs the last factor
            # by no more than the sweep itself does
            accept |= (coupling <= _STAGNANT) & (coupling > 0.5 * previous)
        cuts = [0, *(int(i) + 1 for i in np.flatnonzero(accept)), n]
        blocks = list(zip(cuts[:-1], cuts[1:], strict=True))
        parts = []
        done = True
        for lo, hi in blocks:
            block = z[lo:hi, lo:hi] @ rs[-1][lo:hi, lo:hi]
            for r in rs[-2::-1]:
                block = block @ r[lo:hi, lo:hi]
            part = np.linalg.eigvals(block)
            parts.append(part)
            mod = np.abs(part)
            if hi - lo > 1 and mod.max() > spread * max(mod.min(), 1e-300):
                done = False
        values = _sorted(np.concatenate(parts))
        converging = previous is None or bool(np.any((coupling < 0.5 * previous) & ~accept))
        if done or not converging:
            break
        previous = coupling
        q1 = q
    return PeriodicEigenvalues(values, "periodic", sweeps,
                               tuple(int(hi - lo) for lo, hi in blocks))


def product_multipliers(factors: Sequence[NDArray[np.float64]]) -> NDArray[np.complex128]:
    """The eigenvalues of A_m ... A_1 (factors A_1 first), by decreasing modulus, by the
    periodic method where the plain product would lose the small ones."""
    return periodic_eigenvalues(factors).values
