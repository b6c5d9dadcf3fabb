"""The tune sheet: one self-contained page a team pins on the wall or sends to a sponsor.

:func:`build_sheet` gathers the tune as tuners write it, the predictions (shift curve and a
full-throttle launch), logged runs laid over the launch, the calibration record and the
changes from a previous tune; :func:`write_sheet` writes it as HTML (inline SVG plots, no
network) or PDF (matplotlib's PdfPages), atomically. ``cvtlab report`` is the command.
Needs matplotlib (the ``plot`` extra).

>>> import cvtlab, tempfile, pathlib
>>> from cvtlab.report import build_sheet, write_sheet
>>> sheet = build_sheet(cvtlab.example("baja-gx9-ch440"))
>>> [section.title for section in sheet.sections][:3]
['The tune', 'Predicted', 'Shift curve and launch']
>>> with tempfile.TemporaryDirectory() as folder:
...     path = write_sheet(sheet, pathlib.Path(folder) / "sheet.html")
...     "<svg" in path.read_text(encoding="utf-8")
True
"""

from __future__ import annotations

from pathlib import Path

from cvtlab.report.sheet import Sheet, build_sheet

SUFFIXES = (".html", ".pdf")


def sheet_html(sheet: Sheet) -> str:
    """The sheet as self-contained HTML text."""
    from cvtlab.report.html import render_html

    return render_html(sheet)


def write_sheet(sheet: Sheet, path) -> Path:
    """Write ``sheet`` to ``path`` (``.html`` or ``.pdf``) atomically; return the path.

    Raises
    ------
    OutputError
        Another suffix, or the file cannot be written (nothing is left behind).
    """
    from cvtlab.atomic import atomic_path, check_output, write_text

    target = check_output(path, SUFFIXES)
    if target.suffix.lower() == ".html":
        return write_text(target, sheet_html(sheet))
    from cvtlab.report.pdf import write_pdf

    with atomic_path(target) as temporary:
        write_pdf(sheet, temporary)
    return target


__all__ = ["SUFFIXES", "Sheet", "build_sheet", "sheet_html", "write_sheet"]
