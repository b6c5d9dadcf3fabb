"""The web app's callbacks as plain functions (no browser): uploads bounded and validated like
the CLI, the form's errors beside their fields, sliders that move the held rpm, runs as jobs
with cancel, logs against the model, A/B, the logbook, the tune page's registration."""

from __future__ import annotations

import base64
import threading

import pytest

pytest.importorskip("dash")
pytest.importorskip("plotly")

import cvtlab  # noqa: E402
from cvtlab.app import state  # noqa: E402
from cvtlab.app.context import AppContext  # noqa: E402
from cvtlab.app.jobs import CANCELLED, DONE, FAILED, JobRunner  # noqa: E402
from cvtlab.app.pages import compare, curve, logs, runs  # noqa: E402
from cvtlab.app.pages import setup as setup_page  # noqa: E402
from cvtlab.errors import SetupError  # noqa: E402
from cvtlab.examples import example_logs  # noqa: E402

LOG = example_logs() / "8-6-24-tune1-2.log"


def data_url(content: bytes, kind: str = "text/plain") -> str:
    return f"data:{kind};base64," + base64.b64encode(content).decode("ascii")


@pytest.fixture(scope="module")
def store():
    return state.stored(cvtlab.example("baja-gx9-ch440"), "baja-gx9-ch440")


@pytest.fixture
def context(store):
    return AppContext(initial=store)


def held(text: str) -> float:
    return float(text.split()[0])


# -- uploads ------------------------------------------------------------------------------

def test_upload_limit_is_checked_before_decoding():
    limit = state.UPLOAD_LIMIT_BYTES
    exactly = data_url(b"x" * limit)
    assert len(state.decode_upload(exactly, "a.log")) == limit
    with pytest.raises(SetupError, match=r"a\.log: the file is 5\.0 MB; uploads are limited to "
                                         r"5\.0 MB \(checked before reading it\)"):
        state.decode_upload(data_url(b"x" * (limit + 3)), "a.log")
    # not even valid base64: refused for its size, so it was never decoded
    with pytest.raises(SetupError, match="limited to"):
        state.decode_upload("data:text/plain;base64," + "!" * (limit * 2), "junk.log")
    with pytest.raises(SetupError, match="not a base64 data URL"):
        state.decode_upload("hello", "x.toml")


def test_uploaded_setup_is_read_like_the_cli_and_cannot_name_server_files(store):
    setup = state.setup_from_upload(store["toml"].encode(), "mine.toml")
    assert cvtlab.setup_to_toml(setup) == store["toml"]
    with pytest.raises(SetupError, match="mine.toml: not valid TOML"):
        state.setup_from_upload(b"[engine\nidle", "mine.toml")
    pointing = b'[engine]\ntorque_curve_file = "/etc/passwd"\n'
    with pytest.raises(SetupError, match="must give its torque curve inline"):
        state.setup_from_upload(pointing, "evil.toml")
    assert state.safe_filename("../../x y.log") == "x_y.log"


def test_setup_page_actions(store):
    loaded = setup_page.load_example("thesis-arctic-cat-2004")
    assert loaded.store["label"] == "thesis-arctic-cat-2004" and loaded.kind == "ok"
    bad = setup_page.upload_setup(data_url(b"name = 3\n"), "bad.toml")
    assert bad.store is None and bad.kind == "error"
    assert "bad.toml" in bad.message and "not changed" in bad.message
    big = setup_page.upload_setup(data_url(b"#" * (state.UPLOAD_LIMIT_BYTES + 1)), "big.toml")
    assert big.store is None and "uploads are limited to 5.0 MB" in big.message
    good = setup_page.upload_setup(data_url(store["toml"].encode()), "car.toml")
    assert good.store["toml"] == store["toml"] and good.store["label"] == "car.toml"


def test_form_errors_are_beside_their_fields_and_nothing_changes(store):
    outcome = setup_page.submit_form(store, {"primary.flyweight_mass": "140 lbf",
                                             "secondary.helix_angle": "34 deg",
                                             "primary.flyweight_count": "four"})
    assert outcome.store is None and outcome.kind == "error"
    assert set(outcome.errors) == {"primary.flyweight_mass", "primary.flyweight_count"}
    assert "expected mass" in outcome.errors["primary.flyweight_mass"]
    assert "whole number" in outcome.errors["primary.flyweight_count"]
    assert outcome.typed["secondary.helix_angle"] == "34 deg"  # kept as typed
    changed = setup_page.submit_form(store, {"secondary.helix_angle": "34 deg",
                                             "primary.flyweight_mass": "134 g"})
    setup = state.current_setup(changed.store)
    assert changed.message == "changed 1 field(s): secondary.helix_angle"
    assert round(setup.secondary.helix_angle * 180 / 3.141592653589793, 9) == 34.0
    assert setup.annotations["secondary.helix_angle"]["source"].startswith("app ")
    geometry = setup_page.submit_form(store, {"layout.center_distance": "3 in"})
    assert "belt cannot close" in geometry.errors["layout.center_distance"]


def test_toml_editor_replaces_the_setup_or_changes_nothing(store):
    edited = store["toml"].replace('helix_angle = "38 deg"', 'helix_angle = "30 deg"')
    assert edited != store["toml"]
    assert setup_page.submit_toml(store, edited).store is not None
    refused = setup_page.submit_toml(store, store["toml"] + "\n[nonsense]\n")
    assert refused.store is None and "nonsense" in refused.message


# -- shift curve --------------------------------------------------------------------------

def test_helix_slider_moves_the_held_rpm(store):
    setup = state.current_setup(store)
    base = curve.curve_view(setup, {})
    steeper = curve.curve_view(setup, {"helix_angle": 44.0})
    shallower = curve.curve_view(setup, {"helix_angle": 30.0})
    assert base.overrides == [] and steeper.overrides == ["secondary.helix_angle=44 deg"]
    assert held(shallower.held_text) > held(base.held_text) > held(steeper.held_text)
    figure, forces, text, _cards, _message = curve.curve_outputs(steeper)
    assert text == steeper.held_text and len(figure.data) > 3 and len(forces.data) == 10


def test_other_sliders_change_the_curve_as_tuners_expect(store):
    setup = state.current_setup(store)
    base = held(curve.curve_view(setup, {}).held_text)
    heavier = held(curve.curve_view(setup, {"flyweight_mass": 160.0}).held_text)
    stiffer = held(curve.curve_view(setup, {"spring_rate": 80.0}).held_text)
    assert heavier < base < stiffer  # heavier weights shift at lower rpm, a stiffer spring higher
    assert setup.secondary.torsion_preload_hole == 6  # the slider moves the hole
    more = curve.curve_view(setup, {"torsion_preload": 8.0})
    assert more.overrides == ["secondary.torsion_preload_hole=8"]
    assert held(more.held_text) > base
    assert curve.readout(curve.slider_specs(setup)[-1], 8.0) == "hole 8"


def test_a_surprising_answer_is_a_warning_in_the_page(store):
    view = curve.curve_view(state.current_setup(store), {"spring_preload": 20.0})
    *_, shown = curve.curve_outputs(view)
    assert "warning: the clutch engages at" in shown.children and "below the 1980 rpm idle" \
        in shown.children


def test_a_slider_value_the_setup_cannot_take_is_a_message(store):
    view = curve.curve_view(state.current_setup(store), {"spring_preload": 200.0})
    assert view.curve is None and "primary.spring_installed_length" in view.error
    *unchanged, shown = curve.curve_outputs(view)
    assert all(item is not None for item in unchanged)  # dash.no_update: the plots stay


# -- time domain --------------------------------------------------------------------------

def test_run_job_draws_the_playback(context, store):
    job_id, text = runs.start_run(context, store, "drag", distance="100 ft")
    assert job_id and "drag" in text
    job = context.jobs.get(job_id)
    # a fresh install's first compiled run (the fast extra) compiles its kernels first,
    # about a minute; later runs load them from numba's cache
    assert job.wait(300) and job.state == DONE, job.message
    value, total, _status, stop, figure, pulleys, summary = runs.poll_outputs(context, job_id)
    assert (value, total, stop) == (3, 3, True)
    assert len(figure.frames) > 10 and len(pulleys.frames) == len(figure.frames)
    assert job.results["run"].summary["elapsed_time_s"] > 0


def test_a_bad_quantity_stops_the_run_before_it_starts(context, store):
    job_id, text = runs.start_run(context, store, "drag", distance="500")
    assert job_id is None and "'500' has no unit" in text
    job_id, text = runs.start_run(context, store, "hill", grade="15 kg")
    assert job_id is None and "expected angle" in text


def test_cancel_stops_a_job_at_the_next_step():
    gate, ran = threading.Event(), []
    runner = JobRunner()
    job = runner.start("slow", [("first", lambda done: gate.wait(10)),
                                ("second", lambda done: ran.append("second"))])
    assert runner.status(job.id)["state"] == "running"
    assert runner.cancel(job.id)
    gate.set()
    assert job.wait(10) and job.state == CANCELLED and ran == []
    failing = runner.start("bad", [("solve", lambda done: cvtlab.simulate(
        cvtlab.example("baja-gx9-ch440"), "drag", distance="-5 ft"))])
    assert failing.wait(30) and failing.state == FAILED and "distance" in failing.message


# -- logs ---------------------------------------------------------------------------------

def test_log_upload_is_measured_and_laid_over_the_model(context, store):
    setup = state.current_setup(store)
    items, text, kind = logs.add_uploads(context.uploads, [data_url(LOG.read_bytes())],
                                         [LOG.name], logs.log_options(), setup)
    assert kind == "ok" and [i.name for i in items] == [LOG.name]
    assert "idle 1980 rpm from the setup" in text
    assert items[0].options.idle_rpm == pytest.approx(1980.0)
    rows, overlay, traces = logs.logs_view(setup, items)
    measured = dict((row[0], row[2]) for row in rows)
    # what cvtlab log-metrics measures with the tunes.csv (README): launch 2670, held 2970
    assert measured["held shift speed (median in band)"] == "2970 rpm"
    assert measured["launch speed (wheels start to turn)"] == "2670 rpm"
    assert items[0].run.meta["time_zero_rule"].startswith("launch")
    names = [trace.name for trace in overlay.data if trace.showlegend is not False]
    assert names == ["quasi-static shift curve", "model (same launch)", f"measured {LOG.name}"]
    from cvtlab.metrics import run_metrics

    bins = [t for t in overlay.data if t.name == f"measured {LOG.name}: bin medians"][0]
    shape = run_metrics(items[0].run, reduction=setup.driveline.reduction)
    assert bins.y[1] == pytest.approx(shape["ratio_bin_2.5_2_engine_speed_rpm"])
    assert len(traces.data) == 4


def test_a_malformed_or_oversized_log_is_refused_and_nothing_is_added(context):
    before = len(context.uploads)
    good, bad = data_url(LOG.read_bytes()), data_url(b"this is not a logger file\n1,2,3\n")
    items, text, kind = logs.add_uploads(context.uploads, [good, bad], ["ok.log", "bad.log"],
                                         state.LogOptions())
    assert (items, kind) == ([], "error") and text.startswith("bad.log: header")
    assert "no log was added" in text and len(context.uploads) == before
    huge = data_url(b"0" * (state.UPLOAD_LIMIT_BYTES + 10))
    items, text, kind = logs.add_uploads(context.uploads, [huge], ["huge.log"],
                                         state.LogOptions())
    assert items == [] and "uploads are limited to 5.0 MB" in text
    no_wheel = logs.add_uploads(context.uploads, [good], ["x.log"],
                                state.LogOptions(wheel=""))
    assert no_wheel[0] == [] and "no wheel speed" in no_wheel[1]
    with pytest.raises(SetupError, match="idle"):
        logs.log_options(idle="1980")


def test_a_bundled_log_is_read_with_its_tunes_row(context):
    items, text, kind = logs.add_bundled(context.uploads, LOG.name)
    assert kind == "ok" and items[0].options.window == (28503.0, 33963.0)
    assert items[0].content == LOG.read_bytes()


# -- compare ------------------------------------------------------------------------------

def test_tune_sheet_download_carries_the_loaded_logs(context, store):
    pytest.importorskip("matplotlib")
    items, _, _ = logs.add_bundled(context.uploads, LOG.name)
    text, name = setup_page.sheet_html(store, [{"token": items[0].token, "name": LOG.name}],
                                       context.uploads)
    assert name == "baja-gx9-ch440-tune-sheet.html"
    assert text.startswith("<!DOCTYPE html>") and f"measured {LOG.name}" in text
    assert "<script" not in text


def test_compare_a_against_b(store):
    a = state.current_setup(store)
    b = compare.setup_b(a, compare.SAME_AS_A, "secondary.helix_angle=34 deg\n\n")
    rows, fields, curves, runs_figure = compare.compare(a, b)
    by_label = {row[0]: row for row in rows}
    assert by_label["held shift speed"][3].startswith("+")  # 34 < 38 deg: higher rpm
    assert fields == [("secondary.helix_angle", "38 deg", "34 deg", "-4 deg")]
    assert len(runs_figure.data) == 4
    with pytest.raises(SetupError, match="B: secondary.helix_angel"):
        compare.setup_b(a, compare.SAME_AS_A, "secondary.helix_angel=34 deg")


# -- logbook ------------------------------------------------------------------------------

def test_logbook_page_stores_the_setup_logs_and_run(tmp_path, store):
    pytest.importorskip("sqlalchemy")
    from cvtlab.app.pages import logbook
    from cvtlab.logbook import Logbook

    context = AppContext(initial=store, db=str(tmp_path / "book.db"))
    items, _, _ = logs.add_bundled(context.uploads, LOG.name)
    loaded = [{"token": items[0].token, "name": items[0].name}]
    job_id, _ = runs.start_run(context, store, "launch", duration="5 s")
    assert context.jobs.get(job_id).wait(300)  # (a first compiled run compiles)
    text = logbook.add_entry(context, store, loaded, {"job": job_id}, note="from the app",
                             when="2024-08-06", place="College Park", altitude="150 ft",
                             tags="tune1, app")
    assert text.startswith("added entry 1") and "2 run(s)" in text
    location, rows = logbook.entry_rows(context.db)
    assert rows == [(1, "2024-08-06", "baja-gx9-ch440", rows[0][3], 2,
                     "from the app #app #tune1")]
    with Logbook(context.db) as book:
        entry = book.entry(1)
        logged = next(run for run in entry.runs if run.kind == "log")
        assert book.run_content(logged.id) == LOG.read_bytes()
        assert logged.metrics["held_shift_speed_rpm"] == pytest.approx(2970.0)
    opened, message = logbook.open_entry(context.db, 1)
    assert opened["toml"] == store["toml"]
    with pytest.raises(cvtlab.CvtError, match="altitude"):
        logbook.add_entry(context, store, [], None, altitude="150")
    assert len(logbook.entry_rows(context.db)[1]) == 1  # the refused add stored nothing


# -- the app ------------------------------------------------------------------------------

def test_tune_page_is_there_with_the_tuning_api_and_checks_targets_first():
    from cvtlab.app.pages import tune
    from cvtlab.app.server import page_modules

    assert tune.available() and page_modules()[-1] is tune
    assert tune.tune_arguments("held_shift=3100 rpm\n\n", "", "gx9", 2) == {
        "targets": ["held_shift=3100 rpm"], "parts": "gx9", "verify": 2}
    with pytest.raises(SetupError, match="held_shiftt"):
        tune.tune_arguments("held_shiftt=3100 rpm")
    with pytest.raises(SetupError, match="at least one target"):
        tune.tune_arguments("  \n")


def test_tune_page_without_the_tuning_api_is_not_registered(monkeypatch):
    from cvtlab import api
    from cvtlab.app.pages import tune
    from cvtlab.app.server import page_modules

    monkeypatch.delattr(api, "sensitivity")
    assert not tune.available() and tune not in page_modules()


def test_tune_and_sensitivity_jobs_give_tables_and_a_tune_to_keep(store):
    from cvtlab.app.pages import tune

    context = AppContext(initial=store)
    job_id, _ = tune.start(context, store, "tune",
                           tune.tune_arguments("held_shift=3100 rpm", parts="gx9", verify=1))
    job = context.jobs.get(job_id)
    assert job.wait(300) and job.state == DONE, job.message
    view = tune.result_view(job.results["tune"])
    assert view["names"][0] == "rank" and "targets_met" in view["names"]
    assert dict(view["summary"])["chosen targets met"] == "yes"
    assert view["setup"] is not None and view["setup"] != state.current_setup(store)
    job_id, _ = tune.start(context, store, "sensitivity", {"time_domain": False,
                                                           "bands": False})
    job = context.jobs.get(job_id)
    assert job.wait(300) and job.state == DONE, job.message
    view = tune.result_view(job.results["sensitivity"])
    rows = {row[0]: row for row in view["rows"]}
    held = view["names"].index("d_held_shift_speed_rpm")
    assert float(rows["primary.flyweight_mass"][held]) < 0  # heavier weights: lower rpm
    assert view["setup"] is None


def test_a_tune_page_job_shows_progress_inside_the_call_and_cancel_stops_it(store):
    """The job's progress is the tuning's progress callable: the status shows how far the
    sensitivity table is, and Cancel raises inside it, so the call stops at its next full
    run (hundreds were left: 13 full runs per table, 2 + 2 x the calibrated parameters
    tables with the calibration's bands) and the job is cancelled, not done."""
    import time

    from cvtlab.app.pages import tune

    context = AppContext(initial=store)
    job_id, _ = tune.start(context, store, "sensitivity", {"time_domain": False,
                                                           "bands": True})
    job = context.jobs.get(job_id)
    deadline = time.monotonic() + 60
    while not job.status()["inner"] or job.status()["inner"][0] < 2:
        assert time.monotonic() < deadline and job.state == "running", job.message
        time.sleep(0.02)
    done, total, description = job.status()["inner"]
    tables = 2 + 2 * len(cvtlab.example("baja-gx9-ch440").calibration["parameters"])
    assert total == 13 * tables and "sensitivity" in description
    assert f"of {13 * tables}" in tune.running_text(job.status())
    assert context.jobs.cancel(job_id)
    assert job.wait(60) and job.state == CANCELLED, job.message
    assert "cancelled during sensitivity" in job.message
    assert job.inner[0] < total and "sensitivity" not in job.results


def test_the_server_refuses_oversized_requests_and_serves_its_scripts(store):
    from cvtlab.app.server import create_app

    app = create_app(state.current_setup(store), label="baja")
    client = app.server.test_client()
    page = client.get("/")
    assert page.status_code == 200 and b"<style>" in page.data and b"http://" not in page.data
    too_big = client.post("/_dash-update-component", data=b"x" * (state.REQUEST_LIMIT_BYTES + 1),
                          content_type="application/json")
    assert too_big.status_code == 413
    scripts = client.get("/_dash-layout")
    assert scripts.status_code == 200


def test_cli_app_refuses_a_bad_port_and_says_what_is_missing(capsys, monkeypatch):
    import importlib.util

    from cvtlab.cli.main import main

    assert main(["app", "--port", "70000"]) == 2
    assert "port from 1 to 65535" in capsys.readouterr().err
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "dash" else real(name, *a))
    assert main(["app"]) == 2
    assert "pip install 'cvtlab[app]'" in capsys.readouterr().err
