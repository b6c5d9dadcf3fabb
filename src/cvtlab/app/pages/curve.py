"""The shift-curve page: sliders for flyweight mass, primary spring rate and preload, helix
angle and torsion preload (its pretension hole, where the setup gives one); the shift curve,
the force map and the held rpm follow them.

A slider move is a what-if: the sliders become ``--set`` overrides of the stored setup
(:func:`slider_overrides`, only those that differ from it) and the curve is solved again
(:func:`cvtlab.shift_curve`, ~10 ms; the whole update with its figures well under a second).
"Keep these values" writes them into the setup that the other pages use.
"""

from __future__ import annotations

import dataclasses
import math

from cvtlab.app.context import SETUP_STORE
from cvtlab.app.state import current_setup, stored
from cvtlab.errors import CvtError
from cvtlab.units import from_si

PATH, NAME = "/curve", "Shift curve"


@dataclasses.dataclass(frozen=True)
class SliderSpec:
    """A slider: its id, label, unit, the setup value in that unit and its range."""

    name: str
    label: str
    unit: str
    value: float
    low: float
    high: float
    step: float
    disabled: bool = False
    note: str = ""


def _deg(value: float) -> float:
    return math.degrees(value)


def slider_specs(setup) -> list[SliderSpec]:
    """The five sliders, ranged around the setup's own values."""
    primary, secondary = setup.primary, setup.secondary
    mass = from_si(primary.flyweight_mass, "mass", "g")
    specs = [SliderSpec("flyweight_mass", "flyweight mass (each)", "g", mass,
                        math.floor(0.5 * mass), math.ceil(1.5 * mass), 1.0)]
    if primary.spring_rate is not None:
        rate = from_si(primary.spring_rate, "stiffness", "lbf/in")
        preload = from_si(primary.spring_preload, "force", "lbf")
        specs += [SliderSpec("spring_rate", "primary spring rate", "lbf/in", rate,
                             math.floor(0.5 * rate), math.ceil(1.5 * rate), 1.0),
                  SliderSpec("spring_preload", "primary spring preload", "lbf", preload, 0.0,
                             math.ceil(2.0 * preload + 10.0), 1.0,
                             note="sets the installed length")]
    else:
        note = "the spring is given by force points: edit it on the setup page"
        specs += [SliderSpec("spring_rate", "primary spring rate", "lbf/in", 0.0, 0.0, 1.0,
                             1.0, disabled=True, note=note),
                  SliderSpec("spring_preload", "primary spring preload", "lbf", 0.0, 0.0, 1.0,
                             1.0, disabled=True, note=note)]
    if secondary.helix_angle is not None:
        helix, note = _deg(secondary.helix_angle), ""
    else:
        helix, note = _deg(secondary.helix_segments[0][0]), "replaces the multi-angle helix"
    specs.append(SliderSpec("helix_angle", "helix angle", "deg", helix, max(10.0, helix - 14.0),
                            min(70.0, helix + 14.0), 0.5, note=note))
    hole = secondary.torsion_preload_hole
    if hole is not None:
        specs.append(SliderSpec("torsion_preload", "torsion pretension hole", "hole",
                                float(hole), float(max(0, hole - 4)), float(hole + 4), 1.0,
                                note=f"{_deg(secondary.torsion_hole_pitch):.3g} deg per hole"))
    else:
        torsion = _deg(secondary.torsion_preload)
        specs.append(SliderSpec("torsion_preload", "torsion spring preload", "deg", torsion,
                                0.0, max(2.0 * torsion, 120.0), 1.0))
    return specs


def readout(spec: SliderSpec, value) -> str:
    """A slider's value as shown beside it (``"134 g"``, ``"hole 6"``)."""
    if value is None:
        return ""
    return f"hole {value:g}" if spec.unit == "hole" else f"{value:g} {spec.unit}"


def _differs(a: float, b: float) -> bool:
    return not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


def slider_overrides(setup, values: dict) -> list[str]:
    """``--set`` overrides for the slider ``values`` (by slider name, in the slider units)
    that differ from ``setup``.

    Examples
    --------
    >>> import cvtlab
    >>> setup = cvtlab.example("baja-gx9-ch440")
    >>> slider_overrides(setup, {"flyweight_mass": 134, "helix_angle": 34})
    ['secondary.helix_angle=34 deg']
    >>> slider_overrides(setup, {"spring_preload": 80})
    ['primary.spring_installed_length=1.66667 in']
    """
    specs = {spec.name: spec for spec in slider_specs(setup)}
    overrides = []
    value = values.get("flyweight_mass")
    if value is not None and _differs(value, specs["flyweight_mass"].value):
        overrides.append(f"primary.flyweight_mass={value:g} g")
    rate_spec = specs["spring_rate"]
    rate = values.get("spring_rate")
    if not rate_spec.disabled:
        if rate is not None and _differs(rate, rate_spec.value):
            overrides.append(f"primary.spring_rate={rate:g} lbf/in")
        preload = values.get("spring_preload")
        rate = rate if rate is not None else rate_spec.value
        if preload is not None and (_differs(preload, specs["spring_preload"].value)
                                    or _differs(rate, rate_spec.value)):
            free = from_si(setup.primary.spring_free_length, "length", "in")
            installed = free - preload / rate if rate > 0 else free
            overrides.append(f"primary.spring_installed_length={installed:.6g} in")
    helix = values.get("helix_angle")
    if helix is not None and _differs(helix, specs["helix_angle"].value):
        overrides.append(f"secondary.helix_angle={helix:g} deg")
    torsion, spec = values.get("torsion_preload"), specs["torsion_preload"]
    if torsion is not None and _differs(torsion, spec.value):
        overrides.append(f"secondary.torsion_preload_hole={int(round(torsion))}"
                         if spec.unit == "hole" else f"secondary.torsion_preload={torsion:g} deg")
    return overrides


@dataclasses.dataclass
class CurveView:
    """A solved what-if: the setup, its overrides, the curve and force map, or an error."""

    setup: object
    overrides: list
    curve: object = None
    force_map: object = None
    error: str = ""

    @property
    def held_text(self) -> str:
        from cvtlab.summary_text import format_value

        if self.curve is None:
            return "—"
        return format_value("held_shift_speed_rpm",
                            self.curve.summary.get("held_shift_speed_rpm")) or "no shift"


def curve_view(setup, values: dict) -> CurveView:
    """The shift curve and force map of ``setup`` with the slider ``values`` applied; a value
    the setup cannot take (a preload that binds the spring, say) is an error in the view."""
    import cvtlab

    try:
        overrides = slider_overrides(setup, values)
        what_if = cvtlab.override_setup(setup, overrides, option="slider")
        return CurveView(what_if, overrides, cvtlab.shift_curve(what_if),
                         cvtlab.force_map(what_if))
    except CvtError as exc:
        return CurveView(setup, [], error=str(exc))


def curve_outputs(view: CurveView) -> tuple:
    """What the page shows of a view: the two figures, the held rpm, cards and a message."""
    from dash import no_update

    from cvtlab.app.figures_curve import force_map_figure, shift_curve_figure
    from cvtlab.app.ui import Card, cards, message

    if view.curve is None:
        return no_update, no_update, no_update, no_update, message(
            f"{view.error}\nthe curve shows the last values that worked", "error")
    s = view.curve.summary
    shown = cards([Card("engages", "engagement_speed_rpm", s.get("engagement_speed_rpm")),
                   Card("shift-out", "shift_out_speed_rpm", s.get("shift_out_speed_rpm")),
                   Card("top speed", "top_vehicle_speed_mph", s.get("top_vehicle_speed_mph")),
                   Card("engine at top speed", "top_speed_engine_rpm",
                        s.get("top_speed_engine_rpm"))], id_prefix="curve")
    text = ("what-if: " + ", ".join(view.overrides)) if view.overrides else \
        "the stored setup (move a slider for a what-if)"
    notes = view.curve.meta.get("warnings") or []
    text += "".join(f"\nwarning: {note}" for note in notes)
    return (shift_curve_figure(view.curve), force_map_figure(view.force_map), view.held_text,
            shown, message(text, "error" if notes else "info"))


def _slider_row(spec: SliderSpec):
    from dash import dcc, html

    marks = {spec.low: f"{spec.low:g}", spec.high: f"{spec.high:g}"}
    if not spec.disabled:
        marks[spec.value] = {"label": f"{spec.value:g}", "style": {"fontWeight": "bold"}}
    return html.Div([
        html.Label([spec.label, html.Br(), html.Small(spec.note, style={"color": "#777"})]),
        dcc.Slider(id=f"slider-{spec.name}", min=spec.low, max=spec.high, step=spec.step,
                   value=spec.value, marks=marks, disabled=spec.disabled,
                   tooltip={"placement": "bottom", "always_visible": False},
                   updatemode="mouseup", allow_direct_input=False),
        html.Span(readout(spec, spec.value), className="value",
                  id=f"slider-{spec.name}-value")], className="slider-row")


def layout(context, store):
    from dash import dcc, html

    setup = current_setup(store)
    view = curve_view(setup, {})
    figure, forces, held, shown, note = curve_outputs(view)
    return html.Div([
        html.H2("Shift curve and force map"),
        html.Div([html.Span("held shift speed: ", style={"fontSize": "1.2em"}),
                  html.Span(held, id="held-rpm", style={"fontSize": "1.6em",
                                                        "fontWeight": "bold"})]),
        html.Div(shown, id="curve-cards"),
        *[_slider_row(spec) for spec in slider_specs(setup)],
        html.Div([html.Button("Keep these values in the setup", id="keep-sliders"),
                  html.Button("Download the curve (CSV)", id="download-curve-button"),
                  dcc.Download(id="download-curve")], className="row"),
        html.Div(note, id="curve-message"),
        dcc.Graph(id="curve-graph", figure=figure),
        dcc.Graph(id="force-graph", figure=forces),
    ])


SLIDER_NAMES = ("flyweight_mass", "spring_rate", "spring_preload", "helix_angle",
                "torsion_preload")


def register(app, context) -> None:
    from dash import Input, Output, State, dcc, no_update

    from cvtlab.app.ui import message, require

    slider_inputs = [Input(f"slider-{name}", "value") for name in SLIDER_NAMES]

    @app.callback(Output("curve-graph", "figure"), Output("force-graph", "figure"),
                  Output("held-rpm", "children"), Output("curve-cards", "children"),
                  Output("curve-message", "children"), *slider_inputs, State(SETUP_STORE, "data"),
                  prevent_initial_call=True)
    def on_slider(*arguments):
        *values, store = arguments
        return curve_outputs(curve_view(current_setup(store), dict(zip(SLIDER_NAMES, values,
                                                                       strict=True))))

    def show_value(name):
        def on_value(value, store):
            specs = {spec.name: spec for spec in slider_specs(current_setup(store))}
            return readout(specs[name], value)
        return on_value

    for name in SLIDER_NAMES:
        app.callback(Output(f"slider-{name}-value", "children"),
                     Input(f"slider-{name}", "value"), State(SETUP_STORE, "data"),
                     prevent_initial_call=True)(show_value(name))

    @app.callback(Output(SETUP_STORE, "data", allow_duplicate=True),
                  Output("curve-message", "children", allow_duplicate=True),
                  Input("keep-sliders", "n_clicks"), *[State(f"slider-{n}", "value")
                                                       for n in SLIDER_NAMES],
                  State(SETUP_STORE, "data"), prevent_initial_call=True)
    def on_keep(clicks, *arguments):
        require(clicks)
        *values, store = arguments
        view = curve_view(current_setup(store), dict(zip(SLIDER_NAMES, values, strict=True)))
        if view.curve is None:
            return no_update, message(view.error, "error")
        if not view.overrides:
            return no_update, message("the sliders are at the setup's values", "info")
        return (stored(view.setup, store.get("label")),
                message("kept in the setup: " + ", ".join(view.overrides), "ok"))

    @app.callback(Output("download-curve", "data"), Input("download-curve-button", "n_clicks"),
                  *[State(f"slider-{n}", "value") for n in SLIDER_NAMES],
                  State(SETUP_STORE, "data"), prevent_initial_call=True)
    def on_download(clicks, *arguments):
        require(clicks)
        *values, store = arguments
        view = curve_view(current_setup(store), dict(zip(SLIDER_NAMES, values, strict=True)))
        if view.curve is None:
            return no_update
        return dcc.send_string(view.curve.to_csv_text(), "shift-curve.csv")


__all__ = ["CurveView", "NAME", "PATH", "SLIDER_NAMES", "SliderSpec", "curve_outputs",
           "curve_view", "layout", "readout", "register", "slider_overrides", "slider_specs"]
