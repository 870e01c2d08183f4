"""The stick-slip-free envelope of a rig under each of several top-drive controllers.

For a set-point speed omega_sp [rad/s] and a controller, the envelope's boundary is the lowest
value of a parameter (the weight on bit ``bit.normal_force`` [N] by default) at which a
stick-slip steady state exists: below it the string drills without stick-slip from any start;
above it stick-slip is possible (and, above the Hopf point, certain). Two computations meet:

* **the Hopf point, exactly**: the closed loop's equilibrium at the set-point is explicit
  (:class:`stickslip.analysis.chain.Chain`), so the parameter value where it loses stability
  is a root of the largest real part of its eigenvalues, located by Brent's method to 1e-10
  of the range;
* **stick-slip, by brute force**: chained sweeps of the parameter at the set-point, up and
  down (:mod:`stickslip.sweep`), each run a simulation of the exact event-driven closed loop to
  its steady state; where the regime changes the bracket is bisected to ``refine_tol``. The
  up sweep starts from rest at the range's low end; the down sweep at the high end starts from
  the stick-slip state the previous set-point's down sweep began in (a slow ramp of the speed,
  so that coexisting stick-slip is not missed for want of a start in its basin).

The boundary is the lowest stick-slip transition of the two sweeps; its ``kind`` says what
bounds the stick-slip-free region there:

``hopf``
    stick-slip begins where the equilibrium loses stability (within the bracket);
``fold_cycle``
    stick-slip exists below the Hopf point, coexisting with the stable equilibrium, and
    ends where its branch of cycles turns back (a fold of the stick-slip cycles, smooth or
    at a grazing: the sweep does not tell which);
``grazing``
    a vibration without stick turns into stick-slip (its cycle touches zero bit speed);
``sticking_threshold``
    below it the bit stays stuck;
``below_range`` / ``above_range``
    stick-slip at every value of the range (``value`` is its lower end) / at none (``value``
    is None).

The stability-maps machinery (:mod:`stickslip.maps`) would follow these boundaries by
continuation; on the field strings here single shooting of the long (10-25 s) stick-slip
cycles, with several speed maxima per period and fast controller modes, is not robust enough
to seed it, so the envelope is computed by the sweeps, and the Hopf points exactly.
Units: SI with radians; the parameter in its path's unit.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from .._progress import Progress
from .._result import ResultBase
from .._validate import finite_number
from ..errors import InputError
from ..paths import ParameterPath
from ..rig import Rig
from ..sweep.chained import SweepOptions, SweepPoint, Transition, run_chained
from ..sweep.executors import Executor, SerialExecutor
from ..sweep.steady_state import SteadyStateOptions
from ..sweep.store import ResultStore
from ..vocabulary import Regime
from .controllers import CONTROLLER_KINDS, Controller, tuned_soft

#: controllers a comparison names: the built-in rules, the LQR of the reference, the rig's own
NAMED_CONTROLLERS: tuple[str, ...] = ("stiff", "soft", "soft-tuned", "ztorque", "lqr", "own")
#: steady-state detection of the envelope's runs: a field string's equilibrium hovers about
#: 1e-6 rad/s off the exact one under the integrator's error control (slowest decay rate
#: ~0.04 1/s), so rest is declared at 1e-5 rad/s, far below any stick-slip amplitude
ENVELOPE_STEADY_STATE = SteadyStateOptions(rest_speed=1e-5)
BOUNDARY_KINDS: tuple[str, ...] = ("hopf", "fold_cycle", "grazing", "sticking_threshold",
                                   "below_range", "above_range", "unsettled")


@dataclass(frozen=True)
class BoundaryPoint:
    """The envelope's boundary at one set-point speed.

    Attributes
    ----------
    speed : float
        Set-point [rad/s].
    value : float or None
        The lowest parameter value with stick-slip (None: none in the range).
    kind : str
        What bounds the stick-slip-free region there (see the module docstring).
    hopf : float or None
        The parameter value where the equilibrium at the set-point loses stability (None:
        stable, or unstable, over the whole range).
    bracket : (float, float) or None
        The sweep's final bracket around ``value``.
    onset : float or None
        Where stick-slip begins when the parameter is raised from smooth drilling (the up
        sweep); above ``value`` where stick-slip coexists with the equilibrium.
    """

    speed: float
    value: float | None
    kind: str
    hopf: float | None
    bracket: tuple[float, float] | None
    onset: float | None

    def to_dict(self) -> dict[str, Any]:
        return {"speed": self.speed, "value": self.value, "kind": self.kind,
                "hopf": self.hopf, "bracket": None if self.bracket is None
                else list(self.bracket), "onset": self.onset}


@dataclass(frozen=True, eq=False)
class ControllerEnvelope:
    """The boundary of one controller over the speeds."""

    name: str
    boundary: tuple[BoundaryPoint, ...]
    rig: Rig

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "boundary": [b.to_dict() for b in self.boundary]}


@dataclass(frozen=True, eq=False)
class Envelope(ResultBase):
    """Stick-slip-free envelopes of several controllers on one rig (see the module docstring).

    Attributes
    ----------
    rig_name : str
    parameter : str
        The path on the vertical axis; ``unit`` its unit.
    value_range : (float, float)
    speeds : tuple of float
        Set-points [rad/s].
    controllers : tuple of ControllerEnvelope
    counters : dict
        ``runs`` (simulations to a steady state), ``reused`` (from a store), ``elapsed`` [s].
    """

    rig_name: str
    parameter: str
    unit: str
    value_range: tuple[float, float]
    speeds: tuple[float, ...]
    controllers: tuple[ControllerEnvelope, ...]
    counters: dict[str, Any]

    def controller(self, name: str) -> ControllerEnvelope:
        for item in self.controllers:
            if item.name == name:
                return item
        raise KeyError(f"no controller {name!r} (controllers: "
                       f"{', '.join(c.name for c in self.controllers)})")

    def to_dict(self) -> dict[str, Any]:
        return {"rig": self.rig_name, "parameter": self.parameter, "unit": self.unit,
                "range": list(self.value_range), "speeds": list(self.speeds),
                "controllers": [c.to_dict() for c in self.controllers],
                "counters": dict(self.counters)}

    def plot(self, path: str | Path | None = None) -> Any:
        from ..plots.control import plot_envelope

        return plot_envelope(self, path)

    def summary(self) -> str:
        lines = [f"stick-slip-free envelope of rig {self.rig_name!r}: {self.parameter} "
                 f"[{self.unit}] in [{self.value_range[0]:g}, {self.value_range[1]:g}] over "
                 f"{len(self.speeds)} set-point(s); {self.counters.get('runs', 0)} runs in "
                 f"{self.counters.get('elapsed', 0.0):.1f} s"]
        header = "  speed [rad/s] " + "".join(f"{c.name:>22}" for c in self.controllers)
        lines.append(header)
        for k, speed in enumerate(self.speeds):
            cells = []
            for c in self.controllers:
                b = c.boundary[k]
                text = "-" if b.value is None else f"{b.value:.6g}"
                cells.append(f"{text + ' (' + b.kind + ')':>22}")
            lines.append(f"  {speed:>13.4g} " + "".join(cells))
        return "\n".join(lines)


def controller_rig(rig: Rig, name: str) -> Rig:
    """``rig`` with the named controller on its controlled drive: ``stiff``, ``soft``,
    ``ztorque`` (default tuning rules), ``soft-tuned`` (SoftTorque with f_t at the string's
    first torsional mode, :func:`~stickslip.control.controllers.tuned_soft`), ``lqr`` (the
    observer-based LQR of the reference, :func:`stickslip.control.lqr.lqr_controller`) or
    ``own`` (the rig's controller as given).

    Raises
    ------
    InputError
        For another name, or a rig whose drive is not ``controlled``.
    """
    if not rig.drive.controlled:
        raise InputError(f"rig {rig.name!r} has a {rig.drive.kind} drive: a controller needs a "
                         "controlled drive (kind = \"controlled\")")
    if name == "own":
        return rig
    if name == "lqr":
        from .lqr import lqr_controller

        controller = lqr_controller(rig)
    elif name == "soft-tuned":
        controller = tuned_soft(rig)
    elif name in CONTROLLER_KINDS and name not in ("pi", "linear"):
        controller = Controller(name)
    else:
        raise InputError(f"unknown controller {name!r}; choose from "
                         f"{', '.join(NAMED_CONTROLLERS)}")
    return dataclasses.replace(rig, drive=dataclasses.replace(rig.drive,
                                                              controller=controller))


def hopf_values(rig: Rig, speed: float, parameter: str, lo: float, hi: float,
                n_grid: int = 41) -> list[tuple[float, str]]:
    """Parameter values in [lo, hi] where the closed loop's equilibrium at set-point
    ``speed`` changes stability, with the direction (``"loses"`` or ``"gains"`` stability as
    the parameter grows); located by Brent's method on the largest real part of the
    eigenvalues."""
    from ..analysis.chain import Chain
    from ..analysis.equilibria import equilibrium_velocities

    path = ParameterPath.on(rig, parameter)

    def growth(value: float) -> float:
        system, u = path.set(rig, speed, value)
        omegas = [w for w in equilibrium_velocities(system, u) if w > 0]
        if not omegas:
            return math.nan
        chain = Chain.of(system)
        omega = min(omegas, key=lambda w: abs(w - u))
        return float(np.max(chain.eigenvalues(omega).real))

    grid = np.linspace(lo, hi, n_grid)
    values = np.array([growth(v) for v in grid])
    out: list[tuple[float, str]] = []
    for i in range(n_grid - 1):
        a, b = values[i], values[i + 1]
        if not (math.isfinite(a) and math.isfinite(b)) or a * b > 0 or a == b:
            continue
        root = float(brentq(growth, grid[i], grid[i + 1], xtol=1e-10 * (hi - lo),
                            rtol=4 * np.finfo(float).eps, maxiter=200))
        out.append((root, "loses" if b > a else "gains"))
    return out


def _stick_slip_side(t: Transition) -> bool:
    """The transition has stick-slip on its high-parameter side."""
    up = t.direction == "up"
    high_class = t.to_class if up else t.from_class
    return high_class == Regime.STICK_SLIP.value


def _low_class(t: Transition) -> str:
    return t.from_class if t.direction == "up" else t.to_class


def boundary_of(speed: float, points: Sequence[SweepPoint], transitions: Sequence[Transition],
                hopf: list[tuple[float, str]], lo: float, hi: float, refine_tol: float
                ) -> BoundaryPoint:
    """The boundary at one speed from its sweeps (up and down) and its Hopf points."""
    losing = [v for v, how in hopf if how == "loses"]
    hopf_value = losing[0] if losing else None
    ss_values = [p.value for p in points if p.state.regime == Regime.STICK_SLIP.value]
    onsets = sorted(t.value for t in transitions if t.direction == "up" and _stick_slip_side(t))
    onset = onsets[0] if onsets else None
    if not ss_values:
        return BoundaryPoint(speed, None, "above_range", hopf_value, None, onset)
    lowest_ss = min(ss_values)
    below = [t for t in transitions if _stick_slip_side(t) and t.bracket[0] <= lowest_ss
             + 1e-12 * max(1.0, abs(lowest_ss))]
    if not below:
        if lowest_ss <= lo + 1e-12 * max(1.0, abs(lo)):
            return BoundaryPoint(speed, float(lo), "below_range", hopf_value, None, onset)
        below = [t for t in transitions if _stick_slip_side(t)]
        if not below:  # a stick-slip grid point without a located edge: the grid step bounds
            return BoundaryPoint(speed, float(lowest_ss), "unsettled", hopf_value, None, onset)
    edge = min(below, key=lambda t: t.value)
    bracket = (float(min(edge.bracket)), float(max(edge.bracket)))
    other = _low_class(edge)
    width = max(bracket[1] - bracket[0], refine_tol)
    if other == Regime.CYCLE.value:
        kind = "grazing"
    elif other == Regime.STICKING.value:
        kind = "sticking_threshold"
    elif other == Regime.UNSETTLED.value:
        kind = "unsettled"
    elif hopf_value is not None and abs(edge.value - hopf_value) <= 2.0 * width:
        kind = "hopf"
    else:
        kind = "fold_cycle"
    return BoundaryPoint(speed, float(edge.value), kind, hopf_value, bracket, onset)


def stick_slip_envelope(rig: Rig, controllers: Sequence[str], speeds: Sequence[float], *,
                        parameter: str = "bit.normal_force",
                        value_range: tuple[float, float], n_values: int = 9,
                        refine_tol: float | None = None,
                        steady_state: SteadyStateOptions | None = None,
                        executor: Executor | None = None, store_path: str | Path | None = None,
                        resume: bool = False, quiet: bool = False) -> Envelope:
    """The stick-slip-free envelope of ``rig`` under each controller (module docstring).

    Parameters
    ----------
    rig : Rig
        A rig with a ``controlled`` drive (e.g. ``oilwell-4dof-topdrive``).
    controllers : sequence of str
        Names from :data:`NAMED_CONTROLLERS` (see :func:`controller_rig`).
    speeds : sequence of float
        Set-points [rad/s], > 0.
    parameter : str
        The path on the vertical axis (default the weight on bit [N]).
    value_range : (float, float)
        Its range, increasing.
    n_values : int
        Grid values of each sweep (>= 3); transitions are refined between them.
    refine_tol : float, optional
        Final bracket width (default 0.5 % of the range).
    steady_state : SteadyStateOptions, optional
        Steady-state detection of each run (default :data:`ENVELOPE_STEADY_STATE`).
    executor : optional
        Runs the sweeps' chains (default in-process); see :func:`stickslip.sweep.make_executor`.
    store_path, resume
        A JSON Lines store of finished runs; a stored envelope resumes without recomputing.

    Raises
    ------
    InputError
        For a rig without a controlled drive, an unknown controller or path, an empty or
        non-finite range, or speeds that are not positive.
    """
    if not isinstance(rig, Rig):
        raise InputError(f"expected a stickslip.Rig, not {type(rig).__name__}")
    names = list(controllers)
    if not names or len(set(names)) != len(names):
        raise InputError(f"controllers {names!r} must be a non-empty list of distinct names")
    rigs = [(name, controller_rig(rig, name)) for name in names]
    speed_values = [finite_number("speed", s) for s in speeds]
    if not speed_values or any(s <= 0 for s in speed_values):
        raise InputError(f"speeds {list(speeds)!r} must be positive set-points [rad/s]")
    lo, hi = (finite_number(f"{parameter} range", v) for v in value_range)
    if not lo < hi:
        raise InputError(f"the range of {parameter} [{lo:g}, {hi:g}] must be increasing")
    path = ParameterPath.on(rig, parameter)
    if path.is_input:
        raise InputError("the envelope's vertical axis is a parameter path, not the input "
                         "(the input is the set-point on the horizontal axis)")
    path.set(rig, speed_values[0], lo)
    path.set(rig, speed_values[0], hi)  # validate the range's ends up front
    if n_values < 3:
        raise InputError(f"n_values = {n_values} must be >= 3")
    tol = 0.005 * (hi - lo) if refine_tol is None else finite_number("refine_tol", refine_tol)
    if not tol > 0:
        raise InputError(f"refine_tol = {tol!r} must be > 0")
    options = SweepOptions(steady_state=steady_state or ENVELOPE_STEADY_STATE, refine_tol=tol)
    values = np.linspace(lo, hi, n_values)
    config = {"rig": rig.to_dict(), "controllers": names, "speeds": speed_values,
              "parameter": parameter, "range": [lo, hi], "n_values": n_values, "tol": tol,
              "options": repr(options)}
    store = ResultStore(Path(store_path) if store_path else None, config, resume=resume)
    executor = executor or SerialExecutor()
    began = time.perf_counter()
    boundaries: dict[str, list[BoundaryPoint]] = {name: [] for name in names}
    try:
        with Progress("envelope", quiet=quiet, unit="runs") as progress:
            # the down sweeps start from the stick-slip state the previous set-point's down
            # sweep began in (a slow ramp of the speed on the rig): where stick-slip coexists
            # with smooth drilling a start from rest may miss its basin
            carried: list[tuple[float, ...] | None] = [None] * len(rigs)
            for speed in speed_values:
                rows: list[tuple[str, Rig]] = [
                    (f"{name}@{speed:.12g}/", system) for name, system in rigs]
                ups = run_chained(rows, parameter, speed, values, "up", None, options,
                                  executor, store, progress)
                downs = run_chained(rows, parameter, speed, values, "down", list(carried),
                                    options, executor, store, progress)
                for k, (name, system) in enumerate(rigs):
                    points = ups[k][0] + downs[k][0]
                    transitions = ups[k][1] + downs[k][1]
                    hopf = hopf_values(system, speed, parameter, lo, hi)
                    boundaries[name].append(boundary_of(speed, points, transitions, hopf, lo,
                                                        hi, tol))
                    first = downs[k][0][0].state if downs[k][0] else None
                    if first is not None and first.regime == Regime.STICK_SLIP.value:
                        carried[k] = first.x
    finally:
        store.close()
    counters = {"runs": store.computed, "reused": store.reused,
                "elapsed": time.perf_counter() - began,
                "executor": getattr(executor, "name", "executor")}
    return Envelope(rig.name, parameter, rig.unit(parameter), (lo, hi), tuple(speed_values),
                    tuple(ControllerEnvelope(name, tuple(boundaries[name]), system)
                          for name, system in rigs), counters)


__all__ = ["BOUNDARY_KINDS", "NAMED_CONTROLLERS", "BoundaryPoint", "ControllerEnvelope",
           "Envelope", "controller_rig", "hopf_values", "stick_slip_envelope"]
