"""The setup form: every field of every part, as text with its unit, and the edits a tuner
makes to it, read like ``--set`` overrides. No Dash here.

Each field is shown as the setup file writes it (``"134 g"``, ``4``, ``pivot_arm``; a list of
tables such as ``primary.ramp`` or ``engine.torque_curve`` as an inline TOML array). An edit
is read by :func:`cvtlab.io.overrides.override_setup`, the same reader as ``--set`` and the
file: each changed field alone first, so that an error is shown beside its own field, then
all of them together (the belt's geometry is checked on the whole). A field left empty is
left as it was.

>>> import cvtlab
>>> setup = cvtlab.example("baja-gx9-ch440")
>>> [f.text for f in form_fields(setup) if f.key == "primary.flyweight_mass"]
['134 g']
>>> new, errors, message = apply_form(setup, {"primary.flyweight_mass": "140 g"})
>>> round(new.primary.flyweight_mass * 1000, 6), errors
(140.0, {})
>>> apply_form(setup, {"primary.flyweight_mass": "140 lbf"})[1]["primary.flyweight_mass"]
"'140 lbf' has dimension [length] * [mass] / [time] ** 2; expected mass (e.g. 'g')"
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib

from cvtlab.errors import CvtError, SetupError
from cvtlab.parts import SECTIONS
from cvtlab.parts.spec import REQUIRED, part_fields, range_text
from cvtlab.units import example_unit

#: ``option`` named in errors and in the provenance of an edited field.
OPTION = "app"
#: Field kinds edited as an inline TOML array of tables.
TABLE_KINDS = ("table_list", "torque_curve", "helix_segments")


@dataclasses.dataclass(frozen=True)
class FormField:
    """One field of the form: its key, what it holds and its current text."""

    key: str
    kind: str
    hint: str
    text: str
    doc: str
    required: bool
    choices: tuple[str, ...] | None = None

    @property
    def multiline(self) -> bool:
        return self.kind in TABLE_KINDS


def _inline(value) -> str:
    """A TOML value written inline (strings quoted, tables on one line each)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_inline(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list | tuple):
        if value and all(isinstance(item, dict) for item in value):
            return "[\n" + "".join(f"  {_inline(item)},\n" for item in value) + "]"
        return "[" + ", ".join(_inline(item) for item in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} inline")


def _hint(meta: dict) -> str:
    kind = meta["kind"]
    if kind == "quantity":
        dimension = meta["dimension"]
        unit = meta.get("unit") or example_unit(dimension)
        shown = "a number" if dimension == "dimensionless" else f"{dimension.replace('_', ' ')}"
        if unit:
            shown += f", e.g. {unit}"
        limits = range_text(meta)
        return f"{shown} ({limits})" if limits else shown
    if kind == "integer":
        return "a whole number"
    if kind == "text":
        return "one of " + ", ".join(meta["choices"]) if meta.get("choices") else "text"
    if kind == "flag":
        return "true or false"
    return "a TOML array of tables, one { ... } per line"


def field_text(document_value, kind: str) -> str:
    """A value of :func:`cvtlab.io.toml_writer.setup_document` as the form shows it."""
    if isinstance(document_value, dict) and "value" in document_value:
        document_value = document_value["value"]
    if document_value is None:
        return ""
    if kind in TABLE_KINDS or isinstance(document_value, list):
        return _inline(list(document_value))
    if isinstance(document_value, bool):
        return "true" if document_value else "false"
    if isinstance(document_value, float):
        return f"{document_value:.15g}"
    return str(document_value)


def form_fields(setup) -> list[FormField]:
    """Every field of every part of ``setup``, in file order (the torque curve file is not
    a field of the form: the curve itself is)."""
    from cvtlab.io.toml_writer import setup_document

    document = setup_document(setup)
    fields = []
    for section, cls in SECTIONS.items():
        table = document.get(section, {})
        for field in part_fields(cls):
            if field.name == "torque_curve_file":
                continue
            meta = field.metadata
            fields.append(FormField(
                key=f"{section}.{field.name}", kind=meta["kind"], hint=_hint(meta),
                text=field_text(table.get(field.name), meta["kind"]), doc=meta["doc"],
                required=field.default is REQUIRED, choices=meta.get("choices")))
    return fields


def _value(key: str, kind: str, text: str):
    """The typed value of a field's text (TOML where it reads as TOML, else the text)."""
    text = text.strip()
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError as exc:
        if kind in TABLE_KINDS:
            raise SetupError(f"not a TOML array of tables ({exc})", file=OPTION, key=key) \
                from None
        return text
    if kind == "quantity" and isinstance(value, int | float) and not isinstance(value, bool):
        return value  # a bare number: accepted only for a dimensionless field, by the reader
    if kind == "text" and not isinstance(value, str):
        return text
    return value


def _message(exc: CvtError) -> str:
    detail = getattr(exc, "detail", None) or str(exc)
    value = getattr(exc, "value", None)
    if value is None or repr(value) in detail or str(value) in detail:
        return detail
    return f"{detail}; got {value!r}"


def changed_fields(setup, submitted: dict) -> dict:
    """The submitted texts that differ from the setup's own (empty texts left out)."""
    current = {f.key: f for f in form_fields(setup)}
    return {key: text for key, text in submitted.items()
            if key in current and text is not None and str(text).strip()
            and _normal(str(text)) != _normal(current[key].text)}


def _normal(text: str) -> str:
    return " ".join(text.split())


def apply_form(setup, submitted: dict):
    """Apply the changed fields of a submitted form to ``setup``.

    Parameters
    ----------
    setup : Setup
    submitted : dict
        Field key -> text, as typed.

    Returns
    -------
    (Setup or None, dict, str)
        The new setup (None when any field is wrong), errors by field key, and a message.
    """
    from cvtlab.io.overrides import override_setup

    changes = changed_fields(setup, submitted)
    if not changes:
        return setup, {}, "no field changed"
    kinds = {f.key: f.kind for f in form_fields(setup)}
    errors, items = {}, []
    for key, text in changes.items():
        try:
            item = (key, _value(key, kinds[key], str(text)))
            override_setup(setup, [item], option=OPTION)
            items.append(item)
        except CvtError as exc:
            errors[key] = _message(exc)
    if errors:
        return None, errors, f"{len(errors)} field(s) not accepted; nothing was changed"
    try:
        new = override_setup(setup, items, option=OPTION)
    except CvtError as exc:
        key = getattr(exc, "key", None)
        if key in changes:
            return None, {key: _message(exc)}, "not accepted; nothing was changed"
        return None, {}, f"not accepted together: {exc}; nothing was changed"
    names = ", ".join(sorted(changes))
    return new, {}, f"changed {len(changes)} field(s): {names}"


def is_number(text: str) -> bool:
    """Whether ``text`` reads as a finite number."""
    try:
        return math.isfinite(float(text))
    except (TypeError, ValueError):
        return False


__all__ = ["FormField", "OPTION", "TABLE_KINDS", "apply_form", "changed_fields", "field_text",
           "form_fields", "is_number"]
