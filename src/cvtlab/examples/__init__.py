"""Bundled example setups (TOML files shipped with the package).

>>> from cvtlab.examples import list_examples
>>> "baja-gx9-ch440" in list_examples()
True
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from cvtlab.errors import SetupError


def _folder() -> Path:
    return Path(str(resources.files(__package__)))


def list_examples() -> dict[str, str]:
    """Names of the bundled examples and their one-line descriptions."""
    found = {}
    for path in sorted(_folder().glob("*.toml")):
        with path.open("rb") as handle:
            found[path.stem] = tomllib.load(handle).get("description", "")
    return found


def example_path(name: str) -> Path:
    """Path of a bundled example's TOML file."""
    path = _folder() / f"{name}.toml"
    if not path.is_file():
        names = ", ".join(list_examples())
        raise SetupError(f"no bundled example named {name!r}; available: {names}",
                         key="example", value=name)
    return path


def example(name: str, overrides=(), catalogues=()):
    """Load a bundled example as a validated :class:`~cvtlab.setup.Setup` (``catalogues``:
    parts catalogue files for part names in ``overrides``)."""
    from cvtlab.io.setup_file import load_setup

    return load_setup(example_path(name), overrides, catalogues)


def example_logs(name: str = "terps-2024") -> Path:
    """Folder of a bundled set of logged runs (``terps-2024``: the four Terps Racing 2024
    calibration launches, trimmed to their windows; see its README)."""
    folder = _folder() / "logs" / name
    if not folder.is_dir():
        raise SetupError(f"no bundled logs named {name!r}; available: terps-2024",
                         key="logs", value=name)
    return folder
