"""What a new user gets wrong, and what cvtlab must answer: a clear error (exit 2) naming
the file, the field and the value, or a warning where the answer is real but surprising;
never a traceback, a silent NaN or a half-written file.

Each test here failed before the fix it guards (the audit of a clean install driven through
every README command, ~220 bad inputs and 2,400 random valid setups).
"""

from __future__ import annotations

import pytest

from cvtlab.cli.main import main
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
