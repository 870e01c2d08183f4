"""Stick-slip statistics of a measured recording: the UFRJ laboratory drill-string rig.

Runs :func:`stickslip.experiment.analyze_record` on the bit speed (and bit torque) of
``175_completo.mat`` (see ``shared/data/ufrj-rig/README.md``): the window the original authors
calibrate on, the whole minute, the stability of the statistics across windows, and the
outliers of the top-speed channel. Prints a summary and writes a figure.

Usage::

    python examples/ufrj_stick_slip.py [MAT_FILE] [--figure PATH] [--window T0 T1]

MAT_FILE defaults to ``$STICKSLIP_UFRJ_DATA/175_completo.mat`` or, without that variable, to
``../shared/data/ufrj-rig/175_completo.mat`` beside the repository.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np

from stickslip.errors import StickslipError
from stickslip.experiment import analyze_record, stability_over_windows

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm
DATA_DIR = Path(os.environ.get("STICKSLIP_UFRJ_DATA",
                               Path(__file__).resolve().parents[2] / "shared" / "data"
                               / "ufrj-rig"))
DEFAULT_FILE = DATA_DIR / "175_completo.mat" if DATA_DIR.is_dir() else DATA_DIR
#: windows inside the sustained stick-slip between the long stick episodes at 28 and 50 s
STABILITY_WINDOWS = [(30.0, 38.0), (32.0, 40.0), (34.0, 42.0), (36.0, 44.0), (38.0, 46.0),
                     (40.0, 48.0), (37.0, 41.0), (30.0, 48.0)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mat_file", nargs="?", type=Path, default=DEFAULT_FILE)
    parser.add_argument("--figure", type=Path, default=Path("ufrj_stick_slip.png"),
                        help="figure of the analysed window (.png, .svg or .pdf)")
    parser.add_argument("--window", type=float, nargs=2, default=(37.0, 41.0),
                        metavar=("T0", "T1"), help="analysis window [s] (default 37 41)")
    args = parser.parse_args(argv)
    if not args.mat_file.is_file():
        print(f"UFRJ recording not found: {args.mat_file}\n"
              "give the path of 175_completo.mat, or set STICKSLIP_UFRJ_DATA to its folder",
              file=sys.stderr)
        return 2
    from scipy.io import loadmat

    data = loadmat(args.mat_file)
    t = data["Time_Sample_175_complete"].ravel()
    bit = data["Bit_Speed_Sample_175_complete"].ravel() * RPM
    top = data["Top_Speed_Sample_175_complete"].ravel() * RPM
    torque = data["Bit_Torque_Sample_175_complete"].ravel()
    try:
        window = analyze_record(t, bit, torque=torque, window=tuple(args.window))
        whole = analyze_record(t, bit)
        stability = stability_over_windows(t, bit, STABILITY_WINDOWS)
        top_speed = analyze_record(t, top)
        window.plot(args.figure)
    except StickslipError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

    print(f"UFRJ rig, {args.mat_file.name}: {t.size} samples, {t[0]:g} .. {t[-1]:g} s\n")
    print(f"bit speed, window {args.window[0]:g} .. {args.window[1]:g} s")
    print(window.summary())
    print(f"  in rpm: peak {window.peak_speed / RPM:.1f}, mean local max "
          f"{window.mean_local_max / RPM:.1f} +- {window.std_local_max / RPM:.1f}, mean "
          f"{window.omega_mean / RPM:.1f}; stick band {window.stick_threshold / RPM:.2f}")
    print("\nbit speed, whole record")
    print(whole.summary())
    long = whole.stick_phases[whole.stick_phases[:, 1] - whole.stick_phases[:, 0] > 1.0]
    print("  stick phases longer than 1 s: "
          + ", ".join(f"{a:.2f} .. {b:.2f} s" for a, b in long))
    print("\nstability across windows")
    print(stability.to_dataframe().drop(columns="regime")
          .to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print(stability.summary())
    events = top_speed.outliers.events()
    print(f"\ntop speed, whole record: {top_speed.outliers.count} outlier samples in "
          f"{len(events)} events, lowest reading {np.min(top) / RPM:.0f} rpm, lowest after "
          f"cleaning {np.min(top_speed.omega) / RPM:.0f} rpm")
    print("  first events [s]: " + ", ".join(f"{a:.3f}" for a, _ in events[:8]) + ", ...")
    print(f"\nfigure: {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
