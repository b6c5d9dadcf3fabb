"""The setup-file reference (every key, its dimension, meaning, default) as Markdown.

The docs site's setup-file page (``docs/setup-file.md``) is this text, generated at every
build by the docs hook, so it cannot go stale.
"""

from __future__ import annotations

from cvtlab.parts import SECTIONS
from cvtlab.parts.spec import REQUIRED, part_fields
from cvtlab.units import example_unit, format_quantity

BEGIN, END = "<!-- setup-reference:begin -->", "<!-- setup-reference:end -->"


def _default_text(field) -> str:
    meta = field.metadata
    if field.default is REQUIRED:
        return "required"
    if field.default is None:
        return "optional"
    if meta["kind"] == "quantity":
        dimension = meta["dimension"]
        if dimension == "dimensionless":
            return f"{field.default:g}"
        unit = meta.get("unit") or example_unit(dimension)
        return f'"{format_quantity(field.default, dimension, unit, digits=4)}"'
    if meta["kind"] == "flag":
        return "false"
    if meta["kind"] == "text":
        return f'"{field.default}"' if field.default else '""'
    return str(field.default)


def _type_text(field) -> str:
    meta = field.metadata
    kind = meta["kind"]
    if kind == "quantity":
        dimension = meta["dimension"]
        if dimension == "dimensionless":
            return "number"
        return f"{dimension.replace('_', ' ')} (e.g. `{example_unit(dimension)}`)"
    if kind == "text" and meta.get("choices"):
        return "one of " + ", ".join(f"`{c}`" for c in meta["choices"])
    return {"integer": "whole number", "text": "text", "flag": "true/false",
            "torque_curve": "list of tables", "helix_segments": "list of tables",
            "table_list": "list of tables"}.get(kind, kind)


def setup_reference_markdown() -> str:
    """Markdown tables, one per section, of every setup-file key."""
    lines = [BEGIN, ""]
    for section, cls in SECTIONS.items():
        lines += [f"**[{section}]** — {cls.__doc__.strip().splitlines()[0]}", "",
                  "| key | type / unit | default | meaning |", "|---|---|---|---|"]
        for field in part_fields(cls):
            doc = field.metadata["doc"].replace("|", "\\|")
            lines.append(f"| `{field.name}` | {_type_text(field)} | {_default_text(field)} | "
                         f"{doc} |")
        lines.append("")
    lines.append(END)
    return "\n".join(lines)
