"""Progress of long tuning work (tune, sweep, sensitivity): a rich bar, a callback, or nothing.

``progress`` of :func:`cvtlab.tune`, :func:`cvtlab.sweep` and :func:`cvtlab.sensitivity` is

* ``False`` (nothing shown) or ``True`` (a transient rich bar on stderr, the CLI's);
* a callable ``progress(done, total, description)``: called once at the start with
  ``done = 0`` and then on every advance, ``done`` increasing to ``total`` (fixed for the
  run). It runs on the thread doing the work, between two pieces of it, so it is also the
  way to stop that work: whatever it raises stops the run and propagates out of the call
  (the web app's Cancel raises there: :class:`cvtlab.app.jobs.Cancelled`).

>>> with Progress(False, 3, "nothing shown") as bar:
...     bar.advance(3)
>>> seen = []
>>> with Progress(lambda *a: seen.append(a), 2, "counted") as bar:
...     bar.advance()
...     bar.advance()
>>> seen
[(0, 2, 'counted'), (1, 2, 'counted'), (2, 2, 'counted')]
"""

from __future__ import annotations

from cvtlab.errors import SetupError


class Progress:
    """A transient rich progress bar when ``enabled`` is true, calls of ``enabled`` when it
    is a callable (module docstring), else nothing (rich imported only for the bar)."""

    def __init__(self, enabled, total: float, description: str):
        if not (callable(enabled) or isinstance(enabled, bool | int) or enabled is None):
            raise SetupError("expected True, False or a callable progress(done, total, "
                             "description)", key="progress", value=enabled)
        self.bar = None
        self.task = None
        self.callback = enabled if callable(enabled) else None
        self.enabled = bool(enabled) and self.callback is None
        self.total, self.description = total, description
        self.done = 0

    def __enter__(self):
        if self.callback is not None:
            self.callback(0, self.total, self.description)
        elif self.enabled:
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
        """Move on by ``amount`` (and change the text); a callback's exception propagates.
        Never past ``total``; an advance of nothing calls nobody."""
        amount = min(amount, self.total - self.done)
        if amount <= 0:
            return
        self.done += amount
        if self.callback is not None:
            self.callback(self.done, self.total, description or self.description)
        elif self.bar is not None:
            self.bar.update(self.task, advance=amount,
                            description=description or self.description)

    def finish(self) -> None:
        """Advance to ``total`` (work that turned out shorter than counted)."""
        self.advance(self.total - self.done)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()
        return False
