"""The terminal's summary table: a result summary as grouped rows with labels and units.

``--json`` prints every key as it is; the terminal shows the groups of
:mod:`cvtlab.summary_text` only, and leaves out what was not reached.
"""

from __future__ import annotations

from cvtlab.cli.terminal import new_table
from cvtlab.summary_text import format_value


def print_summary(console, title: str, summary: dict, groups, bands=None) -> None:
    """Print ``summary`` as one table of labelled groups (rows with no value left out);
    with ``bands`` (:func:`cvtlab.prediction_bands`), a column of one standard error."""
    table = new_table(title=title, show_header=bands is not None, title_justify="left")
    table.add_column("what")
    table.add_column("value", justify="right")
    if bands is not None:
        table.add_column("+- 1 s.e. (calibration)", justify="right")
    for name, rows in groups:
        shown = [(key, label, format_value(key, summary.get(key))) for key, label in rows]
        shown = [(key, label, text) for key, label, text in shown if text is not None]
        if not shown:
            continue
        table.add_row(f"[bold]{name}[/]", "", *([""] if bands is not None else []))
        for key, label, text in shown:
            extra = []
            if bands is not None:
                band = bands.get(key)
                extra = [(format_value(key, band.standard_error) or "") if band is not None
                         else ""]
            table.add_row(f"  {label}", text, *extra)
    console.print(table)
    console.print("[dim](every value: --json)[/]")
