"""The mechanical governor, the torsion pretension by hole, and indexed setup keys.

References (independent calculations written here):
- governor: torque fraction 1 - x^p, x = depth into the band below the no-load speed
  (cvtlab.parts.engine.Engine.torque docstring; REPORT of the 2024 log study);
- pretension: twist = (hole - zero) x pitch, the Gaged comment in
  <repo>/../shared/validation/terps-2024/README.md: hole n = (0.5 + (n - 4)) x 24 deg.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import cvtlab
from cvtlab.constants import DEG, RPM
from cvtlab.errors import SetupError
from cvtlab.io.overrides import override_setup, with_values
from cvtlab.io.setup_file import setup_from_dict
from cvtlab.io.toml_writer import setup_document
from cvtlab.tuning.parameters import parameter, value_of

BAJA = "baja-gx9-ch440"


def _engine(**changes):
    engine = cvtlab.example(BAJA).engine
    return dataclasses.replace(engine, **changes)


@pytest.mark.parametrize("exponent", [1.0, 2.0, 3.0])
def test_governor_cuts_torque_as_one_minus_depth_to_the_p(exponent):
    engine = _engine(governor_band=700 * RPM, governor_exponent=exponent,
                     governed_speed=3800 * RPM, torque_scale=1.0)
    for rpm in (2000.0, 3099.0, 3100.0, 3300.0, 3450.0, 3700.0, 3800.0, 3900.0):
        depth = min(max(1.0 - (3800.0 - rpm) / 700.0, 0.0), 1.0)
        expected = engine.curve.torque(rpm * RPM) * (1.0 - depth ** exponent)
        assert engine.torque(rpm * RPM) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert engine.max_speed == pytest.approx(3800 * RPM)  # no torque above no-load


def test_without_a_band_the_limiter_droops_three_percent():
    engine = _engine(governor_band=None, governor_time_constant=None, governed_speed=3800 * RPM,
                     torque_scale=1.0)
    assert engine.max_speed == pytest.approx(1.03 * 3800 * RPM)
    rpm = 3800.0 + 0.5 * 0.03 * 3800.0  # half-way down the droop
    assert engine.torque(rpm * RPM) == pytest.approx(0.5 * engine.curve.torque(rpm * RPM))


def test_power_peak_is_of_the_power_delivered():
    engine = _engine(governor_band=714 * RPM, governed_speed=3800 * RPM)
    grid = np.linspace(engine.curve.speeds[0], engine.max_speed, 20001)
    power = grid * engine.torque(grid)
    speed, peak = engine.power_peak()
    assert speed == pytest.approx(grid[np.argmax(power)], abs=2 * RPM)
    assert peak == pytest.approx(power.max(), rel=1e-5)


def test_governor_band_errors():
    with pytest.raises(SetupError, match="below the 3800 rpm") as caught:
        _engine(governor_band=3800 * RPM)
    assert caught.value.key == "engine.governor_band"
    with pytest.raises(SetupError, match="governed"):
        _engine(governor_band=500 * RPM, governed_speed=None)


def test_pretension_from_the_hole():
    setup = cvtlab.example(BAJA)
    secondary = setup.secondary
    assert secondary.torsion_preload_hole == 6
    expected = (6 - secondary.torsion_hole_zero) * secondary.torsion_hole_pitch
    assert secondary.torsion_preload == pytest.approx(expected)
    nominal = override_setup(setup, ["secondary.torsion_hole_pitch=24 deg"])
    for hole in (4, 5, 6):
        tuned = override_setup(nominal, [f"secondary.torsion_preload_hole={hole}"])
        # the README's comment: hole n = (0.5 + (n - 4)) x 24 deg
        assert tuned.secondary.torsion_preload == pytest.approx((0.5 + hole - 4) * 24 * DEG)
    # a twist given instead clears the hole, and a hole clears a twist
    twisted = override_setup(setup, ["secondary.torsion_preload=40 deg"])
    assert twisted.secondary.torsion_preload_hole is None
    assert twisted.secondary.torsion_preload == pytest.approx(40 * DEG)
    back = override_setup(twisted, ["secondary.torsion_preload_hole=5"])
    assert back.secondary.torsion_preload == pytest.approx(1.5 * setup.secondary
                                                           .torsion_hole_pitch)
    # the pitch is fittable like any setup value
    faster = with_values(setup, {"secondary.torsion_hole_pitch": 30 * DEG})
    assert faster.secondary.torsion_preload == pytest.approx(2.5 * 30 * DEG)


def test_pretension_errors_and_round_trip():
    document = setup_document(cvtlab.example(BAJA))
    assert "torsion_preload" not in document["secondary"]  # the hole sets it
    again = setup_from_dict(document, file="again.toml")
    assert again.secondary.torsion_preload == pytest.approx(
        cvtlab.example(BAJA).secondary.torsion_preload)
    both = {**document, "secondary": {**document["secondary"], "torsion_preload": "60 deg"}}
    with pytest.raises(SetupError, match="not both") as caught:
        setup_from_dict(both, file="both.toml")
    assert caught.value.key == "secondary.torsion_preload"
    secondary = dict(document["secondary"])
    del secondary["torsion_hole_pitch"]
    with pytest.raises(SetupError, match="torsion_hole_pitch"):
        setup_from_dict({**document, "secondary": secondary}, file="nopitch.toml")
    with pytest.raises(SetupError, match="twist of"):
        override_setup(cvtlab.example(BAJA), ["secondary.torsion_preload_hole=0"])


def test_indexed_ramp_keys():
    setup = cvtlab.example(BAJA)
    angle = value_of(setup, "primary.ramp[2].angle")
    assert angle == pytest.approx(setup.primary.ramp[2]["angle"])
    steeper = override_setup(setup, ["primary.ramp[2].angle=-25 deg"])
    assert steeper.primary.ramp[2]["angle"] == pytest.approx(-25 * DEG)
    assert setup.primary.ramp[2]["angle"] == pytest.approx(angle)  # the original is kept
    # a steeper straight section pushes harder: more flyweight force per omega^2 there
    travel = 0.015
    before = setup.primary.flyweights().coefficient(travel)
    after = steeper.primary.flyweights().coefficient(travel)
    assert after > before
    p = parameter("primary.ramp[2].angle")
    assert p.dimension == "angle" and p.key == "primary.ramp[2].angle"
    for bad, message in (("primary.ramp[9].angle=1 deg", "entries"),
                         ("primary.ramp[1].colour=1 deg", "unknown key"),
                         ("primary.ramp[2].angle=3", "no unit")):
        with pytest.raises(SetupError, match=message):
            override_setup(setup, [bad])
    with pytest.raises(SetupError, match="fittable"):
        parameter("primary.ramp[1].kind")
    assert math.isfinite(value_of(setup, "primary.ramp[1].length"))


def test_governor_time_constant_needs_a_band():
    with pytest.raises(SetupError, match="governor_band") as error:
        _engine(governor_band=None, governor_time_constant=0.1)
    assert error.value.key == "engine.governor_time_constant"
    setup = cvtlab.example(BAJA, ["engine.governor_time_constant=150 ms"])
    assert setup.engine.governor_time_constant == pytest.approx(0.15)


def test_lagging_governor_is_the_open_throttle_torque_at_the_lagged_speed():
    """A first-order lag of the engine speed, integrated here from the run's own engine
    trace (exact for a trace linear between samples), gives the speed the governor senses;
    the run's torque is the open-throttle curve x the governor's share at that speed, above
    the instantaneous governor's while the engine rises into the band."""
    tau = 0.15
    setup = cvtlab.example(BAJA, [f"engine.governor_time_constant={tau} s"])
    engine = setup.engine
    run = cvtlab.simulate(setup, "launch", duration=6.0)
    t, w = run["time_s"], run["engine_speed_rpm"] * RPM
    lagged = np.empty_like(w)
    lagged[0] = w[0]
    for k in range(1, t.size):
        h = t[k] - t[k - 1]
        e = math.exp(-h / tau)
        slope = (w[k] - w[k - 1]) / h
        # omega_g' = (omega - omega_g) / tau with omega linear over the step
        lagged[k] = w[k] - slope * tau + (lagged[k - 1] - w[k - 1] + slope * tau) * e
    depth = np.clip(1.0 - (engine.governed_speed - lagged) / engine.governor_band, 0.0, 1.0)
    expected = engine.torque(w, governor=False) * (1.0 - depth ** engine.governor_exponent)
    moving = run["vehicle_speed_mps"] > 0.0
    np.testing.assert_allclose(run["engine_torque_nm"][moving], expected[moving], atol=0.05)
    instantaneous = engine.torque(w)
    assert np.max(run["engine_torque_nm"] - instantaneous) > 0.5  # overshoot while rising
    assert run.summary["energy_balance_residual"] < 1e-5
