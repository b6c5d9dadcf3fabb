"""A tune sheet as one self-contained HTML page: styles inline, every plot an inline SVG
(matplotlib, text kept as text), no script, no link, nothing fetched from a network.

A print style sheet puts each figure on the page whole, so the page prints to the wall.
"""

from __future__ import annotations

import html
import io

STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;
 margin:1.5em auto;max-width:1100px;color:#1a1a1a;padding:0 1em}
h1{margin-bottom:0.1em}h2{border-bottom:2px solid #1f77b4;padding-bottom:2px;margin-top:1.4em}
h3{margin:0.8em 0 0.3em;font-size:1em;color:#444}
.subtitle{color:#555;margin:0}.generated{color:#777;font-size:0.85em;margin-top:0.2em}
table{border-collapse:collapse;margin:0.3em 0 0.8em;font-size:0.92em}
th,td{border:1px solid #ccc;padding:3px 9px;text-align:left;vertical-align:top}
th{background:#f0f4f8}td.value{font-family:ui-monospace,"DejaVu Sans Mono",monospace}
figure{margin:0.6em 0 1.2em}figure svg{max-width:100%;height:auto}
figcaption{color:#555;font-size:0.9em}p.note{color:#555;font-size:0.9em}
@media print{body{max-width:none;margin:0}figure{break-inside:avoid}h2{break-after:avoid}}
"""


def figure_svg(figure) -> str:
    """``figure`` (matplotlib) as SVG markup with text as text (no embedded fonts)."""
    import matplotlib

    buffer = io.StringIO()
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        figure.savefig(buffer, format="svg")
    text = buffer.getvalue()
    return text[text.index("<svg"):]


def _table(table) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in table.columns)
    body = []
    for row in table.rows:
        cells = []
        for index, cell in enumerate(row):
            kind = ' class="value"' if index in table.numeric else ""
            cells.append(f"<td{kind}>{html.escape(str(cell))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    note = f'<p class="note">{html.escape(table.note)}</p>' if table.note else ""
    return (f"<h3>{html.escape(table.title)}</h3>\n<table>\n<thead><tr>{head}</tr></thead>\n"
            f"<tbody>\n" + "\n".join(body) + f"\n</tbody>\n</table>{note}\n")


def render_html(sheet) -> str:
    """The HTML text of a :class:`~cvtlab.report.sheet.Sheet`."""
    parts = ["<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
             f"<title>{html.escape(sheet.title)}</title>\n<style>{STYLE}</style>\n</head>\n"
             f"<body>\n<h1>{html.escape(sheet.title)}</h1>\n"
             f"<p class=\"subtitle\">{html.escape(sheet.subtitle)}</p>\n"
             f"<p class=\"generated\">made {html.escape(sheet.generated)}</p>\n"]
    for section in sheet.sections:
        parts.append(f"<section>\n<h2>{html.escape(section.title)}</h2>\n")
        parts += [f"<p>{html.escape(text)}</p>\n" for text in section.paragraphs]
        parts += [_table(table) for table in section.tables]
        for figure in section.figures:
            parts.append(f"<figure aria-label=\"{html.escape(figure.title)}\">\n"
                         f"{figure_svg(figure.figure)}\n"
                         f"<figcaption>{html.escape(figure.caption)}</figcaption>\n</figure>\n")
        parts.append("</section>\n")
    parts.append("</body>\n</html>\n")
    return "".join(parts)


__all__ = ["figure_svg", "render_html"]
