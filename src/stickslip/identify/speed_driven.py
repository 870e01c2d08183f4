"""A recording of a speed-driven rig made ready for identification (issue 16: real data).

A laboratory or field rig whose top follows its drive (the UFRJ rig of
``../shared/reference/rigs.md`` section 4) is modelled with a ``speed`` drive fed with the
*measured* top speed; the fit compares the model's bit with the measured bit. What the
identification needs from a recording of speeds (top, bit), torque on bit and weight on bit:

* the input ``u``: the top speed [rad/s], cleaned of its spikes by the robust outlier filter
  of the experimental analysis (:func:`stickslip.experiment.outliers.remove_outliers`, the
  same two-sided Hampel filter and settings as :class:`~stickslip.experiment.RecordOptions`);
* angles ``theta_u``, ``theta_l`` [rad]: the speeds integrated (trapezoid rule, 0 at the
  window's start), since the fit's residuals are the filtered derivatives of the angles;
* the weight on bit, if recorded, as the bit's normal force varying in time
  (:func:`stickslip.simulation.inputs.with_normal_forces`); it must be > 0.

Units: SI with radians (speeds rad/s, torque N m, force N).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._result import ResultBase
from ..errors import DataError, InputError
from ..measurement.recording import Recording


def integrated(t: NDArray[np.float64], omega: NDArray[np.float64]) -> NDArray[np.float64]:
    """The angle [rad] of a speed record [rad/s]: trapezoid rule, 0 at t[0] (the experimental
    analysis's cumulative trapezoid)."""
    from ..experiment._samples import cumulative_trapezoid

    return np.asarray(cumulative_trapezoid(omega, t), dtype=float)


def speed_driven_recording(rec: Recording, *, window: tuple[float, float] | None = None,
                           clean_top: bool = True) -> Recording:
    """``rec`` (columns t, omega_u, omega_l, optionally torque and normal_force) as the
    identification of a speed-driven rig reads it: input u = the (cleaned) top speed,
    angles integrated from the speeds, restricted to ``window`` = (t0, t1) [s].

    Raises
    ------
    InputError
        For a window outside the recording or too short.
    DataError
        For a recording without top or bit speed, or a weight on bit <= 0.
    """
    from ..experiment.outliers import remove_outliers
    from ..experiment.record import RecordOptions

    if rec.omega_u is None or rec.omega_l is None:
        raise DataError(f"{rec.source}: a speed-driven identification needs the top and the "
                        "bit speed (columns omega_u and omega_l)")
    if window is not None:
        t0, t1 = (float(v) for v in window)
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise InputError(f"window ({t0!r}, {t1!r}) s must be finite and increasing")
        if t0 < rec.t[0] - 1e-9 or t1 > rec.t[-1] + 1e-9:
            raise InputError(f"window [{t0:g}, {t1:g}] s lies outside the recording "
                             f"{rec.source} ([{rec.t[0]:g}, {rec.t[-1]:g}] s)")
        rec = rec.window(t0, t1)
    if rec.n_samples < 20:
        raise InputError(f"{rec.source}: the window holds {rec.n_samples} samples; at least "
                         "20 are needed")
    if rec.normal_force is not None:
        low = np.flatnonzero(~(rec.normal_force > 0))
        if low.size:
            raise DataError(f"{rec.source}: the weight on bit must be > 0 N; it is "
                            f"{float(rec.normal_force[low[0]]):g} N at t = "
                            f"{float(rec.t[low[0]]):g} s (row {low[0] + 1} of the window)")
    t = np.asarray(rec.t, dtype=float)
    top = np.asarray(rec.omega_u, dtype=float)
    report: Any = None
    if clean_top:
        opts = RecordOptions()
        half = max(2, int(round(opts.outlier_window / float(np.median(np.diff(t))))))
        top, report = remove_outliers(t, top, half, opts.outlier_sigmas, noise=0.0,
                                      rel_floor=opts.outlier_rel)
    metadata = dict(rec.metadata)
    if report is not None:
        metadata["top_speed_outliers"] = int(report.indices.size)
    theta_u = integrated(t, top)
    theta_l = integrated(t, np.asarray(rec.omega_l, dtype=float))
    if rec.torque is not None:
        shift, fit = twist_offset(t, theta_u, theta_l, top, np.asarray(rec.omega_l, dtype=float),
                                  np.asarray(rec.torque, dtype=float))
        theta_l = theta_l - shift
        metadata["twist_offset"] = {"shift_rad": shift, **fit}
    return rec.replace(u=top, omega_u=top, theta_u=theta_u, theta_l=theta_l,
                       metadata=metadata)


def twist_offset(t: NDArray[np.float64], theta_u: NDArray[np.float64],
                 theta_l: NDArray[np.float64], omega_u: NDArray[np.float64],
                 omega_l: NDArray[np.float64], torque: NDArray[np.float64]
                 ) -> tuple[float, dict[str, float]]:
    """The shift of the integrated bit angle that puts the twist the measured torque needs
    at the start: integrated speeds start both angles at 0, but the string already carries
    the torque on bit there (a twist of about -1.4 rad on the UFRJ rig). Least squares of
    T = k (theta_u - theta_l) + c (omega_u - omega_l) + T_0 + T_1 (t - t0) over the window
    gives the spring's offset T_0; the bit angle is shifted by T_0 / k, so that the twist
    theta_l - theta_u holds T_0 at t0. Returns the shift [rad] and the regression (k [N m/rad],
    c [N m s/rad], T_0 [N m], drift [N m/s]).

    Raises
    ------
    DataError
        If the regression gives no positive stiffness (the torque does not follow the twist).
    """
    design = np.column_stack([theta_u - theta_l, omega_u - omega_l, np.ones(t.size),
                              t - t[0]])
    coef, *_ = np.linalg.lstsq(design, torque, rcond=None)
    k, c, t0_torque, drift = (float(v) for v in coef)
    if not k > 0:
        raise DataError("the torque on bit does not follow the twist of the integrated speeds "
                        f"(regression stiffness {k:.3g} N m/rad): the window is too short or "
                        "the torque channel is not the string's")
    return t0_torque / k, {"k": k, "c": c, "torque_offset": t0_torque, "drift": drift}


#: the statistics compared between a recording and the model's prediction (JSON keys)
STATISTICS: tuple[str, ...] = ("period", "peak_speed", "mean_speed", "stick_time",
                               "torque_peak", "torque_trough")


def torque_on_bit(rig: Any, twist: NDArray[np.float64], top_speed: NDArray[np.float64],
                  bit_speed: NDArray[np.float64]) -> NDArray[np.float64]:
    """The torque [N m] a sensor between the string and the bit reads: what the spring above
    the monitored inertia transmits, -(k alpha + c (omega_bit - omega_top)) with
    alpha = theta_bit - theta_top (positive while the string drives the bit). Two-inertia
    chains (the top and the bit)."""
    spring = rig.springs[rig.monitored - 1]
    return -(spring.k * twist + spring.c * (bit_speed - top_speed))


def window_statistics(t: NDArray[np.float64], bit_speed: NDArray[np.float64],
                      torque: NDArray[np.float64] | None, *,
                      stick_speed: float | None = None) -> dict[str, float]:
    """The recording statistics the prediction is judged by (:data:`STATISTICS`), from the
    experimental analysis of the bit speed (:func:`stickslip.experiment.analyze_record`, no
    transient cut): the mean period [s], the mean of the cycles' peak speeds [rad/s], the mean
    speed [rad/s], the stick time per cycle [s], and the mean over complete cycles of the
    torque's peak and trough [N m] (NaN without torque)."""
    from ..experiment import analyze_record

    analysis = analyze_record(t, bit_speed, torque=torque, transient=0.0,
                              stick_threshold=stick_speed)
    out = {"period": float(analysis.period), "peak_speed": float(analysis.mean_local_max),
           "mean_speed": float(analysis.omega_mean),
           "stick_time": float(analysis.stick_fraction * analysis.period)}
    peaks, troughs = [], []
    if torque is not None:
        cycles = analysis.cycles
        for start, period in zip(cycles["t_start"], cycles["period"], strict=True):
            inside = (t >= start) & (t < start + period)
            if np.count_nonzero(inside) > 2:
                peaks.append(float(np.max(torque[inside])))
                troughs.append(float(np.min(torque[inside])))
    out["torque_peak"] = float(np.mean(peaks)) if peaks else math.nan
    out["torque_trough"] = float(np.mean(troughs)) if troughs else math.nan
    return out


def window_rows(windows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The summary's table of windows: a header, then per window its span, role and every
    statistic of :data:`STATISTICS` as measured / predicted."""
    lines = ["  window           role        " + "".join(f"{k:>22}" for k in STATISTICS)]
    for w in windows:
        t0, t1 = w["window"]
        cells = "".join(f"{w['measured'][k]:>10.4g} /{w['predicted'][k]:>10.4g}"
                        for k in STATISTICS)
        lines.append(f"  [{t0:g}, {t1:g}] s  {w['role']:<11} {cells}")
    return lines


def predict_window(rig: Any, rec: Recording, window: tuple[float, float]
                   ) -> dict[str, NDArray[np.float64]]:
    """The fitted rig run freely over ``window`` of ``rec`` (a recording with top and bit
    speed, and torque and weight on bit when measured): the measured top speed (cleaned) as
    the input, the measured weight on bit as the bit's normal force, from the state measured
    at the window's start (twist from the measured torque, or from the friction-free spring
    at rest without it). Returns ``t``, ``bit_speed``, ``top_speed``, ``torque`` (the
    sensor model :func:`torque_on_bit`) at the recording's samples."""
    from ..simulation.engine import simulate

    part = speed_driven_recording(rec, window=window)
    t = np.asarray(part.t, dtype=float)
    top, bit = np.asarray(part.u, dtype=float), np.asarray(part.omega_l, dtype=float)
    spring = rig.springs[rig.monitored - 1]
    measured_torque = 0.0 if part.torque is None else float(part.torque[0])
    twist0 = -(measured_torque + spring.c * (bit[0] - top[0])) / spring.k
    x0 = np.array([twist0, top[0], max(bit[0], 0.0)])
    forces = None if part.normal_force is None else {
        rig.names[rig.monitored]: (t, np.asarray(part.normal_force, dtype=float))}
    dense = simulate(rig, (t, top), float(t[-1]), t0=float(t[0]), x0=x0,
                     rate=1.0 / float(np.median(np.diff(t))), normal_force=forces)
    sim_t = dense.t
    bit_sim = np.interp(t, sim_t, dense.speed(rig.names[rig.monitored]))
    top_sim = np.interp(t, sim_t, dense.speed(rig.names[0]))
    twist = np.interp(t, sim_t, dense.twists[:, rig.monitored - 1])
    return {"t": t, "bit_speed": bit_sim, "top_speed": top_sim,
            "torque": torque_on_bit(rig, twist, top_sim, bit_sim)}


# -- the torque's scale -------------------------------------------------------------------
#: kinds of friction-law coefficients that scale with the torque (levels and slopes); speeds,
#: exponents and inverse speeds do not
_SCALING_KINDS = ("level", "slope")


def _scales_with_torque(name: str) -> bool:
    from ..rig import LAW_UNIT_KINDS

    return LAW_UNIT_KINDS.get(name, "level") in _SCALING_KINDS


def scaled_rig(rig: Any, factor: float) -> Any:
    """``rig`` with every torque-like number multiplied by ``factor``: inertias, damping to
    ground, spring stiffness and damping, the friction laws' levels and slopes. A chain
    driven kinematically at the top moves exactly as before (every term of its equations of
    motion scales alike); only its torques scale. This is the symmetry that motion alone
    cannot resolve, and the measured torque fixes."""
    import dataclasses

    from ..rig import law_numbers

    inertias = []
    for inertia in rig.inertias:
        law = inertia.friction
        if law is not None:
            changes = {name: getattr(law, name) * factor for name in law_numbers(law)
                       if _scales_with_torque(name) and getattr(law, name) is not None}
            law = dataclasses.replace(law, **changes)
        inertias.append(dataclasses.replace(inertia, J=inertia.J * factor,
                                            damping=inertia.damping * factor, friction=law))
    springs = [dataclasses.replace(s, k=s.k * factor, c=s.c * factor) for s in rig.springs]
    return dataclasses.replace(rig, inertias=tuple(inertias), springs=tuple(springs))


def torque_factor(measured: NDArray[np.float64], simulated: NDArray[np.float64]
                  ) -> tuple[float, float]:
    """The factor lambda of the least-squares fit measured = lambda * simulated, and its
    standard error by Newey-West (the torque residuals are autocorrelated)."""
    from .covariance import hac_covariance

    sim = np.asarray(simulated, dtype=float)
    meas = np.asarray(measured, dtype=float)
    denom = float(sim @ sim)
    if not denom > 0:
        raise InputError("the simulated torque on bit is zero: the torque cannot fix the "
                         "scale")
    lam = float(sim @ meas) / denom
    residual = meas - lam * sim
    even = 2 * (sim.size // 2)  # the covariance reads two channel halves; one series here
    cov, _ = hac_covariance(sim[:even, None], residual[:even], [even], max(even - 1, 1))
    return lam, float(math.sqrt(max(cov[0, 0], 0.0)))


def fit_slip_friction(rig: Any, paths: list[str], rec: Recording, *,
                      stick_speed: float) -> tuple[Any, dict[str, float], dict[str, float]]:
    """The bit's friction law fitted to the measured torque on bit while it slips.

    In slip the sensor reads the friction (and the bit's damping to ground) plus J domega/dt;
    the inertial part is small on a light bit and averages out over the rising and falling
    halves of a cycle, so the law's coefficients ``paths`` are fitted by least squares to
    T = W(t)/W R scale mu(omega) + d omega at the samples faster than ``stick_speed``
    [rad/s]. Returns the rig with the fitted law, the estimates and their standard errors
    (Newey-West: the residuals are autocorrelated).

    Raises
    ------
    InputError
        Without torque or speed samples in slip, or for a path that is not the bit's law.
    """
    from scipy.optimize import least_squares

    from ..errors import ParameterError
    from ..paths import ParameterPath
    from .covariance import hac_covariance
    from .problem import apply_paths

    bit = rig.inertias[rig.monitored]
    prefix = f"{bit.name}.friction."
    bad = [p for p in paths if not p.startswith(prefix)]
    if bad:
        raise InputError(f"{bad[0]} is not a coefficient of the bit's friction law "
                         f"({prefix}...)")
    if rec.torque is None:
        raise InputError(f"{rec.source}: the torque on bit is needed to fit the friction law")
    omega = np.asarray(rec.omega_l, dtype=float)
    slip = omega > stick_speed
    if np.count_nonzero(slip) < 4 * max(1, len(paths)):
        raise InputError(f"{rec.source}: too few slip samples (bit faster than "
                         f"{stick_speed:g} rad/s) to fit the friction law")
    w = omega[slip]
    torque = np.asarray(rec.torque, dtype=float)[slip]
    nominal = 1.0 if bit.normal_force is None else bit.normal_force
    factor = (np.ones(w.size) if rec.normal_force is None
              else np.asarray(rec.normal_force, dtype=float)[slip] / nominal)
    parsed = tuple(ParameterPath.on(rig, p) for p in paths)
    scale = np.array([abs(path.get(rig)) or 1.0 for path in parsed])

    def model(z: NDArray[np.float64]) -> NDArray[np.float64]:
        fitted: Any = apply_paths(rig, parsed, z * scale)
        inertia = fitted.inertias[rig.monitored]
        return np.asarray(factor * inertia.torque_scale * inertia.friction.slip_torque(w)
                          + inertia.damping * w, dtype=float)

    def residual(z: NDArray[np.float64]) -> NDArray[np.float64]:
        try:
            return model(z) - torque
        except ParameterError:  # an invalid combination (T_c > T_s): a flat penalty
            return np.full(w.size, 1e3)

    sol = least_squares(residual, np.ones(len(paths)), bounds=(0.0, np.inf), method="trf",
                        x_scale="jac")
    fitted = apply_paths(rig, parsed, sol.x * scale)
    even = 2 * (w.size // 2)
    jac = sol.jac[:even] / scale[None, :] if sol.jac.ndim == 2 else None
    errors: dict[str, float] = {}
    try:
        assert jac is not None
        cov, _ = hac_covariance(jac, sol.fun[:even], [even], max(even - len(paths), 1))
        se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except (np.linalg.LinAlgError, AssertionError):
        se = np.full(len(paths), math.inf)
    estimates = {p: float(v) for p, v in zip(paths, sol.x * scale, strict=True)}
    errors = {p: float(e) for p, e in zip(paths, se, strict=True)}
    return fitted, estimates, errors


@dataclass(frozen=True, eq=False)
class SpeedDrivenFit(ResultBase):
    """The identification of a speed-driven rig from a recording (module docstring).

    Attributes
    ----------
    rig : Rig
        The fitted rig at the torque's scale.
    shape : FitResult
        The fit of the motion (bit speed) with the scale-fixing inertia held.
    fixed : str
        The path held in the motion fit (``bit.J``): the motion cannot tell the scale.
    scale, scale_se : float
        The torque's factor lambda and its standard error (Newey-West).
    correlation : ndarray
        Correlation of the estimates (order of ``estimates``), first order in the motion
        fit's covariance and the scale's error (:func:`_estimates_correlation`).
    estimates, standard_errors : dict
        By path, in SI units, at the torque's scale: the free paths and ``fixed``. The
        standard errors of the scaled numbers combine the motion fit's relative error with
        the scale's (independent: the scale comes from the torque residual alone); the held
        inertia's combines the scale's with the stiffness's (the motion fixes their ratio).
    windows : tuple of dict
        ``{window: [t0, t1], role: "fit" | "validation", measured: {...}, predicted: {...},
        fit_percent}`` with the :data:`STATISTICS` (SI units), the predicted ones from a free
        run of the fitted rig over the window (:func:`predict_window`), and the time-domain
        fit of that free run's bit speed [%].
    elapsed : float
        [s].
    """

    rig: Any
    shape: Any
    fixed: str
    scale: float
    scale_se: float
    estimates: dict[str, float]
    standard_errors: dict[str, float]
    windows: tuple[dict[str, Any], ...]
    elapsed: float
    traces: tuple[dict[str, NDArray[np.float64]], ...] = field(default=(), repr=False)
    correlation: NDArray[np.float64] = field(default_factory=lambda: np.eye(0), repr=False)

    def plot(self, path: Any = None) -> Any:
        """Per window (columns): the bit speed measured and predicted over time (top) and the
        torque-speed loops (bottom)."""
        from ..plots._common import new_figure, save_figure

        n = max(1, len(self.traces))
        fig, axes = new_figure(2, n, figsize=(4.2 * n, 6.0), squeeze=False)
        for k, (trace, info) in enumerate(zip(self.traces, self.windows, strict=False)):
            top, bottom = axes[0, k], axes[1, k]
            top.plot(trace["t"], trace["measured_speed"], color="0.3", lw=0.8,
                     label="measured")
            top.plot(trace["t"], trace["predicted_speed"], color="tab:red", lw=0.9,
                     label="model (free run)")
            t0, t1 = info["window"]
            top.set_title(f"{info['role']} [{t0:g}, {t1:g}] s", fontsize=9)
            top.set_xlabel("t [s]")
            top.set_ylabel("bit speed [rad/s]")
            if trace.get("measured_torque") is not None:
                bottom.plot(trace["measured_speed"], trace["measured_torque"], color="0.3",
                            lw=0.5)
            bottom.plot(trace["predicted_speed"], trace["predicted_torque"], color="tab:red",
                        lw=0.6)
            bottom.set_xlabel("bit speed [rad/s]")
            bottom.set_ylabel("torque on bit [N m]")
        axes[0, 0].legend(fontsize=8)
        return save_figure(fig, path)

    def to_dict(self) -> dict[str, Any]:
        return {"rig": self.rig.to_dict(), "system": "rig", "parameters": dict(self.estimates),
                "estimates": dict(self.estimates),
                "standard_errors": dict(self.standard_errors),
                "correlation": {"names": list(self.estimates),
                                "matrix": np.asarray(self.correlation).tolist()},
                "fixed_in_motion_fit":
                self.fixed, "torque_scale": self.scale, "torque_scale_se": self.scale_se,
                "fit_percent": dict(self.shape.fit_percent),
                "windows": [dict(w) for w in self.windows], "elapsed": self.elapsed,
                "units": {path: self.rig.unit(path) for path in self.estimates}}

    def summary(self) -> str:
        lines = [f"speed-driven identification of rig {self.rig.name!r}: motion fit "
                 f"{self.shape.fit_percent.get('lower', math.nan):.1f} % on the bit speed, "
                 f"torque scale {self.scale:.4g} +/- {self.scale_se:.2g} ({self.elapsed:.1f} s)"]
        for path, value in self.estimates.items():
            lines.append(f"  {path:<24} = {value:12.6g} +/- {self.standard_errors[path]:.2g} "
                         f"{self.rig.unit(path)}")
        lines += window_rows(self.windows)
        lines.append("  (measured / predicted; period, stick time [s], speeds [rad/s], torque "
                     "[N m]); free-run fit of the bit speed: " + ", ".join(
                         f"{w['fit_percent']:.1f} %" for w in self.windows))
        return "\n".join(lines)


def fit_windows(window: Any) -> list[tuple[float, float]]:
    """``window`` as a list of (t0, t1) [s]: one pair of numbers, or a sequence of pairs (a
    joint fit of one parameter set to several windows).

    Raises
    ------
    InputError
        For anything else, or a window that is not finite and increasing.
    """
    try:
        items = list(window)
    except TypeError:
        raise InputError(f"window {window!r}: give (t0, t1) or a list of them [s]") from None
    if len(items) == 2 and all(isinstance(v, (int, float, np.floating, np.integer))
                               for v in items):
        items = [items]
    out = []
    for w in items:
        try:
            t0, t1 = (float(v) for v in w)
        except (TypeError, ValueError):
            raise InputError(f"window {w!r}: a window is (t0, t1) [s]") from None
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise InputError(f"window ({t0!r}, {t1!r}) s must be finite and increasing")
        out.append((t0, t1))
    if not out:
        raise InputError("name at least one window to fit")
    for (a0, a1), (b0, b1) in zip(sorted(out), sorted(out)[1:], strict=False):
        if b0 < a1:
            raise InputError(f"the fit windows [{a0:g}, {a1:g}] and [{b0:g}, {b1:g}] s overlap "
                             "(a joint fit counts every sample once)")
    return out


def identify_speed_driven(rec: Recording, rig: Any, free: Any, *,
                          window: Any,
                          validate: Any = (), fixed: str | None = None,
                          stick_speed: float | None = None, options: Any = None,
                          friction_from_torque: bool = False) -> SpeedDrivenFit:
    """Identify a speed-driven rig from a recording of its top and bit speed, torque on bit
    and weight on bit (module docstring).

    ``window`` is (t0, t1) [s], or a list of disjoint windows fitted jointly: one parameter
    set to all of them, each simulated from its own measured start (:func:`fit_windows`).

    1. The motion: the free paths fitted to the bit speed over ``window`` with the
       scale-fixing inertia ``fixed`` (default the monitored inertia's J) held, the top
       following the measured top speed and the weight on bit the bit's normal force
       (:func:`stickslip.identify.identify`).
    2. The scale: the measured torque on bit against the model's (:func:`torque_on_bit`)
       over the same pieces gives lambda (:func:`torque_factor`); every torque-like number
       is multiplied by it (:func:`scaled_rig`).
    3. The prediction: the fitted rig run freely over the fit window and every validation
       window, its statistics beside the recording's (:func:`window_statistics`).

    With ``friction_from_torque`` the friction law's free coefficients are instead fitted
    first to the measured torque in slip (:func:`fit_slip_friction`; absolute, so no scale
    is fixed afterwards and the factor is reported as a check). On the UFRJ recording the
    default (everything in the motion fit, the scale from the torque) predicts the bit far
    better: the torque in slip also carries the bit's inertia and sensor dynamics.

    Raises
    ------
    InputError
        For a rig whose drive is not ``speed`` or has another than two inertias, a fixed path
        among the free ones, windows outside the recording, or a recording without torque.
    """
    import time

    from .fit import FitOptions, identify

    began = time.perf_counter()
    if rig.drive.kind != "speed" or rig.n != 2:
        raise InputError(f"rig {rig.name!r}: a speed-driven identification needs a speed drive "
                         "and two inertias (the driven top and the bit)")
    if rec.torque is None:
        raise InputError(f"{rec.source}: the torque on bit is needed (to fit the friction law "
                         "or fix the torque's scale: map a torque column)")
    free = [str(f) for f in free]
    bit = rig.names[rig.monitored]
    law_paths = ([p for p in free if p.startswith(f"{bit}.friction.")]
                 if friction_from_torque else [])
    motion_paths = [p for p in free if p not in law_paths]
    options = options or FitOptions(segment=0.5)
    spans = fit_windows(window)
    parts = [speed_driven_recording(rec, window=w) for w in spans]
    part = parts[0] if len(parts) == 1 else _joined(parts)
    if stick_speed is None:
        assert part.omega_l is not None
        stick_speed = max(0.02 * float(np.percentile(np.abs(part.omega_l), 99)), 1e-3)
    estimates: dict[str, float] = {}
    errors: dict[str, float] = {}
    fitted = rig
    if law_paths:
        # 1. the friction law from the torque in slip: absolute, so the motion fit below
        # sees no scale ambiguity and the bit's inertia may be free
        fitted, law_estimates, law_errors = fit_slip_friction(rig, law_paths, part,
                                                              stick_speed=stick_speed)
        estimates.update(law_estimates)
        errors.update(law_errors)
        fixed = fixed or ""
    else:
        fixed = fixed or f"{bit}.J"
        if fixed in motion_paths:
            raise InputError(f"{fixed} is held in the motion fit (the motion alone cannot "
                             "tell the torque's scale); free the friction law's coefficients "
                             "to fit it from the torque instead")
    if not motion_paths:
        raise InputError("free at least one path of the motion (spring1.k, spring1.c, "
                         f"{bit}.J, ...)")
    # 2. the motion (bit speed) with the friction fixed
    shape = identify(parts if len(parts) > 1 else parts[0], free=motion_paths,
                     initial=fitted, options=options)
    sim_pieces = []
    for response in shape.responses[:len(parts)]:
        twist = response.angles_simulated[1] - response.angles_simulated[0]
        sim_pieces.append(torque_on_bit(shape.params, twist, response.speeds_simulated[0],
                                        response.speeds_simulated[1]))
    lam, lam_se = torque_factor(np.concatenate([np.asarray(p.torque, dtype=float)
                                                for p in parts]), np.concatenate(sim_pieces))
    if law_paths:
        # the friction came from the torque: the factor is a check of the model (about 1)
        fitted = shape.params
        for path in motion_paths:
            estimates[path] = float(shape.estimates[path])
            errors[path] = float(shape.standard_errors[path])
    else:
        if not lam > 0:
            raise InputError(f"the torque's scale came out {lam:.3g} <= 0: the model's torque "
                             "on bit does not follow the measured one")
        fitted = scaled_rig(shape.params, lam)
        rel_scale = lam_se / lam
        # the motion determines the held inertia only relative to the stiffness (the natural
        # frequency sqrt(k/J)): its error is the stiffness's relative error in the motion
        # fit combined with the scale's
        spring_k = f"spring{rig.monitored}.k"
        rel_ratio = (float(shape.standard_errors[spring_k]) / abs(float(shape.estimates[
            spring_k])) if spring_k in motion_paths else 0.0)
        for path in [*motion_paths, fixed]:
            value = float(fitted.get(path))
            last = path.rsplit(".", 1)[-1]
            scales = last in ("J", "damping", "k", "c") or (
                ".friction." in path and _scales_with_torque(last))
            if path == fixed:
                rel = math.hypot(rel_scale, rel_ratio)
            else:
                base = float(shape.estimates[path])
                rel_shape = float(shape.standard_errors[path]) / abs(base) if base else \
                    math.inf
                rel = math.hypot(rel_shape, rel_scale) if scales else rel_shape
            estimates[path] = value
            errors[path] = abs(value) * rel
    windows: list[tuple[tuple[float, float], str]] = [(w, "fit") for w in spans]
    windows += [((float(w[0]), float(w[1])), "validation") for w in validate]
    records = []
    traces: list[dict[str, Any]] = []
    for span, role in windows:
        measured_part = rec.window(*span)
        t = np.asarray(measured_part.t, dtype=float)
        measured = window_statistics(t, np.asarray(measured_part.omega_l, dtype=float),
                                     None if measured_part.torque is None
                                     else np.asarray(measured_part.torque, dtype=float),
                                     stick_speed=stick_speed)
        run = predict_window(fitted, rec, span)
        predicted = window_statistics(run["t"], run["bit_speed"], run["torque"],
                                      stick_speed=stick_speed)
        from .response import fit_percent

        records.append({"window": list(span), "role": role, "measured": measured,
                        "predicted": predicted,
                        "fit_percent": float(fit_percent(
                            np.asarray(measured_part.omega_l, dtype=float),
                            run["bit_speed"]))})
        traces.append({"t": t, "measured_speed": np.asarray(measured_part.omega_l, dtype=float),
                       "predicted_speed": run["bit_speed"],
                       "measured_torque": None if measured_part.torque is None
                       else np.asarray(measured_part.torque, dtype=float),
                       "predicted_torque": run["torque"]})
    correlation = _estimates_correlation(list(estimates), shape, errors, law_paths,
                                         None if law_paths else (lam, lam_se, fixed))
    return SpeedDrivenFit(fitted, shape, fixed, lam, lam_se, estimates, errors,
                          tuple(records), time.perf_counter() - began, tuple(traces),
                          correlation)


def _joined(parts: list[Recording]) -> Recording:
    """The samples of several windows end to end (for the statistics that pool them: the
    stick band's default and the slip friction's fit); not a record to simulate."""
    def cat(name: str) -> Any:
        values = [getattr(p, name) for p in parts]
        return None if any(v is None for v in values) else np.concatenate(values)

    dt = float(np.median(np.diff(parts[0].t)))
    n = sum(p.n_samples for p in parts)
    t = float(parts[0].t[0]) + dt * np.arange(n)
    return parts[0].replace(t=t, u=cat("u"), omega_u=cat("omega_u"), omega_l=cat("omega_l"),
                            theta_u=cat("theta_u"), theta_l=cat("theta_l"),
                            torque=cat("torque"), normal_force=cat("normal_force"))


def _estimates_correlation(paths: list[str], shape: Any, errors: dict[str, float],
                           law_paths: list[str], scaling: tuple[float, float, str] | None
                           ) -> NDArray[np.float64]:
    """The correlation of the estimates (order ``paths``), to first order in what they come
    from: the motion fit's parameters (its covariance), the torque's factor lambda
    (independent of them: it comes from the torque residual alone) and the friction law's
    coefficients fitted to the torque in slip (independent, without correlations). A
    torque-like path is lambda times its motion-fit value; the held inertia is lambda times
    its held value and moves with the stiffness (the motion fixes their ratio). The standard
    errors this gives are those of :func:`identify_speed_driven`."""
    phi = list(shape.free)
    se_phi = np.array([float(shape.standard_errors[p]) for p in phi])
    cov_phi = np.asarray(shape.correlation, dtype=float) * np.outer(se_phi, se_phi)
    n_in = len(phi) + 1 + len(law_paths)
    cov_in = np.zeros((n_in, n_in))
    cov_in[:len(phi), :len(phi)] = cov_phi
    lam_index = len(phi)
    law_index = {p: lam_index + 1 + k for k, p in enumerate(law_paths)}
    for p, k in law_index.items():
        cov_in[k, k] = errors[p] ** 2
    if scaling is not None:
        cov_in[lam_index, lam_index] = scaling[1] ** 2
    spring_k = f"spring{shape.params.monitored}.k"
    jac = np.zeros((len(paths), n_in))
    for row, path in enumerate(paths):
        if path in law_index:
            jac[row, law_index[path]] = 1.0
            continue
        if scaling is None:
            jac[row, phi.index(path)] = 1.0
            continue
        lam, _, fixed = scaling
        last = path.rsplit(".", 1)[-1]
        if path == fixed:
            held = float(shape.params.get(path))
            jac[row, lam_index] = held
            if spring_k in phi:
                jac[row, phi.index(spring_k)] = lam * held / float(shape.estimates[spring_k])
        elif last in ("J", "damping", "k", "c") or (".friction." in path
                                                     and _scales_with_torque(last)):
            jac[row, phi.index(path)] = lam
            jac[row, lam_index] = float(shape.estimates[path])
        else:
            jac[row, phi.index(path)] = 1.0
    cov = jac @ cov_in @ jac.T
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    corr[~np.isfinite(corr)] = 0.0
    np.fill_diagonal(corr, 1.0)
    return np.asarray(corr, dtype=float)


__all__ = ["STATISTICS", "SpeedDrivenFit", "fit_windows", "identify_speed_driven",
           "integrated",
           "predict_window", "scaled_rig",
           "speed_driven_recording", "torque_factor", "torque_on_bit", "window_statistics"]
