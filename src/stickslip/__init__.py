"""stickslip: bifurcation analysis of friction-induced stick-slip in flexible rotor systems.

The public API. Names are loaded on first use so that ``import stickslip`` stays fast (the
compiled kernels and numba load only when a simulation runs).

Units are SI with radians throughout: time [s], angles [rad], angular velocities [rad/s],
torques [N m], inertias [kg m^2/rad], input voltage [V].
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS: dict[str, str] = {
    # parameters and errors
    "Parameters": "stickslip.params",
    "StickslipError": "stickslip.errors",
    "InputError": "stickslip.errors",
    "ParameterError": "stickslip.errors",
    "DataError": "stickslip.errors",
    "IntegrationError": "stickslip.errors",
    "ConvergenceError": "stickslip.errors",
    # friction laws
    "FrictionLaw": "stickslip.friction",
    "StribeckFriction": "stickslip.friction",
    "AsymmetricCoulombViscousFriction": "stickslip.friction",
    "CoulombFriction": "stickslip.friction",
    # simulation
    "simulate": "stickslip.simulation",
    "Trajectory": "stickslip.simulation",
    "Event": "stickslip.simulation",
    "SolverOptions": "stickslip.simulation",
    # equilibria
    "equilibria": "stickslip.analysis.equilibria",
    "EquilibriumResult": "stickslip.analysis.equilibria",
    "Equilibrium": "stickslip.analysis.equilibria",
    "EquilibriumSet": "stickslip.analysis.equilibria",
    "equilibrium_branch": "stickslip.analysis.equilibrium_branch",
    "EquilibriumBranch": "stickslip.analysis.equilibrium_branch",
    "HopfPoint": "stickslip.analysis.hopf",
    "SpecialPoint": "stickslip.analysis.special_points",
    # limit cycles and the diagram
    "Flow": "stickslip.analysis.flow",
    "PeriodicOrbit": "stickslip.analysis.periodic",
    "ShootingOptions": "stickslip.analysis.periodic",
    "find_periodic_orbit": "stickslip.analysis.periodic",
    "periodic_orbit_from_simulation": "stickslip.analysis.periodic",
    "floquet_multipliers": "stickslip.analysis.periodic",
    "ContinuationOptions": "stickslip.analysis.continuation",
    "CycleBranch": "stickslip.analysis.cycle_branch",
    "follow_cycles": "stickslip.analysis.cycle_branch",
    "hopf_cycle": "stickslip.analysis.cycle_branch",
    "continue_equilibria": "stickslip.analysis.equilibrium_continuation",
    "EquilibriumContinuation": "stickslip.analysis.equilibrium_continuation",
    "bifurcation_diagram": "stickslip.analysis.diagram",
    "Diagram": "stickslip.analysis.diagram",
    "DiagramOptions": "stickslip.analysis.diagram",
    "IdentifiabilityError": "stickslip.errors",
    "ExtendedStribeckFriction": "stickslip.friction",
    "TabulatedFriction": "stickslip.friction",
    "CustomFriction": "stickslip.friction",
    # sweeps and friction studies
    "sweep": "stickslip.sweep",
    "sweep_map": "stickslip.sweep",
    "run_study": "stickslip.studies",
    # measurements, identification, experiments
    "Recording": "stickslip.measurement",
    "load_recording": "stickslip.measurement",
    "synthetic_recording": "stickslip.measurement",
    "identify": "stickslip.identify",
    "FitOptions": "stickslip.identify",
    "FitResult": "stickslip.identify",
    "analyze_record": "stickslip.experiment",
    "experimental_diagram": "stickslip.experiment",
    "ExperimentalDiagram": "stickslip.experiment",
    "compare_steady_state": "stickslip.experiment",
    "load_conditions": "stickslip.experiment",
    "compare_conditions": "stickslip.experiment",
    # the paper in one call
    "reproduce": "stickslip.reproduce",
}

__all__ = sorted(_EXPORTS) + ["__version__"]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from .analysis.continuation import ContinuationOptions
    from .analysis.cycle_branch import CycleBranch, follow_cycles, hopf_cycle
    from .analysis.diagram import Diagram, DiagramOptions, bifurcation_diagram
    from .analysis.equilibria import Equilibrium, EquilibriumResult, EquilibriumSet, equilibria
    from .analysis.equilibrium_branch import EquilibriumBranch, equilibrium_branch
    from .analysis.equilibrium_continuation import EquilibriumContinuation, continue_equilibria
    from .analysis.flow import Flow
    from .analysis.hopf import HopfPoint
    from .analysis.periodic import (
        PeriodicOrbit,
        ShootingOptions,
        find_periodic_orbit,
        floquet_multipliers,
        periodic_orbit_from_simulation,
    )
    from .analysis.special_points import SpecialPoint
    from .errors import (
        ConvergenceError,
        DataError,
        IdentifiabilityError,
        InputError,
        IntegrationError,
        ParameterError,
        StickslipError,
    )
    from .experiment import (
        ExperimentalDiagram,
        analyze_record,
        compare_conditions,
        compare_steady_state,
        experimental_diagram,
        load_conditions,
    )
    from .friction import (
        AsymmetricCoulombViscousFriction,
        CoulombFriction,
        CustomFriction,
        ExtendedStribeckFriction,
        FrictionLaw,
        StribeckFriction,
        TabulatedFriction,
    )
    from .identify import FitOptions, FitResult, identify
    from .measurement import Recording, load_recording, synthetic_recording
    from .params import Parameters
    from .reproduce import reproduce
    from .simulation import Event, SolverOptions, Trajectory, simulate
    from .studies import run_study
    from .sweep import sweep, sweep_map


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'stickslip' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
