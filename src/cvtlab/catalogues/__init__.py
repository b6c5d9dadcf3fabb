"""Bundled parts catalogues: CSV tables of makers' published figures (``SOURCES.md``).

Every row carries its own ``source``, ``source_locator``, ``confidence`` and ``note``;
``SOURCES.md`` beside these files says where each table comes from and how to read it
(units in the column names, values as printed, no derived quantities). Read them through
:func:`cvtlab.parts.catalogue.catalogue`, which converts the values to SI floats.

>>> from cvtlab.catalogues import bundled_files
>>> sorted(path.name for path in bundled_files())  # doctest: +NORMALIZE_WHITESPACE
['belts.csv', 'flyweights.csv', 'helices.csv', 'primary_springs.csv',
 'secondary_springs.csv']
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def folder() -> Path:
    """The folder holding the bundled catalogue files."""
    return Path(str(resources.files(__package__)))


def bundled_files() -> list[Path]:
    """The bundled catalogue CSV files, sorted by name."""
    return sorted(folder().glob("*.csv"))


def sources_text() -> str:
    """The text of the bundled ``SOURCES.md`` (how the tables were compiled)."""
    return (folder() / "SOURCES.md").read_text(encoding="utf-8")
