"""Commands on rig descriptions: ``rig show`` (a rig, its parameter paths and their units; a
drill string with its discretisation and first modes), ``rig write`` (a rig as an editable
TOML file) and ``rig modes`` (natural frequencies and mode shapes)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ._common import SET_HELP, add_command, bounded, emit, setting

if TYPE_CHECKING:
    from ..rig import Rig


def add_commands(sub: Any) -> None:
    """Add rig (show, write, modes) to the subparsers ``sub``."""
    p = sub.add_parser("rig", help="show or write rig descriptions, or their natural modes",
                       description="Show a rig (a built-in one or a rig TOML file) with every "
                       "parameter path, write one as an editable TOML file, or compute its "
                       "natural modes.")
    rsub = p.add_subparsers(dest="rig_command", required=True)
    show = add_command(rsub, "show", _cmd_show,
                       help="print a rig and its parameter paths with units")
    show.add_argument("rig", metavar="NAME|FILE", help="built-in rig (paper, oilwell-4dof, "
                      "well-a) or rig file")
    show.add_argument("--set", type=setting, action="append", default=[], dest="settings",
                      metavar="PATH=VALUE", help=SET_HELP)
    show.add_argument("--nodes", action="store_true", help="on a drill string, also list "
                      "every node's paths (a string of 100 elements has about 750)")
    write = add_command(rsub, "write", _cmd_write, help="write a rig as an editable TOML file")
    write.add_argument("rig", metavar="NAME", help="built-in rig (paper, oilwell-4dof), or a "
                       "rig file to copy (validated)")
    write.add_argument("path", metavar="FILE.toml", help="file to write")
    write.add_argument("--set", type=setting, action="append", default=[], dest="settings",
                       metavar="PATH=VALUE", help=SET_HELP)
    modes = add_command(rsub, "modes", _cmd_modes,
                        help="natural frequencies and mode shapes of the linearised rig",
                        description="The natural frequencies, damping ratios and mode shapes "
                        "of a rig's chain (inertias, springs, dampers; friction and controller "
                        "left out), lowest first, with the top held (a stiff top drive) or "
                        "free; on a drill string next to the continuous string's.")
    modes.add_argument("rig", metavar="NAME|FILE", help="built-in rig or rig file")
    modes.add_argument("--top", choices=("held", "free"), default="held",
                       help="the top inertia held fixed (default) or free")
    modes.add_argument("--count", type=bounded("points", integer=True, low=1, inclusive=True),
                       default=4, metavar="K", help="modes wanted (default 4)")
    modes.add_argument("--set", type=setting, action="append", default=[], dest="settings",
                       metavar="PATH=VALUE", help=SET_HELP)
    modes.add_argument("--json", metavar="FILE", help="write the modes as JSON")
    modes.add_argument("--plot", metavar="FILE", help="write the mode shapes (.png, .svg, "
                       ".pdf)")
    modes.add_argument("--quiet", action="store_true", help="print nothing on success")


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
    paths = rig.paths()
    if rig.string is not None:
        from ..analysis.modes import natural_modes

        modes = natural_modes(rig, top="held", count=4)
        assert modes.continuous is not None
        print("  first modes, top held: " + ", ".join(
            f"{f:.5g} Hz (continuous {c:.5g})" for f, c in zip(modes.frequencies,
                                                              modes.continuous, strict=True)))
        if not args.nodes:
            nodes = len(paths) - len(rig.string.paths())
            paths = rig.string.paths() + [f"drive.{name}" for name in rig.drive.fields()]
            print(f"  (and {nodes} paths of the {rig.n} inertias and {rig.n - 1} springs: "
                  "<node>.J, <node>.damping, <node>.friction.T_s, spring<i>.k, ...; --nodes "
                  "lists them; setting one makes a plain rig)")
    print("parameter paths (--param, --set):")
    table_1 = {path: name for name, path in rig.aliases().items()}
    rows = [("input", "", rig.input_unit, "the drive's value (--input)")]
    for path in paths:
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


def _cmd_modes(args: argparse.Namespace) -> int:
    from ..analysis.modes import natural_modes

    rig = _load(args)
    modes = natural_modes(rig, top=args.top, count=args.count)
    return emit(modes, json=args.json, plot=args.plot, quiet=args.quiet,
                after=[f"  wrote {path}" for path in (args.json, args.plot) if path])
