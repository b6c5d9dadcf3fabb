"""Output files and folders: checked before the work, written atomically, never half-written.

* :func:`check_output` says, before a long computation, whether a path can be written
  (its folder exists and is writable, it is not a folder itself, its suffix is one the
  writer knows); a problem is an :class:`~cvtlab.errors.OutputError` naming the option and
  the path.
* :func:`atomic_path` / :func:`write_text` write to a temporary file beside the target and
  rename it into place, so a crash, a full disk, Ctrl-C or SIGTERM (the CLI turns it into an
  exit) leaves the old file or none, never a partial one. The new file gets the mode the
  old one had, or the usual ``0o666 & ~umask`` for a new file; a symlink is written through
  (its target is replaced, the link kept).
* :func:`atomic_folder` builds a whole set of outputs in a temporary folder and moves them
  into place only once all of them are written (``cvtlab demo``).
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from cvtlab.errors import OutputError


def _where(path: Path, option: str | None) -> str:
    return f"{option} {path}" if option else str(path)


def _os_error(exc: OSError, path: Path, option: str | None = None) -> OutputError:
    """A user-facing error for a failed write of ``path``."""
    where = _where(path, option)
    if exc.errno == errno.ENOSPC:
        reason = "the disk is full"
    elif exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        reason = "no permission to write there"
    elif exc.errno == errno.EISDIR:
        reason = "it is a folder, not a file"
    else:
        reason = exc.strerror or str(exc)
    return OutputError(f"{where}: cannot write ({reason}); nothing was written")


def check_output(path, suffixes: tuple[str, ...] | None = None, option: str | None = None,
                 *, folder: bool = False) -> Path | None:
    """Check that ``path`` can be written as an output file (or, ``folder=True``, an output
    folder), before any long work. Returns the path (None for None).

    Raises
    ------
    OutputError
        Wrong suffix, missing or unwritable parent folder, a folder where a file is
        expected or a file where a folder is expected.
    """
    if path is None:
        return None
    target = Path(path)
    where = _where(target, option)
    if folder:
        if target.exists() and not target.is_dir():
            raise OutputError(f"{where}: is a file; expected a folder to write into")
        parent = target if target.is_dir() else target.parent
    else:
        if target.is_dir():
            raise OutputError(f"{where}: is a folder; expected a file name")
        if suffixes and target.suffix.lower() not in suffixes:
            raise OutputError(f"{where}: expected a file ending in {' or '.join(suffixes)}")
        parent = target.parent
    parent = parent if str(parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{where}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{where}: no permission to write in folder {parent}")
    if not folder and target.exists() and not os.access(target, os.W_OK):
        raise OutputError(f"{where}: the file exists and is read-only")
    return target


def _new_file_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success.

    Use for writers that want a file name (matplotlib's ``savefig``). Any failure removes
    the temporary file and leaves ``path`` as it was.
    """
    target = Path(path)
    if target.is_symlink():
        target = Path(os.path.realpath(target))  # write through the link, keep the link
    if target.is_dir():
        raise OutputError(f"{target}: is a folder; expected a file name")
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"{target}: folder {folder} does not exist")
    mode = stat.S_IMODE(target.stat().st_mode) if target.exists() else _new_file_mode()
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.",
                                        suffix=target.suffix or ".tmp", dir=folder)
    except OSError as exc:
        raise _os_error(exc, target) from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except OSError as exc:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        if isinstance(exc, OutputError):
            raise
        raise _os_error(exc, target) from None
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def copy_file(source: str | os.PathLike, path: str | os.PathLike) -> Path:
    """Copy ``source`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        shutil.copyfile(source, tmp)
    return Path(path)


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike, option: str | None = None) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``; on success move its files into ``path``.

    The folder ``path`` is created if needed; files already there with other names are
    kept. On any failure the temporary folder is removed and ``path`` is not touched.
    """
    target = Path(path)
    check_output(target, option=option, folder=True)
    parent = target.parent if str(target.parent) else Path(".")
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=parent))
    except OSError as exc:
        raise _os_error(exc, target) from None
    try:
        try:
            yield staging
        except OutputError as exc:  # name the file the user asked for, not the staging one
            raise OutputError(str(exc).replace(str(staging), str(target))) from None
        mode = _new_file_mode()
        try:
            target.mkdir(exist_ok=True)
            for item in sorted(staging.iterdir()):
                os.chmod(item, mode)
                os.replace(item, target / item.name)
        except OSError as exc:
            raise _os_error(exc, target) from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
