"""Shared fixtures. Reference values carry their provenance where they are defined."""

from __future__ import annotations

import pytest

from stickslip import Parameters


@pytest.fixture(scope="session")
def nominal() -> Parameters:
    """Table 1 of the paper (Mihajlovic et al.; values in ``Parameters.nominal``)."""
    return Parameters.nominal()
