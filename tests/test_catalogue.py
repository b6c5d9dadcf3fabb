"""Parts catalogues: bundled rows, unit conversion, user catalogues, setup values, CLI."""

from __future__ import annotations

import argparse
import copy
import csv
import json
import math
import tomllib

import pytest

from cvtlab.catalogues import bundled_files, sources_text
from cvtlab.cli import parts_commands
from cvtlab.errors import SetupError
from cvtlab.examples import example_path
from cvtlab.io.setup_file import setup_from_dict
from cvtlab.parts.catalogue import (
    KINDS,
    catalogue,
    load_catalogue_file,
    parse_helix_designation,
)

# Exact unit definitions (NIST SP 811): 1 in = 0.0254 m, 1 lbf = 4.4482216152605 N.
INCH, LBF = 0.0254, 4.4482216152605
EXACT = 1e-12  # relative: a unit conversion, only round-off


@pytest.fixture(scope="module")
def parts():
    return catalogue()


def _rows(path):
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def test_every_bundled_row_loads_with_a_source(parts):
    # One part per CSV row, of the file's kind; every part names its source, where in it,
    # and a confidence from SOURCES.md's scale.
    kinds = {"primary_springs": "primary_spring", "secondary_springs": "secondary_spring",
             "helices": "helix", "flyweights": "flyweight", "belts": "belt"}
    files = bundled_files()
    assert {path.stem for path in files} == set(kinds)
    for path in files:
        assert len(parts.parts(kinds[path.stem])) == len(_rows(path)), path.name
    assert len(parts) == sum(len(_rows(path)) for path in files)
    for part in parts:
        assert part.source.strip() and part.source_locator.strip(), part.part_id
        assert part.confidence in ("high", "medium", "low"), part.part_id
        assert part.kind in KINDS
    assert "## Conventions" in sources_text()


def test_bundled_files_are_the_shared_tables_unchanged():
    # The package data is a copy of shared/catalogues; compare when the shared folder is here.
    from shared_data import SHARED

    shared = SHARED / "catalogues"
    if not shared.is_dir():
        pytest.skip("shared/catalogues not found beside the checkout")
    for path in bundled_files():
        assert path.read_bytes() == (shared / path.name).read_bytes(), path.name


def test_gx9_orange_primary_spring_is_60_lbf_per_in(parts):
    # validation/terps-2024/README.md: primary springs black 45, orange 60, purple 80 lbf/in.
    orange = parts.get("gaged-orange", kind="primary_spring")
    assert orange.values["spring_rate"] == pytest.approx(60 * LBF / INCH, rel=EXACT)
    assert orange.values["spring_rate"] == pytest.approx(10507.6, abs=0.05)
    assert orange.printed["spring_rate"] == "60 lbf/in"
    rates = [p.values["spring_rate"] * INCH / LBF for p in parts.steps("primary_spring", "gx9")]
    assert rates == pytest.approx([45, 60, 80], rel=EXACT)


def test_gx9_red_secondary_torsion_rate_in_si(parts):
    # README: red 14.65 lbf/in with 0.5920 lbf*in/deg; 1 lbf*in/deg = LBF * INCH * 180/pi
    # N*m/rad.
    red = parts.get("gaged-secondary-red")
    assert red.values["torsion_rate"] == pytest.approx(0.5920 * LBF * INCH * 180 / math.pi,
                                                       rel=EXACT)
    assert red.values["torsion_rate"] == pytest.approx(3.8323, abs=5e-5)
    assert red.values["spring_rate"] == pytest.approx(14.65 * LBF / INCH, rel=EXACT)
    yellow = parts.get("gaged-secondary-yellow")
    assert yellow.values["torsion_rate"] == pytest.approx(0.4644 * LBF * INCH * 180 / math.pi,
                                                          rel=EXACT)


def test_polaris_p85_spring_gives_its_two_force_points_and_no_rate(parts):
    # SOURCES.md: P-85 springs are given by the force at 2.50 in and at 1.19 in; no rate is
    # computed. S1 p.4.8: 7041080 Blue/Gold, 120 lbf at 2.50 in, 300 lbf at 1.19 in.
    spring = parts.get("polaris-7041080-blue-gold")
    assert "spring_rate" not in spring.values
    (l1, f1), (l2, f2) = spring.values["spring_points"]
    assert (l1, f1, l2, f2) == pytest.approx((2.50 * INCH, 120 * LBF, 1.19 * INCH, 300 * LBF),
                                             rel=EXACT)
    values = spring.setup_values()
    assert values["primary.spring_points"] == [{"length": "2.50 in", "force": "120 lbf"},
                                               {"length": "1.19 in", "force": "300 lbf"}]
    assert "primary.spring_rate" not in values and "primary.spring_free_length" not in values
    # the same P/N printed twice (Blue/Gold and Blue) stays two parts
    assert parts.get("polaris-7041080-blue").values["spring_free_length"] == pytest.approx(
        3.55 * INCH, rel=EXACT)


def test_ids_follow_the_naming_rule(parts):
    # Examples from the brief; a P/N in both Polaris tables keeps the plain id for its first
    # (P-85, S1) row and a family tag on the second (PVT, S2).
    for part_id, kind in (("gaged-orange", "primary_spring"),
                          ("polaris-7041022-black", "primary_spring"),
                          ("polaris-7041022-black-pvt", "primary_spring"),
                          ("team-7042181", "secondary_spring"), ("team-5133321", "helix"),
                          ("gaged-helix-38", "helix"), ("polaris-1322004-s55h", "flyweight"),
                          ("comet-203578a", "belt")):
        assert parts.get(part_id).kind == kind
    assert parts.get("polaris-7041022-black").family.startswith("Polaris P-85")
    assert parts.get("polaris-7041022-black-pvt").family.startswith("Polaris PVT")


def test_team_helix_designations_parse_to_the_table_columns():
    # Polaris FS/FST manual p.8.8 "Team Ramp Angles": A/B-C = start, finish, transition in;
    # "46" without its decimal point reads 0.46 in (SOURCES.md S4). The parser must give the
    # values the table holds for every TEAM row, both designations.
    path = next(p for p in bundled_files() if p.stem == "helices")
    team = [row for row in _rows(path) if row["manufacturer"].startswith("TEAM")]
    assert len(team) == 26
    for row in team:
        for prefix, designation in (("", row["designation_as_printed"]),
                                    ("alt_", row["alt_ramp_designation_as_printed"])):
            if not designation:
                continue
            parsed = parse_helix_designation(designation)
            assert parsed == {"start": float(row[f"{prefix}angle_start_deg"]),
                              "finish": float(row[f"{prefix}angle_finish_deg"]),
                              "transition": float(row[f"{prefix}transition_in"])}, designation
    assert parse_helix_designation("R1") == {}
    assert parse_helix_designation("T-1") == {}


def test_setup_values_for_each_kind(parts):
    assert {k: v for k, v in parts.setup_values("gaged-helix-38").items()
            if not k.startswith("part.")} == {"secondary.helix_angle": "38 deg"}
    team = parts.setup_values("team-5133321")
    assert team["secondary.helix_segments"] == [{"angle": "66 deg", "until": "0.46 in"},
                                                {"angle": "44 deg"}]
    assert "transition distance" in team["part.caveat"]
    red = parts.setup_values("gaged-secondary-red")
    assert (red["secondary.spring_rate"], red["secondary.torsion_rate"]) == (
        "14.65 lbf/in", "0.592 lbf*in/deg")
    assert red["part.source"].startswith("github:shua5115/Terps-Racing-Baja-Simulator")
    assert parts.setup_values("polaris-1321849-s43h")["primary.flyweight_mass"] == "43 g"
    belt = parts.setup_values("polaris-3211042")
    assert (belt["belt.outside_length"], belt["belt.top_width"]) == ("47.25 in", "1.375 in")
    with pytest.raises(SetupError, match="not the travel where each one ends"):
        parts.setup_values("polaris-5131161")  # 40-38-36: angles, no breaks
    with pytest.raises(SetupError, match="gives no value a setup can use"):
        parts.setup_values("polaris-5131287")  # R1: profile only in a chart image


def test_setup_values_are_accepted_by_the_setup_loader(parts):
    # Put catalogue parts into the bundled GX9 example the way a loader would expand
    # `spring = "..."`, and validate it with the real setup-file reader.
    path = example_path("baja-gx9-ch440")
    base = tomllib.loads(path.read_text(encoding="utf-8"))
    base.pop("calibration", None)
    for part_id in ("gaged-orange", "polaris-7041080-blue-gold", "gaged-secondary-red",
                    "team-5133321", "gaged-helix-28", "gx9-67-g-weight"):
        document = copy.deepcopy(base)
        fields = {k: v for k, v in parts.setup_values(part_id).items()
                  if not k.startswith("part.")}
        if "primary.spring_points" in fields:
            for name in ("spring_rate", "spring_free_length"):
                document["primary"].pop(name)
            document["primary"]["spring_installed_length"] = "2.5 in"
        if "secondary.helix_segments" in fields:
            document["secondary"].pop("helix_angle")
        for key, value in fields.items():
            section, name = key.split(".")
            document[section][name] = value
        setup = setup_from_dict(document, file=part_id, base_dir=path.parent)
        assert setup.name == "baja-gx9-ch440"
        if part_id == "polaris-7041080-blue-gold":
            assert setup.primary.spring_preload == pytest.approx(120 * LBF, rel=EXACT)


def test_steps_are_ordered_and_families_matched(parts):
    # validation/terps-2024/README.md: GX9 helices 24, 28, 32, 33, 36, 38, 40, 42 deg.
    helices = parts.steps("helix", "GX9")
    assert [round(math.degrees(p.values["helix_angle"]), 9) for p in helices] == \
        [24, 28, 32, 33, 36, 38, 40, 42]
    weights = [p.values["flyweight_mass"] for p in parts.steps("flyweight", "p-85")]
    assert weights == sorted(weights) and len(weights) == 29  # 11-series: no mass printed
    springs = parts.steps("primary_spring", "P-85")  # by force at the installed 2.50 in
    forces = [max(p.values["spring_points"])[1] for p in springs]
    assert forces == sorted(forces)
    belts = parts.steps("belt", "comet 30")  # a belt's series is its family; maker matches
    lengths = [p.values["outside_length"] for p in belts]
    assert len(belts) == 6 and lengths == sorted(lengths)
    with pytest.raises(SetupError, match="matches no family"):
        parts.steps("helix", "dalton")
    with pytest.raises(SetupError, match="matches several families"):
        parts.steps("primary_spring", "polaris pvt")


def test_unknown_part_id_suggests_the_closest(parts):
    with pytest.raises(SetupError, match="did you mean 'gaged-orange'") as info:
        parts.get("gaged-ornage")
    assert isinstance(info.value, ValueError) and info.value.key == "gaged-ornage"
    with pytest.raises(SetupError, match="is a primary_spring, not a helix"):
        parts.get("gaged-orange", kind="helix")


# -- user catalogues ----------------------------------------------------------------------
USER_CSV = """kind,part_id,manufacturer,clutch_family,colour,spring_rate_lbf_per_in,\
free_length_in,torsional_rate_n_mm_per_deg,mass_g,source,confidence,note
primary_spring,,Acme,Acme test clutch,green,72.5,3.1,,,bench test 2025-03-02,high,
secondary_spring,acme-sec-blue,Acme,Acme test clutch,blue,20,,55,,bench test,medium,N*mm/deg
flyweight,,Acme,Acme test clutch,12 g stack,,,,12,scale reading,high,
"""

USER_TOML = """
[[part]]
kind = "helix"
part_id = "acme-helix-40-36"
manufacturer = "Acme"
family = "Acme test clutch"
designation = "40-36 progressive"
helix_segments = [{angle = "40 deg", until = "8 mm"}, {angle = "36 deg"}]
source = "our drawing ACME-123 rev B"

[[part]]
kind = "primary_spring"
manufacturer = "Acme"
colour = "red"
spring_rate = "10 N/mm"
spring_free_length = "80 mm"
source = "bench test"
confidence = "low"
"""


def test_user_csv_and_toml_catalogues_load_with_units(tmp_path):
    csv_path = tmp_path / "mine.csv"
    csv_path.write_text(USER_CSV, encoding="utf-8")
    toml_path = tmp_path / "mine.toml"
    toml_path.write_text(USER_TOML, encoding="utf-8")
    parts = catalogue([csv_path, toml_path])
    green = parts.get("acme-green")
    assert green.values["spring_rate"] == pytest.approx(72.5 * LBF / INCH, rel=EXACT)
    assert green.values["spring_free_length"] == pytest.approx(3.1 * INCH, rel=EXACT)
    assert green.origin.endswith("mine.csv:2")
    blue = parts.get("acme-sec-blue")
    assert blue.values["torsion_rate"] == pytest.approx(55e-3 * 180 / math.pi, rel=EXACT)
    assert parts.get("acme-12-g-stack").values["flyweight_mass"] == pytest.approx(0.012)
    helix = parts.get("acme-helix-40-36")
    (angle_1, until_1), (angle_2, until_2) = helix.values["helix_segments"]
    assert (angle_1, until_1, angle_2) == pytest.approx(
        (math.radians(40), 0.008, math.radians(36)), rel=EXACT)
    assert until_2 is None
    assert helix.setup_values()["secondary.helix_segments"] == [
        {"angle": "40 deg", "until": "8 mm"}, {"angle": "36 deg"}]
    red = parts.get("acme-red")
    assert red.setup_values()["primary.spring_rate"] == "10 N/mm"
    assert red.values["spring_rate"] == pytest.approx(10000.0, rel=EXACT)
    assert len(parts) == len(catalogue()) + 5


def _error(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SetupError) as info:
        load_catalogue_file(path)
    return info.value, str(path)


@pytest.mark.parametrize("header,row,where,message", [
    # a bare number where a unit is needed: the unit belongs in the column name
    ("spring_rate", "60", "row 1 (header), column spring_rate", "needs its unit"),
    # an unknown unit word in the column name
    ("spring_rate_lbf_per_furlong", "60", "row 1 (header), column spring_rate_lbf_per_furlong",
     "unknown unit 'lbf_per_furlong'"),
    # the right unit words but the wrong dimension (a force is not a rate)
    ("spring_rate_lbf", "60", "row 2, column spring_rate_lbf", "dimension"),
    # a unit written in the cell instead of the column name
    ("spring_rate_lbf_per_in", "60 lbf/in", "row 2, column spring_rate_lbf_per_in",
     "expected a number"),
    # a column no kind of part has
    ("sprng_rate_lbf_per_in", "60", "row 1 (header), column sprng_rate_lbf_per_in",
     "unknown column"),
])
def test_user_csv_errors_name_file_row_and_column(tmp_path, header, row, where, message):
    text = f"manufacturer,colour,{header},source\nAcme,green,{row},bench\n"
    error, path = _error(tmp_path, "primary_springs.csv", text)
    assert error.file == path and error.key == where
    assert message in str(error)


def test_user_csv_missing_columns_and_values(tmp_path):
    error, path = _error(tmp_path, "primary_springs.csv",
                         "manufacturer,colour,rate_lbf_per_in\nAcme,green,60\n")
    assert (error.file, error.key) == (path, "row 1 (header), column source")
    error, _ = _error(tmp_path, "mine.csv", "manufacturer,source,mass_g\nAcme,scale,12\n")
    assert error.key == "row 1 (header), column kind"
    error, _ = _error(tmp_path, "flyweights.csv",
                      "manufacturer,designation,mass_g,source\nAcme,a,12,scale\nAcme,b,13,\n")
    assert error.key == "row 3, column source" and "needs a source" in str(error)
    error, _ = _error(tmp_path, "flyweights.csv",
                      "manufacturer,designation,mass_g,source\nAcme,a,-12,scale\n")
    assert error.key == "row 2, column mass_g" and error.value == "-12 g"


@pytest.mark.parametrize("line,key,message", [
    ('spring_rate = 60', "part[0].spring_rate", "no unit"),  # bare number
    ('spring_rate = "60"', "part[0].spring_rate", "no unit"),  # bare number as text
    ('spring_rate = "60 blorf/in"', "part[0].spring_rate", "cannot read"),  # unknown unit
    ('spring_rate = "60 lbf"', "part[0].spring_rate", "dimension"),  # wrong dimension
    ('spring_rat = "60 lbf/in"', "part[0].spring_rat", "did you mean 'spring_rate'"),
])
def test_user_toml_errors_name_file_part_and_key(tmp_path, line, key, message):
    text = f'[[part]]\nkind = "primary_spring"\nmanufacturer = "Acme"\nsource = "bench"\n{line}\n'
    error, path = _error(tmp_path, "mine.toml", text)
    assert (error.file, error.key) == (path, key)
    assert message in str(error)


def test_user_toml_missing_source_and_repeated_ids(tmp_path):
    error, _ = _error(tmp_path, "mine.toml",
                      '[[part]]\nkind = "flyweight"\nmanufacturer = "Acme"\n'
                      'flyweight_mass = "12 g"\n')
    assert error.key == "part[0].source"
    path = tmp_path / "clash.toml"
    path.write_text('[[part]]\nkind = "primary_spring"\npart_id = "gaged-orange"\n'
                    'manufacturer = "Acme"\nspring_rate = "60 lbf/in"\nsource = "x"\n',
                    encoding="utf-8")
    with pytest.raises(SetupError, match="already in the catalogue"):
        catalogue(path)


# -- command line -------------------------------------------------------------------------
def _run(argv, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    parser = argparse.ArgumentParser(prog="cvtlab")
    parts_commands.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    code = parts_commands.run_parts(args)
    return code, capsys.readouterr().out


def test_cli_list_and_show_print_values_and_sources(capsys, monkeypatch, tmp_path):
    code, out = _run(["parts", "list", "--kind", "primary_spring"], capsys, monkeypatch)
    assert code == 0 and "gaged-orange" in out and "60 lbf/in" in out
    assert "github:shua5115/Terps" in out and "team-7042181" not in out
    code, out = _run(["parts", "show", "team-7042181"], capsys, monkeypatch)
    assert code == 0 and "secondary.spring_rate" in out and "56 lbf/in" in out
    assert "p.8.7 'TEAM Driven Springs'" in out and "zinref.ru" in out
    code, out = _run(["parts", "show", "polaris-5131287"], capsys, monkeypatch)
    assert code == 0 and "nothing:" in out
    code, out = _run(["parts", "show", "gaged-orange", "--json"], capsys, monkeypatch)
    record = json.loads(out)
    assert code == 0 and record["setup_values"]["primary.spring_rate"] == "60 lbf/in"
    assert record["source"].startswith("github:")
    mine = tmp_path / "mine.toml"
    mine.write_text(USER_TOML, encoding="utf-8")
    code, out = _run(["parts", "list", "--catalogue", str(mine), "--kind", "helix", "--json"],
                     capsys, monkeypatch)
    ids = [p["part_id"] for p in json.loads(out)]
    assert code == 0 and "acme-helix-40-36" in ids and "gaged-helix-38" in ids
