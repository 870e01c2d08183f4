"""``stickslip reproduce``: the reference paper's model-based results in one run, as a report.

Regenerates, for the parameter set of the paper's Table 1:

1. Table 1 and the friction curves of both discs (the paper's Figure 5 style);
2. the nominal bifurcation diagram (Figures 7a and 7b) with its special points, tabulated
   next to what the paper states;
3. the three friction studies of section 4.2 (Figures 8, 9 and 10);
3a. the stability map of the input voltage (0-8 V) against the lower-disc friction scale
   (0.6-1.4, the simplest model of a changed normal force): the curves of A-E followed by
   two-parameter continuation and the regions between them;
4. a brute-force up/down sweep of simulated steady states over the continuation diagram, and
   an experimental diagram built from SYNTHETIC recordings (the measurement model: encoder
   quantisation and noise) in the style of Figure 11;
5. time series at voltages in each regime, measured (synthetic) against simulated, aligned in
   phase (Figure 12 style): stick-slip, the coexistence region from both sides, constant
   speed;

and writes ``DIR/index.html`` with all figures (PNG, with SVG beside them), tables and short
texts on what each shows and how it was computed, plus the raw results as JSON and CSV
(``DIR/data``). ``quick=True`` uses coarser sweeps and shorter synthetic records.

Units: u [V], speeds [rad/s], times [s], torques [N m].
"""

from __future__ import annotations

import math
import platform
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._io import (
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    make_directory,
    to_jsonable,
)
from .._validate import check_fields
from ..errors import InputError
from ..params import Parameters

#: what the paper states about the special points of the nominal diagram (section 4.1; see
#: docs/model.md): label -> (statement, stated value, quantity compared)
PAPER_STATEMENTS: dict[str, tuple[str, float | None, str | None]] = {
    "A": ("end of the equilibrium set (sticking region)", None, None),
    "B": ("subcritical Hopf bifurcation; isolated equilibria unstable from "
          "omega_eq = 0.0610 rad/s", 0.0610, "omega_l"),
    "C": ("subcritical Hopf bifurcation; unstable up to omega_eq = 2.830 rad/s, "
          "near the minimum of T_fl", 2.830, "omega_l"),
    "D": ("discontinuous fold: unstable cycles without stick meet the stable stick-slip "
          "branch", None, None),
    "E": ("discontinuous fold at which the stick-slip branch ends (about 3.8 V)", 3.8, "u"),
}

#: (u [V], direction) of the time-series comparisons: stick-slip; coexistence reached from
#: below (stick-slip) and from above (constant speed); constant speed
TIME_SERIES = ((1.0, "up"), (3.0, "up"), (3.0, "down"), (4.5, "up"))


@dataclass(frozen=True)
class ReproduceSettings:
    """Resolution of a run (``quick`` or full).

    Attributes
    ----------
    u_max : float
        Highest voltage of diagrams and sweeps [V].
    sweep_step : float
        Voltage step of the brute-force sweep [V].
    staircase_step, staircase_hold : float
        Voltage step [V] and hold time [s] of the synthetic steady-state experiment.
    sample_rate, counts_per_rev, noise_std : float
        Measurement model of the synthetic recordings [Hz, counts, rad].
    map_u_max, map_scale : float, (float, float)
        The stability map's voltage range [0, map_u_max] [V] and friction-scale range.
    identification_duration, identification_noise : float
        Length [s] and white angle noise [rad] of the synthetic identification experiment
        behind the uncertainty section.
    uncertainty_samples : int
        Monte Carlo samples of the special points' bands.
    """

    u_max: float = 5.0
    sweep_step: float = 0.05
    staircase_step: float = 0.25
    staircase_hold: float = 60.0
    sample_rate: float = 200.0
    counts_per_rev: float = 4000.0
    noise_std: float = 2e-4
    seed: int = 3
    map_u_max: float = 8.0
    map_scale: tuple[float, float] = (0.6, 1.4)
    identification_duration: float = 60.0
    identification_noise: float = 2e-3
    uncertainty_samples: int = 500

    def __post_init__(self) -> None:
        check_fields(self)
        for name in ("u_max", "sweep_step", "staircase_step", "staircase_hold", "sample_rate",
                     "map_u_max", "identification_duration", "uncertainty_samples"):
            if not getattr(self, name) > 0:
                raise InputError(f"ReproduceSettings.{name} = {getattr(self, name)!r} must be "
                                 "> 0")
        for name in ("counts_per_rev", "noise_std", "identification_noise"):
            if not getattr(self, name) >= 0:
                raise InputError(f"ReproduceSettings.{name} = {getattr(self, name)!r} must be "
                                 ">= 0")
        if not 0 < self.map_scale[0] < self.map_scale[1]:
            raise InputError(f"ReproduceSettings.map_scale = {self.map_scale!r} must be an "
                             "increasing pair of positive factors")

    @classmethod
    def quick(cls) -> ReproduceSettings:
        return cls(sweep_step=0.1, staircase_step=0.5, staircase_hold=40.0,
                   uncertainty_samples=100)


@dataclass
class ReproduceResult:
    """What a run produced: files (relative to the output directory), special points,
    timings."""

    out: Path
    files: list[str] = field(default_factory=list)
    special_points: list[dict[str, Any]] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    elapsed: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"out": str(self.out), "files": list(self.files),
                "special_points": list(self.special_points), "timings": dict(self.timings),
                "elapsed_seconds": self.elapsed}

    def to_json(self, path: str | Path) -> None:
        atomic_write_json(Path(path), self.to_dict())

    def to_dataframe(self) -> Any:
        """The special points against the paper's statements, one row each."""
        import pandas as pd

        return pd.DataFrame(self.special_points)

    def summary(self) -> str:
        lines = [f"reproduced the paper's model-based results in {self.elapsed:.1f} s: "
                 f"{self.out / 'index.html'}"]
        lines.append(f"  {'':<3}{'kind':<22}{'u [V]':>11}{'omega_l':>10}  paper")
        for sp in self.special_points:
            paper = sp["paper_statement"]
            lines.append(f"  {sp['label']:<3}{sp['kind']:<22}{sp['u']:>11.6g}"
                         f"{sp['omega_l']:>10.5g}  {paper}")
        lines.append("  stages: " + ", ".join(f"{k} {v:.1f} s" for k, v in self.timings.items()))
        lines.append(f"  {len(self.files)} files written")
        return "\n".join(lines)


class _Writer:
    """Figures (PNG + SVG) and data files into the output directory, remembered for the
    report and the summary."""

    def __init__(self, out: Path) -> None:
        self.out = out
        make_directory(out / "figures")
        make_directory(out / "data")
        self.files: list[str] = []

    def figure(self, fig: Any, name: str) -> tuple[str, str]:
        from ..plots import save_figure

        paths = (f"figures/{name}.png", f"figures/{name}.svg")
        save_figure(fig, self.out / paths[0], self.out / paths[1])
        self.files += paths
        return paths

    def json(self, name: str, data: Any) -> str:
        rel = f"data/{name}.json"
        atomic_write_json(self.out / rel, data)
        self.files.append(rel)
        return rel

    def text(self, name: str, text: str) -> str:
        rel = f"data/{name}"
        atomic_write_text(self.out / rel, text)
        self.files.append(rel)
        return rel


def reproduce(out: str | Path, *, quick: bool = False, quiet: bool = False,
              params: Parameters | None = None) -> ReproduceResult:
    """Run everything (module docstring) and write the report into ``out``.

    Parameters
    ----------
    out : path
        Output directory (created; existing files of a previous run are overwritten).
    quick : bool
        Coarse version (well under a minute).
    quiet : bool
        No progress display.
    params : Parameters, optional
        Default: Table 1 (the paper's nominal case).
    """
    from .._progress import Progress

    began = time.perf_counter()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} exists and is not a directory")
    settings = ReproduceSettings.quick() if quick else ReproduceSettings()
    params = params or Parameters.nominal()
    writer = _Writer(out)
    result = ReproduceResult(out=out)
    context: dict[str, Any] = {"settings": settings, "params": params, "quick": quick}
    stages = [("parameters", _stage_parameters), ("diagram", _stage_diagram),
              ("map", _stage_map), ("sweep", _stage_sweep),
              ("synthetic experiment", _stage_experiment), ("time series", _stage_series),
              ("uncertainty", _stage_uncertainty)]
    with Progress("reproduce", total=len(stages) + len(_WORKER_STAGES), quiet=quiet,
                  unit="stages") as progress:
        # the friction studies (nine bifurcation diagrams, need nothing of the other stages,
        # about half of the work) run in a second process, on the second core, while this
        # one runs the rest
        staging = Path(tempfile.mkdtemp(prefix="stickslip-report-"))
        try:
            worker, pool = _start_worker_stages(context, staging)
            try:
                for name, stage in stages:
                    started = time.perf_counter()
                    progress.update(0, name)
                    stage(context, writer)
                    result.timings[name] = time.perf_counter() - started
                    progress.update(1, f"{name} done in {result.timings[name]:.1f} s")
                progress.update(0, "waiting for " + ", ".join(n for n, _ in _WORKER_STAGES))
                delta, files, timings = worker.result()
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
            # the worker wrote outside this process's transaction: its files join it here,
            # so that they are put in place (or removed) with the others
            for rel in files:
                atomic_write_bytes(out / rel, (staging / rel).read_bytes())
        finally:
            shutil.rmtree(staging, ignore_errors=True)
        context.update(delta)
        writer.files += files
        result.timings.update(timings)
        progress.update(len(_WORKER_STAGES), ", ".join(
            f"{name} done in {timings[name]:.1f} s" for name, _ in _WORKER_STAGES))
    result.special_points = context["special_points"]
    result.elapsed = time.perf_counter() - began
    context["timings"] = dict(result.timings)
    context["elapsed"] = result.elapsed
    writer.json("summary", to_jsonable({
        "special_points": result.special_points, "timings_seconds": result.timings,
        "elapsed_seconds": result.elapsed, "quick": quick, "versions": _versions(),
        "settings": settings.__dict__}))
    _write_report(context, writer)
    result.files = list(dict.fromkeys(writer.files + ["index.html"]))
    return result


# -- stages --------------------------------------------------------------------------------
def _start_worker_stages(context: dict[str, Any], out: Path) -> tuple[Any, Any]:
    """Submit :data:`_WORKER_STAGES` to a process of their own (the ``spawn`` start method:
    a fresh interpreter that loads the cached kernels, safe beside threads), writing under
    the staging folder ``out``; returns the future of :func:`_run_worker_stages` and its
    pool."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=1,
                               mp_context=multiprocessing.get_context("spawn"))
    inputs = {key: context[key] for key in ("settings", "params", "quick")}
    return pool.submit(_run_worker_stages, inputs, str(out)), pool


def _run_worker_stages(inputs: dict[str, Any], out: str
                       ) -> tuple[dict[str, Any], list[str], dict[str, float]]:
    """Run :data:`_WORKER_STAGES` (in the worker process): the context entries they add,
    the files they wrote and their timings."""
    context = dict(inputs)
    writer = _Writer(Path(out))
    timings = {}
    for name, stage in _WORKER_STAGES:
        started = time.perf_counter()
        stage(context, writer)
        timings[name] = time.perf_counter() - started
    delta = {key: value for key, value in context.items() if key not in inputs}
    return delta, writer.files, timings



def _stage_parameters(ctx: dict[str, Any], w: _Writer) -> None:
    from ..plots.friction import plot_disc_friction
    from ..studies.characteristics import characteristics

    params: Parameters = ctx["params"]
    ctx["table"] = params.table()
    w.json("table1", {name: {"value": value, "unit": unit, "meaning": meaning}
                      for name, value, unit, meaning in params.table()})
    params.to_toml(w.out / "data" / "table1.toml")
    w.files.append("data/table1.toml")
    fig = plot_disc_friction(params.upper_friction(), params.lower_friction(),
                             characteristics(params.lower_friction()))
    ctx["fig_friction"] = w.figure(fig, "fig05_friction")


def _stage_diagram(ctx: dict[str, Any], w: _Writer) -> None:
    from ..analysis.diagram import bifurcation_diagram

    settings: ReproduceSettings = ctx["settings"]
    diagram = bifurcation_diagram(ctx["params"], 0.0, settings.u_max, quiet=True)
    ctx["diagram"] = diagram
    w.json("diagram", diagram.to_dict())
    ctx["fig_diagram"] = w.figure(diagram.plot(None), "fig07_diagram")
    rows = []
    for sp in diagram.special_points:
        statement, value, quantity = PAPER_STATEMENTS.get(sp.label, ("", None, None))
        model = sp.u if quantity == "u" else sp.omega_l if quantity == "omega_l" else None
        rows.append({"label": sp.label, "kind": sp.kind, "u": sp.u, "omega_l": sp.omega_l,
                     "stability_change": sp.stability_change,
                     "criticality": sp.info.get("criticality") if sp.kind == "hopf" else None,
                     "paper_statement": statement, "paper_value": value,
                     "paper_quantity": quantity,
                     "difference": None if value is None or model is None else model - value})
    ctx["special_points"] = rows
    w.json("special_points", rows)
    header = "label,kind,u_V,omega_l_rad_s,stability_change,paper_value,paper_quantity\n"
    w.text("special_points.csv", header + "".join(
        f"{r['label']},{r['kind']},{r['u']!r},{r['omega_l']!r},\"{r['stability_change']}\","
        f"{'' if r['paper_value'] is None else r['paper_value']},{r['paper_quantity'] or ''}\n"
        for r in rows))


def _stage_studies(ctx: dict[str, Any], w: _Writer) -> None:
    from ..studies.friction_families import STUDIES
    from ..studies.friction_study import run_study

    settings: ReproduceSettings = ctx["settings"]
    studies = {}
    for number, study in zip((8, 9, 10), STUDIES, strict=True):
        result = run_study(ctx["params"], study, 0.0, settings.u_max, quiet=True)
        studies[study] = (number, result, w.figure(result.plot(None),
                                                   f"fig{number:02d}_{study}"))
        w.json(f"study_{study}", result.to_dict())
    ctx["studies"] = studies


def _stage_map(ctx: dict[str, Any], w: _Writer) -> None:
    from ..maps.assemble import MapOptions, stability_map

    settings: ReproduceSettings = ctx["settings"]
    options = MapOptions(seed_rows=1, resolution=160) if ctx["quick"] else MapOptions()
    result = stability_map(ctx["params"], "u", (0.0, settings.map_u_max),
                           "lower.friction.scale", settings.map_scale, options=options,
                           quiet=True)
    ctx["map"] = result
    w.json("stability_map", result.to_dict())
    ctx["fig_map"] = w.figure(result.plot(None), "fig_map_scale")


def _stage_sweep(ctx: dict[str, Any], w: _Writer) -> None:
    import numpy as np

    from ..sweep.chained import sweep

    settings: ReproduceSettings = ctx["settings"]
    values = np.round(np.arange(0.0, settings.u_max + 1e-9, settings.sweep_step), 10)
    result = sweep(ctx["params"], values, direction="both", quiet=True)
    ctx["sweep"] = result
    result.to_json(w.out / "data" / "sweep.json")
    result.to_csv(w.out / "data" / "sweep.csv")
    w.files += ["data/sweep.json", "data/sweep.csv"]
    ctx["fig_sweep"] = w.figure(result.plot(None, diagram=ctx["diagram"]), "fig11a_sweep")


def _stage_experiment(ctx: dict[str, Any], w: _Writer) -> None:
    from ..experiment.diagram import experimental_diagram
    from ..measurement import Staircase, synthetic_recording

    settings: ReproduceSettings = ctx["settings"]
    stairs = Staircase.up_down(0.0, settings.u_max, settings.staircase_step,
                               settings.staircase_hold)
    record = synthetic_recording(ctx["params"], stairs, stairs.duration - 1.0 /
                                 settings.sample_rate, sample_rate=settings.sample_rate,
                                 counts_per_rev=settings.counts_per_rev,
                                 noise_std=settings.noise_std, seed=settings.seed)
    ctx["stairs"], ctx["record"] = stairs, record
    result = experimental_diagram(record, quiet=True)
    ctx["experiment"] = result
    result.to_json(w.out / "data" / "experimental_diagram.json")
    result.to_csv(w.out / "data" / "experimental_diagram.csv")
    w.files += ["data/experimental_diagram.json", "data/experimental_diagram.csv"]
    ctx["fig_experiment"] = w.figure(result.plot(None, diagram=ctx["diagram"]),
                                     "fig11b_synthetic_experiment")


def _stage_series(ctx: dict[str, Any], w: _Writer) -> None:
    from ..experiment.compare import compare_steady_state
    from ..experiment.diagram import constant_voltage_segments
    from ..plots.experiment import plot_comparisons

    pieces = constant_voltage_segments(ctx["record"])
    chosen = []
    for u, direction in TIME_SERIES:
        match = [p for p, d in pieces if d == direction
                 and abs(float(p.metadata["u_mean"]) - u) < 1e-6]
        if match:
            chosen.append(compare_steady_state(match[0], ctx["params"]))
    ctx["series"] = chosen
    w.json("time_series", [c.to_dict() for c in chosen])
    ctx["fig_series"] = w.figure(plot_comparisons(chosen, None), "fig12_time_series")


# -- the report ----------------------------------------------------------------------------
#: the lower disc's parameters the uncertainty section identifies from synthetic data
IDENTIFIED = ("T_sl", "T_cl", "omega_sl", "k_theta", "b_l")


def _stage_uncertainty(ctx: dict[str, Any], w: _Writer) -> None:
    """Identify the lower disc from a synthetic random-step experiment, then propagate the
    fit's covariance to the special points (first order and Monte Carlo)."""
    import warnings

    from ..identify import FitOptions, identify
    from ..measurement import RandomSteps, synthetic_recording
    from ..uncertainty import UncertainParameters, propagate

    settings: ReproduceSettings = ctx["settings"]
    # the DAC at the sampling rate: the recorded input is then the applied one (a faster
    # DAC moves the steps between samples, which biases the fit by several standard errors)
    steps = RandomSteps(u_min=0.0, u_max=min(4.5, settings.u_max), hold_min=2.0, hold_max=6.0,
                        seed=settings.seed, dac_rate=settings.sample_rate)
    record = synthetic_recording(ctx["params"], steps, settings.identification_duration,
                                 sample_rate=settings.sample_rate,
                                 noise_std=settings.identification_noise, seed=settings.seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # one-directional input: dT_su, db_u stay fixed
        fit = identify(record, free=list(IDENTIFIED), initial=ctx["params"],
                       options=FitOptions(fit_to="angles"))
    w.json("uncertainty_fit", fit.to_dict())
    result = propagate(ctx["params"], UncertainParameters.from_fit(fit),
                       (0.0, settings.u_max), method="both",
                       n_samples=settings.uncertainty_samples, seed=settings.seed, grid=101,
                       quiet=True)
    ctx["uncertainty"] = (fit, result)
    w.json("uncertainty", result.to_dict())
    ctx["fig_uncertainty"] = w.figure(result.plot(None), "fig_uncertainty")


#: readable names of the invariants of the friction studies
_INVARIANT_NAMES = {"static": "the static level", "curve above 1 rad/s":
                    "the curve above 1 rad/s", "minimum_omega": "the speed of the minimum",
                    "viscous_slope": "the viscous slope",
                    "curve up to the minimum": "the curve up to the minimum"}


def _invariants_sentence(invariants: dict[str, float]) -> str:
    """What a study keeps, as a sentence: the invariants unchanged (to rounding, 1e-12 in
    their units), or the largest change of those that move."""
    names = [_INVARIANT_NAMES.get(k, k.replace("_", " ")) for k in invariants]
    moved = [(_INVARIANT_NAMES.get(k, k), v) for k, v in invariants.items() if v > 1e-12]
    if not moved:
        return f"Across its curves {_join(names)} are unchanged."
    return ("Across its curves " + _join(names) + " are kept, to within " + ", ".join(
        f"{v:.2g} for {name}" for name, v in moved) + ".")


def _join(words: list[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


#: the stages :func:`reproduce` runs in its second process (independent of the others)
_WORKER_STAGES = (("studies", _stage_studies),)


def _write_uncertainty_section(report: Any, ctx: dict[str, Any]) -> None:
    """Bands on A-E from the synthetic identification, against the true points."""
    settings: ReproduceSettings = ctx["settings"]
    fit, result = ctx["uncertainty"]
    true = {sp.label: sp.value for sp in ctx["diagram"].special_points}
    report.section("Uncertainty: bands on A-E from an identification", anchor="uncertainty")
    report.note(
        "SYNTHETIC DATA, NOT MEASURED: the identification below fits a recording generated "
        f"from Table 1 (random voltage steps, {settings.identification_duration:g} s at "
        f"{settings.sample_rate:g} Hz, {settings.identification_noise:g} rad white angle "
        "noise), so the true special points are known and shown next to the bands.")
    report.paragraph(
        f"The lower disc's {', '.join(IDENTIFIED)} are identified from the angles; the fit's "
        "estimates and covariance are then propagated to every special point: to first order "
        "by the implicit-function theorem on each point's defining system, and by "
        f"{result.monte_carlo.samples.shape[0]} Monte Carlo samples, each point followed "
        "from the nominal one on its defining system (no diagram recomputed). The "
        "probability of stick-slip is the fraction of samples in which the input lies "
        "between D and E.")
    report.figure(ctx["fig_uncertainty"][0], "The diagram at the estimates with the 95 % band "
                  "of each special point, the probability of stick-slip and of a stable "
                  "equilibrium, and the samples of each point with the first-order normal "
                  "density.", svg=ctx["fig_uncertainty"][1])
    rows = []
    for p in result.points:
        lo, hi = p["quantiles"]["0.025"], p["quantiles"]["0.975"]
        t = true.get(p["label"])
        rows.append([p["label"], p["kind"].replace("_", " "), t, p["value"], p["std"],
                     p["std_linear"], f"[{lo:.6g}, {hi:.6g}]",
                     "yes" if t is not None and lo <= t <= hi else "no"])
    report.table(["point", "kind", "true u [V]", "u at the estimates [V]", "std (Monte Carlo)",
                  "std (first order)", "95 % band [V]", "true inside"], rows,
                 caption="Special points at the estimates with their uncertainty.")
    report.table(["parameter", "true", "estimate", "standard error"],
                 [[name, getattr(ctx["params"], name), fit.estimates[name],
                   fit.standard_errors[name]] for name in IDENTIFIED],
                 caption="The identified parameters.")
    report.links([("uncertainty (JSON)", "data/uncertainty.json"),
                  ("identification (JSON)", "data/uncertainty_fit.json")])


def _write_map_section(report: Any, ctx: dict[str, Any]) -> None:
    """The stability map: figure, the curves at three friction scales, the regions."""
    result = ctx["map"]
    lo, hi = result.plane.y_range
    report.section("Stability map: input voltage x lower friction scale", anchor="map")
    report.paragraph(
        "Every special point of the nominal diagram (A the sticking threshold, B and C the "
        "Hopf points, D and E the discontinuous folds where stick-slip begins and ends) "
        "followed as a curve in the plane of the input voltage and a scale s of the lower "
        f"disc's friction torque ({lo:g}-{hi:g}; s = 1 is Table 1 at the nominal 20.5 N, a "
        "lower s models a lower normal force): pseudo-arclength continuation of each point's "
        "defining system (the equilibrium with Re(lambda) = 0 for B and C; the shooting "
        "equations with the orbit touching omega_l = 0 for D and E), not recomputed "
        "diagrams. The regions between the curves are named from what is stable there. The "
        "paper's experiments at lower normal force (12.2 N against 20.5 N) found the Hopf "
        "points at lower voltages and a smaller coexistence region; the map shows how far "
        "each point moves.")
    report.figure(ctx["fig_map"][0], "The curves A-E over the named regions.",
                  svg=ctx["fig_map"][1])

    def x_at(curve: Any, y: float) -> float:
        return float(min(curve.points, key=lambda p: abs(p["y"] - y))["x"])

    scales = (lo, 1.0, hi) if lo < 1.0 < hi else (lo, hi)
    rows = [[c.label, c.kind, *(x_at(c, y) for y in scales),
             "; ".join(e.reason.value for e in c.ends)] for c in result.curves]
    report.table(["label", "kind", *(f"u at s = {y:g} [V]" for y in scales), "ends"], rows,
                 caption="Where each curve crosses three friction scales (nearest point of "
                 "the curve).")
    labels = {c.label for c in result.curves}
    if {"C", "E"} <= labels:
        c, e = result.curve("C"), result.curve("E")
        report.paragraph("Width of the coexistence interval C-E: " + ", ".join(
            f"{x_at(e, y) - x_at(c, y):.3f} V at s = {y:g}" for y in scales) + ".")
    report.table(["region", "share of the map", "representative point (u [V], s)"],
                 [[r["name"].replace("_", " "), f"{100 * r['area_fraction']:.1f} %",
                   f"({r['x']:.3g}, {r['y']:.3g})"] for r in result.regions.regions
                  if r["area_fraction"] >= 0.001])
    report.links([("stability map (JSON)", "data/stability_map.json")])


def _versions() -> dict[str, str]:
    import matplotlib
    import numba
    import numpy
    import scipy

    from .. import __version__

    return {"stickslip": __version__, "python": platform.python_version(),
            "numpy": numpy.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "matplotlib": matplotlib.__version__,
            "machine": f"{platform.system()} {platform.machine()}, "
                       f"{_cpu_count()} CPU(s)"}


def _cpu_count() -> int:
    import os

    return os.cpu_count() or 1


def _fmt(value: Any, digits: int = 6) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "\N{EM DASH}"
    return f"{value:.{digits}g}"


def _write_report(ctx: dict[str, Any], w: _Writer) -> None:
    from ..analysis.diagram import DiagramOptions
    from ..sweep.chained import SweepOptions
    from .html import Report

    settings: ReproduceSettings = ctx["settings"]
    report = Report("stickslip: the drill-string rig of the reference paper, reproduced",
                    subtitle=("quick run (coarse sweeps, short synthetic records)"
                              if ctx["quick"] else "full run"))
    report.paragraph(
        "Model-based results of the reference paper on the experimental drill-string set-up "
        "(a DC motor drives an upper disc, a soft string connects it to a lower disc with a "
        "brake; friction at the brake causes stick-slip limit cycling), regenerated by "
        "`stickslip reproduce`. The set-valued friction laws are simulated exactly (event-"
        "driven stick and slip, no smoothing). Raw results are in `data/`, figures in "
        "`figures/` (PNG, click for SVG).")

    report.section("Parameters (Table 1) and friction curves", anchor="parameters")
    report.paragraph("The parameter set of the paper's Table 1 (nominal case: 20.5 N normal "
                     "force at the brake, ondina oil 68, 25-30 degC). Units SI with radians.")
    report.table(["name", "value", "unit", "meaning"],
                 [[n, v, u, m] for n, v, u, m in ctx["table"]],
                 caption="The parameters of the paper's Table 1.")
    report.figure(ctx["fig_friction"][0], "Friction torques of the upper and lower disc "
                  "(Figure 5 style): the static interval as a bar at zero speed, the slip "
                  "branches for both directions.", svg=ctx["fig_friction"][1])
    report.links([("Table 1 as JSON", "data/table1.json"),
                  ("Table 1 as a parameter file", "data/table1.toml")])

    report.section("Nominal bifurcation diagram (Figure 7)", anchor="diagram")
    report.paragraph(
        "Equilibria (the equilibrium set at zero speed, then isolated equilibria; stability "
        "from the eigenvalues of the linearisation) and limit cycles (shooting on a Poincare "
        "section with the exact monodromy matrix including saltation matrices, pseudo-"
        "arclength continuation, Floquet multipliers), started from both Hopf points. Maxima "
        "and minima of omega_l are shown; solid stable, dashed unstable; red cycles stick, "
        "blue ones do not.")
    report.figure(ctx["fig_diagram"][0], "The nominal bifurcation diagram: (a) the whole "
                  "voltage range, (b) small voltages around the sticking threshold.",
                  svg=ctx["fig_diagram"][1])
    rows = [[r["label"], r["kind"] + (f" ({r['criticality']})" if r["criticality"] else ""),
             r["u"], r["omega_l"], r["stability_change"], r["paper_statement"],
             _fmt(r["paper_value"], 5) + (f" ({r['paper_quantity']})"
                                          if r["paper_quantity"] else ""),
             _fmt(r["difference"], 3)]
            for r in ctx["special_points"]]
    report.table(["label", "kind", "u [V]", "omega_l [rad/s]", "stability change",
                  "the paper", "paper value", "model - paper"], rows,
                 caption="Special points of the nominal diagram next to what the paper "
                 "states. The paper's interval of unstable equilibria comes from its own "
                 "parameter values; four lower-disc values of Table 1 are taken from the same "
                 "group's publications (see the parameter notes), so agreement is expected "
                 "to the paper's stated precision, not to all digits.")
    report.links([("special points (JSON)", "data/special_points.json"),
                  ("special points (CSV)", "data/special_points.csv"),
                  ("whole diagram (JSON)", "data/diagram.json")])

    report.section("Friction studies (Figures 8-10)", anchor="studies")
    texts = {
        "low-velocity": "Only the very-low-velocity part of T_fl changes (same static "
        "friction): positive damping there makes B a supercritical Hopf point with stable "
        "cycles without stick; negative damping makes stick-slip start at the end of the "
        "sticking region.",
        "negative-damping": "The negative-damping level changes (same static friction, "
        "viscous slope and location of the minimum): less negative damping gives smaller "
        "amplitudes and the fold E at a lower voltage.",
        "viscous": "The viscous level changes (same curve up to the minimum): less viscous "
        "friction gives larger amplitudes and E at a higher voltage."}
    for study, (number, result, fig) in ctx["studies"].items():
        report.subsection(f"Figure {number}: {study}")
        report.paragraph(texts[study] + " " + _invariants_sentence(result.invariants))
        report.figure(fig[0], f"(a) the friction curves of the {study} study, (b) their "
                      "bifurcation diagrams.", svg=fig[1])
        points = []
        for member, d in zip(result.members, result.diagrams, strict=True):
            for sp in d.special_points:
                points.append([member.name, sp.label, sp.kind, sp.u, sp.omega_l])
        report.table(["curve", "label", "kind", "u [V]", "omega_l [rad/s]"], points)
        report.links([(f"{study} study (JSON)", f"data/study_{study}.json")])

    _write_map_section(report, ctx)

    report.section("Brute-force sweep and synthetic experiment (Figure 11 style)",
                   anchor="sweep")
    sweep = ctx["sweep"]
    report.paragraph(
        f"Simulated steady states at voltages 0..{settings.u_max:g} V in steps of "
        f"{settings.sweep_step:g} V, each run continued from the previous steady state, "
        "upwards and downwards; transitions refined by bisection to 1 mV. Symbols: o mean "
        "omega_l without vibration, ^ and v mean local maxima and minima with vibration.")
    report.figure(ctx["fig_sweep"][0], "Up and down sweeps over the continuation diagram "
                  "(grey): the hysteresis between C and E.", svg=ctx["fig_sweep"][1])
    report.table(["transition", "u [V]", "direction"],
                 [[f"{t.from_class} -> {t.to_class}", t.value, t.direction]
                  for t in sweep.transitions], caption="Transitions found by the sweeps.")
    experiment = ctx["experiment"]
    stairs = ctx["stairs"]
    report.note(
        "SYNTHETIC DATA, NOT MEASURED: the experimental diagram below is built from a "
        "recording generated by the measurement model (Table 1, "
        f"{settings.counts_per_rev:g}-count encoders, {settings.noise_std:g} rad noise, "
        f"{settings.sample_rate:g} Hz), since the reference paper's measurements are not "
        "available. It shows what the experimental pipeline does with such data.")
    report.paragraph(
        f"A staircase of constant voltages 0..{settings.u_max:g} V and back in steps of "
        f"{settings.staircase_step:g} V, each held {settings.staircase_hold:g} s. The record "
        "is split at the voltage steps; omega_l is the Savitzky-Golay derivative of the "
        "quantised angle; each segment's transient is detected and cut, the steady state "
        "classified and summarised (the paper's section 5.1).")
    report.figure(ctx["fig_experiment"][0], "Experimental diagram from the synthetic "
                  "recording over the continuation diagram.", svg=ctx["fig_experiment"][1])
    report.table(["u [V]", "direction", "class", "mean omega_l", "mean local max",
                  "mean local min", "period [s]", "stick fraction"],
                 [[p.u, p.direction, p.regime, p.omega_l_mean, p.mean_local_max,
                   p.mean_local_min, p.period, p.stick_fraction] for p in experiment.points],
                 caption=f"Steady states of the {len(stairs.levels)} synthetic segments "
                 "(speeds in rad/s).")
    report.links([("sweep (JSON)", "data/sweep.json"), ("sweep (CSV)", "data/sweep.csv"),
                  ("experimental diagram (JSON)", "data/experimental_diagram.json"),
                  ("experimental diagram (CSV)", "data/experimental_diagram.csv")])

    report.section("Time series (Figure 12 style)", anchor="time-series")
    report.note("SYNTHETIC DATA, NOT MEASURED: the 'measured' signals are segments of the "
                "synthetic staircase recording above.")
    report.paragraph(
        "At each voltage the model is simulated from the measured state at the end of the "
        "segment's transient (so that in the coexistence region it follows the attractor the "
        "rig was on). With vibration it is settled for 30 s and shifted in time to the best-"
        "matching phase (least squares); without, it is compared from that state directly "
        "(the slow ringing of a lightly damped equilibrium is compared too). The distance is "
        "the RMS difference over the measured signal's 2..98 percentile range (its mean "
        "without vibration).")
    report.figure(ctx["fig_series"][0], "Measured (synthetic, solid) and simulated "
                  "(dashed) omega_l: stick-slip; 3 V reached from below (stick-slip) and from "
                  "above (constant speed): the coexistence; constant speed.",
                  svg=ctx["fig_series"][1])
    report.table(["u [V]", "reached", "measured", "model", "distance", "period measured",
                  "period model"],
                 [[c.u, d, c.measured_class, c.simulated_class, f"{100 * c.distance:.2g} %",
                   c.measured_analysis.period, c.simulated_analysis.period]
                  for c, (_, d) in zip(ctx["series"], TIME_SERIES, strict=False)])
    report.links([("time-series comparisons (JSON)", "data/time_series.json")])

    _write_uncertainty_section(report, ctx)

    report.section("Methods, tolerances, versions", anchor="methods")
    report.definition_list({
        "simulation": "event-driven integration of the Filippov system (Dormand-Prince 5(4), "
                      "events located by Newton iteration, stick/slip modes switched exactly)",
        "periodic orbits": f"single shooting, Newton tolerance {DiagramOptions().shooting.tol:g}"
                           f", flow rtol {DiagramOptions().shooting.solver.rtol:g}",
        "continuation": f"pseudo-arclength, corrector tolerance "
                        f"{DiagramOptions().continuation.tol:g}, steps "
                        f"{DiagramOptions().continuation.ds_min:g}.."
                        f"{DiagramOptions().continuation.ds_max:g}",
        "sweep": f"steady-state detection per {SweepOptions().steady_state.t_chunk:g} s chunk, "
                 f"transitions refined to {SweepOptions().refine_tol:g} V",
        "run time": f"{ctx['elapsed']:.1f} s in total: " + ", ".join(
            f"{k} {v:.1f} s" for k, v in ctx["timings"].items()),
        **{f"version of {k}": v for k, v in _versions().items()}})
    report.links([("summary of this run (JSON)", "data/summary.json")])
    report.write(w.out)
