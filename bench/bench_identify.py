"""Benchmark: identification time against the number of samples, and where the time goes.

Synthetic recordings of the reference set-up (Table 1; random voltage steps of both signs,
+-3 V, holds of 2-6 s; 4096-count encoders whose angles jitter by about one count, 1.5e-3 rad)
are fitted with all 12 identifiable parameters free from 10 % off Table 1 (velocity residuals,
the defaults: 20-s pieces after a coarse pass). Printed per sampling rate (100 Hz to 2 kHz,
``--duration`` s each): the samples, the fit time, the simulations, the share of the time
spent in the compiled kernel (``run_kernel`` as the flow calls it, timed around every call),
the largest |estimate - truth| / standard error, and the fit time per sample (flat: the cost
grows linearly with the samples). Then the issue's two records: 200 s at 500 Hz and 59 s at
1 kHz (target: <= 20 s each on this machine).

Last, the velocity filter alone on 100 000 samples: the prepared ``SavitzkyGolay`` against
``scipy.signal.savgol_filter`` (what a careful user calls on a uniform grid), and on an
irregular grid against the per-sample local fits that were computed at every evaluation
before (the issue measured 0.1 s per call there).

Run:  python bench/bench_identify.py [--duration 60] [--rates 100 200 500 1000 2000]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from stickslip import Parameters
from stickslip.identify import FitOptions, identify
from stickslip.measurement import RandomSteps, synthetic_recording
from stickslip.measurement.differentiate import SavitzkyGolay, _local_fit_weights
from stickslip.simulation import flow

FREE = ["J_u", "T_su", "dT_su", "b_u", "db_u", "k_theta", "J_l", "T_sl", "T_cl", "omega_sl",
        "delta_sl", "b_l"]
TRUTH = Parameters.nominal()


class KernelClock:
    """Wall time spent inside the compiled kernel, summed over calls."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self._real = flow.run_kernel

    def __enter__(self) -> KernelClock:
        def timed(*args, **kwargs):
            began = time.perf_counter()
            try:
                return self._real(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - began

        flow.run_kernel = timed
        return self

    def __exit__(self, *exc) -> None:
        flow.run_kernel = self._real


def record(duration: float, rate: float, seed: int = 1):
    steps = RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=6.0, dac_rate=100.0,
                        min_jump=0.5, seed=seed)
    return synthetic_recording(TRUTH, steps, duration, sample_rate=rate, counts_per_rev=4096,
                               noise_std=1.5e-3, seed=1000 + seed)


def timed_fit(rec):
    off = TRUTH.replace(**{name: 1.1 * getattr(TRUTH, name) for name in FREE})
    with warnings.catch_warnings(), KernelClock() as clock:
        warnings.simplefilter("ignore")
        began = time.perf_counter()
        fit = identify(rec, free=FREE, initial=off, options=FitOptions())
        elapsed = time.perf_counter() - began
    z = max(abs(fit.estimates[n] - getattr(TRUTH, n)) / fit.standard_errors[n] for n in FREE)
    return fit, elapsed, clock.seconds, z


def median_time(call, repeats: int = 21) -> float:
    call()
    times = []
    for _ in range(repeats):
        began = time.perf_counter()
        call()
        times.append(time.perf_counter() - began)
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--rates", type=float, nargs="+",
                        default=[100.0, 200.0, 500.0, 1000.0, 2000.0])
    args = parser.parse_args()
    timed_fit(record(40.0, 100.0))  # compile and warm up

    print(f"12 free parameters from 10 % off Table 1, {args.duration:g}-s records, velocity "
          "residuals")
    print(f"{'rate':>7} {'samples':>8} {'fit':>8} {'sims':>6} {'kernel':>7} {'max|z|':>7} "
          f"{'us/sample':>10}")
    for rate in args.rates:
        rec = record(args.duration, rate)
        fit, elapsed, kernel, z = timed_fit(rec)
        print(f"{rate:6.0f}  {rec.t.size:8d} {elapsed:7.1f}s {fit.evaluations:6d} "
              f"{kernel / elapsed:6.0%} {z:7.2f} {1e6 * elapsed / rec.t.size:10.1f}")
    print("(kernel: share of the fit's time inside the compiled simulator; the rest is the "
          "filters, the residuals, the optimiser's linear algebra and Python)")

    print("\nthe issue's records (target <= 20 s each)")
    for duration, rate in ((200.0, 500.0), (59.0, 1000.0)):
        rec = record(duration, rate)
        fit, elapsed, kernel, z = timed_fit(rec)
        worst = min(fit.fit_percent.values())
        print(f"  {duration:5.0f} s at {rate:4.0f} Hz ({rec.t.size} samples): {elapsed:5.1f} s, "
              f"{fit.evaluations} simulations, kernel {kernel / elapsed:.0%}, fit >= "
              f"{worst:.2f} %, max |estimate - truth| / se = {z:.2f}")

    n, window = 100_000, 31
    t = np.arange(n) * 2e-3
    theta = np.cumsum(np.random.default_rng(0).normal(0.0, 1e-3, n))
    from scipy.signal import savgol_filter

    prepared = SavitzkyGolay(t, window)
    ours = median_time(lambda: prepared(theta))
    scipy_time = median_time(lambda: savgol_filter(theta, window, 2, deriv=1, delta=2e-3,
                                                   mode="interp"))
    print(f"\nvelocity filter, {n} samples, window {window}: prepared {1e3 * ours:.2f} ms, "
          f"scipy savgol_filter {1e3 * scipy_time:.2f} ms (ratio {scipy_time / ours:.1f}x)")
    jittered = t + np.random.default_rng(1).uniform(-2e-4, 2e-4, n)
    irregular = SavitzkyGolay(jittered, window)
    ours_irregular = median_time(lambda: irregular(theta))
    refit = median_time(lambda: _local_fit_weights(jittered, window, 2, 0, n), repeats=3)
    print(f"irregular grid: prepared {1e3 * ours_irregular:.2f} ms per call; refitting every "
          f"sample's polynomial, as each evaluation did before, {1e3 * refit:.0f} ms "
          f"(ratio {refit / ours_irregular:.0f}x)")


if __name__ == "__main__":
    main()
