"""``reproduce``: the paper's model-based results as an HTML report."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import add_command


def add_commands(sub: Any) -> None:
    """Add reproduce to the subparsers ``sub``."""
    p = add_command(sub, "reproduce", _cmd_reproduce,
                    help="the paper's model-based results as an HTML report",
                    description="Regenerate Table 1, the friction curves, the nominal "
                    "bifurcation diagram with its special points, the three friction "
                    "studies, a brute-force sweep and a synthetic experiment over the "
                    "diagram, and time series in each regime; writes DIR/index.html with "
                    "figures (PNG/SVG) and raw results (JSON/CSV).")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--quick", action="store_true",
                   help="coarse version (well under a minute)")
    p.add_argument("--quiet", action="store_true", help="no progress display or summary")


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .._io import commit_outputs
    from ..report.reproduce import reproduce

    result = reproduce(args.out, quick=args.quick, quiet=args.quiet)
    commit_outputs()  # the report's files in place before the summary names them
    # a report, not a result (its files are the output): only the summary goes through here
    if not args.quiet:
        print(result.summary())
    return 0
