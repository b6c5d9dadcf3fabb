"""The logbook page: add the current setup with the loaded logs and the last time-domain run
to the logbook that ``cvtlab log`` reads (:class:`cvtlab.logbook.Logbook`, the same calls),
list its entries, and open an entry's setup.

Logs go in byte for byte as they were uploaded, read with the same options as on the logs
page. Needs the ``logbook`` extra (SQLAlchemy, Alembic); without it the page says so.
"""

from __future__ import annotations

from cvtlab.app.context import LOGS_STORE, RUN_STORE, SETUP_STORE
from cvtlab.app.state import current_setup
from cvtlab.errors import CvtError

PATH, NAME = "/logbook", "Logbook"


def log_inputs(uploads, loaded) -> list:
    """:class:`cvtlab.logbook.LogInput` of each loaded log, with the options it was read with."""
    from cvtlab.logbook import LogInput

    inputs = []
    for item in loaded or []:
        stored_log = uploads.get(item["token"])
        if stored_log is None:
            continue
        options = stored_log.options
        idle = options.idle_rpm or stored_log.run.meta.get("idle_rpm")
        inputs.append(LogInput.from_bytes(stored_log.name, stored_log.content,
                                          engine=options.engine, wheel=options.wheel,
                                          window=options.window, mapping=options.mapping,
                                          idle_rpm=None if options.mapping else idle))
    return inputs


def last_run(jobs, run) -> dict:
    """The last finished time-domain run, as ``{name: result}`` (empty when there is none)."""
    job = jobs.get((run or {}).get("job"))
    if job is None or "run" not in job.results:
        return {}
    result = job.results["run"]
    return {str(result.meta.get("name") or "run"): result}


def add_entry(context, store, loaded, run, *, note="", when=None, place=None, altitude=None,
              air_temperature=None, surface=None, driver=None, tags="", with_logs=True,
              with_run=True) -> str:
    """Store an entry; its one-line description.

    Raises
    ------
    CvtError
        A bad date, condition or log, or a database error (nothing is stored).
    """
    from cvtlab.logbook import Logbook

    conditions = {key: value.strip() for key, value in (
        ("place", place), ("altitude", altitude), ("air_temperature", air_temperature),
        ("surface", surface), ("driver", driver)) if value and value.strip()}
    logs = log_inputs(context.uploads, loaded) if with_logs else []
    simulations = last_run(context.jobs, run) if with_run else {}
    with Logbook(context.db) as book:
        entry = book.add_entry(current_setup(store), logs=logs, simulations=simulations,
                               note=note or "", when=(when or "").strip() or None,
                               conditions=conditions,
                               tags=[t for t in (tags or "").split(",") if t.strip()])
        location = book.location
    return (f"added entry {entry.id} to {location}: setup {entry.setup.name} "
            f"{entry.setup.short_hash}, {len(entry.runs)} run(s)")


def entry_rows(db) -> tuple[str, list[tuple]]:
    """The logbook's location and one row per entry (as ``cvtlab log list``)."""
    from cvtlab.logbook import Logbook

    with Logbook(db) as book:
        entries = book.entries()
        location = book.location
    return location, [(e.id, e.when_text, e.setup_name, e.setup_hash[:8], e.run_count,
                       e.note + "".join(f" #{t}" for t in e.tags)) for e in entries]


def open_entry(db, entry_id) -> tuple[dict, str]:
    """The stored setup of an entry, for the app's store, and a message."""
    from cvtlab.app.state import stored
    from cvtlab.logbook import Logbook

    with Logbook(db) as book:
        entry = book.entry(entry_id)
    setup = entry.setup.load()
    return (stored(setup, f"logbook entry {entry.id}"),
            f"opened the setup of entry {entry.id} ({entry.setup.name}, {entry.when_text})")


def layout(context, store):
    from dash import dcc, html

    def field(label, ident, placeholder="", width="160px"):
        return html.Label([label, " ", dcc.Input(id=ident, placeholder=placeholder,
                                                 style={"width": width})])

    return html.Div([
        html.H2("Logbook"),
        html.Div(id="logbook-location"),
        html.H3("Add the current setup"),
        html.Div([field("note", "logbook-note", "what was tried and why", "320px"),
                  field("when", "logbook-when", "2024-08-06 14:30 (default now)"),
                  field("tags", "logbook-tags", "tune1, race")], className="row"),
        html.Div([field("place", "logbook-place"), field("altitude", "logbook-altitude",
                                                         "2000 ft", "90px"),
                  field("air temperature", "logbook-temperature", "-5 degC", "90px"),
                  field("surface", "logbook-surface"), field("driver", "logbook-driver")],
                 className="row"),
        dcc.Checklist(id="logbook-include", options=[
            {"label": "with the logs loaded on the Logs page", "value": "logs"},
            {"label": "with the last run of the Launch page", "value": "run"}],
            value=["logs", "run"], inline=True),
        html.Button("Add to the logbook", id="logbook-add"),
        html.Div(id="logbook-message"),
        html.H3("Entries"),
        html.Div(id="logbook-entries"),
        html.Div([dcc.Input(id="logbook-entry-id", type="number", placeholder="entry ID",
                            style={"width": "90px"}),
                  html.Button("Open this entry's setup", id="logbook-open")], className="row"),
    ])


def register(app, context) -> None:
    from dash import Input, Output, State, no_update

    from cvtlab.app.ui import message, require, table

    @app.callback(Output("logbook-message", "children"), Input("logbook-add", "n_clicks"),
                  State(SETUP_STORE, "data"), State(LOGS_STORE, "data"),
                  State(RUN_STORE, "data"), State("logbook-note", "value"),
                  State("logbook-when", "value"), State("logbook-place", "value"),
                  State("logbook-altitude", "value"), State("logbook-temperature", "value"),
                  State("logbook-surface", "value"), State("logbook-driver", "value"),
                  State("logbook-tags", "value"), State("logbook-include", "value"),
                  prevent_initial_call=True)
    def on_add(clicks, store, loaded, run, note, when, place, altitude, temperature, surface,
               driver, tags, include):
        require(clicks)
        include = include or []
        try:
            text = add_entry(context, store, loaded, run, note=note, when=when, place=place,
                             altitude=altitude, air_temperature=temperature, surface=surface,
                             driver=driver, tags=tags, with_logs="logs" in include,
                             with_run="run" in include)
        except CvtError as exc:
            return message(f"{exc}\nnothing was stored", "error")
        return message(text, "ok")

    @app.callback(Output("logbook-location", "children"), Output("logbook-entries", "children"),
                  Input("logbook-message", "children"))
    def on_list(_message):
        try:
            location, rows = entry_rows(context.db)
        except CvtError as exc:
            return message(str(exc), "error"), None
        shown = (table(("ID", "when", "setup", "hash", "runs", "note"), rows,
                       id="logbook-table") if rows else message("no entries yet", "info"))
        return message(f"logbook: {location}", "info"), shown

    @app.callback(Output(SETUP_STORE, "data", allow_duplicate=True),
                  Output("logbook-message", "children", allow_duplicate=True),
                  Input("logbook-open", "n_clicks"), State("logbook-entry-id", "value"),
                  prevent_initial_call=True)
    def on_open(clicks, entry_id):
        require(clicks)
        if entry_id is None:
            return no_update, message("type an entry ID first", "info")
        try:
            store, text = open_entry(context.db, entry_id)
        except CvtError as exc:
            return no_update, message(str(exc), "error")
        return store, message(text, "ok")


__all__ = ["NAME", "PATH", "add_entry", "entry_rows", "last_run", "layout", "log_inputs",
           "open_entry", "register"]
