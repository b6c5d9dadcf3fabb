"""Parts catalogues: springs, helices, flyweights and belts as typed records with sources.

The bundled tables (:mod:`cvtlab.catalogues`, the makers' figures as printed)
follow the conventions of their ``SOURCES.md``: the unit is in the column name (``_in``,
``_lbf``, ``_lbf_per_in``, ``_lbf_in_per_deg``, ``_deg``, ``_g``), values are as printed,
blank means "not given", and nothing is derived (no spring rate is computed from two force
points). Loading converts every value to an SI float with :mod:`cvtlab.units` and keeps the
printed text beside it, so a part can be written back into a setup exactly as its source
printed it (:meth:`CatalogPart.setup_values`).

A user's own catalogue is a CSV with the same column convention (plus a ``kind`` column,
unless the file is named like a bundled one, e.g. ``primary_springs.csv``) or a TOML file of
``[[part]]`` tables whose values are quantity strings (``spring_rate = "60 lbf/in"``).

Examples
--------
>>> from cvtlab.parts.catalogue import catalogue
>>> parts = catalogue()
>>> round(parts.get("gaged-orange").values["spring_rate"], 1)  # 60 lbf/in in N/m
10507.6
>>> parts.setup_values("gaged-orange")["primary.spring_rate"]
'60 lbf/in'
>>> [p.designation for p in parts.steps("helix", "gx9")]
['24', '28', '32', '33', '36', '38', '40', '42']
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cvtlab.catalogues.reader import CONFIDENCE, FIELDS, KINDS, did_you_mean, read_records
from cvtlab.errors import SetupError

__all__ = ["FIELDS", "KINDS", "CatalogPart", "Catalogue", "catalogue", "load_catalogue_file",
           "parse_helix_designation"]

#: What cvtlab assumes when it turns a TEAM A/B-C designation into helix segments.
TEAM_CAVEAT = ("cvtlab reads the transition distance C as the sheave travel where the start "
               "angle ends (sharp change), and the angles in its own convention (from the "
               "plane normal to the shaft); the stored source defines neither the reference "
               "of the angles nor where C is measured")
#: primary.flyweight_mass is per arm; a catalogue weight is one piece.
FLYWEIGHT_CAVEAT = ("the catalogue mass is one weight; primary.flyweight_mass is the mass on one "
                    "arm (one weight per arm on a Polaris P-85; add up the pieces stacked on an "
                    "arm otherwise, as on a GX9)")
#: Short family tags that tell apart two bundled parts that would get the same id.
FAMILY_TAGS = {"Polaris P-85 drive clutch (snowmobile)": "p85",
               "Polaris PVT drive clutch (ATV/utility)": "pvt",
               "Polaris PVT drive clutch (RANGER 500/570 2017-2018)": "ranger",
               "Gaged GX9 (SAE Baja)": "gx9"}
_TEAM = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*/\s*(\d+(?:\.\d+)?)\s*-\s*(\.?\d+(?:\.\d+)?)\s*$")
_SINGLE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([A-Za-z]?)\s*$")
_SEQUENCE = re.compile(r"^\s*\d+(?:\.\d+)?(?:\s*-\s*\d+(?:\.\d+)?)+\s*$")


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


@dataclass(frozen=True)
class CatalogPart:
    """One catalogue row: a part, its values in SI floats, and where they come from.

    Attributes
    ----------
    part_id : str
        Stable slug, e.g. ``"gaged-orange"``, ``"polaris-7041022-black"``, ``"team-7042181"``.
    kind : str
        One of :data:`KINDS`.
    manufacturer, designation : str
        The maker, and the colour (springs) or designation as printed (helices, weights).
    values : dict
        SI floats (N/m, m, N, N*m/rad, rad, kg); ``spring_points`` is a tuple of
        ``(length m, force N)``; ``helix_angle_sequence`` a tuple of rad;
        ``helix_segments`` (user catalogues) a tuple of ``(angle rad, until m or None)``.
    source, source_locator, confidence, note : str
        Provenance, as in the row.
    family, part_number : str
        Clutch family (belts: series) and part number, as printed ("" when not given).
    printed : dict
        The same values as quantity strings in the source's own units (``"60 lbf/in"``).
    attributes : dict
        Other text columns (``series``, ``spring_type``, the alternative helix designation).
    origin : str
        ``file:row`` the part was read from.
    """

    part_id: str
    kind: str
    manufacturer: str
    designation: str
    values: dict[str, Any]
    source: str
    source_locator: str
    confidence: str
    note: str
    family: str = ""
    part_number: str = ""
    printed: dict[str, Any] = field(default_factory=dict)
    attributes: dict[str, str] = field(default_factory=dict)
    origin: str = ""

    def setup_values(self) -> dict[str, Any]:
        """The setup-file fields this part sets, as quantity strings keyed ``section.field``.

        Only what the source gives is set: a Polaris P-85 spring sets
        ``primary.spring_points`` (its two rated force points, never a computed rate), a
        Gaged spring only ``primary.spring_rate``. The keys ``part.id``, ``part.source``,
        ``part.source_locator``, ``part.confidence``, ``part.note`` and, where cvtlab had to
        interpret the source, ``part.caveat`` carry the provenance (no setup section is
        called ``part``).

        Raises
        ------
        SetupError
            The part gives nothing a setup can use (e.g. an R-series helix whose angles are
            only in a chart image, or an angle sequence without the travel of each angle).

        Examples
        --------
        >>> from cvtlab.parts.catalogue import catalogue
        >>> catalogue().get("gaged-secondary-red").setup_values()["secondary.torsion_rate"]
        '0.592 lbf*in/deg'
        """
        fields = _SETUP_BUILDERS[self.kind](self)
        if not fields:
            raise SetupError(f"catalogue part '{self.part_id}' gives no value a setup can use "
                             f"(it has {', '.join(sorted(self.values)) or 'no values'})",
                             key=self.part_id)
        return {**fields, "part.id": self.part_id, "part.source": self.source,
                "part.source_locator": self.source_locator,
                "part.confidence": self.confidence, "part.note": self.note}


def _spring_fields(part: CatalogPart, section: str) -> dict[str, Any]:
    printed, out = part.printed, {}
    if section == "primary" and len(printed.get("spring_points", ())) >= 2:
        # Primary takes rated points instead of rate + free length, not both.
        out["primary.spring_points"] = [{"length": length, "force": force}
                                        for length, force in printed["spring_points"]]
        if "spring_free_length" in printed:
            out["part.caveat"] = (f"free length {printed['spring_free_length']} not set: a "
                                  "primary takes rated points or rate and free length")
        return out
    names = ("spring_rate", "spring_free_length") + (("torsion_rate",)
                                                     if section == "secondary" else ())
    for name in names:
        if name in printed:
            out[f"{section}.{name}"] = printed[name]
    return out


def _helix_fields(part: CatalogPart) -> dict[str, Any]:
    printed = part.printed
    if "helix_segments" in printed:
        return {"secondary.helix_segments": [
            {"angle": angle} if until is None else {"angle": angle, "until": until}
            for angle, until in printed["helix_segments"]]}
    if "helix_angle" in printed:
        return {"secondary.helix_angle": printed["helix_angle"]}
    names = ("helix_start_angle", "helix_finish_angle", "helix_transition_distance")
    if all(name in printed for name in names):
        # TEAM A/B-C: start angle until the transition distance, then the finish angle.
        return {"secondary.helix_segments": [
            {"angle": printed[names[0]], "until": printed[names[2]]},
            {"angle": printed[names[1]]}], "part.caveat": TEAM_CAVEAT}
    if "helix_start_angle" in printed or "helix_angle_sequence" in printed:
        raise SetupError(f"catalogue part '{part.part_id}' ({part.designation}) gives its "
                         "angles but not the travel where each one ends; write "
                         "[[secondary.helix_segments]] with 'until' yourself", key=part.part_id)
    return {}


def _flyweight_fields(part: CatalogPart) -> dict[str, Any]:
    if "flyweight_mass" not in part.printed:
        return {}
    return {"primary.flyweight_mass": part.printed["flyweight_mass"],
            "part.caveat": FLYWEIGHT_CAVEAT}


def _simple_fields(part: CatalogPart, section: str, names) -> dict[str, Any]:
    return {f"{section}.{n}": part.printed[n] for n in names if n in part.printed}


_SETUP_BUILDERS = {
    "primary_spring": lambda p: _spring_fields(p, "primary"),
    "secondary_spring": lambda p: _spring_fields(p, "secondary"),
    "helix": _helix_fields,
    "flyweight": _flyweight_fields,
    "belt": lambda p: _simple_fields(p, "belt", ("outside_length", "pitch_length",
                                                 "top_width", "thickness")),
}


def parse_helix_designation(text: str) -> dict[str, Any]:
    """Read a helix designation as printed into angles (deg) and a transition (in).

    * TEAM ``A/B-C`` (Polaris FS/FST manual p.8.8 "Team Ramp Angles"): start angle A,
      finish angle B, transition distance C in inches; ``"46"`` printed without its
      decimal point is read as 0.46 in (SOURCES.md, S4), ``".46"`` as printed.
    * A single number, optionally with a letter (``"36"``, ``"34M"``: Mod version):
      the nominal angle.
    * Hyphenated P-85 angles (``"40-38-36"``): the sequence in the order printed.

    Anything else (``"R1"``, ``"T-1"``: profiles given only as a chart) returns ``{}``.

    Examples
    --------
    >>> parse_helix_designation("66/44-46")
    {'start': 66.0, 'finish': 44.0, 'transition': 0.46}
    >>> parse_helix_designation("70/44 - .46")
    {'start': 70.0, 'finish': 44.0, 'transition': 0.46}
    >>> parse_helix_designation("40-38-36")
    {'sequence': (40.0, 38.0, 36.0), 'start': 40.0, 'finish': 36.0}
    >>> parse_helix_designation("34M")
    {'nominal': 34.0, 'suffix': 'M'}
    """
    match = _TEAM.match(text)
    if match:
        start, finish, transition = match.groups()
        # "46" (no decimal point) is hundredths of an inch by analogy with ".46"
        inches = float(transition) if "." in transition else float(transition) / 100.0
        return {"start": float(start), "finish": float(finish), "transition": inches}
    match = _SINGLE.match(text)
    if match:
        found = {"nominal": float(match.group(1))}
        return {**found, "suffix": match.group(2)} if match.group(2) else found
    if _SEQUENCE.match(text):
        angles = tuple(float(a) for a in text.split("-"))
        return {"sequence": angles, "start": angles[0], "finish": angles[-1]}
    return {}


# -- part ids and records -----------------------------------------------------------------
def _maker_tag(record: dict) -> str:
    maker = record.get("manufacturer", "")
    if maker.lower().startswith("not stated"):
        return FAMILY_TAGS.get(record.get("family", ""), _slug(record.get("family", "")))
    return _slug(maker.split()[0]) if maker.split() else "part"


def _base_id(record: dict) -> str:
    """The id rule per kind (docs/parts.md, "Part ids"); collisions get a family tag."""
    maker, number = _maker_tag(record), record.get("part_number", "")
    designation = record.get("designation", "")
    kind = record["kind"]
    if kind == "primary_spring":
        parts = [maker, number, designation]
    elif kind == "secondary_spring":
        parts = [maker, number] if number else [maker, "secondary", designation]
    elif kind == "helix":
        parts = [maker, number] if number else [maker, "helix", designation]
    elif kind == "flyweight":
        parts = [maker, number, designation]
    else:
        parts = [maker, number or designation]
    return "-".join(_slug(p) for p in parts if _slug(p))


def _assign_ids(records: list[dict], label: str) -> None:
    for record in records:
        given = record.get("part_id", "")
        record["part_id"] = _slug(given) if given else _base_id(record)
    first: set[str] = set()
    for record in records:  # the first row keeps the plain id, later ones get a family tag
        if record["part_id"] in first and not record.get("_given_id"):
            family = record.get("family", "")
            record["part_id"] += "-" + FAMILY_TAGS.get(family, _slug(family) or "2")
        first.add(record["part_id"])
    seen: dict[str, str] = {}
    for record in records:
        if record["part_id"] in seen:
            raise SetupError(f"part id '{record['part_id']}' is used twice (also at "
                             f"{seen[record['part_id']]}); give each part its own part_id",
                             **_where_of(record, label)("part_id"))
        seen[record["part_id"]] = record["origin"]


def _check_values(values: dict, where_of) -> None:
    """Ranges the setup schema would refuse: helix angles in (0, 90) deg, no zero rates."""
    for name in ("helix_angle", "helix_start_angle", "helix_finish_angle"):
        if name in values and not 0.0 < values[name] < math.pi / 2:
            raise SetupError("helix angle must be between 0 and 90 deg", **where_of(name),
                             value=f"{math.degrees(values[name]):.6g} deg")
    for name in ("spring_rate", "flyweight_mass", "outside_length", "spring_free_length"):
        if values.get(name) == 0.0:
            raise SetupError("must be greater than zero", **where_of(name), value=0)


def _part(record: dict, label: str) -> CatalogPart:
    where_of = _where_of(record, label)
    if not record.get("source", "").strip():
        raise SetupError("every part needs a source (where its numbers come from)",
                         **where_of("source"))
    confidence = record.get("confidence", "").strip() or "not stated"
    if confidence not in (*CONFIDENCE, "not stated"):
        raise SetupError(f"confidence must be one of {', '.join(CONFIDENCE)}",
                         **where_of("confidence"), value=confidence)
    _check_values(record["values"], where_of)
    return CatalogPart(
        part_id=record["part_id"], kind=record["kind"],
        manufacturer=record.get("manufacturer", ""),
        designation=record.get("designation", ""), values=record["values"],
        source=record["source"].strip(), source_locator=record.get("source_locator", ""),
        confidence=confidence, note=record.get("note", ""), family=_family(record),
        part_number=record.get("part_number", ""), printed=record["printed"],
        attributes=record["attributes"], origin=record["origin"])


def _family(record: dict) -> str:
    """The clutch family; a belt table has none, so its series stands in."""
    if record.get("family"):
        return record["family"]
    return record["attributes"].get("series", "") if record["kind"] == "belt" else ""


def _where_of(record: dict, label: str):
    origin = record["origin"].rpartition(":")[2]

    def where(name: str) -> dict:
        column = record["columns"].get(name, name)
        if origin.startswith("part["):
            return {"file": label, "key": f"{origin}.{column}"}
        return {"file": label, "key": f"row {origin}, column {column}"}

    return where


def load_catalogue_file(path: str | Path, kind: str | None = None) -> list[CatalogPart]:
    """Read one catalogue file (CSV or TOML) into parts, with the same validation as the
    bundled tables. ``kind`` defaults to the file's name (``helices.csv``) or its ``kind``
    column / keys.

    Raises
    ------
    SetupError
        Naming the file, the row (``row 3`` in a CSV, ``part[2]`` in a TOML) and the
        column: a bare number where a unit is needed, an unknown unit or column, a missing
        column, a row without a source.
    """
    label = str(path)
    records = read_records(path, kind)
    for record in records:
        record["_given_id"] = bool(record.get("part_id"))
    _assign_ids(records, label)
    return [_part(record, label) for record in records]


@functools.lru_cache(maxsize=1)
def _bundled() -> tuple[CatalogPart, ...]:
    from cvtlab.catalogues import bundled_files

    return tuple(part for path in bundled_files() for part in load_catalogue_file(path))


class Catalogue:
    """Parts by id, kind and family.

    Build one with :func:`catalogue`. Iterating gives the parts in file order.
    """

    def __init__(self, parts):
        self._parts: dict[str, CatalogPart] = {}
        for part in parts:
            if part.part_id in self._parts:
                raise SetupError(f"part id '{part.part_id}' is already in the catalogue (from "
                                 f"{self._parts[part.part_id].origin}); give it another "
                                 "part_id", file=part.origin, key="part_id")
            self._parts[part.part_id] = part

    def __len__(self) -> int:
        return len(self._parts)

    def __iter__(self):
        return iter(self._parts.values())

    def __contains__(self, part_id: object) -> bool:
        return part_id in self._parts

    def parts(self, kind: str | None = None) -> list[CatalogPart]:
        """All parts, or those of one kind (see :data:`KINDS`)."""
        if kind is not None and kind not in KINDS:
            raise SetupError(f"unknown kind{did_you_mean(kind, KINDS)} (expected one of "
                             f"{', '.join(KINDS)})", key="kind", value=kind)
        return [p for p in self._parts.values() if kind is None or p.kind == kind]

    def get(self, part_id: str, kind: str | None = None) -> CatalogPart:
        """The part with this id; ``kind`` checks it is the expected kind of part.

        Examples
        --------
        >>> from cvtlab.parts.catalogue import catalogue
        >>> catalogue().get("gaged-orang")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        cvtlab.errors.SetupError: gaged-orang: unknown catalogue part; did you mean ...
        """
        part = self._parts.get(part_id)
        if part is None:
            hint = did_you_mean(part_id, self._parts) or " (see 'cvtlab parts list')"
            raise SetupError(f"unknown catalogue part{hint}", key=part_id)
        if kind is not None and part.kind != kind:
            raise SetupError(f"catalogue part is a {part.kind}, not a {kind}", key=part_id)
        return part

    def setup_values(self, part_id: str) -> dict[str, Any]:
        """The setup fields the part sets (:meth:`CatalogPart.setup_values`)."""
        return self.get(part_id).setup_values()

    def families(self, kind: str | None = None) -> list[str]:
        """Clutch families (belts: series) present, in file order."""
        return list(dict.fromkeys(p.family for p in self.parts(kind) if p.family))

    def steps(self, kind: str, family: str) -> list[CatalogPart]:
        """The parts of one family in tuning order: rate (springs), angle (helices), mass
        (weights), outside length (belts). A primary spring given by force points is
        ordered by its force at the longest rated length (installed); parts without the
        ordering value are left out. ``family`` may be any part of the family's name or of
        "maker family", any case (``"gx9"``, ``"comet 30"``). Equal steps (the same value
        twice in the source) are both kept.

        Examples
        --------
        >>> from cvtlab.parts.catalogue import catalogue
        >>> [p.part_id for p in catalogue().steps("primary_spring", "gx9")]
        ['gaged-black', 'gaged-orange', 'gaged-purple']
        """
        families = self.families(kind)
        makers = {f: " ".join(dict.fromkeys(p.manufacturer for p in self.parts(kind)
                                            if p.family == f)) for f in families}
        wanted = family.lower()
        exact = [f for f in families if f.lower() == wanted]
        found = exact or [f for f in families if wanted in f"{makers[f]} {f}".lower()]
        if len(found) != 1:
            what = "matches several families" if found else "matches no family"
            raise SetupError(f"'{family}' {what} of {kind}{did_you_mean(family, families)}"
                             f" (families: {'; '.join(found or families)})", key="family",
                             value=family)
        members = [(_step_key(p), i, p) for i, p in enumerate(self.parts(kind))
                   if p.family == found[0]]
        return [p for key, _, p in sorted((m for m in members if m[0] is not None),
                                          key=lambda m: (m[0], m[1]))]


def _step_key(part: CatalogPart) -> float | None:
    values = part.values
    if part.kind in ("primary_spring", "secondary_spring"):
        if "spring_rate" in values:
            return values["spring_rate"]
        points = values.get("spring_points")
        return max(points)[1] if points else None
    name = {"helix": "helix_angle", "flyweight": "flyweight_mass",
            "belt": "outside_length"}[part.kind]
    if part.kind == "helix" and name not in values:
        name = "helix_start_angle"
    return values.get(name)


def catalogue(extra: str | Path | list | tuple | None = None) -> Catalogue:
    """The bundled catalogue plus, optionally, a user's own catalogue file(s).

    Parameters
    ----------
    extra : path or list of paths, optional
        CSV or TOML catalogues (:func:`load_catalogue_file`); their part ids must not
        repeat a bundled one.

    Examples
    --------
    >>> from cvtlab.parts.catalogue import catalogue
    >>> len(catalogue().parts("secondary_spring"))
    13
    """
    files = [] if extra is None else [extra] if isinstance(extra, str | Path) else list(extra)
    parts = list(_bundled())
    for path in files:
        parts.extend(load_catalogue_file(path))
    return Catalogue(parts)
