"""The setup page: pick a bundled example, upload a setup TOML, edit every field with its unit
(errors beside the field), edit the whole file as TOML, download the TOML and the tune sheet.

Every way in goes through the CLI's loader and overrides (:mod:`cvtlab.app.forms`,
:func:`cvtlab.app.state.setup_from_upload`); a mistake leaves the setup as it was.
"""

from __future__ import annotations

import dataclasses

from cvtlab.app.context import LOGS_STORE, SETUP_STORE
from cvtlab.app.forms import apply_form, form_fields
from cvtlab.app.state import current_setup, decode_upload, setup_from_upload, stored
from cvtlab.errors import CvtError

PATH, NAME = "/", "Setup"
#: Sections shown open in the form (the tuning parts); the others start folded.
OPEN_SECTIONS = ("primary", "secondary")


@dataclasses.dataclass
class SetupOutcome:
    """What a setup action gives: the new store (None: unchanged), a message and its kind,
    and, for a refused form, the errors by field and the texts as typed."""

    store: dict | None
    message: str
    kind: str = "ok"
    errors: dict = dataclasses.field(default_factory=dict)
    typed: dict = dataclasses.field(default_factory=dict)


def load_example(name: str | None) -> SetupOutcome:
    """The bundled example ``name``."""
    from cvtlab.examples import example

    if not name:
        return SetupOutcome(None, "choose an example first", "info")
    try:
        setup = example(name)
    except CvtError as exc:
        return SetupOutcome(None, str(exc), "error")
    return SetupOutcome(stored(setup, name), f"loaded the bundled example {name}")


def upload_setup(contents: str | None, filename: str | None) -> SetupOutcome:
    """A setup TOML uploaded from the browser (size checked before it is read)."""
    filename = filename or "upload.toml"
    try:
        setup = setup_from_upload(decode_upload(contents, filename), filename)
    except CvtError as exc:
        return SetupOutcome(None, f"{exc}\nthe setup was not changed", "error")
    return SetupOutcome(stored(setup, filename), f"loaded {filename}")


def submit_form(store: dict, submitted: dict) -> SetupOutcome:
    """The form's changed fields applied to the stored setup."""
    setup = current_setup(store)
    new, errors, text = apply_form(setup, submitted)
    if new is None:
        return SetupOutcome(None, text, "error", errors=errors, typed=submitted)
    if new is setup:
        return SetupOutcome(None, text, "info")
    return SetupOutcome(stored(new, store.get("label")), text)


def submit_toml(store: dict, text: str | None) -> SetupOutcome:
    """The whole setup replaced by TOML text typed on the page."""
    label = (store or {}).get("label") or "setup"
    try:
        setup = setup_from_upload((text or "").encode("utf-8"), "the TOML editor")
    except CvtError as exc:
        return SetupOutcome(None, f"{exc}\nthe setup was not changed", "error")
    return SetupOutcome(stored(setup, label), "applied the TOML text")


def sheet_html(store: dict, logs_store, uploads) -> tuple[str, str]:
    """The tune sheet (HTML) of the stored setup with the loaded logs laid over it, and its
    file name."""
    from cvtlab.report import build_sheet
    from cvtlab.report import sheet_html as render

    setup = current_setup(store)
    logs = [uploads.get(item["token"]) for item in logs_store or []]
    logs = [item for item in logs if item is not None]
    sheet = build_sheet(setup, logs=[item.run for item in logs],
                        log_labels=[item.name for item in logs], label=store.get("label"))
    name = (setup.name or "setup").replace(" ", "_")
    return render(sheet), f"{name}-tune-sheet.html"


def form_component(setup, errors=None, typed=None):
    """The form of every field, folded by part (``typed`` texts shown instead of the setup's,
    ``errors`` beside their fields)."""
    from dash import dcc, html

    errors, typed = errors or {}, typed or {}
    sections: dict[str, list] = {}
    for field in form_fields(setup):
        section = field.key.split(".")[0]
        text = typed.get(field.key, field.text)
        ident = {"type": "field", "key": field.key}
        if field.multiline:
            editor = dcc.Textarea(id=ident, value=text, rows=max(3, text.count("\n") + 1))
        elif field.choices:
            editor = dcc.Dropdown(id=ident, value=text or None, clearable=False,
                                  options=list(field.choices), style={"width": "260px"})
        else:
            editor = dcc.Input(id=ident, value=text, type="text", debounce=False)
        error = errors.get(field.key)
        sections.setdefault(section, []).append(html.Tr([
            html.Td(field.key.split(".", 1)[1] + (" *" if field.required else ""),
                    className="key", title=field.doc),
            html.Td([editor, html.Div(error, className="field-error",
                                      id={"type": "field-error", "key": field.key})
                     if error else None]),
            html.Td(field.hint, className="hint")]))
    return [html.Details([html.Summary(f"[{name}]"), html.Table(rows, className="form")],
                         open=name in OPEN_SECTIONS or any(k.startswith(name + ".")
                                                           for k in errors))
            for name, rows in sections.items()]


def layout(context, store):
    from dash import dcc, html

    from cvtlab.app.state import UPLOAD_LIMIT_BYTES, megabytes
    from cvtlab.examples import list_examples
    from cvtlab.io.toml_writer import setup_to_toml

    setup = current_setup(store)
    return html.Div([
        html.H2("Setup"),
        html.Div([
            dcc.Dropdown(id="example-choice", options=list(list_examples()),
                         placeholder="a bundled example", style={"width": "280px"}),
            html.Button("Load example", id="load-example"),
            dcc.Upload(html.Span(f"Upload a setup TOML (up to {megabytes(UPLOAD_LIMIT_BYTES)})"),
                       id="setup-upload", className="upload", accept=".toml,text/plain"),
            html.Button("Download TOML", id="download-toml-button"),
            html.Button("Download tune sheet (HTML)", id="download-sheet-button"),
            dcc.Download(id="download-toml"), dcc.Download(id="download-sheet"),
        ], className="row"),
        dcc.Loading(html.Div(id="setup-message"), type="dot"),
        html.P("Every field with its unit, as in the setup file (* required). An edit is read "
               "like --set: each changed field alone, then all together. An empty field is "
               "left as it was.", style={"color": "#555"}),
        html.Div(form_component(setup), id="setup-form"),
        html.Button("Apply field changes", id="apply-fields"),
        html.Details([html.Summary("Edit the whole file as TOML"),
                      dcc.Textarea(id="toml-text", value=setup_to_toml(setup),
                                   style={"width": "100%", "height": "420px",
                                          "fontFamily": "monospace"}),
                      html.Button("Apply TOML", id="apply-toml")]),
    ])


def register(app, context) -> None:
    from dash import ALL, Input, Output, State, ctx, dcc, no_update

    from cvtlab.app.ui import message, require

    @app.callback(
        Output(SETUP_STORE, "data"), Output("setup-message", "children"),
        Output("setup-form", "children"), Output("toml-text", "value"),
        Input("load-example", "n_clicks"), Input("setup-upload", "contents"),
        Input("apply-fields", "n_clicks"), Input("apply-toml", "n_clicks"),
        State("example-choice", "value"), State("setup-upload", "filename"),
        State({"type": "field", "key": ALL}, "value"), State({"type": "field", "key": ALL}, "id"),
        State("toml-text", "value"), State(SETUP_STORE, "data"), prevent_initial_call=True)
    def on_setup_action(_load, contents, _fields, _toml, example_name, filename, values, ids,
                        toml_text, store):
        require(_load, contents, _fields, _toml)
        trigger = ctx.triggered_id
        if trigger == "load-example":
            outcome = load_example(example_name)
        elif trigger == "setup-upload":
            outcome = upload_setup(contents, filename)
        elif trigger == "apply-fields":
            outcome = submit_form(store, {i["key"]: v for i, v in zip(ids, values, strict=True)})
        else:
            outcome = submit_toml(store, toml_text)
        shown = message(outcome.message, outcome.kind)
        if outcome.store is None:
            form = (form_component(current_setup(store), outcome.errors, outcome.typed)
                    if outcome.errors else no_update)
            return no_update, shown, form, no_update
        from cvtlab.io.toml_writer import setup_to_toml

        setup = current_setup(outcome.store)
        return outcome.store, shown, form_component(setup), setup_to_toml(setup)

    @app.callback(Output("download-toml", "data"), Input("download-toml-button", "n_clicks"),
                  State(SETUP_STORE, "data"), prevent_initial_call=True)
    def on_download_toml(clicks, store):
        require(clicks)
        setup = current_setup(store)
        name = (setup.name or "setup").replace(" ", "_")
        return dcc.send_string(store["toml"], f"{name}.toml")

    @app.callback(Output("download-sheet", "data"), Output("setup-message", "children",
                                                          allow_duplicate=True),
                  Input("download-sheet-button", "n_clicks"), State(SETUP_STORE, "data"),
                  State(LOGS_STORE, "data"), prevent_initial_call=True)
    def on_download_sheet(clicks, store, logs_store):
        require(clicks)
        try:
            text, name = sheet_html(store, logs_store, context.uploads)
        except CvtError as exc:
            return no_update, message(str(exc), "error")
        return dcc.send_string(text, name), message(f"tune sheet {name} made", "ok")


__all__ = ["NAME", "PATH", "SetupOutcome", "form_component", "layout", "load_example",
           "register", "sheet_html", "submit_form", "submit_toml", "upload_setup"]
