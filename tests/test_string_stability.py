"""Where the steady rotation of a drill string loses stability (issue 30, item 6).

Evidence: the equilibria of ``well-a`` (coarsened to 12 elements, a PI top drive at the
set-point W) followed in ``string.f_rat`` up to the edge of its domain (f_rat = 1, a kinetic
level equal to the static one: the parameter's difference quotient turns one-sided there),
and the Hopf point on them against an independent reference: the Jacobian of Newton's law at
the steady rotation, assembled here by hand from the rig's numbers (inertias, damping to
ground, springs and their dampers, each node's Stribeck slope -(T_s - T_c)/omega_s
exp(-W/omega_s), the PI's K_p and K_i on the top drive), in twist coordinates so that no
rigid rotation is left, and the root in f_rat of its critical pair's real part by Brent's
method. The likely wrong codes (a friction slope taken at the static level, a node's share
counted twice, the controller's integral state left out, the range end refused) move the Hopf
point by far more than the 1e-9 asserted or end the branch in an error.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from stickslip.analysis.equilibrium_continuation import equilibria_along
from stickslip.rig import Rig

W = 4.0  # the set-point [rad/s] (38 rpm): Well A's steady rotation is unstable at f_rat 0.4


def newton_jacobian(rig: Rig, omega: float) -> np.ndarray:
    """The Jacobian of the linearised chain at steady rotation at ``omega`` [rad/s], state
    (z, alpha_1 .. alpha_{n-1}, omega_0 .. omega_{n-1}) with z the PI's integral of the speed
    error [rad] and alpha_j = theta_{j-1} - theta_j the springs' twists [rad]."""
    n = len(rig.inertias)
    inertia = np.array([i.J for i in rig.inertias])
    ground = np.array([i.damping for i in rig.inertias])
    slope = np.zeros(n)
    for j, node in enumerate(rig.inertias):
        law = node.friction
        if law is not None:
            slope[j] = -(law.T_s - law.T_c) / law.omega_s * np.exp(-omega / law.omega_s)
    k = np.array([s.k for s in rig.springs])
    c = np.array([s.c for s in rig.springs])
    k_p, k_i = rig.drive.controller.K_p, rig.drive.controller.K_i
    size = 2 * n
    a = np.zeros((size, size))
    iz, ia, iw = 0, 1, n
    a[iz, iw] = -1.0  # dz/dt = W - omega_0
    for j in range(n - 1):
        a[ia + j, iw + j], a[ia + j, iw + j + 1] = 1.0, -1.0
    for j in range(n):
        row = iw + j
        if j == 0:  # the motor torque K_p (W - omega_0) + K_i z
            a[row, iz] += k_i
            a[row, iw] -= k_p
        a[row, iw + j] -= ground[j] + slope[j]
        if j > 0:  # the spring above: k alpha_j + c (omega_{j-1} - omega_j)
            a[row, ia + j - 1] += k[j - 1]
            a[row, iw + j - 1] += c[j - 1]
            a[row, iw + j] -= c[j - 1]
        if j < n - 1:  # the spring below
            a[row, ia + j] -= k[j]
            a[row, iw + j] -= c[j]
            a[row, iw + j + 1] += c[j]
        a[row] /= inertia[j]
    return a


def critical_pair(rig: Rig, omega: float) -> complex:
    values = np.linalg.eigvals(newton_jacobian(rig, omega))
    values = values[np.abs(values.imag) > 1e-9]
    return complex(values[np.argmax(values.real)])


def test_hopf_of_the_steady_rotation_in_f_rat_is_that_of_newtons_law():
    rig = Rig.builtin("well-a").replace_path("string.elements", 12)

    def margin(f_rat: float) -> float:
        return critical_pair(rig.replace_path("string.f_rat", f_rat), W).real

    assert margin(0.4) > 0 > margin(1.0)  # the reference has one crossing in the range
    f_hopf = brentq(margin, 0.4, 1.0, xtol=1e-15)
    pair = critical_pair(rig.replace_path("string.f_rat", f_hopf), W)

    branch = equilibria_along(rig, "string.f_rat", (0.4, 1.0), u=W)  # to the domain's edge
    hopf = [sp for sp in branch.special_points if sp.kind == "hopf"]
    assert len(hopf) == 1, branch.summary()
    assert hopf[0].value == pytest.approx(f_hopf, rel=1e-9, abs=0)
    assert hopf[0].omega == pytest.approx(W, rel=1e-12)
    assert hopf[0].info["frequency"] == pytest.approx(abs(pair.imag), rel=1e-8)
    assert hopf[0].stability_change == "unstable -> stable"
    table = branch.to_dataframe()  # the column "u" holds the branch parameter, f_rat
    assert table["u"].max() == pytest.approx(1.0, abs=1e-6)  # followed to the domain's edge
    for f_rat, largest in zip(table["u"][::10], table["max_real_eigenvalue"][::10],
                              strict=True):
        values = np.linalg.eigvals(newton_jacobian(rig.replace_path("string.f_rat", f_rat), W))
        assert largest == pytest.approx(values.real.max(), rel=1e-7, abs=1e-9), f_rat
