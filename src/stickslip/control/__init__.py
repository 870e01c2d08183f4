"""Top-drive control: speed controllers on a ``controlled`` drive, their tuning rules, the
reference's observer-based LQR, and the stick-slip-free envelope of a rig under each (see
``docs/control.md``)."""

from .controllers import (
    CONTROLLER_KINDS,
    SIGNALS,
    Controller,
    first_torsional_frequency,
    pipe_impedance,
    tuned_soft,
)
from .envelope import Envelope, controller_rig, stick_slip_envelope
from .lqr import lqr_controller, observer_lqr

__all__ = ["CONTROLLER_KINDS", "SIGNALS", "Controller", "Envelope", "controller_rig",
           "first_torsional_frequency", "lqr_controller", "observer_lqr", "pipe_impedance",
           "stick_slip_envelope", "tuned_soft"]
