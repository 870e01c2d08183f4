"""Shared fixtures. Reference values carry their provenance where they are defined."""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

from stickslip import Parameters

# Hypothesis profiles of every generated test (tests/test_fuzz.py, tests/test_api_errors.py):
# "ci" (the default) keeps the run short; "slow" runs ten times as many; "campaign" is the
# long campaign of issue 32 (500 examples per test, over 2000 in all), run on purpose:
# HYPOTHESIS_PROFILE=campaign pytest tests/test_fuzz.py tests/test_api_errors.py
_PROFILE = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
settings.register_profile("ci", max_examples=30, **_PROFILE)
settings.register_profile("slow", max_examples=300, **_PROFILE)
settings.register_profile("campaign", max_examples=500, **_PROFILE)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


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
