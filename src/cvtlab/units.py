"""The single pint unit registry of cvtlab and the parsing of quantity strings.

Units live at the edges: setup files and the :mod:`cvtlab.equations` functions
take quantities; everything inside works on SI floats (pint in an inner loop
is about 100x slower).

pint is the one authority on units, built once and only when needed (``ureg`` and ``Q_``
are created on first use, from pint's own definition cache): the common units of setup
files are read through :mod:`cvtlab.unit_table`, a table generated from pint and held to it
by the tests, so loading a setup and running a solver need no registry at all. Anything the
table does not hold (and every error message) goes through pint.
"""

from __future__ import annotations

import math
import re

from cvtlab.constants import (  # noqa: F401  (re-exported: the package's one set)
    DEG,
    FOOT,
    GRAVITY,
    HP,
    INCH,
    KMH,
    LBF,
    LBF_FT,
    MPH,
    POUND,
    RPM,
)
from cvtlab.errors import UnitError

_REGISTRY = None


def registry():
    """The package's pint registry (built on first use)."""
    global _REGISTRY
    if _REGISTRY is None:
        import pint

        try:
            _REGISTRY = pint.UnitRegistry(autoconvert_offset_to_baseunit=True,
                                          cache_folder=":auto:")
        except Exception:  # an unwritable or broken cache: build it afresh
            _REGISTRY = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
        _REGISTRY.formatter.default_format = "~P"
    return _REGISTRY


def __getattr__(name):
    if name == "ureg":
        return registry()
    if name == "Q_":
        return registry().Quantity
    raise AttributeError(f"module 'cvtlab.units' has no attribute {name!r}")


# Dimensions used by the setup schema, as pint dimensionality strings; the
# value is the SI unit a float of that dimension is stored in.
DIMENSIONS: dict[str, str] = {
    "length": "m",
    "mass": "kg",
    "angle": "rad",
    "angular_speed": "rad/s",
    "torque": "N*m",
    "force": "N",
    "stiffness": "N/m",
    "torsion_stiffness": "N*m/rad",
    "inertia": "kg*m^2",
    "speed": "m/s",
    "time": "s",
    "area": "m^2",
    "density": "kg/m^3",
    "mass_per_length": "kg/m",
    "power": "W",
    "rotational_damping": "N*m*s/rad",
    "linear_damping": "N*s/m",
    "inverse_length": "1/m",
    "first_moment": "kg*m",
    "temperature": "K",
    "pressure": "Pa",
    "dimensionless": "",
}

_ANGLE_WORDS = ("rad", "rev", "deg", "turn", "rpm", "cycle", "°", "rps")
_TOKEN = re.compile(r"^([A-Za-z%]+)(?:(?:\^|\*\*)([-+]?\d+))?$")
_QUANTITY_TEXT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S.*?)?\s*$")


def _table_unit(unit: str):
    """``(SI factor, dimension exponents)`` of a product/quotient of table units such as
    ``lbf*in/deg``, ``kg*m^2`` or ``1/mm``; None if any part is not in the table."""
    from cvtlab.unit_table import UNITS

    factor, dims = 1.0, [0] * 7
    text = unit.replace(" ", "").replace("**", "^")
    if not text or "(" in text or "//" in text:
        return None
    parts = re.split(r"([*/])", text)
    if parts[0] == "1" and len(parts) > 1 and parts[1] == "/":
        parts = parts[2:]
        parts.insert(0, "/")
    else:
        parts.insert(0, "*")
    for op, token in zip(parts[::2], parts[1::2], strict=False):
        match = _TOKEN.match(token)
        if op not in "*/" or match is None:
            return None
        symbol, power = match.group(1), int(match.group(2) or 1)
        symbol = "percent" if symbol == "%" else symbol
        if symbol not in UNITS:
            return None
        sign = 1 if op == "*" else -1
        f, d = UNITS[symbol]
        factor *= f ** (sign * power)
        dims = [a + sign * power * b for a, b in zip(dims, d, strict=True)]
    return factor, tuple(dims)


def _fast_si(value, dimension: str):
    """The SI float of a plain quantity string in table units, or None (then pint reads
    it: other units, and every error message)."""
    from cvtlab.unit_table import DIMENSION_VECTORS

    if not isinstance(value, str):
        return None
    match = _QUANTITY_TEXT.match(value)
    if match is None:
        return None
    if match.group(2) is None:  # a bare number: only a dimensionless field reads it
        if dimension != "dimensionless":
            return None
        number = float(match.group(1))
        return number if math.isfinite(number) else None
    unit = match.group(2)
    found = _table_unit(unit)
    if found is None or found[1] != DIMENSION_VECTORS[dimension]:
        return None
    angle_needed = dimension in ("angle", "angular_speed", "torsion_stiffness",
                                 "rotational_damping")
    if angle_needed and not any(word in unit.lower() for word in _ANGLE_WORDS):
        return None
    number = float(match.group(1)) * found[0]
    return number if math.isfinite(number) else None

_NUMBER_ONLY = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")


def _si_unit(dimension: str):
    ureg = registry()
    return ureg.Unit(DIMENSIONS[dimension]) if DIMENSIONS[dimension] else ureg.dimensionless


def _dimensionality(dimension: str):
    if dimension == "angle" or dimension == "dimensionless":
        return registry().dimensionless.dimensionality
    return _si_unit(dimension).dimensionality


def _check_angle_units(quantity, text: str, dimension: str) -> None:
    """Radians are dimensionless in pint; make 'rpm' vs 'Hz' vs bare numbers explicit."""
    units = str(quantity.units)
    if dimension == "angle" and quantity.dimensionless and units in ("", "dimensionless"):
        raise UnitError(f"an angle needs a unit such as 'deg' or 'rad' (value {text!r})")
    if dimension in ("angular_speed", "torsion_stiffness", "rotational_damping") and not any(
            word in units.lower() for word in _ANGLE_WORDS):
        # pint treats the radian as dimensionless, so 1 Hz would silently become
        # 1 rad/s: the 2 pi the thesis's eq 10 sample lost. Demand an angle unit.
        raise UnitError(f"{text!r} has no angle in its unit; write e.g. 'rpm', 'rad/s' or "
                        f"'turn/s' (1 Hz is ambiguous: 1 turn/s or 1 rad/s)")


def parse_quantity(value: object, dimension: str):
    """Parse a quantity string (or accept a pint Quantity) of a given dimension.

    Parameters
    ----------
    value : str or pint.Quantity
        E.g. ``"60 lbf/in"``, ``"536 g"``, ``"38 deg"``.
    dimension : str
        A key of :data:`DIMENSIONS`.

    Returns
    -------
    pint.Quantity

    Raises
    ------
    UnitError
        No unit, unknown unit, or wrong dimension.

    Examples
    --------
    >>> parse_quantity("60 lbf/in", "stiffness").to("N/m").magnitude  # doctest: +ELLIPSIS
    10507.6...
    """
    if dimension not in DIMENSIONS:
        raise KeyError(f"unknown dimension {dimension!r}")
    import pint

    if isinstance(value, pint.Quantity):
        quantity = value
        text = str(value)
    elif isinstance(value, bool):
        raise UnitError(f"expected a quantity of dimension {dimension}, not a boolean")
    elif isinstance(value, int | float):
        if not math.isfinite(value):
            raise UnitError(f"{value!r} is not a finite number")
        if dimension == "dimensionless":
            return registry().Quantity(float(value), "")
        raise UnitError(
            f"a bare number has no unit; write it as a string with a unit of "
            f"{dimension} (e.g. '{value} {example_unit(dimension)}')"
        )
    elif isinstance(value, str):
        text = value.strip()
        if not text:
            raise UnitError("empty value; expected a quantity such as "
                            f"'1 {example_unit(dimension)}'")
        if _NUMBER_ONLY.match(text) and dimension != "dimensionless":
            raise UnitError(
                f"{text!r} has no unit; expected a quantity of {dimension} "
                f"such as '{text} {example_unit(dimension)}'"
            )
        try:
            quantity = registry().Quantity(text)
        except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError,
                AttributeError, TypeError, ValueError, SyntaxError, AssertionError) as exc:
            raise UnitError(f"cannot read {text!r} as a quantity ({exc})") from None
        if not isinstance(quantity, pint.Quantity):
            quantity = registry().Quantity(float(quantity), "")
    else:
        raise UnitError(f"expected a quantity string of {dimension}, got {type(value).__name__}")
    if not quantity.check(_dimensionality(dimension)):
        expected = ("a plain number (dimensionless, e.g. '0.9')" if dimension == "dimensionless"
                    else f"{dimension} (e.g. '{example_unit(dimension)}')")
        raise UnitError(f"{text!r} has dimension {quantity.dimensionality}; expected {expected}")
    _check_angle_units(quantity, text, dimension)
    magnitude = quantity.magnitude
    if not isinstance(magnitude, int | float) or not math.isfinite(float(magnitude)):
        raise UnitError(f"{text!r} is not a finite number")
    return quantity


def to_si(value: object, dimension: str) -> float:
    """Parse ``value`` and return it as an SI float (rad, rad/s, N*m, ...).

    Examples
    --------
    >>> round(to_si("5500 rpm", "angular_speed"), 3)
    575.959
    """
    if dimension not in DIMENSIONS:
        raise KeyError(f"unknown dimension {dimension!r}")
    if isinstance(value, int | float) and not isinstance(value, bool) and \
            dimension == "dimensionless" and math.isfinite(value):
        return float(value)
    fast = _fast_si(value, dimension)
    if fast is not None:
        return fast
    quantity = parse_quantity(value, dimension)
    unit = DIMENSIONS[dimension]
    return float(quantity.to(unit).magnitude) if unit else float(quantity.to("").magnitude)


_EXAMPLE_UNITS = {
    "length": "in", "mass": "g", "angle": "deg", "angular_speed": "rpm",
    "torque": "lbf*ft", "force": "lbf", "stiffness": "lbf/in",
    "torsion_stiffness": "lbf*in/deg", "inertia": "kg*m^2", "speed": "mph",
    "time": "s", "area": "m^2", "density": "kg/m^3", "mass_per_length": "kg/m",
    "power": "hp", "rotational_damping": "N*m*s/rad", "linear_damping": "lbf/mph",
    "inverse_length": "1/mm", "first_moment": "kg*m", "temperature": "degC", "pressure": "kPa",
    "dimensionless": "",
}


def example_unit(dimension: str) -> str:
    """A unit a user would write for ``dimension`` (used in messages and docs)."""
    return _EXAMPLE_UNITS[dimension]


def from_si(si_value: float, dimension: str, unit: str) -> float:
    """An SI float in ``unit`` (a table unit needs no registry)."""
    found = _table_unit(unit)
    if found is not None:
        return si_value / found[0]
    return float(registry().Quantity(si_value, DIMENSIONS[dimension]).to(unit).magnitude)


def format_quantity(si_value: float, dimension: str, unit: str | None = None,
                    digits: int = 6) -> str:
    """Write an SI float back as a quantity string, e.g. ``"60 lbf/in"``."""
    unit = unit or example_unit(dimension)
    if not unit:
        return f"{si_value:.{digits}g}"
    value = from_si(si_value, dimension, unit)
    return f"{value:.{digits}g} {unit}"
