"""Reading one field of a setup file: quantities with units and their ranges, whole
numbers, text, flags, and the structured fields (torque curve, helix segments, tables).
Used by the loader and by overrides alike, so a value is checked the same way wherever it
comes from."""

from __future__ import annotations

import dataclasses
import difflib
import math
from pathlib import Path
from typing import Any

from cvtlab.constants import INCH, RPM
from cvtlab.errors import GeometryError, SetupError, UnitError
from cvtlab.parts.engine import TorqueCurve
from cvtlab.parts.spec import in_range, range_text
from cvtlab.units import example_unit, to_si

PROVENANCE_KEYS = ("source", "estimated", "note")


def _suggest(key: str, known) -> str:
    close = difflib.get_close_matches(key, list(known), n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def unknown_key(file: str, key_path: str, key: str, known) -> SetupError:
    return SetupError(f"unknown key '{key}'{_suggest(key, known)} (known keys: "
                      f"{', '.join(sorted(known))})", file=file, key=key_path)


def shown_value(key: str | None, value: Any) -> Any:
    """``value`` of the field ``key`` as a user writes it: an SI float back in the field's
    unit (``0.254`` of ``primary.spring_installed_length`` -> ``'10 in'``), anything else as
    it is."""
    from cvtlab.parts import SECTIONS
    from cvtlab.parts.spec import part_fields
    from cvtlab.units import format_quantity

    if not isinstance(value, float) or not math.isfinite(value) or not key:
        return value
    section, _, name = key.partition(".")
    cls = SECTIONS.get(section)
    meta = next((f.metadata for f in part_fields(cls) if f.name == name), None) if cls else None
    if meta is None or meta["kind"] != "quantity" or meta["dimension"] == "dimensionless":
        return value
    return format_quantity(value, meta["dimension"], meta.get("unit"), digits=4)


def as_typed(exc: SetupError, file: str | None, given: dict | None = None) -> SetupError:
    """``exc`` naming ``file``, with its value as the user gave it: the text in ``given``
    (key -> value as typed) for its key, else :func:`shown_value`."""
    value = given[exc.key] if given and exc.key in given else shown_value(exc.key, exc.value)
    cls = type(exc) if type(exc) in (SetupError, UnitError) else SetupError
    return cls(exc.detail, file=file or exc.file, key=exc.key, value=value)


def _check_range(value: float, meta: dict, file: str, key_path: str, given: Any) -> None:
    if not in_range(value, meta):
        raise SetupError(f"out of range; expected {range_text(meta)}", file=file,
                         key=key_path, value=given)


def read_field(field: dataclasses.Field, raw: Any, file: str, key_path: str,
                base_dir: Path | None, annotations: dict) -> Any:
    meta = field.metadata
    kind = meta["kind"]
    if isinstance(raw, dict) and kind in ("quantity", "integer") and "value" in raw:
        extra = set(raw) - {"value", *PROVENANCE_KEYS}
        if extra:
            raise unknown_key(file, f"{key_path}.{sorted(extra)[0]}", sorted(extra)[0],
                           ("value", *PROVENANCE_KEYS))
        annotations[key_path] = {k: raw[k] for k in PROVENANCE_KEYS if k in raw}
        raw = raw["value"]
    if kind == "quantity":
        dimension = meta["dimension"]
        if isinstance(raw, bool) or not isinstance(raw, str | int | float):
            raise SetupError(f"expected a quantity string of {dimension} such as "
                             f"'1 {example_unit(dimension)}'", file=file, key=key_path,
                             value=raw)
        try:
            value = to_si(raw, dimension)
        except UnitError as exc:
            raise UnitError(exc.detail, file=file, key=key_path, value=raw) from None
        _check_range(value, meta, file, key_path, raw)
        return value
    if kind == "integer":
        if isinstance(raw, bool) or not isinstance(raw, int):
            if isinstance(raw, float) and raw.is_integer():
                raw = int(raw)
            else:
                raise SetupError("expected a whole number", file=file, key=key_path, value=raw)
        _check_range(raw, meta, file, key_path, raw)
        return raw
    if kind == "text":
        if not isinstance(raw, str):
            raise SetupError("expected a text string", file=file, key=key_path, value=raw)
        choices = meta.get("choices")
        if choices and raw not in choices:
            raise SetupError(f"expected one of {', '.join(choices)}", file=file, key=key_path,
                             value=raw)
        return raw
    if kind == "flag":
        if not isinstance(raw, bool):
            raise SetupError("expected true or false (a TOML boolean, not a string)",
                             file=file, key=key_path, value=raw)
        return raw
    if kind == "torque_curve":
        return _read_inline_torque_curve(raw, file, key_path)
    if kind == "helix_segments":
        return _read_helix_segments(raw, file, key_path)
    if kind == "table_list":
        return _read_generic_tables(raw, meta["keys"], meta["required"], file, key_path)
    raise AssertionError(f"no reader for field kind {kind!r}")


def _read_inline_torque_curve(raw: Any, file: str, key_path: str) -> TorqueCurve:
    if not isinstance(raw, list) or not all(isinstance(p, dict) for p in raw):
        raise SetupError("expected a list of tables [[engine.torque_curve]] with speed and "
                         "torque", file=file, key=key_path, value=raw)
    speeds, torques = [], []
    for index, point in enumerate(raw):
        path = f"{key_path}[{index}]"
        for key in point:
            if key not in ("speed", "torque"):
                raise unknown_key(file, f"{path}.{key}", key, ("speed", "torque"))
        for key in ("speed", "torque"):
            if key not in point:
                raise SetupError(f"missing '{key}'", file=file, key=path)
        try:
            speeds.append(to_si(point["speed"], "angular_speed"))
            torques.append(to_si(point["torque"], "torque"))
        except UnitError as exc:
            raise UnitError(exc.detail, file=file, key=path, value=point) from None
    return make_curve(speeds, torques, file, key_path)


def _read_table_list(raw: Any, file: str, key_path: str, keys: dict[str, str],
                     required: tuple[str, ...]) -> list[dict]:
    """A list of tables whose values are quantities of the given dimensions."""
    if not isinstance(raw, list) or not raw or not all(isinstance(p, dict) for p in raw):
        raise SetupError(f"expected a list of tables [[{key_path}]] with "
                         f"{', '.join(keys)}", file=file, key=key_path, value=raw)
    out = []
    for index, item in enumerate(raw):
        path = f"{key_path}[{index}]"
        for key in item:
            if key not in keys:
                raise unknown_key(file, f"{path}.{key}", key, keys)
        for key in required:
            if key not in item:
                raise SetupError(f"missing '{key}'", file=file, key=path)
        values = {}
        for key, value in item.items():
            try:
                values[key] = to_si(value, keys[key])
            except UnitError as exc:
                raise UnitError(exc.detail, file=file, key=f"{path}.{key}", value=value) \
                    from None
        out.append(values)
    return out


def _read_generic_tables(raw: Any, keys: dict, required: tuple, file: str,
                         key_path: str) -> tuple:
    if not isinstance(raw, list) or not raw or not all(isinstance(p, dict) for p in raw):
        raise SetupError(f"expected a list of tables [[{key_path}]] with keys "
                         f"{', '.join(keys)}", file=file, key=key_path, value=raw)
    out = []
    for index, item in enumerate(raw):
        path = f"{key_path}[{index}]"
        values = {}
        for key, value in item.items():
            if key not in keys:
                raise unknown_key(file, f"{path}.{key}", key, keys)
            dimension = keys[key]
            if dimension == "text":
                if not isinstance(value, str):
                    raise SetupError("expected text", file=file, key=f"{path}.{key}",
                                     value=value)
            elif dimension == "flag":
                if not isinstance(value, bool):
                    raise SetupError("expected true or false", file=file, key=f"{path}.{key}",
                                     value=value)
            elif dimension.endswith(" list"):
                if not isinstance(value, list) or not value:
                    raise SetupError("expected a list of quantities", file=file,
                                     key=f"{path}.{key}", value=value)
                try:
                    value = tuple(to_si(v, dimension[:-5]) for v in value)
                except UnitError as exc:
                    raise UnitError(exc.detail, file=file, key=f"{path}.{key}",
                                    value=value) from None
            else:
                try:
                    value = to_si(value, dimension)
                except UnitError as exc:
                    raise UnitError(exc.detail, file=file, key=f"{path}.{key}",
                                    value=value) from None
            values[key] = value
        for key in required:
            if key not in values:
                raise SetupError(f"missing '{key}'", file=file, key=path)
        out.append(values)
    return tuple(out)


def _read_helix_segments(raw: Any, file: str, key_path: str) -> tuple:
    items = _read_table_list(raw, file, key_path, {"angle": "angle", "until": "length"},
                             ("angle",))
    segments = []
    for index, item in enumerate(items):
        last = index == len(items) - 1
        if not 0 < item["angle"] < math.pi / 2:
            raise SetupError("helix angle out of range; expected > 0 deg and < 90 deg",
                             file=file, key=f"{key_path}[{index}].angle",
                             value=raw[index]["angle"])
        if not last and "until" not in item:
            raise SetupError("every segment but the last needs 'until' (the travel where it "
                             "ends)", file=file, key=f"{key_path}[{index}]")
        if last and "until" in item:
            raise SetupError("the last segment runs to full travel: remove its 'until'",
                             file=file, key=f"{key_path}[{index}].until")
        segments.append((item["angle"], item.get("until")))
    return tuple(segments)


def make_curve(speeds, torques, file: str, key_path: str) -> TorqueCurve:
    if len(speeds) < 2:
        raise SetupError("a torque curve needs at least two points", file=file, key=key_path,
                         value=len(speeds))
    for index in range(1, len(speeds)):
        if speeds[index] <= speeds[index - 1]:
            raise SetupError(
                f"speeds must increase: point {index} ({speeds[index] / RPM:.6g} rpm) "
                f"is not above point {index - 1} ({speeds[index - 1] / RPM:.6g} rpm)",
                file=file, key=key_path)
    if any(t < 0 for t in torques):
        raise SetupError("full-throttle torque must not be negative", file=file, key=key_path,
                         value=min(torques))
    return TorqueCurve(tuple(speeds), tuple(torques))


def check_geometry(setup, file: str) -> None:
    """Raise SetupError if the belt cannot close for the pulleys and centre distance."""
    try:
        _ = setup.ratio_range
    except GeometryError as exc:
        raise SetupError(f"the belt cannot close: {exc}", file=file,
                         key="layout.center_distance",
                         value=f"{setup.layout.center_distance / INCH:.4g} in") from None
