"""Catalogue parts named in a setup (cvtlab.io.part_names): expansion, provenance, conflicts,
overrides, user catalogues and the round trip through the TOML writer."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

import cvtlab
from cvtlab.cli.main import main
from cvtlab.errors import SetupError
from cvtlab.examples import example_path
from cvtlab.io.overrides import override_setup
from cvtlab.io.part_names import current_named_parts
from cvtlab.io.toml_writer import save_setup, setup_to_toml

LBF_PER_IN = 4.4482216152605 / 0.0254  # N/m
SECTIONS = ("engine", "primary", "secondary", "belt", "layout", "driveline", "vehicle")


def baja_text() -> str:
    return example_path("baja-gx9-ch440").read_text(encoding="utf-8")


def named_text() -> str:
    """The Baja example with its Gaged parts named instead of written out (the values the
    example writes are the catalogue's: orange 60 lbf/in, red 14.65 lbf/in with 0.592
    lbf*in/deg, 38 deg helix, two 67 g weights = 134 g per arm)."""
    text = baja_text()
    for old, new in (('flyweight_mass = "134 g"\n',
                      'flyweight = ["gx9-67-g-weight", "gx9-67-g-weight"]\n'),
                     ('spring_rate = "60 lbf/in"\n', 'spring = "gaged-orange"\n'),
                     ('helix_angle = "38 deg"\n', 'helix = "gaged-helix-38"\n'),
                     ('torsion_rate = "0.592 lbf*in/deg"\n', ''),
                     ('spring_rate = "14.65 lbf/in"\n', 'spring = "gaged-secondary-red"\n')):
        assert old in text
        text = text.replace(old, new, 1)
    return text


def assert_same_part(a, b) -> None:
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, float):
            assert x == pytest.approx(y, rel=1e-13), field.name
        elif field.name != "ramp":  # ramp tables: floats in dicts, also to 15 digits
            assert x == y, field.name


def write(folder: Path, text: str, name: str = "car.toml") -> Path:
    shutil.copy(example_path("baja-gx9-ch440").parent / "kohler-ch440-baja.csv", folder)
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def named(tmp_path):
    return cvtlab.load_setup(write(tmp_path, named_text()))


def test_named_parts_give_the_same_hardware_as_the_numbers(named):
    base = cvtlab.example("baja-gx9-ch440")
    for section in SECTIONS:
        assert getattr(named, section) == getattr(base, section), section
    assert named.primary.spring_rate == pytest.approx(60 * LBF_PER_IN, rel=1e-12)
    assert named.primary.flyweight_mass == pytest.approx(0.134, rel=1e-12)
    assert set(named.named_parts) == {"primary.spring", "primary.flyweight",
                                      "secondary.spring", "secondary.helix"}
    assert named.named_parts["primary.flyweight"].part_ids == ("gx9-67-g-weight",) * 2


def test_the_fields_carry_the_catalogue_provenance(named):
    note = named.annotations["primary.spring_rate"]
    assert note["source"].startswith("catalogue part gaged-orange: github:shua5115")
    assert "confidence medium" in note["note"]
    assert "2 weights stacked on one arm" in named.annotations["primary.flyweight_mass"]["note"]


def test_round_trip_keeps_the_names(named, tmp_path):
    text = setup_to_toml(named)
    assert 'spring = "gaged-orange"' in text and 'helix = "gaged-helix-38"' in text
    assert 'flyweight = [\n    "gx9-67-g-weight",\n    "gx9-67-g-weight",\n]' in text or \
        'flyweight = ["gx9-67-g-weight", "gx9-67-g-weight"]' in text
    assert "spring_rate" not in text and "torsion_rate" not in text
    assert "helix_angle" not in text and "flyweight_mass" not in text
    again = cvtlab.load_setup(write(tmp_path, text, "again.toml"))
    for section in SECTIONS[1:]:  # numbers are written to 15 digits
        assert_same_part(getattr(again, section), getattr(named, section))
    assert {k: v.part_ids for k, v in again.named_parts.items()} == \
        {k: v.part_ids for k, v in named.named_parts.items()}


def test_a_part_key_as_an_override_names_the_new_part(named):
    purple = override_setup(named, ["primary.spring=gaged-purple"])
    assert purple.primary.spring_rate == pytest.approx(80 * LBF_PER_IN, rel=1e-12)
    assert current_named_parts(purple)["primary.spring"].part_ids == ("gaged-purple",)
    assert purple.annotations["primary.spring_rate"]["source"].startswith(
        "--set primary.spring=gaged-purple; catalogue part gaged-purple")
    assert 'spring = "gaged-purple"' in setup_to_toml(purple)
    # the same on a setup that names no part at all
    base = override_setup(cvtlab.example("baja-gx9-ch440"), ["secondary.helix=gaged-helix-32"])
    assert base.secondary.helix_angle == pytest.approx(0.5585053606381855, rel=1e-12)  # 32 deg
    assert 'helix = "gaged-helix-32"' in setup_to_toml(base)


def test_overriding_a_value_of_a_named_part_drops_the_name(named):
    stiffer = override_setup(named, ["primary.spring_rate=65 lbf/in"])
    assert "primary.spring" not in current_named_parts(stiffer)
    text = setup_to_toml(stiffer)
    assert 'spring = "gaged-orange"' not in text
    assert 'spring_rate = { value = "65 lbf/in"' in text or "65 lbf/in" in text
    # the secondary's red spring is untouched and keeps its name
    assert 'spring = "gaged-secondary-red"' in text


def test_a_tuning_step_without_parsing_drops_the_name_too(named):
    from cvtlab.io.overrides import with_values

    tuned = with_values(named, {"secondary.helix_angle": 0.6})
    assert "secondary.helix" not in current_named_parts(tuned)
    assert "helix_angle" in setup_to_toml(tuned)


def test_unknown_part_names_file_key_value_and_the_closest_ids(tmp_path):
    path = write(tmp_path, named_text().replace("gaged-orange", "gaged-ornage"))
    with pytest.raises(SetupError) as caught:
        cvtlab.load_setup(path)
    message = str(caught.value)
    assert str(path) in message and "primary.spring" in message
    assert "'gaged-ornage'" in message and "closest primary spring ids: gaged-orange" in message


@pytest.mark.parametrize("old, new, words", [
    ('spring = "gaged-orange"', 'spring = "gaged-helix-38"', "is a helix, not a primary spring"),
    ('spring = "gaged-orange"', 'spring = "gaged-orange"\nspring_rate = "61 lbf/in"',
     "primary.spring_rate is written here and also set by spring = 'gaged-orange'"),
    ('spring = "gaged-orange"', 'spring = "polaris-7041080-blue-gold"',
     "primary.spring_free_length is written here and also set by spring = 'polaris-7041080"),
    ('helix = "gaged-helix-38"', 'helix = "polaris-5131161"', "not the travel where each"),
    ('helix = "gaged-helix-38"', 'helix = "polaris-5131287"', "gives no value a setup can"),
    ('spring = "gaged-orange"', "spring = 60", "expected the id of a primary spring"),
    ('flyweight = ["gx9-67-g-weight", "gx9-67-g-weight"]', "flyweight = []",
     "expected one or more flyweight ids"),
])
def test_part_mistakes_are_setup_errors(tmp_path, old, new, words):
    text = named_text()
    assert old in text
    with pytest.raises(SetupError, match=words):
        cvtlab.load_setup(write(tmp_path, text.replace(old, new, 1)))


def test_a_p85_spring_sets_its_rated_points(tmp_path):
    text = named_text().replace('spring = "gaged-orange"', 'spring = "polaris-7041080-blue-gold"')
    text = text.replace('spring_free_length = "3 in"\n', "", 1)
    setup = cvtlab.load_setup(write(tmp_path, text))
    points = sorted((p["length"], p["force"]) for p in setup.primary.spring_points)
    # 120 lbf at 2.50 in and 300 lbf at 1.19 in, as printed (docs/parts.md)
    assert points[1] == pytest.approx((2.50 * 0.0254, 120 * 4.4482216152605), rel=1e-12)
    assert points[0] == pytest.approx((1.19 * 0.0254, 300 * 4.4482216152605), rel=1e-12)
    assert 'spring = "polaris-7041080-blue-gold"' in setup_to_toml(setup)


USER_CSV = ("kind,part_id,manufacturer,clutch_family,colour,spring_rate_lbf_per_in,"
            "free_length_in,source,confidence\n"
            "primary_spring,acme-green,Acme,Acme test clutch,green,72.5,3.1,"
            "bench test 2025-03-02,high\n")


def test_a_user_catalogue_named_by_the_setup(tmp_path):
    parts = tmp_path / "parts"
    parts.mkdir()
    (parts / "mine.csv").write_text(USER_CSV, encoding="utf-8")
    text = named_text().replace('spring = "gaged-orange"', 'spring = "acme-green"')
    text = text.replace('spring_free_length = "3 in"\n', "", 1)
    text = 'catalogue = "parts/mine.csv"\n' + text
    setup = cvtlab.load_setup(write(tmp_path, text))
    assert setup.primary.spring_rate == pytest.approx(72.5 * LBF_PER_IN, rel=1e-12)
    assert setup.primary.spring_free_length == pytest.approx(3.1 * 0.0254, rel=1e-12)
    assert setup.annotations["primary.spring_rate"]["source"] == \
        "catalogue part acme-green: bench test 2025-03-02"
    # saved elsewhere, the catalogue path is rewritten relative to the new file
    elsewhere = tmp_path / "out"
    elsewhere.mkdir()
    shutil.copy(tmp_path / "kohler-ch440-baja.csv", elsewhere)
    target = elsewhere / "saved.toml"
    save_setup(setup, target)
    saved = target.read_text(encoding="utf-8")
    assert 'catalogue = "../parts/mine.csv"' in saved and 'spring = "acme-green"' in saved
    again = cvtlab.load_setup(target)
    assert again.primary == setup.primary


def test_missing_user_catalogue_is_a_setup_error(tmp_path):
    path = write(tmp_path, 'catalogue = "nowhere.csv"\n' + named_text())
    with pytest.raises(SetupError, match="catalogue: catalogue file not found"):
        cvtlab.load_setup(path)


def test_command_line_catalogue(tmp_path, capsys):
    (tmp_path / "mine.csv").write_text(USER_CSV, encoding="utf-8")
    path = write(tmp_path, baja_text())
    code = main(["check", str(path), "--catalogue", str(tmp_path / "mine.csv"),
                 "--set", "primary.spring=acme-green", "--set", "primary.spring_free_length=3.1 in",
                 "--json"])
    assert code == 0
    assert main(["check", str(path), "--set", "primary.spring=acme-green"]) == 2
    assert "closest primary spring ids" in capsys.readouterr().err


def test_the_logbook_stores_the_numbers_not_the_names(named):
    from cvtlab.logbook.hashing import canonical_setup

    digest, text = canonical_setup(named)
    assert 'spring = "gaged-orange"' not in text and "spring_rate" in text
    assert "catalogue =" not in text
    # the same hardware written out by hand is a different text only by its provenance
    assert "catalogue part gaged-orange" in text
