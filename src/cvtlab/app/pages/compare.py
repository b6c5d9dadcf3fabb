"""The compare page: setup A (the stored one) against setup B (A with ``--set`` style changes,
a bundled example, or an uploaded TOML); overlaid shift curves and launches, the metric
deltas and the changed fields."""

from __future__ import annotations

import math

from cvtlab.app.context import SETUP_STORE
from cvtlab.app.state import current_setup, decode_upload, setup_from_upload
from cvtlab.errors import CvtError

PATH, NAME = "/compare", "Compare A/B"
SAME_AS_A = "A (with the changes below)"
UPLOADED = "uploaded: "


def setup_b(setup_a, source: str | None, changes: str | None, upload=None):
    """Setup B: ``upload`` (a Setup read from a file), a bundled example, or A; then the
    ``changes`` (one ``KEY=VALUE`` per line, read like ``--set-b``)."""
    import cvtlab

    if upload is not None:
        base = upload
    elif source and source != SAME_AS_A and not source.startswith(UPLOADED):
        base = cvtlab.example(source)
    else:
        base = setup_a
    lines = [line.strip() for line in (changes or "").splitlines() if line.strip()]
    return cvtlab.override_setup(base, lines, option="B") if lines else base


def _numeric(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def delta_rows(summaries_a, summaries_b, keys) -> list[tuple[str, str, str, str]]:
    """``(metric, A, B, B - A)`` rows of the keys both summaries have."""
    from cvtlab.report.sheet import delta_text
    from cvtlab.summary_text import format_value

    rows = []
    for key, label in keys:
        a, b = summaries_a.get(key), summaries_b.get(key)
        if not (_numeric(a) and _numeric(b)):
            continue
        rows.append((label, format_value(key, a), format_value(key, b), delta_text(key, b - a)))
    return rows


def compare(setup_a, b):
    """Curves, launches, metric rows and field changes of A against B."""
    import cvtlab
    from cvtlab.app.figures_curve import compare_runs_figure, shift_curve_figure
    from cvtlab.report.sheet import CURVE_PREDICTIONS, LAUNCH_PREDICTIONS, setup_field_changes

    curve_a, curve_b = cvtlab.shift_curve(setup_a), cvtlab.shift_curve(b)
    run_a, run_b = cvtlab.simulate(setup_a, "launch"), cvtlab.simulate(b, "launch")
    rows = (delta_rows(curve_a.summary, curve_b.summary, CURVE_PREDICTIONS)
            + delta_rows(run_a.summary, run_b.summary, LAUNCH_PREDICTIONS))
    fields = [(c.key, c.old or "-", c.new or "-", c.delta or "")
              for c in setup_field_changes(setup_a, b)]
    curves = shift_curve_figure(curve_a, overlays=[curve_b], labels=["B"],
                                title="shift curve: A (phases) and B (dashed)")
    return rows, fields, curves, compare_runs_figure([run_a, run_b], ["A", "B"])


def layout(context, store):
    from dash import dcc, html

    from cvtlab.app.figures_curve import placeholder_figure
    from cvtlab.examples import list_examples

    return html.Div([
        html.H2("Compare A and B"),
        html.P("A is the setup of the Setup page. B starts from A, a bundled example or an "
               "uploaded TOML; the changes are read like --set-b, one KEY=VALUE per line."),
        html.Div([
            dcc.Dropdown(id="compare-source", options=[SAME_AS_A, *list_examples()],
                         value=SAME_AS_A, clearable=False, style={"width": "300px"}),
            dcc.Upload(html.Span("or upload B (TOML)"), id="compare-upload", className="upload",
                       accept=".toml,text/plain"),
            html.Button("Compare", id="compare-run"),
        ], className="row"),
        dcc.Textarea(id="compare-changes", value="secondary.helix_angle=34 deg",
                     style={"width": "520px", "height": "70px", "fontFamily": "monospace"}),
        dcc.Store(id="compare-b-upload"),
        dcc.Loading(html.Div(id="compare-message"), type="dot"),
        html.Div(id="compare-tables"),
        dcc.Graph(id="compare-curves", figure=placeholder_figure("press Compare")),
        dcc.Graph(id="compare-runs", figure=placeholder_figure("launches of A and B")),
    ])


def register(app, context) -> None:
    from dash import Input, Output, State, html, no_update

    from cvtlab.app.state import setup_of, stored
    from cvtlab.app.ui import message, require, table

    @app.callback(Output("compare-b-upload", "data"), Output("compare-message", "children"),
                  Output("compare-source", "options"), Output("compare-source", "value"),
                  Input("compare-upload", "contents"), State("compare-upload", "filename"),
                  State("compare-source", "options"), prevent_initial_call=True)
    def on_upload(contents, filename, options):
        require(contents)
        name = filename or "upload.toml"
        try:
            setup = setup_from_upload(decode_upload(contents, name), name)
        except CvtError as exc:
            return no_update, message(f"{exc}\nB was not changed", "error"), no_update, \
                no_update
        choice = UPLOADED + name
        options = [o for o in options if not str(o).startswith(UPLOADED)] + [choice]
        return (stored(setup, name), message(f"B is {name} (with the changes below)", "ok"),
                options, choice)

    @app.callback(Output("compare-tables", "children"), Output("compare-curves", "figure"),
                  Output("compare-runs", "figure"),
                  Output("compare-message", "children", allow_duplicate=True),
                  Input("compare-run", "n_clicks"), State("compare-source", "value"),
                  State("compare-changes", "value"), State("compare-b-upload", "data"),
                  State(SETUP_STORE, "data"), prevent_initial_call=True)
    def on_compare(clicks, source, changes, uploaded, store):
        require(clicks)
        a = current_setup(store)
        upload = (setup_of(uploaded["toml"]) if uploaded and str(source).startswith(UPLOADED)
                  else None)
        try:
            b = setup_b(a, source, changes, upload)
            rows, fields, curves, runs = compare(a, b)
        except CvtError as exc:
            return no_update, no_update, no_update, message(str(exc), "error")
        tables = [html.H3("predictions"),
                  table(("metric", "A", "B", "B - A"), rows, id="compare-deltas"),
                  html.H3("changed fields"),
                  table(("field", "A", "B", "change"), fields, id="compare-fields")
                  if fields else message("B has the same fields as A", "info")]
        return tables, curves, runs, message("compared", "ok")


__all__ = ["NAME", "PATH", "SAME_AS_A", "UPLOADED", "compare", "delta_rows", "layout", "register",
           "setup_b"]
