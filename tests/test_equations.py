"""Reference values for cvtlab.equations.

Sources: the thesis (seed/000_70f30f007db9a2c1.txt, sections 3.3 and 4.2.1) as
corrected in validation/README.md case 1, and validation/README.md case 3.
"""

from __future__ import annotations

import math

import pytest

from cvtlab import equations as eq
from cvtlab.errors import UnitError
from cvtlab.units import Q_

LB = 0.45359237  # kg, exact
IN = 0.0254  # m, exact
LBF = 4.4482216152605  # N, exact (lb * g_n)
HP = 745.69987158227022  # W, 550 ft*lbf/s


# --- case 1: thesis section 4.2.1 sample calculations ------------------------

def test_eq10_power_one_lbft_one_rpm():
    # README case 1: 1 lb*ft at 1 rpm = 2*pi lb*ft/min = 1/5252 hp = 1.904e-4 hp
    # (the thesis prints 1/33,000 hp, dropping 2*pi).
    p = eq.power("1 lbf*ft", "1 rpm").to("hp").magnitude
    assert p == pytest.approx(1.904e-4, rel=5e-4)  # reference has 4 digits
    assert p == pytest.approx(1 / 5252.11, rel=1e-6)
    assert p == pytest.approx(2 * math.pi / 33000, rel=1e-12)  # hp = 33,000 lb*ft/min
    assert p != pytest.approx(1 / 33000, rel=0.1)  # not the printed value


def test_eq10_power_si_hand_calc():
    # independent: 100 N*m at 3000 rpm = 100 * 3000 * 2*pi / 60 W
    p = eq.power("100 N*m", "3000 rpm").to("W").magnitude
    assert p == pytest.approx(100 * 3000 * 2 * math.pi / 60, rel=1e-12)


def test_eq11_torque():
    # thesis 4.2.1: T = 1 lb * 1 ft = 1 lb*ft
    assert eq.torque("1 lbf", "1 ft").to("lbf*ft").magnitude == pytest.approx(1.0, rel=1e-12)
    assert eq.torque("1 lbf", "1 ft").to("N*m").magnitude == pytest.approx(LBF * 0.3048,
                                                                           rel=1e-12)


def test_eq12_moment_of_inertia():
    # thesis 4.2.1: I = 0.5 * 1 lb * (1 in)^2 = 0.5 lb*in^2
    i = eq.moment_of_inertia(0.5, "1 lb", "1 in")
    assert i.to("lb*in**2").magnitude == pytest.approx(0.5, rel=1e-12)
    assert i.to("kg*m**2").magnitude == pytest.approx(0.5 * LB * IN**2, rel=1e-12)


def test_eq13_side_force_sample():
    # README case 1: T = 1 lb*ft, SR = 1, r = 1 in (printed "ft"), 45 deg -> 6 lbf
    sf = eq.secondary_side_force("1 lbf*ft", 1, "1 in", "45 deg").to("lbf").magnitude
    assert sf == pytest.approx(6.0, rel=1e-9)
    # with r really 1 ft the answer is 0.5 lbf, not the printed 6
    sf_ft = eq.secondary_side_force("1 lbf*ft", 1, "1 ft", "45 deg").to("lbf").magnitude
    assert sf_ft == pytest.approx(0.5, rel=1e-9)


def test_eq14_belt_pressure_force():
    # thesis 4.2.1: Fbp = 1 lb - 1 lb = 0 lb
    assert eq.belt_pressure_force("1 lbf", "1 lbf").to("lbf").magnitude == pytest.approx(
        0.0, abs=1e-12)
    # hand calc: 200 lbf - 150 lbf = 50 lbf
    assert eq.belt_pressure_force("200 lbf", "150 lbf").to("N").magnitude == pytest.approx(
        50 * LBF, rel=1e-12)


def test_eq15_spring_pretension():
    # thesis 4.2.1: Fpt = 1 lb/in * (1 in - 1 in) = 0 lb
    assert eq.spring_pretension("1 lbf/in", "1 in", "1 in").to("lbf").magnitude == (
        pytest.approx(0.0, abs=1e-12))
    # hand calc: 60 lbf/in * (3 in - 1.875 in) = 67.5 lbf
    assert eq.spring_pretension("60 lbf/in", "3 in", "1.875 in").to("lbf").magnitude == (
        pytest.approx(67.5, rel=1e-12))


def test_eq16_efficiency():
    # thesis 4.2.1: 0.5 hp / 1 hp = 0.5; thesis 3.3 text: 120 hp in, 60 hp out
    assert eq.efficiency("0.5 hp", "1 hp").magnitude == pytest.approx(0.5, rel=1e-12)
    eta = eq.efficiency("60 hp", "120 hp")
    assert eta.dimensionless
    assert eta.magnitude == pytest.approx(0.5, rel=1e-12)
    # mixed units: 60 hp out of 120 hp given in W
    assert eq.efficiency("60 hp", f"{120 * HP} W").magnitude == pytest.approx(0.5, rel=1e-12)


def test_eq16_zero_driver_power():
    with pytest.raises(ValueError, match="driver_power"):
        eq.efficiency("1 hp", "0 W")


def test_eq4_centrifugal_force_hand_calc():
    # thesis flyweight mass 0.12 lb (section 3.2.3) at 2 in and 5000 rpm; by hand in SI:
    m = 0.12 * LB  # 0.054431 kg
    r = 2 * IN  # 0.0508 m
    omega = 5000 * 2 * math.pi / 60  # 523.599 rad/s
    expected = m * r * omega**2  # 758.068 N = 170.42 lbf
    fc = eq.centrifugal_force("0.12 lb", "2 in", "5000 rpm")
    assert fc.to("N").magnitude == pytest.approx(expected, rel=1e-12)
    assert fc.to("N").magnitude == pytest.approx(758.068, rel=1e-6)
    # m * v^2 / r with the tangential speed v = omega * r gives the same
    v = omega * r  # 26.60 m/s
    assert fc.to("N").magnitude == pytest.approx(m * v**2 / r, rel=1e-12)


def test_eq4_scaling():
    # Fc ~ m, ~ r, ~ omega^2 (thesis 2.2.3, at fixed angular speed)
    base = eq.centrifugal_force("50 g", "40 mm", "3000 rpm").to("N").magnitude
    assert eq.centrifugal_force("100 g", "40 mm", "3000 rpm").to("N").magnitude == (
        pytest.approx(2 * base, rel=1e-12))
    assert eq.centrifugal_force("50 g", "80 mm", "3000 rpm").to("N").magnitude == (
        pytest.approx(2 * base, rel=1e-12))
    assert eq.centrifugal_force("50 g", "40 mm", "6000 rpm").to("N").magnitude == (
        pytest.approx(4 * base, rel=1e-12))


# --- case 3: secondary side force for a Baja GX9 -----------------------------

def test_case3_baja_side_force():
    # README case 3: 25.4 N*m, ratio 3.9, ramp radius 46.04 mm, 33 deg -> 372 lbf.
    # Tolerance 0.5 lbf: the reference has 3 significant digits.
    sf = eq.secondary_side_force("25.4 N*m", 3.9, "46.04 mm", "33 deg").to("lbf").magnitude
    assert sf == pytest.approx(372.0, abs=0.5)
    # hand calc in SI: T*SR / (2 r tan a)
    hand = 25.4 * 3.9 / (2 * 0.04604 * math.tan(math.radians(33))) / LBF
    assert sf == pytest.approx(hand, rel=1e-12)


# --- errors ------------------------------------------------------------------

def test_bare_number_torque():
    with pytest.raises(UnitError, match="torque") as info:
        eq.power(100, "5500 rpm")
    assert info.value.key == "torque"


def test_wrong_dimension_mass_for_length():
    with pytest.raises(UnitError, match="radius") as info:
        eq.centrifugal_force("0.12 lb", "0.12 lb", "5000 rpm")
    assert info.value.key == "radius"


def test_angle_without_unit():
    for bad in (45, "45", Q_(0.785)):
        with pytest.raises(UnitError, match="ramp_angle"):
            eq.secondary_side_force("1 lbf*ft", 1, "1 in", bad)


def test_string_no_unit_and_wrong_kind():
    with pytest.raises(UnitError, match="lever_arm"):
        eq.torque("1 lbf", "1")
    with pytest.raises(UnitError, match="speed"):
        eq.power("1 lbf*ft", "30 mph")  # a linear speed is not an angular speed
    with pytest.raises(UnitError, match="driven_power"):
        eq.efficiency("60 lbf*ft", "120 hp")


def test_hertz_is_refused_for_angular_speed():
    # pint reads 1 Hz as 1 rad/s (not 2*pi rad/s); refuse rather than be off by 2*pi
    with pytest.raises(UnitError, match="speed"):
        eq.power("1 N*m", "10 Hz")
    assert eq.power("1 N*m", "1 revolution/s").to("W").magnitude == pytest.approx(
        2 * math.pi, rel=1e-12)


def test_side_force_domain():
    with pytest.raises(ValueError, match="ramp_angle"):
        eq.secondary_side_force("1 lbf*ft", 1, "1 in", "0 deg")
    with pytest.raises(ValueError, match="ramp_angle"):
        eq.secondary_side_force("1 lbf*ft", 1, "1 in", "90 deg")
    with pytest.raises(ValueError, match="ramp_radius"):
        eq.secondary_side_force("1 lbf*ft", 1, "0 in", "45 deg")


# --- strings and Quantities agree --------------------------------------------

@pytest.mark.parametrize(
    ("func", "strings"),
    [
        (eq.centrifugal_force, ("0.12 lb", "2 in", "5000 rpm")),
        (eq.power, ("25.4 N*m", "3600 rpm")),
        (eq.torque, ("10 lbf", "6 in")),
        (eq.moment_of_inertia, ("0.5", "1 lb", "1 in")),
        (eq.secondary_side_force, ("25.4 N*m", "3.9", "46.04 mm", "33 deg")),
        (eq.belt_pressure_force, ("200 lbf", "150 lbf")),
        (eq.spring_pretension, ("60 lbf/in", "3 in", "1.875 in")),
        (eq.efficiency, ("60 hp", "120 hp")),
    ],
)
def test_strings_and_quantities_agree(func, strings):
    from_strings = func(*strings)
    from_quantities = func(*(Q_(s) for s in strings))
    assert from_strings.units == from_quantities.units
    assert from_strings.magnitude == pytest.approx(from_quantities.magnitude, rel=1e-15)


def test_quantities_in_other_units_agree():
    # same flyweight case written in SI Quantities
    a = eq.centrifugal_force("0.12 lb", "2 in", "5000 rpm")
    b = eq.centrifugal_force(Q_(0.12 * LB, "kg"), Q_(2 * IN, "m"),
                             Q_(5000 * 2 * math.pi / 60, "rad/s"))
    assert a.to("N").magnitude == pytest.approx(b.to("N").magnitude, rel=1e-12)


def test_the_packages_conversion_factors_are_pints():
    """cvtlab.constants (used on SI floats, without pint) against pint's definitions."""
    from cvtlab import constants
    from cvtlab.units import Q_

    for name, unit, si in (("RPM", "rpm", "rad/s"), ("MPH", "mph", "m/s"), ("KMH", "km/h", "m/s"),
                           ("INCH", "in", "m"), ("FOOT", "ft", "m"), ("POUND", "lb", "kg"),
                           ("LBF", "lbf", "N"), ("LBF_FT", "lbf*ft", "N*m"),
                           ("DEG", "deg", "rad"), ("HP", "hp", "W"),
                           ("GRAVITY", "g_0", "m/s^2")):
        assert getattr(constants, name) == pytest.approx(Q_(1, unit).to(si).magnitude,
                                                         rel=1e-14), name
