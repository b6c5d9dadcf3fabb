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


#: The Baja example's calibration before the traction-limited tyre (revision 2f6b6e8: rigid
#: tyre, belt friction 0.9, no helix friction). Tests of the hybrid modes' mechanics were
#: built on the events this setup produces (a weak belt that runs at its capacity after an
#: unlock); they pin it, so that a recalibration of the shipped example does not move them.
BAJA_BEFORE_TYRE = (
    "primary.deadzone=2.634 mm", "vehicle.rolling_resistance=0.1231",
    "engine.torque_scale=1.0333", "primary.sheave_damping=3618 N*s/m",
    "engine.governor_band=709.8 rpm", "secondary.torsion_hole_pitch=10.96 deg",
    "primary.ramp[1].length=2.76 mm", "primary.ramp[2].angle=-19.911 deg",
    "belt.friction=0.9", "secondary.helix_friction=0")


def rigid_tyre(setup):
    """``setup`` with a rigid tyre: its traction-limited tyre fields back to their defaults."""
    import dataclasses

    rigid = dataclasses.replace(setup.vehicle, tire_friction=None, tire_slip_friction=None,
                                driven_load_share=1.0, cg_height=0.0, wheelbase=None)
    return setup.replace(vehicle=rigid)


def baja_before_tyre(extra=()):
    """``baja-gx9-ch440`` with its rigid tyre and calibration of revision 2f6b6e8, then
    ``extra`` overrides."""
    from cvtlab.examples import example
    from cvtlab.io.overrides import override_setup

    return override_setup(rigid_tyre(example("baja-gx9-ch440")), [*BAJA_BEFORE_TYRE, *extra])
