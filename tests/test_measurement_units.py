"""Unit conversion of measured signals against closed forms (definitions of the units)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stickslip.errors import InputError
from stickslip.measurement import (
    angle_factor,
    angle_from_rad,
    angle_to_rad,
    column_to_si,
    speed_factor,
    speed_from_rad_s,
    speed_to_rad_s,
)
from stickslip.measurement.units import canonical_unit

# Definitions: 1 rev = 2 pi rad = 360 deg; 1 rpm = 1 rev/min = 2 pi / 60 rad/s; one count of an
# encoder with C counts per revolution = 2 pi / C rad.
ANGLES = [
    ("rad", 1.234, 1.234),
    ("deg", 180.0, math.pi),
    ("deg", 90.0, math.pi / 2),
    ("rev", 1.0, 2 * math.pi),
    ("rev", -2.5, -5 * math.pi),
]
SPEEDS = [
    ("rad/s", 3.0, 3.0),
    ("rpm", 60.0, 2 * math.pi),
    ("rpm", 1.0, 2 * math.pi / 60),
    ("deg/s", 360.0, 2 * math.pi),
    ("rev/s", 0.5, math.pi),
]


@pytest.mark.parametrize(("unit", "value", "rad"), ANGLES)
def test_angle_closed_forms(unit, value, rad):
    assert angle_to_rad(value, unit) == pytest.approx(rad, rel=1e-15)
    assert angle_from_rad(rad, unit) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize(("unit", "value", "rad_s"), SPEEDS)
def test_speed_closed_forms(unit, value, rad_s):
    assert speed_to_rad_s(value, unit) == pytest.approx(rad_s, rel=1e-15)
    assert speed_from_rad_s(rad_s, unit) == pytest.approx(value, rel=1e-15)


def test_counts_use_counts_per_rev():
    # 2000 counts/rev: 500 counts are a quarter turn, one count 2 pi / 2000 rad
    assert angle_to_rad(500, "counts", counts_per_rev=2000) == pytest.approx(math.pi / 2,
                                                                            rel=1e-15)
    assert angle_factor("counts", 2000) == pytest.approx(2 * math.pi / 2000, rel=1e-15)
    # 4000 counts/s with 8000 counts/rev is half a revolution per second
    assert speed_to_rad_s(4000, "counts/s", counts_per_rev=8000) == pytest.approx(math.pi,
                                                                                rel=1e-15)
    counts = np.arange(-3000, 3000, 7)
    back = angle_from_rad(angle_to_rad(counts, "counts", counts_per_rev=2048), "counts",
                          counts_per_rev=2048)
    np.testing.assert_allclose(back, counts, rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize("unit", ["rad", "deg", "rev"])
def test_angle_round_trip(unit):
    x = np.linspace(-50.0, 50.0, 101)
    np.testing.assert_allclose(angle_from_rad(angle_to_rad(x, unit), unit), x, rtol=1e-15,
                               atol=1e-13)


@pytest.mark.parametrize("unit", ["rad/s", "rpm", "deg/s", "rev/s"])
def test_speed_round_trip(unit):
    x = np.linspace(-50.0, 50.0, 101)
    np.testing.assert_allclose(speed_from_rad_s(speed_to_rad_s(x, unit), unit), x, rtol=1e-15,
                               atol=1e-13)


@pytest.mark.parametrize(("written", "quantity", "canonical"), [
    ("RPM", "speed", "rpm"), ("rev/min", "speed", "rpm"), ("rad / s", "speed", "rad/s"),
    ("Degrees", "angle", "deg"), ("cnt", "angle", "counts"), ("N*m", "torque", "N m"),
    ("Nm", "torque", "N m"), ("ms", "time", "ms"), ("mV", "voltage", "mV"),
])
def test_aliases_and_case(written, quantity, canonical):
    assert canonical_unit(written, quantity) == canonical


def test_column_to_si_dispatches_by_quantity():
    assert column_to_si("t", 1500.0, "ms") == pytest.approx(1.5, rel=1e-15)
    assert column_to_si("u", 250.0, "mV") == pytest.approx(0.25, rel=1e-15)
    assert column_to_si("theta_l", 90.0, "deg") == pytest.approx(math.pi / 2, rel=1e-15)
    assert column_to_si("omega_u", 30.0, "rpm") == pytest.approx(math.pi, rel=1e-15)
    assert column_to_si("torque", 5.0, "N mm") == pytest.approx(0.005, rel=1e-15)
    assert column_to_si("theta_u", 1000, "counts", counts_per_rev=4000) == pytest.approx(
        math.pi / 2, rel=1e-15)


def test_unknown_unit_names_unit_and_lists_known():
    with pytest.raises(InputError, match=r"unknown angle unit 'grad'.*rad, deg, rev, counts"):
        angle_factor("grad")
    with pytest.raises(InputError, match=r"unknown speed unit 'furlong/fortnight'.*rpm"):
        speed_factor("furlong/fortnight")
    # a unit of the wrong quantity is unknown for this one
    with pytest.raises(InputError, match="unknown angle unit 'rpm'"):
        angle_to_rad(1.0, "rpm")
    with pytest.raises(InputError, match="unknown time unit 'V'"):
        column_to_si("t", 1.0, "V")
    with pytest.raises(InputError, match="unknown column 'alpha'"):
        column_to_si("alpha", 1.0, "rad")


def test_counts_without_or_with_bad_counts_per_rev():
    with pytest.raises(InputError, match="needs counts_per_rev"):
        angle_to_rad(1.0, "counts")
    with pytest.raises(InputError, match="needs counts_per_rev"):
        speed_to_rad_s(1.0, "counts/s")
    for bad in (0, -2000, math.nan, math.inf, True, "many"):
        with pytest.raises(InputError, match="counts_per_rev"):
            angle_factor("counts", bad)
