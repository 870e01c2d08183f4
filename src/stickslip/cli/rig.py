"""Commands on rig descriptions: ``rig show`` (a rig, its parameter paths and their units) and
``rig write`` (a rig as an editable TOML file)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ._common import SET_HELP, add_command, setting

if TYPE_CHECKING:
    from ..rig import Rig


def add_commands(sub: Any) -> None:
    """Add rig (show, write) to the subparsers ``sub``."""
    p = sub.add_parser("rig", help="show or write rig descriptions",
                       description="Show a rig (a built-in one or a rig TOML file) with every "
                       "parameter path, or write one as an editable TOML file.")
    rsub = p.add_subparsers(dest="rig_command", required=True)
    show = add_command(rsub, "show", _cmd_show,
                       help="print a rig and its parameter paths with units")
    show.add_argument("rig", metavar="NAME|FILE", help="built-in rig (paper, oilwell-4dof) or "
                      "rig file")
    show.add_argument("--set", type=setting, action="append", default=[], dest="settings",
                      metavar="PATH=VALUE", help=SET_HELP)
    write = add_command(rsub, "write", _cmd_write, help="write a rig as an editable TOML file")
    write.add_argument("rig", metavar="NAME", help="built-in rig (paper, oilwell-4dof), or a "
                       "rig file to copy (validated)")
    write.add_argument("path", metavar="FILE.toml", help="file to write")
    write.add_argument("--set", type=setting, action="append", default=[], dest="settings",
                       metavar="PATH=VALUE", help=SET_HELP)


def _load(args: argparse.Namespace) -> Rig:
    """The rig of ``args.rig`` with the ``--set`` values applied (see
    :func:`._common.load_system`)."""
    from ._common import load_system

    return load_system(argparse.Namespace(rig=args.rig, settings=args.settings),
                       input_from="a rig holds no input (it is the argument of every "
                       "command: --input, --range)")


def _cmd_show(args: argparse.Namespace) -> int:
    from ..paths import ParameterPath

    rig = _load(args)
    print(rig.summary())
    print("parameter paths (--param, --set):")
    table_1 = {path: name for name, path in rig.aliases().items()}
    rows = [("input", "", rig.input_unit, "the drive's value (--input)")]
    for path in rig.paths():
        value = rig.get(path)
        if path in table_1:  # the Table 1 name and its unit
            unit, note = ParameterPath(table_1[path]).unit(), f"Table 1: {table_1[path]}"
        else:
            unit, note = rig.unit(path), "unset (factor 1)" if value != value else ""
        rows.append((path, "" if value != value else f"{value:.10g}", unit, note))
    width = max(len(name) for name, *_ in rows)
    for name, text, unit, note in rows:
        print(f"  {name:<{width}}  {text:>12}  {unit:<11} {note}".rstrip())
    return 0


def _cmd_write(args: argparse.Namespace) -> int:
    target = Path(args.path)
    if target.is_dir():
        raise InputError(f"cannot write {target}: it is a directory (give a file name)")
    rig = _load(args)
    rig.to_toml(target)
    print(f"wrote {target} (rig {rig.name!r}; use it with --rig {target})")
    return 0
