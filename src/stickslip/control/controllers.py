"""Top-drive speed controllers as linear state-space systems on measured signals.

A ``controlled`` drive (:class:`stickslip.rig.Drive`) gives the top inertia of a rig (the top
drive, inertia J_TD [kg m^2/rad]) a motor torque tau_m [N m] from a speed controller with
set-point omega_sp, the rig's input [rad/s]; tau_m is clipped to [tau_min, tau_max]. Every
controller here is a linear system on the measured signals

    m = (omega_sp [rad/s], omega_TD top speed [rad/s], tau_p top torque [N m], omega_b bit speed
         [rad/s])

(tau_p the string's torque on the top drive, positive when the string resists it; omega_b the
rig's monitored inertia):

    dz/dt = A z + B m,    demand = C z + D m + J_comp domega_TD/dt,

with the controller states z part of the model state (so equilibria, Hopf points, shooting,
Floquet multipliers, continuation and sweeps all see the closed loop). The tuning rules are
those of ``../shared/reference/rigs.md`` section 2 (Kyllingstad & Nessjoen, SPE/IADC 119660,
2009, SoftTorque/SoftSpeed; Dwars, SPE/IADC 173037, 2015, ZTorque; as implemented in the
open-source Simulator4nDOF), with Z the characteristic torsional impedance of the drill pipe
(:func:`pipe_impedance`):

========  =========================================================================
kind      law
========  =========================================================================
pi        tau = K_p e + K_i int e, e = omega_sp - omega_TD (gains given)
stiff     pi with K_p = 50 Z, K_i = 5 J_TD [N m/rad, i.e. 5 s^-2 times J_TD]
soft      pi with K_p = 4 Z, K_i = (2 pi f_t)^2 (J_TD - J_comp), plus J_comp domega_TD/dt
          (f_t the tuning frequency, default 0.2 Hz, see :func:`first_torsional_frequency`)
ztorque   pi with the stiff gains on e = omega_sp - omega_TD - TF tau_f / Z, tau_f the top
          torque high-pass filtered (time constant T_hp = 20 s) then low-pass filtered
          (T_lp = 5 ms); TF = 0.25
linear    your own (A, B, C, D) on any of the signals (``bit_speed`` only with ``downhole``)
python    any Python callable ``function(z, m) -> (dz/dt, demand)`` with ``n_states`` states
          (the slow path, for experiments: see below)
========  =========================================================================

Any gain given explicitly overrides its rule.

The ``python`` kind is the slow path: the integrator then runs as plain Python (about a
hundred times slower than the compiled kernels) and calls the function at every stage, and the
sensitivities (monodromy, shooting, continuation) use its Jacobians by central differences
(step 1e-6 relative), so they are as good as the function is smooth. Everything else works as
for the compiled kinds. Prototype with it; put a controller you keep into ``linear`` form (or a
compiled kind) for speed. It cannot be written to a rig file. Units: SI with radians.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import finite_parameter
from ..errors import InputError, ParameterError

CONTROLLER_KINDS: tuple[str, ...] = ("pi", "stiff", "soft", "ztorque", "linear", "python")
#: the measured signals a controller may read, in the order of the columns of B and D
SIGNALS: tuple[str, ...] = ("setpoint", "top_speed", "top_torque", "bit_speed")
SIGNAL_UNITS: dict[str, str] = {"setpoint": "rad/s", "top_speed": "rad/s",
                                "top_torque": "N m", "bit_speed": "rad/s"}

#: steel (API drill pipe) shear modulus [Pa] and density [kg/m^3] for :func:`pipe_impedance`
STEEL_SHEAR_MODULUS = 79.3e9
STEEL_DENSITY = 7850.0

#: the numeric tuning fields of each kind (parameter paths ``drive.<field>``)
TUNING_FIELDS: dict[str, tuple[str, ...]] = {
    "pi": ("K_p", "K_i"),
    "stiff": ("K_p", "K_i"),
    "soft": ("K_p", "K_i", "f_t", "J_comp"),
    "ztorque": ("K_p", "K_i", "TF", "T_hp", "T_lp"),
    "linear": (),
    "python": (),
}
_UNITS: dict[str, str] = {"K_p": "N m s/rad", "K_i": "N m/rad", "f_t": "Hz",
                          "J_comp": "kg m^2/rad", "TF": "-", "T_hp": "s", "T_lp": "s"}
_DEFAULTS: dict[str, float] = {"f_t": 0.2, "J_comp": 0.0, "TF": 0.25, "T_hp": 20.0,
                               "T_lp": 0.005}


def pipe_impedance(outer_diameter: float, inner_diameter: float, *,
                   shear_modulus: float = STEEL_SHEAR_MODULUS,
                   density: float = STEEL_DENSITY) -> float:
    """Characteristic torsional impedance Z = I_p sqrt(G rho) [N m s/rad] of a pipe.

    Parameters
    ----------
    outer_diameter, inner_diameter : float
        [m], 0 <= inner < outer.
    shear_modulus : float
        G [Pa] (steel by default).
    density : float
        rho [kg/m^3].

    Notes
    -----
    I_p = pi (D^4 - d^4) / 32 is the polar moment of area. A 5 1/2 in x 4.778 in pipe gives
    about 401 N m s/rad, a 5 3/4 in x 4.84 in pipe about 555 (``rigs.md`` section 2 quotes
    500-570 for the latter).
    """
    values = {"outer_diameter": outer_diameter, "inner_diameter": inner_diameter,
              "shear_modulus": shear_modulus, "density": density}
    for name, value in values.items():
        finite_parameter(f"pipe.{name}", value)
    if not 0.0 <= inner_diameter < outer_diameter:
        raise ParameterError("pipe.inner_diameter", inner_diameter,
                             f"must be >= 0 and below the outer diameter {outer_diameter:g} m")
    if not (shear_modulus > 0 and density > 0):
        raise ParameterError("pipe.shear_modulus" if shear_modulus <= 0 else "pipe.density",
                             shear_modulus if shear_modulus <= 0 else density, "must be > 0")
    polar = math.pi * (outer_diameter ** 4 - inner_diameter ** 4) / 32.0
    return polar * math.sqrt(shear_modulus * density)


def first_torsional_frequency(rig: Any) -> float:
    """The first natural frequency [Hz] of a rig's string seen from a stiff top drive: the
    undamped chain below the top inertia with the top held fixed (the drive's speed is
    imposed), friction left out; the SoftTorque rule tunes f_t to it (Kyllingstad &
    Nessjoen 2009).

    Raises
    ------
    InputError
        For a single inertia (no string below the top).
    """
    from ..errors import InputError as _InputError

    n = rig.n
    if n < 2:
        raise _InputError(f"rig {rig.name!r} has no string below its top inertia")
    k = np.array([s.k for s in rig.springs])
    stiffness = np.zeros((n - 1, n - 1))
    for i in range(n - 1):  # spring i joins inertia i (the top for i = 0, held) and i + 1
        stiffness[i, i] += k[i]
        if i + 1 < n - 1:
            stiffness[i, i] += k[i + 1]
            stiffness[i, i + 1] -= k[i + 1]
            stiffness[i + 1, i] -= k[i + 1]
    inertia = np.array([item.J for item in rig.inertias[1:]])
    scaled = stiffness / np.sqrt(np.outer(inertia, inertia))
    omega2 = np.linalg.eigvalsh(scaled)
    return float(math.sqrt(max(float(omega2[0]), 0.0)) / (2.0 * math.pi))


def tuned_soft(rig: Any, *, J_comp: float = 0.0) -> Controller:
    """A SoftTorque/SoftSpeed controller tuned to ``rig``: f_t its first torsional frequency
    (:func:`first_torsional_frequency`), the rule's gains K_p = 4 Z, K_i = (2 pi f_t)^2
    (J_TD - J_comp)."""
    return Controller("soft", f_t=first_torsional_frequency(rig), J_comp=J_comp)


def _matrix(name: str, value: Any, shape: tuple[int, int]) -> tuple[tuple[float, ...], ...]:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"drive.{name}", value, "must be a matrix of numbers") from None
    if arr.ndim == 1 and shape[0] == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim == 1 and shape[1] == 1:
        arr = arr.reshape(-1, 1)
    if arr.size == 0 and shape[0] * shape[1] == 0:
        arr = np.zeros(shape)
    if arr.shape != shape:
        raise ParameterError(f"drive.{name}", f"shape {arr.shape}",
                             f"must have shape {shape} (states x inputs of the controller)")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"drive.{name}", "a NaN or infinite entry", "must be finite")
    return tuple(tuple(float(v) for v in row) for row in arr)


@dataclass(frozen=True)
class Controller:
    """A top-drive speed controller (see the module docstring for the kinds and rules).

    Attributes
    ----------
    kind : str
        One of :data:`CONTROLLER_KINDS`.
    K_p : float or None
        Proportional gain [N m s/rad]; None for the kind's rule.
    K_i : float or None
        Integral gain [N m/rad]; None for the kind's rule.
    f_t : float
        SoftTorque tuning frequency [Hz] (``soft``).
    J_comp : float
        Inertia compensation [kg m^2/rad] (``soft``), 0 <= J_comp < J_TD.
    TF, T_hp, T_lp : float
        ZTorque's torque-feedback factor [-] and filter time constants [s].
    A, B, C, D : matrices
        ``linear``: the state-space system, B and D with one column per entry of ``inputs``.
    inputs : tuple of str
        ``linear``: the signals its columns read (from :data:`SIGNALS`).
    downhole : bool
        ``linear``: allow ``bit_speed`` (a downhole measurement).
    check_stable : bool
        ``linear``: refuse an A with an eigenvalue of positive real part.
    function : callable
        ``python``: ``function(z, m) -> (dz, demand)`` with z the controller states (array of
        ``n_states``), m the four measured signals (:data:`SIGNALS` order), dz their
        derivatives and demand the unclipped motor torque [N m].
    n_states : int
        ``python``: the number of controller states (>= 0).
    """

    kind: str
    K_p: float | None = None
    K_i: float | None = None
    f_t: float = _DEFAULTS["f_t"]
    J_comp: float = _DEFAULTS["J_comp"]
    TF: float = _DEFAULTS["TF"]
    T_hp: float = _DEFAULTS["T_hp"]
    T_lp: float = _DEFAULTS["T_lp"]
    # any array-like on input; stored as tuples of rows (C and D as one row)
    A: Any = field(default=())
    B: Any = field(default=())
    C: Any = field(default=())
    D: Any = field(default=())
    inputs: tuple[str, ...] = ("setpoint", "top_speed")
    downhole: bool = False
    check_stable: bool = False
    function: Any = field(default=None, compare=False)
    n_states: int = 0

    def __post_init__(self) -> None:
        if self.kind not in CONTROLLER_KINDS:
            raise ParameterError("drive.controller", self.kind,
                                 f"must be one of {', '.join(CONTROLLER_KINDS)}")
        for name in ("K_p", "K_i"):
            value = getattr(self, name)
            if value is not None:
                value = finite_parameter(f"drive.{name}", value)
                if value < 0:
                    raise ParameterError(f"drive.{name}", value, "must be >= 0")
                object.__setattr__(self, name, value)
        for name in ("f_t", "J_comp", "TF", "T_hp", "T_lp"):
            value = finite_parameter(f"drive.{name}", getattr(self, name))
            if value < 0 or (name in ("f_t", "T_hp", "T_lp") and value == 0):
                raise ParameterError(f"drive.{name}", value,
                                     "must be > 0" if name in ("f_t", "T_hp", "T_lp")
                                     else "must be >= 0")
            object.__setattr__(self, name, value)
        if self.kind == "pi" and (self.K_p is None or self.K_i is None):
            missing = "K_p" if self.K_p is None else "K_i"
            raise ParameterError(f"drive.{missing}", None, "a pi controller needs both gains "
                                 "K_p [N m s/rad] and K_i [N m/rad] (or use stiff or soft)")
        if self.kind == "python":
            if not callable(self.function):
                raise ParameterError("drive.function", self.function, "a python controller "
                                     "needs a callable function(z, m) -> (dz, demand)")
            if isinstance(self.n_states, bool) or not isinstance(self.n_states, int) \
                    or self.n_states < 0:
                raise ParameterError("drive.n_states", self.n_states, "must be an integer "
                                     ">= 0")
        elif self.function is not None:
            raise ParameterError("drive.function", self.function, f"only a python controller "
                                 f"takes a function, not {self.kind}")
        if self.kind == "linear":
            self._check_linear()
        elif any(len(np.atleast_1d(np.asarray(v, dtype=object))) for v in
                 (self.A, self.B, self.C, self.D)):
            raise ParameterError("drive.A", "a matrix", f"only a linear controller has "
                                 f"state-space matrices, not {self.kind}")

    def _check_linear(self) -> None:
        inputs = tuple(self.inputs)
        for name in inputs:
            if name not in SIGNALS:
                raise ParameterError("drive.inputs", name,
                                     f"must be among {', '.join(SIGNALS)}")
        if len(set(inputs)) != len(inputs) or not inputs:
            raise ParameterError("drive.inputs", list(inputs), "must list distinct signals")
        if "bit_speed" in inputs and not self.downhole:
            raise ParameterError("drive.inputs", "bit_speed", "a downhole signal: set "
                                 "downhole = true to allow a bit-speed measurement")
        object.__setattr__(self, "inputs", inputs)
        a = np.array(self.A, dtype=float) if len(self.A) else np.zeros((0, 0))
        if a.ndim != 2 or a.shape[0] != a.shape[1]:
            raise ParameterError("drive.A", f"shape {a.shape}", "must be square (states x "
                                 "states)")
        m = a.shape[0]
        p = len(inputs)
        object.__setattr__(self, "A", _matrix("A", a, (m, m)))
        object.__setattr__(self, "B", _matrix("B", self.B if len(self.B) else np.zeros((m, p)),
                                              (m, p)))
        object.__setattr__(self, "C", _matrix("C", self.C if len(self.C) else np.zeros((1, m)),
                                              (1, m)))
        object.__setattr__(self, "D", _matrix("D", self.D, (1, p)))
        if self.check_stable and m:
            eig = np.linalg.eigvals(np.array(self.A))
            if np.max(eig.real) > 0:
                raise ParameterError("drive.A", f"an eigenvalue {eig[np.argmax(eig.real)]:.4g}",
                                     "must be stable (check_stable = true): no eigenvalue "
                                     "with positive real part")

    # -- values of the paths -------------------------------------------------------------------
    def tuning_fields(self) -> tuple[str, ...]:
        """The numeric fields of this controller (paths ``drive.<field>``)."""
        return TUNING_FIELDS[self.kind]

    def gains(self, J_top: float, impedance: float | None) -> tuple[float, float]:
        """``(K_p, K_i)`` in effect: the given ones, else the kind's rule (``linear``: 0, 0).

        Raises
        ------
        InputError
            If a rule needs the pipe impedance Z and the drive has none.
        """
        if self.kind in ("linear", "python"):
            return 0.0, 0.0
        k_p, k_i = self.K_p, self.K_i
        if k_p is None or k_i is None:
            if impedance is None and k_p is None:
                raise InputError(f"the {self.kind} controller's rule K_p = "
                                 f"{'4' if self.kind == 'soft' else '50'} Z needs the pipe "
                                 "impedance: give drive.impedance [N m s/rad] or [drive.pipe]")
            if self.kind == "soft":
                k_p = 4.0 * impedance if k_p is None else k_p  # type: ignore[operator]
                if k_i is None:
                    if not self.J_comp < J_top:
                        raise ParameterError("drive.J_comp", self.J_comp, f"must be below the "
                                             f"top-drive inertia J_TD = {J_top:g} kg m^2/rad")
                    k_i = (2.0 * math.pi * self.f_t) ** 2 * (J_top - self.J_comp)
            else:
                k_p = 50.0 * impedance if k_p is None else k_p  # type: ignore[operator]
                k_i = 5.0 * J_top if k_i is None else k_i
        return float(k_p), float(k_i)

    def value(self, name: str, J_top: float, impedance: float | None) -> float:
        """The value in effect of tuning field ``name``."""
        if name == "K_p":
            return self.gains(J_top, impedance)[0]
        if name == "K_i":
            return self.gains(J_top, impedance)[1]
        return float(getattr(self, name))

    # -- the state-space form --------------------------------------------------------------
    def state_space(self, J_top: float, impedance: float | None
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                               NDArray[np.float64], float]:
        """``(A, B, C, D, J_comp)`` on all four :data:`SIGNALS` (B: M x 4, C: M, D: 4).

        Parameters
        ----------
        J_top : float
            The top-drive inertia J_TD [kg m^2/rad].
        impedance : float or None
            The pipe impedance Z [N m s/rad] (needed by the rules and by ztorque).
        """
        if self.kind == "python":
            raise InputError("a python controller has no state-space form (it is linearised "
                             "where it is evaluated)")
        if self.kind == "linear":
            cols = [SIGNALS.index(name) for name in self.inputs]
            m = len(self.A)
            b = np.zeros((m, 4))
            d = np.zeros(4)
            b[:, cols] = np.array(self.B, dtype=float).reshape(m, len(cols))
            d[cols] = np.array(self.D, dtype=float).ravel()
            return (np.array(self.A, dtype=float).reshape(m, m), b,
                    np.array(self.C, dtype=float).ravel(), d, 0.0)
        k_p, k_i = self.gains(J_top, impedance)
        if self.kind in ("pi", "stiff", "soft"):
            # z = int (omega_sp - omega_TD) dt [rad]
            return (np.zeros((1, 1)), np.array([[1.0, -1.0, 0.0, 0.0]]), np.array([k_i]),
                    np.array([k_p, -k_p, 0.0, 0.0]),
                    self.J_comp if self.kind == "soft" else 0.0)
        # ztorque: z = (int e [rad], high-pass filter state [N m], low-pass output [N m]);
        # tau_hp = tau_p - x_hp with dx_hp/dt = (tau_p - x_hp) / T_hp; dx_lp/dt =
        # (tau_hp - x_lp) / T_lp; e = omega_sp - omega_TD - TF x_lp / Z
        if impedance is None:
            raise InputError("the ztorque controller needs the pipe impedance: give "
                             "drive.impedance [N m s/rad] or [drive.pipe]")
        g = self.TF / impedance
        a = np.array([[0.0, 0.0, -g],
                      [0.0, -1.0 / self.T_hp, 0.0],
                      [0.0, -1.0 / self.T_lp, -1.0 / self.T_lp]])
        b = np.array([[1.0, -1.0, 0.0, 0.0],
                      [0.0, 0.0, 1.0 / self.T_hp, 0.0],
                      [0.0, 0.0, 1.0 / self.T_lp, 0.0]])
        c = np.array([k_i, 0.0, -k_p * g])
        d = np.array([k_p, -k_p, 0.0, 0.0])
        return a, b, c, d, 0.0

    def state_names(self) -> tuple[str, ...]:
        """Names of the controller states (output columns ``z_<name>``)."""
        if self.kind == "python":
            return tuple(f"x{i}" for i in range(self.n_states))
        if self.kind == "linear":
            return tuple(f"x{i}" for i in range(len(self.A)))
        if self.kind == "ztorque":
            return ("integral", "highpass", "lowpass")
        return ("integral",)

    def state_units(self) -> tuple[str, ...]:
        if self.kind in ("linear", "python"):
            return tuple("-" for _ in self.state_names())
        if self.kind == "ztorque":
            return ("rad", "N m", "N m")
        return ("rad",)

    # -- files ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The controller's keys of a ``[drive]`` table (defaults omitted).

        Raises
        ------
        InputError
            For a python controller (a function cannot be written to a file).
        """
        if self.kind == "python":
            raise InputError("a python controller cannot be written to a rig file (its "
                             "function is Python code); put it into linear form to save it")
        out: dict[str, Any] = {"controller": self.kind}
        for name in self.tuning_fields():
            value = getattr(self, name)
            if value is not None and value != _DEFAULTS.get(name):
                out[name] = value
        if self.kind == "linear":
            out.update({"A": [list(r) for r in self.A], "B": [list(r) for r in self.B],
                        "C": list(self.C[0]) if self.C else [], "D": list(self.D[0]),
                        "inputs": list(self.inputs)})
            if self.downhole:
                out["downhole"] = True
            if self.check_stable:
                out["check_stable"] = True
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "[drive]") -> Controller:
        """A controller from a ``[drive]`` table's keys (``controller`` and its fields)."""
        kind = data.get("controller")
        if not isinstance(kind, str):
            raise InputError(f"{where}: controller must be one of "
                             f"{', '.join(CONTROLLER_KINDS)}")
        allowed = set(CONTROLLER_KEYS) - {"controller"}
        args: dict[str, Any] = {k: data[k] for k in allowed if k in data}
        if "inputs" in args:
            if not isinstance(args["inputs"], Sequence) or isinstance(args["inputs"], str):
                raise ParameterError("drive.inputs", args["inputs"], "must be a list of "
                                     f"signal names ({', '.join(SIGNALS)})")
            args["inputs"] = tuple(args["inputs"])
        for flag in ("downhole", "check_stable"):
            if flag in args and not isinstance(args[flag], bool):
                raise ParameterError(f"drive.{flag}", args[flag], "must be true or false")
        if kind != "linear":
            linear_keys: tuple[str, ...] = ("A", "B", "C", "D", "inputs", "downhole",
                                            "check_stable")
            stray = [k for k in linear_keys if k in args]
            if stray:
                raise ParameterError(f"drive.{stray[0]}", data[stray[0]],
                                     f"only a linear controller takes it, not {kind}")
        else:
            tuning_keys: tuple[str, ...] = ("K_p", "K_i", "f_t", "J_comp", "TF", "T_hp", "T_lp")
            stray = [k for k in tuning_keys if k in args]
            if stray:
                raise ParameterError(f"drive.{stray[0]}", data[stray[0]],
                                     "a linear controller is given by A, B, C, D only")
            if "C" in args:
                args["C"] = [args["C"]]
            if "D" in args:
                args["D"] = [args["D"]]
            else:
                raise ParameterError("drive.D", None, "a linear controller needs D (one row, "
                                     "one entry per input; zeros allowed)")
        return cls(kind=kind, **args)


#: the keys a ``[drive]`` table may hold for a controller
CONTROLLER_KEYS: tuple[str, ...] = ("controller", *(f.name for f in fields(Controller)
                                                    if f.name not in ("kind", "function",
                                                                      "n_states")))


def controller_unit(name: str) -> str:
    """SI unit of a tuning field."""
    return _UNITS.get(name, "-")


__all__ = ["CONTROLLER_KINDS", "CONTROLLER_KEYS", "SIGNALS", "Controller", "controller_unit",
           "first_torsional_frequency", "pipe_impedance", "tuned_soft"]
