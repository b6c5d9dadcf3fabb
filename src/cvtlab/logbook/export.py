"""Write an entry out as files: ``setup.toml``, each run under its name, ``entry.json``.

Every file is written atomically (a temporary file renamed into place), and ``entry.json``
last, so a folder with an ``entry.json`` holds the complete entry. Each run's bytes are
checked against the sha256 stored with them before anything is written.
"""

from __future__ import annotations

import json
from pathlib import Path

from cvtlab.atomic import atomic_path, write_text
from cvtlab.errors import OutputError
from cvtlab.logbook.errors import LogbookError
from cvtlab.logbook.hashing import sha256_hex


def check_folder(folder) -> Path:
    """The export folder, created if missing; refuses a path that is a file."""
    target = Path(folder)
    if target.exists() and not target.is_dir():
        raise OutputError(f"{target}: exists and is a file; give a folder to export into")
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{target}: cannot create the folder ({exc.strerror})") from None
    return target


def write_entry(entry, contents: dict[int, bytes], folder, location: str) -> list[Path]:
    """Write ``entry`` (a :class:`~cvtlab.logbook.records.Entry`) into ``folder``.

    Parameters
    ----------
    entry : Entry
    contents : dict of int to bytes
        Each run's stored bytes by run ID.
    folder : str or pathlib.Path
    location : str
        The logbook, for messages.

    Returns
    -------
    list of pathlib.Path
        The files written, ``entry.json`` last.

    Raises
    ------
    LogbookError
        A run's bytes no longer match their checksum (nothing is written).
    OutputError
        ``folder`` is a file or cannot be created.
    """
    for run in entry.runs:
        if sha256_hex(contents[run.id]) != run.sha256:
            raise LogbookError(f"{location}: run {run.id} ({run.name}) of entry {entry.id} does "
                               f"not match its stored sha256; the logbook is damaged")
    target = check_folder(folder)
    written = [write_text(target / "setup.toml", entry.setup.toml)]
    for run in entry.runs:
        with atomic_path(target / run.name) as temporary:
            temporary.write_bytes(contents[run.id])
        written.append(target / run.name)
    record = entry.to_dict()
    record["setup"]["file"] = "setup.toml"
    for run in record["runs"]:
        run["file"] = run["name"]
    record["logbook"] = location
    written.append(write_text(target / "entry.json", json.dumps(record, indent=2) + "\n"))
    return written


__all__ = ["check_folder", "write_entry"]
