"""Catalogue parts named in a setup: ``[primary] spring = "gaged-orange"`` instead of its numbers.

A part key names one catalogue part (:mod:`cvtlab.parts.catalogue`); the loader replaces it
with the fields the part sets (:meth:`~cvtlab.parts.catalogue.CatalogPart.setup_values`), read
by the same field readers as numbers written by hand, and keeps the part's provenance as the
fields' ``source`` and ``note``. The part keys (:data:`PART_KEYS`):

* ``[primary] spring``: a primary spring; ``flyweight``: a flyweight, or a list of them
  stacked on one arm (their masses add up);
* ``[secondary] spring``: a secondary spring; ``helix``: a helix;
* ``[belt] part``: a belt.

A field the part sets may not also be written in the same section, nor one of its
alternatives (``spring_points`` next to a spring that sets ``spring_rate``): the setup would
say two things about the same hardware, so that is an error naming both. To run a part with
another value, override it (``--set primary.spring_rate=65 lbf/in``): the setup then no
longer is that part and is written back with its numbers.

The setup remembers which part set which fields (:class:`NamedPart`); the TOML writer writes
the name back instead of the numbers as long as the numbers are still the part's
(:func:`current_named_parts`), so a round trip keeps ``spring = "gaged-orange"``.

A setup may name its own catalogue files, relative to the setup file, at the top level
(``catalogue = "my-parts.csv"`` or a list); ``--catalogue FILE`` on the command line adds
more.
"""

from __future__ import annotations

import difflib
import os
from dataclasses import dataclass
from pathlib import Path

from cvtlab.errors import SetupError

#: section -> {part key: catalogue kind}
PART_KEYS = {"primary": {"spring": "primary_spring", "flyweight": "flyweight"},
             "secondary": {"spring": "secondary_spring", "helix": "helix"},
             "belt": {"part": "belt"}}
KIND_WORDS = {"primary_spring": "primary spring", "secondary_spring": "secondary spring",
              "helix": "helix", "flyweight": "flyweight", "belt": "belt"}


@dataclass(frozen=True, eq=False)
class NamedPart:
    """A catalogue part named by a setup, and the fields it set there.

    Attributes
    ----------
    key : str
        The part key, e.g. ``"primary.spring"``.
    part_ids : tuple of str
        The part id (several for flyweights stacked on one arm).
    values : dict
        ``section.field`` -> the value the part gave, as the part holds it (SI floats,
        tuples of tables), to tell later whether the setup still is that part.
    """

    key: str
    part_ids: tuple[str, ...]
    values: dict

    @property
    def text(self):
        """The value written in a setup file: the id, or the list of stacked ids."""
        return self.part_ids[0] if len(self.part_ids) == 1 else list(self.part_ids)


def is_part_key(section: str, name: str) -> bool:
    """Whether ``section.name`` is a part key (``primary.spring``, ``belt.part``, ...)."""
    return name in PART_KEYS.get(section, {})


def catalogue_paths(raw, file: str, base_dir: Path | None) -> tuple[Path, ...]:
    """The top-level ``catalogue`` value (text or a list of text) as absolute paths."""
    items = raw if isinstance(raw, list) else [raw]
    if not items or not all(isinstance(item, str) and item.strip() for item in items):
        raise SetupError("expected the path of a catalogue file (CSV or TOML) or a list of "
                         "them", file=file, key="catalogue", value=raw)
    paths = []
    for item in items:
        path = Path(item)
        if not path.is_absolute():
            path = (base_dir or Path(".")) / path
        if not path.is_file():
            raise SetupError("catalogue file not found", file=file, key="catalogue",
                             value=str(path))
        paths.append(path.resolve())
    return tuple(paths)


def _stamp(path: Path) -> tuple:
    try:
        stat = path.stat()
    except OSError:
        return (str(path), None, None)
    return (str(path), stat.st_mtime_ns, stat.st_size)


_CACHE: dict = {}


def parts_catalogue(paths=()):
    """The bundled catalogue plus the files ``paths`` (kept while the files are unchanged,
    so a sweep over catalogue parts reads them once)."""
    from cvtlab.parts.catalogue import catalogue

    stamp = tuple(_stamp(Path(p)) for p in paths)
    found = _CACHE.get(stamp)
    if found is None:
        found = catalogue(list(paths) or None)
        _CACHE.clear()
        _CACHE[stamp] = found
    return found


def _get(parts, part_id, kind: str, file: str, key: str):
    if not isinstance(part_id, str) or not part_id.strip():
        raise SetupError(f"expected the id of a {KIND_WORDS[kind]} in the catalogue (see "
                         f"'cvtlab parts list --kind {kind}')", file=file, key=key,
                         value=part_id)
    if part_id not in parts:
        same_kind = [p.part_id for p in parts.parts(kind)]
        close = difflib.get_close_matches(part_id, same_kind, n=3, cutoff=0.4)
        hint = (f"; closest {KIND_WORDS[kind]} ids: {', '.join(close)}" if close else
                f"; see 'cvtlab parts list --kind {kind}'")
        raise SetupError(f"unknown catalogue part{hint}", file=file, key=key, value=part_id)
    part = parts.get(part_id)
    if part.kind != kind:
        raise SetupError(f"catalogue part '{part_id}' is a {KIND_WORDS[part.kind]}, not a "
                         f"{KIND_WORDS[kind]}", file=file, key=key, value=part_id)
    return part


def _provenance(fields: dict, given: str) -> dict:
    note = f"confidence {fields['part.confidence']}"
    for extra in ("part.caveat", "part.note"):
        if fields.get(extra):
            note += f"; {fields[extra]}"
    source = f"catalogue part {given}: {fields['part.source']}"
    if fields.get("part.source_locator"):
        source += f" ({fields['part.source_locator']})"
    return {"source": source, "note": note}


def part_fields(parts, section: str, name: str, value, file: str) -> tuple[dict, dict, tuple]:
    """The setup fields a part key sets.

    Parameters
    ----------
    parts : Catalogue
    section, name : str
        The part key, e.g. ``"primary"``, ``"spring"``.
    value : str or list of str
        The part id (a list of flyweight ids stacked on one arm).
    file : str
        For messages.

    Returns
    -------
    fields : dict
        ``field name -> value`` as a setup file would write it (quantity strings, lists of
        tables).
    provenance : dict
        ``source`` and ``note`` for every field.
    ids : tuple of str

    Raises
    ------
    SetupError
        Unknown part (with the closest ids of that kind), a part of another kind, or a part
        that gives nothing a setup can use.
    """
    from cvtlab.units import format_quantity

    key, kind = f"{section}.{name}", PART_KEYS[section][name]
    stacked = kind == "flyweight" and isinstance(value, list)
    ids = value if stacked else [value]
    if stacked and not ids:
        raise SetupError("expected one or more flyweight ids", file=file, key=key, value=value)
    found = [_get(parts, part_id, kind, file, key) for part_id in ids]
    try:
        given = [part.setup_values() for part in found]
    except SetupError as exc:
        raise SetupError(exc.detail, file=file, key=key, value=exc.key) from None
    fields = {k.split(".", 1)[1]: v for k, v in given[0].items() if not k.startswith("part.")}
    if stacked and len(found) > 1:
        total = sum(part.values["flyweight_mass"] for part in found)
        fields = {"flyweight_mass": format_quantity(total, "mass", "g", digits=12)}
    provenance = _provenance(given[0], " + ".join(ids))
    if len(found) > 1:
        provenance["source"] = "; ".join(_provenance(g, part.part_id)["source"]
                                         for g, part in zip(given, found, strict=True))
        provenance["note"] = f"{len(found)} weights stacked on one arm; " + \
            provenance["note"]
    return fields, provenance, tuple(ids)


def check_conflicts(raw: dict, section: str, name: str, part_id, fields: dict,
                    file: str) -> None:
    """Refuse a field written both by a part key and by hand (or one of its alternatives)."""
    from cvtlab.parts.spec import ALTERNATIVES

    for field in fields:
        clashing = [field, *(other.split(".", 1)[1]
                             for other in ALTERNATIVES.get(f"{section}.{field}", ()))]
        for other in clashing:
            if other in raw:
                raise SetupError(
                    f"{section}.{other} is written here and also set by {name} = "
                    f"{part_id!r} ({field} = {fields[field]!r}); remove one: name the part "
                    f"and leave its values to the catalogue, or write all the values "
                    f"without naming it", file=file, key=f"{section}.{other}",
                    value=raw[other])


def expand_part_keys(raw: dict, section: str, parts_of, file: str,
                     annotations: dict) -> tuple[dict, dict]:
    """``raw`` (one section of a setup file) with its part keys replaced by the parts'
    fields; returns ``(raw, {key: (ids, fields)})``. ``parts_of()`` gives the catalogue
    (called only when a part is named)."""
    names = [name for name in PART_KEYS.get(section, {}) if name in raw]
    if not names:
        return raw, {}
    raw = dict(raw)
    named = {}
    given = {name: raw.pop(name) for name in names}
    for name, value in given.items():
        fields, provenance, ids = part_fields(parts_of(), section, name, value, file)
        check_conflicts(raw, section, name, value, fields, file)
        for field, text in fields.items():
            raw[field] = text
            annotations[f"{section}.{field}"] = dict(provenance)
        named[f"{section}.{name}"] = (ids, tuple(fields))
    return raw, named


def record(setup, named: dict) -> dict:
    """The :class:`NamedPart` records of a built setup from ``{key: (ids, fields)}``."""
    out = {}
    for key, (ids, fields) in named.items():
        section = key.split(".", 1)[0]
        part = getattr(setup, section)
        values = {f"{section}.{field}": getattr(part, field) for field in fields}
        out[key] = NamedPart(key, ids, values)
    return out


def _still(setup, named: NamedPart) -> bool:
    from cvtlab.parts.spec import ALTERNATIVES

    for key, value in named.values.items():
        section, field = key.split(".", 1)
        part = getattr(setup, section)
        if getattr(part, field) != value:
            return False
        for other in ALTERNATIVES.get(key, ()):
            if other not in named.values and getattr(part, other.split(".", 1)[1]) is not None:
                return False
    return True


def current_named_parts(setup) -> dict:
    """The setup's named parts whose values the setup still has (an override or a tuning
    step that changed one of them makes that name no longer true)."""
    return {key: named for key, named in getattr(setup, "named_parts", {}).items()
            if _still(setup, named)}


def catalogue_text(paths, base_dir: Path | None):
    """The top-level ``catalogue`` value to write: paths relative to ``base_dir`` when it
    is given and they share a drive, else absolute."""
    out = []
    for path in paths:
        text = str(path)
        if base_dir is not None:
            try:
                text = os.path.relpath(path, Path(base_dir).resolve())
            except ValueError:  # another drive (Windows)
                text = str(path)
        out.append(Path(text).as_posix())
    return out[0] if len(out) == 1 else out


def override_fields(setup, key: str, value, option: str) -> tuple[list, dict, tuple]:
    """A part key given as an override (``--set primary.spring=gaged-purple``): the
    ``(field key, value)`` pairs to apply, their provenance, and the part ids."""
    section, name = key.split(".", 1)
    parts = parts_catalogue(getattr(setup, "catalogue_files", ()))
    fields, provenance, ids = part_fields(parts, section, name, value, option)
    return [(f"{section}.{field}", text) for field, text in fields.items()], provenance, ids


__all__ = ["PART_KEYS", "NamedPart", "catalogue_paths", "catalogue_text", "check_conflicts",
           "current_named_parts", "expand_part_keys", "is_part_key", "override_fields",
           "part_fields", "parts_catalogue", "record"]
