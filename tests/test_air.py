"""Altitude and air-temperature correction of engine power (cvtlab.parts.air, engine fields).

References, each computed here independently of the module:

* ISA / U.S. Standard Atmosphere 1976, troposphere: p = 101325 (1 - 0.0065 h / 288.15)^5.25588
  Pa, and its printed table values 89875 Pa at 1000 m, 79495 Pa at 2000 m and 22632 Pa at
  the 11 km tropopause (U.S. Standard Atmosphere 1976, NOAA-S/T 76-1562, Table I; tolerance
  1e-4, the geometric/geopotential difference at 1 km is 2e-5);
* SAE J1349 (1990): CF = 1.18 (99 / p_d) sqrt((T + 273) / 298) - 0.18 (p_d kPa, T degC); at
  its own reference (99 kPa dry air, 25 degC) CF = 1 by definition.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import cvtlab
from cvtlab.errors import SetupError
from cvtlab.io.overrides import override_setup
from cvtlab.io.toml_writer import setup_to_toml
from cvtlab.parts import air

FT = 0.3048


def barometric(h_m: float) -> float:
    """ISA pressure, Pa, written out with the 1976 constants."""
    exponent = 9.80665 * 0.0289644 / (8.31432 * 0.0065)
    return 101325.0 * (1.0 - 0.0065 * h_m / 288.15) ** exponent


def j1349(p_kpa: float, t_c: float) -> float:
    return 1.18 * (99.0 / p_kpa) * math.sqrt((t_c + 273.0) / 298.0) - 0.18


@pytest.fixture(scope="module")
def baja():
    return cvtlab.example("baja-gx9-ch440")


@pytest.mark.parametrize("altitude, printed", [(1000.0, 89875.0), (2000.0, 79495.0),
                                               (11000.0, 22632.0)])
def test_isa_pressure_against_the_1976_tables(altitude, printed):
    assert air.isa_pressure(altitude) == pytest.approx(printed, rel=1e-4)
    assert air.isa_pressure(altitude) == pytest.approx(barometric(altitude), rel=1e-12)


def test_isa_temperature_and_density():
    assert air.isa_temperature(0.0) == pytest.approx(288.15, abs=1e-12)
    assert air.isa_temperature(1524.0) == pytest.approx(288.15 - 0.0065 * 1524.0, abs=1e-12)
    # ISA sea-level density 1.225 kg/m^3 (printed to 4 digits)
    assert air.air_density(101325.0, 288.15) == pytest.approx(1.225, abs=5e-5)


def test_j1349_is_one_at_its_reference():
    assert air.j1349_correction_factor(99e3, 298.15) == pytest.approx(1.0, abs=1e-12)
    assert air.density_correction_factor(99e3, 298.15) == pytest.approx(1.0, abs=1e-12)


def test_5000_ft_25_deg_c_scales_torque_at_every_speed(baja):
    high = override_setup(baja, ["engine.altitude=5000 ft", "engine.air_temperature=25 degC"])
    expected = 1.0 / j1349(barometric(5000 * FT) / 1e3, 25.0)
    assert 0.82 < expected < 0.84  # ~17 % down, the usual 3 %-per-1000-ft ballpark
    speeds = np.linspace(1800, 3000, 9) * 2 * math.pi / 60  # below the governor's band
    ratio = np.asarray(high.engine.torque(speeds)) / np.asarray(baja.engine.torque(speeds))
    np.testing.assert_allclose(ratio, expected, rtol=1e-12)
    assert high.engine.power_peak()[1] / baja.engine.power_peak()[1] == \
        pytest.approx(expected, rel=1e-12)


def test_the_solvers_see_the_corrected_engine(baja):
    high = override_setup(baja, ["engine.altitude=5000 ft"])
    model, base = cvtlab.build_model(high), cvtlab.build_model(baja)
    t_c = 15.0 - 6.5 * 5000 * FT / 1000.0  # ISA temperature there, degC
    expected = 1.0 / j1349(barometric(5000 * FT) / 1e3, t_c)
    omega = 3000 * 2 * math.pi / 60
    assert model.engine.torque(omega) / base.engine.torque(omega) == \
        pytest.approx(expected, rel=1e-9)


def test_two_stroke_uses_the_density_ratio(baja):
    two = override_setup(baja, ["engine.cycle=two-stroke", "engine.altitude=2000 m",
                                "engine.air_temperature=-10 degC"])
    density_ratio = (barometric(2000.0) / 99e3) * (298.0 / (-10.0 + 273.0))
    assert two.engine.air_correction == pytest.approx(density_ratio, rel=1e-12)


def test_turbo_holds_power_to_its_critical_altitude(baja):
    turbo = ["engine.aspiration=turbo", "engine.critical_altitude=3000 ft"]
    low = override_setup(baja, [*turbo, "engine.altitude=2500 ft"])
    assert low.engine.air_correction == 1.0
    high = override_setup(baja, [*turbo, "engine.altitude=8000 ft"])
    expected = 1.0 / (1.18 * barometric(3000 * FT) / barometric(8000 * FT) - 0.18)
    assert high.engine.air_correction == pytest.approx(expected, rel=1e-12)
    assert high.engine.air_correction < 1.0


def test_no_correction_by_default(baja):
    assert not baja.engine.corrected_for_air
    assert baja.engine.air_correction == 1.0


def test_temperature_alone_is_at_sea_level_pressure(baja):
    hot = override_setup(baja, ["engine.air_temperature=95 degF"])
    expected = 1.0 / j1349(101.325, (95.0 - 32.0) / 1.8)
    assert hot.engine.air_correction == pytest.approx(expected, rel=1e-12)


def test_altitude_round_trips_through_the_writer(baja, tmp_path):
    high = override_setup(baja, ["engine.altitude=5000 ft", "engine.air_temperature=25 degC"])
    path = tmp_path / "high.toml"
    path.write_text(setup_to_toml(high), encoding="utf-8")
    (tmp_path / "kohler-ch440-baja.csv").write_bytes(
        (baja.path.parent / "kohler-ch440-baja.csv").read_bytes())
    again = cvtlab.load_setup(path)
    assert again.engine.altitude == pytest.approx(5000 * FT, rel=1e-12)
    assert again.engine.air_temperature == pytest.approx(298.15, rel=1e-12)
    assert again.engine.air_correction == pytest.approx(high.engine.air_correction, rel=1e-12)


@pytest.mark.parametrize("override, words", [
    ("engine.altitude=5000", "no unit"),
    ("engine.altitude=20 km", "out of range"),
    ("engine.air_temperature=25", "no unit"),
    ("engine.air_temperature=500 degC", "out of range"),
    ("engine.cycle=rotary", "expected one of"),
    ("engine.aspiration=supercharged", "expected one of"),
    ("engine.critical_altitude=3000 ft", "for a turbocharged engine"),
])
def test_bad_air_values_are_setup_errors(baja, override, words):
    with pytest.raises(SetupError, match=words):
        override_setup(baja, [override])


def test_turbo_correction_needs_a_critical_altitude(baja):
    with pytest.raises(SetupError, match="critical_altitude"):
        override_setup(baja, ["engine.aspiration=turbo", "engine.altitude=5000 ft"])
