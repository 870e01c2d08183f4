"""The one call into the compiled integrator, and its raw result.

Private: :class:`stickslip.simulation.flow.Flow` is the front end that simulation, analysis,
sweeps and identification use. This module only marshals arguments into the kernel's
signature (:func:`stickslip._compiled.hybrid.integrate`) and its outputs into a record.
"""

from __future__ import annotations

import sys
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._codes import INFER_MODE, NONFINITE
from ..errors import IntegrationError
from ..model import CompiledModel
from ..vocabulary import COUNTER_NAMES, METHOD_CODES
from .inputs import InputSignal
from .options import SolverOptions, step_budget


class KernelResult(NamedTuple):
    """Raw output of one integrator run (see :func:`run_kernel`)."""

    status: int
    t: float
    y: NDArray[np.float64]
    modes: tuple[int, ...]
    y_out: NDArray[np.float64]
    modes_out: NDArray[np.int8]
    ev_t: NDArray[np.float64]
    ev_info: NDArray[np.int32]
    counters: dict[str, int]
    ex_t: NDArray[np.float64]
    ex_value: NDArray[np.float64]
    ex_info: NDArray[np.int32]


_announced = False
#: the kernel's friction-scale factors when none vary in time
_NO_SCALES = np.empty((0, 1))


def _announce_compilation(kernel: Any) -> None:
    """Say once on stderr that the kernels are being compiled (the first run after an
    install or upgrade waits for it, and a silent wait looks like a hang)."""
    global _announced
    if _announced:
        return
    _announced = True
    try:  # numba's cache index of the integrator: empty when it must be compiled
        compiled = bool(kernel._cache._cache_file._load_index())
    except Exception:  # a numba without this layout: say nothing rather than guess
        return
    if not compiled:
        print("stickslip: compiling the numerical kernels once (about 25 s; they are cached "
              "for later runs)", file=sys.stderr, flush=True)


def run_kernel(model: CompiledModel, y0: NDArray[np.float64], t0: float, t_end: float,
               signal: InputSignal, t_out: NDArray[np.float64], *, method: str = "event",
               eps: float = 0.0, options: SolverOptions = SolverOptions(),
               modes0: tuple[int, ...] | None = None, with_var: bool = False,
               record_extrema: bool = False) -> KernelResult:
    """Run the compiled integrator (or its Python copy, see :meth:`CompiledModel.dispatch`).

    ``y0`` holds the 2N states (twists, speeds, top angle); ``modes0`` entries of
    ``INFER_MODE`` (or None for all) mean "infer"; ``with_var`` adds the sensitivities to
    ``y`` (row-major (2N - 1) x 2N after the states); ``record_extrema`` records the local
    extrema of every velocity.
    """
    from .._compiled.hybrid import integrate

    _announce_compilation(integrate)
    kernel = model.dispatch(integrate,
                            input_at=signal.checked_func() if signal.is_callable else None)
    given = np.full(model.n, INFER_MODE, dtype=np.int64) if modes0 is None else \
        np.asarray(modes0, dtype=np.int64)
    if given.shape != (model.n,):
        raise ValueError(f"modes0 must hold one mode per inertia ({model.n}), not {given.shape}")
    try:
        out = kernel(np.ascontiguousarray(y0, dtype=np.float64), float(t0), float(t_end),
                     given, *model.kernel_args(), signal.times,
                     signal.values, _NO_SCALES if signal.scales is None else signal.scales,
                     np.ascontiguousarray(t_out, dtype=np.float64),
                     float(options.rtol), float(options.atol), float(options.h_max),
                     step_budget(options, t_end - t0), METHOD_CODES[method], float(eps),
                     bool(with_var),
                     bool(record_extrema), np.int64(options.pair_code(model.smooth)))
    except (ZeroDivisionError, FloatingPointError, OverflowError) as exc:
        # the arithmetic broke down (states or rates beyond the float range): a failed
        # integration, not an internal error
        raise IntegrationError(f"the integration from t = {t0:g} s broke down ({exc}): the "
                               "state or its rates left the floating-point range (initial "
                               f"state {np.array2string(np.asarray(y0), precision=3)})",
                               status=int(NONFINITE), t=float(t0)) from None
    (status, t, y, modes, y_out, modes_out, n_out, ev_t, ev_info, n_ev, counters, ex_t, ex_v,
     ex_info, n_ex) = out
    return KernelResult(int(status), float(t), y, tuple(int(m) for m in modes), y_out[:n_out],
                        modes_out[:n_out], ev_t[:n_ev].copy(), ev_info[:n_ev].copy(),
                        dict(zip(COUNTER_NAMES, (int(c) for c in counters), strict=True)),
                        ex_t[:n_ex].copy(), ex_v[:n_ex].copy(), ex_info[:n_ex].copy())
