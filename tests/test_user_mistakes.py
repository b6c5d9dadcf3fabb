"""What a new user gets wrong, and what cvtlab must answer: a clear error (exit 2) naming
the file, the field and the value, or a warning where the answer is real but surprising;
never a traceback, a silent NaN or a half-written file.

Each test here failed before the fix it guards (the audit of a clean install driven through
every README command, ~220 bad inputs and 2,400 random valid setups).
"""

from __future__ import annotations

import dataclasses

import pytest

from cvtlab.cli.main import main
from cvtlab.errors import SolverError
from cvtlab.parts import SECTIONS
from cvtlab.parts.spec import part_fields
from cvtlab.units import example_unit

EXAMPLE = "baja-gx9-ch440"


def _quantity_fields():
    for section, cls in SECTIONS.items():
        for field in part_fields(cls):
            if field.metadata["kind"] == "quantity":
                yield section, field.name, field.metadata["dimension"]


QUANTITY_FIELDS = list(_quantity_fields())


def _run(argv, capsys):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# --- NaN and inf ------------------------------------------------------------------------------

@pytest.mark.parametrize("section, name, dimension", QUANTITY_FIELDS)
@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_every_quantity_field_rejects_non_finite_values(section, name, dimension, bad,
                                                        capsys):
    value = bad if dimension == "dimensionless" else f"{bad} {example_unit(dimension)}"
    code, out, err = _run(["check", EXAMPLE, "--set", f"{section}.{name}={value}"], capsys)
    assert code == 2, out
    assert f"{section}.{name}" in err and "finite" in err
    assert "Traceback" not in err


@pytest.mark.parametrize("text", ["reduction = nan", "reduction = inf", 'reduction = "nan"'])
def test_non_finite_number_in_a_setup_file(text, tmp_path, capsys):
    from cvtlab.examples import example_path

    source = example_path(EXAMPLE).read_text(encoding="utf-8")
    assert "reduction = 8.32" in source
    path = tmp_path / "car.toml"
    path.write_text(source.replace("reduction = 8.32", text), encoding="utf-8")
    (tmp_path / "kohler-ch440-baja.csv").write_text(
        (example_path(EXAMPLE).parent / "kohler-ch440-baja.csv").read_text())
    code, _, err = _run(["check", str(path)], capsys)
    assert code == 2
    assert "driveline.reduction" in err and "car.toml" in err and "finite" in err


# --- check runs the solvers' validation ----------------------------------------------------

@pytest.mark.parametrize("change, key", [({"kind": "spline"}, "primary.ramp[0].kind"),
                                         ({"length": "-5 mm"}, "primary.ramp[0].length")])
def test_check_rejects_what_the_solvers_reject(change, key, tmp_path, capsys):
    import tomllib

    from cvtlab.examples import example_path
    from cvtlab.io.toml_writer import dumps_toml

    document = tomllib.loads(example_path(EXAMPLE).read_text(encoding="utf-8"))
    document["primary"]["ramp"][0].update(change)
    path = tmp_path / "car.toml"
    path.write_text(dumps_toml(document), encoding="utf-8")
    (tmp_path / "kohler-ch440-baja.csv").write_text(
        (example_path(EXAMPLE).parent / "kohler-ch440-baja.csv").read_text())
    for command in ("check", "shift-curve", "simulate"):
        code, _, err = _run([command, str(path)], capsys)
        assert code == 2 and key in err and "car.toml" in err, (command, err)


def test_a_cg_angle_that_pushes_the_sheave_open_is_a_clear_error(capsys):
    for command in ("check", "shift-curve", "simulate"):
        code, _, err = _run([command, "thesis-arctic-cat-2004", "--set",
                             "primary.flyweight_cg_angle=-60 deg"], capsys)
        assert code == 2 and "primary.flyweight_cg_angle" in err and "-60 deg" in err
        assert "internal error" not in err


def test_cam_face_second_moment_acts():
    import cvtlab
    from cvtlab.api import shift_curve

    base = shift_curve(cvtlab.example("thesis-arctic-cat-2004")).summary
    # thesis 3.2.3 (SolidWorks): 0.12 lb, c.g. 0.71 in along the arm, 0.05 lb*in^2 about the
    # c.g.: about the pivot m d^2 + I_cg = 0.12 x 0.71^2 + 0.05 = 0.110 lb*in^2
    rigid = shift_curve(cvtlab.example("thesis-arctic-cat-2004", [
        "primary.flyweight_second_moment=0.110 lb*in^2"])).summary
    # the weight's own inertia adds to dJ/ds as it swings out: the engagement speed moves
    assert abs(rigid["engagement_speed_rpm"] - base["engagement_speed_rpm"]) > 50
    code = main(["check", "thesis-arctic-cat-2004", "--set",
                 "primary.flyweight_second_moment=0.02 lb*in^2"])
    assert code == 2  # less than m d^2: no rigid body


# --- logs --------------------------------------------------------------------------------------

@pytest.fixture
def logs(tmp_path):
    assert main(["example-logs", "-o", str(tmp_path / "logs")]) == 0
    return tmp_path / "logs"


def test_channel_flags_win_over_the_tunes_table(logs, capsys):
    capsys.readouterr()
    code, _, err = _run(["log-metrics", str(logs / "8-6-24-tune1-2.log"), "--engine", "NOPE"],
                        capsys)
    assert code == 2 and "NOPE" in err
    code, out, _ = _run(["log-metrics", str(logs / "8-6-24-tune1-2.log"), "--engine", "RPM3"],
                        capsys)
    assert code == 0 and "held shift" in out


def test_a_folder_is_not_a_log(logs, capsys):
    code, _, err = _run(["log-metrics", str(logs)], capsys)
    assert code == 2 and "is a folder" in err


def test_csv_without_units_says_how_to_give_them(tmp_path, capsys):
    path = tmp_path / "run.csv"
    path.write_text("t,rpm,wheel\n" + "".join(f"{k * 10},{2000 + 10 * k},{2 * k}\n"
                                               for k in range(300)))
    argv = ["log-metrics", str(path), "--map", "time=t,engine_speed=rpm,wheel_speed=wheel"]
    code, _, err = _run(argv, capsys)
    assert code == 2 and "--units" in err and "units=" in err
    code, out, err = _run(argv + ["--units", "time=ms,engine_speed=rpm,wheel_speed=rpm"],
                          capsys)
    assert code == 0, err


def test_warnings_are_lines_not_python_warnings(logs, capsys):
    code, _, err = _run(["log-metrics", str(logs / "8-6-24-tune1-2.log"), "--window",
                         "0,1000"], capsys)
    assert code == 0
    assert err.startswith("warning:") and "no launch found" in err
    assert "UserWarning" not in err and ".py:" not in err


# --- the same physics gives the same answer ----------------------------------------------------

def test_engagement_in_the_governor_droop_is_found_by_curve_and_run():
    import cvtlab
    from cvtlab.api import shift_curve

    def simulate(setup, duration):
        return cvtlab.simulate(setup, "launch", duration=duration)

    # 55 g per arm: the flyweights beat the spring at 3859 rpm, above the governed 3800 rpm.
    # With an electronic limiter's 3 % droop (torque until 3914 rpm) both solvers must engage
    # there; with the car's mechanical governor (no torque at 3800 rpm) both must say that
    # the clutch never engages.
    governed = cvtlab.example(EXAMPLE, ["primary.flyweight_mass=55 g"])
    with pytest.raises(SolverError, match="never engages"):
        shift_curve(governed)
    setup = dataclasses.replace(governed, engine=dataclasses.replace(
        governed.engine, governor_band=None, governor_time_constant=None))
    curve = shift_curve(setup).summary
    run = simulate(setup, duration=6.0).summary
    assert curve["engagement_speed_rpm"] == pytest.approx(3859, abs=2)
    assert run["engagement_speed_rpm"] == pytest.approx(curve["engagement_speed_rpm"], abs=10)


@pytest.mark.parametrize("name", ["baja-gx9-ch440", "peer-reference-b",
                                  "thesis-arctic-cat-2004"])
def test_held_shift_means_the_same_in_the_curve_the_batch_and_the_run(name):
    """One definition (cvtlab.metrics: median over time in the shifting band, governed time
    left out): the quasi-static curve, the batch and the 30 s launch agree to 1 % (the
    launch's engine inertia and shift lag are the difference; the thesis example ends its
    shift on the governor, which both leave out). The launch runs with the default sheave
    damping (1500 N*s/m): the Baja car's calibrated 8.4 kN*s/m belt resistance lags its
    shift by a further 1.5 %, which is physics, not a second definition."""
    import cvtlab
    from cvtlab.api import shift_curve, shift_metrics

    def simulate(setup, duration):
        return cvtlab.simulate(setup, "launch", duration=duration)

    setup = cvtlab.example(name, ["primary.sheave_damping=1500 N*s/m"])
    curve = shift_curve(setup).summary["held_shift_speed_rpm"]
    batch = shift_metrics(setup, nodes=161)["held_shift_speed_rpm"][0]
    run = simulate(setup, duration=30.0).summary["held_shift_speed_rpm"]
    print(f"\n{name}: held shift curve {curve:.0f}, batch {batch:.0f}, run {run:.0f} rpm")
    assert batch == pytest.approx(curve, rel=2e-3)
    assert run == pytest.approx(curve, rel=1e-2)
    assert run < cvtlab.example(name).engine.top_speed * 30 / 3.141592653589793


# --- targets that cannot be met ------------------------------------------------------------

def test_an_impossible_target_is_refused_up_front(capsys):
    code, _, err = _run(["simulate", EXAMPLE, "--scenario", "drag", "--distance", "100 km"],
                        capsys)
    assert code == 2 and "--distance" in err and "'100 km'" in err and "top speed" in err
    code, _, err = _run(["simulate", EXAMPLE, "--scenario", "cruise", "--speed", "500 mph"],
                        capsys)
    assert code == 2 and "--speed" in err and "'500 mph'" in err and "top speed" in err


def test_a_target_not_reached_in_the_run_is_a_warning(capsys):
    code, out, err = _run(["simulate", EXAMPLE, "--scenario", "drag", "--distance", "2 km",
                           "--duration", "20 s", "--json"], capsys)
    import json

    assert code == 0 and err.startswith("warning:") and "not reached" in err
    assert json.loads(out)["summary"]["target_reached"] is False


@pytest.mark.parametrize("argv, option", [
    (["simulate", EXAMPLE, "--scenario", "hill", "--grade", "-500 %"], "--grade"),
    (["simulate", EXAMPLE, "--scenario", "hill", "--grade", "500 %"], "--grade"),
    (["simulate", EXAMPLE, "--scenario", "hill", "--grade", "90 deg"], "--grade"),
    (["shift-curve", EXAMPLE, "--grade", "90 deg"], "--grade"),
    (["shift-curve", EXAMPLE, "--extra-mass", "-600 lb"], "--extra-mass"),
    (["simulate", EXAMPLE, "--extra-mass", "-600 lb"], "--extra-mass"),
    (["simulate", EXAMPLE, "--scenario", "drag", "--distance", "-5 ft"], "--distance"),
    (["simulate", EXAMPLE, "--duration", "1e5 s"], "--duration"),
    (["simulate", EXAMPLE, "--duration", "1e9 s"], "--duration"),
    (["gearbox", EXAMPLE, "--shift-time", "-1 s"], "--shift-time"),
    (["gearbox", EXAMPLE, "--shift-speed", "-100 rpm"], "--shift-speed"),
    (["fixed-ratio", EXAMPLE, "--duration", "0 s"], "--duration"),
])
def test_one_range_per_quantity_and_the_value_as_typed(argv, option, capsys):
    code, _, err = _run(argv, capsys)
    assert code == 2, err
    typed = argv[argv.index(option) + 1]
    assert option in err and repr(typed) in err, err
    assert "Traceback" not in err


def test_the_grade_of_a_run_has_the_setup_files_range():
    from cvtlab.conditions import condition
    from cvtlab.errors import SetupError

    assert condition("grade", "45 deg") == pytest.approx(0.7853981633974483)
    with pytest.raises(SetupError, match="<= 45 deg"):
        condition("grade", "101 %")


# --- belt tensions -------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["baja-gx9-ch440", "thesis-arctic-cat-2004",
                                  "peer-reference-b"])
def test_belt_tensions_are_physical_and_the_slip_margin_finite(name):
    import numpy as np

    import cvtlab
    from cvtlab.api import shift_curve

    def simulate(setup, duration):
        return cvtlab.simulate(setup, "launch", duration=duration)

    setup = cvtlab.example(name)
    curve = shift_curve(setup)
    moving = curve["vehicle_speed_mps"] > 0
    assert np.all(curve["slack_tension_n"] >= curve["centrifugal_tension_n"] - 1e-9)
    assert np.all(np.isfinite(curve["slip_margin"]))
    assert np.all((curve["slip_margin"][moving] >= 0) & (curve["slip_margin"][moving] <= 1))
    assert np.isfinite(curve.summary["min_slip_margin"])
    run = simulate(setup, duration=5.0)
    assert np.all(run["belt_slack_tension_n"] >= 0)
    assert np.allclose(run["belt_tight_tension_n"] - run["belt_slack_tension_n"],
                       np.abs(run["belt_pull_n"]), rtol=1e-9, atol=1e-6)


def test_engagement_below_idle_and_a_loaded_shift_below_idle_are_warned(capsys):
    code, _, err = _run(["shift-curve", EXAMPLE, "--set",
                         "primary.spring_installed_length=2.9 in"], capsys)
    assert code == 0 and "below the 1980 rpm idle" in err
    code, _, err = _run(["shift-curve", EXAMPLE, "--mode", "steady", "--grade", "10 %"],
                        capsys)
    assert code == 0 and "below idle" in err


# --- fixed ratio -----------------------------------------------------------------------------

def test_equilibrium_speed_is_where_the_run_settles_with_the_road_load(capsys):
    import json

    code, out, _ = _run(["fixed-ratio", "thesis-arctic-cat-2004", "--ratio", "low",
                         "--torque", "100 lbf*ft", "--equilibrium-speed", "153 rpm", "--json"],
                        capsys)
    s = json.loads(out)["summary"]
    assert code == 0
    assert s["equilibrium_driver_speed_rpm"] == pytest.approx(153.0, rel=1e-9)
    assert s["final_driver_speed_rpm"] == pytest.approx(153.0, rel=2e-3)


def test_default_duration_and_time_constant_come_from_the_real_spin_up(capsys):
    import json

    code, out, _ = _run(["fixed-ratio", "thesis-arctic-cat-2004", "--ratio", "2.5", "--json"],
                        capsys)
    s = json.loads(out)["summary"]
    assert code == 0
    # the run reaches its equilibrium (it used to stop at 1977 of 7693 rpm)
    assert s["final_driver_speed_rpm"] == pytest.approx(s["equilibrium_driver_speed_rpm"],
                                                        rel=2e-3)
    # the time constant is the run's own 63 % time, not the slope at equilibrium
    assert s["time_constant_s"] == pytest.approx(s["time_to_63pct_s"])
    assert s["time_constant_s"] > 5 * s["linearised_time_constant_s"]


# --- springs, root finder, error classes -----------------------------------------------------

def test_spring_coil_bind_is_checked(capsys):
    code, _, err = _run(["check", "thesis-arctic-cat-2004", "--set",
                         "primary.spring_installed_length=0.9 in"], capsys)
    assert code == 2 and "binds" in err and "1.154 in" in err  # the primary's travel
    code, _, err = _run(["check", EXAMPLE, "--set", "primary.spring_solid_length=1.0 in"],
                        capsys)
    assert code == 2 and "solid length 1 in" in err
    assert _run(["check", EXAMPLE, "--set", "primary.spring_solid_length=0.6 in"],
                capsys)[0] == 0
    code, _, err = _run(["check", EXAMPLE, "--set", "secondary.spring_installed_length=0.5 in"],
                        capsys)
    assert code == 2 and "secondary.spring_installed_length" in err


def test_the_root_finder_never_returns_an_unconverged_root():
    import numpy as np

    from cvtlab.errors import SolverError
    from cvtlab.roots import solve_bracketed

    roots = solve_bracketed(lambda x: x**3 - 2.0, np.array([0.0, 1.0]), np.array([2.0, 5.0]))
    assert np.allclose(roots, 2.0 ** (1 / 3), rtol=1e-12)
    with pytest.raises(SolverError, match="not converged after 3 iterations"):
        solve_bracketed(lambda x: x**3 - 2.0, np.array([0.0]), np.array([2.0]), max_iter=3)


def test_api_mistakes_are_cvt_errors():
    import cvtlab
    from cvtlab.api import shift_curve
    from cvtlab.errors import CvtError

    setup = cvtlab.example(EXAMPLE)
    for call in (lambda: shift_curve(setup, direction="sideways"),
                 lambda: shift_curve(setup, mode="cruise"),
                 lambda: setup.named_ratio("top"),
                 lambda: setup.radii_at_ratio(9.0)):
        with pytest.raises(CvtError):
            call()


def test_the_toml_writer_writes_valid_toml_for_any_text(tmp_path):
    import dataclasses
    import tomllib

    import cvtlab
    from cvtlab.io.toml_writer import dumps_toml

    setup = cvtlab.example(EXAMPLE)
    odd = dataclasses.replace(setup, name="car \x7f \"quoted\" \\ back", description="tab\there\n",
                              calibration={**setup.calibration, "note": "dots.in.text = 3"})
    target = tmp_path / "odd.toml"
    cvtlab.save_setup(odd, target)
    again = cvtlab.load_setup(target)
    assert again.name == odd.name and again.description == odd.description
    assert again.calibration["note"] == "dots.in.text = 3"
    assert again.primary.spring_rate == pytest.approx(setup.primary.spring_rate, rel=1e-14)
    assert again.engine.torque_curve.torques == pytest.approx(setup.engine.torque_curve.torques,
                                                              rel=1e-14)
    text = dumps_toml({"a key": {"x.y": 1, "z": [1.5, "two"]}})
    assert tomllib.loads(text) == {"a key": {"x.y": 1, "z": [1.5, "two"]}}
    with pytest.raises(TypeError, match="a.b: TOML has no null"):
        dumps_toml({"a": {"b": None}})


def test_overrides_name_their_option_and_replace_alternatives(capsys):
    import cvtlab
    from cvtlab.io.overrides import override_setup

    code, _, err = _run(["compare", EXAMPLE, "--set-b", "secondary.helix_angle=120 deg"],
                        capsys)
    assert code == 2 and "--set-b" in err and "secondary.helix_angle" in err
    code, _, err = _run(["compare", EXAMPLE, "--set", "secondary.helix_angel=30 deg",
                         "--set-b", "secondary.helix_angle=30 deg"], capsys)
    assert code == 2 and "--set" in err and "did you mean 'helix_angle'" in err
    # a single angle on a progressive helix replaces the segments (in memory, no text)
    setup = cvtlab.example(EXAMPLE, ['secondary.helix_segments=[{angle = "40 deg", until = '
                                     '"8 mm"}, {angle = "34 deg"}]'])
    assert setup.secondary.helix_angle is None and len(setup.secondary.helix_segments) == 2
    single = override_setup(setup, ["secondary.helix_angle=36 deg"])
    assert single.secondary.helix_segments is None
    assert single.annotations["secondary.helix_angle"]["source"].startswith("--set")


# --- random valid tunes: a clear answer or a clear error, never a traceback or a NaN -----------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(["baja-gx9-ch440", "thesis-arctic-cat-2004", "peer-reference-b"]),
       mass_scale=st.floats(0.5, 2.0), spring_scale=st.floats(0.4, 2.5),
       helix=st.floats(20.0, 50.0), preload=st.floats(0.0, 180.0),
       grade=st.floats(-10.0, 30.0))
def test_random_tunes_give_finite_answers_or_clear_errors(name, mass_scale, spring_scale, helix,
                                                          preload, grade):
    import math

    import cvtlab
    from cvtlab.api import shift_curve
    from cvtlab.errors import CvtError

    base = cvtlab.example(name)
    spring = base.primary.spring_rate
    overrides = [f"primary.flyweight_mass={base.primary.flyweight_mass * mass_scale * 1e3} g",
                 f"secondary.helix_angle={helix} deg", f"secondary.torsion_preload={preload} deg"]
    if spring is not None:
        overrides.append(f"primary.spring_rate={spring * spring_scale} N/m")
    try:
        curve = shift_curve(cvtlab.example(name, overrides), grade=math.radians(grade))
    except CvtError as exc:
        assert str(exc)  # a message a user can read
        return
    for key, value in curve.summary.items():
        if isinstance(value, float):
            assert math.isfinite(value), key
    assert curve.summary["min_slip_margin"] is None or curve.summary["min_slip_margin"] >= -1e-9
