"""The logs page: upload logger files (Terps format, or any CSV with a column mapping) or pick
a bundled run; their launch metrics beside the model's, and engine rpm against CVT ratio with
the model run at the same conditions (a launch as long as the longest log).

Uploads are bounded (:data:`cvtlab.app.state.UPLOAD_LIMIT_BYTES`, checked before reading)
and read by the CLI's readers; if any file of a batch is refused, none is added and the page
says which and why.
"""

from __future__ import annotations

from pathlib import Path

from cvtlab.app.context import LOGS_STORE, SETUP_STORE
from cvtlab.app.state import LogOptions, current_setup, decode_upload, read_uploaded_log
from cvtlab.errors import CvtError, SetupError

PATH, NAME = "/logs", "Logs"
#: Logs shown at once.
LOGS_SHOWN = 8
#: Metrics of a log and of the model, side by side (:func:`cvtlab.metrics.run_metrics`).
METRICS = ("launch_speed_rpm", "move_time_s", "held_shift_speed_rpm", "held_shift_1_3_speed_rpm",
           "time_to_200_wheel_rpm_s", "time_to_300_wheel_rpm_s", "lowest_ratio",
           "max_engine_speed_rpm")


def _pairs(text: str | None, option: str) -> dict | None:
    if not text or not text.strip():
        return None
    found = {}
    for item in text.split(","):
        key, _, value = item.partition("=")
        if not key.strip() or not value.strip():
            raise SetupError("expected NAME=VALUE pairs separated by commas", file="logs page",
                             key=option, value=text)
        found[key.strip()] = value.strip()
    return found


def log_options(engine=None, wheel=None, window=None, idle=None, mapping=None,
                units=None) -> LogOptions:
    """The read options typed on the page, checked (units on the idle speed).

    Examples
    --------
    >>> log_options(window="28503, 33963", idle="1980 rpm").window
    (28503.0, 33963.0)
    """
    from cvtlab.constants import RPM
    from cvtlab.units import to_si

    bounds = None
    if window and window.strip():
        try:
            bounds = tuple(float(part) for part in window.split(","))
        except ValueError:
            bounds = ()
        if len(bounds) != 2 or not bounds[1] > bounds[0]:
            raise SetupError("expected START,END in the log's time units, END > START",
                             file="logs page", key="window", value=window)
    idle_rpm = None
    if idle and idle.strip():
        try:
            idle_rpm = to_si(idle.strip(), "angular_speed") / RPM
        except CvtError as exc:
            raise SetupError(getattr(exc, "detail", str(exc)), file="logs page", key="idle",
                             value=idle) from None
    return LogOptions(engine=(engine or "RPM3").strip(), wheel=(wheel or "RPM2").strip(),
                      window=bounds, idle_rpm=idle_rpm,
                      mapping=_pairs(mapping, "CSV mapping"), units=_pairs(units, "CSV units"))


def add_uploads(uploads, contents_list, names, options: LogOptions, setup=None):
    """Read every uploaded file; ``(new items, message, kind)``. One bad file refuses the
    whole batch (nothing is added).

    A Terps log read without an idle speed takes the setup's ``engine.idle_speed`` (the log
    is of the same vehicle): the drop-out floor and the launch (time 0) are found from it,
    as ``cvtlab log-metrics`` finds them from a ``tunes.csv``. Without a setup, the reader
    falls back to the file's most frequent reading.
    """
    import dataclasses

    from cvtlab.constants import RPM

    read, notes = [], []
    if setup is not None and options.idle_rpm is None and not options.mapping:
        options = dataclasses.replace(options, idle_rpm=setup.engine.idle_speed / RPM)
        notes.append(f"idle {options.idle_rpm:.0f} rpm from the setup's engine.idle_speed "
                     "(give another under 'How to read an upload')")
    for contents, name in zip(contents_list or [], names or [], strict=False):
        try:
            content = decode_upload(contents, name)
            run, warnings = read_uploaded_log(content, name, options)
        except CvtError as exc:
            return [], f"{exc}\nno log was added", "error"
        if "wheel_speed_rpm" not in run.columns:
            return [], (f"{name}: no wheel speed channel, so no launch metrics or ratio "
                        "(map wheel_speed=... for a CSV)\nno log was added"), "error"
        read.append((name, content, run))
        notes += warnings
    items = [uploads.add(name, content, options, run) for name, content, run in read]
    text = "added " + ", ".join(item.name for item in items)
    return items, text + ("\n" + "\n".join(notes) if notes else ""), "ok"


def bundled_logs() -> list[str]:
    """The bundled logged runs (:func:`cvtlab.examples.example_logs`)."""
    from cvtlab.examples import example_logs

    return sorted(p.name for p in example_logs().glob("*.log"))


def add_bundled(uploads, name: str | None):
    """A bundled log, read with its row of the ``tunes.csv`` beside it (window, channels)."""
    from cvtlab.examples import example_logs
    from cvtlab.io.logs import read_log

    if not name:
        return [], "choose a bundled log first", "info"
    path = example_logs() / Path(name).name
    try:
        run = read_log(path)
    except CvtError as exc:
        return [], str(exc), "error"
    window = tuple(run.meta["window"]) if run.meta.get("window") else None
    channels = run.meta.get("channels", {})
    options = LogOptions(engine=channels.get("engine_speed", {}).get("name", "RPM3"),
                         wheel=channels.get("wheel_speed", {}).get("name", "RPM2"),
                         window=window, idle_rpm=run.meta.get("idle_rpm"))
    item = uploads.add(path.name, path.read_bytes(), options, run)
    return [item], f"added the bundled log {path.name} (window from its tunes.csv)", "ok"


def logs_view(setup, items):
    """Metrics rows and the two figures for the loaded logs, with the model run at the same
    conditions; ``None`` figures when there is no log."""
    import numpy as np

    import cvtlab
    from cvtlab.app.figures_run import log_overlay_figure, log_time_figure
    from cvtlab.metrics import format_metrics, run_metrics

    if not items:
        return [], None, None
    logs, labels = [item.run for item in items], [item.name for item in items]
    duration = max(float(np.nanmax(log["time_s"])) for log in logs)
    model = cvtlab.simulate(setup, "launch", duration=f"{duration:.6g} s")
    curve = cvtlab.shift_curve(setup)
    options = dict(reduction=setup.driveline.reduction,
                   ratio_range=(setup.ratio_range.low_ratio, setup.ratio_range.high_ratio))
    measured = [run_metrics(log, **options) for log in logs]
    simulated = run_metrics(model, **options)
    rows = []
    for key in METRICS:
        cells = [dict(format_metrics({key: m.get(key)})) for m in (simulated, *measured)]
        label = next(iter(cells[0]))
        rows.append((label, *(c[label] for c in cells)))
    reduction = setup.driveline.reduction
    return (rows, log_overlay_figure(logs, labels, model, reduction, shift_curve=curve),
            log_time_figure(logs, labels, model))


def layout(context, store):
    from dash import dcc, html

    from cvtlab.app.state import UPLOAD_LIMIT_BYTES, megabytes

    return html.Div([
        html.H2("Logged runs against the model"),
        html.Div([
            dcc.Upload(html.Span(f"Upload logs: Terps .log or CSV (each up to "
                                 f"{megabytes(UPLOAD_LIMIT_BYTES)})"), id="log-upload",
                       className="upload", multiple=True),
            dcc.Dropdown(id="bundled-log", options=bundled_logs(), placeholder="a bundled log",
                         style={"width": "240px"}),
            html.Button("Add bundled log", id="add-bundled-log"),
            html.Button("Clear logs", id="clear-logs"),
        ], className="row"),
        html.Details([html.Summary("How to read an upload"), html.Div([
            html.Label(["Terps engine channel ", dcc.Input(id="log-engine", value="RPM3",
                                                           style={"width": "70px"})]),
            html.Label([" wheel channel ", dcc.Input(id="log-wheel", value="RPM2",
                                                     style={"width": "70px"})]),
            html.Label([" window START,END ", dcc.Input(id="log-window", placeholder="whole log",
                                                        style={"width": "130px"})]),
            html.Label([" idle ", dcc.Input(id="log-idle", placeholder="e.g. 1980 rpm",
                                            style={"width": "100px"})]),
            html.Br(),
            html.Label(["CSV column mapping ", dcc.Input(
                id="log-mapping", placeholder="time=t_ms,engine_speed=rpm,wheel_speed=wheel",
                style={"width": "360px"})]),
            html.Label([" CSV units ", dcc.Input(id="log-units",
                                                 placeholder="time=ms,engine_speed=rpm",
                                                 style={"width": "200px"})]),
        ], className="row")]),
        html.Div(id="log-message"),
        html.Div(id="log-list"),
        html.Div(id="log-metrics"),
        dcc.Graph(id="log-overlay-graph"),
        dcc.Graph(id="log-time-graph"),
    ])


def register(app, context) -> None:
    from dash import Input, Output, State, ctx, no_update

    from cvtlab.app.figures_curve import placeholder_figure
    from cvtlab.app.ui import message, require, table

    @app.callback(Output(LOGS_STORE, "data"), Output("log-message", "children"),
                  Input("log-upload", "contents"), Input("add-bundled-log", "n_clicks"),
                  Input("clear-logs", "n_clicks"), State("log-upload", "filename"),
                  State("bundled-log", "value"), State("log-engine", "value"),
                  State("log-wheel", "value"), State("log-window", "value"),
                  State("log-idle", "value"), State("log-mapping", "value"),
                  State("log-units", "value"), State(LOGS_STORE, "data"),
                  State(SETUP_STORE, "data"), prevent_initial_call=True)
    def on_logs(contents, _bundled, _clear, names, bundled, engine, wheel, window, idle,
                mapping, units, loaded, store):
        require(contents, _bundled, _clear)
        trigger = ctx.triggered_id
        if trigger == "clear-logs":
            return [], message("cleared the logs", "info")
        if trigger == "add-bundled-log":
            items, text, kind = add_bundled(context.uploads, bundled)
        else:
            try:
                options = log_options(engine, wheel, window, idle, mapping, units)
            except CvtError as exc:
                return no_update, message(f"{exc}\nno log was added", "error")
            items, text, kind = add_uploads(context.uploads, contents, names, options,
                                            current_setup(store))
        if not items:
            return no_update, message(text, kind)
        loaded = (loaded or []) + [{"token": i.token, "name": i.name} for i in items]
        return loaded[-LOGS_SHOWN:], message(text, kind)

    @app.callback(Output("log-list", "children"), Output("log-metrics", "children"),
                  Output("log-overlay-graph", "figure"), Output("log-time-graph", "figure"),
                  Input(LOGS_STORE, "data"), State(SETUP_STORE, "data"))
    def on_view(loaded, store):
        items = [context.uploads.get(item["token"]) for item in loaded or []]
        items = [item for item in items if item is not None]
        if not items:
            empty = placeholder_figure("upload a log, or add a bundled one")
            return (message("no log loaded yet", "info"), None, empty,
                    placeholder_figure("engine and wheel rpm against time"))
        try:
            rows, overlay, traces = logs_view(current_setup(store), items)
        except CvtError as exc:
            return no_update, message(str(exc), "error"), no_update, no_update
        names = "loaded: " + ", ".join(item.name for item in items)
        metrics = table(("metric", "model", *(item.name for item in items)), rows,
                        id="log-metrics-table")
        return message(names, "info"), metrics, overlay, traces


__all__ = ["LOGS_SHOWN", "METRICS", "NAME", "PATH", "add_bundled", "add_uploads",
           "bundled_logs", "layout", "log_options", "logs_view", "register"]
