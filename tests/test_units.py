"""The unit table (cvtlab.unit_table, generated from pint) against pint itself, and the
fast reading of setup quantities against pint's."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cvtlab import units
from cvtlab.unit_table import DIMENSION_VECTORS, UNITS

BASE = ("[length]", "[mass]", "[time]", "[temperature]", "[current]", "[substance]",
        "[luminosity]")


@pytest.mark.parametrize("symbol", sorted(UNITS))
def test_every_table_unit_is_pints(symbol):
    factor, dims = UNITS[symbol]
    quantity = units.registry().Quantity(1.0, symbol).to_base_units()
    assert factor == pytest.approx(quantity.magnitude, rel=1e-15)
    assert dims == tuple(int(quantity.dimensionality.get(b, 0)) for b in BASE)


def test_every_setup_dimension_vector_is_pints():
    ureg = units.registry()
    for name, unit in units.DIMENSIONS.items():
        dims = (ureg.Unit(unit) if unit else ureg.dimensionless).dimensionality
        assert DIMENSION_VECTORS[name] == tuple(int(dims.get(b, 0)) for b in BASE), name


# (dimension, units that fit it) for random expressions
FITTING = {"length": ["mm", "in", "ft", "m", "cm"], "mass": ["g", "kg", "lb", "oz"],
           "stiffness": ["lbf/in", "N/m", "N/mm", "kN/m"], "torque": ["lbf*ft", "N*m", "lbf*in"],
           "angular_speed": ["rpm", "rad/s", "deg/s", "turn/min"],
           "inertia": ["kg*m^2", "lb*in^2", "g*cm**2"],
           "torsion_stiffness": ["lbf*in/deg", "N*m/rad"], "angle": ["deg", "rad", "turn"],
           "inverse_length": ["1/mm", "1/in"], "linear_damping": ["N*s/m", "lbf/mph"]}


@settings(max_examples=150, deadline=None)
@given(dimension=st.sampled_from(sorted(FITTING)), number=st.floats(-1e4, 1e4),
       pick=st.integers(0, 10))
def test_fast_reading_equals_pints(dimension, number, pick):
    unit = FITTING[dimension][pick % len(FITTING[dimension])]
    text = f"{number!r} {unit}"
    fast = units._fast_si(text, dimension)
    assert fast is not None, text  # every unit here is in the table
    slow = float(units.parse_quantity(text, dimension).to(units.DIMENSIONS[dimension] or "")
                 .magnitude)
    assert fast == pytest.approx(slow, rel=1e-12, abs=1e-300), text


@pytest.mark.parametrize("text, dimension", [("5 Hz", "angular_speed"), ("3", "length"),
                                              ("2 kg", "length"), ("nan mm", "length"),
                                              ("40 degC", "time")])
def test_what_the_table_does_not_read_goes_to_pint(text, dimension):
    assert units._fast_si(text, dimension) is None  # pint reads it, or says why not
    with pytest.raises(units.UnitError):
        units.to_si(text, dimension)


def test_reading_a_setup_needs_no_registry():
    import subprocess
    import sys

    code = ("import sys, cvtlab; s = cvtlab.example('baja-gx9-ch440'); "
            "cvtlab.build_model(s); print('pint' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"
    assert math.isclose(units.to_si("1 nautical_mile", "length"), 1852.0, rel_tol=1e-12)
