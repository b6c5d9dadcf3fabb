"""mkdocs hook: the generated parts of the site, made from the code at build time.

A page holds a marker ``<!-- cvtlab:NAME -->`` on a line of its own; this hook replaces it
with the Markdown that ``scripts/docs_tables.py`` (``TABLES[NAME]``) computes, or, for
``setup-reference``, with :func:`cvtlab.io.reference.setup_reference_markdown`. An unknown
name stops the build. Each block is computed once per build (the tables module is loaded
afresh too, so ``mkdocs serve`` shows the code as it is now).
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

from mkdocs.exceptions import PluginError

ROOT = Path(__file__).resolve().parents[2]
MARKER = re.compile(r"^<!-- cvtlab:([a-z0-9-]+) -->$", re.MULTILINE)
_cache: dict[str, str] = {}


def _tables() -> dict:
    spec = importlib.util.spec_from_file_location("docs_tables",
                                                  ROOT / "scripts" / "docs_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.TABLES


def generated(name: str, where: str = "") -> str:
    """The Markdown of the generated block ``name``."""
    if name not in _cache:
        if name == "setup-reference":
            from cvtlab.io.reference import setup_reference_markdown

            _cache[name] = setup_reference_markdown()
        else:
            tables = _cache.get("__tables__") or _tables()
            _cache["__tables__"] = tables
            if name not in tables:
                raise PluginError(f"{where}: unknown generated block {name!r}; known: "
                                  f"setup-reference, {', '.join(tables)}")
            _cache[name] = tables[name]()
    return _cache[name]


def on_pre_build(config):
    """Every build computes afresh (``mkdocs serve`` rebuilds in one process)."""
    _cache.clear()


def on_page_markdown(markdown, page, config, files):
    return MARKER.sub(lambda m: generated(m.group(1), page.file.src_path), markdown)
