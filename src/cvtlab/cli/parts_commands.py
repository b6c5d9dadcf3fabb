"""``cvtlab parts list`` and ``cvtlab parts show``: the parts catalogue with its sources.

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
