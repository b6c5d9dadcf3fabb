"""Write a :class:`~cvtlab.setup.Setup` back out as a setup file that reloads to itself."""

from __future__ import annotations

import json

from cvtlab.io.atomic import write_text
from cvtlab.parts import SECTIONS
from cvtlab.parts.spec import part_fields
from cvtlab.units import example_unit, format_quantity

DIGITS = 15


def _toml_string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)


def _field_text(field, value) -> str | None:
    meta = field.metadata
    kind = meta["kind"]
    if value is None:
        return None
    if kind == "quantity":
        dimension = meta["dimension"]
        if dimension == "dimensionless":
            return repr(float(value))
        unit = meta.get("unit") or example_unit(dimension)
        return _toml_string(format_quantity(value, dimension, unit, digits=DIGITS))
    if kind == "integer":
        return str(int(value))
    if kind == "text":
        return _toml_string(value) if value != "" else None
    if kind == "flag":
        return "true" if value else None
    return None


def _table_value(value, dimension: str) -> str:
    if dimension == "text":
        return _toml_string(value)
    if dimension == "flag":
        return "true" if value else "false"
    if dimension.endswith(" list"):
        return "[" + ", ".join(_table_value(v, dimension[:-5]) for v in value) + "]"
    if dimension == "dimensionless":
        return repr(float(value))
    unit = {"length": "mm", "angle": "deg", "inverse_length": "1/mm"}.get(
        dimension, example_unit(dimension))
    return _toml_string(format_quantity(value, dimension, unit, digits=DIGITS))


def setup_to_toml(setup) -> str:
    """TOML text of ``setup``; loading it gives an equal setup (to ~1e-15)."""
    lines = []
    for key in ("name", "description", "source"):
        value = getattr(setup, key)
        if value:
            lines.append(f"{key} = {_toml_string(value)}")
    for section, cls in SECTIONS.items():
        part = getattr(setup, section)
        lines.append("")
        lines.append(f"[{section}]")
        curve_lines = []
        for field in part_fields(cls):
            value = getattr(part, field.name)
            if field.name == "torque_curve_file":
                continue
            if field.name == "torque_curve":
                for speed, torque in zip(value.speeds, value.torques, strict=True):
                    curve_lines += ["", "[[engine.torque_curve]]",
                                    "speed = " + _toml_string(format_quantity(
                                        speed, "angular_speed", "rpm", DIGITS)),
                                    "torque = " + _toml_string(format_quantity(
                                        torque, "torque", "N*m", DIGITS))]
                continue
            if field.name == "helix_segments":
                for angle, until in value or ():
                    curve_lines += ["", "[[secondary.helix_segments]]",
                                    "angle = " + _toml_string(format_quantity(
                                        angle, "angle", "deg", DIGITS))]
                    if until is not None:
                        curve_lines.append("until = " + _toml_string(format_quantity(
                            until, "length", "mm", DIGITS)))
                continue
            if field.metadata["kind"] == "table_list":
                for item in value or ():
                    curve_lines += ["", f"[[{section}.{field.name}]]"]
                    curve_lines += [f"{k} = {_table_value(v, field.metadata['keys'][k])}"
                                    for k, v in item.items()]
                continue
            text = _field_text(field, value)
            if text is None:
                continue
            note = setup.annotations.get(f"{section}.{field.name}")
            if note:
                items = [f"value = {text}"] + [
                    f"{k} = {_toml_string(v) if isinstance(v, str) else str(v).lower()}"
                    for k, v in note.items()]
                text = "{ " + ", ".join(items) + " }"
            lines.append(f"{field.name} = {text}")
        lines += curve_lines
    if setup.calibration:
        lines += ["", "[calibration]"]
        lines += [f"{key} = {_toml_value(value)}" for key, value in setup.calibration.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def dumps_toml(data: dict) -> str:
    """Generic TOML for a parsed setup document: top-level values, tables, and
    arrays of tables one level down (``[[engine.torque_curve]]``)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for section, table in data.items():
        if not isinstance(table, dict):
            continue
        lines += ["", f"[{section}]"]
        arrays = {}
        for key, value in table.items():
            if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
                arrays[key] = value
            else:
                lines.append(f"{key} = {_toml_value(value)}")
        for key, items in arrays.items():
            for item in items:
                lines += ["", f"[[{section}.{key}]]"]
                lines += [f"{k} = {_toml_value(v)}" for k, v in item.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


def save_setup(setup, path) -> None:
    """Write ``setup`` to ``path`` atomically."""
    write_text(path, setup_to_toml(setup))


__all__ = ["dumps_toml", "save_setup", "setup_to_toml"]
