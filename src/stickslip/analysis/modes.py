"""Natural torsional modes of a rig: frequencies, damping ratios and mode shapes.

The linearised chain without friction and drive: the inertias J_i (mass matrix M), the
springs k_i (stiffness K, tridiagonal) and the dampers (spring dampers c_i and the damping to
ground d_i: C). With the top *held* (a stiff top drive: the top inertia fixed) or *free*
(its inertia free; the rigid rotation, at zero frequency, left out), the undamped natural
frequencies and shapes solve K phi = omega^2 M phi (a symmetric tridiagonal eigenproblem
after scaling by M^-1/2, lowest first); the damping ratio of each mode comes from the damped
eigenproblem det(lambda^2 M + lambda C + K) = 0: zeta = -Re(lambda) / |lambda| of the
eigenvalue next to i omega (for the light damping of drill strings; with damping proportional
to mass, as the distributed damping k_t of a string with the top held, zeta = k_t / (2 omega)
exactly). Friction is left out (stuck or slipping, it is not a spring), as is a controller.

On a rig made from a drill string the frequencies converge to those of the continuous shaft
(:meth:`stickslip.drillstring.DrillString.continuous_frequencies`) as the elements are
refined, at second order in the element length (``docs/strings.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._result import ResultBase
from .._validate import short_repr
from ..errors import InputError
from ..rig import Rig
from ..system import SystemLike, as_rig

TOPS: tuple[str, ...] = ("held", "free")
#: largest state size solved by a dense eigenvalue call (beyond: shift-invert per mode)
DENSE_LIMIT = 1200


@dataclass(frozen=True, eq=False)
class NaturalModes(ResultBase):
    """The lowest natural modes of a rig (see the module docstring).

    Attributes
    ----------
    rig : str
        The rig's name.
    top : str
        ``held`` or ``free``.
    frequencies : array (K,)
        Undamped natural frequencies [Hz], lowest first.
    damping_ratios : array (K,)
        zeta of each mode [-] (0 without damping).
    shapes : array (K, N)
        Angle amplitudes of every inertia, top to bottom (0 at a held top), scaled to a
        largest magnitude of 1 with the bottom's sign positive.
    names : tuple of str
        The inertias.
    depths : array (N,) or None
        Measured depth [m] of every inertia of a rig made from a drill string.
    continuous : array (K,) or None
        The continuous string's frequencies [Hz] (a rig made from a drill string).
    """

    rig: str
    top: str
    frequencies: NDArray[np.float64]
    damping_ratios: NDArray[np.float64]
    shapes: NDArray[np.float64] = field(repr=False)
    names: tuple[str, ...] = ()
    depths: NDArray[np.float64] | None = field(default=None, repr=False)
    continuous: NDArray[np.float64] | None = None

    @property
    def periods(self) -> NDArray[np.float64]:
        """1 / frequency [s]."""
        return np.asarray(1.0 / self.frequencies)

    def to_dict(self) -> dict[str, Any]:
        modes = [{"frequency_hz": float(f), "period_s": float(1.0 / f),
                  "damping_ratio": float(z), "shape": s.tolist()}
                 for f, z, s in zip(self.frequencies, self.damping_ratios, self.shapes,
                                    strict=True)]
        out: dict[str, Any] = {"rig": self.rig, "top": self.top, "modes": modes,
                               "inertias": list(self.names)}
        if self.depths is not None:
            out["depth"] = self.depths.tolist()
        if self.continuous is not None:
            out["continuous_frequency_hz"] = self.continuous.tolist()
        return out

    def to_dataframe(self) -> Any:
        import pandas as pd

        frame = pd.DataFrame({"mode": np.arange(1, self.frequencies.size + 1),
                              "frequency_hz": self.frequencies, "period_s": self.periods,
                              "damping_ratio": self.damping_ratios})
        if self.continuous is not None:
            frame["continuous_hz"] = self.continuous
        return frame

    def summary(self) -> str:
        lines = [f"natural modes of {self.rig!r}, top {self.top}"
                 + (" (its rigid rotation left out)" if self.top == "free" else "")
                 + "; friction and controller left out:"]
        for k, (f, z) in enumerate(zip(self.frequencies, self.damping_ratios, strict=True)):
            text = f"  {k + 1}: {f:.6g} Hz, period {1.0 / f:.6g} s, damping ratio {z:.3g}"
            if self.continuous is not None:
                c = self.continuous[k]
                text += f"; continuous string {c:.6g} Hz ({f / c - 1.0:+.2e})"
            lines.append(text)
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None) -> Any:
        from ..plots.modes import plot_modes

        return plot_modes(self, path)


def structure(rig: Rig) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                 NDArray[np.float64], NDArray[np.float64]]:
    """``(J, k, c, d)``: the inertias [kg m^2/rad], spring stiffnesses [N m/rad], spring
    dampers and damping to ground [N m s/rad] of the chain, top to bottom."""
    J = np.array([i.J for i in rig.inertias])
    k = np.array([s.k for s in rig.springs])
    c = np.array([s.c for s in rig.springs])
    d = np.array([i.damping for i in rig.inertias])
    return J, k, c, d


def _tridiagonal(J: NDArray[np.float64], k: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Diagonal and off-diagonal of a chain's stiffness matrix (springs between
    neighbours; no spring to ground)."""
    n = J.size
    diag = np.zeros(n)
    diag[:-1] += k
    diag[1:] += k
    return diag, -k


def natural_modes(system: SystemLike, *, top: str = "held", count: int = 4) -> NaturalModes:
    """The ``count`` lowest natural modes of a rig (see the module docstring).

    Parameters
    ----------
    system : Rig or Parameters
    top : {"held", "free"}
        The top inertia fixed (a stiff top drive), or free with its inertia.
    count : int
        Modes wanted (>= 1; fewer if the chain has fewer).

    Returns
    -------
    NaturalModes

    Raises
    ------
    InputError
        For an unknown ``top``, a count below 1, or a chain without modes (one inertia).
    """
    from scipy.linalg import eigh_tridiagonal

    rig = as_rig(system)
    if top not in TOPS:
        raise InputError(f"top = {top!r} must be held or free")
    if (isinstance(count, bool) or not isinstance(count, (int, np.integer))
            or not 1 <= count <= 1_000_000):
        raise InputError(f"count = {short_repr(count)} must be a whole number in [1, 1e6]")
    J, k, c, d = structure(rig)
    kd, ko = _tridiagonal(J, k)
    cd, co = _tridiagonal(J, c)
    cd = cd + d
    first = 1 if top == "held" else 0  # held: the top's row and column go
    J_, kd_, ko_, cd_, co_ = J[first:], kd[first:], ko[first:], cd[first:], co[first:]
    n = J_.size
    rigid = 0 if top == "held" else 1
    available = n - rigid
    if available < 1:
        raise InputError(f"rig {rig.name!r} has no torsional mode with the top {top} (it has "
                         f"{rig.n} inertia(s))")
    count = int(min(count, available))
    scale = 1.0 / np.sqrt(J_)
    diag = kd_ * scale ** 2
    off = ko_ * scale[:-1] * scale[1:]
    if n == 1:
        w2, vecs = np.array([diag[0]]), np.ones((1, 1))
    else:
        w2, vecs = eigh_tridiagonal(diag, off, select="i",
                                    select_range=(rigid, rigid + count - 1))
    omega = np.sqrt(np.maximum(w2, 0.0))
    shapes_free = vecs * scale[:, None]  # M^-1/2 v
    shapes = np.zeros((count, rig.n))
    for m in range(count):
        phi = shapes_free[:, m]
        phi = phi / np.max(np.abs(phi))
        if phi[-1] < 0 or (phi[-1] == 0 and phi[np.argmax(np.abs(phi))] < 0):
            phi = -phi
        shapes[m, first:] = phi
    zeta = _damping_ratios(J_, kd_, ko_, cd_, co_, omega)
    depths = continuous = None
    if rig.string is not None:
        depths = np.asarray(rig.string.discretisation.x, dtype=float)
        continuous = np.asarray(rig.string.continuous_frequencies(top, count), dtype=float)
    return NaturalModes(rig=rig.name, top=top, frequencies=omega / (2.0 * math.pi),
                        damping_ratios=zeta, shapes=shapes, names=rig.names, depths=depths,
                        continuous=continuous)


def _damping_ratios(J: NDArray[np.float64], kd: NDArray[np.float64], ko: NDArray[np.float64],
                    cd: NDArray[np.float64], co: NDArray[np.float64],
                    omega: NDArray[np.float64]) -> NDArray[np.float64]:
    """zeta = -Re(lambda)/|lambda| of the damped eigenvalue next to i omega for each mode
    (dense for small chains, shift-invert per mode beyond :data:`DENSE_LIMIT` states)."""
    if not (np.any(cd) or np.any(co)):
        return np.zeros(omega.size)
    import scipy.sparse as sp

    n = J.size
    inv = 1.0 / J
    stiff = sp.diags([ko, kd, ko], [-1, 0, 1], shape=(n, n)) if n > 1 else sp.diags([kd])
    damp = sp.diags([co, cd, co], [-1, 0, 1], shape=(n, n)) if n > 1 else sp.diags([cd])
    minv = sp.diags(inv)
    a = sp.bmat([[None, sp.identity(n)], [-(minv @ stiff), -(minv @ damp)]], format="csc")
    out = np.empty(omega.size)
    if 2 * n <= DENSE_LIMIT:
        lam = np.linalg.eigvals(a.toarray())
        upper = lam[lam.imag > 0]
        for m, w in enumerate(omega):
            near = upper[np.argmin(np.abs(np.abs(upper) - w))] if upper.size else -w + 0j
            out[m] = -near.real / abs(near)
        return out
    from scipy.sparse.linalg import eigs

    for m, w in enumerate(omega):
        lam = eigs(a.astype(complex), k=1, sigma=1j * w, return_eigenvectors=False)[0]
        out[m] = -lam.real / abs(lam)
    return out


__all__ = ["NaturalModes", "TOPS", "natural_modes"]
