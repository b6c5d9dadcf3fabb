"""A rich progress bar for long tuning work (tune, sweep, sensitivity), or nothing.

>>> with Progress(False, 3, "nothing shown") as bar:
...     bar.advance(3)
"""

from __future__ import annotations


class Progress:
    """A transient rich progress bar when ``enabled`` (rich imported only then)."""

    def __init__(self, enabled: bool, total: float, description: str):
        self.bar = None
        self.task = None
        self.enabled, self.total, self.description = enabled, total, description

    def __enter__(self):
        if self.enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                TextColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as RichProgress

            self.bar = RichProgress(TextColumn("{task.description}"), BarColumn(),
                                    MofNCompleteColumn(), TimeRemainingColumn(),
                                    transient=True, console=Console(stderr=True))
            self.bar.start()
            self.task = self.bar.add_task(self.description, total=self.total)
        return self

    def advance(self, amount: float = 1, description: str | None = None) -> None:
        """Move the bar on (and change its text)."""
        if self.bar is not None:
            self.bar.update(self.task, advance=amount,
                            description=description or self.description)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()
        return False
