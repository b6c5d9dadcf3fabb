"""The air an engine breathes: standard atmosphere and the power correction for altitude and
air temperature.

Standard atmosphere (ISA / U.S. Standard Atmosphere 1976, troposphere, 0-11 km)::

    T(h) = T0 - L h                       T0 = 288.15 K, L = 0.0065 K/m
    p(h) = p0 (1 - L h / T0)^(g0 M / (R L))   p0 = 101325 Pa, g0 M / (R L) = 5.25588

with ``h`` the geopotential altitude (it differs from the height above sea level by
``h^2 / 6371 km``: 0.02 % at 1500 m, neglected).

Power correction, SAE J1349 (1990 issue, "Engine Power Test Code - Spark Ignition and
Compression Ignition - Net Power Rating"), spark ignition, naturally aspirated::

    CF = 1.18 (99 / p_d) sqrt((T + 273) / 298) - 0.18       p_d in kPa, T in degC

``CF`` takes power observed at dry-air pressure ``p_d`` and intake temperature ``T`` to the
reference (99 kPa dry air, 25 degC); so an engine whose curve is rated at the reference
makes ``1 / CF`` of it in that air. The 1.18 / 0.18 split models a friction loss that does
not scale with the air (about 15 % of indicated power at the reference). What cvtlab
assumes for each engine (:func:`power_ratio`):

* four-stroke, naturally aspirated: J1349 as above;
* two-stroke, naturally aspirated: the charge a ported, crankcase-scavenged engine traps
  scales with the air density, so power is taken proportional to it,
  ``CF = (99 / p_d) ((T + 273) / 298)`` (the density ratio, in J1349's form and reference);
* turbocharged: the boost control holds the rated intake pressure up to the engine's
  critical altitude, so there is no correction at or below it; above it the compressor is
  at its limit and intake pressure falls with the ambient, ``CF = 1.18 p_crit / p - 0.18``
  (J1349's form on the pressure ratio; the charge temperature is taken as held by the
  intercooler). This is cvtlab's approximation, not part of J1349.

Humidity is not modelled: ``p_d`` is taken as the whole barometric pressure (at 25 degC and
50 % relative humidity the vapour is 1.6 kPa, so the correction is about 2 % optimistic).

Examples
--------
>>> round(isa_pressure(1524.0) / 1e3, 2)  # 5000 ft, kPa
84.31
>>> round(j1349_correction_factor(99e3, 298.15), 6)  # the reference itself
1.0
"""

from __future__ import annotations

import math

from cvtlab.errors import SetupError

#: ISA sea-level pressure (Pa) and temperature (K), troposphere lapse rate (K/m).
SEA_LEVEL_PRESSURE = 101325.0
SEA_LEVEL_TEMPERATURE = 288.15
LAPSE_RATE = 0.0065
#: g0 M / (R* L) with g0 = 9.80665 m/s^2, M = 0.0289644 kg/mol, R* = 8.31432 J/(mol K)
#: (U.S. Standard Atmosphere 1976).
BAROMETRIC_EXPONENT = 9.80665 * 0.0289644 / (8.31432 * LAPSE_RATE)
#: Top of the troposphere, m: the formulas above hold below it.
TROPOPAUSE = 11000.0
#: Specific gas constant of dry air, J/(kg K).
DRY_AIR_GAS_CONSTANT = 287.05
#: SAE J1349 reference: dry-air pressure (Pa) and the temperature written 298 (K).
J1349_PRESSURE = 99e3
J1349_TEMPERATURE = 298.0
CYCLES = ("four-stroke", "two-stroke")
ASPIRATIONS = ("natural", "turbo")


def _altitude(altitude: float) -> float:
    h = float(altitude)
    if not (math.isfinite(h) and -1000.0 <= h <= TROPOPAUSE):
        raise SetupError("the standard atmosphere is used between -1000 m and 11000 m "
                         "(the troposphere)", key="engine.altitude", value=altitude)
    return h


def isa_temperature(altitude: float) -> float:
    """Standard-atmosphere air temperature (K) at ``altitude`` (m)."""
    return SEA_LEVEL_TEMPERATURE - LAPSE_RATE * _altitude(altitude)


def isa_pressure(altitude: float) -> float:
    """Standard-atmosphere pressure (Pa) at ``altitude`` (m), the barometric formula.

    Examples
    --------
    >>> round(isa_pressure(0.0))
    101325
    >>> round(isa_pressure(11000.0))  # the tropopause, 22632 Pa in the 1976 tables
    22632
    """
    h = _altitude(altitude)
    return SEA_LEVEL_PRESSURE * (1.0 - LAPSE_RATE * h / SEA_LEVEL_TEMPERATURE) \
        ** BAROMETRIC_EXPONENT


def air_density(pressure: float, temperature: float) -> float:
    """Dry-air density (kg/m^3) from the ideal gas law, ``p / (R T)``.

    Examples
    --------
    >>> round(air_density(101325.0, 288.15), 4)  # the ISA sea-level 1.225 kg/m^3
    1.225
    """
    return float(pressure) / (DRY_AIR_GAS_CONSTANT * float(temperature))


def _celsius_ratio(temperature: float) -> float:
    """``(T + 273) / 298`` with T in degC, as J1349 writes it."""
    return (float(temperature) - 273.15 + 273.0) / J1349_TEMPERATURE


def j1349_correction_factor(dry_pressure: float, temperature: float) -> float:
    """SAE J1349 (1990) correction factor ``CF = 1.18 (99/p_d) sqrt((T+273)/298) - 0.18``.

    Parameters
    ----------
    dry_pressure : float
        Dry-air pressure, Pa.
    temperature : float
        Intake air temperature, K.

    Returns
    -------
    float
        CF: reference power / power observed in that air.
    """
    return 1.18 * (J1349_PRESSURE / float(dry_pressure)) * math.sqrt(
        _celsius_ratio(temperature)) - 0.18


def density_correction_factor(dry_pressure: float, temperature: float) -> float:
    """The density ratio ``(99/p_d) ((T+273)/298)`` (two-stroke assumption), T in K."""
    return (J1349_PRESSURE / float(dry_pressure)) * _celsius_ratio(temperature)


def power_ratio(altitude: float, temperature: float, *, cycle: str = "four-stroke",
                aspiration: str = "natural", critical_altitude: float | None = None) -> float:
    """Power (and torque, at every speed) in this air as a share of the rated curve.

    The rated curve is taken at the SAE J1349 reference (99 kPa dry air, 25 degC); the
    air is the standard-atmosphere pressure at ``altitude`` with the given temperature.

    Parameters
    ----------
    altitude : float
        m (geopotential, -1000 .. 11000 m).
    temperature : float
        Intake air temperature, K.
    cycle : {"four-stroke", "two-stroke"}
        J1349's correction, or the density ratio (module docstring).
    aspiration : {"natural", "turbo"}
    critical_altitude : float, optional
        Turbo: the altitude (m) up to which the boost control holds the rated intake
        pressure; required for a turbo engine.

    Returns
    -------
    float
        ``1 / CF``; 1 for a turbo at or below its critical altitude.

    Examples
    --------
    Four-stroke at 5000 ft on a 25 degC day: 17 % less power than the J1349 rating.

    >>> round(power_ratio(1524.0, 298.15), 4)
    0.8294
    """
    if cycle not in CYCLES:
        raise SetupError(f"expected one of {', '.join(CYCLES)}", key="engine.cycle",
                         value=cycle)
    if aspiration not in ASPIRATIONS:
        raise SetupError(f"expected one of {', '.join(ASPIRATIONS)}",
                         key="engine.aspiration", value=aspiration)
    pressure = isa_pressure(altitude)
    if aspiration == "turbo":
        if critical_altitude is None:
            raise SetupError("a turbocharged engine needs engine.critical_altitude (up to "
                             "where its boost control holds the rated intake pressure) for "
                             "an altitude correction", key="engine.critical_altitude")
        if altitude <= critical_altitude:
            return 1.0
        return 1.0 / (1.18 * isa_pressure(critical_altitude) / pressure - 0.18)
    if cycle == "two-stroke":
        return 1.0 / density_correction_factor(pressure, temperature)
    return 1.0 / j1349_correction_factor(pressure, temperature)


__all__ = ["ASPIRATIONS", "CYCLES", "air_density", "density_correction_factor",
           "isa_pressure", "isa_temperature", "j1349_correction_factor", "power_ratio"]
