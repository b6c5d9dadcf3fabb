"""A calibration record whose parameters include entries of a list of tables
(``primary.ramp[2].angle``, as ``cvtlab calibrate --fit`` accepts them) loads back.

Regression: ``cvtlab calibrate ... --fit "primary.ramp[1].length,primary.ramp[2].angle"``
wrote a setup that the loader refused ("unknown key 'primary.ramp[1].length'").
"""

import numpy as np
import pytest

import cvtlab
from cvtlab.constants import DEG
from cvtlab.errors import SetupError
from cvtlab.io.calibration_record import read_covariance
from cvtlab.io.setup_file import setup_from_dict
from cvtlab.io.toml_writer import setup_document
from cvtlab.tuning.bands import covariance_record

KEYS = ("primary.ramp[1].length", "primary.ramp[2].angle", "engine.torque_scale")
ERRORS = np.array([3.4e-3, 0.6 * DEG, 0.03])  # m, rad, dimensionless
CORRELATION = np.array([[1.0, -0.5, 0.1], [-0.5, 1.0, 0.2], [0.1, 0.2, 1.0]])


def _document(keys=KEYS, errors=ERRORS):
    document = setup_document(cvtlab.example("baja-gx9-ch440"))
    record = covariance_record(keys, errors, CORRELATION[:len(keys), :len(keys)])
    document["calibration"] = {**document.get("calibration", {}), **record}
    return document


def test_ramp_entry_errors_round_trip_in_their_dimension():
    again = setup_from_dict(_document(), file="entries.toml")
    covariance = read_covariance(again.calibration)
    assert covariance.keys == KEYS
    np.testing.assert_allclose(covariance.standard_errors, ERRORS, rtol=1e-3)


@pytest.mark.parametrize("key", ["primary.ramp[1].kind", "primary.ramp[1].nonsense",
                                 "primary.flyweight_mass[1].length"])
def test_an_entry_that_is_not_a_quantity_names_the_key(key):
    document = _document()
    document["calibration"]["parameters"] = [key, *KEYS[1:]]
    with pytest.raises(SetupError) as caught:
        setup_from_dict(document, file="bad.toml")
    assert caught.value.key == "calibration.parameters"
    assert key in str(caught.value)
