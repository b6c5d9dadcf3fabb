"""Quasi-static shift curve: hand calculations, force balance, tuning directions, load cases.

Reference values: hand calculations written here; the Baja car's measured behaviour
(validation/terps-2024/README.md: engine holds about 3000 rpm through the shift); the
Polaris helix rule (validation/README.md case 4: a 2 deg helix step is worth ~250 rpm).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import cvtlab
from cvtlab.api import force_map, shift_curve
from cvtlab.cli.main import main
from cvtlab.model import build_model


def cvt_model(setup):
    return build_model(setup).cvt


def drive_for(setup):
    return build_model(setup).drive()

RPM = math.pi / 30.0


def curve_of(name, *overrides, **options):
    return shift_curve(cvtlab.example(name, overrides=list(overrides)), **options)


@pytest.fixture(scope="module")
def baja():
    return curve_of("baja-gx9-ch440")


@pytest.fixture(scope="module")
def thesis():
    return curve_of("thesis-arctic-cat-2004")


def test_point_mass_engagement_by_hand():
    # Point-mass flyweights, c.g. radius r(s) = r0 + k s: F_fw = n m w^2 r(s) k
    # (DESIGN.md, energy method). Engagement where F_fw = spring force at the low stop s0:
    # w = sqrt(F_spring(s0) / (n m r(s0) k)).
    setup = cvtlab.example("baja-gx9-ch440", overrides=[
        "primary.flyweight_model=point_mass", "primary.flyweight_radius_start=40 mm",
        "primary.flyweight_radius_end=56 mm", "primary.deadzone=0 mm"])
    model = cvt_model(setup)
    n, m = setup.primary.flyweight_count, setup.primary.flyweight_mass
    k = (0.056 - 0.040) / setup.primary.max_travel
    s0 = model.low_travel
    spring = setup.primary.spring_rate * (setup.primary.spring_free_length
                                          - setup.primary.spring_installed_length + s0)
    hand = math.sqrt(spring / (n * m * (0.040 + k * s0) * k))
    curve = shift_curve(setup)
    assert curve.summary["engagement_speed_rpm"] == pytest.approx(hand / RPM, rel=1e-6)
    # 4 x 134 g at 40 mm with k = 0.79 against 300 N of preload: about 1270 rpm
    assert hand / RPM == pytest.approx(1272, abs=5)


@pytest.mark.parametrize("name", ["baja-gx9-ch440", "thesis-arctic-cat-2004",
                                  "peer-reference-b"])
def test_force_balance_residual_at_every_solved_point(name):
    setup = cvtlab.example(name)
    curve = shift_curve(setup)
    shift = curve["phase"] == "shift"
    assert shift.sum() > 20
    assert np.max(np.abs(curve["force_residual"][shift])) <= 1e-8
    # independent re-evaluation of the balance through the model's own force laws
    model, drive = cvt_model(setup), drive_for(setup)
    omega = curve["engine_speed_rpm"][shift] * RPM
    travel = curve["primary_travel_mm"][shift] * 1e-3
    available = model.primary_available(omega, travel)
    required = model.primary_required(drive.engine_torque(omega), omega, travel)
    assert np.max(np.abs(available - required) / available) <= 1e-8


@pytest.mark.parametrize("name", ["baja-gx9-ch440", "thesis-arctic-cat-2004",
                                  "peer-reference-b"])
def test_ratio_monotone_in_speed(name):
    curve = curve_of(name)
    moving = curve["vehicle_speed_mps"] > 0
    assert np.all(np.diff(curve["cvt_ratio"][moving]) <= 1e-12)


def test_baja_held_shift_speed_matches_measured(baja):
    # validation/terps-2024/README.md: "the engine then holds about 3000 rpm" (before any
    # fitting; the tolerance is 150 rpm)
    assert baja.summary["held_shift_speed_rpm"] == pytest.approx(3000, abs=150)


def test_lower_helix_angle_raises_shift_rpm():
    base = curve_of("baja-gx9-ch440").summary
    steeper = curve_of("baja-gx9-ch440", "secondary.helix_angle=34 deg").summary
    assert steeper["held_shift_speed_rpm"] > base["held_shift_speed_rpm"]
    assert steeper["shift_out_speed_rpm"] > base["shift_out_speed_rpm"]


def test_polaris_helix_rule_direction_and_magnitude():
    # validation/README.md case 4: one 2 deg helix step ~ 250 rpm, lower angle = higher
    # rpm. Direction must hold; magnitude within an order of magnitude (25..2500 rpm). The
    # thesis example as shipped ends its shift on the governor (17 s of it), where the
    # governor, not the helix, holds the rpm; with 70 g weights it shifts below it.
    heavier = "primary.flyweight_mass=70 g"
    base = curve_of("thesis-arctic-cat-2004", heavier)
    lower = curve_of("thesis-arctic-cat-2004", heavier, "secondary.helix_angle=44 deg")
    assert base.summary["held_shift_on_governor_s"] == 0.0
    for key in ("held_shift_speed_rpm", "shift_out_speed_rpm"):
        change = lower.summary[key] - base.summary[key]
        assert 25 <= change <= 2500, (key, change)


def test_heavier_flyweights_lower_shift_rpm(baja):
    heavy = curve_of("baja-gx9-ch440", "primary.flyweight_mass=150 g").summary
    assert heavy["held_shift_speed_rpm"] < baja.summary["held_shift_speed_rpm"]
    assert heavy["engagement_speed_rpm"] < baja.summary["engagement_speed_rpm"]


def test_stiffer_primary_spring_raises_engagement(baja):
    stiff = curve_of("baja-gx9-ch440", "primary.spring_rate=80 lbf/in").summary
    assert stiff["engagement_speed_rpm"] > baja.summary["engagement_speed_rpm"]
    # eq 15 pretension scales with the rate, engagement with its square root
    ratio = stiff["engagement_speed_rpm"] / baja.summary["engagement_speed_rpm"]
    assert ratio == pytest.approx(math.sqrt(80 / 60), rel=0.02)


def test_heavier_load_backshifts():
    # steady speed: the belt carries the road load, so a grade or payload raises the
    # torque through the helix and the ratio moves back toward low at the same speed
    setup = cvtlab.example("baja-gx9-ch440")
    flat = shift_curve(setup, mode="steady")
    hill = shift_curve(setup, mode="steady", grade=math.atan(0.10), extra_mass=50.0)
    speeds = np.linspace(6.0, 12.0, 7)

    def ratio_at(curve):
        v = curve["vehicle_speed_mps"]
        return np.interp(speeds, v[v > 0], curve["cvt_ratio"][v > 0])

    assert np.all(ratio_at(hill) >= ratio_at(flat) - 1e-12)
    assert np.any(ratio_at(hill) > ratio_at(flat) + 0.01)
    # full throttle: the top speed on a grade is reached lower in the ratio range
    steep = shift_curve(setup, grade=math.atan(0.15))
    assert steep.summary["ratio_at_top_speed"] > flat.summary["ratio_at_top_speed"]
    assert steep.summary["top_vehicle_speed_mps"] < flat.summary["top_vehicle_speed_mps"]


def test_upshift_backshift_hysteresis_from_helix_friction(thesis):
    # helix button friction (thesis 2.2.3: ~10 %): opening needs more clamp than closing
    down = curve_of("thesis-arctic-cat-2004", direction="down")
    assert down.summary["shift_out_speed_rpm"] < thesis.summary["shift_out_speed_rpm"]
    frictionless_up = curve_of("thesis-arctic-cat-2004", "secondary.helix_friction=0")
    frictionless_down = curve_of("thesis-arctic-cat-2004", "secondary.helix_friction=0",
                                 direction="down")
    assert frictionless_up["engine_speed_rpm"] == pytest.approx(
        frictionless_down["engine_speed_rpm"], rel=1e-12)


def test_powder_snow_slows_the_sled(thesis):
    powder = curve_of("thesis-arctic-cat-2004", snow_condition="powder")
    assert powder.summary["top_vehicle_speed_mps"] < thesis.summary["top_vehicle_speed_mps"]


def test_phases_in_order(baja):
    order = {name: i for i, name in enumerate(("free", "slip", "low", "shift", "overdrive",
                                               "governor"))}
    ranks = [order[p] for p in baja["phase"] if p != "governor"]
    assert ranks == sorted(ranks)
    assert baja["phase"][0] == "free" and baja["vehicle_speed_mps"][0] == 0


def test_top_speed_is_where_traction_meets_road_load(baja):
    last = -1
    assert baja["tractive_force_n"][last] == pytest.approx(baja["road_load_n"][last], rel=1e-6)


def test_force_map_balance_matches_shift_curve():
    setup = cvtlab.example("peer-reference-b")
    curve = shift_curve(setup)
    shift = curve["phase"] == "shift"
    rpm = float(np.median(curve["engine_speed_rpm"][shift]))
    fmap = force_map(setup, [rpm * RPM])
    travel = fmap.summary[f"balance_travel_{rpm:.0f}rpm_mm"]
    # the curve is at that engine speed somewhere in the shift: the travel there
    index = np.argmin(np.abs(curve["engine_speed_rpm"][shift] - rpm))
    assert travel == pytest.approx(curve["primary_travel_mm"][shift][index], abs=0.2)


def test_creep_closure_needs_more_primary_clamp():
    # Euler/capstan creep: the primary's idle arc carries the tight tension, so it needs
    # more clamp than the uniform closure for the same state: the shift rpm is higher
    uniform = curve_of("peer-reference-b").summary
    creep = curve_of("peer-reference-b", "belt.thrust_model=creep").summary
    assert creep["held_shift_speed_rpm"] > uniform["held_shift_speed_rpm"]


def test_cli_shift_curve_json_and_files(tmp_path, capsys):
    plot, fmap, belt, csv = (tmp_path / n for n in ("c.png", "f.html", "b.png", "c.csv"))
    assert main(["shift-curve", "baja-gx9-ch440", "--json", "--plot", str(plot),
                 "--force-map", str(fmap), "--belt-plot", str(belt), "--csv", str(csv)]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("engagement_speed_rpm", "held_shift_speed_rpm", "shift_out_vehicle_speed_mps",
                "top_vehicle_speed_mps"):
        assert key in data["summary"]
    assert len(data["points"]) > 100 and "engine_speed_rpm" in data["points"][0]
    assert all(p.is_file() and p.stat().st_size > 1000 for p in (plot, fmap, belt, csv))
    assert main(["shift-curve", "baja-gx9-ch440", "--throttle", "80 %", "--grade", "5 %"]) == 0
    assert main(["shift-curve", "baja-gx9-ch440", "--throttle", "1.5"]) == 2
    assert main(["shift-curve", "baja-gx9-ch440", "--grade", "5 kg"]) == 2


def test_cli_compare(tmp_path, capsys):
    plot = tmp_path / "cmp.png"
    assert main(["compare", "baja-gx9-ch440", "--set-b", "secondary.helix_angle=34 deg",
                 "--json", "--plot", str(plot)]) == 0
    data = json.loads(capsys.readouterr().out)
    held = next(r for r in data["metrics"] if r["metric"] == "held_shift_speed_rpm")
    assert held["differences"][0] > 0
    assert plot.is_file()
    assert main(["compare", "baja-gx9-ch440"]) == 2


def test_two_point_spring_rating(tmp_path, write_setup, thesis_document):
    # validation/README.md case 4: Polaris drive spring 120 lbf at 2.50 in, 300 lbf at
    # 1.19 in: rate (300 - 120) / (2.50 - 1.19) = 137.4 lbf/in
    primary = thesis_document["primary"]
    del primary["spring_rate"], primary["spring_free_length"]
    primary["spring_points"] = [{"length": "2.50 in", "force": "120 lbf"},
                                {"length": "1.19 in", "force": "300 lbf"}]
    setup = cvtlab.load_setup(write_setup(thesis_document))
    lbf, inch = 4.4482216152605, 0.0254
    installed = setup.primary.spring_installed_length
    assert setup.primary.spring_force(installed - 2.5 * inch) == pytest.approx(120 * lbf,
                                                                             rel=1e-12)
    slope = (setup.primary.spring_force(0.01) - setup.primary.spring_force(0.0)) / 0.01
    assert slope / (lbf / inch) == pytest.approx(180 / 1.31, rel=1e-9)
    # a progressive third point stiffens the end of the travel
    primary["spring_points"].append({"length": "0.9 in", "force": "420 lbf"})
    progressive = cvtlab.load_setup(write_setup(thesis_document))
    end = installed - 1.0 * inch
    assert progressive.primary.spring_force(end) > setup.primary.spring_force(end)
    primary["spring_rate"] = "100 lbf/in"
    with pytest.raises(cvtlab.SetupError, match="not both"):
        cvtlab.load_setup(write_setup(thesis_document))


def test_sheave_friction_widens_the_hysteresis():
    up = curve_of("peer-reference-b", "primary.sheave_friction=20 lbf").summary
    base = curve_of("peer-reference-b").summary
    down = curve_of("peer-reference-b", "primary.sheave_friction=20 lbf",
                    direction="down").summary
    assert up["held_shift_speed_rpm"] > base["held_shift_speed_rpm"] > \
        down["held_shift_speed_rpm"]


@pytest.mark.parametrize("name", ["baja-gx9-ch440", "peer-reference-b",
                                  "thesis-arctic-cat-2004"])
def test_shift_travel_matches_a_tight_reference_solve(name):
    """The primary travel at every shifting point is the balance to the stated tolerance
    (1e-12 m, i.e. 1e-9 mm) of brentq at machine precision on the same force laws; where
    the balance has a single sign change on the bracket the two find the same root."""
    from scipy.optimize import brentq

    from cvtlab.solvers.shift_curve import TRAVEL_TOLERANCE

    setup = cvtlab.example(name)
    curve = shift_curve(setup)
    model, drive = cvt_model(setup), drive_for(setup)
    shift = curve["phase"] == "shift"
    s0, s1 = model.low_travel, model.high_travel
    grid = np.linspace(s0, s1, 2001)
    checked = 0
    for v, found in zip(curve["vehicle_speed_mps"][shift], curve["primary_travel_mm"][shift],
                        strict=True):
        omega_s = float(drive.secondary_speed(v))

        def balance(s, omega_s=omega_s):
            omega = model.ratio_at(s) * omega_s
            return model.residual(omega, s, np.maximum(drive.engine_torque(omega), 0.0))

        if np.count_nonzero(np.diff(np.sign(balance(grid)))) != 1:
            continue  # more than one balance on the travel: either is a root
        reference = brentq(lambda s: float(balance(s)), s0, s1, xtol=1e-16, rtol=1e-15)
        assert abs(found * 1e-3 - reference) <= TRAVEL_TOLERANCE[1] + 1e-15 * reference
        checked += 1
    assert checked >= 0.8 * shift.sum()
