"""One system type: the boundary that makes every system a Rig, and the naming layer.

Every analysis of stickslip works on a :class:`~stickslip.rig.Rig`. Users know the paper's
set-up as :class:`~stickslip.Parameters` (Table 1 with its names); :func:`as_rig` converts
it, once, where it enters a public function, into the paper's rig with those parameters
attached (:attr:`Rig.parameters`). Below that boundary no code asks which type it was given.

The naming layer decides from that mark alone how results are written: the reference set-up
given as Parameters keeps the paper's names (the input ``u`` [V], its numbers by their Table 1
names ``T_sl``, ``k_theta``, ..., the states ``alpha, omega_u, omega_l``, the disc indices 0
and 1 as ``upper``/``lower``), so its JSON keys, CSV columns and labels are those of the
paper; every other rig, the built-in ``paper`` rig included, is named by its paths (``input``,
``lower.friction.T_s``, ``omega_lower``). :func:`public_system` hands results back in the type
the user gave.

This module and the naming functions below are the only places that branch on the type
(``docs/develop.md``, "One system type").
"""

from __future__ import annotations

from typing import Any, TypeAlias

from .errors import InputError
from .params import Parameters
from .rig import TABLE_1_PATHS, Rig

#: what the public functions accept as a system: a rig, or the reference set-up's parameters
SystemLike: TypeAlias = "Rig | Parameters"

#: the paper's name of the input (a voltage [V]) and the generic one
PAPER_INPUT = "u"
RIG_INPUT = "input"


def as_rig(system: Any, what: str | None = None) -> Rig:
    """The rig of a system: a :class:`Rig` itself, :class:`Parameters` as the paper's rig
    named by Table 1 (:meth:`Rig.named_by_table`).

    Raises
    ------
    InputError
        For anything else, naming its type (and ``what``, the argument, when given).
    """
    if isinstance(system, Rig):
        return system
    if isinstance(system, Parameters):
        return Rig.named_by_table(system)
    head = "expected" if what is None else f"{what} must be"
    raise InputError(f"{head} a stickslip.Parameters or stickslip.Rig, not "
                     f"{type(system).__name__}")


def given_as(given: Any, rig: Rig) -> Any:
    """``rig`` in the type of ``given`` (what a user passed to a public function): its
    :class:`Parameters` if ``given`` was Parameters and ``rig`` still is one, else the rig
    (a rig path on the reference set-up, e.g. a friction scale, makes it a rig)."""
    if isinstance(given, Parameters) and rig.parameters is not None:
        return rig.parameters
    return rig


def public_system(rig: Rig) -> Rig | Parameters:
    """The system as the user knows it: the :class:`Parameters` of a rig named by Table 1,
    else the rig."""
    return rig.parameters if rig.parameters is not None else rig


def table_names(rig: Rig) -> bool:
    """True if results of ``rig`` are written with the paper's Table 1 names."""
    return rig.parameters is not None


def input_name(rig: Rig) -> str:
    """The input's name in results: ``u`` on the reference set-up as Parameters, else
    ``input``."""
    return PAPER_INPUT if table_names(rig) else RIG_INPUT


def parameter_name(rig: Rig, path: Any) -> str:
    """The name results give a parameter path (a :class:`~stickslip.paths.ParameterPath` or
    its name): ``u`` for the input of the reference set-up named by Table 1, the path's own
    name otherwise (``input`` or ``u`` as the caller spelt it on a rig; a Table 1 name stays
    one)."""
    name = str(getattr(path, "name", path))
    return PAPER_INPUT if table_names(rig) and name in (PAPER_INPUT, RIG_INPUT) else name


def axis_label(rig: Rig, path: Any) -> str:
    """Axis label of a parameter path: ``input voltage u [V]`` for the input of the reference
    set-up named by Table 1, else the name (``input`` for the input) and its unit, e.g.
    ``bit.normal_force [N]``."""
    name = str(getattr(path, "name", path))
    if name in (PAPER_INPUT, RIG_INPUT):
        if table_names(rig):
            return f"input voltage u [{rig.input_unit}]"
        return f"{RIG_INPUT} [{rig.input_unit}]"
    return f"{name} [{rig.unit(name)}]"


def table_name(rig: Rig, path: str) -> str:
    """A rig path under its Table 1 name where the rig is named by Table 1
    (``lower.friction.T_s`` -> ``T_sl``), else the path itself."""
    if not table_names(rig):
        return path
    for name, target in TABLE_1_PATHS.items():
        if target == path:
            return name
    return path


def system_dict(rig: Rig) -> dict[str, Any]:
    """The system for a result file: Table 1 (:meth:`Parameters.to_dict`) or the rig's
    table (:meth:`Rig.to_dict`)."""
    return public_system(rig).to_dict()


__all__ = ["PAPER_INPUT", "RIG_INPUT", "SystemLike", "as_rig", "axis_label", "given_as",
           "input_name",
           "parameter_name", "public_system", "system_dict", "table_name", "table_names"]
