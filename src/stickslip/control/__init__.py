"""Top-drive control: speed controllers on a ``controlled`` drive, their tuning rules, and the
stick-slip-free envelope of a rig under each (see ``docs/control.md``)."""

from .controllers import CONTROLLER_KINDS, SIGNALS, Controller, pipe_impedance

__all__ = ["CONTROLLER_KINDS", "SIGNALS", "Controller", "pipe_impedance"]
