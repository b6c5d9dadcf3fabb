"""``cvtlab parts list`` and ``cvtlab parts show``: the parts catalogue with its sources;
``cvtlab parts flyweight``: a flyweight what-if (mass, c.g., moments, force).

Wiring: in :func:`cvtlab.cli.main.build_parser`, call ``parts_commands.register(sub)``
with the top-level subparsers. Each action sets ``func`` (``handler(args) -> int``);
:func:`run_parts` calls it, so the ``run_<command>`` lookup of ``main`` works as well once
this module is in its list.

>>> import argparse
>>> parser = argparse.ArgumentParser(prog="cvtlab")
>>> _ = register(parser.add_subparsers(dest="command"))
>>> parser.parse_args(["parts", "show", "gaged-orange"]).func.__name__
'run_parts_show'
"""

from __future__ import annotations

import json

from cvtlab.cli.terminal import escape, new_table
from cvtlab.units import DIMENSIONS, format_quantity

KIND_CHOICES = ("primary_spring", "secondary_spring", "helix", "flyweight", "belt")


def register(subparsers):
    """Add ``parts`` (with ``list`` and ``show``) to a top-level ``add_subparsers()``."""
    parts = subparsers.add_parser("parts", help="the parts catalogue: springs, helices, "
                                                "flyweights and belts, each with its source")
    actions = parts.add_subparsers(dest="parts_action", metavar="ACTION", required=True)
    p = actions.add_parser("list", help="list catalogue parts with their values and sources")
    p.add_argument("--kind", choices=KIND_CHOICES, help="only this kind of part")
    _add_catalogue_option(p)
    p.add_argument("--json", action="store_true", help="print the parts as JSON")
    p.set_defaults(func=run_parts_list)
    p = actions.add_parser("show", help="one part: values (as printed and SI), the setup "
                                        "fields it sets, and its provenance")
    p.add_argument("part_id", metavar="PART_ID", help="e.g. gaged-orange, team-7042181")
    _add_catalogue_option(p)
    p.add_argument("--json", action="store_true", help="print the part as JSON")
    p.set_defaults(func=run_parts_show)
    p = actions.add_parser(
        "flyweight", help="flyweight what-if: mass, c.g., second moment and force of one arm, "
                          "as the setup has it and with --add / --set")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    p.add_argument("--add", action="append", default=[], metavar="MASS[ at DISTANCE[, ANGLE]]",
                   help='add a rivet or set screw to each arm, e.g. --add "2 g at 38 mm" or '
                        '"2 g at 38 mm, 10 deg" (from the pivot, angle from the arm line; '
                        'no position: at the c.g.); repeatable')
    from cvtlab.cli.options import add_set

    add_set(p)
    p.add_argument("--json", action="store_true", help="print both summaries as JSON")
    p.set_defaults(func=run_parts_flyweight)
    return parts


def _add_catalogue_option(parser) -> None:
    parser.add_argument("--catalogue", action="append", default=[], metavar="FILE",
                        help="also read your own catalogue (.csv with units in the column "
                             "names, or .toml with quantity strings); repeatable")


def run_parts(args) -> int:
    """Dispatch ``cvtlab parts ACTION`` to the action's handler."""
    return args.func(args)


def _console():
    from rich.console import Console

    return Console(highlight=False)


def _catalogue(args):
    from cvtlab.parts.catalogue import catalogue

    return catalogue(args.catalogue or None)


def _si_text(name: str, value, kind: str) -> str:
    """An SI value (or tuple of them) with its SI unit."""
    from cvtlab.parts.catalogue import FIELDS

    if name == "spring_points":
        return ", ".join(f"({format_quantity(length, 'length', 'm', 5)}, "
                         f"{format_quantity(force, 'force', 'N', 5)})" for length, force in value)
    if name == "helix_segments":
        return ", ".join(format_quantity(angle, "angle", "rad", 5) + (
            "" if until is None else f" until {format_quantity(until, 'length', 'm', 5)}")
            for angle, until in value)
    dimension = FIELDS[kind][name]
    unit = DIMENSIONS[dimension]
    if isinstance(value, tuple):
        return ", ".join(format_quantity(v, dimension, unit, 5) for v in value)
    return format_quantity(value, dimension, unit, 6)


def _printed_text(name: str, value) -> str:
    if name == "spring_points":
        return ", ".join(f"{force} at {length}" for length, force in value)
    if name == "helix_segments":
        return ", ".join(angle if until is None else f"{angle} until {until}"
                         for angle, until in value)
    return str(value)


#: The values ``parts list`` shows, with a short label (``parts show`` shows them all).
HEADLINE = {"spring_rate": "", "torsion_rate": "torsion ", "spring_points": "",
            "spring_free_length": "free ", "helix_angle": "", "helix_angle_sequence": "",
            "helix_start_angle": "start ", "helix_finish_angle": "finish ",
            "helix_transition_distance": "transition ", "helix_segments": "",
            "flyweight_mass": "", "outside_length": "outside ", "top_width": "top "}


def _headline(part) -> str:
    printed = dict(part.printed)
    if "helix_angle_sequence" in printed:  # start and finish repeat its ends
        printed.pop("helix_start_angle", None)
        printed.pop("helix_finish_angle", None)
    return "; ".join(f"{label}{_printed_text(name, printed[name])}"
                     for name, label in HEADLINE.items() if name in printed)


def _record(part) -> dict:
    return {"part_id": part.part_id, "kind": part.kind, "manufacturer": part.manufacturer,
            "family": part.family, "part_number": part.part_number,
            "designation": part.designation, "values_si": part.values,
            "values_as_printed": part.printed, "attributes": part.attributes,
            "source": part.source, "source_locator": part.source_locator,
            "confidence": part.confidence, "note": part.note, "origin": part.origin}


def run_parts_list(args) -> int:
    """``cvtlab parts list [--kind K] [--catalogue FILE] [--json]``."""
    parts = _catalogue(args).parts(args.kind)
    if args.json:
        print(json.dumps([_record(p) for p in parts], indent=1))
        return 0
    table = new_table(title=f"parts catalogue ({len(parts)} parts; details and setup fields: "
                        "cvtlab parts show PART_ID)")
    table.add_column("id", no_wrap=True)
    table.add_column("kind", no_wrap=True)
    for name, ratio in (("maker", 1), ("designation", 1), ("values (as printed)", 2)):
        table.add_column(name, overflow="fold", ratio=ratio)
    table.add_column("conf.", no_wrap=True)
    table.add_column("source", overflow="fold", ratio=3)
    for part in parts:
        values = _headline(part)
        table.add_row(escape(part.part_id), part.kind, escape(part.manufacturer),
                      escape(" ".join(filter(None, (part.part_number, part.designation)))),
                      escape(values or "-"), part.confidence, escape(part.source))
    _console().print(table)
    return 0


def run_parts_show(args) -> int:
    """``cvtlab parts show PART_ID [--catalogue FILE] [--json]``."""
    from cvtlab.errors import SetupError

    part = _catalogue(args).get(args.part_id)
    try:
        setup, reason = part.setup_values(), ""
    except SetupError as exc:
        setup, reason = {}, exc.detail
    if args.json:
        print(json.dumps({**_record(part), "setup_values": setup,
                          "setup_values_missing_because": reason}, indent=1))
        return 0
    table = new_table(title=f"{part.part_id} ({part.kind})", show_header=False)
    table.add_column("what", style="bold")
    table.add_column("value", overflow="fold")
    for label, text in (("manufacturer", part.manufacturer), ("family", part.family),
                        ("part number", part.part_number), ("designation", part.designation)):
        if text:
            table.add_row(label, escape(text))
    for name, value in part.printed.items():
        table.add_row(name, escape(f"{_printed_text(name, value)}   "
                                   f"(= {_si_text(name, part.values[name], part.kind)})"))
    for name, text in part.attributes.items():
        table.add_row(name, escape(text))
    fields = {k: v for k, v in setup.items() if not k.startswith("part.")}
    table.add_row("sets in a setup", escape("\n".join(
        f"{k} = {json.dumps(v)}" for k, v in fields.items()) or f"nothing: {reason}"))
    if "part.caveat" in setup:
        table.add_row("caveat", escape(setup["part.caveat"]))
    for label, text in (("source", part.source), ("source locator", part.source_locator),
                        ("confidence", part.confidence), ("note", part.note),
                        ("read from", part.origin)):
        table.add_row(label, escape(text or "-"))
    _console().print(table)
    return 0


def _added(text: str) -> dict:
    """``"2 g at 38 mm, 10 deg"`` -> ``{"mass": "2 g", "distance": "38 mm", "angle": ...}``."""
    mass, _, place = (part.strip() for part in text.partition(" at "))
    item = {"mass": mass}
    if place:
        distance, _, angle = (part.strip() for part in place.partition(","))
        item["distance"] = distance
        if angle:
            item["angle"] = angle
    return item


def _what_if(setup, args):
    """The setup with ``--set`` and then ``--add`` applied."""
    import dataclasses

    from cvtlab.errors import SetupError
    from cvtlab.io.fields import read_field
    from cvtlab.io.overrides import override_setup
    from cvtlab.parts.primary import Primary
    from cvtlab.parts.spec import part_fields

    changed = override_setup(setup, args.overrides)
    if not args.add:
        return changed
    field = next(f for f in part_fields(Primary) if f.name == "flyweight_added")
    new = read_field(field, [_added(text) for text in args.add], "--add",
                     "primary.flyweight_added", None, {})
    try:
        primary = dataclasses.replace(changed.primary, flyweight_added=(
            changed.primary.flyweight_added or ()) + new)
    except SetupError as exc:
        raise SetupError(exc.detail, file="--add", key=exc.key, value=args.add) from None
    return changed.replace(primary=primary)


FLYWEIGHT_ROWS = (
    ("mass_g", "mass per arm", "g", 2), ("cg_distance_mm", "c.g. from the pivot", "mm", 3),
    ("cg_angle_deg", "c.g. angle from the arm line", "deg", 2),
    ("first_moment_g_mm", "first moment (m x c.g. distance)", "g*mm", 1),
    ("second_moment_about_pivot_kg_m2", "second moment about the pivot", "kg*m^2", 4),
    ("cg_radius_open_mm", "c.g. radius, sheave open", "mm", 3),
    ("cg_radius_full_mm", "c.g. radius, full travel", "mm", 3),
    ("force_at_1000_rpm_open_n", "force at 1000 rpm (x (rpm/1000)^2), open", "N", 3),
    ("force_at_1000_rpm_full_n", "force at 1000 rpm, full travel", "N", 3),
    ("engagement_speed_rpm", "engagement (shift curve)", "rpm", 0),
    ("held_shift_speed_rpm", "held shift (shift curve)", "rpm", 0),
)


def _flyweight_numbers(setup) -> dict:
    from cvtlab.api import shift_curve
    from cvtlab.parts.flyweight_changes import flyweight_summary

    summary = flyweight_summary(setup.primary)
    curve = shift_curve(setup).summary
    return {**summary, "engagement_speed_rpm": curve["engagement_speed_rpm"],
            "held_shift_speed_rpm": curve["held_shift_speed_rpm"]}


def _shown(value, unit: str, digits: int) -> str:
    if value is None:
        return "-"
    if unit == "kg*m^2":
        return f"{value:.{digits}g} {unit}"
    return f"{value:.{digits}f} {unit}"


def run_parts_flyweight(args) -> int:
    """``cvtlab parts flyweight SETUP [--add ...] [--set ...] [--json]``."""
    from cvtlab.cli.common import load

    setup = load(args.setup, (), args.catalogues)
    what_if = _what_if(setup, args) if (args.add or args.overrides) else None
    base = _flyweight_numbers(setup)
    other = _flyweight_numbers(what_if) if what_if is not None else None
    if args.json:
        print(json.dumps({"setup": base, "what_if": other,
                          "what_if_changes": {"set": args.overrides, "add": args.add}},
                         indent=1))
        return 0
    title = f"{setup.name or args.setup}: one flyweight arm ({base['flyweight_model']}, " \
            f"{base['flyweight_count']} arms)"
    table = new_table(title=title)
    for name in ("quantity", "setup") + (("what-if", "change") if other else ()):
        table.add_column(name, justify="left" if name == "quantity" else "right")
    for key, label, unit, digits in FLYWEIGHT_ROWS:
        row = [label, _shown(base[key], unit, digits)]
        if other:
            a, b = base[key], other[key]
            change = "-" if a is None or b is None else (
                f"{b - a:+.0f} rpm" if unit == "rpm" else
                f"{(b - a) / a * 100:+.2f} %" if a else f"{b - a:+.4g}")
            row += [_shown(b, unit, digits), change]
        table.add_row(*row)
    _console().print(table)
    if other:
        _console().print("what-if: " + "; ".join([*(f"--set {o}" for o in args.overrides),
                                                  *(f"--add {a}" for a in args.add)]))
    return 0
