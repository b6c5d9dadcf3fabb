"""Write a :class:`~cvtlab.setup.Setup` back out as a setup file that reloads to itself.

The setup becomes a plain document (dicts, lists, strings, numbers, booleans: every number
with its unit as a quantity string, each field's provenance as ``{ value, source, ... }``)
and :mod:`tomli_w` writes it, so keys with spaces or dots, control characters and unicode
are quoted and escaped as TOML requires. A catalogue part the setup names is written as its
name (``spring = "gaged-orange"``) in place of its numbers while the numbers are still the
part's (:func:`cvtlab.io.part_names.current_named_parts`), with the setup's own catalogue
files as the top-level ``catalogue``.
"""

from __future__ import annotations

import math
from pathlib import Path

from cvtlab.atomic import write_text
from cvtlab.io.part_names import catalogue_text, current_named_parts
from cvtlab.parts import SECTIONS
from cvtlab.parts.spec import part_fields
from cvtlab.units import example_unit, format_quantity

DIGITS = 15
#: Units the list-of-table keys are written in (their dimension's usual unit otherwise).
TABLE_UNITS = {"length": "mm", "angle": "deg", "inverse_length": "1/mm"}


def _quantity(value: float, dimension: str, unit: str | None = None):
    if dimension == "dimensionless":
        return float(value)
    return format_quantity(value, dimension, unit or example_unit(dimension), digits=DIGITS)


def _field_value(field, value):
    """The document value of a scalar field, or None to leave it out."""
    meta = field.metadata
    kind = meta["kind"]
    if value is None:
        return None
    if kind == "quantity":
        return _quantity(value, meta["dimension"], meta.get("unit"))
    if kind == "integer":
        return int(value)
    if kind == "text":
        return value or None
    if kind == "flag":
        return True if value else None
    return None


def _table_value(value, dimension: str):
    if dimension in ("text", "flag"):
        return value
    if dimension.endswith(" list"):
        return [_table_value(v, dimension[:-5]) for v in value]
    return _quantity(value, dimension, TABLE_UNITS.get(dimension))


def _curve_file(setup, base_dir) -> str | None:
    """The engine's torque-curve CSV name if ``base_dir`` holds that file with the same
    curve (then the written setup refers to it instead of inlining the points)."""
    import numpy as np

    name = setup.engine.torque_curve_file
    if not name or base_dir is None:
        return None
    from cvtlab.io.torque_file import read_torque_csv

    path = Path(base_dir) / name
    if not path.is_file():
        return None
    speeds, torques = read_torque_csv(path, file=str(path), key="engine.torque_curve_file")
    curve = setup.engine.curve
    if len(speeds) == len(curve.speeds) and np.allclose(speeds, curve.speeds) and \
            np.allclose(torques, curve.torques):
        return name
    return None


def _section(setup, section: str, cls, named: dict,
             curve_file: str | None = None) -> dict:
    part = getattr(setup, section)
    derived = getattr(cls, "DERIVED_FIELDS", {})
    table: dict = {}
    by_part = set()
    for key, choice in named.items():
        if key.startswith(f"{section}."):
            table[key.split(".", 1)[1]] = choice.text
            by_part.update(choice.values)
    for field in part_fields(cls):
        value = getattr(part, field.name)
        if field.name == "torque_curve_file" or f"{section}.{field.name}" in by_part:
            continue
        if field.name in derived and getattr(part, derived[field.name]) is not None:
            continue
        if field.name == "torque_curve" and curve_file:
            table["torque_curve_file"] = curve_file
            continue
        if field.name == "torque_curve":
            table["torque_curve"] = [
                {"speed": _quantity(speed, "angular_speed", "rpm"),
                 "torque": _quantity(torque, "torque", "N*m")}
                for speed, torque in zip(value.speeds, value.torques, strict=True)]
            continue
        if field.name == "helix_segments":
            if value:
                table["helix_segments"] = [
                    {"angle": _quantity(angle, "angle", "deg")} | (
                        {} if until is None else {"until": _quantity(until, "length", "mm")})
                    for angle, until in value]
            continue
        if field.metadata["kind"] == "table_list":
            if value:
                keys = field.metadata["keys"]
                table[field.name] = [{k: _table_value(v, keys[k]) for k, v in item.items()}
                                     for item in value]
            continue
        shown = _field_value(field, value)
        if shown is None:
            continue
        note = setup.annotations.get(f"{section}.{field.name}")
        table[field.name] = {"value": shown, **note} if note else shown
    return table


def setup_document(setup, base_dir=None, *, part_names: bool = True) -> dict:
    """The setup as a TOML-ready document (what :func:`cvtlab.io.setup_file.setup_from_dict`
    reads back). With ``base_dir`` (the folder the document will live in), a torque curve
    whose CSV is there with the same points stays a reference to that file, and catalogue
    paths are relative to it (absolute otherwise). ``part_names=False`` writes the numbers
    of named catalogue parts instead of their names (a document that needs no catalogue)."""
    document: dict = {key: getattr(setup, key) for key in ("name", "description", "source")
                      if getattr(setup, key)}
    named = current_named_parts(setup) if part_names else {}
    if named and setup.catalogue_files:
        document["catalogue"] = catalogue_text(setup.catalogue_files, base_dir)
    curve_file = _curve_file(setup, base_dir)
    for section, cls in SECTIONS.items():
        document[section] = _section(setup, section, cls, named,
                                     curve_file if section == "engine" else None)
    if setup.calibration:
        document["calibration"] = dict(setup.calibration)
    return document


def _clean(value, path: str):
    """Check a document for what TOML cannot hold (None, NaN, other types)."""
    if value is None:
        raise TypeError(f"{path}: TOML has no null; leave the key out instead")
    if isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise TypeError(f"{path}: {value!r} is not a finite number")
        return value
    if isinstance(value, dict):
        return {str(k): _clean(v, f"{path}.{k}" if path else str(k)) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v, f"{path}[{i}]") for i, v in enumerate(value)]
    raise TypeError(f"{path}: cannot write {type(value).__name__} to TOML")


def dumps_toml(data: dict) -> str:
    """TOML text of a document of dicts, lists, strings, numbers and booleans."""
    import tomli_w

    return tomli_w.dumps(_clean(data, ""))


def setup_to_toml(setup, base_dir=None, *, part_names: bool = True) -> str:
    """TOML text of ``setup``; loading it gives an equal setup (to ~1e-15). Arguments as
    :func:`setup_document`."""
    return dumps_toml(setup_document(setup, base_dir, part_names=part_names))


def save_setup(setup, path) -> None:
    """Write ``setup`` to ``path`` atomically (a torque-curve CSV beside it is kept as a
    reference)."""
    write_text(path, setup_to_toml(setup, Path(path).parent))


__all__ = ["dumps_toml", "save_setup", "setup_document", "setup_to_toml"]
