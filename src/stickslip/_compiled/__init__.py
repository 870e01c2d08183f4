"""Compiled (numba) kernels: the hot loop and what it calls. Private; cached on disk.

Three decorators, chosen per function for speed *and* compile time (measured on the nominal
300 s simulation, see ``bench/bench_simulate.py``):

``kernel``
    An ordinary cached numba function.
``inlined``
    Inlined at numba-IR level into its callers. Calls between compiled functions pay atomic
    reference counting on every array argument, which was more than half of the run time;
    inlining everything removed it but made the first compilation take minutes, so only
    small leaves (friction branches, torques) and the vector field inside the Runge-Kutta
    step are inlined.
``leaf``
    Compiled without the numba runtime (``_nrt=False``): no reference counting at all. For
    functions that never allocate arrays (they only read and write arrays they are given).
    ``_nrt`` is a private numba option; the test suite exercises every such function.

Compile time is budgeted (a fresh install compiles once, in about 25 s): only the hot path,
the vector field inside the Runge-Kutta stages and the friction branch of the event-driven
model there, is inlined; every other use calls one compiled copy (:func:`with_globals` makes
the inlined variant from the same source). LLVM runs at level 2, which is as fast here.
Constants passed to a compiled callee are typed values (``np.int64(-1)``, ``np.bool_(False)``,
never a bare ``-1`` or ``False``, also as the first value of a variable passed on): numba
compiles the callee once more for every literal argument value it sees.
"""

from __future__ import annotations

import hashlib
import os
import types
from pathlib import Path
from typing import Any

import numba
from numba import njit as _njit

_STAMP = "stickslip-kernels.sha256"


def _invalidate_stale_cache() -> None:
    """Drop cached kernels compiled from other sources than these.

    numba invalidates a cached function only when its *own* source file changes, but our
    kernels inline functions from the other modules here: after an upgrade the cache could
    hold code built against an older coefficient layout. A hash of all kernel sources (and the
    numba version) is kept beside the cache; when it differs, the cached kernels are removed
    and recompiled on first use. That is done in every directory numba may cache them in
    (:func:`_cache_directories`): beside the sources, under ``NUMBA_CACHE_DIR``, and in the
    per-user cache numba falls back to for a read-only installation.
    """
    here = Path(__file__).parent
    digest = hashlib.sha256(numba.__version__.encode())
    for source in [*sorted(here.glob("*.py")), here.parent / "_codes.py"]:
        digest.update(source.read_bytes())
    stamp_text = digest.hexdigest()
    for cache, used in _cache_directories(here):
        stamp = cache / _STAMP
        try:
            if stamp.exists() and stamp.read_text() == stamp_text:
                continue
            if cache.is_dir():
                for stale in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
                    stale.unlink(missing_ok=True)
            elif not used:
                continue
            cache.mkdir(parents=True, exist_ok=True)
            stamp.write_text(stamp_text)
        except OSError:  # not writable: numba does not cache there either
            pass


def _cache_directories(here: Path) -> list[tuple[Path, bool]]:
    """``(directory, in use)`` for every place numba's cache locators may keep the kernels of
    the sources in ``here``: ``__pycache__`` beside them, ``NUMBA_CACHE_DIR/<subpath>`` when
    that variable is set (numba then caches there only) and the per-user cache directory
    ``<user cache>/numba/<subpath>``, with the subpath numba derives from the sources' folder
    (its ``_CacheLocator.get_suitable_cache_subpath``: the folder's name and a hash of its
    path). "In use": the directory numba writes new kernels to, which gets its stamp even
    before numba made it (a stamp missing beside fresh kernels would drop them again)."""
    from numba.core import caching, config

    source = str(here / "model.py")
    try:
        subpath = caching._CacheLocator.get_suitable_cache_subpath(source)
    except AttributeError:  # numba moved it: the same rule, here
        folder = os.path.dirname(os.path.abspath(source))
        subpath = "_".join([os.path.split(folder)[-1],
                            hashlib.sha1(folder.encode()).hexdigest()])
    user = Path(caching.AppDirs(appname="numba", appauthor=False).user_cache_dir) / subpath
    tree = here / "__pycache__"
    cache_dir = getattr(config, "CACHE_DIR", "")  # NUMBA_CACHE_DIR, as numba read it
    if cache_dir:
        return [(Path(cache_dir) / subpath, True), (tree, False), (user, False)]
    return [(tree, True), (user, not os.access(here, os.W_OK))]


_invalidate_stale_cache()

# LLVM at optimisation level 2 instead of numba's default 3: the kernels run as fast (measured:
# 300 s of the reference set-up in the same time within noise) and the first compilation takes
# about 18 s instead of about 27 s. A user's own NUMBA_OPT setting is respected.
if "NUMBA_OPT" not in os.environ:
    numba.config.OPT = type(numba.config.OPT)(2)  # type: ignore[attr-defined]

_numba_jit: Any = _njit

kernel: Any = _numba_jit(cache=True)
inlined: Any = _numba_jit(cache=True, inline="always")
leaf: Any = _numba_jit(cache=True, _nrt=False)


def with_globals(func: Any, **replacements: Any) -> Any:
    """A copy of the Python function ``func`` whose global names in ``replacements`` refer to
    other objects: the same source compiled twice, e.g. once calling a friction branch and
    once with it inlined (see :mod:`stickslip._compiled.model`)."""
    namespace = dict(func.__globals__)
    namespace.update(replacements)
    copy = types.FunctionType(func.__code__, namespace, func.__name__, func.__defaults__,
                              func.__closure__)
    copy.__qualname__ = func.__qualname__
    copy.__module__ = func.__module__
    return copy
