"""Prediction bands: first-order propagation of a calibration's covariance.

Reference: var(m) = J C J^T for a metric linear in the parameters is exact (no
linearisation error), so a linear metric with a known Jacobian checks the propagation to
rounding; the covariance record round-trips through the TOML writer and the loader.
"""

import math

import numpy as np
import pytest

import cvtlab
from cvtlab.errors import SetupError
from cvtlab.io.calibration_record import Covariance, read_covariance
from cvtlab.io.setup_file import setup_from_dict
from cvtlab.io.toml_writer import setup_document
from cvtlab.tuning.bands import band_text, covariance_record, prediction_bands

KEYS = ("primary.deadzone", "engine.torque_scale")
ERRORS = np.array([0.4e-3, 0.02])  # m, dimensionless
CORRELATION = np.array([[1.0, -0.6], [-0.6, 1.0]])


def _linear(setup):
    # a metric linear in both parameters: 2000 rpm per mm of dead zone, -300 rpm per unit
    return {"made_up_rpm": 2e6 * setup.primary.deadzone - 300 * setup.engine.torque_scale,
            "missing_rpm": None}


def test_linear_metric_band_is_exact():
    setup = cvtlab.example("baja-gx9-ch440")
    covariance = Covariance(KEYS, ERRORS, CORRELATION)
    bands = prediction_bands(setup, _linear, covariance=covariance)
    jacobian = np.array([2e6, -300.0])
    expected = math.sqrt(jacobian @ (CORRELATION * np.outer(ERRORS, ERRORS)) @ jacobian)
    assert bands["made_up_rpm"].standard_error == pytest.approx(expected, rel=1e-9)
    assert bands["made_up_rpm"].value == pytest.approx(_linear(setup)["made_up_rpm"])
    assert "missing_rpm" not in bands  # no value, no band: never a NaN
    assert band_text("made_up_rpm", bands["made_up_rpm"]).endswith(" rpm")


def test_record_round_trips_through_the_setup_file():
    setup = cvtlab.example("baja-gx9-ch440")
    record = covariance_record(KEYS, ERRORS, CORRELATION)
    document = setup_document(setup)
    document["calibration"] = {**document.get("calibration", {}), **record}
    again = setup_from_dict(document, file="round-trip.toml")
    covariance = read_covariance(again.calibration)
    assert covariance.keys == KEYS
    np.testing.assert_allclose(covariance.standard_errors, ERRORS, rtol=1e-3)
    np.testing.assert_allclose(covariance.correlation, CORRELATION)


@pytest.mark.parametrize(("change", "key"), [
    ({"standard_errors": ["0.4"]}, "calibration.standard_errors"),
    ({"standard_errors": ["0.4", "0.02"]}, "calibration.standard_errors (primary.deadzone)"),
    ({"parameters": ["primary.nonsense", "engine.torque_scale"]}, "calibration.parameters"),
    ({"correlation": [[1.0, 0.2], [0.3, 1.0]]}, "calibration.correlation"),
    ({"correlation": [[1.0, 2.0], [2.0, 1.0]]}, "calibration.correlation"),
    ({"correlation": [[1.0]]}, "calibration.correlation"),
])
def test_malformed_record_names_the_key(change, key):
    document = setup_document(cvtlab.example("baja-gx9-ch440"))
    record = {**covariance_record(KEYS, ERRORS, CORRELATION), **change}
    document["calibration"] = {**document.get("calibration", {}), **record}
    with pytest.raises(SetupError) as caught:
        setup_from_dict(document, file="bad.toml")
    assert caught.value.key == key
    assert "bad.toml" in str(caught.value)


def test_no_covariance_is_a_clear_error():
    setup = cvtlab.example("peer-reference-b")
    with pytest.raises(SetupError, match="no calibration covariance"):
        prediction_bands(setup, _linear)
