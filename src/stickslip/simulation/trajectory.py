"""The result of a simulation: sampled states, modes, events, counters and status.

Units: time [s], angles [rad], angular velocities [rad/s], input [V]. Modes are the strings
``"slip+"``, ``"slip-"``, ``"stick"`` in tables and files, codes +1/-1/0 in arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._codes import OK, STICK
from .._io import atomic_write
from .._result import ResultBase
from ..model import DISC_NAMES
from ..vocabulary import MODE_NAMES, Status

if TYPE_CHECKING:
    import pandas as pd

#: readable messages of the integrator's status codes (see :class:`stickslip.vocabulary.Status`)
STATUS_MESSAGES: dict[int, str] = {int(status): status.message for status in Status}

CSV_COLUMNS = ("t", "alpha", "theta_u", "theta_l", "omega_u", "omega_l", "mode_u", "mode_l", "u")
CSV_UNITS = ("s", "rad", "rad", "rad", "rad/s", "rad/s", "-", "-", "V")


class ModeChange(NamedTuple):
    """The record of a mode change of one disc at ``time`` [s] (what the integrator located
    when a guard was crossed)."""

    time: float
    disc: str  # "upper" or "lower"
    from_mode: str
    to_mode: str


#: deprecated name of :class:`ModeChange` (kept for one release)
Event = ModeChange


@dataclass(frozen=True, eq=False)
class Trajectory(ResultBase):
    """A simulated trajectory of the drill-string model.

    Attributes
    ----------
    t : array (n,)
        Sample times [s] (the user's rate, plus t_end).
    alpha, theta_u, theta_l : arrays (n,)
        String twist theta_l - theta_u, upper and lower disc angles [rad].
    omega_u, omega_l : arrays (n,)
        Disc velocities [rad/s].
    mode_u, mode_l : int8 arrays (n,)
        Mode codes at the samples (+1 slip+, -1 slip-, 0 stick). For the switch and smoothed
        models, stick means |omega| <= eps (a diagnostic, not a constraint).
    u : array (n,)
        Input voltage at the samples [V].
    events : tuple of ModeChange
        Mode changes in time order (event-driven method only).
    x_final : array (3,)
        ``(alpha, omega_u, omega_l)`` at ``t_final``.
    modes_final : (int, int)
        Modes at ``t_final``.
    t_final : float
        Time at which integration stopped [s] (t_end on success).
    method : str
        ``"event"``, ``"switch"`` or ``"smooth"``.
    counters : dict
        ``steps``, ``rejected``, ``rhs_evaluations``, ``events``, ``event_iterations``,
        ``zero_duration_events``.
    status : int
        0 on success, see :class:`stickslip.vocabulary.Status`.
    message : str
        Readable status.
    """

    t: NDArray[np.float64]
    alpha: NDArray[np.float64]
    theta_u: NDArray[np.float64]
    theta_l: NDArray[np.float64]
    omega_u: NDArray[np.float64]
    omega_l: NDArray[np.float64]
    mode_u: NDArray[np.int8]
    mode_l: NDArray[np.int8]
    u: NDArray[np.float64]
    events: tuple[ModeChange, ...]
    x_final: NDArray[np.float64]
    modes_final: tuple[int, int]
    t_final: float
    method: str
    counters: dict[str, int] = field(default_factory=dict)
    status: int = OK
    message: str = Status.OK.message

    @property
    def success(self) -> bool:
        """True if integration reached t_end."""
        return self.status == OK

    @property
    def states(self) -> NDArray[np.float64]:
        """``(n, 3)`` array of ``(alpha, omega_u, omega_l)``."""
        return np.column_stack([self.alpha, self.omega_u, self.omega_l])

    def event_times(self, disc: str | None = None, to_mode: str | None = None
                    ) -> NDArray[np.float64]:
        """Times [s] of the events of one disc (``"upper"``/``"lower"``) into one mode."""
        return np.array([e.time for e in self.events
                         if (disc is None or e.disc == disc)
                         and (to_mode is None or e.to_mode == to_mode)])

    def to_dataframe(self) -> pd.DataFrame:
        """The samples as a pandas DataFrame with the CSV columns (modes as names)."""
        import pandas as pd

        return pd.DataFrame({
            "t": self.t, "alpha": self.alpha, "theta_u": self.theta_u,
            "theta_l": self.theta_l, "omega_u": self.omega_u, "omega_l": self.omega_l,
            "mode_u": _mode_names(self.mode_u), "mode_l": _mode_names(self.mode_l), "u": self.u,
        })

    def events_dataframe(self) -> pd.DataFrame:
        """The events as a DataFrame (time [s], disc, from_mode, to_mode)."""
        import pandas as pd

        return pd.DataFrame(list(self.events), columns=list(ModeChange._fields))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: run metadata, the samples by CSV column (modes as names) and the
        mode changes."""
        return {
            "method": self.method, "status": self.status, "message": self.message,
            "t_final": self.t_final, "counters": dict(self.counters),
            "x_final": self.x_final, "modes_final": [MODE_NAMES[m] for m in self.modes_final],
            "units": dict(zip(CSV_COLUMNS, CSV_UNITS, strict=True)),
            "samples": {"t": self.t, "alpha": self.alpha, "theta_u": self.theta_u,
                        "theta_l": self.theta_l, "omega_u": self.omega_u,
                        "omega_l": self.omega_l, "mode_u": _mode_names(self.mode_u),
                        "mode_l": _mode_names(self.mode_l), "u": self.u},
            "events": [e._asdict() for e in self.events],
        }

    def to_csv(self, path: str | Path) -> None:
        """Write the samples as CSV (atomically) with a units header comment.

        Columns: ``t, alpha, theta_u, theta_l, omega_u, omega_l, mode_u, mode_l, u``; lines
        starting with ``#`` are comments (read with ``pandas.read_csv(path, comment="#")``).
        """
        names_u = _mode_names(self.mode_u)
        names_l = _mode_names(self.mode_l)
        numeric = (self.t, self.alpha, self.theta_u, self.theta_l, self.omega_u, self.omega_l)

        def write(handle: Any) -> None:
            handle.write(f"# stickslip trajectory, method={self.method}, status={self.status} "
                         f"({self.message})\n")
            handle.write("# units: " + ", ".join(f"{c} [{u}]" for c, u in
                                                zip(CSV_COLUMNS, CSV_UNITS, strict=True)) + "\n")
            handle.write("# modes: slip+ (omega > 0), slip- (omega < 0), stick (omega = 0)\n")
            handle.write(",".join(CSV_COLUMNS) + "\n")
            for i in range(self.t.shape[0]):
                row = [repr(float(col[i])) for col in numeric]
                row += [names_u[i], names_l[i], repr(float(self.u[i]))]
                handle.write(",".join(row) + "\n")

        atomic_write(Path(path), write)

    def plot(self, path: str | Path | None = None) -> Any:
        """Plot velocities, twist and modes; save to ``path`` if given. Returns the figure."""
        from ..plots.trajectory import plot_trajectory

        return plot_trajectory(self, path)

    def summary(self) -> str:
        """A few lines describing the run."""
        c = self.counters
        stick_l = float(np.mean(self.mode_l == STICK)) if self.t.size else float("nan")
        return (f"{self.method} simulation to t = {self.t_final:g} s: {self.message}\n"
                f"  steps {c.get('steps', 0)} (rejected {c.get('rejected', 0)}), events "
                f"{len(self.events)}, lower disc stuck in {100 * stick_l:.1f}% of samples\n"
                f"  final state alpha = {self.x_final[0]:.6g} rad, omega_u = "
                f"{self.x_final[1]:.6g} rad/s, omega_l = {self.x_final[2]:.6g} rad/s")


def _mode_names(codes: NDArray[np.int8]) -> list[str]:
    return [MODE_NAMES[int(c)] for c in codes]


def make_events(ev_t: NDArray[np.float64], ev_info: NDArray[np.int8]
                ) -> tuple[ModeChange, ...]:
    """Mode-change records from the kernel's arrays (rows ``(disc, from, to)``)."""
    return tuple(ModeChange(float(t), DISC_NAMES[int(info[0])], MODE_NAMES[int(info[1])],
                            MODE_NAMES[int(info[2])])
                 for t, info in zip(ev_t, ev_info, strict=True))
