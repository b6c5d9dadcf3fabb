"""The time-domain page: a launch, a drag race or a hill climb of the stored setup, run as a
job (progress, cancel), drawn as the 2x2 of ``cvtlab simulate --plot`` with a playback of
the run, and the belt on its pulleys at each moment.

The run's quantities are typed with their units (``"500 ft"``, ``"15 %"``) and read by the
experiment itself (:func:`cvtlab.experiments.named_experiment`) before the job starts, so a
mistake is reported at once and nothing runs.
"""

from __future__ import annotations

from cvtlab.app.context import RUN_STORE, SETUP_STORE
from cvtlab.app.jobs import CANCELLED, DONE, FAILED
from cvtlab.app.state import current_setup
from cvtlab.errors import CvtError

PATH, NAME = "/runs", "Launch / drag / hill"
SCENARIOS = ("launch", "drag", "hill")
#: Poll period of a running job, ms.
POLL_MS = 250


def run_arguments(scenario: str, duration=None, distance=None, grade=None) -> dict:
    """The experiment's arguments from the page's fields (empty fields: its defaults)."""
    arguments = {}
    if duration and str(duration).strip():
        arguments["duration"] = str(duration).strip()
    if scenario == "drag" and distance and str(distance).strip():
        arguments["distance"] = str(distance).strip()
    if scenario == "hill" and grade and str(grade).strip():
        arguments["grade"] = str(grade).strip()
    return arguments


def _quasi_static(setup, result):
    """The quasi-static curve under the run's grade and payload (None where the engine cannot
    hold it at a steady full throttle)."""
    import cvtlab

    try:
        return cvtlab.shift_curve(setup, grade=result.meta.get("grade_rad"),
                                  extra_mass=result.meta.get("extra_mass_kg") or 0.0)
    except CvtError:
        return None


def run_steps(setup, scenario: str, arguments: dict):
    """The job's steps: the run, the quasi-static curve for its last panel, the figures.

    Raises
    ------
    SetupError
        A scenario or argument the experiment does not take, or a bad quantity (before any
        step runs).
    """
    import cvtlab
    from cvtlab.app.figures_run import pulley_figure, simulation_figure
    from cvtlab.experiments import named_experiment

    if scenario not in SCENARIOS:
        raise CvtError(f"unknown scenario {scenario!r}; expected one of {', '.join(SCENARIOS)}")
    experiment = named_experiment(scenario, **arguments)
    return [
        ("run", lambda done: cvtlab.simulate(setup, experiment)),
        ("quasi-static curve", lambda done: _quasi_static(setup, done["run"])),
        ("figures", lambda done: (simulation_figure(done["run"],
                                                    shift_curve=done["quasi-static curve"]),
                                  pulley_figure(setup, done["run"]))),
    ]


def start_run(context, store, scenario, duration=None, distance=None, grade=None):
    """Start the job; ``(job id or None, message)``."""
    setup = current_setup(store)
    try:
        steps = run_steps(setup, scenario, run_arguments(scenario, duration, distance, grade))
    except CvtError as exc:
        return None, str(exc)
    job = context.jobs.start(f"{scenario} of {store.get('label')}", steps)
    return job.id, f"running the {scenario}…"


def poll_outputs(context, job_id):
    """What the page shows of a job: progress value and maximum, status text, whether to
    stop polling, and (when it is done) the run figure, the pulley figure and the summary."""
    from dash import no_update

    from cvtlab.app.ui import message, summary_rows, table
    from cvtlab.summary_text import SIMULATION_GROUPS

    status = context.jobs.status(job_id)
    if status is None:
        return 0, 1, message("no run yet: choose a scenario and press Run", "info"), True, \
            no_update, no_update, no_update
    progress = (status["done"], status["total"])
    state = status["state"]
    if state == DONE:
        job = context.jobs.get(job_id)
        result = job.results["run"]
        figure, pulleys = job.results["figures"]
        rows = summary_rows(result.summary, SIMULATION_GROUPS)
        text = f"done: {status['label']} ({result.summary.get('wall_time_s', 0):.2f} s to solve)"
        notes = result.meta.get("warnings") or []
        text += "".join(f"\nwarning: {note}" for note in notes)
        return (*progress, message(text, "info" if notes else "ok"), True, figure, pulleys,
                table(("result", "value"), rows, id="run-summary"))
    if state in (FAILED, CANCELLED):
        kind = "error" if state == FAILED else "info"
        return (*progress, message(f"{state}: {status['message']}", kind), True, no_update,
                no_update, no_update)
    text = f"{status['label']}: step {status['done'] + 1} of {status['total']} ({status['step']})"
    return (*progress, message(text, "info"), False, no_update, no_update, no_update)


def layout(context, store):
    from dash import dcc, html

    from cvtlab.app.figures_curve import placeholder_figure

    return html.Div([
        html.H2("Launch, drag race, hill climb"),
        html.Div([
            dcc.RadioItems(id="run-scenario", options=list(SCENARIOS), value="launch",
                           inline=True),
            html.Label(["duration ", dcc.Input(id="run-duration", placeholder="30 s",
                                               style={"width": "80px"})]),
            html.Label(["drag distance ", dcc.Input(id="run-distance", value="500 ft",
                                                    style={"width": "80px"})]),
            html.Label(["hill grade ", dcc.Input(id="run-grade", value="15 %",
                                                 style={"width": "80px"})]),
            html.Button("Run", id="run-start"), html.Button("Cancel", id="run-cancel"),
            html.Progress(id="run-progress", value="0", max="1"),
        ], className="row"),
        html.Div(id="run-status"),
        # enabled at first, so that coming back to the page shows the last run again
        dcc.Interval(id="run-poll", interval=POLL_MS, disabled=False),
        html.Div([html.Button("Download the run (CSV)", id="download-run-button"),
                  dcc.Download(id="download-run")], className="row"),
        dcc.Graph(id="run-graph", figure=placeholder_figure("press Run to simulate")),
        dcc.Graph(id="pulley-graph", figure=placeholder_figure("the belt on its pulleys, "
                                                               "played back with the run")),
        html.Div(id="run-summary-box"),
    ])


def register(app, context) -> None:
    from dash import Input, Output, State, dcc, no_update

    from cvtlab.app.ui import message, require

    @app.callback(Output(RUN_STORE, "data"), Output("run-poll", "disabled"),
                  Output("run-status", "children"), Input("run-start", "n_clicks"),
                  State("run-scenario", "value"), State("run-duration", "value"),
                  State("run-distance", "value"), State("run-grade", "value"),
                  State(SETUP_STORE, "data"), prevent_initial_call=True)
    def on_start(clicks, scenario, duration, distance, grade, store):
        require(clicks)
        job_id, text = start_run(context, store, scenario, duration, distance, grade)
        if job_id is None:
            return no_update, True, message(text, "error")
        return {"job": job_id}, False, message(text, "info")

    @app.callback(Output("run-progress", "value"), Output("run-progress", "max"),
                  Output("run-status", "children", allow_duplicate=True),
                  Output("run-poll", "disabled", allow_duplicate=True),
                  Output("run-graph", "figure"), Output("pulley-graph", "figure"),
                  Output("run-summary-box", "children"), Input("run-poll", "n_intervals"),
                  State(RUN_STORE, "data"), prevent_initial_call=True)
    def on_poll(_ticks, run):
        value, total, *rest = poll_outputs(context, (run or {}).get("job"))
        return str(value), str(total), *rest

    @app.callback(Output("run-status", "children", allow_duplicate=True),
                  Input("run-cancel", "n_clicks"), State(RUN_STORE, "data"),
                  prevent_initial_call=True)
    def on_cancel(clicks, run):
        require(clicks)
        if context.jobs.cancel((run or {}).get("job")):
            return message("cancelling: the run stops at its next step", "info")
        return message("nothing is running", "info")

    @app.callback(Output("download-run", "data"), Input("download-run-button", "n_clicks"),
                  State(RUN_STORE, "data"), prevent_initial_call=True)
    def on_download(clicks, run):
        require(clicks)
        job = context.jobs.get((run or {}).get("job"))
        if job is None or "run" not in job.results:
            return no_update
        return dcc.send_string(job.results["run"].to_csv_text(),
                               f"{job.results['run'].meta.get('name', 'run')}.csv")


__all__ = ["NAME", "PATH", "POLL_MS", "SCENARIOS", "layout", "poll_outputs", "register",
           "run_arguments", "run_steps", "start_run"]
