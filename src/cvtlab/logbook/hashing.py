"""Content hashes: one setup row per distinct setup, and a checksum on every stored file.

A setup's identity is the sha256 of its canonical TOML text (:func:`setup_to_toml`), not of
the file the tuner wrote: comments, key order and unit spelling (``"60 lbf/in"`` vs
``"10.5 N/mm"``) do not make a new setup, a changed value does. Catalogue parts a setup names
are written as their numbers, so the stored text needs no catalogue file to reload and a
catalogue that changes later cannot change what it means.
"""

from __future__ import annotations

import hashlib


def sha256_hex(data: bytes | str) -> str:
    """Hex sha256 of bytes, or of text encoded as UTF-8.

    Examples
    --------
    >>> sha256_hex("abc")[:16]
    'ba7816bf8f01cfea'
    """
    return hashlib.sha256(data.encode("utf-8") if isinstance(data, str) else data).hexdigest()


def canonical_setup(setup) -> tuple[str, str]:
    """``(hash, toml_text)`` of a :class:`~cvtlab.setup.Setup`.

    Examples
    --------
    >>> import cvtlab
    >>> digest, text = canonical_setup(cvtlab.example("baja-gx9-ch440"))
    >>> len(digest), text.startswith('name = "baja-gx9-ch440"')
    (64, True)
    """
    from cvtlab.io.toml_writer import setup_to_toml

    text = setup_to_toml(setup, part_names=False)
    return sha256_hex(text), text


__all__ = ["canonical_setup", "sha256_hex"]
