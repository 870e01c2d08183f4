"""Uncertain parameters (issue 17, item 1): a joint distribution over parameter paths.

From an identification (a :class:`~stickslip.identify.FitResult`, or the JSON of ``stickslip
identify --json``: estimates, standard errors, correlations), or from a TOML file of
distributions per parameter path with optional correlations::

    [parameters."lower.friction.T_s"]      # or a Table 1 name: [parameters.T_sl]
    distribution = "normal"                 # normal, lognormal, uniform, truncated_normal
    mean = 0.2781
    std = 0.01
    [parameters.k_theta]
    distribution = "uniform"
    low = 0.07
    high = 0.085
    [correlation]
    names = ["T_sl", "k_theta"]
    matrix = [[1.0, 0.3], [0.3, 1.0]]

Correlations couple the distributions through a Gaussian copula (exact for normal marginals).
Samples are reproducible from a seed. Units: those of each path.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from .._io import read_text_file, read_toml
from ..errors import InputError
from ..paths import ParameterPath
from ..rig import Rig

DISTRIBUTIONS: tuple[str, ...] = ("normal", "lognormal", "uniform", "truncated_normal")
_KEYS: dict[str, tuple[set[str], set[str]]] = {  # required, optional
    "normal": ({"mean", "std"}, set()),
    "lognormal": ({"mean", "std"}, set()),
    "uniform": ({"low", "high"}, set()),
    "truncated_normal": ({"mean", "std"}, {"low", "high"}),
}


@dataclass(frozen=True)
class Marginal:
    """The distribution of one parameter: ``kind`` in :data:`DISTRIBUTIONS` with its numbers
    (``mean``, ``std`` of the parameter itself for normal, lognormal and truncated normal;
    ``low``, ``high`` bounds of uniform and truncated normal)."""

    path: str
    kind: str
    mean: float = math.nan
    std: float = math.nan
    low: float = -math.inf
    high: float = math.inf

    def __post_init__(self) -> None:
        where = f"distribution of {self.path!r}"
        if self.kind not in DISTRIBUTIONS:
            raise InputError(f"{where}: unknown distribution {self.kind!r}; choose from "
                             f"{', '.join(DISTRIBUTIONS)}")
        if self.kind in ("normal", "lognormal", "truncated_normal"):
            if not math.isfinite(self.mean):
                raise InputError(f"{where}: mean = {self.mean!r} must be finite")
            if not (math.isfinite(self.std) and self.std >= 0):
                raise InputError(f"{where}: std = {self.std!r} must be finite and >= 0")
        if self.kind == "lognormal" and not self.mean > 0:
            raise InputError(f"{where}: a lognormal parameter needs a mean > 0, not "
                             f"{self.mean!r}")
        if self.kind == "uniform" and not (math.isfinite(self.low) and math.isfinite(self.high)
                                           and self.low < self.high):
            raise InputError(f"{where}: uniform bounds [{self.low!r}, {self.high!r}] must be "
                             "finite and increasing")
        if self.kind == "truncated_normal" and not self.low < self.high:
            raise InputError(f"{where}: truncation bounds [{self.low!r}, {self.high!r}] must "
                             "increase")

    @property
    def variance(self) -> float:
        """Variance of the parameter [its unit squared]."""
        return float(self._frozen().var())

    @property
    def center(self) -> float:
        """The value the linear method expands about: the distribution's mean."""
        return float(self._frozen().mean())

    def _frozen(self) -> Any:
        if self.kind == "normal":
            return stats.norm(self.mean, self.std)
        if self.kind == "uniform":
            return stats.uniform(self.low, self.high - self.low)
        if self.kind == "lognormal":
            # mean and std of the parameter itself -> those of its logarithm
            s2 = math.log1p((self.std / self.mean) ** 2)
            return stats.lognorm(math.sqrt(s2), scale=self.mean * math.exp(-0.5 * s2))
        a = (self.low - self.mean) / self.std if self.std > 0 else -math.inf
        b = (self.high - self.mean) / self.std if self.std > 0 else math.inf
        return stats.truncnorm(a, b, loc=self.mean, scale=max(self.std, 1e-300))

    def from_uniform(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Values at probabilities q (the inverse distribution function)."""
        if self.std == 0 and self.kind != "uniform":
            return np.full(q.shape, self.mean)
        return np.asarray(self._frozen().ppf(q), dtype=float)


@dataclass(frozen=True)
class UncertainParameters:
    """A joint distribution of parameter paths.

    Attributes
    ----------
    marginals : tuple of Marginal
    correlation : array (n, n)
        Correlation of the Gaussian copula (the parameters' own correlation for normal
        marginals); symmetric positive semi-definite with unit diagonal.
    source : str
    system : Rig or None
        The system the distribution belongs to: a fit's fitted system, whole (its layout and
        every number it did not estimate), which :func:`~stickslip.uncertainty.propagate`
        uses and checks a system given with it against; None for distributions of a file
        (they apply to any system with their paths).
    """

    marginals: tuple[Marginal, ...]
    correlation: NDArray[np.float64] = field(default_factory=lambda: np.eye(0))
    source: str = ""
    system: Rig | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.marginals)
        if n == 0:
            raise InputError(f"{self.source or 'uncertain parameters'}: no parameter is "
                             "uncertain")
        paths = [m.path for m in self.marginals]
        if len(set(paths)) != n:
            raise InputError(f"{self.source}: a parameter is given twice ({paths})")
        corr = np.eye(n) if self.correlation.size == 0 else np.asarray(self.correlation,
                                                                        dtype=float)
        _check_correlation(corr, n, self.source)
        object.__setattr__(self, "correlation", corr)

    @property
    def paths(self) -> list[str]:
        return [m.path for m in self.marginals]

    @property
    def means(self) -> NDArray[np.float64]:
        return np.array([m.center for m in self.marginals])

    @property
    def covariance(self) -> NDArray[np.float64]:
        """Covariance of the parameters (exact for normal marginals; the copula's
        correlation times the marginal standard deviations otherwise)."""
        std = np.sqrt([m.variance for m in self.marginals])
        return np.asarray(self.correlation * np.outer(std, std), dtype=float)

    def system_for(self, system: Any = None, what: str = "the system given") -> Rig:
        """The system to propagate through: :attr:`system` (a fit's) when ``system`` is None,
        else ``system`` as a rig, which must then be that same system in every number the
        fit did not estimate (the estimated ones are the distribution's).

        Raises
        ------
        InputError
            With no system at all, or a ``system`` that differs from the fitted one (naming
            the first numbers that differ and ``what`` was given).
        """
        from ..system import as_rig, table_name

        if system is None:
            if self.system is None:
                raise InputError(f"{self.source or 'the distributions'}: no system to "
                                 "propagate them through; give one")
            return self.system
        rig = as_rig(system, "system")
        if self.system is None:
            return rig
        self.check_paths(rig)
        here = _with_centres(rig, self)
        differences = here.differences(_with_centres(self.system, self))
        if differences:
            shown = [_named(rig, d, table_name) for d in differences[:2]]
            more = f" and {len(differences) - 2} more" if len(differences) > 2 else ""
            raise InputError(f"{what} is not the system fitted in {self.source}: "
                             f"{'; '.join(shown)}{more} (here vs there); give the fitted "
                             "system (identify's --out) or none, to use the fit's")
        return rig

    def check_paths(self, system: Any) -> None:
        """Every path must be a parameter of ``system`` (not the input).

        Raises
        ------
        InputError
            Naming the path and the nearest valid ones.
        """
        for path in self.paths:
            parsed = ParameterPath.on(system, path)
            if parsed.is_input:
                raise InputError(f"{path!r} is the input, not a parameter of the system")

    def sample(self, n: int, seed: int | None = 0) -> NDArray[np.float64]:
        """``n`` joint samples (rows; columns in :attr:`paths` order), reproducible from
        ``seed``: correlated standard normals through the copula, then each marginal's
        inverse distribution function."""
        if n < 1:
            raise InputError(f"samples = {n} must be >= 1")
        rng = np.random.default_rng(seed)
        k = len(self.marginals)
        # a square root of the correlation that tolerates semi-definite matrices
        vals, vecs = np.linalg.eigh(self.correlation)
        root = vecs * np.sqrt(np.clip(vals, 0.0, None))
        normal = rng.standard_normal((n, k)) @ root.T
        q = stats.norm.cdf(normal)
        return np.column_stack([m.from_uniform(q[:, j])
                                for j, m in enumerate(self.marginals)])

    @classmethod
    def from_fit(cls, fit: Any) -> UncertainParameters:
        """From a :class:`~stickslip.identify.FitResult`, a speed-driven identification
        (:class:`~stickslip.identify.speed_driven.SpeedDrivenFit`) or their JSON (a dict, or a
        path to the file ``stickslip identify --json`` wrote): normal marginals at the
        estimates with the standard errors, and the fit's correlation.

        Raises
        ------
        InputError
            For a fit without standard errors or correlations, or non-finite ones.
        """
        source = "the fit"
        fitted: Rig | None = None
        if isinstance(fit, (str, Path)):
            source = str(fit)
            try:
                fit = json.loads(read_text_file(Path(fit), "fit JSON"))
            except json.JSONDecodeError as exc:
                raise InputError(f"{source}: not a JSON file ({exc.msg} at line "
                                 f"{exc.lineno})") from None
        if isinstance(fit, Mapping):
            data = fit
        elif hasattr(fit, "free"):  # a FitResult
            data = {"estimates": fit.estimates, "standard_errors": fit.standard_errors,
                    "correlation": {"names": list(fit.free), "matrix": fit.correlation}}
            fitted = fit.rig
        elif hasattr(fit, "to_dict"):  # a SpeedDrivenFit, or any result with the three keys
            data = fit.to_dict()
            fitted = getattr(fit, "rig", None)
        else:
            raise InputError(f"a fit is a FitResult, its JSON (a dict) or the path of that "
                             f"file, not {type(fit).__name__}")
        for key in ("estimates", "standard_errors", "correlation"):
            if key not in data or data[key] is None:
                raise InputError(f"{source}: a fit without {key} (no covariance) cannot "
                                 "give uncertain parameters")
        corr = data["correlation"]
        names = list(corr.get("names", [])) if isinstance(corr, Mapping) else []
        matrix = np.asarray(corr.get("matrix") if isinstance(corr, Mapping) else corr,
                            dtype=float)
        names = names or list(data["estimates"])
        marginals = []
        for name in names:
            try:
                mean = float(data["estimates"][name])
                std = float(data["standard_errors"][name])
            except (KeyError, TypeError, ValueError):
                raise InputError(f"{source}: no estimate or standard error for {name!r}") \
                    from None
            if not (math.isfinite(mean) and math.isfinite(std) and std >= 0):
                raise InputError(f"{source}: {name} = {mean!r} +/- {std!r} is not a finite "
                                 "estimate with a standard error >= 0")
            marginals.append(Marginal(name, "normal", mean=mean, std=std))
        if fitted is None:
            fitted = _fitted_system(data, source)
        result = cls(tuple(marginals), matrix, source, system=fitted)
        if fitted is not None:
            result.check_paths(fitted)
        return result

    @classmethod
    def from_toml(cls, path: str | Path) -> UncertainParameters:
        """From a TOML file of distributions (module docstring).

        Raises
        ------
        InputError
            For an unreadable file, an unknown distribution or key, a negative standard
            deviation, bad bounds, or a correlation that is not a valid correlation matrix.
        """
        source = str(path)
        data = read_toml(Path(path), "distributions file")
        unknown = sorted(set(data) - {"parameters", "correlation"})
        if unknown:
            raise InputError(f"{source}: unknown table(s) {', '.join(unknown)}; expected "
                             "[parameters.PATH] and [correlation]")
        params = data.get("parameters")
        if not isinstance(params, Mapping) or not params:
            raise InputError(f"{source}: no [parameters.PATH] table")
        marginals = []
        for name, spec in params.items():
            if not isinstance(spec, Mapping):
                raise InputError(f"{source}: parameters.{name} must be a table")
            kind = spec.get("distribution", "normal")
            required, optional = _KEYS.get(kind, (set(), set()))
            extra = sorted(set(spec) - required - optional - {"distribution"})
            missing = sorted(required - set(spec))
            if kind in _KEYS and (extra or missing):
                raise InputError(f"{source}: parameters.{name}: "
                                 + (f"unknown key(s) {', '.join(extra)}" if extra else
                                    f"missing key(s) {', '.join(missing)}")
                                 + f" for a {kind} distribution")
            numbers: dict[str, float] = {}
            for key in required | optional:
                if key in spec:
                    value = spec[key]
                    if isinstance(value, bool) or not isinstance(value, (int, float)):
                        raise InputError(f"{source}: parameters.{name}.{key} must be a number")
                    numbers[key] = float(value)
            marginals.append(Marginal(str(name), str(kind), **numbers))
        corr = np.eye(0)
        names = [m.path for m in marginals]
        if "correlation" in data:
            table = data["correlation"]
            if not isinstance(table, Mapping) or "matrix" not in table:
                raise InputError(f"{source}: [correlation] needs names and matrix")
            order = list(table.get("names", names))
            if sorted(order) != sorted(names):
                raise InputError(f"{source}: [correlation] names {order} must be the "
                                 f"parameters {names}")
            given = np.asarray(table["matrix"], dtype=float)
            _check_correlation(given, len(order), source)
            index = [order.index(n) for n in names]
            corr = given[np.ix_(index, index)]
        return cls(tuple(marginals), corr, source)


def _fitted_system(data: Mapping[str, Any], source: str) -> Rig | None:
    """The fitted system a fit's JSON records, whole: ``system`` says whether ``parameters``
    is a Table 1 set or ``rig`` the rig table (``stickslip identify --json``); older files are
    read by their content. None for a file that records no system.

    Raises
    ------
    InputError
        For a recorded system that is malformed.
    """
    from ..params import Parameters
    from ..system import as_rig

    kind = data.get("system")
    table, rig = data.get("parameters"), data.get("rig")
    if kind is not None and kind not in ("parameters", "rig"):
        raise InputError(f"{source}: system = {kind!r} must be 'parameters' or 'rig'")
    if kind is None:  # a file of an older stickslip: by content
        if isinstance(table, Mapping) and "J_u" in table:
            kind = "parameters"
        elif isinstance(rig, Mapping) and "inertia" in rig:
            kind = "rig"
        elif isinstance(table, Mapping) and "inertia" in table:
            kind, rig = "rig", table
        else:
            return None
    if kind == "parameters":
        if not isinstance(table, Mapping):
            raise InputError(f"{source}: the fitted parameters are missing")
        return as_rig(Parameters.from_dict(table, source=f"{source}: parameters"))
    if not isinstance(rig, Mapping):
        raise InputError(f"{source}: the fitted rig is missing")
    return Rig.from_dict(rig, source=f"{source}: rig")


def _with_centres(system: Rig, uncertain: UncertainParameters) -> Rig:
    """``system`` with every uncertain path at its distribution's centre."""
    for marginal in uncertain.marginals:
        system, _ = ParameterPath.on(system, marginal.path).set(system, None, marginal.center)
    return system


def _named(rig: Rig, difference: str, table_name: Any) -> str:
    """A difference of :meth:`Rig.differences` with its path under the Table 1 name where
    ``rig`` is named by Table 1 (``lower.J`` -> ``J_l``)."""
    path, sep, rest = difference.partition(" = ")
    return f"{table_name(rig, path)} = {rest}" if sep else difference


def _check_correlation(corr: NDArray[np.float64], n: int, source: str) -> None:
    where = f"{source}: the correlation matrix" if source else "the correlation matrix"
    if corr.shape != (n, n) or not np.all(np.isfinite(corr)):
        raise InputError(f"{where} must be a finite {n} x {n} matrix, not shape {corr.shape}")
    if not np.allclose(corr, corr.T, atol=1e-12):
        raise InputError(f"{where} is not symmetric")
    if not np.allclose(np.diag(corr), 1.0, atol=1e-9):
        raise InputError(f"{where} must have ones on its diagonal")
    if np.any(np.abs(corr) > 1.0 + 1e-12):
        raise InputError(f"{where} has entries beyond [-1, 1]")
    eig = np.linalg.eigvalsh(corr)
    if eig.min() < -1e-10:
        raise InputError(f"{where} is not positive semi-definite (eigenvalue "
                         f"{eig.min():.3g})")


__all__ = ["DISTRIBUTIONS", "Marginal", "UncertainParameters"]
