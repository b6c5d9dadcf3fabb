"""Packaging: the version in one place, the licence, the extras, and what the wheel carries.

CI also installs the built wheel in a fresh environment and runs the whole suite against it
from outside the checkout with ``CVTLAB_EXPECT_INSTALLED=1``; the first test then checks
that it really is the installed package under test (docs/development.md, "CI").
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from importlib import resources
from pathlib import Path

import pytest

import cvtlab

REPO = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
PROJECT = PYPROJECT["project"]


def test_the_installed_package_is_under_test_when_ci_says_so():
    if os.environ.get("CVTLAB_EXPECT_INSTALLED") != "1":
        pytest.skip("set CVTLAB_EXPECT_INSTALLED=1 when testing an installed wheel")
    where = Path(cvtlab.__file__).resolve()
    site = Path(sysconfig.get_paths()["purelib"]).resolve()
    assert where.is_relative_to(site), f"cvtlab imported from {where}, not from {site}"
    assert not where.is_relative_to(REPO / "src")
    direct = importlib.metadata.distribution("cvtlab").read_text("direct_url.json")
    if direct:
        assert not json.loads(direct).get("dir_info", {}).get("editable"), direct


def test_version_is_written_once_and_read_back():
    assert cvtlab.__version__ == importlib.metadata.version("cvtlab") == PROJECT["version"]
    init = (REPO / "src" / "cvtlab" / "__init__.py").read_text(encoding="utf-8")
    assert PROJECT["version"] not in init


def test_package_data_is_installed():
    package = resources.files("cvtlab")
    assert (package / "py.typed").is_file()
    assert (package / "examples" / "baja-gx9-ch440.toml").is_file()
    logs = package / "examples" / "logs" / "terps-2024"
    assert len([p for p in logs.iterdir() if p.name.endswith(".log")]) == 9
    assert (logs / "LICENSE").is_file() and (logs / "tunes.csv").is_file()
    assert any(p.name.endswith(".csv") for p in (package / "catalogues").iterdir())


def test_licence():
    text = (REPO / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License")
    assert "Copyright (c) 2026 the cvtlab developers" in text
    assert PROJECT["license"] == "MIT"
    assert "src/cvtlab/examples/logs/terps-2024/LICENSE" in PROJECT["license-files"]
    terps = (REPO / "src/cvtlab/examples/logs/terps-2024/LICENSE").read_text(encoding="utf-8")
    assert "Yehoshua Halle" in terps and "Permission is hereby granted" in terps


def _expanded(extra: str) -> set[str]:
    """The distribution names an extra pulls in, self-references (cvtlab[...]) expanded."""
    names = set()
    for requirement in PROJECT["optional-dependencies"][extra]:
        name = re.match(r"[A-Za-z0-9_.-]+", requirement)[0].lower()
        if name == "cvtlab":
            for inner in re.search(r"\[([^\]]+)\]", requirement)[1].split(","):
                names |= _expanded(inner.strip())
        else:
            names.add(name)
    return names


def test_extras_say_what_they_are_for():
    extras = PROJECT["optional-dependencies"]
    for name in ("plot", "pandas", "mesh", "logbook", "postgresql", "docs", "all", "dev"):
        assert name in extras, name
    runtime = set()
    for name in set(extras) - {"all", "dev", "docs"}:  # every runtime extra
        runtime |= _expanded(name)
    assert _expanded("all") == runtime
    tools = {"pytest", "hypothesis", "ruff", "pytest-benchmark", "mkdocs-material",
             "mkdocstrings"}
    assert not _expanded("all") & tools
    assert _expanded("docs") == {"mkdocs-material", "mkdocstrings"}
    needed = {"pytest", "hypothesis", "ruff", "matplotlib", "pandas", "trimesh", "sqlalchemy",
              "alembic", "psycopg", "mkdocs-material", "mkdocstrings"}
    assert needed <= _expanded("dev"), needed - _expanded("dev")


def test_metadata():
    classifiers = PROJECT["classifiers"]
    assert "Typing :: Typed" in classifiers
    assert not [c for c in classifiers if c.startswith("License ::")]  # SPDX licence instead
    assert PROJECT["requires-python"] == ">=3.11"
    assert PROJECT["scripts"]["cvtlab"] == "cvtlab.cli.main:main"


WHEEL_MUST_HOLD = [
    "cvtlab/py.typed",
    "cvtlab/unit_table.py",
    "cvtlab/examples/baja-gx9-ch440.toml",
    "cvtlab/examples/thesis-arctic-cat-2004.toml",
    "cvtlab/examples/peer-reference-b.toml",
    "cvtlab/examples/kohler-ch440-baja.csv",
    "cvtlab/examples/logs/terps-2024/LICENSE",
    "cvtlab/examples/logs/terps-2024/tunes.csv",
    "cvtlab/catalogues/SOURCES.md",
    "cvtlab/logbook/migrations/env.py",
    "cvtlab/logbook/migrations/script.py.mako",
]


def test_wheel_contents(tmp_path):
    # build from a clean copy of what the wheel is made of, so no stale build/ leaks in
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(REPO / name, source / name)
    shutil.copytree(REPO / "src", source / "src",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "*.pyc"))
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", str(source), "--no-deps",
                           "--wheel-dir", str(tmp_path / "dist"), "--quiet"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    (wheel,) = (tmp_path / "dist").glob("cvtlab-*.whl")
    assert wheel.name == f"cvtlab-{PROJECT['version']}-py3-none-any.whl"
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = [n for n in WHEEL_MUST_HOLD if n not in names]
    assert not missing, missing
    logs = {n for n in names if re.fullmatch(r"cvtlab/examples/logs/terps-2024/[^/]+\.log", n)}
    assert len(logs) == 9, sorted(logs)
    for kind in ("belts", "flyweights", "helices", "primary_springs", "secondary_springs"):
        assert f"cvtlab/catalogues/{kind}.csv" in names, kind
    assert [n for n in names if n.startswith("cvtlab/logbook/migrations/versions/")
            and n.endswith(".py")]
    assert not [n for n in names if "__pycache__" in n or n.startswith(("tests/", "docs/"))]
    dist_info = f"cvtlab-{PROJECT['version']}.dist-info"
    assert f"{dist_info}/licenses/LICENSE" in names
    metadata = zipfile.ZipFile(wheel).read(f"{dist_info}/METADATA").decode()
    assert "License-Expression: MIT" in metadata
    for extra in PROJECT["optional-dependencies"]:
        assert f"Provides-Extra: {extra}" in metadata, extra
