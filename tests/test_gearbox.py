"""N-speed gearbox vs the CVT (thesis section 2.1.2, Figures 11-12).

Sources:
- thesis = <repo>/../shared/seed/000_70f30f007db9a2c1.txt, section 2.1.2 ("Why Snowmobiles
  Use CVTs"): a 4-speed gearbox climbs each gear line past the power peak and drops at
  each shift, "the engine spends very little time on the power peak", with "a delay
  between gears where there is no power being transferred"; the CVT holds the engine on
  the power peak through the shift.
- Closed forms for the synthetic drive (constant torque T, no road load, overall
  reduction G, wheel radius r, efficiency eta): drive force F = eta T G / r; slipping
  launch clutch: m_w dv/dt = F with m_w = m + J_wheel / r^2; locked:
  (m_w + eta J_e G^2 / r^2) dv/dt = F; so v(t) is piecewise linear and x(t) quadratic.
- Energy: engine work = kinetic energy (vehicle, wheels, engine) + road-load work +
  launch-clutch slip loss + synchronisation loss at the shifts + driveline losses.
- Baja example: bundled ``baja-gx9-ch440`` (Terps Racing 2024). Its inertias are the
  setup's; the engine side of the gearbox is taken as engine + primary inertia (the
  primary stands in for the flywheel and launch clutch: an assumption).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import cvtlab
from cvtlab.api import shift_curve
from cvtlab.errors import OutputError, SetupError, SolverError
from cvtlab.model import Drive, build_model
from cvtlab.results import Result
from cvtlab.solvers.gearbox import (
    Gearbox,
    GearboxRun,
    compare_cvt_gearbox,
    default_gearbox,
    simulate_gearbox,
)
from cvtlab.solvers.shift_curve import ShiftCurve


def cvt_model(setup):
    return build_model(setup).cvt


def drive_for(setup):
    return build_model(setup).drive()

RPM = math.pi / 30.0

# synthetic drive: constant 20 N m, no road load, lossless, 5:1 final drive, 0.3 m wheel
T0, REDUCTION, RADIUS, MASS, J_WHEEL = 20.0, 5.0, 0.3, 100.0, 0.9
M_W = MASS + J_WHEEL / RADIUS**2  # 110 kg


def synthetic_drive(**changes) -> Drive:
    fields = dict(
        engine_torque=lambda omega, throttle=1.0: throttle * T0 * np.ones_like(
            np.asarray(omega, dtype=float)),
        idle_speed=100.0, governed_speed=600.0, power_band=(300.0, 500.0),
        power_peak_speed=400.0, reduction=REDUCTION, wheel_radius=RADIUS, efficiency=1.0,
        road_load=lambda v: 0.0 * np.asarray(v, dtype=float))
    fields.update(changes)
    return Drive(**fields)


def run_synthetic(gearbox, *, inertia_engine=0.0, duration=10.0, dt=1e-3, drive=None):
    return simulate_gearbox(drive or synthetic_drive(), gearbox, inertia_engine=inertia_engine,
                            inertia_vehicle_at_wheel=J_WHEEL, mass=MASS, duration=duration,
                            dt=dt)


@pytest.fixture(scope="module")
def baja():
    # The Baja car before calibration (its hardware with the pre-calibration belt friction,
    # no dead zone, the sheet's torque, the team's rolling resistance and the 36.96 mm
    # helix radius): its shift curve holds the power peak as a tuned CVT should. The
    # calibrated example's curve rises ~800 rpm across the shift (a known model limitation,
    # README "Calibrate to your own vehicle"), which a gearbox comparison would only blur.
    setup = cvtlab.example("baja-gx9-ch440", overrides=[
        "belt.friction=0.5", "primary.deadzone=0 mm", "engine.torque_scale=1",
        "vehicle.rolling_resistance=0.02", "secondary.helix_radius=36.96 mm"])
    drive, curve = drive_for(setup), shift_curve(setup)
    inertias = dict(inertia_engine=setup.engine.inertia + setup.primary.inertia,
                    inertia_vehicle_at_wheel=setup.driveline.inertia, mass=setup.vehicle.mass)
    return setup, drive, curve, inertias


# --- analytic: constant torque, no road load -------------------------------------------

def test_single_gear_constant_force_is_exact():
    # J_e = 0: launch and locked phases share a = F / m_w, so v(t) = F t / m_w exactly.
    box = Gearbox((1.0,), shift_speed=550.0, launch_speed=400.0, efficiency=1.0)
    run = run_synthetic(box)
    a = T0 * REDUCTION / RADIUS / M_W
    t, v = run["time_s"], run["vehicle_speed_mps"]
    assert isinstance(run, GearboxRun) and isinstance(run, Result)
    np.testing.assert_allclose(v, a * t, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(run["distance_m"], 0.5 * a * t**2, rtol=1e-9, atol=1e-12)
    assert t[-1] == pytest.approx(10.0, abs=1e-12)
    assert np.all(np.diff(t) >= 0) and np.diff(t).max() <= 1e-3 + 1e-12
    # launch clutch holds 400 rad/s until the gear line G v / r reaches it
    v_lock = 400.0 * RADIUS / REDUCTION
    launch = run["phase"] == "launch"
    np.testing.assert_allclose(run["engine_speed_rpm"][launch], 400.0 / RPM, rtol=1e-12)
    assert v[launch].max() == pytest.approx(v_lock, rel=1e-12)
    locked = ~launch
    np.testing.assert_allclose(run["engine_speed_rpm"][locked] * RPM,
                               REDUCTION * v[locked] / RADIUS, rtol=1e-12)
    s = run.summary
    assert s["shifts"] == 0 and s["lock_up_vehicle_speed_mps"] == pytest.approx(v_lock)
    assert s["time_to_10_mps_s"] == pytest.approx(10.0 / a, rel=1e-9)
    assert s["time_to_20_mps_s"] == pytest.approx(20.0 / a, rel=1e-9)
    assert s["distance_at_10_s_m"] == pytest.approx(50.0 * a, rel=1e-9)
    assert s["top_vehicle_speed_mps"] == pytest.approx(10.0 * a, rel=1e-9)
    # in the band [300, 500] rad/s: launch (400) until omega = 500 at t = 500 r / (G a)
    assert s["time_in_power_band_s"] == pytest.approx(500 * RADIUS / (REDUCTION * a), abs=2e-3)
    assert s["power_band_share"] == pytest.approx(s["time_in_power_band_s"] / 10.0, rel=1e-12)
    # wheel power F v; mean until 99 % of the top speed (t = 9.9 s): F a t_top / 2
    force = T0 * REDUCTION / RADIUS
    np.testing.assert_allclose(run["wheel_power_kw"], force * v / 1e3, rtol=1e-12)
    assert s["mean_power_until_s"] == pytest.approx(9.9, rel=1e-9)
    assert s["mean_wheel_power_kw"] == pytest.approx(force * a * 9.9 / 2 / 1e3, rel=1e-6)


def test_engine_inertia_piecewise_analytic():
    # J_e > 0: launch at F / m_w, locked at F / (m_w + J_e G^2 / r^2).
    J_e, w_launch = 0.05, 400.0
    box = Gearbox((1.0,), shift_speed=550.0, launch_speed=w_launch, efficiency=1.0)
    run = run_synthetic(box, inertia_engine=J_e)
    force = T0 * REDUCTION / RADIUS
    a_launch, a_gear = force / M_W, force / (M_W + J_e * REDUCTION**2 / RADIUS**2)
    v_lock = w_launch * RADIUS / REDUCTION
    t_lock = v_lock / a_launch
    t = run["time_s"]
    expected = np.where(t <= t_lock, a_launch * t, v_lock + a_gear * (t - t_lock))
    np.testing.assert_allclose(run["vehicle_speed_mps"], expected, rtol=1e-9, atol=1e-12)
    # the engine's inertia takes its share: wheel force < F when locked, = F when slipping
    locked = run["phase"] == "gear"
    np.testing.assert_allclose(run["tractive_force_n"][locked], M_W * a_gear, rtol=1e-12)
    np.testing.assert_allclose(run["steady_wheel_power_kw"][locked],
                               force * run["vehicle_speed_mps"][locked] / 1e3, rtol=1e-12)


def test_two_gear_shift_timing_and_duration():
    # Upshift when the engine reaches shift_speed; no drive for shift_time; no road load,
    # so the vehicle speed is constant in the shift; then the second gear's line.
    J_e, w_launch, w_shift, shift_time = 0.05, 200.0, 450.0, 0.3
    box = Gearbox((2.0, 1.0), shift_speed=w_shift, shift_time=shift_time,
                  launch_speed=w_launch, efficiency=1.0)
    run = run_synthetic(box, inertia_engine=J_e)
    G1, G2 = 2.0 * REDUCTION, 1.0 * REDUCTION
    F1, F2 = T0 * G1 / RADIUS, T0 * G2 / RADIUS
    v_lock, v_up = w_launch * RADIUS / G1, w_shift * RADIUS / G1
    t_lock = v_lock * M_W / F1
    t_shift = t_lock + (v_up - v_lock) * (M_W + J_e * G1**2 / RADIUS**2) / F1
    assert run.summary["shifts"] == 1
    assert run.meta["shift_times_s"][0] == pytest.approx(t_shift, rel=1e-9)
    t, v, w = run["time_s"], run["vehicle_speed_mps"], run["engine_speed_rpm"] * RPM
    shift = run["phase"] == "shift"
    assert t[shift].min() == pytest.approx(t_shift, rel=1e-9)
    assert t[shift].max() - t[shift].min() == pytest.approx(shift_time, rel=1e-9)
    np.testing.assert_allclose(v[shift], v_up, rtol=1e-9)
    assert np.all(run["gear"][shift] == 0) and np.all(run["engine_power_kw"][shift] == 0)
    assert np.all(run["wheel_power_kw"][shift] == 0)
    # engine falls from the shift speed onto the 2nd-gear line (clutch synchronises)
    assert w[shift][0] == pytest.approx(w_shift, rel=1e-12)
    assert w[shift][-1] == pytest.approx(G2 * v_up / RADIUS, rel=1e-9)
    assert np.all(np.diff(w[shift]) <= 1e-9)
    second = run["gear"] == 2
    a2 = F2 / (M_W + J_e * G2**2 / RADIUS**2)
    np.testing.assert_allclose(v[second], v_up + a2 * (t[second] - t_shift - shift_time),
                               rtol=1e-9)
    assert set(np.unique(run["gear"])) == {0, 1, 2}


def test_drag_limited_run_matches_tanh_and_settles():
    # J_e = 0 and F_road = c v^2: m_w dv/dt = F - c v^2 in launch and gear alike, so
    # v(t) = v_top tanh(t c v_top / m_w), v_top = sqrt(F / c); the single (top) gear never
    # upshifts; once v is steady to machine precision the rest of the run is filled.
    c = 0.5
    drive = synthetic_drive(road_load=lambda v: c * np.asarray(v, dtype=float) ** 2)
    box = Gearbox((1.0,), shift_speed=550.0, launch_speed=100.0, efficiency=1.0)
    run = run_synthetic(box, drive=drive, duration=400.0)
    v_top = math.sqrt(T0 * REDUCTION / RADIUS / c)
    t, v = run["time_s"], run["vehicle_speed_mps"]
    np.testing.assert_allclose(v, v_top * np.tanh(t * c * v_top / M_W), rtol=1e-7, atol=1e-9)
    assert v[-1] == pytest.approx(v_top, rel=1e-7)
    assert run.summary["shifts"] == 0 and t[-1] == 400.0
    assert run.summary["top_vehicle_speed_mps"] == pytest.approx(v_top, rel=1e-7)
    steady = t > 300.0
    assert np.all(v[steady] == v[-1])
    np.testing.assert_allclose(np.diff(run["distance_m"][steady]),
                               v[-1] * np.diff(t[steady]), rtol=1e-9)
    np.testing.assert_allclose(run["road_load_n"], c * v**2, rtol=1e-12)


# --- energy -------------------------------------------------------------------------------

def energy_terms(run, gearbox, drive, J_e, J_w, mass):
    """Each energy term from the run's columns (trapezoid in time), J."""
    t, v = run["time_s"], run["vehicle_speed_mps"]
    w = run["engine_speed_rpm"] * RPM
    r, eta = drive.wheel_radius, gearbox.efficiency * drive.efficiency
    G1 = gearbox.ratios[0] * drive.reduction
    engine = np.trapezoid(run["engine_power_kw"] * 1e3, t)
    road = np.trapezoid(run["road_load_n"] * v, t)
    launch = run["phase"] == "launch"
    slip = np.trapezoid(np.where(launch, run["engine_power_kw"] * 1e3 * (1 - G1 * v / r / w),
                                 0.0), t)
    driveline = np.trapezoid(run["wheel_power_kw"] * 1e3 * (1 / eta - 1), t)
    shift = (run["phase"] == "shift").astype(int)
    starts = np.flatnonzero(np.diff(shift) == 1) + 1
    ends = np.flatnonzero(np.diff(shift) == -1)
    sync = sum(0.5 * J_e * (w[a] ** 2 - w[b] ** 2) for a, b in zip(starts, ends, strict=True))
    w_launch = gearbox.launch_speed or drive.power_peak_speed
    kinetic = (0.5 * (mass + J_w / r**2) * v[-1] ** 2
               + 0.5 * J_e * (w[-1] ** 2 - w_launch**2))
    return engine, kinetic, road, slip, sync, driveline


@pytest.mark.parametrize("efficiency", [1.0, 0.95])
def test_energy_balance_baja(baja, efficiency):
    # engine work = KE + road-load work + slip + shift synchronisation + driveline losses
    setup, drive, curve, inertias = baja
    drive = dataclasses.replace(drive, efficiency=1.0) if efficiency == 1.0 else drive
    box = default_gearbox(drive, curve.meta["ratio_low"], curve.meta["ratio_high"],
                          efficiency=efficiency)
    run = simulate_gearbox(drive, box, duration=12.0, **inertias)
    assert run.summary["shifts"] == 3 and run["phase"][-1] == "gear"
    engine, kinetic, road, slip, sync, driveline = energy_terms(
        run, box, drive, inertias["inertia_engine"], inertias["inertia_vehicle_at_wheel"],
        inertias["mass"])
    assert slip > 0 and sync > 0 and road > 0
    assert (driveline > 0) == (efficiency < 1.0)
    total = kinetic + road + slip + sync + driveline
    print(f"\nenergy (eta_gearbox={efficiency}): engine {engine / 1e3:.2f} kJ = KE "
          f"{kinetic / 1e3:.2f} + road {road / 1e3:.2f} + slip {slip / 1e3:.2f} + shifts "
          f"{sync / 1e3:.3f} + driveline {driveline / 1e3:.2f} (sum {total / 1e3:.2f}) kJ")
    assert total == pytest.approx(engine, rel=5e-3)


# --- Baja: CVT vs 4-speed (thesis 2.1.2) ----------------------------------------------------

@pytest.mark.parametrize("efficiency", [0.95, 1.0])
def test_baja_gearbox_misses_the_power_band_the_cvt_holds(baja, efficiency):
    # Thesis 2.1.2 / Figure 12: past launch the CVT holds the engine in the power band; the
    # 4-speed over-revs and drops below it at each shift. efficiency 1.0 is like for like
    # (the quasi-static CVT curve has no belt loss; both then have the driveline's 0.95).
    setup, drive, curve, inertias = baja
    box = default_gearbox(drive, curve.meta["ratio_low"], curve.meta["ratio_high"],
                          efficiency=efficiency)
    run = simulate_gearbox(drive, box, **inertias)
    cmp = compare_cvt_gearbox(curve, run)
    print(f"\nBaja, 4-speed efficiency {efficiency}: common range 0-"
          f"{cmp['common_top_speed_mps']:.2f} m/s, locked from "
          f"{cmp['locked_from_speed_mps']:.2f} m/s")
    for key in ("power_band_share", "mean_ground_power"):
        for suffix in ("", "_locked"):
            unit = "_kw" if key.endswith("power") else ""
            print(f"  {key}{suffix}: CVT {cmp[f'cvt_{key}{suffix}{unit}']:.4f}  gearbox "
                  f"{cmp[f'gearbox_{key}{suffix}{unit}']:.4f}")
    print(f"  gearbox time-based share {cmp['gearbox_power_band_share_time']:.3f}, "
          f"dynamic mean {cmp['gearbox_mean_wheel_power_dynamic_locked_kw']:.3f} kW (locked)")
    assert cmp["common_top_speed_mps"] == pytest.approx(
        curve.summary["top_vehicle_speed_mps"], rel=0.01)
    # the point of thesis 2.1.2, on the range where both transmissions are locked
    assert cmp["gearbox_power_band_share_locked"] < cmp["cvt_power_band_share_locked"] - 0.1
    assert cmp["gearbox_mean_ground_power_locked_kw"] < cmp["cvt_mean_ground_power_locked_kw"]
    assert cmp["gearbox_mean_wheel_power_dynamic_locked_kw"] < \
        cmp["gearbox_mean_ground_power_locked_kw"]
    # the gearbox leaves the band at every shift: below its low edge after each upshift
    w_after = [run["engine_speed_rpm"][np.searchsorted(run["time_s"], t + box.shift_time)]
               for t in run.meta["shift_times_s"]]
    assert len(w_after) == 3 and max(w_after) < curve.summary["power_band_low_rpm"]
    # the time share of a 30 s run is small: most of it is spent at top speed
    assert cmp["gearbox_power_band_share_time"] < 0.5
    assert cmp["cvt_power_band_share_full_range"] == curve.summary["power_band_share"]


def test_baja_summary(baja):
    setup, drive, curve, inertias = baja
    box = default_gearbox(drive, curve.meta["ratio_low"], curve.meta["ratio_high"])
    assert box.ratios[0] == pytest.approx(curve.meta["ratio_low"], rel=1e-12)
    assert box.ratios[-1] == pytest.approx(curve.meta["ratio_high"], rel=1e-12)
    steps = np.array(box.ratios[:-1]) / np.array(box.ratios[1:])
    np.testing.assert_allclose(steps, steps[0], rtol=1e-12)  # geometric
    assert box.shift_speed == pytest.approx(min(drive.power_band[1],
                                                0.99 * drive.governed_speed), rel=1e-12)
    assert box.launch_speed == pytest.approx(drive.power_peak_speed, rel=1e-12)
    run = simulate_gearbox(drive, box, duration=30.0, **inertias)
    s = run.summary
    assert s["shifts"] == 3
    assert s["time_to_20_mps_s"] is None  # top speed ~17.3 m/s (CVT: same high ratio)
    assert 0 < s["time_to_10_mps_s"] < 10
    assert s["top_vehicle_speed_mps"] == pytest.approx(curve.summary["top_vehicle_speed_mps"],
                                                       rel=0.01)
    assert s["distance_at_10_s_m"] == pytest.approx(
        np.interp(10.0, run["time_s"], run["distance_m"]), rel=1e-12)
    assert 0 < s["mean_wheel_power_kw"] < drive.engine_torque(
        drive.power_peak_speed, 1.0) * drive.power_peak_speed / 1e3


# --- validation and outputs ------------------------------------------------------------------

@pytest.mark.parametrize("changes, key", [
    (dict(ratios=(2.0, 3.0)), "ratios"),
    (dict(ratios=(2.0, 2.0)), "ratios"),
    (dict(ratios=(2.0, 0.0)), "ratios[1]"),
    (dict(ratios=()), "ratios"),
    (dict(ratios=3.0), "ratios"),
    (dict(shift_time=-0.1), "shift_time"),
    (dict(efficiency=1.2), "efficiency"),
    (dict(shift_speed=-5.0), "shift_speed"),
])
def test_gearbox_validation(changes, key):
    fields = dict(ratios=(3.0, 2.0, 1.0))
    fields.update(changes)
    with pytest.raises(SetupError) as info:
        Gearbox(**fields)
    assert info.value.key == key
    assert isinstance(info.value, ValueError)


def test_simulation_argument_errors():
    box = Gearbox((2.0, 1.0), shift_speed=300.0, launch_speed=400.0)
    # 300 rad/s = 2865 rpm, 400 rad/s = 3820 rpm: the message names both in rpm
    with pytest.raises(SetupError, match="above the launch speed, 3820 rpm") as info:
        run_synthetic(box)
    assert info.value.key == "shift_speed" and info.value.value == "2865 rpm"
    good = Gearbox((2.0, 1.0), shift_speed=450.0, launch_speed=200.0)
    for kwargs in (dict(mass=0.0), dict(dt=0.0), dict(duration=-1.0), dict(throttle=1.5),
                   dict(inertia_engine=-1.0)):
        args = dict(inertia_engine=0.0, inertia_vehicle_at_wheel=J_WHEEL, mass=MASS)
        args.update(kwargs)
        with pytest.raises(SetupError):
            simulate_gearbox(synthetic_drive(), good, **args)
    with pytest.raises(SetupError):
        default_gearbox(synthetic_drive(), 2.0, 1.0, gears=0)
    stuck = synthetic_drive(road_load=lambda v: 1e6 + 0.0 * np.asarray(v, dtype=float))
    with pytest.raises(SolverError, match="cannot move off"):
        run_synthetic(good, drive=stuck)


def test_compare_against_an_ideal_cvt_is_analytic():
    # An ideal CVT at the 400 rad/s peak over 0-40 m/s: all in the band, constant power.
    # The single-gear gearbox (J_e = 0, a = F / m_w): launch at 400 rad/s to 24 m/s, then
    # omega = G v / r in the band up to 30 m/s: share 30/40; mean ground power F 40 / 2.
    v = np.linspace(0.0, 40.0, 201)
    curve = ShiftCurve({"vehicle_speed_mps": v, "engine_speed_rpm": np.full_like(v, 400 / RPM),
                        "ground_power_kw": np.full_like(v, 8.0)},
                       summary={"power_band_low_rpm": 300 / RPM, "power_band_high_rpm": 500 / RPM,
                                "power_band_share": 1.0, "lock_up_vehicle_speed_mps": 0.0,
                                "top_vehicle_speed_mps": 40.0})
    box = Gearbox((1.0,), shift_speed=550.0, launch_speed=400.0, efficiency=1.0)
    run = run_synthetic(box, duration=15.0)
    cmp = compare_cvt_gearbox(curve, run)
    force = T0 * REDUCTION / RADIUS
    assert cmp["common_top_speed_mps"] == 40.0
    assert cmp["cvt_power_band_share"] == pytest.approx(1.0, abs=1e-12)
    assert cmp["gearbox_power_band_share"] == pytest.approx(0.75, abs=1e-3)
    assert cmp["cvt_mean_ground_power_kw"] == pytest.approx(8.0, rel=1e-12)
    assert cmp["gearbox_mean_ground_power_kw"] == pytest.approx(force * 20 / 1e3, rel=1e-6)
    # locked range from the gearbox's lock-up (24 m/s): in band 24-30 of 24-40
    assert cmp["locked_from_speed_mps"] == pytest.approx(24.0, rel=1e-12)
    assert cmp["gearbox_power_band_share_locked"] == pytest.approx(6 / 16, abs=1e-3)


def test_plot_and_exports(baja, tmp_path):
    setup, drive, curve, inertias = baja
    box = default_gearbox(drive, curve.meta["ratio_low"], curve.meta["ratio_high"])
    run = simulate_gearbox(drive, box, duration=8.0, **inertias)
    from cvtlab.plotting.gearbox import plot_gearbox
    from cvtlab.plotting.shift_curve import plot_shift_curve

    png, html = tmp_path / "gearbox.png", tmp_path / "gearbox.html"
    fig = plot_gearbox(run, png, curve=curve)
    assert len(fig.axes) == 2 and png.read_bytes()[:4] == b"\x89PNG"
    run.plot(html)
    assert "time_in_power_band_s" in html.read_text(encoding="utf-8")
    with pytest.raises(OutputError):
        plot_gearbox(run, tmp_path / "gearbox.pdf")
    assert not (tmp_path / "gearbox.pdf").exists()
    plot_shift_curve(curve, tmp_path / "overlay.png", overlays=[run], labels=["4-speed"])
    run.to_csv(tmp_path / "run.csv")
    header = (tmp_path / "run.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    for name in ("time_s", "vehicle_speed_mps", "engine_speed_rpm", "gear", "wheel_power_kw",
                 "engine_power_kw", "distance_m"):
        assert name in header
    assert '"shifts": 3' in run.to_json(include_columns=False)


def test_cli_gearbox(tmp_path, capsys):
    import json

    from cvtlab.cli.main import main

    plot = tmp_path / "gb.png"
    assert main(["gearbox", "baja-gx9-ch440", "--ratios", "3.9,2.4,1.5,0.82", "--json",
                 "--plot", str(plot)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["comparison"]["cvt_power_band_share_locked"] > \
        data["comparison"]["gearbox_power_band_share_locked"]
    assert plot.is_file()
    assert main(["gearbox", "baja-gx9-ch440", "--ratios", "3.9,fast"]) == 2
    assert main(["gearbox", "baja-gx9-ch440", "--ratios", "1.5,2.4"]) == 2
