"""The terminal: one rich console for every command, created on first use (a command that
prints JSON never imports rich)."""

from __future__ import annotations


class _Console:
    """Forwards to a :class:`rich.console.Console` made when first needed."""

    def __init__(self, **options):
        self._options = options
        self._console = None

    def __getattr__(self, name):
        if self._console is None:
            from rich.console import Console

            self._console = Console(**self._options)
        return getattr(self._console, name)


console = _Console(highlight=False, soft_wrap=True)


def escape(text: str) -> str:
    """Rich markup escaped (``[`` shown as text)."""
    from rich.markup import escape as rich_escape

    return rich_escape(text)


def new_table(*args, **kwargs):
    """A :class:`rich.table.Table`."""
    from rich.table import Table

    return Table(*args, **kwargs)
