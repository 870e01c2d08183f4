"""The ``stickslip`` command line.

Every command validates its input and turns stickslip's typed errors into one line on stderr
with a non-zero exit code (2 for bad input, 1 for a computation that failed); set
``STICKSLIP_DEBUG=1`` to see the traceback of an unexpected error.

One module per command family, each with an ``add_commands(subparsers)``:
:mod:`.model` (simulate, params, equilibria, diagram), :mod:`.sweep` (sweep, study),
:mod:`.data` (identify, excite), :mod:`.experiment` (experiment diagram|compare|analyze|
conditions) and :mod:`.reproduce`; :mod:`._common` holds the shared option types, parameter
loading and the output tail (:func:`._common.emit`).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from ..errors import StickslipError
from . import data, experiment, model, reproduce, sweep
from ._common import Handler

__all__ = ["build_parser", "main"]

#: the command families, in the order ``stickslip --help`` lists their commands
_FAMILIES = (model, sweep, data, experiment, reproduce)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2) instead of usage dumps."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``stickslip`` with every subcommand (each sets its ``handler``)."""
    from .. import __version__

    parser = _Parser(prog="stickslip", description="Numerical and experimental bifurcation "
                     "analysis of friction-induced stick-slip in flexible rotor systems.")
    parser.add_argument("--version", action="version", version=f"stickslip {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for family in _FAMILIES:
        family.add_commands(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 success, 2 bad input, 1 failed computation)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler = args.handler
    try:
        return handler(args)
    except StickslipError as exc:
        print(f"stickslip {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"stickslip {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        print(f"stickslip {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # an unexpected failure: one line, traceback on request
        if os.environ.get("STICKSLIP_DEBUG"):
            raise
        print(f"stickslip {args.command}: internal error: {type(exc).__name__}: {exc} "
              "(set STICKSLIP_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1
