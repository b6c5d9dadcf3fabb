"""The tune and sensitivity page: ``cvtlab.api.tune`` (tunes that meet targets, on real parts,
verified and ranked) and ``cvtlab.api.sensitivity`` (the change of each metric per gram, per
2 deg of helix, per hole, per spring step) on the stored setup, as jobs.

The page is registered only when both are in :mod:`cvtlab.api` (:func:`available`). Targets
are read by the tuning's own parser (:func:`cvtlab.tuning.targets.parse_target`) before the
job starts, so a mistyped target is reported at once. Each call is one step of the job, with
the job's progress as its ``progress`` callable (:mod:`cvtlab.tuning.progress`): the page
shows how far the tune or the table is (the verified tunes, the full runs), and Cancel stops
it at its next piece of work (:class:`cvtlab.app.jobs.Cancelled` raised from the callback).
"""

from __future__ import annotations

import math

from cvtlab.app.context import SETUP_STORE
from cvtlab.app.jobs import CANCELLED, DONE, FAILED
from cvtlab.app.state import current_setup
from cvtlab.errors import CvtError

PATH, NAME = "/tune", "Tune"
#: Rows of a result shown in the page.
ROWS_SHOWN = 20
DEFAULT_TARGETS = "held_shift=3100 rpm"


def functions() -> dict:
    """``{"tune": ..., "sensitivity": ...}`` from :mod:`cvtlab.api`, those that exist."""
    from cvtlab import api

    return {name: getattr(api, name) for name in ("tune", "sensitivity")
            if callable(getattr(api, name, None))}


def available() -> bool:
    """Whether both ``cvtlab.api.tune`` and ``cvtlab.api.sensitivity`` exist."""
    return len(functions()) == 2


def _lines(text: str | None) -> list[str]:
    return [line.strip() for line in (text or "").splitlines() if line.strip()]


def tune_arguments(targets: str | None, vary: str | None = None, parts: str | None = None,
                   verify=None) -> dict:
    """The keyword arguments of ``cvtlab.api.tune`` from the page's fields, targets checked.

    Raises
    ------
    SetupError
        No target, or a target the tuning cannot read (naming it).
    """
    from cvtlab.errors import SetupError
    from cvtlab.tuning.targets import parse_target

    lines = _lines(targets)
    if not lines:
        raise SetupError("give at least one target, e.g. 'held_shift=3100 rpm'", key="targets")
    for line in lines:
        parse_target(line, option="target")
    arguments = {"targets": lines}
    if _lines(vary):
        arguments["vary"] = _lines(vary)
    if parts and parts.strip():
        arguments["parts"] = parts.strip()
    if verify:
        arguments["verify"] = int(verify)
    return arguments


def start(context, store, name: str, arguments: dict):
    """Start ``cvtlab.api.<name>(setup, **arguments)`` as a job; ``(job id or None, text)``."""
    function = functions().get(name)
    if function is None:
        return None, f"cvtlab.api.{name} is not in this install"
    setup = current_setup(store)
    job = context.jobs.start(f"{name} of {store.get('label')}",
                             [(name, lambda done, progress: function(
                                 setup, progress=progress, **arguments))], progress=True)
    return job.id, f"running {name}…"


def running_text(status: dict) -> str:
    """The status line of a running job: its step and how far inside it."""
    inner = status.get("inner") or ()
    text = f"{status['label']}: running {status['step']}"
    if len(inner) == 3 and inner[1]:
        done, total, description = inner
        text += f" ({description}: {done:.0f} of {total:.0f})"
    return text


def _cell(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int | float):
        return "—" if not math.isfinite(value) else f"{value:.4g}"
    if hasattr(value, "item"):
        return _cell(value.item())
    return str(value)


def result_view(result) -> dict:
    """What the page shows of a result: its columns (up to :data:`ROWS_SHOWN` rows, band
    columns left out where they are all empty), summary lines, and its tuned setup (a tune
    result's chosen tune; None for a sensitivity table)."""
    columns = getattr(result, "columns", {}) or {}
    names = [n for n in columns if not (n.endswith("_band") and all(
        isinstance(v, float) and not math.isfinite(v) for v in columns[n]))]
    count = min([len(columns[n]) for n in names] + [ROWS_SHOWN]) if names else 0
    rows = [tuple(_cell(columns[n][i]) for n in names) for i in range(count)]
    summary = getattr(result, "summary", {}) or {}
    lines = []
    for key in ("targets", "chosen_overrides", "chosen_parts", "chosen_targets_met", "blocked",
                "left_out", "bands"):
        if key in summary and summary[key] not in (None, [], {}):
            value = summary[key]
            if isinstance(value, dict):
                value = ", ".join(f"{k}: {v}" for k, v in value.items())
            elif isinstance(value, list | tuple):
                value = "; ".join(str(v) for v in value)
            lines.append((key.replace("_", " "), _cell(value)))
    tuned = getattr(result, "setup", None)
    return {"names": names, "rows": rows, "summary": lines,
            "setup": tuned if hasattr(tuned, "primary") else None}


def layout(context, store):
    from dash import dcc, html

    return html.Div([
        html.H2("Tune and sensitivity"),
        html.H3("Tune: what to change to meet targets"),
        html.Div([
            html.Label(["targets (one a line)", html.Br(), dcc.Textarea(
                id="tune-targets", value=DEFAULT_TARGETS,
                style={"width": "300px", "height": "70px", "fontFamily": "monospace"})]),
            html.Label(["vary (keys or KEY=LOW..HIGH UNIT; default: the driving clutch)",
                        html.Br(), dcc.Textarea(
                            id="tune-vary", placeholder="primary.flyweight_mass",
                            style={"width": "360px", "height": "70px",
                                   "fontFamily": "monospace"})]),
            html.Label(["parts ", dcc.Input(id="tune-parts", placeholder="e.g. gx9",
                                            style={"width": "90px"})]),
            html.Label([" verify ", dcc.Input(id="tune-verify", type="number", value=3, min=1,
                                              max=20, style={"width": "60px"})]),
            html.Button("Tune", id="tune-run"),
        ], className="row"),
        html.H3("Sensitivity: change per tuner unit"),
        html.Div([dcc.Checklist(id="tune-time-domain", options=[
            {"label": "with the time domain (t300, drag: slower)", "value": "time"},
            {"label": "with bands from the calibration (2n + 1 runs)", "value": "bands"}],
            value=[], inline=True),
                  html.Button("Sensitivity", id="tune-sensitivity"),
                  html.Button("Cancel", id="tune-cancel"),
                  html.Button("Keep the chosen tune", id="tune-keep")], className="row"),
        dcc.Store(id="tune-job"),
        dcc.Interval(id="tune-poll", interval=400, disabled=True),
        html.Div(id="tune-status"),
        html.Div(id="tune-result"),
    ])


def register(app, context) -> None:
    from dash import Input, Output, State, ctx, html, no_update

    from cvtlab.app.state import stored
    from cvtlab.app.ui import message, require, table

    @app.callback(Output("tune-job", "data"), Output("tune-poll", "disabled"),
                  Output("tune-status", "children"), Input("tune-sensitivity", "n_clicks"),
                  Input("tune-run", "n_clicks"), State("tune-targets", "value"),
                  State("tune-vary", "value"), State("tune-parts", "value"),
                  State("tune-verify", "value"), State("tune-time-domain", "value"),
                  State(SETUP_STORE, "data"), prevent_initial_call=True)
    def on_start(_sensitivity, _tune, targets, vary, parts, verify, time_domain, store):
        require(_sensitivity, _tune)
        try:
            if ctx.triggered_id == "tune-sensitivity":
                name = "sensitivity"
                options = time_domain or []
                arguments = {"time_domain": "time" in options, "bands": "bands" in options}
                if parts and parts.strip():
                    arguments["parts"] = parts.strip()
            else:
                name, arguments = "tune", tune_arguments(targets, vary, parts, verify)
        except CvtError as exc:
            return no_update, True, message(str(exc), "error")
        job_id, text = start(context, store, name, arguments)
        if job_id is None:
            return no_update, True, message(text, "error")
        return {"job": job_id, "name": name}, False, message(text, "info")

    @app.callback(Output("tune-status", "children", allow_duplicate=True),
                  Output("tune-poll", "disabled", allow_duplicate=True),
                  Output("tune-result", "children"), Input("tune-poll", "n_intervals"),
                  State("tune-job", "data"), prevent_initial_call=True)
    def on_poll(_ticks, job_data):
        job = context.jobs.get((job_data or {}).get("job"))
        if job is None:
            return message("nothing has run", "info"), True, no_update
        if job.state == DONE:
            view = result_view(job.results[job_data["name"]])
            parts = [table(("", "value"), view["summary"])] if view["summary"] else []
            parts.append(table(view["names"], view["rows"], id="tune-table"))
            return message(f"done: {job.label}", "ok"), True, html.Div(parts)
        if job.state in (FAILED, CANCELLED):
            return message(f"{job.state}: {job.message}", "error"), True, no_update
        return message(running_text(job.status()), "info"), False, no_update

    @app.callback(Output("tune-status", "children", allow_duplicate=True),
                  Input("tune-cancel", "n_clicks"), State("tune-job", "data"),
                  prevent_initial_call=True)
    def on_cancel(clicks, job_data):
        require(clicks)
        if context.jobs.cancel((job_data or {}).get("job")):
            return message("cancelling: it stops at its next full run or verified tune",
                           "info")
        return message("nothing is running", "info")

    @app.callback(Output(SETUP_STORE, "data", allow_duplicate=True),
                  Output("tune-status", "children", allow_duplicate=True),
                  Input("tune-keep", "n_clicks"), State("tune-job", "data"),
                  State(SETUP_STORE, "data"), prevent_initial_call=True)
    def on_keep(clicks, job_data, store):
        require(clicks)
        job = context.jobs.get((job_data or {}).get("job"))
        name = (job_data or {}).get("name")
        tuned = result_view(job.results[name])["setup"] if job and name in job.results else None
        if tuned is None:
            return no_update, message("no chosen tune to keep (run Tune first)", "info")
        return stored(tuned, f"{store.get('label')} (tuned)"), message(
            "kept the chosen tune in the setup", "ok")


__all__ = ["DEFAULT_TARGETS", "NAME", "PATH", "ROWS_SHOWN", "available", "functions",
           "layout", "register", "result_view", "running_text", "start", "tune_arguments"]
