"""Package-level properties: fast import, curated API."""

from __future__ import annotations

import subprocess
import sys

import stickslip


def test_import_does_not_load_numba_or_matplotlib():
    code = ("import sys, stickslip; p = stickslip.Parameters.nominal(); "
            "print('numba' in sys.modules, 'matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]


def test_public_api_resolves():
    for name in stickslip.__all__:
        assert getattr(stickslip, name) is not None
