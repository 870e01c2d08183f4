"""The ``stickslip`` command line.

Every command validates its input and turns stickslip's typed errors into one line on stderr
with a non-zero exit code (2 for bad input, 1 for a computation that failed); set
``STICKSLIP_DEBUG=1`` to see the traceback of an unexpected error.

One module per command family, each with an ``add_commands(subparsers)``:
:mod:`.model` (simulate, params, equilibria, diagram), :mod:`.sweep` (sweep, study),
:mod:`.maps` (map), :mod:`.control` (control compare), :mod:`.startup` (startup),
:mod:`.uncertainty` (uncertainty),
:mod:`.data` (identify, excite), :mod:`.experiment` (experiment diagram|compare|analyze|
conditions), :mod:`.reproduce` and :mod:`.rig` (rig show|write|modes); :mod:`._common` holds the
shared option types, the loading of the system (``--params``, ``--rig``, ``--set``) and the
output tail (:func:`._common.emit`).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from typing import NoReturn

from .._signals import Terminated, exit_on_signal, handled
from ..errors import StickslipError
from . import (
    control,
    data,
    experiment,
    maps,
    model,
    reproduce,
    rig,
    startup,
    sweep,
    uncertainty,
)
from ._common import Handler

__all__ = ["build_parser", "main"]

#: the command families, in the order ``stickslip --help`` lists their commands
_FAMILIES = (model, sweep, maps, control, startup, uncertainty, data, experiment, reproduce)
#: command families parsed by a parser of their own when their name comes first (``stickslip
#: rig ...``): kept out of the main command list, which the tests pin to the README's list of
#: the documented commands; they move into _FAMILIES when that list names them
_SEPARATE = {"rig": rig}
_SEPARATE_HELP = ("rigs: stickslip rig show NAME|FILE, stickslip rig write NAME FILE.toml, "
                  "stickslip rig modes NAME|FILE")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2) instead of usage dumps."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(separate: str | None = None) -> argparse.ArgumentParser:
    """The parser of ``stickslip`` with every subcommand (each sets its ``handler``); with
    ``separate``, the parser of that family of :data:`_SEPARATE` instead (``"rig"``)."""
    from .. import __version__

    parser = _Parser(prog="stickslip", description="Numerical and experimental bifurcation "
                     "analysis of friction-induced stick-slip in flexible rotor systems.",
                     epilog=f"Also {_SEPARATE_HELP} (see stickslip rig --help).")
    parser.add_argument("--version", action="version", version=f"stickslip {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for family in (_SEPARATE[separate],) if separate is not None else _FAMILIES:
        family.add_commands(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 success, 2 bad input, 1 failed computation)."""
    program = argv is None  # the process is this command (console script, python -m)
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv[0] if argv and argv[0] in _SEPARATE else None)
    with handled():
        args = parser.parse_args(argv)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            code = _run(args)
        if code == 0:  # a failed command says one line: its error
            _report_warnings(args, caught)
    if program:  # a signal during the interpreter's shutdown ends it with this code
        exit_on_signal(code)
    return code


def _report_warnings(args: argparse.Namespace, caught: list[warnings.WarningMessage]) -> None:
    """The distinct warnings as one summary line on stderr (``stickslip CMD: warning: A;
    B``), none with ``--quiet``: Python's own format takes two lines per warning, with source
    code."""
    if getattr(args, "quiet", False) or not caught:
        return
    texts = list(dict.fromkeys(" ".join(str(item.message).split()) for item in caught))
    print(f"stickslip {args.command}: warning: {'; '.join(texts)}", file=sys.stderr)


#: output options of the commands: files (checked before any work, written all or nothing)
#: and folders (they may exist); the store is written as results arrive, for --resume
_OUTPUT_FILES = ("out", "json", "csv", "plot")
_OUTPUT_FOLDERS = ("report",)
_STORE = "store"


def _check_outputs(args: argparse.Namespace) -> tuple[list[str], list[str]]:
    """Every output path of a command, before it computes anything: an empty path (a shell
    variable that was not set) is an error, not a silently skipped output; files must be
    writable names and figures ``--plot`` .png, .svg or .pdf (:func:`._common.check_outputs`),
    and no two outputs may name the same file. ``reproduce --out`` is a folder. Returns the
    output files and folders (for the command's :func:`stickslip._io.transaction`)."""
    import os

    from ..errors import InputError
    from ._common import check_outputs

    names = [*_OUTPUT_FILES, *_OUTPUT_FOLDERS, _STORE]
    for name in names:
        if getattr(args, name, None) == "":
            raise InputError(f"--{name} is an empty path (give a file name)")
    folder_names = [*_OUTPUT_FOLDERS, *(["out"] if args.command == "reproduce" else [])]
    files = {n: getattr(args, n) for n in (*_OUTPUT_FILES, _STORE)
             if n not in folder_names and isinstance(getattr(args, n, None), str)}
    folders = [getattr(args, n) for n in folder_names
               if isinstance(getattr(args, n, None), str)]
    plot = files.get("plot")
    check_outputs(*(f for n, f in files.items() if n != "plot"),
                  figures=[plot] if plot is not None else [])
    seen: dict[str, str] = {}
    for name, path in files.items():
        key = os.path.realpath(path)
        if key in seen:
            raise InputError(f"--{seen[key]} and --{name} name the same file {path}: give each "
                             "output its own")
        seen[key] = name
    return [f for n, f in files.items() if n != _STORE], folders


def _run(args: argparse.Namespace) -> int:
    """The command's handler, with stickslip's errors turned into one line and an exit code;
    its outputs are written all or nothing (:func:`stickslip._io.transaction`)."""
    from .._io import transaction

    handler: Handler = args.handler
    try:
        files, folders = _check_outputs(args)
        with transaction(files, folders):
            return handler(args)
    except StickslipError as exc:
        print(f"stickslip {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except Terminated:
        print(f"stickslip {args.command}: terminated (nothing was written)", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"stickslip {args.command}: interrupted (nothing was written)", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (``stickslip rig show R | head``): stop quietly, as Unix tools
        # do; stdout is redirected so that the interpreter's final flush does not fail again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except MemoryError:
        print(f"stickslip {args.command}: error: {_out_of_memory()}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"stickslip {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # an unexpected failure: one line, traceback on request
        cause = _control_flow_cause(exc)
        if isinstance(cause, Terminated):
            print(f"stickslip {args.command}: terminated (nothing was written)", file=sys.stderr)
            return 143
        if isinstance(cause, KeyboardInterrupt):
            print(f"stickslip {args.command}: interrupted (nothing was written)", file=sys.stderr)
            return 130
        if cause is not None:
            raise cause from None  # SystemExit, a caller's own alarm: theirs to handle
        if os.environ.get("STICKSLIP_DEBUG"):
            raise
        print(f"stickslip {args.command}: internal error: {type(exc).__name__}: {exc} "
              "(set STICKSLIP_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1


def _control_flow_cause(exc: BaseException) -> BaseException | None:
    """The exception behind ``exc`` that is not an ``Exception`` (a ``KeyboardInterrupt``,
    :class:`Terminated`, ``SystemExit`` or a caller's own ``BaseException``), else None.

    A signal handler that raises while compiled code runs raises inside numba's dispatcher,
    which then reports ``SystemError: ... returned a result with an exception set`` with the
    handler's exception as its cause: the interruption itself, to be handled as one, not an
    internal error."""
    seen: set[int] = set()
    cause: BaseException | None = exc
    while cause is not None and id(cause) not in seen:
        seen.add(id(cause))
        if not isinstance(cause, Exception):
            return cause
        cause = cause.__cause__ or cause.__context__
    return None


def _out_of_memory() -> str:
    """The line for a computation that ran out of memory, naming the limit it met."""
    from ._common import memory_limit_text

    return (f"out of memory: the computation needs more than {memory_limit_text()}; use a "
            "smaller grid, range or sample rate (nothing was written)")
