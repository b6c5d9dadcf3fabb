"""Field specifications shared by all parts: one source for loading, checking,
saving and documenting a setup file.

A part is a frozen dataclass whose fields are declared with :func:`quantity`,
:func:`number`, :func:`integer`, :func:`text` or :func:`flag`. The metadata on
each field (dimension, range, default, meaning) drives the loader in
:mod:`cvtlab.io.setup_file`, the ``--set`` overrides and the setup-file reference of the
docs (:mod:`cvtlab.io.reference`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import Any

REQUIRED = dataclasses.MISSING


def _meta(kind: str, doc: str, **extra: Any) -> dict[str, Any]:
    return {"kind": kind, "doc": doc, **extra}


def quantity(dimension: str, doc: str, *, default: Any = REQUIRED, minimum: float | None = None,
             maximum: float | None = None, exclusive_minimum: bool = False,
             exclusive_maximum: bool = False, unit: str | None = None, optional: bool = False):
    """A dimensional field stored as an SI float.

    ``minimum``/``maximum`` are SI values. ``unit`` is the unit the field is
    written back in (defaults to the dimension's usual unit). ``optional``
    fields default to ``None`` (absent).
    """
    if optional:
        default = None
    return field(default=default, metadata=_meta(
        "quantity", doc, dimension=dimension, minimum=minimum, maximum=maximum,
        exclusive_minimum=exclusive_minimum, exclusive_maximum=exclusive_maximum, unit=unit,
        optional=optional))


def number(doc: str, *, default: Any = REQUIRED, minimum: float | None = None,
           maximum: float | None = None, exclusive_minimum: bool = False,
           exclusive_maximum: bool = False, optional: bool = False):
    """A dimensionless float (a bare number is allowed)."""
    if optional:
        default = None
    return field(default=default, metadata=_meta(
        "quantity", doc, dimension="dimensionless", minimum=minimum, maximum=maximum,
        exclusive_minimum=exclusive_minimum, exclusive_maximum=exclusive_maximum, unit="",
        optional=optional))


def integer(doc: str, *, default: Any = REQUIRED, minimum: int | None = None,
            maximum: int | None = None):
    """A whole number (a count)."""
    return field(default=default, metadata=_meta("integer", doc, minimum=minimum,
                                                 maximum=maximum))


def text(doc: str, *, default: Any = "", choices: tuple[str, ...] | None = None):
    """A string; ``choices`` restricts it to named options."""
    return field(default=default, metadata=_meta("text", doc, choices=choices))


def flag(doc: str, *, default: bool = False):
    """A true/false value (TOML boolean, never a string)."""
    return field(default=default, metadata=_meta("flag", doc))


def special(kind: str, doc: str, *, default: Any = None):
    """A structured field with its own reader (torque curve, helix segments, ...)."""
    return field(default=default, metadata=_meta(kind, doc))


def table_list(doc: str, keys: dict[str, str], *, required: tuple[str, ...] = ()):
    """A list of TOML tables ``[[section.field]]`` whose keys have the given dimensions
    (a dimension name, ``"text"``, ``"flag"`` or ``"<dimension> list"``). Stored as a
    tuple of dicts of SI floats, strings and booleans; absent means ``None``."""
    return field(default=None, metadata=_meta("table_list", doc, keys=keys, required=required))


def part_fields(cls) -> list[dataclasses.Field]:
    """The schema fields of a part class, in declaration order."""
    return [f for f in dataclasses.fields(cls) if "kind" in f.metadata]


def in_range(value: float, meta: dict) -> bool:
    """Whether an SI ``value`` lies inside the field's ``minimum``/``maximum``."""
    low, high = meta.get("minimum"), meta.get("maximum")
    too_low = low is not None and (value <= low if meta.get("exclusive_minimum") else value < low)
    too_high = high is not None and (value >= high if meta.get("exclusive_maximum")
                                     else value > high)
    return not (too_low or too_high)


def range_text(meta: dict) -> str:
    """The field's range in its own unit, e.g. ``">= -45 deg and <= 45 deg"``."""
    from cvtlab.units import example_unit, format_quantity

    dimension = meta.get("dimension", "dimensionless")
    unit = meta.get("unit") if meta.get("unit") is not None else example_unit(dimension)

    def show(value):
        return format_quantity(value, dimension, unit or None, digits=4) if unit else f"{value:g}"

    parts = []
    if meta.get("minimum") is not None:
        parts.append((">" if meta.get("exclusive_minimum") else ">=") + " " +
                     show(meta["minimum"]))
    if meta.get("maximum") is not None:
        parts.append(("<" if meta.get("exclusive_maximum") else "<=") + " " +
                     show(meta["maximum"]))
    return " and ".join(parts)


#: field -> the fields it replaces (the "give exactly one of" groups of the parts)
ALTERNATIVES = {
    "secondary.helix_angle": ("secondary.helix_segments",),
    "secondary.helix_segments": ("secondary.helix_angle",),
    "primary.spring_points": ("primary.spring_rate", "primary.spring_free_length"),
    "primary.spring_rate": ("primary.spring_points",),
    "primary.spring_free_length": ("primary.spring_points",),
    "belt.pitch_length": ("belt.outside_length",),
    "belt.outside_length": ("belt.pitch_length",),
    "engine.torque_curve": ("engine.torque_curve_file",),
    "secondary.torsion_preload": ("secondary.torsion_preload_hole",),
    "secondary.torsion_preload_hole": ("secondary.torsion_preload",),
}
