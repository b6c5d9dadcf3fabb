"""Small Dash building blocks shared by the pages: messages, tables, metric cards, the page
style. Dash is imported inside each function (the ``app`` extra)."""

from __future__ import annotations

import dataclasses

from cvtlab.summary_text import format_value

#: The page style, inline in the page head (no asset files, nothing from a network).
STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;margin:0;
 color:#1a1a1a;background:#fafbfc}
header{background:#1f4e79;color:white;padding:8px 18px;display:flex;align-items:center;gap:18px}
header .brand{font-weight:bold;font-size:1.15em;margin-right:10px}
header a{color:#dbe9f6;text-decoration:none;padding:4px 8px;border-radius:4px}
header a:hover{background:#2d6aa3;color:white}
header .setup-label{margin-left:auto;font-size:0.9em;color:#dbe9f6}
main{padding:12px 22px;max-width:1400px}
h2{margin:10px 0 6px}h3{margin:14px 0 4px;font-size:1.02em}
.row{display:flex;gap:14px;align-items:center;flex-wrap:wrap;margin:6px 0}
.message{padding:6px 10px;border-radius:4px;margin:6px 0;white-space:pre-wrap}
.message.error{background:#fdecea;color:#8a1c13;border:1px solid #f5c2bd}
.message.info{background:#e8f3fc;color:#174a73;border:1px solid #bcdcf5}
.message.ok{background:#eaf7ee;color:#1d5e2f;border:1px solid #bfe5c9}
.field-error{color:#b3261e;font-size:0.85em}
table.data{border-collapse:collapse;font-size:0.9em;margin:4px 0 10px;background:white}
table.data th,table.data td{border:1px solid #d6dde4;padding:3px 8px;text-align:left}
table.data th{background:#eef3f8}
table.form td{padding:2px 6px;vertical-align:top;border-bottom:1px solid #eef1f4}
table.form td.key{font-family:ui-monospace,"DejaVu Sans Mono",monospace;font-size:0.88em}
table.form td.hint{color:#666;font-size:0.82em}
table.form input{width:260px}table.form textarea{width:560px;font-family:monospace}
.cards{display:flex;gap:10px;flex-wrap:wrap;margin:8px 0}
.card{background:white;border:1px solid #d6dde4;border-radius:6px;padding:6px 12px;min-width:130px}
.card .label{font-size:0.78em;color:#555}.card .value{font-size:1.25em;font-weight:bold}
.slider-row{display:grid;grid-template-columns:250px 1fr 110px;gap:10px;align-items:center;
 margin:2px 0}
.slider-row .value{font-family:ui-monospace,monospace}
details{margin:4px 0 8px}summary{cursor:pointer;font-weight:bold}
button{padding:4px 12px;cursor:pointer}
.upload{border:1px dashed #8aa4bd;border-radius:6px;padding:8px 14px;background:white;
 cursor:pointer}
progress{width:260px}
"""


def require(*values) -> None:
    """Stop a callback (no update) unless one of its triggers has a value: a button callback
    must not run when its button is merely put into the page."""
    from dash.exceptions import PreventUpdate

    if not any(values):
        raise PreventUpdate


def message(text: str | None, kind: str = "info"):
    """A message box (``kind``: ``error``, ``info`` or ``ok``), or nothing for no text."""
    from dash import html

    if not text:
        return None
    return html.Div(text, className=f"message {kind}")


def table(columns, rows, *, id=None):
    """An HTML table of text cells."""
    from dash import html

    head = html.Thead(html.Tr([html.Th(c) for c in columns]))
    body = html.Tbody([html.Tr([html.Td("" if cell is None else str(cell)) for cell in row])
                       for row in rows])
    options = {"id": id} if id else {}
    return html.Table([head, body], className="data", **options)


@dataclasses.dataclass(frozen=True)
class Card:
    """A headline number: its label, summary key and value."""

    label: str
    key: str
    value: object


def cards(items, *, id_prefix: str = "metric"):
    """A row of metric cards; each value formatted in its key's unit."""
    from dash import html

    shown = []
    for item in items:
        text = format_value(item.key, item.value) or "—"
        shown.append(html.Div([html.Div(item.label, className="label"),
                               html.Div(text, className="value",
                                        id=f"{id_prefix}-{item.key}")], className="card"))
    return html.Div(shown, className="cards")


def summary_rows(summary: dict, groups) -> list[tuple[str, str]]:
    """``(label, text)`` rows of a result summary in the CLI's groups (values that are not
    there are left out), e.g. :data:`cvtlab.summary_text.SIMULATION_GROUPS`."""
    rows = []
    for name, items in groups:
        shown = [(label, format_value(key, summary.get(key))) for key, label in items]
        shown = [(f"{name}: {label}", text) for label, text in shown if text is not None]
        rows += shown
    return rows


__all__ = ["Card", "STYLE", "cards", "message", "require", "summary_rows", "table"]
