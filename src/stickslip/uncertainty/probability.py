"""Probability of stick-slip (issue 17, item 4): over an input range, or a map in the input
and one more parameter path.

A diagram says where a stable stick-slip cycle exists and where a stable equilibrium (the
equilibrium set of a stuck lower disc, or an isolated equilibrium) does: on input intervals
whose ends are special points (the onset and end of stick-slip at discontinuous folds or
grazings, the Hopf points where the equilibria lose stability) or the ends of the range.
:func:`stability_intervals` reads those intervals off the nominal diagram, each end tied to
its special point's label. A sample's special points (:mod:`.montecarlo`) then move the ends,
the structure staying that of the nominal diagram (which is what following each point
continuously from the nominal one assumes), and the probability at an input value is the
fraction of samples in which it lies inside. Samples in which an end's point failed are left
out (and counted).

With first-order propagation only, the points' joint normal distribution (values, and the
covariance S Sigma S^T) is sampled instead of the model: cheap, and exact to first order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..vocabulary import PointKind

#: the regimes whose probability is reported
REGIMES: tuple[str, ...] = ("stick_slip", "equilibrium")
#: where an interval of stable cycles may end, by preference (a cycle's own points first)
_CYCLE_ENDS = ((PointKind.DISCONTINUOUS_FOLD, PointKind.GRAZING, PointKind.FOLD_CYCLE,
                PointKind.PERIOD_DOUBLING), (PointKind.HOPF,))
#: where an interval of stable equilibria may end
_EQUILIBRIUM_ENDS = ((PointKind.HOPF, PointKind.FOLD), (PointKind.STICKING_THRESHOLD,))


@dataclass(frozen=True)
class End:
    """An end of an interval: the special point ``label`` (its value moves with the sample)
    or, with ``label`` empty, the fixed ``value`` (an end of the range, or an end of the
    diagram's branch that is no special point)."""

    label: str
    value: float

    def at(self, values: dict[str, float]) -> float:
        return float(values.get(self.label, math.nan)) if self.label else self.value

    def to_dict(self) -> dict[str, Any]:
        return {"label": self.label or None, "value": self.value}


def _tie(u: float, neighbour: float, points: list[Any], preferences: Any,
         u_range: tuple[float, float]) -> End:
    """The end of a run of samples at u (its next sample outside the run at ``neighbour``):
    the nearest special point of the preferred kinds within the spacing, else a fixed end."""
    spacing = max(abs(neighbour - u), 1e-9 * (u_range[1] - u_range[0]))
    for kinds in preferences:
        near = [sp for sp in points if sp.kind in kinds and sp.label
                and abs(sp.value - 0.5 * (u + neighbour)) <= 1.5 * spacing]
        if near:
            sp = min(near, key=lambda p: abs(p.value - u))
            return End(sp.label, float(sp.value))
    return End("", float(u))


def _runs(u: NDArray[np.float64], mask: NDArray[np.bool_], points: list[Any],
          preferences: Any, u_range: tuple[float, float]) -> list[tuple[End, End]]:
    """The intervals of u over the runs of ``mask`` along a branch (in branch order), each
    end tied to a special point where one lies between the run's last sample and the next."""
    out = []
    i, n = 0, len(u)
    while i < n:
        if not mask[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and mask[j + 1]:
            j += 1
        run = u[i:j + 1]
        k_lo, k_hi = i + int(np.argmin(run)), i + int(np.argmax(run))
        ends = []
        for k in (k_lo, k_hi):
            # the sample just outside the run on the side of this extreme of u (a branch
            # that turns inside the run: its neighbour along the branch)
            if k == i:
                outside = i - 1 if i > 0 else -1
            elif k == j:
                outside = j + 1 if j + 1 < n else -1
            else:
                outside = k + 1
            if outside < 0:  # the run reaches the branch's end: a range end or a fixed end
                ends.append(End("", float(u[k])))
            else:
                ends.append(_tie(float(u[k]), float(u[outside]), points, preferences,
                                 u_range))
        out.append((ends[0], ends[1]))
        i = j + 1
    return out


def stability_intervals(diagram: Any) -> dict[str, list[tuple[End, End]]]:
    """Where the nominal diagram has a stable stick-slip cycle (``"stick_slip"``) and a
    stable equilibrium (``"equilibrium"``): lists of (lower, upper) :class:`End`."""
    points = list(diagram.special_points)
    u_range = (float(diagram.u_min), float(diagram.u_max))
    eq = diagram.equilibria
    intervals = {"equilibrium": _runs(np.asarray(eq.values, dtype=float),
                                      np.asarray(eq.stable, dtype=bool), points,
                                      _EQUILIBRIUM_ENDS, u_range),
                 "stick_slip": []}
    for branch in diagram.cycles:
        u = np.array([o.value for o in branch.orbits], dtype=float)
        mask = np.array([bool(o.stable) and bool(o.sticks) for o in branch.orbits])
        intervals["stick_slip"] += _runs(u, mask, points, _CYCLE_ENDS, u_range)
    return intervals


@dataclass(frozen=True)
class ProbabilityLine:
    """The probability of each regime along the input at one value of the map's y (or
    alone).

    Attributes
    ----------
    input : ndarray
        The input values (the diagram's unit).
    fractions : dict
        Regime -> fraction of the used samples, per input value.
    used, failed : int
        Samples used, and left out because a point their intervals need failed.
    intervals : dict
        The nominal intervals (:func:`stability_intervals`).
    """

    input: NDArray[np.float64]
    fractions: dict[str, NDArray[np.float64]]
    used: int
    failed: int
    intervals: dict[str, list[tuple[End, End]]]

    def to_dict(self) -> dict[str, Any]:
        return {"input": self.input.tolist(),
                **{k: v.tolist() for k, v in self.fractions.items()},
                "samples_used": self.used, "samples_failed": self.failed,
                "intervals": {k: [[a.to_dict(), b.to_dict()] for a, b in v]
                              for k, v in self.intervals.items()}}


def probability_line(intervals: dict[str, list[tuple[End, End]]], labels: Any,
                     values: NDArray[np.float64], grid: Any) -> ProbabilityLine:
    """The fraction of samples (rows of ``values``, columns ``labels``) whose intervals hold
    each input value of ``grid``."""
    grid = np.asarray(grid, dtype=float)
    labels = list(labels)
    needed = {end.label for ivs in intervals.values() for iv in ivs for end in iv if end.label}
    columns = [labels.index(lab) for lab in needed if lab in labels]
    missing = [lab for lab in needed if lab not in labels]
    ok = np.all(np.isfinite(values[:, columns]), axis=1) if columns else \
        np.ones(values.shape[0], dtype=bool)
    if missing:  # an end without a followed point: no sample can place it
        ok[:] = False
    counts = {k: np.zeros(grid.size) for k in REGIMES}
    for row in values[ok]:
        at = dict(zip(labels, row.tolist(), strict=True))
        for regime in REGIMES:
            inside = np.zeros(grid.size, dtype=bool)
            for lo, hi in intervals.get(regime, []):
                inside |= (grid >= lo.at(at)) & (grid <= hi.at(at))
            counts[regime] += inside
    used = int(ok.sum())
    fractions = {k: (c / used if used else np.full(grid.size, math.nan))
                 for k, c in counts.items()}
    return ProbabilityLine(grid, fractions, used, int(values.shape[0] - used), intervals)


def linear_samples(values: NDArray[np.float64], covariance: NDArray[np.float64], n: int,
                   seed: int | None) -> NDArray[np.float64]:
    """``n`` draws of the special points from their first-order joint normal distribution
    (``values``, ``covariance``; rows of NaN where a point's sensitivities are NaN)."""
    rng = np.random.default_rng(seed)
    k = values.size
    good = np.isfinite(values) & np.all(np.isfinite(covariance), axis=1)
    out = np.full((n, k), math.nan)
    if good.any():
        cov = covariance[np.ix_(good, good)]
        vals, vecs = np.linalg.eigh(0.5 * (cov + cov.T))
        root = vecs * np.sqrt(np.clip(vals, 0.0, None))
        out[:, good] = values[good] + rng.standard_normal((n, int(good.sum()))) @ root.T
    return out


__all__ = ["REGIMES", "End", "ProbabilityLine", "linear_samples", "probability_line",
           "stability_intervals"]
