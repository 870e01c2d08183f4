"""The fitted response to one recording: what the identification compared, computed once.

:func:`~stickslip.identify.fit.identify` stores one :class:`FitResponse` per recording (fitted
and validation data) in :attr:`FitResult.responses <stickslip.identify.fit.FitResult>`, from
the final estimates, so that figures and tables draw from it without simulating again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: names of the two channels (disc 0 and disc 1), in the order of the arrays' first axis; on
#: a rig channel 0 is the top inertia (theta_u), channel 1 the monitored inertia (theta_l)
DISCS: tuple[str, str] = ("upper", "lower")
#: unit of the fitted quantity
QUANTITY_UNITS: dict[str, str] = {"velocities": "rad/s", "angles": "rad"}
#: the roles of a recording in an identification
ROLES: tuple[str, str] = ("fit", "validation")


def fit_percent(measured: NDArray[np.float64], simulated: NDArray[np.float64]) -> float:
    """Normalised fit 100 (1 - |y_sim - y| / |y - mean y|) [%] of one channel.

    100 is a perfect fit, 0 no better than the mean of the measurement; 0 is returned for a
    constant measurement (no spread to explain).
    """
    spread = np.linalg.norm(measured - measured.mean())
    if not spread > 0:
        return 0.0
    return float(100.0 * (1.0 - np.linalg.norm(simulated - measured) / spread))


@dataclass(frozen=True, eq=False)
class FitResponse:
    """Measured and simulated response of the fitted model to one recording.

    Arrays have shape (2, n): row 0 is the upper disc, row 1 the lower disc (on a rig: the
    top inertia and the monitored inertia, the lowest with friction), at the recorded times
    ``t``.

    Attributes
    ----------
    name : str
        The recording's ``source``.
    role : {"fit", "validation"}
        Whether the recording was fitted or only used to validate the fit.
    quantity : {"velocities", "angles"}
        What the residuals compare: Savitzky-Golay velocities of the angles [rad/s] (measured
        and simulated angles through the same filter), or the angles [rad].
    t : array (n,)
        Sample times [s].
    measured, simulated : array (2, n)
        The fitted quantity, measured and simulated with the final estimates [rad/s or rad].
    fit_percent : dict
        ``"upper"``/``"lower"`` -> normalised fit of this recording [%] (see
        :func:`fit_percent`).
    angles_measured, angles_simulated : array (2, n)
        Disc angles theta_u, theta_l [rad] (the simulation includes fitted angle offsets).
    speeds_measured : array (2, n)
        Velocities from the measured angles (Savitzky-Golay, the fit's windows) [rad/s].
    speeds_simulated : array (2, n)
        The simulated disc speeds omega_u, omega_l as integrated (unfiltered) [rad/s].
    """

    name: str
    role: str
    quantity: str
    t: NDArray[np.float64]
    measured: NDArray[np.float64]
    simulated: NDArray[np.float64]
    fit_percent: dict[str, float]
    angles_measured: NDArray[np.float64]
    angles_simulated: NDArray[np.float64]
    speeds_measured: NDArray[np.float64]
    speeds_simulated: NDArray[np.float64]

    @property
    def residuals(self) -> NDArray[np.float64]:
        """simulated - measured of the fitted quantity, shape (2, n) [rad/s or rad]."""
        out: NDArray[np.float64] = self.simulated - self.measured
        return out

    @property
    def angle_residuals(self) -> NDArray[np.float64]:
        """Simulated - measured angles, shape (2, n) [rad] (whatever was fitted)."""
        out: NDArray[np.float64] = self.angles_simulated - self.angles_measured
        return out

    @property
    def unit(self) -> str:
        """Unit of the fitted quantity: ``"rad/s"`` or ``"rad"``."""
        return QUANTITY_UNITS[self.quantity]

    def to_dict(self, *, samples: bool = False) -> dict[str, Any]:
        """The record's description; with ``samples`` also every array (as lists)."""
        out: dict[str, Any] = {"name": self.name, "role": self.role, "quantity": self.quantity,
                               "unit": self.unit, "samples": int(self.t.size),
                               "fit_percent": dict(self.fit_percent)}
        if samples:
            out.update({key: getattr(self, key).tolist() for key in (
                "t", "measured", "simulated", "angles_measured", "angles_simulated",
                "speeds_measured", "speeds_simulated")})
        return out
