"""Setup files: validation errors name file, key and value; round trip; overrides; CSV curves.

Each malformed setup must give exit code 2 from the CLI (a user error, no
traceback) and a message that names the key path.
"""

from __future__ import annotations

import copy
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cvtlab
from cvtlab.cli.main import main
from cvtlab.errors import SetupError, UnitError
from cvtlab.io.setup_file import load_setup, setup_from_dict
from cvtlab.parts import SECTIONS
from cvtlab.parts.spec import part_fields

RPM = math.pi / 30.0


def _set(path: str, value):
    def mutate(doc):
        section, key = path.split(".")
        doc[section][key] = value
    return mutate


def _delete(path: str):
    def mutate(doc):
        section, key = path.split(".")
        del doc[section][key]
    return mutate


def _curve(index: int, key: str, value):
    def mutate(doc):
        doc["engine"]["torque_curve"][index][key] = value
    return mutate


def _swap_speeds(doc):
    curve = doc["engine"]["torque_curve"]
    curve[1]["speed"], curve[2]["speed"] = curve[2]["speed"], curve[1]["speed"]


def _drop_section(name):
    def mutate(doc):
        del doc[name]
    return mutate


# (mutation, text that must appear in the message: the key path and/or the value)
MALFORMED = [
    (_set("primary.spring_rate", "60"), "primary.spring_rate"),           # no unit
    (_set("primary.spring_rate", 60), "primary.spring_rate"),             # bare number
    (_set("primary.spring_rate", "60 kg"), "primary.spring_rate"),        # wrong dimension
    (_set("primary.spring_rate", "-60 lbf/in"), "out of range"),           # negative rate
    (_set("primary.spring_rate", "sixty lbf/in"), "primary.spring_rate"),  # not a number
    (_set("secondary.helix_angle", "95 deg"), "secondary.helix_angle"),   # > 90 deg
    (_set("secondary.helix_angle", "0 deg"), "secondary.helix_angle"),    # = 0
    (_set("secondary.helix_angle", "38"), "secondary.helix_angle"),       # angle, no unit
    (_set("secondary.helix_angle", "38 mm"), "secondary.helix_angle"),    # angle as length
    (_set("secondary.torsion_rate", "0.6 lbf*in"), "secondary.torsion_rate"),  # no /deg
    (_set("primary.flyweight_mass", "0 g"), "primary.flyweight_mass"),
    (_set("primary.flyweight_mass", "54 furlongs"), "primary.flyweight_mass"),
    (_set("primary.flyweight_count", 2.5), "primary.flyweight_count"),
    (_set("primary.flyweight_count", 0), "primary.flyweight_count"),
    (_set("primary.flyweight_count", "3"), "primary.flyweight_count"),
    (_set("primary.spring_installed_length", "5 in"), "primary.spring_installed_length"),
    (_set("primary.max_pitch_radius", "1 in"), "primary.max_pitch_radius"),
    (_set("primary.sprng_rate", "60 lbf/in"), "did you mean 'spring_rate'"),  # typo
    (_set("secondary.helix_angel", "38 deg"), "secondary.helix_angel"),
    (_set("vehicle.kind", "boat"), "vehicle.kind"),
    (_set("vehicle.mass", "-5 lb"), "vehicle.mass"),
    (_set("vehicle.grade", "60 deg"), "vehicle.grade"),
    (_set("belt.friction", "0.3 N"), "belt.friction"),
    (_set("belt.friction", -0.2), "belt.friction"),
    (_set("belt.pitch_length", "47 in"), "exactly one of"),  # both lengths given
    (_set("belt.outside_length", "30 in"), "cannot close"),  # belt too short
    (_set("belt.outside_length", "80 in"), "cannot close"),  # belt too long
    (_set("layout.center_distance", "3 in"), "layout.center_distance"),
    (_set("layout.center_distance", "-3 in"), "layout.center_distance"),
    (_set("driveline.reduction", "2 in"), "driveline.reduction"),
    (_set("driveline.efficiency", 1.5), "driveline.efficiency"),
    (_set("engine.idle_speed", "1300 Hz"), "engine.idle_speed"),          # ambiguous 2 pi
    (_set("engine.idle_speed", "1300"), "engine.idle_speed"),
    (_set("engine.inertia", "0.05 kg*m"), "engine.inertia"),
    (_set("engine.estimated", "yes"), "engine.estimated"),                # string boolean
    (_set("engine.torque_curve_file", "curve.csv"), "not both"),
    (_curve(0, "torque", "28"), "engine.torque_curve[0]"),
    (_curve(1, "speed", "3000 lbf"), "engine.torque_curve[1]"),
    (_curve(2, "torq", "44 lbf*ft"), "engine.torque_curve[2].torq"),
    (_curve(0, "torque", "-5 lbf*ft"), "negative"),
    (_swap_speeds, "speeds must increase"),
    (_delete("primary.spring_rate"), "missing primary.spring_rate"),
    (_delete("secondary.helix_radius"), "secondary.helix_radius"),
    (_drop_section("vehicle"), "missing section [vehicle]"),
    (_set("primary.spring_rate", {"value": "60 lbf/in", "sorce": "x"}), "sorce"),
]


@pytest.mark.parametrize("mutate, expected", MALFORMED,
                         ids=[f"{i:02d}-{m[1][:30]}" for i, m in enumerate(MALFORMED)])
def test_malformed_setup_exits_2_and_names_the_key(mutate, expected, thesis_document,
                                                   write_setup, capsys):
    assert len(MALFORMED) >= 30
    document = copy.deepcopy(thesis_document)
    mutate(document)
    path = write_setup(document)
    code = main(["check", str(path)])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    assert str(path) in err  # names the file
    assert expected in err.replace("\n", " ")


def test_unknown_top_level_section(thesis_document, write_setup):
    thesis_document["clutchs"] = {"x": 1}
    with pytest.raises(SetupError, match="unknown key 'clutchs'"):
        load_setup(write_setup(thesis_document))


def test_not_toml_is_a_setup_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[engine\nidle = 3", encoding="utf-8")
    with pytest.raises(SetupError, match="not valid TOML"):
        load_setup(path)


def test_missing_file_is_a_setup_error(tmp_path, capsys):
    assert main(["check", str(tmp_path / "nope.toml")]) == 2
    assert "not found" in capsys.readouterr().err


def test_errors_inherit_from_builtins():
    # pint's pattern: catchable as the builtin and as the package's base error
    assert issubclass(SetupError, ValueError) and issubclass(SetupError, cvtlab.CvtError)
    assert issubclass(UnitError, SetupError)
    assert issubclass(cvtlab.SolverError, RuntimeError)


DIMENSIONAL_FIELDS = [
    f"{section}.{f.name}" for section, cls in SECTIONS.items() for f in part_fields(cls)
    if f.metadata["kind"] == "quantity" and f.metadata["dimension"] != "dimensionless"]


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(DIMENSIONAL_FIELDS),
       number=st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_bare_number_in_any_dimensional_field_is_rejected(key, number, thesis_document):
    document = copy.deepcopy(thesis_document)
    section, name = key.split(".")
    document[section][name] = number
    with pytest.raises(SetupError) as info:
        setup_from_dict(document, file="prop.toml")
    assert key in str(info.value) or "exactly one of" in str(info.value)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(section=st.sampled_from(sorted(SECTIONS)),
       name=st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=3, max_size=20))
def test_unknown_keys_are_never_ignored(section, name, thesis_document):
    known = {f.name for f in part_fields(SECTIONS[section])}
    if name in known:
        return
    document = copy.deepcopy(thesis_document)
    document[section][name] = "1 m"
    with pytest.raises(SetupError, match=f"unknown key '{name}'"):
        setup_from_dict(document, file="prop.toml")


@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(unit=st.sampled_from(["kg", "s", "N", "m^2", "W", "deg", "rpm"]))
def test_wrong_dimension_for_a_length_is_rejected(unit, thesis_document):
    document = copy.deepcopy(thesis_document)
    document["layout"]["center_distance"] = f"12 {unit}"
    with pytest.raises(UnitError, match="layout.center_distance"):
        setup_from_dict(document, file="prop.toml")


@pytest.mark.parametrize("name", sorted(cvtlab.list_examples()))
def test_round_trip_save_load_reproduces_the_setup(name, tmp_path):
    original = cvtlab.example(name)
    path = tmp_path / f"{name}.toml"
    cvtlab.save_setup(original, path)
    again = load_setup(path)
    for section in SECTIONS:
        a, b = getattr(original, section), getattr(again, section)
        for f in part_fields(type(a)):
            if f.name == "torque_curve_file":
                continue
            va, vb = getattr(a, f.name), getattr(b, f.name)
            if isinstance(va, float):
                assert vb == pytest.approx(va, rel=1e-12, abs=1e-15), f"{section}.{f.name}"
            elif f.name == "torque_curve":
                assert vb.speeds == pytest.approx(va.speeds, rel=1e-12)
                assert vb.torques == pytest.approx(va.torques, rel=1e-12, abs=1e-12)
            else:
                assert va == vb, f"{section}.{f.name}"
    assert again.annotations == original.annotations
    # saving the reloaded setup gives the same text: a fixed point
    assert cvtlab.setup_to_toml(again) == cvtlab.setup_to_toml(original)


def test_override_sets_and_validates():
    setup = cvtlab.example("baja-gx9-ch440", overrides=[
        "secondary.helix_angle=28 deg", "primary.flyweight_count=3",
        ("vehicle.mass", "600 lb")])
    assert setup.secondary.helix_angle == pytest.approx(math.radians(28), rel=1e-12)
    assert setup.primary.flyweight_count == 3
    assert setup.vehicle.mass == pytest.approx(600 * 0.45359237, rel=1e-12)
    with pytest.raises(UnitError, match="--set: secondary.helix_angle"):
        cvtlab.example("baja-gx9-ch440", overrides=["secondary.helix_angle=28"])
    with pytest.raises(SetupError, match="did you mean 'helix_angle'"):
        cvtlab.example("baja-gx9-ch440", overrides=["secondary.helix_angel=28 deg"])
    with pytest.raises(SetupError, match="KEY=VALUE"):
        cvtlab.example("baja-gx9-ch440", overrides=["secondary.helix_angle"])


@pytest.mark.parametrize("key, value", [
    ("primary.flyweight_mass", "70 g"), ("primary.flyweight_count", "4"),
    ("primary.spring_rate", "80 lbf/in"), ("primary.spring_free_length", "3.2 in"),
    ("primary.spring_installed_length", "1.9 in"), ("secondary.helix_angle", "34 deg"),
    ("secondary.torsion_rate", "0.5 lbf*in/deg"), ("secondary.torsion_preload", "36 deg"),
    ("secondary.spring_rate", "22.75 lbf/in"), ("engine.idle_speed", "1900 rpm"),
    ("vehicle.mass", "550 lb")])
def test_required_override_keys_exist(key, value):
    # these keys are named by later issues' checks
    setup = cvtlab.example("baja-gx9-ch440", overrides=[f"{key}={value}"])
    section, name = key.split(".")
    assert getattr(getattr(setup, section), name) is not None


def test_override_on_the_cli(capsys):
    assert main(["check", "baja-gx9-ch440", "--set", "vehicle.mass=2 kg", "--json"]) == 0
    assert main(["check", "baja-gx9-ch440", "--set", "vehicle.mass=2"]) == 2
    assert "--set: vehicle.mass" in capsys.readouterr().err


def test_torque_curve_csv_and_power_band(tmp_path, thesis_document, write_setup):
    # Kohler CH440 restricted sheet (validation/terps-2024/README.md): power peak
    # 9.5 hp at 3000 rpm. Independent check: 16.6 lbf*ft * 3000 rpm / 5252.113 = 9.482 hp.
    baja = cvtlab.example("baja-gx9-ch440")
    speed, power = baja.engine.curve.power_peak()  # the sheet's curve, before torque_scale
    assert power / 745.699872 == pytest.approx(9.5, abs=0.05)
    # the calibrated car scales the whole curve: the peak power scales with it
    assert baja.engine.power_peak()[1] == pytest.approx(power * baja.engine.torque_scale,
                                                        rel=1e-12)
    assert speed / RPM == pytest.approx(3000, abs=60)
    low, high = baja.engine.power_band()
    assert low < speed < high
    assert baja.engine.curve.power(low) == pytest.approx(0.95 * baja.engine.curve.power(speed),
                                                         rel=2e-3)
    # a CSV with bracketed units, in N*m, reproduces the inline curve
    curve = thesis_document["engine"].pop("torque_curve")
    lines = ["speed [rpm],torque [N*m]"]
    for point in curve:
        rpm = float(point["speed"].split()[0])
        nm = float(point["torque"].split()[0]) * 1.3558179483314004
        lines.append(f"{rpm},{nm}")
    (tmp_path / "curve.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    thesis_document["engine"]["torque_curve_file"] = "curve.csv"
    from_csv = load_setup(write_setup(thesis_document))
    inline = cvtlab.example("thesis-arctic-cat-2004")
    assert from_csv.engine.curve.torques == pytest.approx(inline.engine.curve.torques, rel=1e-12)


def test_torque_curve_is_shape_preserving():
    # PCHIP never overshoots the data between two points (a cubic spline would)
    import numpy as np

    curve = cvtlab.example("baja-gx9-ch440").engine.curve
    for a, b, ta, tb in zip(curve.speeds[:-1], curve.speeds[1:], curve.torques[:-1],
                            curve.torques[1:], strict=True):
        inside = curve.torque(np.linspace(a, b, 50))
        assert inside.min() >= min(ta, tb) - 1e-12 and inside.max() <= max(ta, tb) + 1e-12


@pytest.mark.parametrize("header, rows, expected", [
    ("speed_rpm,torque_lbf_ft", ["3000,abc", "3200,15"], "line 2"),
    ("speed_rpm,torque", ["3000,16", "3200,15"], "header"),
    ("rpm,lbf", ["3000,16", "3200,15"], "header"),
    ("speed_rpm,torque_lbf_ft", ["3200,16", "3000,15"], "speeds must increase"),
    ("speed_furlong,torque_lbf_ft", ["3000,16", "3200,15"], "header"),
])
def test_bad_torque_csv(header, rows, expected, tmp_path, thesis_document, write_setup):
    thesis_document["engine"].pop("torque_curve")
    (tmp_path / "curve.csv").write_text("\n".join([header, *rows]) + "\n", encoding="utf-8")
    thesis_document["engine"]["torque_curve_file"] = "curve.csv"
    with pytest.raises(SetupError, match=expected):
        load_setup(write_setup(thesis_document))
