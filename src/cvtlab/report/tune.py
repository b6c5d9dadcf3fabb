"""The tune as tuners write it: weights in grams per arm, spring colour and rate, helix angle,
preload hole, belt and gearing, each value in the unit of its setup field.

What the setup holds is shown, nothing else: a spring colour appears only where a bundled
catalogue part (:mod:`cvtlab.parts.catalogue`) has exactly the setup's printed value, and
says which part it matched; the torsion preload is a pretension hole where the setup gives
one (``secondary.torsion_preload_hole``), with the twist it makes. A value the setup marks
``estimated`` or whose source says it was calibrated is flagged in the ``note`` column.

>>> import cvtlab
>>> rows = tune_rows(cvtlab.example("baja-gx9-ch440"))
>>> [row.value for row in rows if row.item == "flyweights"]
['4 x 134 g (536 g in all)']
>>> [row.value for row in rows if row.item == "spring"][0]
'orange, 60 lbf/in'
"""

from __future__ import annotations

import dataclasses
import math

from cvtlab.constants import RPM
from cvtlab.parts import SECTIONS
from cvtlab.parts.spec import part_fields
from cvtlab.units import format_quantity

#: A catalogue value matches a setup value when they agree to this relative tolerance.
MATCH_TOLERANCE = 1e-3


@dataclasses.dataclass(frozen=True)
class TuneRow:
    """One line of the tune: the part, what it is, its value as written, and a note."""

    part: str
    item: str
    value: str
    note: str = ""


def _meta(key: str) -> dict:
    section, name = key.split(".")
    fields = {f.name: f for f in part_fields(SECTIONS[section])}
    return fields[name].metadata


def field_text(setup, key: str, digits: int = 4) -> str | None:
    """A setup field as a quantity string in its own unit (``"134 g"``), or None if unset.

    Examples
    --------
    >>> import cvtlab
    >>> field_text(cvtlab.example("baja-gx9-ch440"), "secondary.helix_angle")
    '38 deg'
    """
    section, name = key.split(".")
    value = getattr(getattr(setup, section), name)
    if value is None:
        return None
    meta = _meta(key)
    if meta["kind"] == "integer":
        return str(int(value))
    if meta["kind"] != "quantity":
        return str(value)
    if meta["dimension"] == "dimensionless":
        return f"{value:.{digits}g}"
    return format_quantity(value, meta["dimension"], meta.get("unit"), digits=digits)


def field_note(setup, key: str) -> str:
    """``estimated`` or ``calibrated`` from the field's provenance (or its part's flag)."""
    note = setup.annotations.get(key, {})
    source = str(note.get("source", "")).lower()
    if source.startswith("calibrated"):
        return "calibrated"
    section = key.split(".")[0]
    if note.get("estimated") or getattr(getattr(setup, section), "estimated", False):
        return "estimated"
    return ""


def _close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=MATCH_TOLERANCE)


def _catalogue():
    from cvtlab.parts.catalogue import catalogue

    return catalogue()


def primary_spring_parts(setup) -> list:
    """Catalogue primary springs whose printed rate equals the setup's spring rate."""
    rate = setup.primary.spring_rate
    if rate is None:
        return []
    return [p for p in _catalogue().parts("primary_spring")
            if "spring_rate" in p.values and _close(p.values["spring_rate"], rate)]


def secondary_spring_parts(setup) -> list:
    """Catalogue secondary springs whose printed torsion rate and (where printed) axial rate
    both equal the setup's."""
    secondary = setup.secondary
    found = []
    for part in _catalogue().parts("secondary_spring"):
        values = part.values
        if "torsion_rate" not in values or not _close(values["torsion_rate"],
                                                       secondary.torsion_rate):
            continue
        if "spring_rate" in values and not _close(values["spring_rate"], secondary.spring_rate):
            continue
        found.append(part)
    return found


def preload_text(setup) -> tuple[str, str]:
    """The torsion preload as a tuner names it, and a note: the hole and the twist it makes
    where the setup gives a hole, else the twist.

    Examples
    --------
    >>> import cvtlab
    >>> text, note = preload_text(cvtlab.example("baja-gx9-ch440"))
    >>> text.startswith("hole 6 (")
    True
    """
    secondary = setup.secondary
    twist = field_text(setup, "secondary.torsion_preload")
    if secondary.torsion_preload_hole is None:
        return twist, field_note(setup, "secondary.torsion_preload")
    pitch = field_text(setup, "secondary.torsion_hole_pitch")
    zero = field_text(setup, "secondary.torsion_hole_zero")
    notes = [n for n in (field_note(setup, "secondary.torsion_hole_pitch"),) if n]
    return (f"hole {secondary.torsion_preload_hole} ({twist} twist)",
            f"(hole - {zero}) x {pitch}" + (f"; pitch {notes[0]}" if notes else ""))


def _designations(parts) -> str:
    return " / ".join(dict.fromkeys(p.designation for p in parts))


def _matched(parts) -> str:
    if not parts:
        return ""
    return "catalogue: " + ", ".join(f"{p.part_id} ({p.family})" for p in parts)


def _primary_rows(setup) -> list[TuneRow]:
    primary = setup.primary
    mass = field_text(setup, "primary.flyweight_mass")
    total = format_quantity(primary.flyweight_mass * primary.flyweight_count, "mass", "g",
                            digits=4)
    rows = [TuneRow("primary", "flyweights", f"{primary.flyweight_count} x {mass} ({total} in "
                                             "all)", field_note(setup, "primary.flyweight_mass")),
            TuneRow("primary", "flyweight model", primary.flyweight_model or "point_mass")]
    if primary.ramp_grind:
        grinds = ", ".join(
            f"{format_quantity(g['depth'], 'length', 'in', digits=3)} off "
            f"{format_quantity(g['start'], 'length', 'mm', digits=4)} to "
            f"{format_quantity(g['end'], 'length', 'mm', digits=4)}" for g in primary.ramp_grind)
        rows.append(TuneRow("primary", "ramp grind", grinds))
    if primary.spring_rate is not None:
        parts = primary_spring_parts(setup)
        colour = _designations(parts)
        rate = field_text(setup, "primary.spring_rate")
        rows.append(TuneRow("primary", "spring", f"{colour}, {rate}" if colour else rate,
                            _matched(parts) or field_note(setup, "primary.spring_rate")))
        rows.append(TuneRow("primary", "spring free / installed length",
                            f"{field_text(setup, 'primary.spring_free_length')} / "
                            f"{field_text(setup, 'primary.spring_installed_length')}"))
    else:
        points = ", ".join(f"{format_quantity(p['force'], 'force', 'lbf', digits=4)} at "
                           f"{format_quantity(p['length'], 'length', 'in', digits=4)}"
                           for p in primary.spring_points or ())
        rows.append(TuneRow("primary", "spring (force points)", points))
    rows.append(TuneRow("primary", "spring preload (installed)",
                        format_quantity(primary.spring_preload, "force", "lbf", digits=4)))
    if primary.deadzone:
        rows.append(TuneRow("primary", "dead zone", field_text(setup, "primary.deadzone"),
                            field_note(setup, "primary.deadzone")))
    return rows


def _helix_text(setup) -> str:
    secondary = setup.secondary
    if secondary.helix_angle is not None:
        return field_text(setup, "secondary.helix_angle")
    angles = [f"{math.degrees(angle):.4g}" for angle, _ in secondary.helix_segments]
    ends = [format_quantity(until, "length", "mm", digits=3)
            for _, until in secondary.helix_segments if until is not None]
    return "-".join(angles) + " deg" + (f" (changes at {', '.join(ends)})" if ends else "")


def _secondary_rows(setup) -> list[TuneRow]:
    parts = secondary_spring_parts(setup)
    colour = _designations(parts)
    preload, preload_note = preload_text(setup)
    rows = [TuneRow("secondary", "helix", _helix_text(setup),
                    field_note(setup, "secondary.helix_angle")),
            TuneRow("secondary", "helix ramp radius", field_text(setup, "secondary.helix_radius"),
                    field_note(setup, "secondary.helix_radius")),
            TuneRow("secondary", "spring",
                    (f"{colour}, " if colour else "")
                    + f"{field_text(setup, 'secondary.torsion_rate')} torsion, "
                    f"{field_text(setup, 'secondary.spring_rate')} axial", _matched(parts)),
            TuneRow("secondary", "torsion preload", preload, preload_note)]
    if setup.secondary.helix_friction is not None:
        rows.append(TuneRow("secondary", "helix friction",
                            field_text(setup, "secondary.helix_friction"),
                            field_note(setup, "secondary.helix_friction")))
    return rows


def _other_rows(setup) -> list[TuneRow]:
    belt, driveline, engine = setup.belt, setup.driveline, setup.engine
    ratios = setup.ratio_range
    length_key = "belt.pitch_length" if belt.pitch_length is not None else "belt.outside_length"
    rows = [TuneRow("belt", "length", field_text(setup, length_key), field_note(setup, length_key))]
    if belt.friction is not None:
        rows.append(TuneRow("belt", "friction", field_text(setup, "belt.friction"),
                            field_note(setup, "belt.friction")))
    rows += [
        TuneRow("layout", "centre distance", field_text(setup, "layout.center_distance")),
        TuneRow("gearing", "CVT ratio range", f"{ratios.low_ratio:.3f} to {ratios.high_ratio:.3f}"),
        TuneRow("gearing", "reduction", f"{driveline.reduction:.4g} : 1"),
        TuneRow("gearing", "overall (low / high)",
                f"{ratios.low_ratio * driveline.reduction:.2f} / "
                f"{ratios.high_ratio * driveline.reduction:.2f} : 1"),
        TuneRow("gearing", "wheel / sprocket radius", field_text(setup, "driveline.wheel_radius")),
        TuneRow("engine", "idle", field_text(setup, "engine.idle_speed"),
                field_note(setup, "engine.idle_speed")),
    ]
    if engine.governed_speed is not None:
        rows.append(TuneRow("engine", "governed", field_text(setup, "engine.governed_speed"),
                            field_note(setup, "engine.governed_speed")))
    if engine.torque_scale != 1.0:
        rows.append(TuneRow("engine", "torque scale", field_text(setup, "engine.torque_scale"),
                            field_note(setup, "engine.torque_scale")))
    speed, power = engine.power_peak()
    rows.append(TuneRow("engine", "power peak",
                        f"{format_quantity(power, 'power', 'hp', digits=3)} at "
                        f"{speed / RPM:.0f} rpm"))
    rows.append(TuneRow("vehicle", "mass", field_text(setup, "vehicle.mass"),
                        field_note(setup, "vehicle.mass")))
    return rows


def tune_rows(setup) -> list[TuneRow]:
    """The tune of ``setup`` (module docstring), primary first."""
    return _primary_rows(setup) + _secondary_rows(setup) + _other_rows(setup)


__all__ = ["TuneRow", "field_note", "field_text", "preload_text", "primary_spring_parts",
           "secondary_spring_parts", "tune_rows"]
