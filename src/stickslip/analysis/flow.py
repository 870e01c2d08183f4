"""Deprecated location of the flow interface: use :mod:`stickslip.simulation.flow`.

The flow moved to ``simulation/`` (it is how everything runs the model, not an analysis);
these names stay importable from here for one release.
"""

from ..simulation.flow import Flow, FlowResult

__all__ = ["Flow", "FlowResult"]
