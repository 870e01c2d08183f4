"""Can the data tell the free parameters apart?

The singular values of the sensitivity matrix (Jacobian of the residuals, columns scaled by
the parameter values) show directions of the free parameters that leave the residuals
unchanged. With only the voltage and the angles measured, multiplying every torque-like
parameter and both inertias by one factor (:data:`TORQUE_SCALE_GROUP`) leaves the angles
unchanged (divide the equations of motion by that factor): if all of them are free,
:func:`check_identifiability` raises :class:`~stickslip.errors.IdentifiabilityError` naming
them, instead of the fit returning arbitrary numbers. The group is the reference set-up's
(Parameters, or a rig of the reference layout, by Table 1 name or by rig path); on other rigs
the check relies on the singular values alone. See ``docs/identification.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import IdentifiabilityError
from ..rig import TABLE_1_PATHS
from ..system import table_names

if TYPE_CHECKING:
    from .fit import FitOptions
    from .problem import FitProblem

#: parameters that scale together with the torque scale (see the module docstring)
TORQUE_SCALE_GROUP = ("J_u", "k_m", "T_su", "dT_su", "b_u", "db_u", "k_theta", "J_l", "T_sl",
                      "T_cl", "b_l")


def torque_scale_members(problem: FitProblem) -> list[str]:
    """The free parameters of :data:`TORQUE_SCALE_GROUP` (by Table 1 name or rig path) if all
    of the group are free on a system of the reference layout, else an empty list."""
    from .problem import canonical_path

    system = problem.initial
    if not (table_names(system) or system.aliases()):
        return []
    group = {TABLE_1_PATHS[name] for name in TORQUE_SCALE_GROUP}
    target = {name: canonical_path(system, name) for name in problem.free}
    if not group <= set(target.values()):
        return []
    return [name for name in problem.free if target[name] in group]


def _probe(problem: FitProblem, z: NDArray[np.float64], direction: NDArray[np.float64],
           scale: float, step: float = 1e-2) -> float:
    """How much the residual changes along ``direction`` (central difference, relative to
    ``scale``, the largest singular value). Zero to the integrator's accuracy on a true null
    direction, whatever the accuracy of the individual Jacobian columns."""
    full = np.zeros(z.size)
    full[:direction.size] = direction / np.linalg.norm(direction)
    change = problem.residual(z + step * full) - problem.residual(z - step * full)
    return float(np.linalg.norm(change) / (2 * step) / scale)


def check_identifiability(problem: FitProblem, z: NDArray[np.float64], options: FitOptions
                          ) -> NDArray[np.float64]:
    """Singular values of the scaled sensitivity matrix; raise if a direction of the free
    parameters leaves the residual unchanged.

    The Jacobian columns of a non-smooth model are inaccurate (a parameter moves the stick
    and slip events, and a residual sampled at fixed times is only piecewise smooth in it):
    on the test rig the exact torque-scale invariance showed as a singular value of 2e-4
    relative, the same size as genuinely weak directions. Small singular directions are
    therefore only candidates; each is probed by simulating along it (a change below
    ``rank_tol`` relative is a null direction), and so is the torque scale whenever all its
    parameters are free.

    Parameters
    ----------
    problem : FitProblem
        The residuals.
    z : array
        Optimiser variables (scaled free parameters, then angle offsets) at which to check.
    options : FitOptions
        ``rank_tol`` is used.

    Returns
    -------
    array
        Singular values of the free parameters' columns, largest first.

    Raises
    ------
    IdentifiabilityError
        Naming the parameters that cannot be told apart.
    """
    free = problem.free
    jac = problem.jacobian(z, step=1e-3, central=True)[:, :len(free)]  # not the offsets
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    if sv[0] == 0 or not np.all(np.isfinite(sv)):
        raise IdentifiabilityError("the measured angles do not depend on the free parameters "
                                   "at all (no excitation?)", [])
    members = torque_scale_members(problem)
    if members:
        # scaling every member by one factor: along z itself (signed, as the start is)
        direction = np.array([z[i] if n in members else 0.0 for i, n in enumerate(free)])
        change = _probe(problem, z, direction, sv[0])
        if change < options.rank_tol:
            raise IdentifiabilityError(
                "the data cannot tell these parameters apart: "
                f"{', '.join(members)} (scaling them all by "
                f"one factor changes the residual by {change:.1e} relative); with only voltage "
                "and angles measured, scaling every torque-like parameter and both inertias "
                "leaves the angles unchanged: fix one of them (a measured inertia J_u or J_l, "
                "or the motor constant k_m from its data sheet)", members)
    for k in np.flatnonzero(sv / sv[0] < 1e-2)[::-1]:
        change = _probe(problem, z, vt[k], sv[0])
        if change < options.rank_tol:
            involved = [free[i] for i in np.flatnonzero(np.abs(vt[k]) > 0.1)]
            raise IdentifiabilityError(
                "the data cannot tell these parameters apart: "
                f"{', '.join(involved)} (a combination of them changes the residual by "
                f"{change:.1e} relative); fix one of them, or record a richer excitation",
                involved)
    return np.asarray(sv, dtype=float)
