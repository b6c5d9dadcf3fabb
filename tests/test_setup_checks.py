"""cvtlab.checks (the tuner's checks before buying) and ``cvtlab check``: every number against
a hand calculation from the setup's printed values (the Baja example: orange spring 60 lbf/in,
3 in free, 1.875 in installed; red secondary spring 14.65 lbf/in, 3 in free, 1.825 in
installed, 0.592 lbf*in/deg in pretension hole 6; 38 deg helix at 46.04 mm; governed
3800 rpm with a proportional governor)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import cvtlab
from cvtlab.cli.main import main
from cvtlab.io.overrides import override_setup

IN, LBF = 0.0254, 4.4482216152605


@pytest.fixture(scope="module")
def baja():
    return override_setup(cvtlab.example("baja-gx9-ch440"),
                          ["primary.spring_solid_length=0.9 in",
                           "secondary.spring_solid_length=1.0 in"])


@pytest.fixture(scope="module")
def found(baja):
    return cvtlab.checks(baja, launch_duration="3 s")


def full_shift_travels(setup):
    """Primary and secondary sheave travel at the high-ratio end: s = d + 2 tan(beta)
    (r - r_min) on the primary, x = 2 tan(beta) (r_max - r) on the secondary."""
    rr, p, s = setup.ratio_range, setup.primary, setup.secondary
    primary = p.deadzone + 2 * math.tan(p.sheave_half_angle) * (
        rr.high_primary_radius - p.min_pitch_radius)
    secondary = 2 * math.tan(s.sheave_half_angle) * (s.max_pitch_radius -
                                                     rr.high_secondary_radius)
    return primary, secondary


def test_spring_lengths_and_coil_bind_margins(baja, found):
    s_full, x_full = full_shift_travels(baja)
    got = found.summary
    assert got["primary_travel_full_shift_mm"] == pytest.approx(s_full * 1e3, rel=1e-9)
    assert got["secondary_travel_full_shift_mm"] == pytest.approx(x_full * 1e3, rel=1e-6)
    assert got["primary_coil_bind_margin_mm"] == pytest.approx(
        (1.875 * IN - s_full - 0.9 * IN) * 1e3, rel=1e-9)
    assert got["secondary_coil_bind_margin_mm"] == pytest.approx(
        (1.825 * IN - x_full - 1.0 * IN) * 1e3, rel=1e-6)
    ok = dict(zip(found.columns["check"], found.columns["ok"], strict=True))
    assert ok["primary_coil_bind_margin_mm"] is True
    assert found.failed() == []


def test_spring_forces_installed_and_at_full_shift(baja, found):
    s_full, x_full = full_shift_travels(baja)
    got = found.summary
    assert got["primary_spring_force_installed_lbf"] == pytest.approx(60 * (3 - 1.875),
                                                                      rel=1e-12)
    assert got["primary_spring_force_full_shift_lbf"] == pytest.approx(
        60 * (3 - 1.875 + s_full / IN), rel=1e-9)
    assert got["primary_spring_force_full_shift_n"] == pytest.approx(
        60 * (3 - 1.875 + s_full / IN) * LBF, rel=1e-9)
    assert got["secondary_spring_force_installed_lbf"] == pytest.approx(14.65 * (3 - 1.825),
                                                                        rel=1e-12)
    assert got["secondary_spring_force_full_shift_n"] == pytest.approx(
        14.65 * (3 - 1.825 + x_full / IN) * LBF, rel=1e-6)
    # torsion: kappa (phi0 + x / (r_h tan 38 deg)), in lbf*in with angles in degrees
    twist = math.degrees(x_full / (46.04e-3 * math.tan(math.radians(38))))
    # hole n of the pretension: (n - hole_zero) x hole_pitch (the example's calibrated pitch)
    sec = baja.secondary
    preload = (6 - sec.torsion_hole_zero) * math.degrees(sec.torsion_hole_pitch)
    assert got["secondary_torsion_torque_installed_lbf_in"] == pytest.approx(0.592 * preload,
                                                                             rel=1e-12)
    assert got["secondary_torsion_torque_full_shift_lbf_in"] == pytest.approx(
        0.592 * (preload + twist), rel=1e-6)


def test_overrev_is_the_shift_curves_top_speed_rpm_against_the_governor(baja, found):
    curve = cvtlab.shift_curve(baja).summary
    assert found.summary["top_speed_engine_rpm"] == curve["top_speed_engine_rpm"]
    assert found.summary["overrev_past_governor_rpm"] == pytest.approx(
        curve["top_speed_engine_rpm"] - 3800.0, rel=1e-12)
    # a proportional governor shuts the throttle at the governed (no-load) speed
    assert found.summary["max_engine_speed_rpm"] == pytest.approx(3800.0, rel=1e-12)


def test_launch_slip_energy_is_the_integral_of_slip_power(baja, found):
    fine = cvtlab.simulate(baja, "launch", duration="3 s",
                           solver_options=cvtlab.SolverOptions(output_step=1e-4))
    integral = np.trapezoid(fine["slip_loss_kw"] * 1e3, fine["time_s"])
    # trapezoid on a 0.1 ms grid against the solver's own energy state: 0.1 %
    assert found.summary["launch_slip_energy_j"] == pytest.approx(integral, rel=1e-3)
    assert found.summary["launch_slip_energy_kj"] == pytest.approx(integral / 1e3, rel=1e-3)
    assert 0.0 < found.summary["launch_lock_up_time_s"] < 3.0


def test_air_rows_only_with_an_altitude(baja, found):
    assert "engine_power_share" not in found.summary
    high = override_setup(baja, ["engine.altitude=5000 ft", "engine.air_temperature=25 degC"])
    rows = cvtlab.checks(high, launch=False).summary
    p = 101325.0 * (1 - 0.0065 * 1524.0 / 288.15) ** 5.25588
    assert rows["air_pressure_kpa"] == pytest.approx(p / 1e3, rel=1e-5)
    assert rows["air_density_kg_m3"] == pytest.approx(p / (287.05 * 298.15), rel=1e-5)
    cf = 1.18 * (99e3 / p) * math.sqrt(298.0 / 298.0) - 0.18
    assert rows["engine_power_share"] == pytest.approx(1 / cf, rel=1e-5)


def test_the_result_is_a_table(found):
    frame = found.to_dataframe()
    assert list(frame.columns) == ["check", "label", "value", "unit", "ok", "note"]
    assert len(frame) == len(found.summary)
    data = json.loads(found.to_json())
    assert data["summary"]["primary_spring_force_installed_lbf"] == pytest.approx(67.5)


def test_check_command_prints_and_writes_json(capsys):
    assert main(["check", "baja-gx9-ch440", "--no-launch", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    keys = {row["check"] for row in data["checks"]}
    assert "primary_spring_force_full_shift_lbf" in keys and "overrev_past_governor_rpm" in keys
    assert "launch_slip_energy_j" not in keys
    assert data["low_ratio"] == pytest.approx(3.895, abs=5e-4)  # the summary is kept
    assert main(["check", "baja-gx9-ch440", "--no-launch"]) == 0
    assert "before you buy" in capsys.readouterr().out
