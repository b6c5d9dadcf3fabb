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


def _random_tunes(count, seed=2026):
    rng = np.random.default_rng(seed)
    return dict(flyweight_mass_scale=rng.uniform(0.8, 1.25, count),
                spring_rate=rng.uniform(45, 80, count) * 175.1268,
                helix_angle=np.radians(rng.uniform(28, 42, count)),
                torsion_preload=np.radians(rng.uniform(12, 84, count)))


def test_results_do_not_depend_on_the_chunk_size():
    setup = cvtlab.example("baja-gx9-ch440")
    model, drive = cvt_model(setup), drive_for(setup)
    tunes = _random_tunes(300)
    whole = shift_metrics_batch(model, drive, chunk_size=300, **tunes)
    assert np.isfinite(whole["held_shift_speed_rpm"]).sum() > 250
    for size in (1, 7, 64):
        chunked = shift_metrics_batch(model, drive, chunk_size=size, **tunes)
        for key, values in whole.items():
            np.testing.assert_array_equal(chunked[key], values, err_msg=key)
    with pytest.raises(ValueError, match="chunk_size"):
        shift_metrics_batch(model, drive, chunk_size=0, **tunes)


def test_memory_does_not_grow_with_the_count_beyond_the_outputs():
    import tracemalloc

    setup = cvtlab.example("baja-gx9-ch440")
    model, drive = cvt_model(setup), drive_for(setup)
    small, large = _random_tunes(1000), _random_tunes(10000)
    peaks = []
    for tunes in (small, large):
        tracemalloc.start()
        try:
            out = shift_metrics_batch(model, drive, chunk_size=250, **tunes)
            peaks.append(tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
        assert out["shift_out_speed_rpm"].size == tunes["helix_angle"].size
    output_growth = (10000 - 1000) * sum(np.empty(1, v.dtype).nbytes for v in out.values())
    # one chunk of 250 tunes x 81 nodes works in a few MB; unchunked, 10,000 tunes would
    # need ten times the small run's peak
    assert peaks[1] - peaks[0] <= output_growth + 1_000_000, (peaks, output_growth)


@pytest.mark.parametrize("name", ["baja-gx9-ch440", "peer-reference-b"])
def test_node_speeds_match_a_tight_reference_solve(name):
    """Shift-out and shift-end engine speeds are balances at travel nodes: within the
    stated tolerance (1e-12 relative + 1e-9 rad/s, ~1e-8 rpm) of brentq at 1e-15."""
    from scipy.optimize import brentq

    from cvtlab.constants import RPM
    from cvtlab.solvers.shift_batch import SPEED_TOLERANCE

    setup = cvtlab.example(name)
    model, drive = cvt_model(setup), drive_for(setup)
    scales = np.linspace(0.85, 1.2, 8)
    found = shift_metrics_batch(model, drive, flyweight_mass_scale=scales)
    travel = np.linspace(model.low_travel, model.high_travel, 81)
    relative, absolute = SPEED_TOLERANCE
    checked = 0
    for i, scale in enumerate(scales):
        for key in ("shift_out", "shift_end"):
            rpm = found[f"{key}_speed_rpm"][i]
            if not np.isfinite(rpm):
                continue
            speed = found[f"{key}_vehicle_speed_mps"][i]
            omega = rpm * RPM
            s = travel[np.argmin(np.abs(drive.vehicle_speed(omega / model.ratio_at(travel))
                                        - speed))]

            def balance(w, s=s, scale=scale):
                coefficient = scale * model.at(model.flyweight_coefficient, s)
                return float(coefficient * w * w - model.at(model.spring_force, s)
                             - model.sheave_force_required(drive.engine_torque(w), w, s))

            low = np.sqrt((model.at(model.spring_force, s) + model.sheave_friction)
                          / (scale * model.at(model.flyweight_coefficient, s)))
            reference = brentq(balance, low, drive.max_speed, xtol=1e-13, rtol=1e-15)
            assert abs(omega - reference) <= 2 * (relative * reference + absolute), (key, i)
            checked += 1
    assert checked >= 12
