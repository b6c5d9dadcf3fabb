"""Time-domain simulation (fidelity rung 4): physics invariants, the ladder, scenarios.

Sources and references:
- DESIGN.md "Physics: Dynamics, Losses" and the fidelity ladder ("a slow time-domain run must
  approach the quasi-static curve"; "engine work = kinetic energy + losses").
- <repo>/../shared/validation/terps-2024/README.md: the measured Baja launches ("belt grabs near
  2600-2700 rpm; the engine then holds about 3000 rpm while the ratio falls from about 3.7 to
  about 0.8 over ~5 s; the wheels reach about 300 rpm ~2.0 s after they start to turn").
  Printed next to the model, not asserted (calibration is a later issue).
- The fixed-ratio model (cvtlab.solvers.fixed_ratio, thesis section 3.2) is the reference for a
  locked belt at a fixed ratio.
Every tolerance is explicit. Timings are printed, never asserted (benchmarks/ measures them).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from conftest import baja_before_tyre

import cvtlab
from cvtlab.errors import SetupError, SolverError
from cvtlab.experiments import NAMED as SCENARIOS
from cvtlab.experiments import Experiment, Step
from cvtlab.model import Conditions, ModelOptions, build_model
from cvtlab.solvers.fixed_ratio import FixedRatioModel, simulate_fixed_ratio
from cvtlab.solvers.simulate import SimulationResult, SolverOptions
from cvtlab.solvers.simulate_pieces import FastPieces

MODEL_KEYS = {"shift_model", "sheave_damping", "sheave_mass", "shift_time_constant",
              "fixed_travel", "belt_slip", "idle_control", "engine_torque"}
SOLVER_KEYS = {"rtol", "atol", "method", "output_step", "pieces"}


def _split(options):
    model = ModelOptions(**{k: options.pop(k) for k in list(options) if k in MODEL_KEYS})
    solver = SolverOptions(**{k: options.pop(k) for k in list(options) if k in SOLVER_KEYS})
    return model, solver


def simulate(setup, *, duration=30.0, grade=None, throttle=1.0, extra_mass=0.0,
             extra_inertia=0.0, **options):
    """One step at a constant throttle, through the facade (model and solver options
    apart)."""
    model, solver = _split(options)
    assert not options, options
    experiment = Experiment([Step(duration=duration, throttle=throttle, grade=grade)],
                            extra_mass=extra_mass, extra_inertia=extra_inertia)
    return cvtlab.simulate(setup, experiment, model_options=model, solver_options=solver)


def run_scenario(setup, name, **arguments):
    """A named experiment through the facade."""
    model, solver = _split(arguments)
    return cvtlab.simulate(setup, name, model_options=model, solver_options=solver,
                           **arguments)

RPM = math.pi / 30.0
EXAMPLES = ("baja-gx9-ch440", "peer-reference-b", "thesis-arctic-cat-2004")
DEG = math.pi / 180.0

# Tolerances
ENERGY_TOLERANCE = 5e-3  # relative energy-balance residual (the brief: < 0.5 %)
PIECES_TOLERANCE = 1e-9  # fast scalar pieces vs CvtModel / Drive methods, relative
LBF = 4.4482216152605  # N
QUASI_STATIC_TOLERANCE = 0.01  # engine rpm, slow run vs quasi-static shift curve
FIXED_RATIO_TOLERANCE = 1e-6  # driver speed, locked fixed ratio vs simulate_fixed_ratio
CONVERGENCE_TOLERANCE = 1e-3  # speed at 5 s, tolerances halved


@pytest.fixture(scope="module")
def baja():
    return cvtlab.example("baja-gx9-ch440")


@pytest.fixture(scope="module")
def baja_launch(baja):
    return simulate(baja, duration=30.0)


def _variants():
    """The examples plus closures and helices the examples do not exercise."""
    setups = {name: cvtlab.example(name) for name in EXAMPLES}
    baja = setups["baja-gx9-ch440"]
    setups["baja-creep"] = baja.replace(belt=dataclasses.replace(baja.belt, thrust_model="creep"))
    secondary = dataclasses.replace(
        baja.secondary, helix_angle=None, helix_segments=((40 * DEG, 0.006), (33 * DEG, None)),
        helix_transition=0.002, helix_friction=0.08)
    setups["baja-multi-helix"] = baja.replace(secondary=secondary)
    setups["baja-sheave-friction"] = baja.replace(primary=dataclasses.replace(
        baja.primary, sheave_friction=20 * LBF))
    thesis = setups["thesis-arctic-cat-2004"]
    setups["thesis-creep"] = thesis.replace(belt=dataclasses.replace(thesis.belt,
                                                                     thrust_model="creep"))
    return setups


VARIANTS = _variants()


def _close(a, b, tol=PIECES_TOLERANCE, floor=1e-12):
    return abs(a - b) <= tol * max(abs(a), abs(b)) + floor


# --------------------------------------------------------------------------------------------
# the fast path equals the modular one


@pytest.mark.parametrize("name", list(VARIANTS))
def test_fast_pieces_equal_cvt_model_methods(name):
    setup = VARIANTS[name]
    built = build_model(setup)
    model, drive = built.cvt, built.drive()
    fast = FastPieces(built, [Conditions()])
    rng = np.random.default_rng(7)
    span = model.high_travel - model.low_travel
    travel = rng.uniform(model.low_travel - 0.02 * span, model.high_travel + 0.02 * span, 300)
    travel[:3] = (model.low_travel, model.high_travel, model.travel[17])  # nodes and ends
    omega = rng.uniform(0.0, 1.1 * setup.engine.top_speed, travel.size)
    torque = rng.uniform(-5.0, 1.5 * float(np.max(drive.engine_torque(omega))), travel.size)
    direction = rng.choice([-1, 1], travel.size)
    for s, w, tau, d in zip(travel, omega, torque, direction, strict=True):
        s, w, tau, d = float(s), float(w), float(tau), int(d)
        geo = fast.at(s)
        expected = [float(v) for v in model.geometry_at(s)]
        got = [geo[0], geo[1], geo[2], geo[3], geo[4], geo[1] / geo[0]]
        assert all(_close(a, b) for a, b in zip(got, expected, strict=True)), (s, got, expected)
        assert _close(geo[5], float(model.at(model.flyweight_coefficient, s)))
        assert _close(geo[7], float(model.at(model.flyweight_inertia, s)))
        assert _close(fast.available(w, s, geo), float(model.primary_available(w, s)),
                      floor=1e-9)
        cap = 2 * model.belt_friction * geo[0] * max(fast.available(w, s, geo), 0.0) / math.cos(
            model.primary_half_angle)
        assert _close(cap, float(model.primary_capacity(w, s)), floor=1e-9)
        assert _close(fast.secondary_clamp(tau * geo[1] / geo[0], s, d, geo),
                      float(model.secondary_clamp(tau * geo[1] / geo[0], s, d)))
        assert _close(fast.required(tau, w, s, d, geo),
                      float(model.sheave_force_required(tau, w, s, d))), (s, w, tau, d)
        linear = fast.required_linear(w, s, d, geo)
        if linear is not None:  # the exact linear form of the uniform closure
            assert _close(linear[0] + linear[1] * max(tau, 0.0),
                          float(model.sheave_force_required(tau, w, s, d)), tol=1e-12,
                          floor=1e-9)
        # the open-throttle table with a lagging governor (the run cuts it at the
        # governor's lagged speed), else the drive's governed one
        expected = (float(built.engine.open_torque(w, 0.7))
                    if built.engine.governor_time_constant > 0.0
                    else float(drive.engine_torque(w, 0.7)))
        assert _close(fast.engine_torque(w, 0.7), expected)
    for v in (0.0, 0.01, 0.3, 5.0, 17.0, 40.0):
        assert _close(fast.road_load(v, 0), float(drive.road_load(np.asarray(v)))), v


def test_fast_pieces_slopes_are_the_table_segments():
    setup = VARIANTS["baja-gx9-ch440"]
    built = build_model(setup)
    model = built.cvt
    fast = FastPieces(built, [Conditions(grade=0.0)])
    k = 100
    s = float(0.3 * model.travel[k] + 0.7 * model.travel[k + 1])
    h = float(model.travel[k + 1] - model.travel[k])
    geo = fast.at(s)
    for index, table in ((8, model.primary_radius), (9, model.secondary_radius),
                         (10, model.flyweight_inertia)):
        assert _close(geo[index], float((table[k + 1] - table[k]) / h), tol=1e-9)


def test_modular_path_reproduces_the_fast_run(baja):
    fast = simulate(baja, duration=3.0)
    slow = simulate(baja, duration=3.0, pieces="model")
    # to 1e-5 of the column: the two pieces' force laws agree to ~1e-12, but the launch's
    # sheave dwells on the ramp's corner (ratio 3.0) while the tyres spin, a near-balance that
    # amplifies that to ~5e-6 of the engine speed by 0.6 s (measured on the shipped car)
    for column in ("engine_speed_rpm", "vehicle_speed_mps", "sheave_travel_mm"):
        a, b = fast[column], slow[column]
        assert np.max(np.abs(a - b)) <= 1e-5 * np.max(np.abs(a)), column
    print(f"\nfast path {fast.summary['wall_time_s']:.3f} s, CvtModel methods "
          f"{slow.summary['wall_time_s']:.3f} s for a 3 s launch")


# --------------------------------------------------------------------------------------------
# invariants


def test_energy_balance_baja_launch(baja_launch):
    s = baja_launch.summary
    print(f"\nBaja 30 s launch energy: engine {s['engine_work_j']:.0f} J = KE "
          f"{s['kinetic_energy_j']:.0f} + road {s['road_work_j']:.0f} + slip "
          f"{s['slip_energy_j']:.0f} + driveline {s['driveline_loss_j']:.0f} + shift "
          f"{s['shift_work_j']:.1f}; residual {s['energy_balance_residual']:.2e}")
    assert s["energy_balance_residual"] < ENERGY_TOLERANCE
    assert s["slip_energy_j"] > 0 and s["driveline_loss_j"] > 0
    # the energy columns add up at every output point too
    r = baja_launch
    ke0 = r["kinetic_energy_j"][0]
    # the shipped Baja has a traction-limited tyre: its slip loss is a term of its own
    tyre_loss = r["tire_slip_loss_j"] if "tire_slip_loss_j" in r.columns else 0.0
    misfit = (r["engine_work_j"] - (r["kinetic_energy_j"] - ke0) - r["road_work_j"]
              - r["slip_loss_j"] - r["driveline_loss_j"] - r["shift_work_j"] - tyre_loss)
    assert np.max(np.abs(misfit[1:]) / r["engine_work_j"][1:]) < ENERGY_TOLERANCE


@pytest.mark.parametrize("options", [dict(shift_model="lag"), dict(shift_model="quasi_static"),
                                     dict(sheave_mass=1.0), dict(grade=5 * DEG)],
                         ids=["lag", "quasi_static", "sheave-mass", "grade"])
@pytest.mark.parametrize("name", EXAMPLES)
def test_energy_balance_other_models(name, options):
    run = simulate(cvtlab.example(name), duration=12.0, **options)
    assert run.summary["energy_balance_residual"] < ENERGY_TOLERANCE
    assert run.summary["final_vehicle_speed_mps"] > 1.0


def test_energy_balance_with_helix_friction_and_creep_closure():
    for name in ("baja-multi-helix", "thesis-creep", "baja-creep"):
        run = simulate(VARIANTS[name], duration=10.0)
        assert run.summary["energy_balance_residual"] < ENERGY_TOLERANCE, name
        assert run["cvt_ratio"][-1] < run["cvt_ratio"][0], name


def test_convergence_halving_tolerances(baja):
    runs = [simulate(baja, duration=6.0, rtol=rtol) for rtol in (1e-6, 5e-7)]
    v5 = [float(np.interp(5.0, r["time_s"], r["vehicle_speed_mps"])) for r in runs]
    change = abs(v5[1] - v5[0]) / v5[0]
    print(f"\nspeed at 5 s: {v5[0]:.7f} vs {v5[1]:.7f} m/s (relative change {change:.1e})")
    assert change < CONVERGENCE_TOLERANCE


def test_locked_fixed_ratio_reproduces_the_fixed_ratio_model(baja):
    """Sheave held on a stop, ideal belt, constant torque: the thesis's Adams model."""
    model = build_model(baja).cvt
    for travel in (model.low_travel, model.high_travel):
        run = simulate(baja, duration=8.0, shift_model="fixed", fixed_travel=travel,
                       belt_slip=False, engine_torque=20.0, output_step=0.05, rtol=1e-10)
        r_p = float(model.at(model.primary_radius, travel))
        reference = simulate_fixed_ratio(FixedRatioModel(
            ratio=float(model.ratio_at(travel)),
            driver_inertia=baja.engine.inertia + baja.primary.inertia + float(
                model.at(model.flyweight_inertia, travel)),
            driven_inertia=build_model(baja).driven_inertia(), engine_torque=20.0,
            belt_mass=baja.belt.mass, primary_radius=r_p,
            driven_load=lambda w: _road_load_torque(baja, w)), 8.0, samples=161)
        expected = reference["driver_speed_rpm"]
        got = np.interp(reference["time_s"], run["time_s"], run["engine_speed_rpm"])
        error = np.max(np.abs(got - expected)[1:] / expected[1:])
        print(f"\nfixed ratio {float(model.ratio_at(travel)):.3f}: max driver-speed error "
              f"{error:.1e}")
        assert error < FIXED_RATIO_TOLERANCE
        assert np.all(run["belt_locked"] == 1)
        assert np.allclose(run["cvt_ratio"], float(model.ratio_at(travel)), rtol=1e-12)


@pytest.mark.parametrize("name", ["baja-gx9-ch440", "peer-reference-b", "baja-sheave-friction"])
def test_slow_launch_follows_the_quasi_static_accelerate_curve(name):
    """A launch 20x slower (inertia dyno drum at the wheels) follows the quasi-static
    ``accelerate`` curve (belt carries the engine torque; the engine holds its speed in the
    shift, so the engine's inertia torque vanishes) to 1 % in engine rpm; with the moving
    sheave's mass and sliding friction of the setup acting in both."""
    setup = VARIANTS[name]
    drum = 20 * build_model(setup).driven_inertia() * setup.driveline.reduction ** 2
    run = simulate(setup, duration=200.0, extra_inertia=drum, output_step=0.05)
    curve = cvtlab.shift_curve(setup, points=400)
    shift = curve["phase"] == "shift"
    v_q, w_q = curve["vehicle_speed_mps"][shift], curve["engine_speed_rpm"][shift]
    lo, hi = v_q.min(), v_q.max()
    v = run["vehicle_speed_mps"]
    inside = (run["belt_locked"] == 1) & (v > lo + 0.1 * (hi - lo)) & (v < hi - 0.1 * (hi - lo))
    assert inside.sum() > 100
    error = (run["engine_speed_rpm"][inside] - np.interp(v[inside], v_q, w_q)) / np.interp(
        v[inside], v_q, w_q)
    print(f"\n{name}: slow launch vs quasi-static shift curve, max |error| "
          f"{np.max(np.abs(error)) * 100:.3f} % over {inside.sum()} points")
    assert np.max(np.abs(error)) < QUASI_STATIC_TOLERANCE


def test_lag_model_shift_limited_by_the_belt_capacity(baja):
    """With the lag model the prescribed shift speed can need more torque than the belt
    holds: the belt then stays at zero slip at its capacity (mode ``limit``) and relocks."""
    # a weak belt (friction 0.5) on a lighter-loaded car, with a quick prescribed shift
    # (80 ms), leaves the belt short of capacity for a few milliseconds
    weak_belt = baja_before_tyre([
        "belt.friction=0.5", "vehicle.rolling_resistance=0.0519", "engine.torque_scale=0.894"])
    run = simulate(weak_belt, duration=8.0, shift_model="lag", shift_time_constant=0.08,
                   output_step=2e-4)
    transitions = run.meta["transitions"]
    windows = [(a["time_s"], b["time_s"])
               for a, b in zip(transitions, transitions[1:], strict=False) if "limit" in a["mode"]]
    assert windows
    t = run["time_s"]
    inside = np.zeros(t.size, bool)
    for start, stop in windows:
        inside |= (t > start) & (t < stop)
    assert inside.sum() > 5
    assert np.all(run["belt_locked"][inside] == 1)
    assert np.all(np.abs(run["slip_speed_mps"][inside]) < 1e-9)
    assert np.allclose(np.abs(run["belt_torque_nm"][inside]),
                       run["primary_capacity_nm"][inside], rtol=1e-9)
    assert run.summary["energy_balance_residual"] < ENERGY_TOLERANCE


def test_belt_lock_is_located_by_its_event(baja_launch):
    events = [(d["time_s"], d["event"]) for d in baja_launch.meta["transitions"]]
    kinds = [e for _, e in events]
    # the open clutch closes ("engage", the grab across its dead zone), then the belt locks
    assert kinds.index("engage") < kinds.index("lock")
    t_lock = dict((e, t) for t, e in reversed(events))["lock"]
    y = baja_launch.states_at([t_lock])[0][:, 0]
    model = build_model(baja_launch.setup).cvt
    slip = y[0] - float(model.ratio_at(y[2])) * y[1]
    assert abs(slip) < 1e-6 * y[0]  # slip speed zero at the event (rad/s)
    assert baja_launch.summary["lock_up_time_s"] == pytest.approx(t_lock)


# --------------------------------------------------------------------------------------------
# the Baja car against its measured runs (printed, sanity asserted)


def test_baja_launch_against_the_measured_runs(baja_launch):
    r, s = baja_launch, baja_launch.summary
    time_s, wheel = r["time_s"], r["wheel_speed_rpm"]
    start = s["vehicle_start_time_s"]
    reach = np.flatnonzero(wheel >= 300.0)
    t300 = float(time_s[reach[0]]) if reach.size else None
    moving = r["vehicle_speed_mps"] > 0.05
    shifting = (r["belt_locked"] == 1) & (r["cvt_ratio"] < r["cvt_ratio"][0] - 1e-6)
    print("\nBaja GX9 / CH440 launch (model | measured, validation/terps-2024):")
    print(f"  engagement (vehicle starts)   {s['engagement_speed_rpm']:7.0f} rpm at "
          f"{start:.3f} s | belt grabs near 2600-2700 rpm")
    print(f"  belt locks                    {s['lock_up_time_s']:7.3f} s, engine "
          f"{float(np.interp(s['lock_up_time_s'], time_s, r['engine_speed_rpm'])):.0f} rpm")
    print(f"  held shift speed              {s['held_shift_speed_rpm']:7.0f} rpm | about 3000 rpm")
    print(f"  ratio {r['cvt_ratio'][0]:.2f} -> {r['cvt_ratio'][-1]:.2f} from "
          f"{s['shift_out_time_s']:.2f} to {s['shift_end_time_s']:.2f} s | about 3.7 -> 0.8 "
          "over ~5 s")
    for t in (1.0, 2.0, 3.0):
        print(f"  wheel speed at {t:.0f} s             {np.interp(t, time_s, wheel):7.0f} rpm")
    print(f"  300 wheel rpm at               {t300:.2f} s, {t300 - start:.2f} s after the "
          "wheels start | ~2.0 s after they start to turn")
    print(f"  max belt slip speed            {s['max_slip_speed_mps']:.2f} m/s, slip energy "
          f"{s['slip_energy_j']:.0f} J")
    # sanity, not calibration
    assert moving.any() and shifting.any()
    assert baja_launch.setup.engine.idle_speed / RPM < s["engagement_speed_rpm"] < 3800
    assert 2000 < s["held_shift_speed_rpm"] < 3900
    assert r["cvt_ratio"][0] > 3.5 and r["cvt_ratio"][-1] < 1.0
    assert t300 is not None and s["slip_energy_j"] > 0
    assert s["energy_balance_residual"] < ENERGY_TOLERANCE
    assert np.all(np.diff(r["distance_m"]) >= -1e-12)


# --------------------------------------------------------------------------------------------
# result object and plots


def test_result_columns_grid_and_exports(baja_launch, tmp_path):
    r = baja_launch
    assert isinstance(r, SimulationResult)
    required = ("time_s engine_speed_rpm secondary_speed_rpm cvt_ratio sheave_travel_mm "
                "vehicle_speed_mps distance_m wheel_speed_rpm slip_speed_mps belt_locked "
                "primary_clamp_n secondary_clamp_n engine_power_kw ground_power_kw "
                "slip_loss_kw").split()
    assert set(required) <= set(r.column_names)
    assert np.allclose(np.diff(r["time_s"]), 0.01, rtol=0, atol=1e-9)
    assert r["time_s"][-1] == pytest.approx(30.0)
    for key in ("time_to_5_mps_s", "time_to_10_mps_s", "time_to_15_mps_s",
                "distance_at_1_s_m", "distance_at_10_s_m", "elapsed_time_s", "trap_speed_mps",
                "held_shift_speed_rpm", "engagement_speed_rpm", "max_slip_speed_mps",
                "slip_energy_j", "energy_balance_residual", "lock_up_time_s",
                "shift_out_time_s", "wall_time_s"):
        assert key in r.summary, key
    # time to 10 m/s lies where the output grid crosses it
    t10 = r.summary["time_to_10_mps_s"]
    assert np.interp(t10, r["time_s"], r["vehicle_speed_mps"]) == pytest.approx(10.0, abs=1e-3)
    assert np.all(r["primary_clamp_n"] >= 0) and set(np.unique(r["belt_locked"])) <= {0, 1}
    r.to_csv(tmp_path / "run.csv")
    document = json.loads(r.to_json(include_columns=False))
    assert document["summary"]["energy_balance_residual"] < ENERGY_TOLERANCE
    assert document["meta"]["transitions"][0]["event"] == "start"
    assert len(r.to_dataframe()) == len(r["time_s"])


def test_plot_png_and_html(baja, tmp_path):
    pytest.importorskip("matplotlib")
    run = run_scenario(baja, "launch", duration=8.0)
    fig = run.plot(tmp_path / "launch.png")
    assert (tmp_path / "launch.png").stat().st_size > 10_000
    assert len(fig.axes) >= 4
    run.plot(tmp_path / "launch.html", shift_curve=False)
    assert "<img" in (tmp_path / "launch.html").read_text()


# --------------------------------------------------------------------------------------------
# scenarios


def test_drag_stops_at_the_distance(baja):
    run = run_scenario(baja, "drag", distance="150 ft")
    s = run.summary
    assert run["distance_m"][-1] == pytest.approx(150 * 0.3048, rel=1e-9, abs=1e-6)
    assert s["elapsed_time_s"] == pytest.approx(run["time_s"][-1])
    assert s["trap_speed_mps"] == pytest.approx(run["vehicle_speed_mps"][-1])
    print(f"\nBaja 150 ft: {s['elapsed_time_s']:.2f} s, trap {s['trap_speed_mps']:.2f} m/s")
    longer = run_scenario(baja, "drag", distance=500 * 0.3048)
    assert longer.summary["elapsed_time_s"] > s["elapsed_time_s"]
    short = run_scenario(baja, "drag", distance=1000.0, duration=5.0)
    assert short.summary["elapsed_time_s"] is None


def test_hill_holds_the_vehicle_until_the_drive_beats_the_grade():
    # without the dead zone the clutch drags from its engagement speed on, so the hold
    # (vehicle at rest until the belt torque beats the grade) is what decides the start
    baja = cvtlab.example("baja-gx9-ch440", ["primary.deadzone=0 mm"])
    flat = run_scenario(baja, "launch", duration=6.0)
    hill = run_scenario(baja, "hill", grade="20 %", duration=6.0)
    assert hill.summary["vehicle_start_time_s"] > flat.summary["vehicle_start_time_s"]
    assert hill.summary["engagement_speed_rpm"] > flat.summary["engagement_speed_rpm"]
    held = hill["vehicle_held"] == 1
    assert held.any() and np.all(hill["vehicle_speed_mps"][held] == 0.0)
    assert hill["vehicle_speed_mps"][-1] < flat["vehicle_speed_mps"][-1]
    assert hill.summary["energy_balance_residual"] < ENERGY_TOLERANCE


def test_load_step_backshifts(baja):
    run = run_scenario(baja, "load_step", step_time=8.0, step_grade="20 %")
    s = run.summary
    print(f"\nBaja load step +20 % at 8 s: ratio {s['ratio_before_step']:.3f} -> "
          f"{s['ratio_after_step']:.3f}, engine {s['engine_speed_before_step_rpm']:.0f} -> "
          f"{s['engine_speed_after_step_rpm']:.0f} rpm")
    assert s["backshift"] > 0.05
    assert s["min_vehicle_speed_after_step_mps"] < s["vehicle_speed_before_step_mps"]
    assert s["energy_balance_residual"] < ENERGY_TOLERANCE


def test_cruise_holds_the_speed(baja):
    run = run_scenario(baja, "cruise", speed="20 mph", duration=30.0)
    s = run.summary
    assert s["cruise_speed_error_mps"] < 0.05
    assert 0.0 < s["cruise_throttle"] < 1.0
    assert s["energy_balance_residual"] < ENERGY_TOLERANCE


def test_throttle_table(baja):
    table = [(0.0, 0.0), (1.0, 0.0), (1.5, 1.0), (6.0, 1.0), (6.5, 0.2)]
    run = run_scenario(baja, "throttle", throttle_table=table, duration=12.0)
    assert run.summary["vehicle_start_time_s"] > 1.0  # idles until the throttle opens
    assert run["throttle"][np.searchsorted(run["time_s"], 3.0)] == pytest.approx(1.0)
    assert run["throttle"][-1] == pytest.approx(0.2, abs=1e-12)
    assert run.summary["energy_balance_residual"] < ENERGY_TOLERANCE


def test_scenario_errors(baja):
    with pytest.raises(SetupError, match="known: " + ", ".join(SCENARIOS)):
        run_scenario(baja, "wheelie")
    with pytest.raises(SetupError, match="throttle_table"):
        run_scenario(baja, "throttle")
    with pytest.raises(SetupError, match="speed"):
        run_scenario(baja, "cruise")
    with pytest.raises(SetupError, match="distance"):
        run_scenario(baja, "launch", distance=100.0)
    with pytest.raises(SetupError, match="shift_model"):
        run_scenario(baja, "launch", shift_model="telepathic")


# --------------------------------------------------------------------------------------------
# failures are reported


def test_a_failing_integration_raises_solver_error_with_the_time(baja):
    with pytest.raises(SolverError, match=r"t = [0-9.]+"):
        simulate(baja, duration=2.0, engine_torque=lambda w: 20.0 if w < 300 else math.nan)
    with pytest.raises(SolverError, match="right-hand side failed at t ="):
        simulate(baja, duration=2.0, engine_torque=lambda w: 20.0 if w < 300 else 1 / 0)


def test_bad_options(baja):
    with pytest.raises(SetupError):
        simulate(baja, duration=-1.0)
    with pytest.raises(SetupError):
        simulate(baja, throttle=1.5)
    with pytest.raises(SetupError):
        ModelOptions(sheave_damping=0.0)
    with pytest.raises(SetupError):
        simulate(baja, shift_model="lag", sheave_mass=1.0)


def test_moving_sheave_mass_and_friction_of_the_setup_act(baja):
    """A field that is read must act: the peer case's 1.0681 kg moving sheave is the time
    domain's sheave mass, and sliding friction raises the upshift rpm as it does in the shift
    curve."""
    from cvtlab import geometry

    peer = cvtlab.example("peer-reference-b")
    run = simulate(peer, duration=2.0)
    # the secondary's moving sheave (0.705141 kg) moves with the primary's through the
    # belt: a constant belt length gives theta_p dr_p + theta_s dr_s = 0, and each radius
    # moves 1 / (2 tan beta) per unit of its sheave's travel, so dx_s/ds = (tan b_s /
    # tan b_p) (theta_p / theta_s); the primary carries m_s (dx_s/ds)^2 (its mean here)
    cvt = build_model(peer).cvt
    theta_p, theta_s = geometry.wrap_angles(cvt.primary_radius, cvt.secondary_radius,
                                            peer.layout.center_distance)
    slope = (math.tan(peer.secondary.sheave_half_angle) / math.tan(
        peer.primary.sheave_half_angle)) * theta_p / theta_s
    expected = 1.0681 + 0.705141 * float(np.mean(slope**2))
    assert run.meta["sheave_mass_kg"] == pytest.approx(expected, rel=1e-3)
    assert simulate(peer, duration=2.0, sheave_mass=0.0).meta["sheave_mass_kg"] == 0.0
    rough = VARIANTS["baja-sheave-friction"]
    plain = simulate(baja, duration=6.0).summary["held_shift_speed_rpm"]
    rubbing = simulate(rough, duration=6.0).summary["held_shift_speed_rpm"]
    curve_plain = cvtlab.shift_curve(baja).summary["held_shift_speed_rpm"]
    curve_rubbing = cvtlab.shift_curve(rough).summary["held_shift_speed_rpm"]
    print(f"\n20 lbf sheave friction: held {plain:.0f} -> {rubbing:.0f} rpm in time, "
          f"{curve_plain:.0f} -> {curve_rubbing:.0f} rpm quasi-static")
    assert rubbing > plain + 10 and curve_rubbing > curve_plain + 10


def _road_load_torque(setup, driven_speed):
    """Road-load torque on the secondary shaft at its speed (the fixed-ratio reference's
    load): F r_w / (G eta) at v = omega_s r_w / G."""
    built = build_model(setup)
    speed = driven_speed / built.reduction * built.wheel_radius
    return float(built.road_load(speed)) * built.wheel_radius / (built.reduction
                                                                 * built.efficiency)


@pytest.mark.parametrize("shift_model, extra", [("force", {}), ("quasi_static", {}),
                                                ("fixed", {}), ("force", {"sheave_mass": 1.0})],
                         ids=["force", "quasi_static", "fixed", "sheave-mass"])
@pytest.mark.parametrize("name", list(VARIANTS))
def test_vectorised_output_equals_the_right_hand_side(name, shift_model, extra):
    """The output grid's columns (simulate_columns, numpy) equal the integrator's own
    right-hand side (SimulationModel.evaluate, floats) point by point, in every mode."""
    from cvtlab.solvers.simulate_columns import NAMES, segment_aux
    from cvtlab.solvers.simulate_model import SimulationModel

    built = build_model(VARIANTS[name], ModelOptions(shift_model=shift_model, **extra))
    experiment = Experiment([Step(duration=4.0), Step(duration=2.0, throttle=0.5,
                                                      grade_change="5 %")])
    run = cvtlab.simulate(built, experiment)
    model = SimulationModel(built, experiment)
    checked = 0
    for segment in run._segments:
        times = np.linspace(segment.t0, segment.t1, 5)
        states = segment.sol(times)
        vector = segment_aux(model, times, states, segment.mode)
        for i, (t, y) in enumerate(zip(times.tolist(), states.T.tolist(), strict=True)):
            aux = model.evaluate(t, y, segment.mode)[1]
            for key in NAMES:
                assert _close(vector[key][i], getattr(aux, key), tol=1e-9, floor=1e-9), (
                    key, segment.mode, t)
            checked += 1
    assert checked >= 10


def test_a_repeated_run_reuses_its_preparation_and_the_model_stays_plain_data():
    """A second run of the same built model and experiment reuses the prepared model (a
    sweep's warm launch spends nothing on it) and gives the same result; another experiment
    is prepared afresh; the memo goes with the model and is not part of its state."""
    import gc
    import weakref

    from cvtlab.solvers import simulate as simulate_module
    from cvtlab.solvers.simulate import simulate

    built = build_model(cvtlab.example("baja-gx9-ch440"))
    short, longer = Experiment.launch("1 s"), Experiment.launch("2 s")
    options = SolverOptions(compiled="reference")
    first = simulate(built, short, options)
    prepared = simulate_module._prepared(built, short, "reference", "fast")
    second = simulate(built, short, options)
    assert simulate_module._prepared(built, short, "reference", "fast")[1] is prepared[1]
    assert simulate_module._prepared(built, longer, "reference", "fast")[1] is not prepared[1]
    for name in first.columns:
        np.testing.assert_array_equal(first[name], second[name], err_msg=name)
    assert simulate_module.MEMO not in built.__getstate__()
    assert built == dataclasses.replace(built)
    reference = weakref.ref(built)
    del built, prepared, first, second
    gc.collect()
    assert reference() is None
