"""Shared fixtures. Reference values carry their provenance where they are defined."""

from __future__ import annotations

import os

import pytest

from stickslip import Parameters


@pytest.fixture(scope="session")
def nominal() -> Parameters:
    """Table 1 of the paper (see reference/model.md)."""
    return Parameters.nominal()


def require_chromium() -> str:
    """The browser for the rendering tests, or skip; with STICKSLIP_REQUIRE_BROWSER=1 (set by
    .ci/run) fail instead, so that CI cannot pass by skipping.

    Called in the test body, not a fixture, so a missing browser is a FAILED test rather
    than a setup ERROR.
    """
    from stickslip.report.browser import find_chromium

    path = find_chromium()
    if path is None:
        message = "Chromium not installed (apt-get install chromium); .ci/run installs it"
        if os.environ.get("STICKSLIP_REQUIRE_BROWSER") == "1":
            pytest.fail(f"STICKSLIP_REQUIRE_BROWSER=1 but no browser found: {message}. "
                        "Set STICKSLIP_CHROMIUM to its path if it is installed elsewhere.",
                        pytrace=False)
        pytest.skip(message)
    return path
