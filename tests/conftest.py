"""Shared fixtures: bundled examples as parsed TOML documents, and a writer."""

from __future__ import annotations

import copy
import os
import tomllib

import pytest
from hypothesis import settings

from cvtlab.examples import example_path
from cvtlab.io.toml_writer import dumps_toml

# The property tests run on a fixed set of examples, so that a red build always reproduces;
# HYPOTHESIS_PROFILE=explore draws new examples on every run (for hunting edge cases).
settings.register_profile("fixed", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fixed"))


@pytest.fixture
def thesis_document() -> dict:
    """The thesis example as a parsed TOML document (inline torque curve)."""
    return tomllib.loads(example_path("thesis-arctic-cat-2004").read_text(encoding="utf-8"))


@pytest.fixture
def write_setup(tmp_path):
    """Write a (mutated) setup document to a TOML file and return its path."""

    def write(document: dict, name: str = "setup.toml"):
        path = tmp_path / name
        path.write_text(dumps_toml(copy.deepcopy(document)), encoding="utf-8")
        return path

    return write
