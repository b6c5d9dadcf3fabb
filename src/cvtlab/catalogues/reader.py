"""Read catalogue files into records of SI floats: the column and unit conventions.

Bundled tables and a user's own CSV share one convention (``SOURCES.md``): the unit is in
the column name (``rate_lbf_per_in``, ``mass_g``; unit words joined by ``_`` and
``_per_``), a cell holds a bare number, blank means "not given". A TOML catalogue holds
``[[part]]`` tables whose values are quantity strings (``spring_rate = "60 lbf/in"``).
Every mistake is a :class:`~cvtlab.errors.SetupError` naming the file, the row (``row 3``
counting the header as row 1, or ``part[2]``) and the column.

:func:`read_records` returns plain dicts; :mod:`cvtlab.parts.catalogue` turns them into
typed parts with ids.

>>> from cvtlab.catalogues.reader import unit_of_words
>>> unit_of_words(["lbf", "in", "per", "deg"])
'lbf*in/deg'
"""

from __future__ import annotations

import csv
import difflib
import tomllib
from pathlib import Path
from typing import Any

from cvtlab.errors import SetupError, UnitError
from cvtlab.units import to_si

KINDS = ("primary_spring", "secondary_spring", "helix", "flyweight", "belt")
#: File stems of the bundled tables and the kind of part each one holds.
FILE_KINDS = {"primary_springs": "primary_spring", "secondary_springs": "secondary_spring",
              "helices": "helix", "flyweights": "flyweight", "belts": "belt"}
CONFIDENCE = ("high", "medium", "low")

#: Values each kind may carry: name -> dimension (a key of :data:`cvtlab.units.DIMENSIONS`).
FIELDS: dict[str, dict[str, str]] = {
    "primary_spring": {"spring_rate": "stiffness", "spring_free_length": "length",
                       "spring_free_length_tolerance": "length",
                       "spring_force_tolerance": "force", "wire_diameter": "length"},
    "secondary_spring": {"spring_rate": "stiffness", "torsion_rate": "torsion_stiffness",
                         "spring_free_length": "length", "wire_diameter": "length"},
    "helix": {"helix_angle": "angle", "helix_start_angle": "angle",
              "helix_finish_angle": "angle", "helix_transition_distance": "length",
              "helix_angle_sequence": "angle", "alt_helix_start_angle": "angle",
              "alt_helix_finish_angle": "angle", "alt_helix_transition_distance": "length"},
    "flyweight": {"flyweight_mass": "mass", "flyweight_mass_tolerance": "mass"},
    "belt": {"outside_length": "length", "pitch_length": "length", "top_width": "length",
             "bottom_width": "length", "thickness": "length", "side_angle_overall": "angle",
             "half_angle": "angle", "center_distance": "length"},
}
SEQUENCE_FIELDS = ("helix_angle_sequence",)
#: Column names of the bundled tables (without their unit) -> value names.
ALIASES: dict[str, dict[str, str]] = {
    "primary_spring": {"rate": "spring_rate", "free_length": "spring_free_length",
                       "free_length_tol": "spring_free_length_tolerance",
                       "force_tol": "spring_force_tolerance"},
    "secondary_spring": {"rate": "spring_rate", "torsional_rate": "torsion_rate"},
    "helix": {"angle_nominal": "helix_angle", "angle_start": "helix_start_angle",
              "angle_finish": "helix_finish_angle", "transition": "helix_transition_distance",
              "angle_sequence": "helix_angle_sequence", "alt_angle_start":
              "alt_helix_start_angle", "alt_angle_finish": "alt_helix_finish_angle",
              "alt_transition": "alt_helix_transition_distance"},
    "flyweight": {"mass": "flyweight_mass", "mass_tol": "flyweight_mass_tolerance"},
    "belt": {"outside_circumference": "outside_length", "height": "thickness",
             "center_to_center": "center_distance"},
}
#: Force-at-length column pairs (SOURCES.md: force at the stated compressed length).
POINT_COLUMNS = {
    "primary_spring": (("length_at_force_1", "force_1"), ("length_at_force_2", "force_2")),
    "secondary_spring": (("length_at_load_1", "load_1"), ("length_at_load_2", "load_2")),
}
POINT_DIMENSIONS = {"length": "length", "force": "force"}
#: Text columns: the part's identity and provenance (everything else is kept as attributes).
IDENTITY = {"part_id": "part_id", "kind": "kind", "manufacturer": "manufacturer",
            "clutch_family": "family", "family": "family", "part_number": "part_number",
            "colour": "designation", "color": "designation", "designation": "designation",
            "designation_as_printed": "designation", "source": "source",
            "source_locator": "source_locator", "confidence": "confidence", "note": "note"}
ATTRIBUTES = ("series", "spring_type", "field_status", "alt_ramp_designation_as_printed")
#: Unit words allowed in a column name, and the pint unit each one stands for.
UNIT_WORDS = {"in": "in", "inch": "in", "ft": "ft", "mm": "mm", "cm": "cm", "m": "m",
              "lbf": "lbf", "n": "N", "kn": "kN", "lb": "lb", "kg": "kg", "g": "g",
              "oz": "oz", "deg": "deg", "rad": "rad", "rev": "rev", "turn": "turn"}
#: Unit words suggested for a column that lacks them, by dimension.
_EXAMPLE_WORDS = {"stiffness": "lbf_per_in", "torsion_stiffness": "lbf_in_per_deg",
                  "length": "in", "force": "lbf", "angle": "deg", "mass": "g"}


def did_you_mean(word: str, known) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``known`` (difflib), or ``""``."""
    close = difflib.get_close_matches(word, list(known), n=3, cutoff=0.5)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


def unit_of_words(words: list[str]) -> str | None:
    """Unit words from a column name (``lbf in per deg``) -> pint text, or None."""
    if not words or words.count("per") > 1 or words[0] == "per" or words[-1] == "per":
        return None
    top, _, bottom = "_".join(words).partition("_per_") if "per" in words else (
        "_".join(words), "", "")
    try:
        num = "*".join(UNIT_WORDS[w] for w in top.split("_"))
        den = "*".join(UNIT_WORDS[w] for w in bottom.split("_")) if bottom else ""
    except KeyError:
        return None
    return f"{num}/{den}" if den else num


def _column(kind: str, name: str, where) -> tuple[str, str, str | None]:
    """Classify a column for ``kind``: ('text', key, None), ('value', field, unit) or
    ('point', 'i.length'|'i.force', unit). Raises SetupError for an unknown one."""
    if name in IDENTITY:
        return "text", IDENTITY[name], None
    if name in ATTRIBUTES:
        return "text", name, None
    known = {**{f: f for f in FIELDS[kind]}, **ALIASES[kind]}
    points = {n: f"{i}.{part}" for i, pair in enumerate(POINT_COLUMNS.get(kind, ()))
              for n, part in zip(pair, ("length", "force"), strict=True)}
    words = name.split("_")
    bad_unit = None
    for cut in range(len(words) - 1, 0, -1):
        base, unit = "_".join(words[:cut]), unit_of_words(words[cut:])
        if base in known or base in points:
            if unit is None:
                bad_unit = bad_unit or "_".join(words[cut:])
                continue
            return ("value", known[base], unit) if base in known else ("point", points[base],
                                                                       unit)
    if name in known or name in points:
        dimension = (FIELDS[kind][known[name]] if name in known
                     else POINT_DIMENSIONS[points[name].split(".")[1]])
        raise SetupError(f"column '{name}' needs its unit in its name, e.g. "
                         f"'{name}_{_EXAMPLE_WORDS.get(dimension, 'in')}'", **where)
    if bad_unit is not None:
        raise SetupError(f"unknown unit '{bad_unit}' in column '{name}' (known unit words: "
                         f"{', '.join(UNIT_WORDS)}, joined by '_' and '_per_')", **where)
    columns = [*IDENTITY, *ATTRIBUTES, *known, *points]
    raise SetupError(f"unknown column '{name}' for a {kind}{did_you_mean(name, columns)}",
                     **where)



def _quantity(number_text: str, unit: str, dimension: str, where) -> tuple[float, str]:
    """A CSV cell (a number; the unit is in the column name) -> (SI float, printed text)."""
    text = number_text.strip()
    try:
        float(text)
    except ValueError:
        raise SetupError(f"expected a number (the unit, {unit}, is in the column name)",
                         value=number_text, **where) from None
    printed = f"{text} {unit}"
    return _si(printed, dimension, where), printed


def _si(text: Any, dimension: str, where) -> float:
    try:
        value = to_si(text, dimension)
    except UnitError as exc:
        raise SetupError(exc.detail, value=text, **where) from None
    if dimension != "angle" and value < 0.0:
        raise SetupError("must not be negative", value=text, **where)
    return value


def _read_csv(path: Path, default_kind: str | None, label: str) -> list[dict]:
    with path.open(newline="", encoding="utf-8-sig") as handle:
        rows = list(csv.reader(handle))
    if not rows:
        raise SetupError("empty catalogue (no header row)", file=label)
    header = [h.strip() for h in rows[0]]
    repeated = sorted({h for h in header if header.count(h) > 1})
    if repeated:
        raise SetupError("the header names a column twice", file=label,
                         key=f"row 1 (header), column {repeated[0]}")
    required = ["manufacturer", "source"] + ([] if default_kind else ["kind"])
    for name in required:
        if name not in header:
            raise SetupError(f"missing column '{name}' (every catalogue row needs a "
                             "manufacturer and a source)" if name != "kind" else
                             "missing column 'kind' (or name the file like a bundled one, "
                             f"e.g. {', '.join(f'{s}.csv' for s in FILE_KINDS)})",
                             file=label, key=f"row 1 (header), column {name}")
    kinds = [default_kind] if default_kind else list(KINDS)
    plans = {}
    for kind in kinds:
        plan = {}
        for name in header:
            try:
                plan[name] = _column(kind, name, {"file": label,
                                                  "key": f"row 1 (header), column {name}"})
            except SetupError as exc:
                plan[name] = exc
        plans[kind] = plan
    for name in header:  # a column no kind knows is an error even when it is blank
        errors = [plans[k][name] for k in kinds if isinstance(plans[k][name], SetupError)]
        if len(errors) == len(kinds):
            raise errors[0]
    records = []
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            raise SetupError(f"{len(row)} cells where the header has {len(header)}",
                             file=label, key=f"row {line}")
        cells = dict(zip(header, row, strict=True))
        kind = default_kind or cells["kind"].strip()
        if kind not in KINDS:
            raise SetupError(f"unknown kind{did_you_mean(kind, KINDS)} (expected one of "
                             f"{', '.join(KINDS)})", file=label, key=f"row {line}, column kind",
                             value=kind)
        records.append(_csv_record(cells, plans[kind], kind, label, line))
    return records


def _csv_record(cells: dict, plan: dict, kind: str, label: str, line: int) -> dict:
    record = {"kind": kind, "values": {}, "printed": {}, "attributes": {},
              "origin": f"{label}:{line}", "columns": {}}
    points: dict[int, dict] = {}
    for name, cell in cells.items():
        cell = cell.strip()
        where = {"file": label, "key": f"row {line}, column {name}"}
        if isinstance(plan[name], SetupError):
            if cell:
                raise SetupError(plan[name].detail, **where, value=cell)
            continue
        role, key, unit = plan[name]
        if role == "text":
            if key == "kind":
                if cell and cell != kind:
                    raise SetupError(f"this file holds {kind} parts", value=cell, **where)
            elif key in IDENTITY.values():
                record[key] = cell
            elif cell:
                record["attributes"][key] = cell
            continue
        if not cell:
            continue  # blank = not given by the source
        if role == "point":
            index, part = key.split(".")
            points.setdefault(int(index), {})[part] = _quantity(cell, unit,
                                                                POINT_DIMENSIONS[part], where)
            continue
        dimension = FIELDS[kind][key]
        if key in SEQUENCE_FIELDS:
            items = [_quantity(v, unit, dimension, where) for v in cell.split("-")]
            record["values"][key] = tuple(v for v, _ in items)
            record["printed"][key] = f"{cell} {unit}"
        else:
            record["values"][key], record["printed"][key] = _quantity(cell, unit, dimension,
                                                                      where)
        record["columns"][key] = name
    _add_points(record, points, label, line)
    return record


def _add_points(record: dict, points: dict, label: str, line: int) -> None:
    whole = [points[i] for i in sorted(points) if len(points[i]) == 2]
    if len(whole) != len(points):
        raise SetupError("a force point needs both its length and its force", file=label,
                         key=f"row {line}")
    if whole:
        record["values"]["spring_points"] = tuple((p["length"][0], p["force"][0])
                                                  for p in whole)
        record["printed"]["spring_points"] = tuple((p["length"][1], p["force"][1])
                                                   for p in whole)


def _read_toml(path: Path, label: str) -> list[dict]:
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SetupError(f"not valid TOML ({exc})", file=label) from None
    extra = set(document) - {"part"}
    if extra or not isinstance(document.get("part"), list):
        raise SetupError("a catalogue TOML holds [[part]] tables only", file=label,
                         key=sorted(extra)[0] if extra else "part")
    return [_toml_record(item, label, index) for index, item in enumerate(document["part"])]


def _toml_record(item: dict, label: str, index: int) -> dict:
    kind = item.get("kind")
    if kind not in KINDS:
        raise SetupError(f"expected kind = one of {', '.join(KINDS)}"
                         f"{did_you_mean(str(kind), KINDS)}", file=label,
                         key=f"part[{index}].kind", value=kind)
    record = {"kind": kind, "values": {}, "printed": {}, "attributes": {},
              "origin": f"{label}:part[{index}]", "columns": {}}
    for name in ("manufacturer", "source"):
        if name not in item:
            raise SetupError(f"missing key '{name}'", file=label, key=f"part[{index}].{name}")
    for name, raw in item.items():
        where = {"file": label, "key": f"part[{index}].{name}"}
        if name in IDENTITY or name in ATTRIBUTES:
            if not isinstance(raw, str):
                raise SetupError("expected text", value=raw, **where)
            if name in IDENTITY:
                record[IDENTITY[name]] = raw
            else:
                record["attributes"][name] = raw
        elif name in FIELDS[kind]:
            dimension = FIELDS[kind][name]
            if name in SEQUENCE_FIELDS:
                raws = raw if isinstance(raw, list) else [raw]
                record["values"][name] = tuple(_si(v, dimension, where) for v in raws)
                record["printed"][name] = "-".join(str(v) for v in raws)
            else:
                record["values"][name] = _si(raw, dimension, where)
                record["printed"][name] = raw
            record["columns"][name] = name
        elif name == "spring_points" and kind in POINT_COLUMNS:
            _toml_tables(record, raw, where, name, {"length": "length", "force": "force"})
        elif name == "helix_segments" and kind == "helix":
            _toml_tables(record, raw, where, name, {"angle": "angle", "until": "length"})
        else:
            known = [*IDENTITY, *ATTRIBUTES, *FIELDS[kind], "spring_points", "helix_segments"]
            raise SetupError(f"unknown key '{name}' for a {kind}{did_you_mean(name, known)}",
                             **where)
    return record


def _toml_tables(record: dict, raw: Any, where: dict, name: str, keys: dict) -> None:
    if not isinstance(raw, list) or not raw or not all(isinstance(t, dict) for t in raw):
        raise SetupError(f"expected a list of tables with {', '.join(keys)}", value=raw,
                         **where)
    values, printed = [], []
    for i, table in enumerate(raw):
        here = {"file": where["file"], "key": f"{where['key']}[{i}]"}
        for key in table:
            if key not in keys:
                raise SetupError(f"unknown key '{key}'{did_you_mean(key, keys)}", **here)
        last = name == "helix_segments" and i == len(raw) - 1
        wanted = ("angle",) if last else tuple(keys)
        for key in wanted:
            if key not in table:
                raise SetupError(f"missing '{key}'", **here)
        values.append(tuple(_si(table[k], keys[k], here) if k in table else None
                            for k in keys))
        printed.append(tuple(table.get(k) for k in keys))
    record["values"][name], record["printed"][name] = tuple(values), tuple(printed)




def read_records(path: str | Path, kind: str | None = None) -> list[dict]:
    """Read one catalogue file (``.csv`` or ``.toml``) into records.

    Each record is a dict with ``kind``, ``values`` (SI floats), ``printed`` (the same
    values as quantity strings in the file's units), ``attributes`` (other text columns),
    ``origin`` (``file:row``), ``columns`` (value name -> column name) and the identity
    and provenance texts (``manufacturer``, ``family``, ``part_number``, ``designation``,
    ``source``, ``source_locator``, ``confidence``, ``note``, ``part_id``) present.
    ``kind`` defaults to the file name (``helices.csv``), else a ``kind`` column or key.
    """
    path = Path(path)
    label = str(path)
    if not path.is_file():
        raise SetupError("catalogue file not found", file=label)
    if kind is not None and kind not in KINDS:
        raise SetupError(f"unknown kind{did_you_mean(kind, KINDS)}", file=label, value=kind)
    if path.suffix.lower() == ".toml":
        return _read_toml(path, label)
    if path.suffix.lower() == ".csv":
        return _read_csv(path, kind or FILE_KINDS.get(path.stem), label)
    raise SetupError("expected a .csv or .toml catalogue", file=label)
