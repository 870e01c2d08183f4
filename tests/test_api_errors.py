"""The public API under wrong arguments (issue 32): every public function, option and input
type of the export list (``stickslip/__init__.pyi``), with one argument replaced by a value of
the wrong type or an unusable value, raises one of the package's typed errors
(:class:`~stickslip.errors.StickslipError`; a wrong type is a ``WrongTypeError``, also a
``TypeError``) or works; it never raises a bare ``TypeError``/``ValueError``/``KeyError``
from deep inside, and it never accepts NaN, an infinity or an integer too large for a float
where a number belongs (that would be a silently wrong result).

The calls are built from the signatures (``inspect.signature``) of the names in the export
list: each has one valid, cheap call here (:data:`CALLS`), and Hypothesis replaces one of its
arguments at a time by a value of :data:`JUNK`. A call that is still working after
:data:`PATIENCE` seconds accepted its argument (the promise there is the bounds of the CLI,
tested elsewhere). The number of examples follows the Hypothesis profile of
``tests/test_fuzz.py`` (``HYPOTHESIS_PROFILE=campaign`` for the long campaign).
"""

from __future__ import annotations

import enum
import inspect
import math
import signal
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st

import stickslip as ss
from stickslip.errors import StickslipError

#: seconds after which a call that has not refused its argument counts as having accepted it
PATIENCE = 4.0


class _StillWorking(BaseException):
    """Raised by the alarm in a call that accepted its argument and is computing."""


def _alarm(signum: int, frame: Any) -> None:
    raise _StillWorking


JUNK: tuple[Any, ...] = (
    None, "abc", "", b"1", True, False, [], ["a"], [[1.0]], {}, {"a": 1}, object(), 1j,
    math.nan, math.inf, -math.inf, -1, 0, -1e308, 1e308, 5e-324, 10**400, (math.nan,),
    ("a",), (1.0, math.nan), (None,), np.array([math.nan]), np.float64("nan"), -0.5, 2,
)
#: junk that must never be accepted where a number (or a tuple of numbers) belongs
NOT_A_NUMBER = ("abc", "", b"1", object(), 1j, {}, {"a": 1}, ["a"], ("a",), (None,))
NOT_FINITE = (math.nan, math.inf, -math.inf, 10**400, (math.nan,), (1.0, math.nan))
#: arguments whose default None stands for an infinite bound (simulate's h_max is
#: SolverOptions.h_max, math.inf): infinity is a value they take
UNBOUNDED = {("simulate", "h_max")}


def _recording() -> Any:
    """A short synthetic recording of the reference set-up (two voltage levels, 50 Hz)."""
    return ss.synthetic_recording(ss.Parameters.nominal(), ss.Staircase((0.5, 1.5), 2.0), 4.0,
                                  sample_rate=50.0)


def _files() -> tuple[str, str]:
    """A recording file and a registry of conditions, for the calls that read files."""
    import tempfile
    from pathlib import Path

    folder = Path(tempfile.mkdtemp(prefix="stickslip-api-"))
    _recording().to_csv(folder / "r.csv")
    (folder / "p.toml").write_text(ss.Parameters.nominal().to_toml_string())
    (folder / "c.toml").write_text('[conditions.nominal]\nparams = "p.toml"\n')
    return str(folder / "r.csv"), str(folder / "c.toml")


def _calls() -> dict[str, tuple[Callable[..., Any], tuple[Any, ...], dict[str, Any]]]:
    """One valid call of every public callable under test: ``name -> (callable, args,
    kwargs)``; cheap (well under a second each, kernels compiled)."""
    from stickslip.identify.fit import identify
    from stickslip.measurement import Recording
    from stickslip.sweep.chained import sweep
    from stickslip.uncertainty import UncertainParameters

    p = ss.Parameters.nominal()
    rec = _recording()
    recording_file, registry = _files()
    law = dict(T_s=0.28, T_c=0.05, omega_s=1.4, delta=2.0, b=0.01)
    return {
        "Parameters": (ss.Parameters, (), p.to_dict()),
        "Parameters.from_dict": (ss.Parameters.from_dict, (p.to_dict(),), {}),
        "Parameters.replace": (p.replace, (), {"J_u": 0.5}),
        "StribeckFriction": (ss.StribeckFriction, (), law),
        "ExtendedStribeckFriction": (ss.ExtendedStribeckFriction, (), law),
        "BreakawayStribeckFriction": (ss.BreakawayStribeckFriction, (), {**law,
                                                                         "breakaway": 0.02}),
        "CoulombFriction": (ss.CoulombFriction, (0.3, 0.2), {}),
        "AsymmetricCoulombViscousFriction": (ss.AsymmetricCoulombViscousFriction,
                                             (0.38, -0.005, 2.4, -0.008), {}),
        "BitRockFriction": (ss.BitRockFriction, (0.5, 0.3, 1.0, 0.1), {}),
        "TabulatedFriction": (ss.TabulatedFriction, ((0.0, 1.0, 2.0), (0.3, 0.2, 0.25)), {}),
        "Inertia": (ss.Inertia, ("top", 1.0), {}),
        "Spring": (ss.Spring, (1.0,), {}),
        "Drive": (ss.Drive, ("voltage",), {"k_m": 1.0}),
        "Rig.from_dict": (ss.Rig.from_dict, (ss.Rig.builtin("paper").to_dict(),), {}),
        "DrillString.from_dict": (ss.DrillString.from_dict,
                                  (ss.Rig.builtin("well-a").string.to_dict(),), {}),
        "natural_modes": (ss.natural_modes, (ss.Rig.builtin("oilwell-4dof"),), {"count": 2}),
        "ParameterPath.on": (ss.ParameterPath.on, (p, "k_theta"), {}),
        "SolverOptions": (ss.SolverOptions, (), {}),
        "ShootingOptions": (ss.ShootingOptions, (), {}),
        "ContinuationOptions": (ss.ContinuationOptions, (), {}),
        "DiagramOptions": (ss.DiagramOptions, (), {}),
        "SteadyStateOptions": (ss.SteadyStateOptions, (), {}),
        "SweepOptions": (ss.SweepOptions, (), {}),
        "FitOptions": (ss.FitOptions, (), {}),
        "RecordOptions": (ss.RecordOptions, (), {}),
        "MapOptions": (ss.MapOptions, (), {}),
        "ReproduceSettings": (ss.ReproduceSettings, (), {}),
        "RandomSteps": (ss.RandomSteps, (0.0, 2.0, 1.0, 2.0), {}),
        "Staircase": (ss.Staircase, ((0.5, 1.0), 2.0), {}),
        "Chirp": (ss.Chirp, (0.1, 1.0, 10.0, 0.0, 2.0), {}),
        "Multisine": (ss.Multisine, ((0.1, 0.3), 0.0, 2.0), {}),
        "Recording": (Recording, (rec.t,), {"u": rec.u, "theta_u": rec.theta_u,
                                            "theta_l": rec.theta_l}),
        "Recording.window": (rec.window, (1.0, 4.0), {}),
        "Recording.segments_by_input": (rec.segments_by_input, (0.1,), {}),
        "load_recording": (ss.load_recording, (recording_file,), {}),
        "load_conditions": (ss.load_conditions, (registry,), {}),
        "simulate": (ss.simulate, (p, 1.0, 1.0), {}),
        "equilibria": (ss.equilibria, (p, 1.0), {}),
        "equilibrium_branch": (ss.equilibrium_branch, (p, 0.0, 1.0), {"n_points": 20}),
        "settle": (ss.settle, (p, 0.1), {}),
        "bifurcation_diagram": (ss.bifurcation_diagram, (p, 0.0, 0.3), {"quiet": True}),
        "sweep": (sweep, (p, (0.1, 0.2)), {"quiet": True}),
        "analyze_record": (ss.analyze_record, (rec.t, np.sin(rec.t)), {}),
        "synthetic_recording": (ss.synthetic_recording, (p, ss.Staircase((0.5,), 1.0), 1.0),
                                {"sample_rate": 50.0}),
        "identify": (identify, (rec,), {"free": ["T_sl"], "initial": p,
                                        "options": ss.FitOptions(max_evaluations=10)}),
        "floquet_multipliers": (ss.floquet_multipliers, (np.eye(3),), {}),
        "UncertainParameters.from_fit": (UncertainParameters.from_fit, (
            {"estimates": {"T_sl": 0.28}, "standard_errors": {"T_sl": 0.01},
             "correlation": {"names": ["T_sl"], "matrix": [[1.0]]}},), {}),
    }


CALLS = _calls()

CAMPAIGN = sorted(CALLS)


def _expects(annotation: Any) -> str:
    """What kind of value an annotation (a string, by ``from __future__ import
    annotations``) asks for: ``"number"`` (float, int or tuples of them), ``"array"``
    (arrays, array-likes) or ``"other"``."""
    text = str(annotation)
    if any(word in text for word in ("str", "Any", "Path", "Callable", "Mapping", "dict",
                                     "Iterable", "Parameters", "Rig", "System", "Law",
                                     "Options", "Recording", "Controller")):
        return "other"
    if "NDArray" in text or "ArrayLike" in text:
        return "array"
    if "float" in text or "int" in text:
        return "number"
    return "other"


def _arguments(name: str) -> list[inspect.Parameter]:
    """The arguments of a call that Hypothesis replaces (flags and executors aside)."""
    func = CALLS[name][0]
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    return [a for a in sig.parameters.values()
            if a.kind not in (a.VAR_POSITIONAL, a.VAR_KEYWORD)
            and a.name not in ("quiet", "executor", "self", "raise_on_failure")
            and "bool" not in str(a.annotation)]


def _call(name: str, argument: str, value: Any) -> tuple[str, Any]:
    """``name`` called with ``argument`` replaced by ``value``: ``("refused", error)``,
    ``("accepted", result)`` or ``("working", None)`` (still computing after
    :data:`PATIENCE`); any other exception propagates."""
    func, args, kwargs = CALLS[name]
    bound = inspect.signature(func).bind_partial(*args, **kwargs)
    bound.arguments[argument] = value
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, PATIENCE, 1.0)  # repeating, in case one is lost
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return "accepted", func(*bound.args, **bound.kwargs)
    except StickslipError as exc:
        return "refused", exc
    except _StillWorking:
        return "working", None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="module", autouse=True)
def compiled_kernels():
    """The kernels compiled (and cached) before any call runs under the alarm."""
    ss.simulate(ss.Parameters.nominal(), 1.0, 1.0)


def _same(a: Any, b: Any) -> bool:
    try:
        return bool(a is b or (type(a) is type(b) and a == b))
    except (ValueError, TypeError):
        return False


@given(data=st.data())
def test_a_wrong_argument_is_a_typed_error(data):
    name = data.draw(st.sampled_from(CAMPAIGN), label="callable")
    arguments = _arguments(name)
    if not arguments:
        return
    argument = data.draw(st.sampled_from(arguments), label="argument")
    value = data.draw(st.sampled_from(JUNK), label="value")
    try:
        outcome, _ = _call(name, argument.name, value)
    except Exception as exc:  # the promise broken: an untyped error
        pytest.fail(f"{name}({argument.name}={value!r}) raised {type(exc).__name__}: {exc}")
    event(outcome)
    expects = _expects(argument.annotation)
    default = argument.default
    if (isinstance(default, float) and not math.isfinite(default)) or (
            (name, argument.name) in UNBOUNDED):
        expects = "other"  # an infinity is this argument's own default (no bound)
    if outcome == "accepted" and expects in ("number", "array"):
        refuse = [v for v in NOT_A_NUMBER if _same(v, value)]
        if expects == "number":
            refuse += [v for v in NOT_FINITE if _same(v, value) or (
                isinstance(v, float) and isinstance(value, float) and math.isnan(v)
                and math.isnan(value))]
        assert not refuse, f"{name}({argument.name}={value!r}) was accepted"


def test_every_public_callable_under_test_is_in_the_export_list():
    """The calls are the export list's names (and methods of them), so that a new public
    name is not silently left out: every exported function and option/input class is either
    called here or named as a result type (built by the package, not by users)."""
    results = {"BifurcationDiagram", "Diagram", "ConditionResults", "CycleBranch",
               "Equilibria", "Equilibrium", "EquilibriumBranch", "EquilibriumContinuation",
               "EquilibriumResult", "EquilibriumSet", "Event", "ExperimentalDiagram",
               "FitResult", "FlowResult", "HopfPoint", "ModeChange", "PeriodicOrbit",
               "RecordAnalysis", "ReproduceResult", "SpecialPoint", "StabilityMap",
               "SteadyState", "SteadyStateComparison", "StudyResult", "SweepMap",
               "SweepResult", "Trajectory", "FrictionLaw", "CustomFriction", "Rig",
               "ParameterPath", "NaturalModes", "StartupStudy"}
    #: public verbs left to the other tests: long computations (a minute or more even for
    #: the smallest valid call) whose arguments the CLI's bounds and tests cover
    long = {"reproduce", "run_study", "stability_map", "sweep_map", "compare_conditions",
            "compare_steady_state", "continue_cycles", "follow_cycles", "continue_equilibria",
            "equilibria_along", "experimental_diagram", "find_periodic_orbit", "hopf_cycle",
            "periodic_orbit_from_simulation", "Flow", "startup_study"}
    called = {name.split(".")[0] for name in CALLS}
    missing = []
    for name in ss.__all__:
        obj = getattr(ss, name, None)
        if name == "__version__" or (isinstance(obj, type) and issubclass(
                obj, (BaseException, enum.Enum))):
            continue
        if name not in called | results | long:
            missing.append(name)
    assert not missing, missing


@pytest.mark.parametrize("name, argument, value", [
    ("DiagramOptions", "seeds", ("a",)), ("DiagramOptions", "seeds", (math.nan,)),
    ("ContinuationOptions", "ds", None), ("ShootingOptions", "tol", "abc"),
    ("SolverOptions", "max_steps", 10**400), ("MapOptions", "resolution", "abc"),
    ("bifurcation_diagram", "options", None), ("equilibria", "u", None),
    ("floquet_multipliers", "monodromy", None), ("simulate", "t_end", 1e308),
], ids=lambda v: v if isinstance(v, str) else type(v).__name__)
def test_the_analysis_options_and_verbs_give_typed_errors(name, argument, value):
    """The holes the campaign left in the analysis modules while they were being rewritten:
    bare AttributeError, TypeError, LinAlgError and OverflowError, or a NaN seed accepted."""
    try:
        outcome, _ = _call(name, argument, value)
    except Exception as exc:
        pytest.fail(f"{name}({argument}={value!r}) raised {type(exc).__name__}")
    assert outcome != "accepted", f"{name}({argument}={value!r}) was accepted"


@pytest.mark.parametrize("option, changes", [
    ("DiagramOptions", {"seeds": ("a",)}), ("DiagramOptions", {"seeds": (math.nan,)}),
    ("DiagramOptions", {"hopf_amplitude": "abc"}), ("ContinuationOptions", {"tol": "abc"}),
    ("ShootingOptions", {"max_iterations": "abc"}), ("SolverOptions", {"max_steps": 10**400}),
    ("MapOptions", {"meet_distance": "abc"}),
])
def test_check_fields_alone_closes_the_options_holes(option, changes):
    """``_validate.check_fields`` (what every option of the modules here calls first) turns
    the holes of the options in the modules being rewritten into typed errors: the one line
    the closing note asks their ``__post_init__`` to begin with."""
    import dataclasses

    from stickslip._validate import check_fields

    cls = getattr(ss, option)
    instance = object.__new__(cls)
    for f in dataclasses.fields(cls):
        if f.init:
            default = (f.default_factory() if f.default_factory is not dataclasses.MISSING
                       else f.default)
            object.__setattr__(instance, f.name, changes.get(f.name, default))
    with pytest.raises(StickslipError):
        check_fields(instance)
