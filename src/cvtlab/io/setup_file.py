"""Read, validate, override and write setup files (TOML, a unit on every number).

Every user mistake becomes a :class:`~cvtlab.errors.SetupError` that names the
file, the key path, the value given and what was expected. Catalogue parts named in a
section (``spring = "gaged-orange"``) are expanded into their fields first
(:mod:`cvtlab.io.part_names`).
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import Any

from cvtlab.errors import SetupError
from cvtlab.io import part_names
from cvtlab.io.fields import as_typed, check_geometry, make_curve, read_field, unknown_key
from cvtlab.io.torque_file import read_torque_csv
from cvtlab.parts import SECTIONS
from cvtlab.parts.engine import TorqueCurve
from cvtlab.parts.spec import REQUIRED, part_fields
from cvtlab.setup import Setup
from cvtlab.units import example_unit

TOP_LEVEL_TEXT = ("name", "description", "source")
#: Top-level key naming the setup's own parts catalogues (paths relative to the file).
CATALOGUE_KEY = "catalogue"
#: Keys of the optional ``[calibration]`` record (written by ``cvtlab calibrate``): text or
#: lists of text; numbers there are text with their units, like everywhere.
CALIBRATION_KEYS = ("method", "date", "fitted", "logs", "residuals", "metrics", "note",
                    "parameters", "standard_errors", "correlation")
PROVENANCE_KEYS = ("source", "estimated", "note")


def _build_part(section: str, raw: Any, file: str, base_dir: Path | None,
                annotations: dict):
    cls = SECTIONS[section]
    if not isinstance(raw, dict):
        raise SetupError(f"expected a table [{section}]", file=file, key=section, value=raw)
    fields = {f.name: f for f in part_fields(cls)}
    for key in raw:
        if key not in fields:
            raise unknown_key(file, f"{section}.{key}", key,
                              [*fields, *part_names.PART_KEYS.get(section, ())])
    for derived, source in getattr(cls, "DERIVED_FIELDS", {}).items():
        if derived in raw and source in raw:
            raise SetupError(f"give {derived} or {source}, not both ({source} sets "
                             f"{derived})", file=file, key=f"{section}.{derived}",
                             value=raw[derived])
    values = {}
    for name, field in fields.items():
        key_path = f"{section}.{name}"
        if name in raw:
            values[name] = read_field(field, raw[name], file, key_path, base_dir, annotations)
        elif field.default is REQUIRED:
            meta = field.metadata
            hint = (f" (a quantity of {meta['dimension']}, e.g. '1 "
                    f"{example_unit(meta['dimension'])}')" if meta["kind"] == "quantity" else "")
            raise SetupError(f"missing required key '{name}'{hint}: {meta['doc']}", file=file,
                             key=key_path)
    if section == "engine":
        values["torque_curve"] = _engine_curve(raw, values, file, base_dir)
    try:
        return cls(**values)
    except SetupError as exc:
        raise as_typed(exc, file, {f"{section}.{k}": v for k, v in raw.items()}) from None


def _engine_curve(raw: dict, values: dict, file: str, base_dir: Path | None) -> TorqueCurve:
    inline, csv_name = raw.get("torque_curve"), values.get("torque_curve_file")
    if inline is not None and csv_name:
        raise SetupError("give either torque_curve or torque_curve_file, not both", file=file,
                         key="engine.torque_curve_file", value=csv_name)
    if inline is not None:
        return values["torque_curve"]
    if not csv_name:
        raise SetupError("missing the torque curve: add [[engine.torque_curve]] points or "
                         "torque_curve_file = \"curve.csv\"", file=file, key="engine.torque_curve")
    csv_path = Path(csv_name)
    if not csv_path.is_absolute():
        csv_path = (base_dir or Path(".")) / csv_path
    speeds, torques = read_torque_csv(csv_path, file=file, key="engine.torque_curve_file")
    return make_curve(speeds, torques, str(csv_path), "engine.torque_curve_file")


def _read_calibration(raw, file: str) -> dict:
    if not isinstance(raw, dict):
        raise SetupError("expected a table", file=file, key="calibration", value=raw)
    for key, value in raw.items():
        if key not in CALIBRATION_KEYS:
            raise unknown_key(file, f"calibration.{key}", key, CALIBRATION_KEYS)
        if key == "correlation":
            continue
        items = value if isinstance(value, list) else [value]
        if not all(isinstance(item, str) for item in items):
            raise SetupError("expected text or a list of text (numbers as text with units)",
                             file=file, key=f"calibration.{key}", value=value)
    from cvtlab.io.calibration_record import read_covariance

    read_covariance(raw, file)
    return dict(raw)


def setup_from_dict(data: dict, *, file: str = "<setup>", base_dir: Path | None = None,
                    path: Path | None = None, catalogues=()) -> Setup:
    """Validate a parsed TOML document and build a :class:`Setup`.

    ``catalogues`` are more parts catalogue files (the command line's ``--catalogue``),
    besides the bundled one and the document's own ``catalogue`` key.
    """
    if not isinstance(data, dict):
        raise SetupError("a setup is a TOML table", file=file)
    known = [*SECTIONS, *TOP_LEVEL_TEXT, "calibration", CATALOGUE_KEY]
    for key in data:
        if key not in known:
            raise unknown_key(file, key, key, known)
    calibration = _read_calibration(data.get("calibration", {}), file)
    for key in TOP_LEVEL_TEXT:
        if key in data and not isinstance(data[key], str):
            raise SetupError("expected a text string", file=file, key=key, value=data[key])
    files = part_names.catalogue_paths(data[CATALOGUE_KEY], file, base_dir) \
        if CATALOGUE_KEY in data else ()
    for extra in catalogues:
        if not Path(extra).is_file():
            raise SetupError("catalogue file not found", file="--catalogue", value=str(extra))
    files += tuple(Path(p).resolve() for p in catalogues)
    annotations: dict = {}
    parts, named = {}, {}
    for section in SECTIONS:
        if section not in data:
            raise SetupError(f"missing section [{section}]", file=file, key=section)
        raw = data[section]
        if isinstance(raw, dict):
            raw, found = part_names.expand_part_keys(
                raw, section, lambda: part_names.parts_catalogue(files), file, annotations)
            named.update(found)
        parts[section] = _build_part(section, raw, file, base_dir, annotations)
    setup = Setup(**parts, name=data.get("name", ""), description=data.get("description", ""),
                  source=data.get("source", ""), path=path, annotations=annotations,
                  calibration=calibration, catalogue_files=files)
    if named:
        setup = dataclasses.replace(setup, named_parts=part_names.record(setup, named))
    check_geometry(setup, file)
    return setup


def parse_toml(text: str, file: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SetupError(f"not valid TOML: {exc}", file=file) from None


def load_setup(path, overrides=(), catalogues=()) -> Setup:
    """Load and validate a setup file, applying ``--set`` style overrides.

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML setup file.
    overrides : iterable of str or of (key, value)
        ``"secondary.helix_angle=28 deg"`` strings or ``(key, value)`` pairs (a part key
        takes a catalogue id: ``"primary.spring=gaged-purple"``).
    catalogues : iterable of paths
        More parts catalogues (CSV or TOML) to look part names up in.

    Examples
    --------
    >>> import cvtlab
    >>> setup = cvtlab.example("baja-gx9-ch440", overrides=["secondary.helix_angle=34 deg"])
    >>> round(setup.secondary.helix_angle * 180 / 3.141592653589793, 6)
    34.0
    """
    path = Path(path)
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SetupError("setup file not found", file=file) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SetupError(f"cannot read the setup file ({exc})", file=file) from None
    data = parse_toml(text, file)
    setup = setup_from_dict(data, file=file, base_dir=path.parent, path=path,
                            catalogues=catalogues)
    if not overrides:
        return setup
    from cvtlab.io.overrides import override_setup

    return override_setup(setup, overrides)
