"""A tune sheet as a PDF, from the same :class:`~cvtlab.report.sheet.Sheet` as the HTML page.

matplotlib's ``PdfPages`` writes it (no browser, no other dependency): the text sections are
laid out on US-letter pages (tables with wrapped cells, a new page when one is full) and
each figure gets a page of its own at its own size.
"""

from __future__ import annotations

import textwrap

PAGE = (8.5, 11.0)  # inches, portrait letter
MARGIN = 0.6
LINE = 0.17  # inches per line of 8.5 pt text
CHAR = 0.062  # inches per average character of 8.5 pt DejaVu Sans


class _Pages:
    """Text laid out top to bottom over as many pages as it needs."""

    def __init__(self, pdf, sheet):
        self.pdf, self.sheet = pdf, sheet
        self.figure, self.y = None, 0.0

    def new_page(self, header: bool = True):
        """Start a page; ``header``: the sheet's title in small type at its top."""
        from matplotlib.figure import Figure

        self.flush()
        self.figure = Figure(figsize=PAGE)
        self.y = MARGIN
        if header:
            self.text(self.sheet.title, size=7, colour="0.45")
            self.y += 0.05

    def flush(self):
        if self.figure is not None:
            self.pdf.savefig(self.figure)
            self.figure = None

    def room(self, height: float):
        if self.figure is None or self.y + height > PAGE[1] - MARGIN:
            self.new_page()

    def text(self, text: str, *, x: float = MARGIN, size: float = 8.5, weight="normal",
             colour="black"):
        self.figure.text(x / PAGE[0], 1.0 - self.y / PAGE[1], text, fontsize=size,
                         fontweight=weight, color=colour, va="top", ha="left")
        self.y += LINE * size / 8.5

    def paragraph(self, text: str, size: float = 8.5):
        width = int((PAGE[0] - 2 * MARGIN) / CHAR)
        for line in textwrap.wrap(text, width) or [""]:
            self.room(LINE)
            self.text(line, size=size)
        self.y += 0.05

    def heading(self, text: str, size: float = 12):
        self.room(4 * LINE)
        self.y += 0.1
        self.text(text, size=size, weight="bold", colour="#1f4e79")
        self.y += 0.06

    def table(self, table):
        widths = _column_widths(table)
        self.room(3 * LINE)
        self.text(table.title, size=9, weight="bold", colour="0.3")
        self._row(table.columns, widths, weight="bold")
        for row in table.rows:
            self._row(row, widths)
        if table.note:
            self.paragraph(table.note, size=7.5)
        self.y += 0.1

    def _row(self, cells, widths, weight="normal"):
        wrapped = [textwrap.wrap(str(cell), max(4, int(width / CHAR))) or [""]
                   for cell, width in zip(cells, widths, strict=False)]
        height = max(len(lines) for lines in wrapped)
        self.room(height * LINE)
        top = self.y
        x = MARGIN
        for lines, width in zip(wrapped, widths, strict=False):
            self.y = top
            for line in lines:
                self.text(line, x=x, weight=weight)
            x += width
        self.y = top + height * LINE + 0.03


def _column_widths(table) -> list[float]:
    """Column widths (inches) sharing the text width by each column's longest cell."""
    usable = PAGE[0] - 2 * MARGIN
    longest = [max([len(str(c))] + [len(str(row[k])) for row in table.rows if k < len(row)])
               for k, c in enumerate(table.columns)]
    wanted = [max(6, n) * CHAR + 0.15 for n in longest]
    if sum(wanted) <= usable:
        return wanted
    fair = usable / len(wanted)
    small = [w for w in wanted if w <= fair]
    share = (usable - sum(small)) / max(1, len(wanted) - len(small))
    return [w if w <= fair else share for w in wanted]


def write_pdf(sheet, path) -> None:
    """Write ``sheet`` as a PDF to ``path`` (a temporary file the caller renames)."""
    from matplotlib.backends.backend_pdf import PdfPages

    with PdfPages(path, metadata={"Title": sheet.title, "Creator": "cvtlab report"}) as pdf:
        pages = _Pages(pdf, sheet)
        pages.new_page(header=False)
        pages.text(sheet.title, size=16, weight="bold")
        pages.y += 0.08
        if sheet.subtitle:
            pages.paragraph(sheet.subtitle, size=9)
        pages.paragraph(f"made {sheet.generated}", size=7.5)
        for section in sheet.sections:
            if section.figures and not section.tables and not section.paragraphs:
                continue
            pages.heading(section.title)
            for text in section.paragraphs:
                pages.paragraph(text)
            for table in section.tables:
                pages.table(table)
        pages.flush()
        for section in sheet.sections:
            for figure in section.figures:
                pdf.savefig(figure.figure)


__all__ = ["write_pdf"]
