#!/usr/bin/env python3
"""Fail when a test asserts a bound on wall-clock time.

A test that asserts "this took less than 30 s" passes on a fast machine and fails on a slow
one (or on the first run, which compiles the kernels): its verdict depends on the machine,
not on the code. Speed belongs to ``bench/`` (ratios measured in one run); hangs are caught
by the per-test timeout (pytest-timeout, ``pyproject.toml``).

The check reads every ``tests/**/*.py`` as a syntax tree and reports each ``assert`` whose
expression reads a clock: a call of ``time.time``, ``perf_counter``, ``monotonic``,
``process_time`` (and their ``_ns`` forms), ``timeit``, ``datetime.now``, a name bound in
the same function from such a call (``began = time.perf_counter()``) or from an expression
with one (``elapsed = time.perf_counter() - began``), or a result's ``elapsed`` counter
(``counters["elapsed"]``, ``.elapsed``). Usage: ``check_no_wall_clock.py [DIR ...]``
(default ``tests``); exit 1 with one line per finding, 0 if there is none.
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterator
from pathlib import Path

CLOCKS = {"time", "time_ns", "perf_counter", "perf_counter_ns", "monotonic", "monotonic_ns",
          "process_time", "process_time_ns", "thread_time", "thread_time_ns", "timeit",
          "default_timer", "now", "utcnow"}
TIMING_NAMES = {"elapsed", "wall_time", "wall_clock", "duration_s", "runtime"}


def _is_clock_call(node: ast.AST) -> bool:
    if not isinstance(node, ast.Call):
        return False
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
    if name not in CLOCKS:
        return False
    if name in ("now", "utcnow"):  # datetime.now(), not any .now()
        owner = func.value if isinstance(func, ast.Attribute) else None
        return isinstance(owner, ast.Name | ast.Attribute) and "datetime" in ast.unparse(owner)
    if name == "time" and isinstance(func, ast.Name):
        return True  # from time import time
    if name == "time" and isinstance(func, ast.Attribute):
        return ast.unparse(func.value) == "time"
    return True


def _reads_timing(node: ast.AST, timed: set[str]) -> bool:
    for sub in ast.walk(node):
        if _is_clock_call(sub):
            return True
        if isinstance(sub, ast.Name) and sub.id in timed:
            return True
        if isinstance(sub, ast.Attribute) and sub.attr in TIMING_NAMES:
            return True
        if isinstance(sub, ast.Subscript) and isinstance(sub.slice, ast.Constant) \
                and sub.slice.value in TIMING_NAMES:
            return True
    return False


def _scopes(tree: ast.Module) -> Iterator[ast.AST]:
    yield tree
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield node


def findings(path: Path) -> list[str]:
    """One line per assert of ``path`` that bounds a time reading."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out: list[str] = []
    seen: set[int] = set()
    for scope in _scopes(tree):
        body = list(ast.walk(scope))
        timed: set[str] = set()
        changed = True
        while changed:  # names bound from clock readings, and from those names
            changed = False
            for node in body:
                if isinstance(node, ast.Assign | ast.AnnAssign | ast.AugAssign) \
                        and node.value is not None and _reads_timing(node.value, timed):
                    targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                    for target in targets:
                        for name in ast.walk(target):
                            if isinstance(name, ast.Name) and name.id not in timed:
                                timed.add(name.id)
                                changed = True
        for node in body:
            if isinstance(node, ast.Assert) and node.lineno not in seen \
                    and _reads_timing(node.test, timed):
                seen.add(node.lineno)
                out.append(f"{path}:{node.lineno}: a test asserts on wall-clock time: "
                           f"{ast.unparse(node.test)[:80]}")
    return sorted(out)


def main(argv: list[str]) -> int:
    roots = [Path(a) for a in argv] or [Path("tests")]
    problems: list[str] = []
    for root in roots:
        files = sorted(root.rglob("*.py")) if root.is_dir() else [root]
        for path in files:
            problems.extend(findings(path))
    for line in problems:
        print(line)
    if problems:
        print(f"{len(problems)} wall-clock assertion(s): move speed claims to bench/ "
              "(ratios), guard hangs with the per-test timeout", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
