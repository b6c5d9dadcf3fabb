"""Sweeps (serial == Dask, resume), the sensitivity table against finite differences of full
runs, and advice on deliberately mistuned setups."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import cvtlab
from cvtlab.io.overrides import override_setup

AXES = ["secondary.helix_angle=30..42 deg step 6", "primary.flyweight_mass=125..145 g step 10"]


def test_sweep_grid_matches_single_runs():
    setup = cvtlab.example("baja-gx9-ch440")
    result = cvtlab.sweep(setup, AXES)
    assert len(result) == 9
    for i in (0, 4, 8):
        angle, mass = result["secondary.helix_angle_deg"][i], result["primary.flyweight_mass_g"][i]
        own = override_setup(setup, [f"secondary.helix_angle={angle} deg",
                                     f"primary.flyweight_mass={mass} g"])
        held = float(cvtlab.shift_metrics(own)["held_shift_speed_rpm"][0])
        assert result["held_shift_speed_rpm"][i] == pytest.approx(held, abs=0.5)


def test_serial_equals_parallel_sweep():
    pytest.importorskip("dask.distributed")
    setup = cvtlab.example("baja-gx9-ch440")
    serial = cvtlab.sweep(setup, AXES, chunk_rows=2)
    parallel = cvtlab.sweep(setup, AXES, chunk_rows=2, workers=2, processes=False)
    assert list(serial["setup_hash"]) == list(parallel["setup_hash"])
    for name in ("engagement_speed_rpm", "held_shift_speed_rpm", "shift_rise_rpm"):
        np.testing.assert_array_equal(serial[name], parallel[name])


def test_sweep_resume_skips_finished_rows(tmp_path, monkeypatch):
    from cvtlab.tuning import sweep as module

    setup = cvtlab.example("baja-gx9-ch440")
    output = tmp_path / "sweep.csv"
    calls = []
    original = module.run_chunk

    def interrupted(shared, chunk):
        if len(calls) == 2:
            raise KeyboardInterrupt  # the third chunk never finishes
        calls.append(len(chunk[3]))
        return original(shared, chunk)

    monkeypatch.setattr(module, "run_chunk", interrupted)
    with pytest.raises(KeyboardInterrupt):
        cvtlab.sweep(setup, AXES, output=output, chunk_rows=3)
    sidecar = module.sidecar_path(output)
    assert not output.exists() and len(sidecar.read_text().splitlines()) == 6
    with sidecar.open("a") as handle:  # a crash mid-write leaves half a line
        handle.write('{"setup_hash": "trunc')
    calls.clear()
    monkeypatch.setattr(module, "run_chunk", lambda shared, chunk: (calls.append(
        len(chunk[3])), original(shared, chunk))[1])
    resumed = cvtlab.sweep(setup, AXES, output=output, chunk_rows=3)
    assert calls == [3] and resumed.summary["resumed_rows"] == 6
    assert output.exists() and not sidecar.exists()
    fresh = cvtlab.sweep(setup, AXES)
    np.testing.assert_allclose(resumed["held_shift_speed_rpm"], fresh["held_shift_speed_rpm"])


def test_sweep_writes_parquet_and_plots(tmp_path):
    pytest.importorskip("pyarrow")
    pytest.importorskip("matplotlib")
    import pandas as pd

    setup = cvtlab.example("baja-gx9-ch440")
    result = cvtlab.sweep(setup, AXES, output=tmp_path / "s.parquet")
    frame = pd.read_parquet(tmp_path / "s.parquet")
    np.testing.assert_allclose(frame["held_shift_speed_rpm"], result["held_shift_speed_rpm"])
    result.plot(tmp_path / "s.png")
    assert (tmp_path / "s.png").stat().st_size > 1000


def test_sensitivity_agrees_with_finite_differences_of_full_runs():
    """Each entry against the test's own central difference: the setup rebuilt from text
    overrides, a full shift curve and a full time-domain launch on either side."""
    setup = cvtlab.example("baja-gx9-ch440")
    table = cvtlab.sensitivity(setup, distance="200 ft")
    helix = math.degrees(setup.secondary.helix_angle)
    mass = setup.primary.flyweight_mass * 1e3
    for knob, plus, minus in (
            ("secondary.helix_angle", f"secondary.helix_angle={helix + 2} deg",
             f"secondary.helix_angle={helix - 2} deg"),
            ("primary.flyweight_mass", f"primary.flyweight_mass={mass + 1} g",
             f"primary.flyweight_mass={mass - 1} g")):
        sides = [override_setup(setup, [text]) for text in (plus, minus)]
        held = [float(cvtlab.shift_metrics(s)["held_shift_speed_rpm"][0]) for s in sides]
        top = [cvtlab.shift_curve(s).summary["top_vehicle_speed_mps"] for s in sides]
        engage = [cvtlab.shift_curve(s).summary["engagement_speed_rpm"] for s in sides]
        drag = [cvtlab.simulate(s, "drag", distance="200 ft").summary["elapsed_time_s"]
                for s in sides]
        assert table.per_unit(knob, "held_shift_speed_rpm") == pytest.approx(
            (held[0] - held[1]) / 2, abs=0.05)
        assert table.per_unit(knob, "top_vehicle_speed_mps") == pytest.approx(
            (top[0] - top[1]) / 2, abs=1e-6)
        assert table.per_unit(knob, "engagement_speed_rpm") == pytest.approx(
            (engage[0] - engage[1]) / 2, abs=0.2)
        assert table.per_unit(knob, "drag_time_s") == pytest.approx(
            (drag[0] - drag[1]) / 2, abs=2e-3)
    # altitude: the setup has none (no correction), so the row is sea level to 1,000 ft
    sides = [override_setup(setup, [f"engine.altitude={feet} ft"]) for feet in (1000, 0)]
    held = [float(cvtlab.shift_metrics(s)["held_shift_speed_rpm"][0]) for s in sides]
    assert table.per_unit("engine.altitude", "held_shift_speed_rpm") == pytest.approx(
        held[0] - held[1], abs=0.05)
    assert held[0] < held[1]  # thinner air, less torque: the clutch holds a lower rpm


@pytest.mark.parametrize("overrides, part", [
    (["primary.flyweight_mass=165 g"], "primary.flyweight_mass"),
    (["primary.spring_installed_length=2.25 in"], "primary.spring_installed_length"),
])
def test_advice_names_the_part_that_was_mistuned(overrides, part):
    good = cvtlab.advise("baja-gx9-ch440")
    bad = cvtlab.advise(cvtlab.example("baja-gx9-ch440", overrides))
    assert part not in list(good["part"])[:2] or part == "primary.flyweight_mass"
    assert part in list(bad["part"])
    finding = bad.findings[list(bad["part"]).index(part)]
    assert "rpm" in finding.change and finding.rule


def test_cli_tune_writes_toml_and_json(tmp_path, capsys):
    from cvtlab.cli.main import main

    out = tmp_path / "tuned.toml"
    code = main(["tune", "baja-gx9-ch440", "--target", "held_shift=3050 rpm +- 20 rpm",
                 "--verify", "1", "-o", str(out), "--json"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["candidates"][0]["targets_met"]
    tuned = cvtlab.load_setup(out)
    assert any("cvtlab tune" in v.get("source", "") for v in tuned.annotations.values())


def test_latin_hypercube_draws_scipys_points():
    """The sweep's own Latin hypercube (no scipy.stats import at start-up) is scipy's."""
    from scipy.stats import qmc

    from cvtlab.tuning.sweep import latin_hypercube

    for count, dimensions, seed in ((1, 1, 0), (7, 3, 42), (10000, 4, 0)):
        expected = qmc.LatinHypercube(d=dimensions, seed=seed).random(count)
        np.testing.assert_array_equal(latin_hypercube(count, dimensions, seed), expected)


def test_sensitivity_per_preload_hole_moves_the_hole_of_a_hole_setup():
    """The Baja car gives its pretension as hole 6 (the twist derived from it): the preload
    row varies the hole, one whole hole either side, and agrees with the test's own central
    difference of full runs at holes 5 and 7 (setups rebuilt from text overrides)."""
    setup = cvtlab.example("baja-gx9-ch440")
    hole = setup.secondary.torsion_preload_hole
    assert hole == 6
    table = cvtlab.sensitivity(setup, distance="200 ft", bands=False)
    per_hole = table.per_unit("secondary.torsion_preload", "held_shift_speed_rpm")
    assert abs(per_hole) > 10.0  # a hole moves the held shift by tens of rpm
    row = list(table["knob"]).index("secondary.torsion_preload_hole")
    assert table["unit"][row] == "per preload hole" and table["step_si"][row] == 1.0
    sides = [override_setup(setup, [f"secondary.torsion_preload_hole={h}"])
             for h in (hole + 1, hole - 1)]
    assert sides[0].secondary.torsion_preload - sides[1].secondary.torsion_preload == \
        pytest.approx(2 * setup.secondary.torsion_hole_pitch)
    held = [float(cvtlab.shift_metrics(s)["held_shift_speed_rpm"][0]) for s in sides]
    top = [cvtlab.shift_curve(s).summary["top_vehicle_speed_mps"] for s in sides]
    drag = [cvtlab.simulate(s, "drag", distance="200 ft").summary["elapsed_time_s"]
            for s in sides]
    # the table's entries against the test's own differences; tolerances as for the
    # other knobs (the held shift is a weighted median over travel nodes: 0.05 rpm)
    assert per_hole == pytest.approx((held[0] - held[1]) / 2, abs=0.05)
    assert table.per_unit("secondary.torsion_preload_hole", "top_vehicle_speed_mps") == \
        pytest.approx((top[0] - top[1]) / 2, abs=1e-6)
    assert table.per_unit("secondary.torsion_preload_hole", "drag_time_s") == \
        pytest.approx((drag[0] - drag[1]) / 2, abs=2e-3)


def test_tune_sweep_and_advice_move_the_hole_of_a_hole_setup():
    from cvtlab.tuning.advise import _curve_slope
    from cvtlab.tuning.knobs import knob_key

    setup = cvtlab.example("baja-gx9-ch440")
    key = knob_key("secondary.torsion_preload", setup)
    assert key == "secondary.torsion_preload_hole"
    # the bare knob is the hole: whole holes, written as a hole
    result = cvtlab.tune(setup, ["held_shift=3050 rpm +- 20 rpm"],
                         vary=["secondary.torsion_preload"], verify=1)
    assert result.summary["varied"] == [key]
    (chosen,) = result.summary["chosen_overrides"]
    assert chosen.startswith(f"{key}=") and float(chosen.split("=")[1]).is_integer()
    assert result.setup.secondary.torsion_preload_hole == int(chosen.split("=")[1]) != 6
    # a twist range on a hole setup snaps to the setup's own holes and is written as one
    twist = cvtlab.tune(setup, ["held_shift=3050 rpm +- 20 rpm"],
                        vary=["secondary.torsion_preload=40..120 deg"], verify=1)
    assert twist.summary["chosen_overrides"] == [chosen]
    # a sweep's quasi-static and time-domain metrics both move with the hole
    swept = cvtlab.sweep(setup, [f"{key}=5..7"], time_domain=True)
    assert list(swept[key]) == [5.0, 6.0, 7.0]
    for name in ("held_shift_speed_rpm", "time_domain_held_shift_speed_rpm"):
        assert np.all(np.diff(swept[name]) > 5.0), name
    own = override_setup(setup, [f"{key}=7"])
    assert swept["held_shift_speed_rpm"][2] == pytest.approx(
        float(cvtlab.shift_metrics(own)["held_shift_speed_rpm"][0]), abs=0.5)
    # the twist itself, given as a range, is varied as a twist on every tier
    turned = cvtlab.sweep(setup, ["secondary.torsion_preload=40..80 deg step 40"],
                          time_domain=True)
    assert np.diff(turned["time_domain_held_shift_speed_rpm"])[0] > 5.0
    with pytest.raises(cvtlab.SetupError, match="not both"):
        cvtlab.sweep(setup, [f"{key}=5..7", "secondary.torsion_preload=40..80 deg step 40"])
    with pytest.raises(cvtlab.SetupError, match="whole number"):
        cvtlab.sweep(setup, [f"{key}=5..7 step 0.5"])
    # advice's backshift slope per hole is the hole's, not a twist the hole overrides
    assert abs(_curve_slope(setup, key, "top_speed_engine_rpm", "15 %")) > 1.0


def test_sensitivity_without_bands_says_they_were_not_asked():
    setup = cvtlab.example("baja-gx9-ch440")  # carries a calibration covariance
    from cvtlab.tuning.bands import calibration_covariance

    assert calibration_covariance(setup) is not None
    table = cvtlab.sensitivity(setup, time_domain=False, bands=False)
    assert table.summary["bands"] == "not asked (bands=False)"
    assert np.isnan(table["d_held_shift_speed_rpm_band"]).all()
    plain = cvtlab.sensitivity("thesis-arctic-cat-2004", time_domain=False, bands=False)
    assert plain.summary["bands"] == "none (the setup carries no calibration covariance)"


def test_sensitivity_command_without_bands(capsys):
    """``--no-bands`` runs the table once: no band column entries, the summary says why."""
    from cvtlab.cli.main import main

    code = main(["sensitivity", "baja-gx9-ch440", "--quasi-static", "--no-bands", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["summary"]["bands"] == "not asked (bands=False)"
    assert all(row["d_held_shift_speed_rpm_band"] is None
               or math.isnan(row["d_held_shift_speed_rpm_band"]) for row in out["rows"])
