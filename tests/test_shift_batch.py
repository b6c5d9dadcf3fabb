"""The batch shift solver: equal to the single-curve solver, and tuning directions over a
sweep."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cvtlab
from cvtlab.api import shift_curve
from cvtlab.model import build_model
from cvtlab.solvers.shift_batch import shift_metrics_batch


def cvt_model(setup):
    return build_model(setup).cvt


def drive_for(setup):
    return build_model(setup).drive()


@pytest.mark.parametrize("name", ["baja-gx9-ch440", "peer-reference-b",
                                  "thesis-arctic-cat-2004"])
def test_batch_of_one_equals_the_shift_curve(name):
    setup = cvtlab.example(name)
    one = shift_metrics_batch(cvt_model(setup), drive_for(setup), nodes=81)
    curve = shift_curve(setup).summary
    assert one["engagement_speed_rpm"][0] == pytest.approx(curve["engagement_speed_rpm"],
                                                           rel=1e-9)
    # the curve integrates over a 200-point speed grid, the batch over 81 travel nodes; both
    # are converged (to 1 rpm at 4x the points), but where the shift-out is a sharp hump
    # (the calibrated Baja car: 3700 rpm at 7.5 mph, then 2550) the two place the start of
    # the held window a little apart: 14 rpm (0.5 %) there, < 0.1 % on the other examples
    assert one["held_shift_speed_rpm"][0] == pytest.approx(curve["held_shift_speed_rpm"],
                                                           rel=1e-2)


def test_batch_parameters_match_overridden_setups():
    base = cvtlab.example("baja-gx9-ch440")
    model, drive = cvt_model(base), drive_for(base)
    angles = np.radians([34.0, 38.0, 42.0])
    batch = shift_metrics_batch(model, drive, helix_angle=angles, flyweight_mass_scale=[1.0,
                                                                                        1.1,
                                                                                        1.0])
    for index, (angle, scale) in enumerate(zip((34, 38, 42), (1.0, 1.1, 1.0), strict=True)):
        setup = cvtlab.example("baja-gx9-ch440", overrides=[
            f"secondary.helix_angle={angle} deg", f"primary.flyweight_mass={134 * scale} g"])
        single = shift_metrics_batch(cvt_model(setup), drive_for(setup))
        assert batch["held_shift_speed_rpm"][index] == pytest.approx(
            single["held_shift_speed_rpm"][0], rel=1e-9)


def test_sweep_directions():
    setup = cvtlab.example("baja-gx9-ch440")
    model, drive = cvt_model(setup), drive_for(setup)
    angles = np.radians(np.linspace(30, 42, 7))
    held = shift_metrics_batch(model, drive, helix_angle=angles)["held_shift_speed_rpm"]
    assert np.all(np.diff(held) < 0)  # lower helix angle -> higher shift rpm
    scales = np.linspace(0.85, 1.2, 6)
    held = shift_metrics_batch(model, drive, flyweight_mass_scale=scales)["held_shift_speed_rpm"]
    assert np.all(np.diff(held) < 0)  # heavier flyweights -> lower shift rpm
    preload = np.radians([12.0, 36.0, 60.0, 84.0])
    held = shift_metrics_batch(model, drive, torsion_preload=preload)["held_shift_speed_rpm"]
    assert np.all(np.diff(held) > 0)  # more torsion preload -> higher shift rpm
    assert math.isfinite(held[0])
