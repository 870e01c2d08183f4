"""The regions of a map: the parts of the plane between its curves, and what lives there.

The rectangle is rasterised (``resolution`` cells per axis); cells crossed by a curve are
boundary cells and the connected components of the others are the regions. Each region is
named from the attractors found at its representative point (the cell farthest from its
boundary):

- the rest set (the input within the static capacity: every inertia can stay stuck),
- each isolated equilibrium, stable if all its eigenvalues lie in the left half plane,
- the steady states reached by simulation from rest and from the fastest equilibrium with
  the monitored inertia (the bit, the lower disc) suddenly stopped, a large disturbance
  that falls into stick-slip wherever stick-slip is stable; where a run does not settle in
  time (a cycle with a multiplier near 1 is approached slowly), the cycle is found by
  shooting from the simulation and its Floquet multipliers decide,

and the names are those of :data:`REGION_NAMES`. The curves decide where regions change;
one simulation pair per region (not per cell) decides what each region is.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from ..analysis.chain import Chain
from ..analysis.equilibria import equilibria
from ..analysis.periodic import periodic_orbit_from_simulation
from ..errors import ConvergenceError, InputError, IntegrationError
from ..sweep.steady_state import SteadyStateOptions, settle
from ..vocabulary import Regime
from .curves import BoundaryCurve
from .plane import ParameterPlane

#: region names: what is stable there
REGION_NAMES: tuple[str, ...] = ("permanent_stick", "stable_equilibrium", "stick_slip",
                                 "coexistence", "rest_or_equilibrium",
                                 "vibration_without_stick", "no_stable_state")

#: attractor names (the elements of a region's ``attractors``)
ATTRACTORS = ("rest", "equilibrium", "stick_slip", "cycle")

_FROM_REGIME = {Regime.STICKING.value: "rest", Regime.EQUILIBRIUM.value: "equilibrium",
                Regime.STICK_SLIP.value: "stick_slip", Regime.CYCLE.value: "cycle"}


def region_name(attractors: Iterable[str]) -> str:
    """The name (:data:`REGION_NAMES`) of a set of attractors: a stable rest state (the set
    or an equilibrium) with a stable vibration is ``coexistence``; the rest set with a stable
    turning equilibrium (below the sticking threshold of a chain whose equilibria fold back)
    is ``rest_or_equilibrium``."""
    found = set(attractors)
    at_rest = found & {"rest", "equilibrium"}
    vibrating = found & {"stick_slip", "cycle"}
    if at_rest and vibrating:
        return "coexistence"
    if "stick_slip" in found:
        return "stick_slip"
    if "cycle" in found:
        return "vibration_without_stick"
    if {"rest", "equilibrium"} <= found:
        return "rest_or_equilibrium"
    if "equilibrium" in found:
        return "stable_equilibrium"
    if "rest" in found:
        return "permanent_stick"
    return "no_stable_state"


def attractors_from_regimes(regimes: Iterable[str]) -> set[str]:
    """The attractors a set of simulated regimes shows (unsettled runs show none)."""
    return {_FROM_REGIME[r] for r in regimes if r in _FROM_REGIME}


def attractors_at(plane: ParameterPlane, x: float, y: float,
                  options: SteadyStateOptions = SteadyStateOptions(t_max=1500.0)
                  ) -> tuple[set[str], list[str]]:
    """The attractors at (x, y) (see the module docstring) and notes on runs that did not
    settle."""
    system, u = plane.at(x, y)
    chain = Chain.of(system)
    found: set[str] = set()
    notes: list[str] = []
    if not chain.kinematic and chain.rest_twists(u) is not None:
        found.add("rest")
    points = equilibria(system, u).points
    if any(e.stable for e in points):
        found.add("equilibrium")
    starts: list[Any] = [None]
    if points:
        fastest = max(points, key=lambda e: abs(e.omega))
        braked = np.array(fastest.state, dtype=float)
        braked[chain.omega_index(chain.monitored)] = 0.0
        starts.append(braked)
    unsettled = False
    for x0 in starts:
        try:
            state = settle(system, u, x0, options=options)
        except (IntegrationError, ConvergenceError) as exc:
            notes.append(f"simulation at ({x:.6g}, {y:.6g}) failed: {exc}")
            continue
        unsettled |= not state.converged
        found |= attractors_from_regimes([state.regime])
    if unsettled:
        # a cycle whose multiplier is close to 1 (near a Hopf point or a grazing) is reached
        # too slowly for the simulation's verdict: shooting from the simulated state finds
        # it, and its multipliers tell whether it is stable
        try:
            orbit = periodic_orbit_from_simulation(system, u)
        except (IntegrationError, ConvergenceError, InputError) as exc:
            notes.append(f"no steady state within {options.t_max:g} s at ({x:.6g}, {y:.6g}), "
                         f"and no cycle by shooting: {exc}")
        else:
            if orbit.stable:
                found.add("stick_slip" if orbit.sticks else "cycle")
            notes.append(f"at ({x:.6g}, {y:.6g}) the simulation did not settle within "
                         f"{options.t_max:g} s; shooting found a "
                         f"{'stable' if orbit.stable else 'unstable'} cycle "
                         f"{'with' if orbit.sticks else 'without'} stick")
    return found, notes


@dataclass(frozen=True, eq=False)
class RegionRaster:
    """The rasterised plane: ``labels[j, i]`` is the region index of the cell in row j (y)
    and column i (x), -1 on a curve or in a region too small to name."""

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    labels: NDArray[np.int_]
    regions: tuple[dict[str, Any], ...]
    notes: tuple[str, ...] = field(default=())

    def name_at(self, x: float, y: float) -> str | None:
        """The region name at (x, y), None on a curve."""
        i = int(np.argmin(np.abs(self.x - x)))  # the cell whose centre is nearest
        j = int(np.argmin(np.abs(self.y - y)))
        index = int(self.labels[j, i])
        return None if index < 0 else str(self.regions[index]["name"])

    def to_dict(self) -> dict[str, Any]:
        return {"x": self.x.tolist(), "y": self.y.tolist(), "labels": self.labels.tolist()}


def boundary_mask(plane: ParameterPlane, curves: Iterable[BoundaryCurve], nx: int, ny: int
                  ) -> NDArray[np.bool_]:
    """Cells (rows y, columns x) of an nx-by-ny raster of the rectangle that a curve
    crosses (each segment sampled at a quarter of a cell)."""
    mask = np.zeros((ny, nx), dtype=bool)
    step = 0.25 / max(nx, ny)
    for curve in curves:
        s = np.array([plane.scaled(px, py) for px, py in zip(curve.x, curve.y, strict=True)])
        if s.size == 0:
            continue
        if len(s) == 1:
            samples = s
        else:
            pieces = []
            for a, b in zip(s[:-1], s[1:], strict=True):
                n = int(np.ceil(np.hypot(*(b - a)) / step)) + 1
                pieces.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
            samples = np.vstack(pieces)
        inside = np.all((samples >= 0) & (samples <= 1), axis=1)
        cols = np.minimum((samples[inside, 0] * nx).astype(int), nx - 1)
        rows = np.minimum((samples[inside, 1] * ny).astype(int), ny - 1)
        mask[rows, cols] = True
    return mask


def find_regions(plane: ParameterPlane, curves: list[BoundaryCurve], *, resolution: int = 240,
                 min_cells: int = 6, options: SteadyStateOptions = SteadyStateOptions(
                     t_max=1500.0),
                 on_region: Callable[[], None] = lambda: None) -> RegionRaster:
    """The regions between the curves, named (see the module docstring).

    Raises
    ------
    InputError
        For a resolution below 8.
    """
    if resolution < 8:
        raise InputError(f"the region raster needs at least 8 cells per axis, not {resolution}")
    n = int(resolution)
    (x0, x1), (y0, y1) = plane.x_range, plane.y_range
    xs = x0 + (np.arange(n) + 0.5) / n * (x1 - x0)
    ys = y0 + (np.arange(n) + 0.5) / n * (y1 - y0)
    walls = boundary_mask(plane, curves, n, n)
    components, count = ndimage.label(~walls)
    labels = np.full((n, n), -1, dtype=int)
    regions: list[dict[str, Any]] = []
    notes: list[str] = []
    for index in range(1, count + 1):
        cells = components == index
        size = int(cells.sum())
        if size < min_cells:
            continue
        depth = ndimage.distance_transform_edt(np.pad(cells, 1))[1:-1, 1:-1]
        j, i = np.unravel_index(int(np.argmax(depth)), depth.shape)
        found, why = attractors_at(plane, float(xs[i]), float(ys[j]), options)
        notes += why
        labels[cells] = len(regions)
        regions.append({"index": len(regions), "name": region_name(found),
                        "attractors": sorted(found), "x": float(xs[i]), "y": float(ys[j]),
                        "area_fraction": size / (n * n)})
        on_region()
    return RegionRaster(xs, ys, labels, tuple(regions), tuple(notes))
