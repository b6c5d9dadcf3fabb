"""Traction-limited tyre (vehicle.tire_friction): grip and spin modes of the time domain.

References are hand calculations written here from the equations of docs/tyre.md, with the
inertias and radii taken from the built model's inputs (setup values and the CvtModel's
geometry tables), never from the simulation's outputs:

* a constant drive torque above the traction limit, belt locked at a fixed ratio, no road
  load: the engine, wheel and vehicle accelerations in spin;
* a drive torque rising with speed: the grip -> spin event at the torque where the force
  gripping needs reaches mu_peak N (with load transfer), and its time from the exponential
  speed rise;
* the throttle shut while spinning: the slip speed falls at the rate computed by hand and the
  spin -> grip event comes where it reaches zero;
* energy: engine work = kinetic energy + losses, the tyre's slip loss included;
* the vectorised output columns against the scalar right-hand side in the tyre modes;
* defaults: no tire_friction is today's rigid tyre, and a tyre that never spins reproduces it.
"""

import math

import numpy as np
import pytest
from conftest import rigid_tyre

import cvtlab
from cvtlab.constants import GRAVITY, RPM
from cvtlab.errors import SetupError
from cvtlab.experiments import Experiment, Step
from cvtlab.io.overrides import override_setup
from cvtlab.model import ModelOptions, build_model
from cvtlab.physics.tyre import TyreModel
from cvtlab.solvers.simulate_tyre import ScalarTyre

#: a rear-driven Baja car: 60 % of the weight on the rear, centre of mass 20 in up, 60 in
#: wheelbase (h / L = 1/3); no road load, no dead zone, so that the hand calculations are exact
TYRE = ["vehicle.driven_load_share=0.6", "vehicle.cg_height=20 in", "vehicle.wheelbase=60 in"]
NO_LOAD = ["vehicle.rolling_resistance=0", "vehicle.drag_coefficient=0", "primary.deadzone=0 mm"]
FIXED = dict(shift_model="fixed", belt_slip=False)


def _setup(peak=0.5, slide=None, extra=()):
    sets = [f"vehicle.tire_friction={peak}", *TYRE, *NO_LOAD, *extra]
    if slide is not None:
        sets.append(f"vehicle.tire_slip_friction={slide}")
    return cvtlab.example("baja-gx9-ch440", sets)


def _locked_inertia(built, *, vehicle):
    """Inertia P of the locked belt at the low stop, a = (T_e - T_L / R) / P (module
    docstring of simulate_model: P = J_e R + m_b r_p r_s + J_v / R), with the vehicle's mass
    on the secondary (grip) or without it (spin)."""
    cvt, setup = built.cvt, built.setup
    s = cvt.low_travel
    r_p, r_s = float(cvt.at(cvt.primary_radius, s)), float(cvt.at(cvt.secondary_radius, s))
    R = r_s / r_p
    J_e = setup.engine.inertia + setup.primary.inertia + float(cvt.at(cvt.flyweight_inertia, s))
    G, r_w = setup.driveline.reduction, setup.driveline.wheel_radius
    J_v = setup.secondary.inertia + setup.driveline.inertia / G**2
    if vehicle:
        J_v += setup.vehicle.mass * r_w**2 / G**2
    return J_e * R + setup.belt.mass * r_p * r_s + J_v / R, R


def test_spin_accelerations_under_a_constant_torque_match_the_hand_calculation():
    setup = _setup(peak=0.5, slide=0.4)
    torque = 40.0  # N m at the primary: far above the traction limit in low
    built = build_model(setup, ModelOptions(engine_torque=torque, **FIXED))
    run = cvtlab.simulate(built, Experiment.launch(0.6))
    v = setup.vehicle
    m, W = v.mass, v.mass * GRAVITY
    k = v.cg_height / v.wheelbase
    # sliding traction with load transfer, flat ground, no road load: F = mu_s psi W / (1 - mu_s k)
    traction = 0.4 * 0.6 * W / (1.0 - 0.4 * k)
    normal = 0.6 * W + k * traction
    P, R = _locked_inertia(built, vehicle=False)
    G, r_w = setup.driveline.reduction, setup.driveline.wheel_radius
    secondary = (torque - traction * r_w / G / R) / P  # rad/s^2
    t = run["time_s"]
    i, j = np.searchsorted(t, [0.2, 0.5])
    assert np.all(run["tire_spinning"][i:j + 1] == 1)
    slope = lambda column, scale: (run[column][j] - run[column][i]) * scale / (t[j] - t[i])  # noqa: E731
    assert slope("engine_speed_rpm", RPM) == pytest.approx(R * secondary, rel=1e-6)
    assert slope("wheel_speed_rpm", RPM) == pytest.approx(secondary / G, rel=1e-6)
    assert slope("vehicle_speed_mps", 1.0) == pytest.approx(traction / m, rel=1e-6)
    assert run["tire_traction_n"][j] == pytest.approx(traction, rel=1e-9)
    assert run["tire_normal_load_n"][j] == pytest.approx(normal, rel=1e-9)
    assert run["tire_traction_coefficient"][j] == pytest.approx(0.4, rel=1e-9)
    # the tread runs ahead of the vehicle: the slip speed is the difference of the two
    tread = run["wheel_speed_rpm"][j] * RPM * r_w
    assert run["tire_slip_speed_mps"][j] == pytest.approx(tread - run["vehicle_speed_mps"][j],
                                                          rel=1e-9)
    assert run["tire_slip_speed_mps"][j] > 1.0


def test_grip_to_spin_event_at_the_torque_the_peak_traction_allows():
    """T_e = T0 + c omega_e rises as the car speeds up. Gripping, the tyres pass
    F = m a_v (no road load); with load transfer N = psi W + k m a_v they spin when
    m a_v = mu_p (psi W + k m a_v), i.e. a_v* = mu_p psi g / (1 - mu_p k): at the drive torque
    T* = P_grip a* (a* = a_v* G / r_w on the secondary)."""
    setup = _setup(peak=0.5, slide=0.45)
    T0, c = 5.0, 0.05  # N m, N m per rad/s of engine speed
    built = build_model(setup, ModelOptions(engine_torque=lambda w: T0 + c * w, **FIXED))
    run = cvtlab.simulate(built, Experiment.launch(3.0))
    v = setup.vehicle
    k = v.cg_height / v.wheelbase
    G, r_w = setup.driveline.reduction, setup.driveline.wheel_radius
    P, R = _locked_inertia(built, vehicle=True)
    a_vehicle = 0.5 * 0.6 * GRAVITY / (1.0 - 0.5 * k)
    torque = P * a_vehicle * G / r_w
    engine_speed = (torque - T0) / c
    # P omega_s' = T0 + c R omega_s from rest: omega_s = T0 / (c R) (exp(c R t / P) - 1)
    when = P / (c * R) * math.log1p(c * engine_speed / T0)
    events = [tr for tr in run.meta["transitions"] if tr["event"] == "tyre_spin"]
    assert len(events) == 1
    assert events[0]["time_s"] == pytest.approx(when, rel=1e-6)
    assert "tyre spin+" in events[0]["mode"]
    before = run["time_s"] < events[0]["time_s"]
    assert np.all(run["tire_spinning"][before] == 0)
    assert np.all(np.abs(run["tire_slip_speed_mps"][before]) < 1e-12)
    # gripping, the traction coefficient the tyres pass stays below the peak
    assert np.nanmax(run["tire_traction_coefficient"][before]) < 0.5


def test_spin_to_grip_when_the_slip_speed_reaches_zero():
    """Spinning at full throttle, then the throttle shut (engine torque 0): the wheels, geared
    to the engine through the locked belt, are slowed by the sliding traction that pushes the
    vehicle on; the slip speed falls at d(u - v)/dt = (r_w / G) a_s - F / m with
    a_s = -(F r_w / G) / R / P_spin, and the tyres grip where it reaches zero."""
    setup = _setup(peak=0.35, slide=0.35)
    built = build_model(setup, ModelOptions(idle_control=False, **FIXED))
    experiment = Experiment([Step(duration=0.4), Step(duration=1.6, throttle=0.0)])
    run = cvtlab.simulate(built, experiment)
    v = setup.vehicle
    k = v.cg_height / v.wheelbase
    traction = 0.35 * 0.6 * v.mass * GRAVITY / (1.0 - 0.35 * k)
    G, r_w = setup.driveline.reduction, setup.driveline.wheel_radius
    P, R = _locked_inertia(built, vehicle=False)
    rate = r_w / G * (-(traction * r_w / G) / R / P) - traction / v.mass
    states = run.states_at([0.4])[0]
    slip0 = float(states[1, 0] * r_w / G - states[11, 0])
    assert slip0 > 0.5
    when = 0.4 - slip0 / rate
    events = [tr for tr in run.meta["transitions"] if tr["event"] == "tyre_grip"]
    assert len(events) == 1
    assert events[0]["time_s"] == pytest.approx(when, rel=1e-6)
    assert "tyre" not in events[0]["mode"]  # gripping again
    after = run["time_s"] > when
    np.testing.assert_allclose(run["vehicle_speed_mps"][after],
                               run["wheel_speed_rpm"][after] * RPM * r_w, rtol=1e-12)


def test_energy_balance_includes_the_tyre_slip_loss():
    setup = cvtlab.example("baja-gx9-ch440", ["vehicle.tire_friction=0.7",
                                              "vehicle.tire_slip_friction=0.6", *TYRE])
    run = cvtlab.simulate(setup, "launch", duration=6.0)
    s = run.summary
    assert any("tyre spin" in tr["mode"] for tr in run.meta["transitions"])
    assert s["energy_balance_residual"] < 1e-5
    assert s["tire_slip_energy_j"] > 0.02 * s["engine_work_j"]
    # the slip loss state is the integral of F_t x slip speed (trapezoid on the 10 ms grid)
    power = run["tire_traction_n"] * run["tire_slip_speed_mps"]
    integral = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(run["time_s"])))
    assert integral == pytest.approx(s["tire_slip_energy_j"], rel=1e-2)
    assert run["tire_slip_loss_j"][-1] == pytest.approx(s["tire_slip_energy_j"], rel=1e-9)
    # without the tyre loss the books would not balance
    misfit = s["engine_work_j"] - s["kinetic_energy_j"] - s["road_work_j"] - s[
        "slip_energy_j"] - s["driveline_loss_j"] - s["shift_work_j"]
    assert misfit == pytest.approx(s["tire_slip_energy_j"], rel=1e-4)


@pytest.mark.parametrize("shift_model", ["force", "fixed"])
def test_vectorised_output_equals_the_right_hand_side_in_the_tyre_modes(shift_model):
    from cvtlab.solvers.simulate_columns import NAMES, segment_aux
    from cvtlab.solvers.simulate_model import SimulationModel

    setup = cvtlab.example("baja-gx9-ch440", ["vehicle.tire_friction=0.6",
                                              "vehicle.tire_slip_friction=0.5", *TYRE])
    built = build_model(setup, ModelOptions(shift_model=shift_model))
    experiment = Experiment([Step(duration=3.0), Step(duration=1.0, throttle=0.3,
                                                      grade_change="8 %")])
    run = cvtlab.simulate(built, experiment)
    model = SimulationModel(built, experiment)
    spinning = checked = 0
    for segment in run._segments:
        times = np.linspace(segment.t0, segment.t1, 5)
        states = segment.sol(times)
        vector = segment_aux(model, times, states, segment.mode)
        for i, (t, y) in enumerate(zip(times.tolist(), states.T.tolist(), strict=True)):
            aux = model.evaluate(t, y, segment.mode)[1]
            for key in NAMES:
                a, b = vector[key][i], getattr(aux, key)
                assert abs(a - b) <= 1e-9 * max(abs(a), abs(b), 1.0), (key, segment.mode)
            checked += 1
            spinning += segment.mode.tyre != 0
    assert checked >= 10 and spinning >= 5


def test_scalar_tyre_law_equals_the_physics_module():
    tyre = TyreModel(peak_friction=0.9, slip_friction=0.7, driven_share=0.6, transfer=0.35)
    mass, grades = 230.0, [0.0, 0.15, -0.1]
    fast = ScalarTyre(tyre, mass, grades)
    for case, grade in enumerate(grades):
        for acceleration in (-8.0, -1.0, 0.0, 2.5, 30.0):  # 30 m/s^2: the front lifts
            assert fast.normal_load(case, acceleration) == pytest.approx(
                float(tyre.normal_load(mass, grade, acceleration)), rel=1e-12, abs=1e-9)
        for sign in (1, -1):
            for road in (0.0, 150.0, 900.0, -400.0):
                force, load = fast.sliding(sign, case, road)
                assert force == pytest.approx(float(tyre.sliding_force(sign, mass, grade, road)),
                                              rel=1e-12, abs=1e-9)
                # self-consistent: F = sign mu_s N(a) with m a = F - F_road
                assert load == pytest.approx(float(tyre.normal_load(
                    mass, grade, (force - road) / mass)), rel=1e-12, abs=1e-9)
                assert force == pytest.approx(sign * 0.7 * load, rel=1e-12)


def test_load_transfer_past_the_wheelie_limit_carries_the_whole_weight():
    """mu_s h / L >= 1: the transfer would run away; the front wheels lift and the driven
    wheels carry all the weight (the clip of the normal load)."""
    tyre = TyreModel(peak_friction=1.2, slip_friction=1.2, driven_share=0.6, transfer=1.0)
    weight = 200.0 * GRAVITY
    assert float(tyre.sliding_force(1, 200.0, 0.0, 0.0)) == pytest.approx(1.2 * weight)
    assert float(tyre.normal_load(200.0, 0.0, 9.0)) == pytest.approx(weight)


def test_no_tire_friction_is_the_rigid_tyre_of_before():
    setup = rigid_tyre(cvtlab.example("baja-gx9-ch440"))
    built = build_model(setup)
    assert built.vehicle.tire is None
    run = cvtlab.simulate(built, Experiment.launch(4.0))
    assert not any(name.startswith("tire_") for name in run.columns)
    assert "tire_slip_energy_j" not in run.summary
    # no vehicle-speed or tyre-loss state (the governor's lag keeps its own, the last)
    lag = built.engine.governor_time_constant > 0.0
    assert run.states_at([1.0])[0].shape[0] == 11 + lag
    assert all("tyre" not in tr["mode"] for tr in run.meta["transitions"])


def test_a_tyre_that_never_spins_reproduces_the_rigid_tyre():
    """All the weight on the driven wheels and a friction of 3: the grip never breaks, and the
    run is the rigid tyre's to the integration tolerance (two more states, other steps)."""
    baja = rigid_tyre(cvtlab.example("baja-gx9-ch440"))
    rigid = cvtlab.simulate(baja, "launch", duration=6.0)
    grippy = cvtlab.simulate(override_setup(baja, ["vehicle.tire_friction=3"]), "launch",
                             duration=6.0)
    assert all("tyre" not in tr["mode"] for tr in grippy.meta["transitions"])
    assert np.all(grippy["tire_spinning"] == 0)
    np.testing.assert_allclose(grippy["engine_speed_rpm"], rigid["engine_speed_rpm"], rtol=2e-4)
    np.testing.assert_allclose(grippy["vehicle_speed_mps"], rigid["vehicle_speed_mps"],
                               rtol=2e-4, atol=1e-4)
    assert grippy.summary["energy_balance_residual"] < 1e-5
    # the traction it passes is the force the vehicle needs: m a + road load
    assert np.nanmax(grippy["tire_traction_coefficient"]) < 1.5


@pytest.mark.parametrize(("sets", "key"), [
    (["vehicle.tire_friction=0.6", "vehicle.tire_slip_friction=0.7"],
     "vehicle.tire_slip_friction"),
    (["vehicle.tire_friction=0.6", "vehicle.cg_height=20 in"], "vehicle.cg_height"),
    (["vehicle.cg_height=20 in", "vehicle.wheelbase=60 in"], "vehicle.cg_height"),
    (["vehicle.driven_load_share=0.6"], "vehicle.driven_load_share"),
    (["vehicle.tire_friction=0.6", "vehicle.driven_load_share=0"],
     "vehicle.driven_load_share"),
    (["vehicle.tire_friction=0.6", "vehicle.cg_height=20"], "vehicle.cg_height"),
])
def test_tyre_setup_errors_name_the_field(sets, key):
    with pytest.raises(SetupError) as caught:
        override_setup(rigid_tyre(cvtlab.example("baja-gx9-ch440")), sets)
    assert caught.value.key == key


def test_tyre_parameters_are_fittable_with_physical_bounds():
    from cvtlab.tuning.parameters import parameter, value_of

    setup = cvtlab.example("baja-gx9-ch440", ["vehicle.tire_friction=0.7", *TYRE])
    for key, low, high in (("vehicle.tire_friction", 0.2, 1.5),
                           ("vehicle.tire_slip_friction", 0.1, 1.5),
                           ("vehicle.driven_load_share", 0.3, 1.0),
                           ("vehicle.cg_height", 0.1, 1.0)):
        p = parameter(key)
        assert (p.low, p.high) == (low, high)
        assert p.low <= value_of(setup, key) <= p.high
    # a spinning tyre's friction starts from the peak when the setup leaves it out
    assert value_of(setup, "vehicle.tire_slip_friction") == 0.7
