"""Helpers shared by the test modules (imported as ``from helpers import ...``).

Fixtures live in ``conftest.py``; plain functions and constants that tests call live here, so
that no test imports ``conftest`` as a module.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np
import pytest

#: the shared measured data (outside the repository); STICKSLIP_UFRJ_DATA overrides the folder
UFRJ_DIR = Path(os.environ.get("STICKSLIP_UFRJ_DATA",
                               Path(__file__).resolve().parents[2] / "shared" / "data"
                               / "ufrj-rig"))
UFRJ_FILE = UFRJ_DIR / "175_completo.mat" if UFRJ_DIR.is_dir() else UFRJ_DIR


def require_chromium() -> str:
    """The browser for the rendering tests, or skip; with STICKSLIP_REQUIRE_BROWSER=1 (set by
    .ci/run) fail instead, so that CI cannot pass by skipping.

    Called in the test body, not a fixture, so a missing browser is a FAILED test rather
    than a setup ERROR.
    """
    from stickslip.report.browser import find_chromium

    path = find_chromium()
    if path is None:
        message = "Chromium not installed (apt-get install chromium); .ci/run installs it"
        if os.environ.get("STICKSLIP_REQUIRE_BROWSER") == "1":
            pytest.fail(f"STICKSLIP_REQUIRE_BROWSER=1 but no browser found: {message}. "
                        "Set STICKSLIP_CHROMIUM to its path if it is installed elsewhere.",
                        pytrace=False)
        pytest.skip(message)  # reason: no browser on this machine (CI sets REQUIRE_BROWSER)
    return path


def require_ufrj_data() -> Path:
    """The UFRJ recording (``../shared/data/ufrj-rig/175_completo.mat``), or skip with the
    reason: the measured data live outside the repository, and a clean checkout (as CI runs
    it) does not have them. Where they must be present, STICKSLIP_REQUIRE_DATA=1 turns the
    skip into a failure."""
    if not UFRJ_FILE.is_file():
        message = (f"the UFRJ recording is not at {UFRJ_FILE} (it lives outside the "
                   "repository, in ../shared/data/ufrj-rig; STICKSLIP_UFRJ_DATA points "
                   "elsewhere)")
        if os.environ.get("STICKSLIP_REQUIRE_DATA") == "1":
            pytest.fail(f"STICKSLIP_REQUIRE_DATA=1 but {message}", pytrace=False)
        pytest.skip(message)  # reason: the measured data are outside this checkout
    return UFRJ_FILE


def load_example(name: str):
    """The module of ``examples/<name>.py`` (the examples are scripts, not a package)."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"{name}_example", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def assert_png(path: Path, min_side: int = 200) -> None:
    """A complete PNG (signature, IHDR first, IEND last) of at least ``min_side`` pixels a
    side whose pixels are not all one colour (a figure, not an empty canvas)."""
    import matplotlib.image

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    assert min(width, height) >= min_side
    assert data[-12:-4] == b"\x00\x00\x00\x00IEND"  # the empty IEND chunk: not truncated
    assert np.ptp(matplotlib.image.imread(path)[..., :3]) > 0.5


# -- the paper's closed forms (Mihajlovic et al., section 4.1), the reference the chain code is
# held to: written out here from the paper's equations, independently of stickslip's own
# (analysis.chain.Chain.characteristic_coefficients and stability_threshold serve a rig's
# results; these check them and the eigenvalue code)
def paper_characteristic_coefficients(p, slope_upper, slope_lower):
    """(a2, a1, a0) of lambda^3 + a2 lambda^2 + a1 lambda + a0, the characteristic polynomial
    of the reference set-up's linearisation at an isolated equilibrium with friction slopes
    c_u, c_l [N m s/rad] (the paper's section 4.1). Vectorised."""
    cu, cl = slope_upper / p.J_u, slope_lower / p.J_l
    return (cu + cl, cu * cl + p.k_theta / p.J_u + p.k_theta / p.J_l,
            p.k_theta * (slope_upper + slope_lower) / (p.J_u * p.J_l))


def paper_routh_hurwitz_margin(p, omega):
    """a2 a1 - a0 at the isolated equilibria of speeds omega [rad/s] (zero at a Hopf point),
    with the slopes of the paper's laws (3) and (4)."""
    a2, a1, a0 = paper_characteristic_coefficients(p, p.upper_friction().slope(omega),
                                                   p.lower_friction().slope(omega))
    return a2 * a1 - a0


# -- a chain's linearisation written out from Newton's law, the reference the batched and the
# compiled Jacobians of rigs with any number of inertias are held to
def stribeck_slope(law, w):
    """dT/domega of a Stribeck law at omega > 0, differentiated by hand (closed form):
    -(T_s - T_c) (delta / omega_s) (w / omega_s)^(delta - 1) exp(-(w / omega_s)^delta) + b."""
    r = w / law.omega_s
    return (-(law.T_s - law.T_c) * law.delta / law.omega_s * r ** (law.delta - 1.0)
            * np.exp(-r ** law.delta) + law.b)


def chain_jacobian_by_hand(rig, omega):
    """The Jacobian of a chain's isolated equilibrium at common speed omega [rad/s],
    assembled here from Newton's law spring by spring (not inertia by inertia, as
    Chain._structure does, nor from the compiled variational equations; a controller's
    torque is left out). The state is (twists, speeds) with alpha_i' = omega_(i+1) - omega_i;
    spring i (k_i, c_i) pushes its upper inertia with k_i alpha_i + c_i (omega_(i+1) -
    omega_i) and its lower one with the opposite torque; every inertia loses its damping to
    ground and its scaled friction slope (Stribeck laws, :func:`stribeck_slope`). A kinematic
    top's speed row and column are dropped."""
    n = rig.n
    size = 2 * n - 1
    a = np.zeros((size, size))
    torque = np.zeros((n, size))  # torque on each inertia per unit of each state
    for i, spring in enumerate(rig.springs):
        up, down = n - 1 + i, n + i  # the speeds of the inertias above and below
        a[i, down], a[i, up] = 1.0, -1.0
        for row, sign in ((i, 1.0), (i + 1, -1.0)):
            torque[row, i] += sign * spring.k
            torque[row, down] += sign * spring.c
            torque[row, up] -= sign * spring.c
    for j, inertia in enumerate(rig.inertias):
        slope = inertia.damping
        if inertia.friction is not None:
            slope += inertia.torque_scale * float(stribeck_slope(inertia.friction, omega))
        torque[j, n - 1 + j] -= slope
        a[n - 1 + j] = torque[j] / inertia.J
    keep = [k for k in range(size) if not (rig.drive.kinematic and k == n - 1)]
    return a[np.ix_(keep, keep)]
