"""What a sweep's or a calibration's trials share when they build their models: the
flyweight linkage's roller-contact solve (by the geometry it depends on), the engine's
tables (by the engine's value) and the ratio range (by the belt, centre distance and radius
stops). A trial built with them must be the very model built from
scratch, and a trial that changes the geometry or the engine must not get the old one."""

from __future__ import annotations

import numpy as np
import pytest

import cvtlab
from cvtlab import geometry
from cvtlab import model as model_module
from cvtlab.io.overrides import override_setup
from cvtlab.parts import flyweights


def _table(setup):
    return setup.primary.flyweights()


def _fresh(setup, monkeypatch):
    """The flyweight table and engine tables built with nothing remembered."""
    with monkeypatch.context() as patch:
        patch.setattr(flyweights, "_CONTACTS", type(flyweights._CONTACTS)())
        patch.setattr(model_module, "_engine_model_of", model_module._build_engine_model)
        return _table(setup), model_module._engine_model(setup.engine)


@pytest.mark.parametrize("example", ["baja-gx9-ch440", "peer-reference-b"])
def test_a_trial_of_another_flyweight_mass_is_the_model_built_from_scratch(example,
                                                                          monkeypatch):
    setup = cvtlab.example(example)
    if setup.primary.flyweight_model != "pivot_arm":
        pytest.skip("not a pivot-arm primary")
    _table(setup)  # the contact solve is remembered now
    mass = setup.primary.flyweight_mass
    trial = override_setup(setup, [("primary.flyweight_mass", f"{mass * 1.1 * 1e3:.9g} g")])
    solves = []
    original = flyweights.solve_roller_contact
    with monkeypatch.context() as patch:
        patch.setattr(flyweights, "solve_roller_contact",
                      lambda *a, **k: solves.append(1) or original(*a, **k))
        remembered = _table(trial)
    assert solves == []  # the linkage's solve was remembered
    expected, _ = _fresh(override_setup(setup, [
        ("primary.flyweight_mass", f"{mass * 1.1 * 1e3:.9g} g")]), monkeypatch)
    for name in ("travel", "cg_radius", "force_coefficient", "inertia", "arm_angle",
                 "contact_position", "contact_angle", "residual"):
        np.testing.assert_array_equal(getattr(remembered, name), getattr(expected, name),
                                      err_msg=name)  # bit for bit
    # the mass moves the force and the inertia, not the linkage's angles
    base = _table(setup)
    np.testing.assert_array_equal(remembered.arm_angle, base.arm_angle)
    assert not np.array_equal(remembered.inertia, base.inertia)


def test_a_trial_of_another_linkage_is_solved_again():
    setup = cvtlab.example("baja-gx9-ch440")
    base = _table(setup)
    longer = override_setup(setup, [
        ("primary.arm_length", f"{setup.primary.arm_length * 1.02 * 1e3:.9g} mm")])
    assert not np.array_equal(_table(longer).arm_angle, base.arm_angle)
    ground = override_setup(setup, [
        ("primary.ramp_grind", [{"start": "10 mm", "end": "14 mm", "depth": "0.3 mm"}])])
    assert ground.primary.ramp_profile().key != setup.primary.ramp_profile().key
    assert not np.array_equal(_table(ground).arm_angle, base.arm_angle)


def test_remembered_arrays_cannot_be_changed_by_a_caller():
    setup = cvtlab.example("baja-gx9-ch440")
    table = _table(setup)
    with pytest.raises(ValueError):
        table.arm_angle[0] = 0.0
    engine = model_module._engine_model(setup.engine)
    with pytest.raises(ValueError):
        engine.torques[0] = 0.0


def test_equal_engines_share_their_tables_and_a_changed_one_does_not(monkeypatch):
    setup = cvtlab.example("baja-gx9-ch440")
    trial = override_setup(setup, [("secondary.helix_angle", "36 deg")])
    assert trial.engine == setup.engine
    assert model_module._engine_model(trial.engine) is model_module._engine_model(setup.engine)
    _, fresh = _fresh(setup, monkeypatch)
    remembered = model_module._engine_model(setup.engine)
    np.testing.assert_array_equal(remembered.torques, fresh.torques)
    assert remembered.power_peak == fresh.power_peak
    governed = override_setup(setup, [("engine.governed_speed", "3700 rpm")])
    assert model_module._engine_model(governed.engine) is not remembered
    # the built models of the two trials: the same launch as built from scratch
    built = cvtlab.build_model(trial)
    run = cvtlab.simulate(built, "launch", duration="3 s")
    with monkeypatch.context() as patch:
        patch.setattr(flyweights, "_CONTACTS", type(flyweights._CONTACTS)())
        patch.setattr(model_module, "_engine_model_of", model_module._build_engine_model)
        scratch = cvtlab.simulate(cvtlab.build_model(override_setup(
            setup, [("secondary.helix_angle", "36 deg")])), "launch", duration="3 s")
    for name, column in scratch.columns.items():
        np.testing.assert_array_equal(run.columns[name], column, err_msg=name)


def test_trials_built_on_several_threads_share_the_solve_safely():
    # the web app builds models on several threads: the memo's bookkeeping is locked
    from concurrent.futures import ThreadPoolExecutor

    setup = cvtlab.example("baja-gx9-ch440")
    masses = [f"{setup.primary.flyweight_mass * (1 + 0.01 * k) * 1e3:.9g} g" for k in range(16)]
    trials = [override_setup(setup, [("primary.flyweight_mass", m)]) for m in masses]
    with ThreadPoolExecutor(4) as pool:
        tables = list(pool.map(_table, trials))
    for table in tables:
        np.testing.assert_array_equal(table.arm_angle, tables[0].arm_angle)
    assert len({float(t.inertia[0]) for t in tables}) == len(tables)


def test_the_ratio_range_is_shared_by_trials_of_the_same_belt_and_stops():
    setup = cvtlab.example("baja-gx9-ch440")
    trial = override_setup(setup, [("secondary.helix_angle", "36 deg")])
    assert trial.ratio_range is setup.ratio_range
    arguments = (setup.belt.length, setup.layout.center_distance,
                 setup.primary.min_pitch_radius, setup.primary.max_pitch_radius,
                 setup.secondary.min_pitch_radius, setup.secondary.max_pitch_radius)
    assert geometry._ratio_range.__wrapped__(*arguments) == setup.ratio_range
    longer = override_setup(setup, [("belt.pitch_length",
                                     f"{setup.belt.length * 1.01 * 1e3:.9g} mm")])
    assert longer.ratio_range != setup.ratio_range
    with pytest.raises(cvtlab.errors.GeometryError):  # a failure is not remembered
        geometry.ratio_range(1e-3, *arguments[1:])
    with pytest.raises(cvtlab.errors.GeometryError):
        geometry.ratio_range(1e-3, *arguments[1:])
