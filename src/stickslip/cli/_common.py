"""What the command modules share: option types, the common options, parameter loading, and
the output tail through which every command that produces a result ends.

Nothing here imports numpy, numba or matplotlib at module level, so that ``stickslip --help``
stays fast; the commands import what they compute with inside their handlers.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from ..errors import InputError

if TYPE_CHECKING:
    from ..params import Parameters
    from ..rig import Rig

#: a command's handler: the parsed arguments in, the exit code out
Handler = Callable[[argparse.Namespace], int]


class Presentable(Protocol):
    """The part of the result interface (:class:`stickslip._result.Result`) that
    :func:`emit` calls; figures with options go through its ``draw`` argument."""

    def to_dict(self) -> dict[str, Any]: ...

    def to_json(self, path: str | Path) -> None: ...

    def summary(self) -> str: ...

    def plot(self, path: str | Path | None = None) -> Any: ...


PARAMS_HELP = "parameter file (default: Table 1)"
FIGURE_HELP = "figure (.png, .svg, .pdf)"
RIG_HELP = "a built-in rig (paper, oilwell-4dof) or a rig TOML file (see stickslip rig show)"
SET_HELP = "set a number of the system before running, by its parameter path (repeatable)"


def finite_float(text: str) -> float:
    """argparse type: a finite float (NaN and infinities are rejected with a one-line error)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


#: work limits of the commands (model time [s], samples, points, starts, workers), checked
#: before any work; STICKSLIP_WORK_LIMIT=<factor> raises them all on purpose
WORK_LIMITS = {"model_time": 1e6, "samples": 2e7, "points": 1e6, "starts": 1000,
               "workers": 256, "draws": 1e5}


def work_factor() -> float:
    """The factor of STICKSLIP_WORK_LIMIT (>= 1; 1 when unset or not a number)."""
    import os

    try:
        factor = float(os.environ.get("STICKSLIP_WORK_LIMIT", "1"))
    except ValueError:
        return 1.0
    return factor if factor >= 1 and factor == factor and factor != float("inf") else 1.0


def within_budget(what: str, amount: float, kind: str, advice: str) -> None:
    """Refuse work beyond the limit of ``kind`` (:data:`WORK_LIMITS`) with a line saying what
    to change.

    Raises
    ------
    InputError
        If ``amount`` (also NaN or infinite) exceeds the limit.
    """
    limit = WORK_LIMITS[kind] * work_factor()
    if not amount <= limit:
        raise InputError(f"{what} would be {amount:.3g}, beyond the limit of {limit:.3g}: "
                         f"{advice} (STICKSLIP_WORK_LIMIT=<factor> raises the limits on "
                         "purpose)")


def _memory_limit() -> tuple[float, str]:
    """The memory a command may still take [bytes] under the soft address-space limit
    (``ulimit -v``, RLIMIT_AS: the limit less what the process maps now) and that limit in
    words; without a limit, infinity and the memory the system has available
    (``/proc/meminfo``), named only."""
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        used = 0.0
        try:
            for line in Path("/proc/self/status").read_text().splitlines():
                if line.startswith("VmSize:"):
                    used = float(line.split()[1]) * 1024
        except (OSError, ValueError, IndexError):
            pass
        return max(soft - used, 0.0), f"the address-space limit (ulimit -v, RLIMIT_AS) of " \
            f"{soft / 2**30:.3g} GiB"
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                free = float(line.split()[1]) * 1024
                return float("inf"), f"the memory available ({free / 2**30:.3g} GiB)"
    except (OSError, ValueError, IndexError):
        pass
    return float("inf"), "the memory available"


def memory_limit_text() -> str:
    """The memory limit a command meets, in words (for an out-of-memory error)."""
    return _memory_limit()[1]


def within_memory(what: str, nbytes: float, advice: str) -> None:
    """Refuse, before any work, a computation whose arrays alone would take more memory than
    the process may still take under its address-space limit (:func:`_memory_limit`),
    naming the limit.

    Raises
    ------
    InputError
        If ``nbytes`` exceeds what is left under the limit.
    """
    left, limit = _memory_limit()
    if nbytes > left:
        raise InputError(f"{what} would take about {nbytes / 2**30:.3g} GiB of memory, more "
                         f"than is left under {limit}: {advice}")


#: memory of one steady state of a sweep or grid cell as the commands hold it (the result,
#: its dict in the store, the table row) [bytes], a generous estimate
BYTES_PER_RUN = 8192


def trajectory_bytes(samples: float, inertias: int) -> float:
    """Memory a trajectory of ``samples`` samples of a rig of ``inertias`` inertias takes
    while it is written (the arrays and their CSV text, twice) [bytes]."""
    return samples * (4 * inertias + 3) * 8 * 2


def bounded(kind: str, *, integer: bool = False, low: float = 0.0, inclusive: bool = False,
            option: str = "") -> Callable[[str], Any]:
    """argparse type: a finite number above ``low`` (or at it, when ``inclusive``) and within
    the work limit of ``kind`` (None: no upper limit), as an int with ``integer``."""
    def parse(text: str) -> Any:
        if integer:
            try:
                value: Any = int(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        else:
            value = finite_float(text)
        if not (value >= low if inclusive else value > low):
            raise argparse.ArgumentTypeError(f"{text} must be {'>=' if inclusive else '>'} "
                                             f"{low:g}")
        if kind:
            limit = WORK_LIMITS[kind] * work_factor()
            if value > limit:
                raise argparse.ArgumentTypeError(
                    f"{text} is beyond the limit of {limit:.3g} (STICKSLIP_WORK_LIMIT="
                    "<factor> raises the limits on purpose)")
        return value

    return parse


#: ``--workers``: a whole number of processes from 1 to the work limit
WORKERS = bounded("workers", integer=True, low=1, inclusive=True)


def add_executor_options(parser: argparse.ArgumentParser, tasks: str, stored: str) -> None:
    """``--scheduler``, ``--workers``, ``--store`` and ``--resume`` of a command that runs many
    independent tasks on the sweeps' executors: ``tasks`` names what runs in parallel (e.g.
    "the grid", "the samples"), ``stored`` what the store keeps (e.g. "finished samples")."""
    parser.add_argument("--scheduler", metavar="local|ADDRESS", help=f"run {tasks} on Dask: "
                        "'local' or the address of a scheduler")
    parser.add_argument("--workers", type=WORKERS, help=f"worker processes for {tasks} "
                        "(default: all cores; 1: in-process)")
    parser.add_argument("--store", metavar="FILE.jsonl", help=f"store {stored} in this file "
                        "as they finish (for --resume)")
    parser.add_argument("--resume", action="store_true", help="continue an interrupted run "
                        "from its --store (nothing finished is recomputed)")


def add_command(sub: Any, name: str, handler: Handler, *, help: str,
                description: str | None = None) -> argparse.ArgumentParser:
    """A subcommand ``name`` of ``sub`` (argparse's subparsers) run by ``handler``.

    It inherits the parser class of its parent (one-line errors), also for its own
    subcommands, because argparse's ``add_subparsers`` defaults to the parent's class.
    """
    parser: argparse.ArgumentParser = sub.add_parser(name, help=help, description=description)
    parser.set_defaults(handler=handler)
    return parser


def add_params(parser: argparse.ArgumentParser, help: str = PARAMS_HELP) -> None:
    """``--params FILE.toml``: the parameter file (read by :func:`load_params`)."""
    parser.add_argument("--params", metavar="FILE.toml", help=help)


def add_voltage_range(parser: argparse.ArgumentParser, *, u_max: float = 5.0,
                      explicit: bool = False) -> None:
    """``--u-min`` (default 0 V) and ``--u-max`` [V].

    With ``explicit`` both default to None, so that a command can tell whether they were
    given (:func:`voltage_range` fills in the defaults).
    """
    if explicit:
        parser.add_argument("--u-min", type=finite_float, default=None,
                            help="lowest voltage [V] (default 0)")
        parser.add_argument("--u-max", type=finite_float, default=None,
                            help=f"highest voltage [V] (default {u_max:g})")
        parser.set_defaults(u_max_default=u_max)
    else:
        parser.add_argument("--u-min", type=finite_float, default=0.0,
                            help="lowest voltage [V]")
        parser.add_argument("--u-max", type=finite_float, default=u_max,
                            help="highest voltage [V]")


def voltage_range(args: argparse.Namespace) -> tuple[float, float]:
    """``(--u-min, --u-max)`` with the defaults of :func:`add_voltage_range` filled in."""
    u_min = 0.0 if args.u_min is None else args.u_min
    u_max = getattr(args, "u_max_default", 5.0) if args.u_max is None else args.u_max
    return u_min, u_max


def add_system(parser: argparse.ArgumentParser, *, params: str | None = "--params",
               params_help: str = PARAMS_HELP) -> None:
    """The system a command runs on: ``--params FILE.toml`` (unless ``params`` is None: the
    command has its own, e.g. ``--initial``), ``--rig NAME|FILE`` and ``--set PATH=VALUE``
    (read by :func:`load_system`)."""
    if params is not None:
        add_params(parser, help=params_help)
    parser.add_argument("--rig", metavar="NAME|FILE", help=RIG_HELP)
    parser.add_argument("--set", type=setting, action="append", default=[],
                        metavar="PATH=VALUE", dest="settings", help=SET_HELP)


def setting(text: str) -> tuple[str, float]:
    """argparse type of ``--set``: ``PATH=VALUE`` with a finite number as value."""
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"{text!r} is not PATH=VALUE (e.g. bit.normal_force="
                                         "50000)")
    try:
        number = finite_float(value.strip())
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: the value {exc}") from None
    return name, number


def load_system(args: argparse.Namespace, *, params: str = "params",
                input_from: str | None = None) -> Rig:
    """The system of a command, as a rig: the rig of ``--rig``, else the parameter file of
    the option ``params`` (Table 1 without it; the reference set-up, named by Table 1), with
    every ``--set PATH=VALUE`` applied in order.

    ``--set input=V`` (or ``u=V``) gives the command's fixed input, read by
    :func:`fixed_input` like ``--input V``; a command whose input comes from elsewhere (its
    axis, a recording) names where in ``input_from`` and refuses it.

    Raises
    ------
    InputError
        For ``--rig`` together with a parameter file, an unknown rig or a malformed rig file,
        an unknown path (naming the nearest valid ones), ``--set`` of the input on a command
        that takes no fixed input, or a value the system's rules refuse.
    """
    from ..paths import ParameterPath
    from ..rig import Rig
    from ..system import as_rig

    file = getattr(args, params, None)
    if args.rig is not None:
        if file is not None:
            raise InputError(f"--rig and --{params}: give one of them (a rig's numbers are "
                             "changed with --set)")
        system = Rig.load(args.rig)
    else:
        system = as_rig(load_params(file))
    for name, value in args.settings:
        try:
            path = ParameterPath.on(system, name)
            if path.is_input:
                if input_from is not None:
                    raise InputError(f"this command takes no fixed input: {input_from}")
                args.set_input = value
                continue
            system, _ = path.set(system, None, value)
        except InputError as exc:
            raise InputError(f"--set {name}={value:g}: {exc}") from None
    if args.settings:
        system.check_finite()
    return system


def fixed_input(args: argparse.Namespace) -> float | None:
    """The input's value from ``--input``, its reference-set-up spelling ``--u`` or
    ``--set input=V`` (None if none is given; call after :func:`load_system`).

    Raises
    ------
    InputError
        If more than one is given.
    """
    given = [(flag, value) for flag, value in (("--u", getattr(args, "u", None)),
                                               ("--input", getattr(args, "input", None)),
                                               ("--set input", getattr(args, "set_input",
                                                                       None)))
             if value is not None]
    if len(given) > 1:
        raise InputError(f"{' and '.join(flag for flag, _ in given)} name the same input: "
                         "give one of them")
    return given[0][1] if given else None


def check_outputs(*paths: str | None, figures: Sequence[str | None] = ()) -> None:
    """Refuse, before anything is computed, output paths that cannot be written: an existing
    directory, a missing parent directory, or a figure (of ``figures``) whose name is not
    .png, .svg or .pdf; so that nothing is written when one output would fail."""
    for text in figures:
        if text and Path(text).suffix.lower() not in (".png", ".svg", ".pdf"):
            raise InputError(f"cannot save a figure as {text}: use a .png, .svg or .pdf name")
    for text in (*paths, *figures):
        if not text:
            continue
        path = Path(text)
        if path.is_dir():
            raise InputError(f"cannot write {path}: it is a directory")
        if not path.parent.is_dir():
            raise InputError(f"cannot write {path}: directory {path.parent} does not exist")


def load_params(path: str | None) -> Parameters:
    """Table 1 (nominal) without a path, else the validated TOML file at ``path``."""
    from ..params import Parameters

    return Parameters.nominal() if path is None else Parameters.from_toml(path)


def values(text: list[str]) -> list[float]:
    """Numbers, or one ``start:stop:step`` range (stop included when on the grid).

    Raises
    ------
    InputError
        Naming ``--values`` for text that is not numbers or a valid range.
    """
    if len(text) == 1 and ":" in text[0]:
        try:
            start, stop, step = (finite_float(v) for v in text[0].split(":"))
        except (ValueError, argparse.ArgumentTypeError):
            raise InputError(f"--values {text[0]!r}: expected start:stop:step, three finite "
                             "numbers") from None
        if not step > 0 or stop < start:
            raise InputError(f"--values {text[0]!r}: need step > 0 and stop >= start")
        return grid(start, stop, step)
    within_budget("the number of values", len(text), "points", "give fewer values")
    try:
        return [finite_float(v) for v in text]
    except argparse.ArgumentTypeError as exc:
        raise InputError(f"--values: {exc}") from None


def grid(start: float, stop: float, step: float) -> list[float]:
    """``start, start + step, ...`` up to ``stop`` (included when it lies on the grid, to a
    relative 1e-9 of a step); rounded to 12 decimals so that ``0.1 * 3`` prints as 0.3."""
    import math

    count = (stop - start) / step + 1e-9
    within_budget("the number of values", count + 1, "points",
                  "use a larger step or a shorter range")
    n = math.floor(count) + 1
    return [round(start + i * step, 12) for i in range(n)]


def emit(result: Presentable, *, files: Sequence[tuple[str | None, Callable[[str], object]]] = (),
         json: str | None = None, extra: Mapping[str, Any] | None = None,
         plot: str | None = None, draw: Callable[[str], object] | None = None,
         quiet: bool = False, before: Sequence[str] = (), after: Sequence[str] = ()) -> int:
    """The tail of every command that produces a result; returns the exit code 0.

    In this order: each ``(path, write)`` of ``files`` whose path is given, in the order given
    (the command's own outputs: ``--out``, ``--csv``); ``json`` (``result.to_json``, or
    ``to_dict()`` with the keys of ``extra`` added); ``plot``, the figure output (``--plot``,
    or ``--report DIR`` of identify), by ``result.plot(path)`` or ``draw(path)`` when given
    (figures with options, or several files); all are renamed into place together
    (:func:`stickslip._io.commit_outputs`; none if one fails); then, unless ``quiet``, the
    lines ``before``, ``result.summary()`` and the lines ``after`` on stdout.
    """
    from .._io import commit_outputs

    for path, write in files:
        if path:
            write(path)
    if json:
        if extra:
            from .._io import atomic_write_json

            atomic_write_json(Path(json), {**result.to_dict(), **extra})
        else:
            result.to_json(json)
    if plot:
        (draw or result.plot)(plot)
    commit_outputs()
    if not quiet:
        for line in before:
            print(line)
        print(result.summary())
        for line in after:
            print(line)
    return 0
