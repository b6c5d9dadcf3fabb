"""Saving figures: PNG, or a self-contained HTML page (PNG embedded + summary table).

Both are written atomically. Shared by every plot in :mod:`cvtlab.plotting`.
"""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path

from cvtlab.atomic import atomic_path, write_text
from cvtlab.errors import OutputError

EXTENSIONS = (".png", ".html")


def check_path(path) -> str | None:
    """The lower-case suffix of ``path`` (None for no path); OutputError if unsupported."""
    if path is None:
        return None
    suffix = Path(path).suffix.lower()
    if suffix not in EXTENSIONS:
        raise OutputError(f"{path}: cannot write a plot as {suffix or 'no extension'!r}; "
                          f"expected one of {', '.join(EXTENSIONS)}")
    return suffix


def new_figure(rows: int = 1, columns: int = 1, size=(8, 5)):
    """A bare matplotlib Figure (no pyplot: renders with Agg, no display needed)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(rows, columns)
    return fig, axes


def _format(value) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def html_page(title: str, png: bytes, summary: dict) -> str:
    rows = "\n".join(
        f"<tr><th>{html.escape(str(key))}</th><td>{html.escape(_format(value))}</td></tr>"
        for key, value in summary.items())
    data = base64.b64encode(png).decode("ascii")
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{html.escape(title)}</title>\n"
        "<style>body{font-family:sans-serif;margin:2em}"
        "table{border-collapse:collapse}th,td{border:1px solid #ccc;padding:2px 8px;"
        "text-align:left}td{font-family:monospace}img{max-width:100%}</style>\n</head>\n"
        f"<body>\n<h1>{html.escape(title)}</h1>\n"
        f"<img alt=\"{html.escape(title)}\" src=\"data:image/png;base64,{data}\">\n"
        f"<h2>Summary</h2>\n<table>\n{rows}\n</table>\n</body>\n</html>\n")


def save_figure(fig, path, *, title: str = "", summary: dict | None = None) -> None:
    """Write ``fig`` to ``path`` (.png or .html), atomically."""
    suffix = check_path(path)
    if suffix == ".png":
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=120)
    elif suffix == ".html":
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=120)
        write_text(path, html_page(title, buffer.getvalue(), summary or {}))
