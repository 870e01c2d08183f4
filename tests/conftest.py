"""Shared fixtures. Reference values carry their provenance where they are defined."""

from __future__ import annotations

import pytest

from stickslip import Parameters


@pytest.fixture(scope="session")
def nominal() -> Parameters:
    """Table 1 of the paper (Mihajlovic et al.; values in ``Parameters.nominal``)."""
    return Parameters.nominal()


@pytest.fixture(scope="session")
def diagram(nominal):
    """The nominal bifurcation diagram over 0-5 V (the paper's Figure 7), computed once per
    test run for every module that inspects it."""
    from stickslip import bifurcation_diagram

    return bifurcation_diagram(nominal, 0.0, 5.0, quiet=True)


@pytest.fixture(params=["dp5", "dp8"])
def pair(request) -> str:
    """Both Runge-Kutta pairs of the integrator (issue 31: the closed-form cases run on the
    8th-order pair as on the 5th-order one)."""
    return request.param
