"""Advice: what is wrong with a run and what to change, in the thesis's terms.

The run is a logged launch (:func:`cvtlab.io.logs.read_log`) or, without one, the setup's
own simulated launch; both are measured by :func:`cvtlab.metrics.run_metrics`, so a log and
a simulation are judged alike. The findings (thesis section 2.2.3 and Figure 13):

* **engagement** too low (within 300 rpm of idle: the clutch drags) or too high (above the
  start of the power band), or off a given ``engagement`` target;
* **held shift** off the power peak (more than ``max(50 rpm, 3 %)``);
* **shift rising or falling** across the shift (the engine speed at the end of the shift
  band minus at its start, more than 150 rpm);
* **over-rev at top speed** (more than 200 rpm over the peak);
* **backshift under load** (full throttle on a grade, default 15 %: held below the band);
* **long slip** (the launch slips past 15 % of top speed before the belt locks).

Each recommendation follows the thesis's rules: the driving clutch sets engine speed
(flyweights, spring pretension for engagement); the spring rate straightens the shift (a
stiffer spring if the rpm drops during the shift, softer if it rises); the helix for the
shift and the backshift; the torsion pretension for the backshift (its hole, on a setup
that gives one). Each is quantified by the model: the sensitivity of the metric per tuner
unit (central differences of full runs on the quasi-static model), so the advice reads
"-3.5 g on each arm lowers the held shift by 200 rpm". Where the model's sensitivity has the
other sign than the rule of thumb, or another part moves the metric far more per unit, the
advice says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cvtlab.constants import INCH, LBF, MPH, RPM
from cvtlab.results import Result
from cvtlab.tuning.evaluate import curve_metrics, quasi_static
from cvtlab.tuning.knobs import HOLE_KEY, KNOBS, knob_key, tuned_setup, value_of

IDLE_MARGIN_RPM = 300.0
HELD_TOLERANCE_RPM = 50.0
HELD_TOLERANCE_SHARE = 0.03
RISE_LIMIT_RPM = 150.0
OVERREV_LIMIT_RPM = 200.0
SLIP_SHARE = 0.18
LOAD_GRADE = "15 %"


@dataclass
class Finding:
    """One thing wrong, the change the rules point to, the model's number for it."""

    issue: str
    observed: str
    reference: str
    part: str
    change: str
    rule: str
    model_note: str = ""


class AdviceResult(Result):
    """One row per finding: ``issue``, ``observed``, ``reference``, ``part`` (the setup key
    to change), ``change`` (quantified), ``rule`` (the thesis's), ``model_note`` (where the
    model disagrees or adds). ``summary``: the run's metrics and the references."""

    @property
    def findings(self) -> list[Finding]:
        return getattr(self, "_findings", [])

    def lines(self) -> list[str]:
        """The advice as sentences."""
        out = []
        for f in self.findings:
            text = f"{f.issue}: {f.observed} ({f.reference}). {f.change} [{f.rule}]"
            out.append(text + (f" Model: {f.model_note}" if f.model_note else ""))
        return out


def shift_trend_rpm(run, ratio_range) -> float:
    """Engine speed at the end of the shift band minus at its start (median of the last
    and first quarter of the in-band samples, in time order): > 0 a rising shift."""
    ratio = np.asarray(run["cvt_ratio"], float) if "cvt_ratio" in _names(run) else None
    if ratio is None:
        return math.nan
    engine = np.asarray(run["engine_speed_rpm"], float)
    low, high = sorted(ratio_range)
    inside = np.flatnonzero(np.isfinite(ratio) & (ratio > 1.1 * low) & (ratio < 0.9 * high))
    if inside.size < 8:
        return math.nan
    quarter = max(inside.size // 4, 2)
    return float(np.median(engine[inside[-quarter:]]) - np.median(engine[inside[:quarter]]))


def _names(run):
    columns = getattr(run, "columns", run)
    return set(columns)


def _ratio_column(run, setup):
    """A log has no ratio column: engine / (wheel x reduction) where the wheel turns."""
    if "cvt_ratio" in _names(run):
        return run
    engine = np.asarray(run["engine_speed_rpm"], float)
    wheel = np.asarray(run["wheel_speed_rpm"], float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(wheel > 50.0, engine / (wheel * setup.driveline.reduction), np.nan)
    return {"engine_speed_rpm": engine, "cvt_ratio": ratio}


def _curve_slope(setup, key, metric, grade=None):
    step = KNOBS[key].tuner_step
    value = value_of(setup, key)
    sides = [curve_metrics(tuned_setup(setup, {key: value + s}), grade=grade)[metric]
             for s in (step, -step)]
    return (sides[0] - sides[1]) / 2.0


def solve_knobs(setup, keys, wanted: dict):
    """SI values of ``keys`` that bring batch metrics to ``wanted`` ``{metric: (value,
    tolerance)}`` within the knobs' default ranges (:func:`cvtlab.tuning.inverse.solve`),
    or None; with the closest values reached either way."""
    from cvtlab.tuning.inverse import solve
    from cvtlab.tuning.knobs import parse_axis
    from cvtlab.tuning.targets import METRICS, Target

    axes = [parse_axis(k, setup, require_range=False) for k in keys]
    targets = [Target(METRICS[m], "=", float(v), float(t)) for m, (v, t) in wanted.items()]

    def evaluate(values):
        return quasi_static(setup, {a.key: values[:, j] for j, a in enumerate(axes)})

    found = solve(evaluate, targets, axes, [value_of(setup, k) for k in keys],
                  samples=24 * len(keys), seeds=3, iterations=20)
    reached = {m: float(found.metrics[m][0]) for m in wanted}
    return (found.values[0] if found.met[0] else None), reached, axes


def _units(key: str, count: float) -> str:
    """``count`` tuner units of ``key`` as the change a tuner makes."""
    knob = KNOBS[key]
    amount = count * knob.tuner_step
    if key == "primary.flyweight_mass":
        return f"{amount * 1e3:+.1f} g on each arm"
    if key == "secondary.helix_angle":
        return f"{math.degrees(amount):+.1f} deg of helix"
    if key == "secondary.torsion_preload":
        return f"{count:+.1f} preload holes ({math.degrees(amount):+.0f} deg)"
    if key == HOLE_KEY:
        return f"{count:+.1f} preload holes"
    if key == "primary.spring_installed_length":
        shims = -amount / INCH
        return (f"{shims:.3f} in of shims" if shims >= 0 else
                f"{-shims:.3f} in less shim (longer installed length)")
    if key == "primary.spring_rate":
        return f"{amount / (LBF / INCH):+.1f} lbf/in of spring rate"
    return f"{count:+.2f} x {knob.tuner_label}"


def _preload_text(setup, shims_count):
    """The pretension change of ``shims_count`` shim units: rate x shim length (eq 15)."""
    rate = setup.primary.spring_rate
    if rate is None:
        return ""
    change = rate * (-KNOBS["primary.spring_installed_length"].tuner_step) * shims_count
    return f"{change / LBF:+.0f} lbf spring preload"


def advise(setup, *, log=None, engagement=None, grade=LOAD_GRADE) -> AdviceResult:
    """What to change, from a logged or simulated launch (module docstring).

    Parameters
    ----------
    setup : Setup or str
    log : LogRun or mapping, optional
        A logged launch (columns ``time_s``, ``engine_speed_rpm``, ``wheel_speed_rpm``);
        default: the setup's simulated 10 s launch.
    engagement : str or float, optional
        Engagement target (``"2600 rpm"``); default: the idle-to-power-band window.
    grade : str or float
        The load of the backshift check.

    Returns
    -------
    AdviceResult

    Examples
    --------
    >>> import cvtlab
    >>> heavy = cvtlab.example("baja-gx9-ch440", ["primary.flyweight_mass=170 g"])
    >>> advice = cvtlab.advise(heavy)
    >>> "primary.flyweight_mass" in advice["part"]
    True
    """
    from cvtlab.jobs import simulate
    from cvtlab.metrics import run_metrics

    if isinstance(setup, str):
        from cvtlab.examples import example

        setup = example(setup)
    ratio_range = (setup.ratio_range.low_ratio, setup.ratio_range.high_ratio)
    source = "log"
    if log is None:
        log, source = simulate(setup, "launch", duration=10.0), "simulated launch"
    measured = run_metrics(log, reduction=setup.driveline.reduction, ratio_range=ratio_range,
                           governed_speed_rpm=setup.engine.governed_speed / RPM)
    curve = curve_metrics(setup)
    base = quasi_static(setup, {})
    peak, band_low, band_high = (curve["power_peak_speed_rpm"], curve["power_band_low_rpm"],
                                 curve["power_band_high_rpm"])
    idle = setup.engine.idle_speed / RPM
    findings: list[Finding] = []
    engaged = float(base["engagement_speed_rpm"][0]) if source != "log" else \
        measured["launch_speed_rpm"]
    _engagement(findings, setup, engaged, engagement, idle, band_low, base, source)
    _held(findings, setup, measured["held_shift_speed_rpm"], peak, base)
    _rise(findings, setup, shift_trend_rpm(_ratio_column(log, setup), ratio_range), base)
    _overrev(findings, setup, curve, measured, peak, ratio_range, source)
    loaded = _backshift(findings, setup, band_low, band_high, grade)
    _slip(findings, setup, curve)
    columns = {name: np.array([getattr(f, name) for f in findings], dtype=object)
               for name in ("issue", "observed", "reference", "part", "change", "rule",
                            "model_note")}
    summary = {"setup": setup.name, "run": source,
               "held_shift_speed_rpm": measured["held_shift_speed_rpm"],
               "launch_speed_rpm": measured["launch_speed_rpm"],
               "engagement_speed_rpm": engaged,
               "max_engine_speed_rpm": measured["max_engine_speed_rpm"],
               "power_peak_speed_rpm": peak, "power_band_rpm": [band_low, band_high],
               "loaded_held_shift_speed_rpm": loaded,
               "grade": str(grade), "findings": len(findings)}
    result = AdviceResult(columns=columns, summary=summary,
                          meta={"solver": "advise", "setup": setup.name})
    result._findings = findings
    return result


def _change(setup, key, value) -> str:
    """The change from the setup's value to ``value`` in the tuner's words."""
    return _units(key, (value - value_of(setup, key)) / KNOBS[key].tuner_step)


def _engagement(findings, setup, engaged, target, idle, band_low, base, source):
    from cvtlab.conditions import optional_condition

    what = "engagement" if source != "log" else "launch rpm (the log's engagement)"
    if target is not None:
        wanted = optional_condition("engine_speed", target) / RPM
        if abs(engaged - wanted) <= 50.0:
            return
        reference = f"target {wanted:.0f} rpm"
    elif engaged < idle + IDLE_MARGIN_RPM:
        wanted, reference = idle + IDLE_MARGIN_RPM + 100.0, (
            f"idle {idle:.0f} rpm + {IDLE_MARGIN_RPM:.0f}: below it the clutch drags at idle")
    elif engaged > band_low:
        wanted, reference = band_low - 200.0, (
            f"the power band starts at {band_low:.0f} rpm: it should engage below it")
    else:
        return
    delta = wanted - engaged
    goal = float(base["engagement_speed_rpm"][0]) + delta  # the model's engagement to reach
    options, notes, part = [], [], None
    for key in ("primary.spring_installed_length", "primary.flyweight_mass"):
        if value_of(setup, key) is None:
            continue
        value, reached, axes = solve_knobs(setup, [key], {"engagement_speed_rpm": (goal, 10.0)})
        if value is None:
            notes.append(f"{key} alone cannot (within {axes[0].text(axes[0].low, 4)}.."
                         f"{axes[0].text(axes[0].high, 4)} it reaches "
                         f"{reached['engagement_speed_rpm']:.0f} rpm)")
            continue
        text = _change(setup, key, value[0])
        if key == "primary.spring_installed_length":
            count = (value[0] - value_of(setup, key)) / KNOBS[key].tuner_step
            preload = _preload_text(setup, count)
            text = f"{preload} ({text})" if preload else text
        options.append(text)
        part = part or key
    findings.append(Finding(
        f"{what} too {'low' if delta > 0 else 'high'}", f"{engaged:.0f} rpm", reference,
        part or "primary.spring_installed_length",
        (f"{' or '.join(options)} {'raises' if delta > 0 else 'lowers'} engagement by "
         f"{abs(delta):.0f} rpm") if options else "neither the spring nor the flyweights "
        "reach it within their ranges", "pretension controls engagement; the spring first, "
        "then the flyweights (thesis 2.2.3, eq 15)", "; ".join(notes)))


def _held(findings, setup, held, peak, base):
    if not np.isfinite(held):
        return
    tolerance = max(HELD_TOLERANCE_RPM, HELD_TOLERANCE_SHARE * peak)
    delta = peak - held
    if abs(delta) <= tolerance:
        return
    goal = float(base["held_shift_speed_rpm"][0]) + delta
    engage = float(base["engagement_speed_rpm"][0])
    key = "primary.flyweight_mass"
    value, reached, axes = solve_knobs(setup, [key], {"held_shift_speed_rpm": (goal, 10.0)})
    verb = "raises" if delta > 0 else "lowers"
    notes = []
    if value is not None:
        change = f"{_change(setup, key, value[0])} {verb} the held shift by {abs(delta):.0f} rpm"
        pair = ["primary.flyweight_mass", "primary.spring_installed_length"]
        both, _, _ = solve_knobs(setup, pair, {"held_shift_speed_rpm": (goal, 10.0),
                                               "engagement_speed_rpm": (engage, 10.0)})
        if both is not None:
            change += (f"; with engagement kept: {_change(setup, pair[0], both[0])} and "
                       f"{_change(setup, pair[1], both[1])}")
    else:
        change = (f"the flyweights alone cannot: within {axes[0].text(axes[0].low, 4)}.."
                  f"{axes[0].text(axes[0].high, 4)} the held shift reaches "
                  f"{reached['held_shift_speed_rpm']:.0f} rpm")
        helix, reached_h, axes_h = solve_knobs(setup, [key, "secondary.helix_angle"],
                                               {"held_shift_speed_rpm": (goal, 10.0)})
        if helix is not None:
            notes.append(f"with the helix as well: {_change(setup, key, helix[0])} and "
                         f"{_change(setup, 'secondary.helix_angle', helix[1])} "
                         "(the model needs the driven clutch too, against the rule)")
    findings.append(Finding(
        f"held shift {'below' if delta > 0 else 'above'} the power peak", f"{held:.0f} rpm",
        f"power peak {peak:.0f} rpm", key, change,
        "the driving clutch sets engine speed: flyweights (thesis 2.2.2)", "; ".join(notes)))


def _rise(findings, setup, rise, base):
    if not np.isfinite(rise) or abs(rise) <= RISE_LIMIT_RPM:
        return
    goal = float(base["shift_rise_rpm"][0]) - rise  # take the observed rise out
    issue = "shift rising across the shift" if rise > 0 else "shift falling across the shift"
    key = "primary.spring_rate"
    notes, change = [], "a spring of another rate"
    if value_of(setup, key) is not None:
        value, reached, axes = solve_knobs(setup, [key], {"shift_rise_rpm": (goal, 25.0)})
        if value is not None:
            stiffer = value[0] > value_of(setup, key)
            change = f"{_change(setup, key, value[0])} flattens the shift"
            if stiffer == (rise > 0):
                notes.append("the model disagrees with the rule of thumb: here a "
                             f"{'stiffer' if stiffer else 'softer'} spring flattens it")
        else:
            change = (f"the spring rate alone cannot: within {axes[0].text(axes[0].low, 4)}.."
                      f"{axes[0].text(axes[0].high, 4)} the model's shift-out to shift-end "
                      f"rise only reaches {reached['shift_rise_rpm']:.0f} rpm, {goal:.0f} "
                      "needed")
    helix, _, _ = solve_knobs(setup, ["secondary.helix_angle"], {"shift_rise_rpm": (goal, 25.0)})
    if helix is not None:
        notes.append(f"{_change(setup, 'secondary.helix_angle', helix[0])} does it on the "
                     "driven side")
    findings.append(Finding(
        issue, f"{rise:+.0f} rpm from shift start to end", f"within +-{RISE_LIMIT_RPM:.0f} rpm",
        key, change,
        "rpm drops during the shift: stiffer spring; rpm rises: softer spring (thesis 2.2.3)",
        "; ".join(notes)))


def _overrev(findings, setup, curve, measured, peak, ratio_range, source):
    overrev = (measured["max_engine_speed_rpm"] - peak if source == "log"
               else curve["overrev_at_top_speed_rpm"])
    if not np.isfinite(overrev) or overrev <= OVERREV_LIMIT_RPM:
        return
    from cvtlab.jobs import shift_curve

    at_top = shift_curve(setup).summary["ratio_at_top_speed"]
    complete = at_top <= min(ratio_range) * 1.01
    if complete:
        change = ("the CVT is on its high ratio: only gearing moves this "
                  "(driveline.reduction) or a longer top ratio")
        part, note = "driveline.reduction", ""
    else:
        change = (f"the shift stops at ratio {at_top:.3f} short of {min(ratio_range):.3f}: "
                  "more flyweight force at the end of travel (heavier tip, thesis 2.2.3) or "
                  "a steeper helix lets it finish")
        part, note = "primary.flyweight_mass", "a governed engine sits on its governor here"
    findings.append(Finding("over-rev at top speed", f"{overrev:+.0f} rpm over the peak",
                            f"within {OVERREV_LIMIT_RPM:.0f} rpm of {peak:.0f} rpm", part,
                            change, "a straight shift on the power peak (thesis Fig. 13)",
                            note))


def _within(setup, key, count) -> bool:
    """Whether ``count`` tuner units of ``key`` stay inside the knob's default range."""
    from cvtlab.tuning.knobs import default_bounds

    low, high = default_bounds(KNOBS[key], setup)
    value = value_of(setup, key) + count * KNOBS[key].tuner_step
    return bool(np.isfinite(value) and low <= value <= high)


def _backshift(findings, setup, band_low, band_high, grade):
    """The engine speed climbing the grade at full throttle (the top speed on it: tractive
    force = road load) against the power band; returned."""
    climb = curve_metrics(setup, grade=grade)["top_speed_engine_rpm"]
    if not np.isfinite(climb) or band_low <= climb <= band_high:
        return climb
    delta = (band_low + 100.0 if climb < band_low else band_high - 100.0) - climb
    options, notes = [], []
    for key in ("secondary.helix_angle", knob_key("secondary.torsion_preload", setup)):
        if value_of(setup, key) is None:
            continue
        slope = _curve_slope(setup, key, "top_speed_engine_rpm", grade)
        if not (np.isfinite(slope) and abs(slope) > 1e-6):
            notes.append(f"{key} does not move it in the model")
            continue
        count = delta / slope
        if _within(setup, key, count):
            options.append(_units(key, count))
        else:
            notes.append(f"{key}: {slope:+.0f} rpm {KNOBS[key].tuner_label}, so "
                         f"{_units(key, count)} would be needed, past any real part")
    findings.append(Finding(
        "backshift under load" if climb < band_low else "over-rev under load",
        f"{climb:.0f} rpm climbing a {grade} grade at full throttle",
        f"power band {band_low:.0f}-{band_high:.0f} rpm", "secondary.helix_angle",
        (f"{' or '.join(options)} brings it to {climb + delta:.0f} rpm" if options else
         "the helix and the torsion preload cannot reach it within their ranges"),
        "the helix for the shift and the backshift; the torsion pretension for the "
        "backshift (thesis 2.2.3)", "; ".join(notes)))
    return climb


def _slip(findings, setup, curve):
    lock_up, top = curve["lock_up_vehicle_speed_mps"], curve["top_vehicle_speed_mps"]
    if not (np.isfinite(lock_up) and np.isfinite(top)) or lock_up <= SLIP_SHARE * top:
        return
    wanted = SLIP_SHARE * top - lock_up
    options, best = [], None
    for key in ("primary.flyweight_mass", "primary.spring_installed_length",
                "secondary.helix_angle"):
        if value_of(setup, key) is None:
            continue
        slope = _curve_slope(setup, key, "lock_up_vehicle_speed_mps")
        if slope and np.isfinite(slope) and abs(slope) > 1e-6:
            count = wanted / slope
            if _within(setup, key, count):
                options.append((abs(count), key, f"{_units(key, count)}"))
    options.sort()
    if options:
        best = options[0][1]
    findings.append(Finding(
        "long slip at launch", f"the belt slips to {lock_up / MPH:.1f} mph",
        f"{SLIP_SHARE:.0%} of the {top / MPH:.0f} mph top speed", best or "primary",
        (" or ".join(o[2] for o in options[:2]) + f" locks it {(-wanted) / MPH:.1f} mph "
         "sooner") if options else "more primary clamp at the low stop",
        "match the flyweights and springs to minimise slippage (thesis 2.2.3, phase C)"))
