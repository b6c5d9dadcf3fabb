"""The inverse solve and the tune command: a known tune recovered from its own metrics,
targets parsed with clear errors, snapping to real parts, the chosen tune written with its
provenance."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cvtlab
from cvtlab.errors import SetupError
from cvtlab.io.overrides import override_setup
from cvtlab.tuning.evaluate import quasi_static
from cvtlab.tuning.inverse import solve
from cvtlab.tuning.knobs import parse_axis, value_of
from cvtlab.tuning.targets import parse_target


def _metrics_of(setup):
    """Engagement and held shift of a setup by its own batch run (no tune arrays)."""
    found = cvtlab.shift_metrics(setup)
    return float(found["engagement_speed_rpm"][0]), float(found["held_shift_speed_rpm"][0])


@pytest.mark.parametrize("name, identifiable", [("baja-gx9-ch440", True),
                                                ("peer-reference-b", True),
                                                ("thesis-arctic-cat-2004", False)])
def test_inverse_recovers_a_known_tune(name, identifiable):
    """Perturb the helix and the flyweights, compute the metrics of that tune through the
    ordinary override path, then solve back from the original setup: the metrics are met
    to the 10 rpm tolerance and the two knobs come back to the perturbed values. (On the
    thesis sled the held shift runs into the governor and barely moves with the helix, so
    several helix angles meet it: only the metrics are checked there.)"""
    setup = cvtlab.example(name)
    mass = value_of(setup, "primary.flyweight_mass")
    helix = value_of(setup, "secondary.helix_angle")
    from cvtlab.tuning.knobs import overrides

    # a weight of the same shape, 8 % heavier (its moments scale with it where given)
    heavier = overrides(setup, {"primary.flyweight_mass": mass * 1.08}, [])
    truth = override_setup(setup, [*heavier,
                                   f"secondary.helix_angle={math.degrees(helix) - 3:.6f} deg"])
    engage, held = _metrics_of(truth)
    axes = [parse_axis("primary.flyweight_mass", setup, require_range=False),
            parse_axis(f"secondary.helix_angle={math.degrees(helix) - 8:.3f}.."
                       f"{math.degrees(helix) + 8:.3f} deg", setup)]
    targets = [parse_target(f"engagement={engage:.4f} rpm +- 10 rpm"),
               parse_target(f"held_shift={held:.4f} rpm +- 10 rpm")]

    def evaluate(values):
        return quasi_static(setup, {a.key: values[:, j] for j, a in enumerate(axes)})

    solution = solve(evaluate, targets, axes, [mass, helix])
    assert solution.met[0]
    found_mass, found_helix = solution.values[0]
    assert abs(solution.metrics["engagement_speed_rpm"][0] - engage) <= 10.0
    assert abs(solution.metrics["held_shift_speed_rpm"][0] - held) <= 10.0
    # engagement pins the mass (the helix does not move it); the helix then pins the shift
    assert found_mass == pytest.approx(mass * 1.08, rel=0.01)
    if identifiable:
        assert math.degrees(found_helix) == pytest.approx(math.degrees(helix) - 3, abs=0.4)


def test_tune_meets_targets_on_real_parts_and_writes_provenance(tmp_path):
    setup = cvtlab.example("baja-gx9-ch440")
    result = cvtlab.tune(setup, ["engagement=2600 rpm", "held_shift=3100 rpm +- 25 rpm"],
                         parts="gx9", verify=2, command="cvtlab tune test")
    best = result.candidates[0]
    assert best["targets_met"]
    # the spring snapped to a Gaged GX9 spring of the catalogue, the mass to half grams
    rate = best["values"][1] / (4.4482216152605 / 0.0254)
    assert min(abs(rate - r) for r in (45.0, 60.0, 78.0)) < 1e-6
    grams = best["values"][0] * 1e3
    assert abs(grams * 2 - round(grams * 2)) < 1e-6
    # the chosen tune, reloaded from its file, gives the metrics the table shows
    path = tmp_path / "tuned.toml"
    cvtlab.save_setup(result.setup, path)
    again = cvtlab.load_setup(path)
    engage, held = _metrics_of(again)
    assert engage == pytest.approx(best["metrics"]["engagement_speed_rpm"], abs=0.5)
    assert held == pytest.approx(best["metrics"]["held_shift_speed_rpm"], abs=0.5)
    sources = [again.annotations[k]["source"] for k in again.annotations
               if "cvtlab tune test" in again.annotations[k].get("source", "")]
    assert sources


def test_infeasible_target_names_the_blocking_bound():
    setup = cvtlab.example("baja-gx9-ch440")
    result = cvtlab.tune(setup, ["held_shift=3300 rpm"],
                         vary=["primary.flyweight_mass=125..150 g"], verify=1)
    assert not result.candidates[0]["targets_met"]
    text = " ".join(result.summary["blocked"])
    assert "held_shift_speed_rpm" in text and "primary.flyweight_mass at its lower bound" in text


@pytest.mark.parametrize("text, fragment", [
    ("held_shift 3100 rpm", "expected NAME=VALUE"),
    ("held_shift=3100", "unit"),
    ("held_shift=3100 m", "angular speed"),
    ("helds=3100 rpm", "unknown key 'helds'"),
    ("t300<=2.1 rpm", "time"),
    ("held_shift=3100 rpm +- 0 rpm", "tolerance > 0"),
])
def test_bad_target_text_is_a_clear_error(text, fragment):
    with pytest.raises(SetupError) as info:
        parse_target(text)
    assert "--target" in str(info.value) and fragment in str(info.value)


@pytest.mark.parametrize("text, fragment", [
    ("secondary.helix_angle=24..42 step 2", "unit"),
    ("secondary.helix_angle=42..24 deg", "LOW < HIGH"),
    ("secondary.helix_angle=24..95 deg", "invalid setup"),
    ("secondary.helix_angel=24..42 deg", "unknown key 'helix_angel'"),
    ("secondary.helix_angle", "expected KEY=LOW..HIGH"),
    ("secondary.helix_angle=24..42 lbf", "angle"),
])
def test_bad_vary_text_is_a_clear_error(text, fragment):
    setup = cvtlab.example("baja-gx9-ch440")
    with pytest.raises(SetupError) as info:
        parse_axis(text, setup)
    assert "--vary" in str(info.value) and fragment in str(info.value)


def test_cli_bad_options_exit_2_without_traceback(capsys):
    from cvtlab.cli.main import main

    code = main(["tune", "baja-gx9-ch440", "--target", "held=3100 bananas"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and "--target" in err
    code = main(["sweep", "baja-gx9-ch440", "--vary", "primary.flyweight_mass=1..2",
                 "-o", "x.csv"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and "--vary primary.flyweight_mass" in err


def test_batch_keys_agree_with_rebuilt_models():
    """A tune given to the batch as arrays equals the same tune built as a setup (the
    override path and its own model), on the example with flyweight moments too."""
    for name in ("baja-gx9-ch440", "peer-reference-b"):
        setup = cvtlab.example(name)
        mass = value_of(setup, "primary.flyweight_mass")
        installed = value_of(setup, "primary.spring_installed_length")
        values = {"primary.flyweight_mass": np.array([mass * 1.1]),
                  "primary.spring_installed_length": np.array([installed - 0.002]),
                  "secondary.helix_angle": np.radians([33.0])}
        from cvtlab.tuning.knobs import overrides

        axes = [parse_axis(k, setup, require_range=False) for k in values]
        texts = overrides(setup, {k: float(v[0]) for k, v in values.items()}, axes)
        built = override_setup(setup, texts)
        batch = quasi_static(setup, values)
        held = float(cvtlab.shift_metrics(built)["held_shift_speed_rpm"][0])
        assert batch["held_shift_speed_rpm"][0] == pytest.approx(held, abs=0.5)


def test_a_launch_slip_target_is_checked_on_the_time_domain_launch():
    """``lock_up_time`` is the time the launch's belt slip ends in the verifying run: the
    candidate's figure is the run's own ``lock_up_time_s`` (an independent simulate here),
    and a bound no candidate meets is reported as blocking."""
    setup = cvtlab.example("baja-gx9-ch440")
    target = parse_target("lock_up_time<=0.01 s")
    assert target.metric.name == "time_domain_lock_up_time_s"
    result = cvtlab.tune(setup, ["held_shift=3050 rpm +- 40 rpm", "lock_up_time<=0.01 s"],
                         vary=["primary.flyweight_mass=125..150 g"], verify=1)
    best = result.candidates[0]
    run = cvtlab.simulate(best["setup"], "launch", duration=10.0)
    assert best["metrics"]["time_domain_lock_up_time_s"] == pytest.approx(
        run.summary["lock_up_time_s"], abs=1e-9)
    assert not best["targets_met"]
    assert "time_domain_lock_up_time_s" in " ".join(result.summary["blocked"])
