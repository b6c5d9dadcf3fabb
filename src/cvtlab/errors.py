"""The one error hierarchy of cvtlab.

Every error a user can cause inherits from :class:`CvtError` *and* from the
builtin that fits it (pint's pattern), so ``except ValueError`` keeps working
for callers who do not know cvtlab. Messages name the file, the key path, the
value given and what was expected.
"""

from __future__ import annotations


class CvtError(Exception):
    """Base class of every error raised on purpose by cvtlab."""


class SetupError(CvtError, ValueError):
    """A setup file or override is wrong: names where, what and what was expected.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    file : str, optional
        The setup file (or ``"--set"`` for a command-line override).
    key : str, optional
        Dotted key path, e.g. ``"primary.spring_rate"``.
    value : object, optional
        The value as the user gave it.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 value: object = None):
        self.file = file
        self.key = key
        self.value = value
        self.detail = message
        where = []
        if file:
            where.append(str(file))
        if key:
            where.append(key)
        prefix = ": ".join(where)
        shown = f" (got {value!r})" if value is not None else ""
        super().__init__(f"{prefix}: {message}{shown}" if prefix else f"{message}{shown}")


class UnitError(SetupError):
    """A quantity has the wrong dimension, no unit, or cannot be parsed."""


class GeometryError(CvtError, ValueError):
    """The belt cannot close for the given radii and centre distance."""


class SolverError(CvtError, RuntimeError):
    """A solver failed: says when (time or point) and why."""


class OutputError(CvtError, OSError):
    """An output file could not be written."""


class CvtWarning(UserWarning):
    """A result that is real but surprising (a target not reached, an engagement below
    idle): Python callers get a warning, the command line prints it as a ``warning:`` line."""


def warn(message: str) -> None:
    """Emit a :class:`CvtWarning` (pointing at the caller's caller)."""
    import warnings

    warnings.warn(message, CvtWarning, stacklevel=3)
