"""The second pass over what a new user meets (issue 8, audited item by item): messages
that name the file, line, option and the value as typed (never an SI float), runs whose
surprising answers come with a warning saying why, and summaries in a tuner's words.

Each test here failed on the code before its fix (main at a77b38e), except the plot,
log-length and terminal-summary tests, which guard earlier fixes of those items (8ee58bd,
2b9b85d, c7d0844) that had no test.
"""

from __future__ import annotations

import json

import pytest

import cvtlab
from cvtlab.cli.main import main
from cvtlab.constants import RPM
from cvtlab.model import build_model

EXAMPLE = "baja-gx9-ch440"


def _run(argv, capsys):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture
def car(tmp_path):
    """The Baja example copied out with its torque CSV: (setup path, CSV path)."""
    assert main(["example", EXAMPLE, "-o", str(tmp_path / "car.toml")]) == 0
    return tmp_path / "car.toml", tmp_path / "kohler-ch440-baja.csv"


# --- where a bad value is, and the value as it was written --------------------------------

def test_a_torque_csv_names_the_line_of_a_bad_number(car, capsys):
    setup, csv = car
    lines = csv.read_text(encoding="utf-8").splitlines()
    row = next(k for k, line in enumerate(lines) if line.startswith("2400,"))
    for bad in ("nan", "inf", "abc"):
        lines[row] = f"2400,{bad}"
        csv.write_text("\n".join(lines) + "\n", encoding="utf-8")
        code, _, err = _run(["check", str(setup)], capsys)
        # the line as an editor numbers it (comments and the header count), not "header"
        assert code == 2 and f"line {row + 1}:" in err and f"'2400,{bad}'" in err, err
        assert "header" not in err
        assert ("finite" in err) == (bad != "abc")


def test_a_dimensionless_field_asks_for_a_plain_number(capsys):
    code, _, err = _run(["check", EXAMPLE, "--set", "driveline.reduction=3 m"], capsys)
    assert code == 2 and "expected a plain number" in err and "(e.g. '')" not in err


@pytest.mark.parametrize("override, shown", [
    ("primary.spring_installed_length=10 in", "'10 in'"),
    ("secondary.spring_installed_length=10 in", "'10 in'"),
    # the error is about the other radius, which the override made too small: in inches
    ("primary.min_pitch_radius=5 in", "'2.775 in'"),
    ("secondary.helix_angle=5 deg", "'5 deg'"),
])
def test_errors_show_values_in_units_not_si_floats(override, shown, capsys):
    code, _, err = _run(["check", EXAMPLE, "--set", override], capsys)
    assert code == 2 and shown in err, err
    # before: "(got 0.254)", "(got 0.08726646259971647)", "travel 0 m"
    assert "(got 0." not in err and "(got 2." not in err and " 0 m;" not in err


def test_a_model_error_about_a_set_field_names_the_option_and_the_typed_value(capsys):
    """Errors found when the model is built (not by the part) used to show the SI value and
    no option: "primary.flyweight_second_moment: ... (got '5.85279e-06 kg*m^2')"."""
    code, _, err = _run(["check", EXAMPLE, "--set",
                         "primary.flyweight_second_moment=0.02 lb*in^2"], capsys)
    assert code == 2 and "--set: primary.flyweight_second_moment" in err
    assert "(got '0.02 lb*in^2')" in err and "0.02 lb*in^2)" in err  # the message's too
    code, _, err = _run(["compare", EXAMPLE, "--set-b", "secondary.helix_angle=5 deg"], capsys)
    assert code == 2 and "--set-b: secondary.helix_angle" in err and "self-locks" in err


def test_a_setup_file_error_shows_the_value_as_written(car, capsys):
    setup, _ = car
    text = setup.read_text(encoding="utf-8")
    assert 'spring_installed_length = "' in text
    start = text.index('spring_installed_length = "')
    end = text.index("\n", start)
    setup.write_text(text[:start] + 'spring_installed_length = "254 mm"' + text[end:],
                     encoding="utf-8")
    code, _, err = _run(["check", str(setup)], capsys)
    assert code == 2 and "car.toml" in err and "(got '254 mm')" in err


def test_gearbox_shift_speed_below_the_launch_speed_names_the_option(capsys):
    code, _, err = _run(["gearbox", EXAMPLE, "--shift-speed", "100 rpm"], capsys)
    # the launch clutch holds the engine at the power peak, 3022 rpm (cvtlab check)
    assert code == 2 and "--shift-speed" in err and "(got '100 rpm')" in err
    assert "3022 rpm" in err and "launch_speed" not in err and "316.5" not in err


def test_a_log_column_without_a_unit_gets_a_unit_of_its_kind(tmp_path, capsys):
    path = tmp_path / "run.csv"
    path.write_text("t,rpm,wheel\n" + "".join(f"{k * 10},{2000 + 10 * k},{2 * k}\n"
                                               for k in range(300)))
    code, _, err = _run(["log-metrics", str(path), "--map",
                         "time=t,engine_speed=rpm,wheel_speed=wheel"], capsys)
    assert code == 2 and "'t [ms]'" in err and "--units time=ms" in err
    assert "[rpm]" not in err  # a time column was offered rpm


def test_idle_at_or_above_the_governed_speed_is_refused(capsys):
    code, _, err = _run(["check", EXAMPLE, "--set", "engine.idle_speed=5000 rpm"], capsys)
    assert code == 2 and "engine.idle_speed" in err and "3800 rpm" in err
    assert "(got '5000 rpm')" in err


def test_fixed_ratio_options_are_named_as_typed(capsys):
    code, _, err = _run(["fixed-ratio", "thesis-arctic-cat-2004", "--ratio", "-1"], capsys)
    assert code == 2 and "--ratio" in err and "(got '-1')" in err
    code, _, err = _run(["fixed-ratio", "thesis-arctic-cat-2004", "--equilibrium-speed",
                         "153 rpm"], capsys)
    assert code == 2 and "--equilibrium-speed" in err and "--torque" in err


def test_a_scenario_without_its_required_option_names_it(capsys):
    for scenario, option in (("cruise", "--speed"), ("throttle", "--throttle-table")):
        code, _, err = _run(["simulate", EXAMPLE, "--scenario", scenario], capsys)
        assert code == 2 and f"needs {option}" in err
        assert "positional argument" not in err


# --- runs that give a real but surprising answer say why ------------------------------------

def test_a_clutch_that_never_engages_is_said_by_the_run_as_by_the_curve(capsys):
    """45 g per arm: the flyweights balance the spring at the model's closing speed, ~4270
    rpm, above the 3800 rpm the mechanical governor settles to and above the ~4050 rpm the
    free-revving engine flares to before the lagging governor closes the throttle.
    shift-curve and check refuse it; the run (a real run that stands still) says the same
    reason instead of a silent table of zeros."""
    override = ["--set", "primary.flyweight_mass=45 g"]
    closing = build_model(cvtlab.example(EXAMPLE, [override[1]])).engage_speed / RPM
    assert closing > 3800
    code, _, err = _run(["shift-curve", EXAMPLE, *override], capsys)
    assert code == 2 and f"{closing:.0f} rpm" in err
    reason = err.split("never engages: ")[1].strip()
    code, _, err = _run(["simulate", EXAMPLE, *override, "--duration", "5 s"], capsys)
    assert code == 0 and "did not get going" in err
    assert reason in " ".join(err.split())


@pytest.mark.parametrize("argv, expected", [
    (["--extra-mass", "1e6 lb", "--duration", "5 s"], "does not overcome the load"),
    (["--scenario", "hill", "--grade", "45 deg", "--duration", "10 s"], "rolled back"),
    (["--scenario", "hill", "--grade", "-20 deg", "--duration", "20 s"],
     "above the 3800 rpm it settles to on its own power"),
])
def test_runs_that_stand_still_roll_back_or_over_rev_are_warned(argv, expected, capsys):
    code, _, err = _run(["simulate", EXAMPLE, *argv], capsys)
    assert code == 0 and err.startswith("warning:") and expected in " ".join(err.split()), err


def test_the_bundled_launches_have_nothing_to_warn_about(capsys):
    for name in ("baja-gx9-ch440", "thesis-arctic-cat-2004", "peer-reference-b"):
        code, _, err = _run(["simulate", name, "--duration", "10 s"], capsys)
        assert code == 0 and err == "", (name, err)


def test_check_prints_a_warning_once(capsys):
    code, _, err = _run(["check", EXAMPLE, "--set", "primary.spring_installed_length=2.9 in"],
                        capsys)
    lines = [line for line in err.splitlines() if line.startswith("warning:")]
    # the curve and the launch both find the 896 rpm engagement: one line, one wording
    assert code == 0 and len(lines) == 1 and "896 rpm, below the 1980 rpm idle" in lines[0]


def test_the_top_ratio_is_reported_only_where_the_vehicle_gets_there():
    import cvtlab
    from cvtlab.api import shift_curve

    # the thesis sled tops out at 69.5 mph at ratio 1.07 on its governor, short of its 0.893
    # high ratio; it used to say "top ratio from 84 mph", beyond its own top speed
    thesis = shift_curve(cvtlab.example("thesis-arctic-cat-2004"))
    assert thesis["cvt_ratio"].min() > thesis.meta["ratio_high"] * 1.1
    assert thesis.summary["shift_end_vehicle_speed_mps"] is None
    baja = shift_curve(cvtlab.example(EXAMPLE)).summary
    assert 0 < baja["shift_end_vehicle_speed_mps"] < baja["top_vehicle_speed_mps"]


# --- summaries in a tuner's words ---------------------------------------------------------

@pytest.mark.parametrize("argv, groups, json_only", [
    (["simulate", EXAMPLE, "--duration", "10 s"], ("launch", "shift", "performance",
                                                  "end of the run"), "held_shift_band"),
    (["shift-curve", EXAMPLE], ("engagement", "shift", "top speed", "power band", "belt"),
     "held_shift_definition"),
    (["fixed-ratio", "thesis-arctic-cat-2004", "--ratio", "2.5"], ("equilibrium", "spin-up"),
     "driver_work_j"),
])
def test_terminal_summaries_show_what_a_tuner_reads(argv, groups, json_only, capsys):
    """Grouped, labelled, every speed in m/s with mph, nothing unreached (None, -inf), no raw
    tuples or internal rows; every key still in --json (guards 2b9b85d / c7d0844)."""
    code, out, _ = _run(argv, capsys)
    assert code == 0
    lines = out.splitlines()
    for group in groups:
        assert any(line.strip("│ ").strip() == group for line in lines), group
    for bad in ("None", "inf", "nan", "held_shift_band", "controller_integral", "(0.", "_rpm",
                "_mps"):
        assert bad not in out, bad
    assert all("mph)" in line for line in lines if " m/s " in line)
    code, out, _ = _run([*argv, "--json"], capsys)
    assert json_only in json.loads(out)["summary"]


def test_the_gearbox_summary_is_grouped_and_in_units(capsys):
    code, out, _ = _run(["gearbox", EXAMPLE], capsys)
    assert code == 0
    for text in ("top speed both reach", "m/s (", "mph)", "upshifts at", " % ", " kW (",
                 " hp)"):
        assert text in out, text
    assert "common_top_speed_mps" not in out and "power_band_share" not in out
    code, out, _ = _run(["gearbox", EXAMPLE, "--json"], capsys)
    assert "common_top_speed_mps" in json.loads(out)["comparison"]  # every key in --json


def test_the_compare_table_is_labelled_and_in_units(capsys):
    code, out, _ = _run(["compare", EXAMPLE, "--set-b", "secondary.helix_angle=34 deg"],
                        capsys)
    assert code == 0 and "held shift speed" in out and "shift_out_speed_rpm" not in out
    assert "+111 rpm" in out  # the steeper helix holds 111 rpm higher (2954 -> 3066 rpm)
    assert "points" in out  # a share's difference, in percentage points


# --- plots -------------------------------------------------------------------------------

def test_plots_read_as_their_issue_asked():
    """belt.png: one speed axis; the held-shift label over the middle of the shift; overlays
    in colours no phase uses and apart from each other; a logged run's engine and wheel in
    different colours."""
    pytest.importorskip("matplotlib")
    import matplotlib.colors as mcolors

    import cvtlab
    from cvtlab.api import shift_curve
    from cvtlab.examples import example_logs
    from cvtlab.io.logs import read_log
    from cvtlab.plotting.shift_curve import PHASE_COLORS, plot_belt, plot_shift_curve

    setup = cvtlab.example(EXAMPLE)
    curve = shift_curve(setup)
    top, bottom = plot_belt(curve).axes
    assert top.get_xlim() == bottom.get_xlim()
    back = shift_curve(setup, direction="down")
    other = shift_curve(cvtlab.example(EXAMPLE, ["secondary.helix_angle=34 deg"]))
    ax = plot_shift_curve(curve, overlays=[back, other], labels=["backshift", "B"]).axes[0]
    label = next(t for t in ax.texts if t.get_text().startswith("held shift"))
    shifting = curve["phase"] == "shift"
    v = curve["vehicle_speed_mps"][shifting] / 0.44704
    assert label.xy[0] == pytest.approx(0.5 * (v.min() + v.max()))
    phases = {mcolors.to_hex(c) for c in PHASE_COLORS.values()}
    dashed = [mcolors.to_hex(line.get_color()) for line in ax.lines
              if line.get_label() in ("backshift", "B")]
    assert len(dashed) == 2 and len(set(dashed)) == 2 and not set(dashed) & phases
    log = read_log(example_logs() / "8-6-24-tune1-2.log")
    run = cvtlab.simulate(setup, "launch", duration=6.0)
    rpm_axes = run.plot(overlays=[log], labels=["measured"]).axes[0]
    colours = {line.get_label(): mcolors.to_hex(line.get_color()) for line in rpm_axes.lines}
    assert colours["measured: engine"] != colours["measured: wheel"]


def test_a_run_compared_with_a_log_lasts_as_long_as_the_log(tmp_path, capsys):
    from cvtlab.examples import example_logs
    from cvtlab.io.logs import read_log

    log = example_logs() / "8-6-24-tune1-2.log"
    length = float(read_log(log)["time_s"][-1])
    code, out, _ = _run(["simulate", EXAMPLE, "--compare-log", str(log), "--json"], capsys)
    assert code == 0
    assert json.loads(out)["meta"]["duration_s"] == pytest.approx(length, abs=0.01)
    assert length < 10.0  # the log's launch window (5.46 s), not the default 30 s
