"""Experimental bifurcation diagram: steady states of recordings at constant input voltages.

The paper's section 5.1 (Figure 11): a range of constant voltages is applied to the rig, each
long enough for the transients to disappear, and the last part of each record is analysed.
Without torsional vibration the mean lower-disc speed is plotted; with vibration the mean of
the local maxima and the mean of the local minima. Here:

* input: recordings in the identification data format (:mod:`stickslip.measurement`): one
  file (or :class:`~stickslip.measurement.Recording`) per constant voltage, or long records
  whose voltage column steps between levels, split into constant-voltage segments
  (:meth:`~stickslip.measurement.Recording.segments_by_input`); the order of the segments in
  a record gives the sweep direction (up or down, which matters where attractors coexist);
* the lower-disc speed omega_l [rad/s] is the recorded ``omega_l`` if there is one, else the
  Savitzky-Golay derivative of the encoder angle ``theta_l``
  (:func:`~stickslip.measurement.velocity_from_angle`: a local quadratic fit over a window
  chosen from the quantisation step and the sampling rate, so that one count of the encoder
  moves the velocity by much less than the stick band), computed over the whole record
  before it is split, with its noise level measured from the data (:func:`lower_speed`);
* each segment is analysed by :func:`~stickslip.experiment.analyze_record`: the transient is
  detected and cut (the cut is reported), the steady state classified with the regimes of the
  simulated sweeps (:class:`~stickslip.vocabulary.Regime`) and summarised by the paper's
  statistics with their spread.

Units: u [V], speeds [rad/s], times [s].
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._io import atomic_write_text, to_jsonable
from .._result import ResultBase
from .._validate import finite_number
from ..errors import DataError, InputError
from ..vocabulary import Regime
from ._regime import RegimeMixin
from .record import RecordAnalysis, RecordOptions, analyze_record

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from ..measurement import Recording

#: file types read from a folder of recordings
RECORDING_SUFFIXES = (".csv", ".mat")

#: keys of one point in :meth:`ExperimentalDiagram.to_json` (the public interface first;
#: ``regime``, equal to ``class``, last, so that the CSV columns before it keep their places)
POINT_KEYS = ("u", "class", "omega_l_mean", "mean_local_max", "mean_local_min", "period",
              "stick_fraction", "std_local_max", "std_local_min", "period_std",
              "stick_fraction_std", "n_cycles", "transient_cut", "direction", "source",
              "message", "regime")


def lower_speed(recording: Recording) -> tuple[NDArray[np.float64], str, float | None]:
    """The lower-disc speed of a recording, how it was obtained, and its noise level.

    A speed differentiated from encoder angles carries a filtered, quantised error, not white
    noise, so its noise level comes from two Savitzky-Golay windows
    (:func:`~stickslip.measurement.noise.two_window_noise`) rather than from the analysis'
    second differences, which miss most of it (measurements: ``docs/experiment.md``, "Speed
    from encoder angles").

    Parameters
    ----------
    recording : Recording
        With ``omega_l`` [rad/s] or ``theta_l`` [rad].

    Returns
    -------
    (array (n,), str, float or None)
        omega_l [rad/s], how it was obtained, and its noise level [rad/s] (None for a
        recorded speed, or when it cannot be estimated: the analysis estimates it then).

    Raises
    ------
    DataError
        If the recording has neither ``omega_l`` nor ``theta_l``.
    """
    from ..measurement import default_window, velocity_from_angle
    from ..measurement.noise import two_window_noise

    if recording.omega_l is not None:
        return np.asarray(recording.omega_l, dtype=float), "recorded omega_l", None
    if recording.theta_l is not None:
        window = default_window(recording.t, recording.theta_l)
        omega = velocity_from_angle(recording.t, recording.theta_l, window=window)
        noise = two_window_noise(recording.t, recording.theta_l, window, omega=omega)
        return (omega, f"Savitzky-Golay derivative of theta_l (quadratic, {window} samples)",
                noise)
    raise DataError(f"{recording.source}: an experimental diagram needs the lower-disc speed "
                    "omega_l or angle theta_l")


@dataclass(frozen=True, eq=False)
class ExperimentalPoint(RegimeMixin):
    """The steady state of one constant-voltage segment.

    Attributes
    ----------
    u : float
        Mean input voltage of the segment [V].
    regime : Regime
        Steady-state regime (``class`` and ``regime`` in :meth:`to_dict`; the deprecated
        ``klass`` reads it too).
    omega_l_mean : float
        Mean lower-disc speed over the analysed part [rad/s] (the plotted value without
        vibration).
    mean_local_max, std_local_max, mean_local_min, std_local_min : float
        Local maxima and minima of omega_l with vibration, mean and spread [rad/s] (a stick
        phase counts as a minimum at 0; NaN without vibration).
    period, period_std, stick_fraction, stick_fraction_std : float
        [s] and fraction of time at rest (NaN without vibration).
    n_cycles : int
    transient_cut : float
        Time from the start of the segment at which the analysed part starts [s].
    direction : str
        ``"up"``, ``"down"`` (voltage higher or lower than the previous segment of the same
        record) or ``"single"`` (a record holding one voltage).
    source : str
        File (and segment) the point comes from.
    analysis : RecordAnalysis
        The full analysis (cycles, stick phases, samples).
    """

    u: float
    regime: Regime
    omega_l_mean: float
    mean_local_max: float
    std_local_max: float
    mean_local_min: float
    std_local_min: float
    period: float
    period_std: float
    stick_fraction: float
    stick_fraction_std: float
    n_cycles: int
    transient_cut: float
    direction: str
    source: str
    analysis: RecordAnalysis = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        values = {"u": self.u, "class": self.regime.value, "regime": self.regime.value,
                  "omega_l_mean": self.omega_l_mean,
                  "mean_local_max": self.mean_local_max, "mean_local_min": self.mean_local_min,
                  "period": self.period, "stick_fraction": self.stick_fraction,
                  "std_local_max": self.std_local_max, "std_local_min": self.std_local_min,
                  "period_std": self.period_std, "stick_fraction_std": self.stick_fraction_std,
                  "n_cycles": self.n_cycles, "transient_cut": self.transient_cut,
                  "direction": self.direction, "source": self.source,
                  "message": self.analysis.message}
        return {key: values[key] for key in POINT_KEYS}


@dataclass(frozen=True, eq=False)
class ExperimentalDiagram(ResultBase):
    """Steady states of a set of constant-voltage recordings (the paper's Figure 11 symbols).

    Attributes
    ----------
    points : tuple of ExperimentalPoint
        In the order measured (files in name order, segments in time order).
    speed : str
        How omega_l was obtained.
    synthetic : bool
        True if every recording was generated by the measurement model (say so in plots).
    sources : tuple of str
    """

    points: tuple[ExperimentalPoint, ...]
    speed: str
    synthetic: bool
    sources: tuple[str, ...]

    def at(self, u: float, tol: float = 1e-6) -> list[ExperimentalPoint]:
        """The points at voltage u (within ``tol`` V), e.g. one per sweep direction."""
        return [p for p in self.points if abs(p.u - u) <= tol]

    def to_dict(self) -> dict[str, Any]:
        return dict(to_jsonable({
            "points": [p.to_dict() for p in self.points],
            "speed": self.speed, "synthetic": self.synthetic, "sources": list(self.sources),
            "units": {"u": "V", "omega_l_mean": "rad/s", "mean_local_max": "rad/s",
                      "mean_local_min": "rad/s", "period": "s", "stick_fraction": "1",
                      "transient_cut": "s"}}))

    def to_dataframe(self) -> pd.DataFrame:
        """One row per point, columns as in :data:`POINT_KEYS`."""
        import pandas as pd

        return pd.DataFrame([p.to_dict() for p in self.points], columns=list(POINT_KEYS))

    def to_csv(self, path: str | Path) -> None:
        header = ("# stickslip experimental bifurcation diagram"
                  + (" (SYNTHETIC recordings)" if self.synthetic else "")
                  + "; units: u V, speeds rad/s, period s, transient_cut s\n")
        atomic_write_text(Path(path), header + self.to_dataframe().to_csv(index=False))

    def plot(self, path: str | Path | None = None, *, diagram: Any = None) -> Figure:
        """The points with the paper's symbols, over the continuation ``diagram`` (a
        :class:`~stickslip.analysis.diagram.Diagram`) if given (see
        :func:`stickslip.plots.experiment.plot_experimental_diagram`). Returns the figure."""
        from ..plots.experiment import plot_experimental_diagram

        return plot_experimental_diagram(self, path, diagram=diagram)

    def summary(self) -> str:
        lines = [f"experimental diagram: {len(self.points)} steady states from "
                 f"{len(self.sources)} recording(s)" + (" (SYNTHETIC)" if self.synthetic else "")
                 + f"; omega_l: {self.speed}"]
        for p in self.points:
            if p.vibrating:
                stats = (f"max {p.mean_local_max:.4g} +- {p.std_local_max:.2g}, min "
                         f"{p.mean_local_min:.4g} +- {p.std_local_min:.2g} rad/s, period "
                         f"{p.period:.4g} s, stick {p.stick_fraction:.3f}")
            else:
                stats = f"mean {p.omega_l_mean:.4g} rad/s"
            lines.append(f"  u = {p.u:7.4g} V {p.direction:<6} {p.regime:<11} {stats}  "
                         f"(cut {p.transient_cut:.3g} s)")
        return "\n".join(lines)


def load_recordings(source: str | Path | Iterable[Any]) -> list[Recording]:
    """Recordings from a folder (every ``.csv``/``.mat`` file, in name order), a file, a
    :class:`~stickslip.measurement.Recording` or an iterable of those."""
    from ..measurement import Recording, load_recording

    if isinstance(source, Recording):
        return [source]
    if isinstance(source, (str, Path)):
        path = Path(source)
        if path.is_dir():
            files = sorted(f for f in path.iterdir()
                           if f.is_file() and f.suffix.lower() in RECORDING_SUFFIXES)
            if not files:
                raise DataError(f"{path}: no recordings (*.csv, *.mat) in this folder")
            return [load_recording(f) for f in files]
        return [load_recording(path)]
    out: list[Recording] = []
    for item in source:
        out += load_recordings(item)
    if not out:
        raise InputError("no recordings given")
    return out


def constant_voltage_segments(recording: Recording, *, voltage_tol: float = 0.02,
                              min_duration: float = 1.0) -> list[tuple[Recording, str]]:
    """The constant-voltage pieces of a recording with their sweep direction.

    A record whose voltage stays within ``voltage_tol`` [V] of its mean is one piece
    (direction ``"single"``); otherwise it is split where the voltage changes, pieces shorter
    than ``min_duration`` [s] (ramps between levels) are dropped, and each piece is ``"up"``
    or ``"down"`` relative to the previous one (the first relative to the next).

    Raises
    ------
    DataError
        Without a voltage column, or if no piece is long enough.
    """
    if recording.u is None:
        raise DataError(f"{recording.source}: an experimental diagram needs the input "
                        "voltage column u")
    if float(np.ptp(recording.u)) <= 2 * voltage_tol:
        return [(recording, "single")]
    dt = float(np.median(np.diff(recording.t)))
    pieces = recording.segments_by_input(voltage_tol,
                                         min_samples=max(2, int(math.ceil(min_duration / dt))))
    if not pieces:
        raise DataError(f"{recording.source}: no constant-voltage segment of at least "
                        f"{min_duration:g} s (voltage tolerance {voltage_tol:g} V)")
    levels = [float(p.metadata["u_mean"]) for p in pieces]
    out = []
    for k, (piece, level) in enumerate(zip(pieces, levels, strict=True)):
        if len(pieces) == 1:
            direction = "single"
        elif k == 0:
            direction = "up" if levels[1] > level else "down"
        else:
            direction = "up" if level > levels[k - 1] else "down"
        out.append((piece, direction))
    return out


def experimental_diagram(recordings: Any, *, voltage_tol: float = 0.02,
                         min_duration: float = 1.0, window: tuple[float, float] | None = None,
                         options: RecordOptions = RecordOptions(),
                         quiet: bool = False) -> ExperimentalDiagram:
    """Classify and summarise the steady state at every constant voltage of ``recordings``.

    Parameters
    ----------
    recordings : folder, file, Recording, or an iterable of them
        Steady-state experiments (columns t, u and omega_l or theta_l; see the module
        docstring).
    voltage_tol : float
        Voltage tolerance of a constant-voltage segment [V].
    min_duration : float
        Shortest segment analysed [s].
    window : (t0, t1), optional
        Restrict each segment's analysis to these times relative to its start [s].
    options : RecordOptions
        Settings of the per-segment analysis.
    quiet : bool
        No progress bar (there is one only on a terminal anyway).

    Raises
    ------
    DataError
        For unreadable or unusable recordings (names the file).
    """
    from .._progress import Progress

    voltage_tol = finite_number("voltage_tol [V]", voltage_tol)
    min_duration = finite_number("min_duration [s]", min_duration)
    if not voltage_tol > 0:
        raise InputError(f"voltage_tol = {voltage_tol:g} V must be > 0 (the band within which "
                         "a voltage counts as constant)")
    if not min_duration >= 0:
        raise InputError(f"min_duration = {min_duration:g} s must be >= 0")
    records = load_recordings(recordings)
    pieces = []
    methods = set()
    for rec in records:
        # the speed of the whole record first: a derivative per segment would be one-sided
        # (and noisier) at every voltage step, where the speed itself is continuous
        omega, method, noise = lower_speed(rec)
        methods.add(method.split(" (")[0])
        with_speed = rec.replace(omega_l=omega)
        own = options if options.noise is not None or noise is None else \
            dataclasses.replace(options, noise=noise)
        pieces += [(piece, direction, rec, own) for piece, direction in
                   constant_voltage_segments(with_speed, voltage_tol=voltage_tol,
                                             min_duration=min_duration)]
    points = []
    with Progress("experimental diagram", len(pieces), quiet=quiet) as bar:
        for piece, direction, rec, piece_options in pieces:
            assert piece.omega_l is not None
            omega = np.asarray(piece.omega_l)
            t = piece.t - piece.t[0]
            span = None if window is None else (float(window[0]), float(window[1]))
            try:
                result = analyze_record(t, omega, window=span, options=piece_options)
            except DataError as exc:
                raise DataError(f"{_name(piece, rec)}: {exc}") from None
            u = float(piece.metadata.get("u_mean", np.mean(piece.u))) \
                if piece.u is not None else math.nan
            points.append(ExperimentalPoint(
                u=u, regime=result.regime, omega_l_mean=result.omega_mean,
                mean_local_max=result.mean_local_max, std_local_max=result.std_local_max,
                mean_local_min=result.mean_local_min, std_local_min=result.std_local_min,
                period=result.period, period_std=result.period_std,
                stick_fraction=result.stick_fraction,
                stick_fraction_std=result.stick_fraction_std, n_cycles=result.n_cycles,
                transient_cut=result.transient_cut, direction=direction,
                source=_name(piece, rec), analysis=result))
            bar.update()
    synthetic = all(bool(rec.metadata.get("synthetic")) for rec in records)
    return ExperimentalDiagram(points=tuple(points), speed="; ".join(sorted(methods)),
                               synthetic=synthetic,
                               sources=tuple(dict.fromkeys(r.source for r in records)))


def _name(piece: Recording, rec: Recording) -> str:
    segment = piece.metadata.get("segment")
    return rec.source if segment is None else f"{rec.source} [segment {segment}]"
