"""One measured record of the rig: :class:`Recording`, its columns and their units.

A recording holds sampled columns in SI units with radians (``t`` [s], ``u`` [V], ``theta_u``,
``theta_l`` [rad], ``omega_u``, ``omega_l`` [rad/s], ``torque`` [N m], ``normal_force``
[N]), validated on
construction. Reading and writing files (CSV, MATLAB) is :mod:`.files`; the names
:func:`~stickslip.measurement.files.load_recording`, ``MIN_SAMPLES``, ``MAX_GAP`` and
``SAMPLING_RTOL`` are still importable from here, as before the split.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._validate import finite_number, integer
from ..errors import DataError, InputError
from .units import COLUMN_QUANTITIES, SI_UNITS

if TYPE_CHECKING:
    import pandas as pd

    from ..simulation.trajectory import Trajectory

#: all columns of a recording, in file order
RECORDING_COLUMNS: tuple[str, ...] = ("t", "u", "theta_u", "theta_l", "omega_u", "omega_l",
                                      "torque", "normal_force")
#: columns that measure the motion; a recording needs at least one
MOTION_COLUMNS: tuple[str, ...] = ("theta_u", "theta_l", "omega_u", "omega_l")
#: internal (SI) unit of every column
COLUMN_UNITS: dict[str, str] = {name: SI_UNITS[COLUMN_QUANTITIES[name]]
                                for name in RECORDING_COLUMNS}
#: relative step tolerance of :attr:`Recording.is_uniform`
UNIFORM_RTOL = 1e-3

_OPTIONAL = RECORDING_COLUMNS[1:]
#: names that moved to :mod:`.files` and are still served from here (old import paths)
_MOVED_TO_FILES = ("load_recording", "MIN_SAMPLES", "MAX_GAP", "SAMPLING_RTOL")


class MeasurementWarning(UserWarning):
    """Suspicious but usable measurement data (constant input, a disc that never moves)."""


@dataclass(frozen=True, eq=False)
class Recording:
    """One measurement of the rig, in SI units with radians.

    Attributes
    ----------
    t : array (n,)
        Sample times [s], strictly increasing, n >= 2.
    u : array (n,) or None
        Input voltage [V]; None if not recorded.
    theta_u, theta_l : array (n,) or None
        Upper and lower disc angles [rad]; None for speed-only records.
    omega_u, omega_l : array (n,) or None
        Upper and lower disc angular velocities [rad/s].
    torque : array (n,) or None
        A measured torque [N m] (e.g. the motor torque, or the torque on bit), if any.
    normal_force : array (n,) or None
        A measured normal force [N] (the weight on bit), if any.
    source : str
        Where the data came from (file name).
    metadata : dict
        Free-form information (for synthetic records: the true parameters and settings).

    At least one of the motion columns ``theta_u, theta_l, omega_u, omega_l`` must be present.
    The arrays are stored as read-only float views.

    Raises
    ------
    DataError
        On construction, for arrays of unequal length, non-finite values (naming column and
        1-based row), times not strictly increasing, or no motion column.
    """

    t: NDArray[np.float64]
    u: NDArray[np.float64] | None = None
    theta_u: NDArray[np.float64] | None = None
    theta_l: NDArray[np.float64] | None = None
    omega_u: NDArray[np.float64] | None = None
    omega_l: NDArray[np.float64] | None = None
    torque: NDArray[np.float64] | None = None
    normal_force: NDArray[np.float64] | None = None
    source: str = "<memory>"
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        source = str(self.source)
        object.__setattr__(self, "source", source)
        t = _as_column(source, "t", self.t)
        if t.size < 2:
            raise DataError(f"{source}: column t has {t.size} sample(s); a recording needs at "
                            "least 2")
        object.__setattr__(self, "t", t)
        for name in _OPTIONAL:
            value = getattr(self, name)
            if value is None:
                continue
            arr = _as_column(source, name, value)
            if arr.shape != t.shape:
                raise DataError(f"{source}: column {name} has {arr.size} samples but column t "
                                f"has {t.size}")
            object.__setattr__(self, name, arr)
        check_increasing(source, "t", t)
        if all(getattr(self, name) is None for name in MOTION_COLUMNS):
            raise DataError(f"{source}: a recording needs at least one of the columns "
                            f"{', '.join(MOTION_COLUMNS)}")
        if not isinstance(self.metadata, Mapping):
            raise InputError(f"metadata must be a dict, not {type(self.metadata).__name__}")
        object.__setattr__(self, "metadata", dict(self.metadata))

    # -- description ------------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def n_samples(self) -> int:
        """Number of samples n."""
        return int(self.t.size)

    @property
    def columns(self) -> tuple[str, ...]:
        """Names of the columns present, in :data:`RECORDING_COLUMNS` order."""
        return tuple(name for name in RECORDING_COLUMNS if getattr(self, name) is not None)

    @property
    def duration(self) -> float:
        """t[-1] - t[0] [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def dt(self) -> float:
        """Median sample step [s]."""
        return float(np.median(np.diff(self.t)))

    @property
    def sample_rate(self) -> float:
        """1 / median step [Hz]."""
        return 1.0 / self.dt

    @property
    def sampling_jitter(self) -> float:
        """Largest deviation of a step from the median step, relative to the median [-]."""
        steps = np.diff(self.t)
        dt = float(np.median(steps))
        return float(np.max(np.abs(steps - dt))) / dt

    @property
    def is_uniform(self) -> bool:
        """True if every step equals the median step to :data:`UNIFORM_RTOL` (relative)."""
        return self.sampling_jitter <= UNIFORM_RTOL

    def column(self, name: str) -> NDArray[np.float64]:
        """The column ``name`` [SI units].

        Raises
        ------
        InputError
            If the column is unknown or absent (lists those present).
        """
        if name not in RECORDING_COLUMNS:
            raise InputError(f"unknown column {name!r}; known: {', '.join(RECORDING_COLUMNS)}")
        value = getattr(self, name)
        if value is None:
            raise InputError(f"{self.source}: the recording has no column {name!r}; present: "
                             f"{', '.join(self.columns)}")
        out: NDArray[np.float64] = value
        return out

    # -- conversion -------------------------------------------------------------------------
    @classmethod
    def from_trajectory(cls, trajectory: Trajectory, *, source: str = "simulation",
                        metadata: Mapping[str, Any] | None = None) -> Recording:
        """The samples of a simulated :class:`~stickslip.Trajectory`, without measurement
        effects (t, u, angles and velocities exactly as simulated)."""
        return cls(t=trajectory.t, u=trajectory.u, theta_u=trajectory.theta_u,
                   theta_l=trajectory.theta_l, omega_u=trajectory.omega_u,
                   omega_l=trajectory.omega_l, source=source, metadata=dict(metadata or {}))

    def replace(self, **changes: Any) -> Recording:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dataframe(self) -> pd.DataFrame:
        """The present columns as a pandas DataFrame (SI units)."""
        import pandas as pd

        return pd.DataFrame({name: np.asarray(getattr(self, name)) for name in self.columns})

    def to_csv(self, path: str | Path) -> None:
        """Write the recording as CSV, atomically: see
        :func:`~stickslip.measurement.files.write_csv` (the format is read back exactly by
        :func:`~stickslip.measurement.files.load_recording`).

        Raises
        ------
        InputError
            If the directory does not exist, or the metadata cannot be written as JSON.
        """
        from .files import write_csv

        write_csv(self, path)


    # -- pieces -----------------------------------------------------------------------------
    def window(self, t0: float, t1: float) -> Recording:
        """The samples with t0 <= t <= t1 [s] as a new recording (metadata gains ``window``).

        Raises
        ------
        InputError
            If fewer than 2 samples fall in the window.
        """
        t0, t1 = finite_number("window start t0", t0), finite_number("window end t1", t1)
        if not t1 > t0:
            raise InputError(f"window [{t0:g}, {t1:g}] s must end after it starts")
        i0 = int(np.searchsorted(self.t, t0, side="left"))
        i1 = int(np.searchsorted(self.t, t1, side="right"))
        if i1 - i0 < 2:
            raise InputError(f"window [{t0:g}, {t1:g}] s holds {max(i1 - i0, 0)} sample(s) of "
                             f"{self.source} (t from {self.t[0]:g} to {self.t[-1]:g} s); at "
                             "least 2 are needed")
        return self._take(slice(i0, i1), {"window": [t0, t1]})

    def segments_by_input(self, tol: float, *, min_samples: int = 2) -> list[Recording]:
        """Split into pieces of constant input voltage.

        A new piece starts at the first sample whose voltage differs by more than ``tol`` from
        the mean voltage of the current piece (the running mean makes the split insensitive to
        noise on a measured voltage well below ``tol``). Pieces shorter than ``min_samples``
        (e.g. samples during a ramp between levels) are dropped.

        Parameters
        ----------
        tol : float
            Voltage tolerance [V], > 0; larger than the noise on ``u``.
        min_samples : int
            Shortest piece kept, >= 2.

        Returns
        -------
        list of Recording
            In time order; each has metadata ``segment`` (index among all pieces, dropped ones
            included) and ``u_mean`` [V].

        Raises
        ------
        InputError
            If there is no input column or the arguments are invalid.
        """
        if self.u is None:
            raise InputError(f"{self.source}: segments_by_input needs an input column u")
        tol = finite_number("tol [V]", tol)
        if not (math.isfinite(tol) and tol > 0):
            raise InputError(f"tol = {tol!r} V must be a positive finite number")
        min_samples = integer("min_samples", min_samples, low=2)
        u = self.u.tolist()
        starts = [0]
        total, count = u[0], 1
        for k in range(1, len(u)):
            if abs(u[k] - total / count) > tol:
                starts.append(k)
                total, count = u[k], 1
            else:
                total += u[k]
                count += 1
        bounds = starts + [len(u)]
        pieces = []
        for index, (i0, i1) in enumerate(zip(bounds[:-1], bounds[1:], strict=True)):
            if i1 - i0 >= min_samples:
                mean = float(np.mean(self.u[i0:i1]))
                pieces.append(self._take(slice(i0, i1), {"segment": index, "u_mean": mean}))
        return pieces

    def with_velocities(self, *, window: int | None = None, order: int = 2,
                        overwrite: bool = False) -> Recording:
        """A copy with ``omega_u`` / ``omega_l`` estimated from the angles where missing.

        Uses :func:`~stickslip.measurement.differentiate.velocity_from_angle` (Savitzky-Golay;
        default window from the detected encoder count). ``overwrite=True`` replaces measured
        velocities too. The metadata gains ``velocity_estimate`` with the settings.
        """
        from .differentiate import default_window, velocity_from_angle

        changes: dict[str, Any] = {}
        settings: dict[str, Any] = {"method": "savitzky-golay", "order": order}
        for angle, speed in (("theta_u", "omega_u"), ("theta_l", "omega_l")):
            theta = getattr(self, angle)
            if theta is None or (getattr(self, speed) is not None and not overwrite):
                continue
            n_window = window if window is not None else default_window(self.t, theta,
                                                                        order=order)
            changes[speed] = velocity_from_angle(self.t, theta, window=n_window, order=order)
            settings[f"window_{speed}"] = n_window
        if not changes:
            return self
        return self.replace(metadata={**self.metadata, "velocity_estimate": settings}, **changes)

    def _take(self, index: slice, extra: Mapping[str, Any]) -> Recording:
        changes: dict[str, Any] = {name: getattr(self, name)[index] for name in self.columns}
        return self.replace(metadata={**self.metadata, **extra}, **changes)


# -- validation helpers (shared with the file readers of .files) ----------------------------
def _as_column(source: str, name: str, value: Any) -> NDArray[np.float64]:
    if isinstance(value, (str, bytes)):
        raise DataError(f"{source}: column {name} must be an array of numbers, not text")
    try:
        arr = np.asarray(value, dtype=float)
    except OverflowError:
        raise DataError(f"{source}: column {name} holds a number too large for a "
                        "floating-point number") from None
    except (TypeError, ValueError):
        raise DataError(f"{source}: column {name} must be an array of numbers") from None
    if arr.ndim != 1:
        raise DataError(f"{source}: column {name} must be 1-D; got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        k = int(bad[0])
        raise DataError(f"{source}: column {name}, row {k + 1}: {float(arr[k])!r} is not "
                        "finite")
    view = arr.view()
    view.flags.writeable = False  # a frozen record; the caller's array stays writable
    return view


#: largest |t| [s] and longest record [s] a recording may hold
MAX_TIME = 1e9
MAX_DURATION = 1e7


def check_increasing(source: str, label: str, t: NDArray[np.float64]) -> None:
    """Refuse sample times [s] that do not increase strictly, or that lie beyond
    :data:`MAX_TIME` or span more than :data:`MAX_DURATION`.

    Raises
    ------
    DataError
        Naming ``source``, the column ``label`` and the 1-based row of the first offending
        sample.
    """
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        k = int(back[0]) + 1  # 0-based index of the offending sample
        raise DataError(f"{source}: column {label}, row {k + 1}: time does not increase "
                        f"strictly (t = {float(t[k])!r} s after t = {float(t[k - 1])!r} s "
                        f"at row {k})")
    # a record of a rig spans seconds to days: times beyond 1e9 s (32 years) or a record longer
    # than 1e7 s are a wrong unit or column, and would set every simulation of it to run for
    # that long
    far = np.flatnonzero(np.abs(t) > MAX_TIME)
    if far.size:
        k = int(far[0])
        raise DataError(f"{source}: column {label}, row {k + 1}: t = {float(t[k]):.3g} s lies "
                        f"beyond +-{MAX_TIME:.0e} s (a wrong unit or column?)")
    if t[-1] - t[0] > MAX_DURATION:
        raise DataError(f"{source}: column {label} spans {float(t[-1] - t[0]):.3g} s, more than "
                        f"the {MAX_DURATION:.0e} s a recording may (a wrong unit or column?)")


def __getattr__(name: str) -> Any:
    # the file readers moved to .files; import them lazily, since .files imports this module
    if name in _MOVED_TO_FILES:
        from . import files

        return getattr(files, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
