"""What the web app keeps, and how it reads what a browser sends. No Dash here.

* **The setup** lives in the browser as its canonical TOML text
  (:func:`cvtlab.io.toml_writer.setup_to_toml`, torque curve inline), so every page and
  every tab works on a whole, valid setup; :func:`setup_of` reads it back (cached).
* **Uploads** are bounded: :func:`decode_upload` refuses more than :data:`UPLOAD_LIMIT_BYTES`
  from the length of the base64 text, before decoding or parsing anything. A setup upload
  is read by the CLI's loader (:func:`cvtlab.io.setup_file.setup_from_dict`); a log by the
  CLI's log readers (:mod:`cvtlab.io.logs`) on a private temporary copy. A bad file is a
  :class:`~cvtlab.errors.SetupError` naming the upload, and nothing else changes.
* **Uploaded logs** stay on the server, byte for byte, in a bounded :class:`UploadStore`
  (the browser keeps their tokens), so the logbook can store them as they came.
"""

from __future__ import annotations

import base64
import binascii
import collections
import dataclasses
import functools
import re
import tempfile
import threading
import uuid
import warnings
from pathlib import Path

from cvtlab.errors import SetupError

#: Largest upload accepted, in bytes (checked before decoding or parsing).
UPLOAD_LIMIT_BYTES = 5 * 1024 * 1024
#: Largest HTTP request the server reads at all (an upload arrives base64-encoded, 4/3 of its
#: size, beside the page's state); larger requests are refused by the server (413).
REQUEST_LIMIT_BYTES = 16 * 1024 * 1024
#: Uploaded logs kept per server (oldest dropped first).
UPLOADS_KEPT = 32
_DATA_URL = re.compile(r"^data:[\w.+/-]*(;[\w=.+-]+)*;base64,")
_SAFE_NAME = re.compile(r"[^A-Za-z0-9._-]+")


def megabytes(count: int) -> str:
    """``count`` bytes as MB with one decimal (``"5.0 MB"``)."""
    return f"{count / 1024 / 1024:.1f} MB"


def decode_upload(contents: str, filename: str, limit: int = UPLOAD_LIMIT_BYTES) -> bytes:
    """The bytes of a browser upload (a ``data:...;base64,`` URL), refused when too large.

    Raises
    ------
    SetupError
        Larger than ``limit`` (judged from the base64 length, before decoding), or not a
        base64 data URL.

    Examples
    --------
    >>> decode_upload("data:text/plain;base64,aGVsbG8=", "a.txt")
    b'hello'
    >>> decode_upload("data:text/plain;base64," + "A" * 40, "big.log", limit=16)
    Traceback (most recent call last):
    ...
    cvtlab.errors.SetupError: big.log: the file is 30 bytes; uploads are limited to 16 bytes \
(checked before reading it)
    """
    if not isinstance(contents, str):
        raise SetupError("no file content received", file=filename)
    header = _DATA_URL.match(contents)
    if header is None:
        raise SetupError("the upload is not a base64 data URL", file=filename)
    payload = contents[header.end():]
    size = len(payload) * 3 // 4 - payload[-2:].count("=")
    if size > limit:
        shown = (f"{size} bytes; uploads are limited to {limit} bytes" if limit < 1024 * 1024
                 else f"{megabytes(size)}; uploads are limited to {megabytes(limit)}")
        raise SetupError(f"the file is {shown} (checked before reading it)", file=filename)
    try:
        return base64.b64decode(payload, validate=True)
    except (binascii.Error, ValueError):
        raise SetupError("the upload is not valid base64", file=filename) from None


def safe_filename(name: str) -> str:
    """An uploaded file's name reduced to a plain file name (no folders, no odd characters).

    Examples
    --------
    >>> safe_filename("../../etc/8-6-24 tune1.log")
    '8-6-24_tune1.log'
    """
    base = Path(str(name).replace("\\", "/")).name
    cleaned = _SAFE_NAME.sub("_", base).strip("._") or "upload"
    return cleaned[:120]


def setup_from_upload(content: bytes, filename: str):
    """A setup from an uploaded TOML file, validated like ``cvtlab check``.

    An upload must carry its torque curve inline: a ``torque_curve_file`` would name a file
    on the server, which an upload may not reach.

    Raises
    ------
    SetupError
    """
    from cvtlab.io.setup_file import parse_toml, setup_from_dict

    try:
        text = content.decode("utf-8")
    except UnicodeDecodeError:
        raise SetupError("not UTF-8 text (a setup is a TOML file)", file=filename) from None
    data = parse_toml(text, filename)
    engine = data.get("engine")
    if isinstance(engine, dict) and "torque_curve_file" in engine:
        raise SetupError("an uploaded setup must give its torque curve inline "
                         "([[engine.torque_curve]] tables, as the app's TOML download does); "
                         "a file named in an upload cannot be followed", file=filename,
                         key="engine.torque_curve_file", value=engine["torque_curve_file"])
    return setup_from_dict(data, file=filename)


@functools.lru_cache(maxsize=32)
def setup_of(toml_text: str):
    """The :class:`~cvtlab.setup.Setup` of the app's stored TOML text (cached)."""
    from cvtlab.io.setup_file import parse_toml, setup_from_dict

    return setup_from_dict(parse_toml(toml_text, "app"), file="app")


def stored(setup, label: str | None = None) -> dict:
    """What the browser keeps of a setup: its canonical TOML and a label."""
    from cvtlab.io.toml_writer import setup_to_toml

    return {"toml": setup_to_toml(setup), "label": label or setup.name or "setup"}


def current_setup(store: dict | None):
    """The setup in the browser's store (None when there is none)."""
    if not store or not store.get("toml"):
        return None
    return setup_of(store["toml"])


@dataclasses.dataclass(frozen=True)
class LogOptions:
    """How to read an uploaded log: Terps channels and window, or a CSV column mapping."""

    engine: str = "RPM3"
    wheel: str = "RPM2"
    window: tuple[float, float] | None = None
    idle_rpm: float | None = None
    mapping: dict | None = None
    units: dict | None = None


def read_uploaded_log(content: bytes, filename: str, options: LogOptions = LogOptions()):
    """A :class:`~cvtlab.io.logs.LogRun` from an uploaded file, read by the CLI's readers on a
    private temporary copy (errors and warnings name the upload, not the copy).

    Returns
    -------
    (LogRun, list of str)
        The run and the readers' warnings.

    Raises
    ------
    SetupError
    """
    from cvtlab.io.logs import read_csv_log, read_terps_log

    name = safe_filename(filename)
    with tempfile.TemporaryDirectory(prefix="cvtlab-app-") as folder:
        path = Path(folder) / name
        path.write_bytes(content)
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                if options.mapping:
                    run = read_csv_log(path, dict(options.mapping), units=options.units,
                                       window=options.window)
                else:
                    run = read_terps_log(path, engine=options.engine, wheel=options.wheel,
                                         window=options.window, idle_rpm=options.idle_rpm)
        except SetupError as exc:
            file = filename if exc.file == str(path) else exc.file
            raise SetupError(exc.detail, file=file, key=exc.key, value=exc.value) from None
        notes = [str(w.message).replace(str(path), filename) for w in caught]
    run.meta["source"] = filename
    return run, notes


@dataclasses.dataclass(frozen=True)
class StoredLog:
    """An uploaded (or bundled) log as it came, how it was read, and the run it gave."""

    token: str
    name: str
    content: bytes
    options: LogOptions
    run: object


class UploadStore:
    """Uploaded logs by token, at most :data:`UPLOADS_KEPT` (oldest dropped); thread-safe."""

    def __init__(self, kept: int = UPLOADS_KEPT):
        self._items: collections.OrderedDict[str, StoredLog] = collections.OrderedDict()
        self._kept = kept
        self._lock = threading.Lock()

    def add(self, name: str, content: bytes, options: LogOptions, run) -> StoredLog:
        item = StoredLog(uuid.uuid4().hex, name, bytes(content), options, run)
        with self._lock:
            self._items[item.token] = item
            while len(self._items) > self._kept:
                self._items.popitem(last=False)
        return item

    def get(self, token: str) -> StoredLog | None:
        with self._lock:
            return self._items.get(token)

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)


__all__ = ["LogOptions", "REQUEST_LIMIT_BYTES", "StoredLog", "UPLOAD_LIMIT_BYTES", "UploadStore",
           "current_setup", "decode_upload", "megabytes", "read_uploaded_log", "safe_filename",
           "setup_from_upload", "setup_of", "stored"]
