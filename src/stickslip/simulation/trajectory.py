"""The result of a simulation: sampled states, modes, mode changes, counters and status.

Units: time [s], angles [rad], angular velocities [rad/s], the input in its drive's unit (V
on the reference set-up). Modes are the strings ``"slip+"``, ``"slip-"``, ``"stick"`` in
tables and files, codes +1/-1/0 in arrays.

Two table layouts: the reference set-up's (``t, alpha, theta_u, theta_l, omega_u, omega_l,
mode_u, mode_l, u``, for :class:`~stickslip.Parameters`) and a rig's (``t, input``, then
``omega_<name>, theta_<name>`` and, for inertias with friction, ``mode_<name>``, inertia by
inertia in chain order).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._codes import CLIP_HIGH, CLIP_LOW, OK, STICK
from .._io import atomic_write
from .._result import ResultBase
from ..vocabulary import MODE_NAMES, Status

if TYPE_CHECKING:
    import pandas as pd

#: readable messages of the integrator's status codes (see :class:`stickslip.vocabulary.Status`)
STATUS_MESSAGES: dict[int, str] = {int(status): status.message for status in Status}

CSV_COLUMNS = ("t", "alpha", "theta_u", "theta_l", "omega_u", "omega_l", "mode_u", "mode_l", "u")
CSV_UNITS = ("s", "rad", "rad", "rad", "rad/s", "rad/s", "-", "-", "V")
#: names of a controlled top drive's modes in tables (column ``mode_drive``)
DRIVE_MODE_NAMES: dict[int, str] = {CLIP_HIGH: "clip-high", CLIP_LOW: "clip-low"}
#: table layouts
PAPER_LAYOUT = "paper"
RIG_LAYOUT = "rig"


class ModeChange(NamedTuple):
    """The record of a mode change of one inertia at ``time`` [s] (what the integrator located
    when a guard was crossed); ``disc`` is the inertia's name (``"upper"``/``"lower"`` on the
    reference set-up)."""

    time: float
    disc: str
    from_mode: str
    to_mode: str


#: deprecated name of :class:`ModeChange` (kept for one release)
Event = ModeChange


@dataclass(frozen=True, eq=False)
class Trajectory(ResultBase):
    """A simulated trajectory of a rig (the reference set-up's two discs, or any chain).

    Attributes
    ----------
    t : array (n,)
        Sample times [s] (the user's rate, plus t_end).
    twists : array (n, N - 1)
        alpha_i = theta_{i+1} - theta_i of every spring [rad].
    speeds : array (n, N)
        Angular velocity of every inertia [rad/s].
    angles : array (n, N)
        Angle of every inertia [rad] (the top's counted from 0 at t0).
    modes : int8 array (n, N)
        Mode codes (+1 slip+, -1 slip-, 0 stick; inertias without friction slip). For the
        switch and smoothed models, stick means |omega| <= eps (a diagnostic).
    input : array (n,)
        The input at the samples (voltage [V], torque [N m] or speed [rad/s]).
    events : tuple of ModeChange
        Mode changes in time order (event-driven method only).
    x_final : array (2N - 1,)
        Twists and speeds at ``t_final``.
    modes_final : tuple of int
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
    names : tuple of str
        Inertia names, top to bottom.
    friction : tuple of bool
        Which inertias have a friction element.
    layout : str
        ``"paper"`` (the reference set-up's columns) or ``"rig"``.
    input_unit : str
        Unit of the input.
    controller : array (n, M)
        A controlled top drive's controller states (M = 0 otherwise; units by controller,
        :meth:`stickslip.control.Controller.state_units`).
    motor_torque : array (n,) or empty
        A controlled top drive's motor torque [N m] (clipped to its limits).
    controller_names, controller_units : tuple of str
        Names and units of the controller states (columns ``z_<name>``).
    """

    t: NDArray[np.float64]
    twists: NDArray[np.float64]
    speeds: NDArray[np.float64]
    angles: NDArray[np.float64]
    modes: NDArray[np.int8]
    input: NDArray[np.float64]
    events: tuple[ModeChange, ...]
    x_final: NDArray[np.float64]
    modes_final: tuple[int, ...]
    t_final: float
    method: str
    counters: dict[str, int] = field(default_factory=dict)
    status: int = OK
    message: str = Status.OK.message
    names: tuple[str, ...] = ("upper", "lower")
    friction: tuple[bool, ...] = (True, True)
    layout: str = PAPER_LAYOUT
    input_unit: str = "V"
    controller: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 0)))
    motor_torque: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    controller_names: tuple[str, ...] = ()
    controller_units: tuple[str, ...] = ()

    @property
    def success(self) -> bool:
        """True if integration reached t_end."""
        return self.status == OK

    # -- the reference set-up's names -------------------------------------------------------
    @property
    def alpha(self) -> NDArray[np.float64]:
        """Twist of the (first) spring [rad]; theta_l - theta_u on the reference set-up."""
        return self.twists[:, 0]

    @property
    def omega_u(self) -> NDArray[np.float64]:
        """Speed of the top (upper disc) [rad/s]."""
        return self.speeds[:, 0]

    @property
    def omega_l(self) -> NDArray[np.float64]:
        """Speed of the bottom (lower disc) [rad/s]."""
        return self.speeds[:, -1]

    @property
    def theta_u(self) -> NDArray[np.float64]:
        return self.angles[:, 0]

    @property
    def theta_l(self) -> NDArray[np.float64]:
        return self.angles[:, -1]

    @property
    def mode_u(self) -> NDArray[np.int8]:
        return self.modes[:, 0]

    @property
    def mode_l(self) -> NDArray[np.int8]:
        return self.modes[:, -1]

    @property
    def u(self) -> NDArray[np.float64]:
        """Alias of :attr:`input` (the voltage on the reference set-up)."""
        return self.input

    @property
    def states(self) -> NDArray[np.float64]:
        """``(n, 2N - 1 + M)`` array of twists, speeds (alpha, omega_u, omega_l) and a
        controller's M states."""
        if self.controller_names:
            return np.column_stack([self.twists, self.speeds, self.controller])
        return np.column_stack([self.twists, self.speeds])

    def speed(self, name: str) -> NDArray[np.float64]:
        """The speed [rad/s] of the inertia ``name``."""
        return self.speeds[:, self._index(name)]

    def angle(self, name: str) -> NDArray[np.float64]:
        """The angle [rad] of the inertia ``name``."""
        return self.angles[:, self._index(name)]

    def _index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no inertia {name!r} (inertias: {', '.join(self.names)})") from None

    def event_times(self, disc: str | None = None, to_mode: str | None = None
                    ) -> NDArray[np.float64]:
        """Times [s] of the mode changes of one inertia (by name) into one mode."""
        return np.array([e.time for e in self.events
                         if (disc is None or e.disc == disc)
                         and (to_mode is None or e.to_mode == to_mode)])

    # -- tables -------------------------------------------------------------------------------
    def columns(self) -> list[tuple[str, str, NDArray[Any] | list[str]]]:
        """``(name, unit, values)`` of the table columns in the trajectory's layout."""
        if self.layout == PAPER_LAYOUT:
            values: list[NDArray[Any] | list[str]] = [
                self.t, self.alpha, self.theta_u, self.theta_l, self.omega_u, self.omega_l,
                _mode_names(self.mode_u), _mode_names(self.mode_l), self.u]
            return list(zip(CSV_COLUMNS, CSV_UNITS, values, strict=True))
        cols: list[tuple[str, str, NDArray[Any] | list[str]]] = [
            ("t", "s", self.t), ("input", self.input_unit, self.input)]
        for j, name in enumerate(self.names):
            cols.append((f"omega_{name}", "rad/s", self.speeds[:, j]))
            cols.append((f"theta_{name}", "rad", self.angles[:, j]))
            if self.friction[j]:
                cols.append((f"mode_{name}", "-", _mode_names(self.modes[:, j])))
        if self.controller_names:
            cols.append(("tau_motor", "N m", self.motor_torque))
            cols.append(("mode_drive", "-", [DRIVE_MODE_NAMES.get(int(c), "free")
                                             for c in self.modes[:, 0]]))
            units = self.controller_units or ("-",) * len(self.controller_names)
            for k, name in enumerate(self.controller_names):
                cols.append((f"z_{name}", units[k], self.controller[:, k]))
        return cols

    def to_dataframe(self) -> pd.DataFrame:
        """The samples as a pandas DataFrame with the CSV columns (modes as names)."""
        import pandas as pd

        return pd.DataFrame({name: values for name, _, values in self.columns()})

    def events_dataframe(self) -> pd.DataFrame:
        """The mode changes as a DataFrame (time [s], disc, from_mode, to_mode)."""
        import pandas as pd

        return pd.DataFrame(list(self.events), columns=list(ModeChange._fields))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: run metadata, the samples by CSV column (modes as names) and the
        mode changes."""
        cols = self.columns()
        return {
            "method": self.method, "status": self.status, "message": self.message,
            "t_final": self.t_final, "counters": dict(self.counters),
            "x_final": self.x_final, "modes_final": [MODE_NAMES[m] for m in self.modes_final],
            "inertias": list(self.names),
            "units": {name: unit for name, unit, _ in cols},
            "samples": {name: values for name, _, values in cols},
            "events": [e._asdict() for e in self.events],
        }

    def to_csv(self, path: str | Path) -> None:
        """Write the samples as CSV (atomically) with a units header comment.

        Columns: see the module docstring; lines starting with ``#`` are comments (read with
        ``pandas.read_csv(path, comment="#")``).
        """
        cols = self.columns()

        def write(handle: Any) -> None:
            handle.write(f"# stickslip trajectory, method={self.method}, status={self.status} "
                         f"({self.message})\n")
            handle.write("# units: " + ", ".join(f"{c} [{u}]" for c, u, _ in cols) + "\n")
            handle.write("# modes: slip+ (omega > 0), slip- (omega < 0), stick (omega = 0)\n")
            handle.write(",".join(c for c, _, _ in cols) + "\n")
            for i in range(self.t.shape[0]):
                row = [values[i] if isinstance(values, list) else repr(float(values[i]))
                       for _, _, values in cols]
                handle.write(",".join(row) + "\n")

        atomic_write(Path(path), write)

    def plot(self, path: str | Path | None = None) -> Any:
        """Plot velocities, twists and stick phases; save to ``path`` if given. Returns the
        figure."""
        from ..plots.trajectory import plot_trajectory

        return plot_trajectory(self, path)

    def summary(self) -> str:
        """A few lines describing the run."""
        c = self.counters
        bottom = self.names[-1] if self.layout != PAPER_LAYOUT else "lower disc"
        stick = float(np.mean(self.modes[:, -1] == STICK)) if self.t.size else float("nan")
        if self.layout == PAPER_LAYOUT:
            state = (f"alpha = {self.x_final[0]:.6g} rad, omega_u = {self.x_final[1]:.6g} "
                     f"rad/s, omega_l = {self.x_final[2]:.6g} rad/s")
        else:
            n = len(self.names)
            state = ", ".join(f"omega_{name} = {self.x_final[n - 1 + j]:.6g} rad/s"
                              for j, name in enumerate(self.names))
        return (f"{self.method} simulation to t = {self.t_final:g} s: {self.message}\n"
                f"  steps {c.get('steps', 0)} (rejected {c.get('rejected', 0)}), events "
                f"{len(self.events)}, {bottom} stuck in {100 * stick:.1f}% of samples\n"
                f"  final state {state}")


def _mode_names(codes: NDArray[np.int8]) -> list[str]:
    return [MODE_NAMES[int(c)] for c in codes]


def make_events(ev_t: NDArray[np.float64], ev_info: NDArray[np.int32],
                names: tuple[str, ...] = ("upper", "lower")) -> tuple[ModeChange, ...]:
    """Mode-change records from the kernel's arrays (rows ``(inertia, from, to)``)."""
    return tuple(ModeChange(float(t), names[int(info[0])], MODE_NAMES[int(info[1])],
                            MODE_NAMES[int(info[2])])
                 for t, info in zip(ev_t, ev_info, strict=True))
