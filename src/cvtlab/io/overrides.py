"""Overrides: a new :class:`~cvtlab.setup.Setup` from an old one, in memory.

``--set KEY=VALUE`` on the command line, a tune from a ``tunes.csv`` row, a calibration
trial or a sweep point all become a new setup the same way: each value is read by its
field's own reader (the one the setup file uses, so units and ranges are checked alike),
the parts are rebuilt with :func:`dataclasses.replace` (so their own checks run again) and
the geometry is checked. Nothing is written out and parsed back.

One entry of a list of tables is named by its index: ``primary.ramp[2].angle=-19.7 deg``
changes the angle of the third ramp segment (the keys the setup file's errors use).

A field that replaces an alternative clears it: ``secondary.helix_angle`` on a setup with
``helix_segments`` drops the segments, ``primary.spring_rate`` replaces ``spring_points``,
``belt.pitch_length`` replaces ``outside_length`` (and each the other way round).

A part key takes a catalogue id (``primary.spring=gaged-purple``,
``secondary.helix=gaged-helix-36``; :mod:`cvtlab.io.part_names`): its fields are set as if
each were given, with the part's provenance, and the setup names the new part.
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from typing import Any

from cvtlab.errors import SetupError
from cvtlab.parts.spec import ALTERNATIVES


def parse_override(item, option: str = "--set") -> tuple[str, Any]:
    """``"KEY=VALUE"`` -> (key, value). VALUE is read as TOML if it is a TOML value
    (``4``, ``true``, ``"28 deg"``), else taken as text (``28 deg``)."""
    if isinstance(item, tuple) and len(item) == 2:
        return item
    if not isinstance(item, str) or "=" not in item:
        raise SetupError("expected KEY=VALUE, e.g. \"secondary.helix_angle=28 deg\"",
                         file=option, value=item)
    key, text = (part.strip() for part in item.split("=", 1))
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    return key, value


_ENTRY = re.compile(r"^(\w+)\.(\w+)\[(\d+)\]\.(\w+)$")


def table_entry(key: str):
    """``"primary.ramp[2].angle"`` -> ("primary", "ramp", 2, "angle"), else None."""
    match = _ENTRY.match(key)
    if match is None:
        return None
    section, name, index, entry = match.groups()
    return section, name, int(index), entry


def _entry_dimension(key: str, field, setup, option: str) -> tuple:
    """(index, entry key, dimension) of ``SECTION.FIELD[i].KEY`` on ``setup``."""
    from cvtlab.io.fields import unknown_key

    _, name, index, entry = table_entry(key)
    if field.metadata["kind"] != "table_list":
        raise SetupError(f"{name} is not a list of tables; index only those", file=option,
                         key=key)
    items = getattr(getattr(setup, key.split(".")[0]), name) or ()
    if index >= len(items):
        raise SetupError(f"there are {len(items)} entries (indices 0 to {len(items) - 1})",
                         file=option, key=key, value=index)
    keys = field.metadata["keys"]
    if entry not in keys:
        raise unknown_key(option, key, entry, keys)
    return index, entry, keys[entry]


def _with_entry(items: tuple, index: int, entry: str, value) -> tuple:
    changed = [dict(item) for item in items]
    changed[index][entry] = value
    return tuple(changed)


def _field(key: str, option: str):
    from cvtlab.io.fields import unknown_key
    from cvtlab.parts import SECTIONS
    from cvtlab.parts.spec import part_fields

    entry = table_entry(key)
    parts = [entry[0], entry[1]] if entry else key.split(".")
    if len(parts) != 2:
        raise SetupError("expected SECTION.FIELD, e.g. primary.spring_rate", file=option,
                         key=key)
    section, name = parts
    if section not in SECTIONS:
        raise unknown_key(option, key, section, SECTIONS)
    fields = {f.name: f for f in part_fields(SECTIONS[section])}
    if name not in fields or name == "torque_curve_file":
        raise unknown_key(option, key, name, [f for f in fields if f != "torque_curve_file"])
    return section, name, fields[name]


def override_setup(setup, overrides, option: str = "--set"):
    """``setup`` with ``overrides`` (``"KEY=VALUE"`` strings or ``(key, value)`` pairs)
    applied; each overridden field's provenance becomes the override.

    Raises
    ------
    SetupError
        Unknown key, bad value, or a part or geometry that the new value makes invalid; the
        message names ``option``, the key and the value.

    Examples
    --------
    >>> import cvtlab
    >>> setup = cvtlab.example("baja-gx9-ch440")
    >>> steeper = override_setup(setup, ["secondary.helix_angle=34 deg"])
    >>> round(steeper.secondary.helix_angle * 180 / 3.141592653589793, 6)
    34.0
    """
    from cvtlab.io import part_names
    from cvtlab.io.fields import as_typed, check_geometry, read_field

    changes: dict[str, dict] = {}
    typed: dict[str, Any] = {}  # key -> the value as given, for messages
    annotations = dict(setup.annotations)
    chosen: dict = {}  # part key -> NamedPart, for the parts these overrides name
    for item in overrides:
        key, value = parse_override(item, option)
        section, _, name = key.partition(".")
        part_key = part_names.is_part_key(section, name)
        if part_key:
            pairs, provenance, ids = part_names.override_fields(setup, key, value, option)
            provenance["source"] = f"{option} {key}={value}; {provenance['source']}"
        elif table_entry(key):
            section, name, field = _field(key, option)
            section_changes = changes.setdefault(section, {})
            read = _entry_value(setup, key, field, value, option, section_changes.get(name))
            section_changes[name] = read
            annotations[key] = {"source": f"{option} {key}={value}"}
            continue
        else:
            pairs, provenance = [(key, value)], {"source": f"{option} {key}={value}"}
            typed[key] = value
        values = {}
        for field_key, field_value in pairs:
            section, name, field = _field(field_key, option)
            base_dir = setup.path.parent if setup.path is not None else None
            read = read_field(field, field_value, option, field_key, base_dir, {})
            values[field_key] = read
            section_changes = changes.setdefault(section, {})
            section_changes[name] = read
            for other in ALTERNATIVES.get(field_key, ()):
                other_section, other_name = other.split(".")
                if other_name not in section_changes:
                    section_changes[other_name] = None
                    annotations.pop(other, None)
            annotations[field_key] = dict(provenance)
        if part_key:
            chosen[key] = part_names.NamedPart(key, ids, values)
    if not changes:
        return setup
    parts = {}
    for section, fields in changes.items():
        try:
            parts[section] = dataclasses.replace(getattr(setup, section), **fields)
        except SetupError as exc:
            raise as_typed(exc, option, typed) from None
    named = {**setup.named_parts, **chosen}
    new = dataclasses.replace(setup, **parts, annotations=annotations, named_parts=named)
    check_geometry(new, option)
    return new


def _entry_value(setup, key, field, value, option, pending):
    """The list of tables of ``key``'s field with the indexed entry set to ``value``."""
    from cvtlab.errors import UnitError
    from cvtlab.units import to_si

    index, entry, dimension = _entry_dimension(key, field, setup, option)
    if dimension in ("text", "flag") or dimension.endswith(" list"):
        raise SetupError("only quantities of a table entry can be overridden one at a time; "
                         f"set the whole {field.name} instead", file=option, key=key)
    try:
        si = to_si(value, dimension)
    except UnitError as exc:
        raise UnitError(exc.detail, file=option, key=key, value=value) from None
    section = key.split(".")[0]
    items = pending if pending is not None else getattr(getattr(setup, section), field.name)
    return _with_entry(items, index, entry, si)


def with_values(setup, values: dict):
    """A copy of ``setup`` with SI ``values`` ``{"belt.friction": 0.6, ...}`` set (no
    parsing: for optimizers and sweeps); parts are rebuilt with :func:`dataclasses.replace`,
    so their own checks run again."""
    changes: dict = {}
    for key, value in values.items():
        entry = table_entry(key)
        if entry:
            section, name, index, sub = entry
            fields = changes.setdefault(section, {})
            items = fields.get(name, getattr(getattr(setup, section), name))
            fields[name] = _with_entry(items, index, sub, float(value))
            continue
        section, name = key.split(".", 1)
        changes.setdefault(section, {})[name] = float(value)
    parts = {section: dataclasses.replace(getattr(setup, section), **fields)
             for section, fields in changes.items()}
    return dataclasses.replace(setup, **parts)
