"""Conditions of an entry and its date, with units at the edges.

The user writes ``"2000 ft"``, ``"-5 degC"`` and ``"2024-08-06 14:30"``; the logbook stores
metres, kelvin and a naive wall-clock date-time, and shows them back as a tuner reads them
(``"2000 ft (610 m)"``, ``"-5.0 degC (23.0 degF)"``).
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import math
import re

from cvtlab.errors import UnitError
from cvtlab.logbook.errors import LogbookError

#: Snow conditions, the same words as the simulation's ``--snow``.
SNOW_CHOICES = ("none", "groomed", "packed", "powder")
#: Altitudes outside this range (m) are taken as a unit mistake (``"2000 km"``).
ALTITUDE_RANGE_M = (-1000.0, 10000.0)
#: Air temperatures outside this range (K) are taken as a unit mistake (``"-5 K"``).
AIR_TEMPERATURE_RANGE_K = (173.15, 343.15)
FEET_PER_METRE = 1.0 / 0.3048
_STARTS_WITH_NUMBER = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


@dataclasses.dataclass(frozen=True)
class Conditions:
    """Where and in what conditions an entry's runs were made (SI floats, None: not noted).

    Attributes
    ----------
    place, surface, driver, notes : str or None
        Free text (``"Maine test track"``, ``"packed dirt"``).
    altitude_m : float or None
        Altitude above sea level, m.
    air_temperature_k : float or None
        Air temperature, K.
    snow : str or None
        One of :data:`SNOW_CHOICES`.

    Examples
    --------
    >>> c = Conditions.parse(altitude="2000 ft", air_temperature="-5 degC", snow="packed")
    >>> round(c.altitude_m, 1), round(c.air_temperature_k, 2)
    (609.6, 268.15)
    >>> c.display()["altitude"], c.display()["air_temperature"]
    ('2000 ft (610 m)', '-5.0 degC (23.0 degF)')
    """

    place: str | None = None
    altitude_m: float | None = None
    air_temperature_k: float | None = None
    surface: str | None = None
    snow: str | None = None
    driver: str | None = None
    notes: str | None = None

    def __post_init__(self):
        if self.snow is not None and self.snow not in SNOW_CHOICES:
            raise LogbookError(f"conditions: snow must be one of {', '.join(SNOW_CHOICES)} "
                               f"(got {self.snow!r})")
        for name, value, (low, high) in (("altitude_m", self.altitude_m, ALTITUDE_RANGE_M),
                                         ("air_temperature_k", self.air_temperature_k,
                                          AIR_TEMPERATURE_RANGE_K)):
            if value is not None and not (math.isfinite(value) and low <= value <= high):
                raise LogbookError(f"conditions: {name} = {value!r} is outside "
                                   f"{low:g}..{high:g} (check the unit)")

    @classmethod
    def parse(cls, *, place=None, altitude=None, air_temperature=None, surface=None, snow=None,
              driver=None, notes=None) -> Conditions:
        """Conditions from user text: quantities with units (``"2000 ft"``, ``"-5 degC"``).

        Raises
        ------
        UnitError
            An altitude or temperature without a unit, or of the wrong dimension.
        LogbookError
            A value out of range, or an unknown snow condition.
        """
        return cls(place=_text(place), altitude_m=parse_altitude(altitude),
                   air_temperature_k=parse_temperature(air_temperature),
                   surface=_text(surface), snow=_text(snow), driver=_text(driver),
                   notes=_text(notes))

    def is_empty(self) -> bool:
        """True when nothing was noted."""
        return all(getattr(self, f.name) is None for f in dataclasses.fields(self))

    def as_dict(self) -> dict:
        """The stored values (SI), by column name."""
        return dataclasses.asdict(self)

    def display(self) -> dict[str, str]:
        """The noted conditions as text in a tuner's units (only those noted)."""
        shown = {"place": self.place, "altitude": format_altitude(self.altitude_m),
                 "air_temperature": format_temperature(self.air_temperature_k),
                 "surface": self.surface, "snow": self.snow, "driver": self.driver,
                 "notes": self.notes}
        return {key: value for key, value in shown.items() if value is not None}


def _text(value) -> str | None:
    """Stripped text, or None for nothing given."""
    if value is None:
        return None
    text = str(value).strip()
    return text or None


def parse_altitude(text) -> float | None:
    """An altitude with its unit -> metres (None passes through).

    Examples
    --------
    >>> round(parse_altitude("2000 ft"), 3)
    609.6
    """
    from cvtlab.units import to_si

    if _text(text) is None:
        return None
    try:
        return to_si(str(text), "length")
    except UnitError as exc:
        raise UnitError(exc.detail, file="conditions", key="altitude", value=text) from None


def parse_temperature(text) -> float | None:
    """An air temperature with its unit (``degC``, ``degF``, ``K``) -> kelvin.

    ``cvtlab.units`` has no temperature dimension (setups never needed one), and an offset
    unit needs care: ``"-5 degC"`` is 268.15 K, not a difference of 5 K.

    Examples
    --------
    >>> round(parse_temperature("-5 degC"), 2), round(parse_temperature("23 degF"), 2)
    (268.15, 268.15)
    """
    from cvtlab.units import Q_

    if _text(text) is None:
        return None
    given = str(text).strip()
    if not _STARTS_WITH_NUMBER.match(given) or _STARTS_WITH_NUMBER.fullmatch(given):
        raise UnitError("expected a number and a temperature unit, e.g. '-5 degC' or '23 degF'",
                        file="conditions", key="air_temperature", value=text)
    try:
        quantity = Q_(given)
        kelvin = float(quantity.to("K").magnitude)
    except Exception as exc:  # pint raises a handful of unrelated types for bad text
        raise UnitError(f"cannot read it as a temperature ({exc})", file="conditions",
                        key="air_temperature", value=text) from None
    return kelvin


def format_altitude(metres: float | None) -> str | None:
    """``"2000 ft (610 m)"`` (None passes through)."""
    if metres is None:
        return None
    return f"{metres * FEET_PER_METRE:.0f} ft ({metres:.0f} m)"


def format_temperature(kelvin: float | None) -> str | None:
    """``"-5.0 degC (23.0 degF)"`` (None passes through)."""
    if kelvin is None:
        return None
    celsius = kelvin - 273.15
    return f"{celsius:.1f} degC ({celsius * 9.0 / 5.0 + 32.0:.1f} degF)"


def parse_when(text) -> tuple[dt.datetime, str]:
    """``--when``: an ISO date or date-time -> (naive date-time, ``"date"`` or ``"time"``).

    The logbook keeps the wall-clock time of the session as the tuner wrote it; a time
    zone is refused rather than silently dropped.

    Examples
    --------
    >>> parse_when("2024-08-06")
    (datetime.datetime(2024, 8, 6, 0, 0), 'date')
    >>> parse_when("2024-08-06 14:30")
    (datetime.datetime(2024, 8, 6, 14, 30), 'time')
    """
    if isinstance(text, dt.datetime):
        value, precision = text, "time"
    elif isinstance(text, dt.date):
        value, precision = dt.datetime(text.year, text.month, text.day), "date"
    else:
        given = str(text).strip()
        try:
            if len(given) == 10:
                value, precision = dt.datetime.combine(dt.date.fromisoformat(given),
                                                       dt.time()), "date"
            else:
                value, precision = dt.datetime.fromisoformat(given), "time"
        except ValueError:
            raise LogbookError(f"--when: {text!r} is not an ISO date or date-time; expected "
                               f"e.g. 2024-08-06 or 2024-08-06T14:30") from None
    if value.tzinfo is not None:
        raise LogbookError(f"--when: {text!r} has a time zone; give the local date and time "
                           f"of the session, e.g. 2024-08-06T14:30")
    return value, precision


def format_when(value: dt.datetime, precision: str) -> str:
    """``"2024-08-06"`` or ``"2024-08-06 14:30"`` (seconds only when given)."""
    if precision == "date":
        return value.date().isoformat()
    return value.isoformat(sep=" ", timespec="seconds" if value.second else "minutes")


__all__ = ["Conditions", "SNOW_CHOICES", "format_altitude", "format_temperature",
           "format_when", "parse_altitude", "parse_temperature", "parse_when"]
