"""The Dash app: the page frame, the stores every page shares, the routing, the limits.

One :func:`create_app` per server: its pages, callbacks and :class:`AppContext` belong to it
(no global page registry), so tests can build several. Dash serves its own scripts (no
network); the request size is capped by Flask (``MAX_CONTENT_LENGTH``) on top of the
per-file upload check of :mod:`cvtlab.app.state`.
"""

from __future__ import annotations

from cvtlab.app.context import LOGS_STORE, RUN_STORE, SETUP_STORE, AppContext
from cvtlab.app.state import REQUEST_LIMIT_BYTES, stored
from cvtlab.app.ui import STYLE

INDEX = """<!DOCTYPE html>
<html lang="en">
<head>{%metas%}<title>{%title%}</title>{%favicon%}{%css%}<style>""" + STYLE + """</style>
</head>
<body>{%app_entry%}<footer>{%config%}{%scripts%}{%renderer%}</footer></body>
</html>"""


def page_modules() -> list:
    """The page modules, in menu order; the tune page only where its API exists."""
    from cvtlab.app.pages import compare, curve, logbook, logs, runs, setup, tune

    modules = [setup, curve, runs, logs, compare, logbook]
    if tune.available():
        modules.append(tune)
    return modules


def _frame(pages, initial: dict):
    from dash import dcc, html

    links = [dcc.Link(module.NAME, href=module.PATH, id=f"nav-{module.PATH.strip('/') or 'setup'}")
             for module in pages]
    return html.Div([
        dcc.Location(id="url"),
        dcc.Store(id=SETUP_STORE, data=initial),
        dcc.Store(id=LOGS_STORE, data=[]),
        dcc.Store(id=RUN_STORE),
        html.Header([html.Span("cvtlab", className="brand"), *links,
                     html.Span(id="setup-label", className="setup-label")]),
        html.Main(id="page"),
    ])


def create_app(setup=None, *, label: str | None = None, db=None, context: AppContext | None = None):
    """The tuner's web app for ``setup`` (default: the bundled ``baja-gx9-ch440``).

    Parameters
    ----------
    setup : Setup, optional
    label : str, optional
        How the setup is named in the page (default: its name).
    db : str or os.PathLike, optional
        The logbook (an SQLite file or a PostgreSQL URL; None: the default file).
    context : AppContext, optional
        The server side (tests pass their own).

    Returns
    -------
    dash.Dash
        Its Flask server is ``app.server``.
    """
    from dash import Dash, Input, Output, State, html

    if setup is None:
        from cvtlab.examples import example

        setup, label = example("baja-gx9-ch440"), label or "baja-gx9-ch440"
    if context is None:
        context = AppContext(initial=stored(setup, label), db=None if db is None else str(db))
    pages = page_modules()
    app = Dash(__name__, title="cvtlab", update_title=None, suppress_callback_exceptions=True,
               serve_locally=True)
    app.index_string = INDEX
    app.server.config["MAX_CONTENT_LENGTH"] = REQUEST_LIMIT_BYTES
    app.layout = _frame(pages, context.initial)
    by_path = {module.PATH: module for module in pages}

    @app.callback(Output("page", "children"), Input("url", "pathname"),
                  State(SETUP_STORE, "data"))
    def on_route(pathname, store):
        module = by_path.get(pathname or "/")
        if module is None:
            return html.Div([html.H2("No such page"),
                             html.P(f"{pathname}: the pages are "
                                    + ", ".join(m.PATH for m in pages))])
        return module.layout(context, store)

    @app.callback(Output("setup-label", "children"), Input(SETUP_STORE, "data"))
    def on_setup(store):
        return f"setup: {(store or {}).get('label', '')}"

    for module in pages:
        module.register(app, context)
    app.cvtlab_context = context
    return app


__all__ = ["INDEX", "create_app", "page_modules"]
