"""The tune and sensitivity page, for ``cvtlab.api.tune`` and ``cvtlab.api.sensitivity``.

Those two are being built in :mod:`cvtlab.tuning` (``cvtlab tune``, ``cvtlab sensitivity``).
This page is registered only when both are in :mod:`cvtlab.api` (:func:`available`); it
calls each with the stored setup alone, as a job (progress, cancel), and shows what comes
back through the result protocol every solver follows (``summary``, ``columns``, and a tuned
``setup`` where the result has one, which can be kept). Until they exist the app has no such
page: nothing here stands in for them.
"""

from __future__ import annotations

from cvtlab.app.context import SETUP_STORE
from cvtlab.app.jobs import CANCELLED, DONE, FAILED
from cvtlab.app.state import current_setup

PATH, NAME = "/tune", "Tune"
#: Rows of a result's columns shown in the page.
ROWS_SHOWN = 20


def functions() -> dict:
    """``{"tune": ..., "sensitivity": ...}`` from :mod:`cvtlab.api`, those that exist."""
    from cvtlab import api

    return {name: getattr(api, name) for name in ("tune", "sensitivity")
            if callable(getattr(api, name, None))}


def available() -> bool:
    """Whether both ``cvtlab.api.tune`` and ``cvtlab.api.sensitivity`` exist."""
    return len(functions()) == 2


def start(context, store, name: str):
    """Start ``cvtlab.api.<name>(setup)`` as a job; ``(job id or None, message)``."""
    function = functions().get(name)
    if function is None:
        return None, f"cvtlab.api.{name} is not in this install"
    setup = current_setup(store)
    job = context.jobs.start(f"{name} of {store.get('label')}",
                             [(name, lambda done: function(setup))])
    return job.id, f"running {name}…"


def result_view(result) -> dict:
    """What the page shows of a result: summary rows, the first rows of its columns, and
    whether it carries a tuned setup."""
    from cvtlab.cli.display import format_value

    summary = getattr(result, "summary", {}) or {}
    rows = [(key, format_value(key, value) or str(value)) for key, value in summary.items()]
    columns = getattr(result, "columns", {}) or {}
    names = list(columns)
    count = min([len(columns[n]) for n in names] + [ROWS_SHOWN]) if names else 0
    data = [tuple(f"{columns[n][i]:.6g}" if isinstance(columns[n][i], float) else
                  str(columns[n][i]) for n in names) for i in range(count)]
    tuned = getattr(result, "setup", None)
    return {"summary": rows, "names": names, "rows": data,
            "setup": tuned if hasattr(tuned, "primary") else None}


def layout(context, store):
    from dash import dcc, html

    return html.Div([
        html.H2("Tune and sensitivity"),
        html.Div([html.Button("Sensitivity", id="tune-sensitivity"),
                  html.Button("Tune", id="tune-run"), html.Button("Cancel", id="tune-cancel"),
                  html.Button("Keep the tuned setup", id="tune-keep")], className="row"),
        dcc.Store(id="tune-job"),
        dcc.Interval(id="tune-poll", interval=300, disabled=True),
        html.Div(id="tune-status"),
        html.Div(id="tune-result"),
    ])


def register(app, context) -> None:
    from dash import Input, Output, State, ctx, html, no_update

    from cvtlab.app.state import stored
    from cvtlab.app.ui import message, require, table

    @app.callback(Output("tune-job", "data"), Output("tune-poll", "disabled"),
                  Output("tune-status", "children"), Input("tune-sensitivity", "n_clicks"),
                  Input("tune-run", "n_clicks"), State(SETUP_STORE, "data"),
                  prevent_initial_call=True)
    def on_start(_sensitivity, _tune, store):
        require(_sensitivity, _tune)
        name = "sensitivity" if ctx.triggered_id == "tune-sensitivity" else "tune"
        job_id, text = start(context, store, name)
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
            parts = [table(("summary", "value"), view["summary"])]
            if view["names"]:
                parts += [html.H3(f"first {len(view['rows'])} rows"),
                          table(view["names"], view["rows"])]
            return message(f"done: {job.label}", "ok"), True, parts
        if job.state in (FAILED, CANCELLED):
            return message(f"{job.state}: {job.message}", "error"), True, no_update
        return message(f"{job.label}: running {job.step}", "info"), False, no_update

    @app.callback(Output("tune-status", "children", allow_duplicate=True),
                  Input("tune-cancel", "n_clicks"), State("tune-job", "data"),
                  prevent_initial_call=True)
    def on_cancel(clicks, job_data):
        require(clicks)
        if context.jobs.cancel((job_data or {}).get("job")):
            return message("cancelling at the next step", "info")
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
            return no_update, message("no tuned setup to keep", "info")
        return stored(tuned, f"{store.get('label')} (tuned)"), message("kept the tuned setup",
                                                                       "ok")


__all__ = ["NAME", "PATH", "ROWS_SHOWN", "available", "functions", "layout", "register",
           "result_view", "start"]
