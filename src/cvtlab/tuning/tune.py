"""From targets to a tune: continuous solve, real parts, time-domain check, ranked.

1. The targets on batch metrics (engagement, held shift, shift-out, ...) are solved for on
   the quasi-static batch, varying only the knobs allowed (:mod:`cvtlab.tuning.inverse`;
   default: the driving clutch's flyweight mass, spring rate and pretension, after the
   thesis's rule "to change engine speed, work on the driving clutch", section 2.2.2).
2. Each continuous tune is snapped to parts that exist (:mod:`cvtlab.tuning.snap`).
3. The best snapped tunes are built as setups (:func:`cvtlab.io.overrides.override_setup`,
   every part's checks run) and run in full: a quasi-static shift curve (top speed,
   power-band share, lock-up), a time-domain launch (time to 300 wheel rpm, the held shift
   in time) and, for a drag target, a drag run. Targets on those metrics are judged there.
4. Ranked: tunes meeting every target first, by the size of the change in tuner units
   (grams, 2 deg, holes, spring steps); the others by how far they miss. With a calibrated
   setup's covariance each prediction carries its band (:mod:`cvtlab.tuning.bands`).

>>> import cvtlab
>>> result = cvtlab.tune("baja-gx9-ch440", ["engagement=2600 rpm", "held_shift=3100 rpm"],
...                      verify=1)
>>> bool(result["targets_met"][0])
True
"""

from __future__ import annotations

import numpy as np

from cvtlab.errors import CvtError, SetupError
from cvtlab.results import Result
from cvtlab.tuning.evaluate import DRAG_DISTANCE, full_metrics, quasi_static
from cvtlab.tuning.knobs import (
    DRIVING_CLUTCH,
    KNOBS,
    check_keys,
    overrides,
    parse_axis,
    value_of,
)
from cvtlab.tuning.targets import METRICS, parse_target

#: metrics every verified candidate shows (besides the targets')
SHOWN = ("engagement_speed_rpm", "held_shift_speed_rpm", "shift_rise_rpm",
         "lock_up_vehicle_speed_mps", "top_vehicle_speed_mps", "power_band_share",
         "time_to_300_wheel_rpm_s")


class TuneResult(Result):
    """The ranked tunes (one row each, best first).

    ``columns``: ``rank``, each varied key in its unit (``secondary.helix_angle_deg``),
    every shown metric (``held_shift_speed_rpm``, ...) and its band's standard error
    (``..._band``, NaN without a calibration covariance), ``targets_met`` (0/1),
    ``worst_miss`` (in tolerances), ``change`` (size of the change in tuner units).
    ``summary``: the targets, the chosen tune's overrides and parts, its metrics, and
    ``blocked`` (why a target cannot be met, when none is). :attr:`setup` is the chosen
    tune with its provenance.
    """

    def plot(self, path=None, **kwargs):
        """The setup's shift curve against the chosen tune's
        (:func:`cvtlab.plotting.shift_curve.plot_shift_curve`)."""
        from cvtlab.jobs import shift_curve
        from cvtlab.plotting.shift_curve import plot_shift_curve

        tuned = shift_curve(self.setup)
        tuned.meta["setup"] = "tuned"
        base = shift_curve(self.base)
        return plot_shift_curve(tuned, path, overlays=(base,), labels=("as set up",),
                                title=kwargs.pop("title", f"tune of {self.base.name}"),
                                **kwargs)

    @property
    def setup(self):
        """The chosen tune as a setup (provenance on every changed value)."""
        return getattr(self, "_setup", None)

    @property
    def base(self):
        return getattr(self, "_base", None)

    @property
    def candidates(self) -> list[dict]:
        return getattr(self, "_candidates", [])


def _axes(setup, vary):
    keys = list(vary) if vary else [k for k in DRIVING_CLUTCH
                                     if value_of(setup, k) is not None]
    axes = [k if hasattr(k, "key") else parse_axis(k, setup, require_range=False)
            for k in keys]
    check_keys(axes)
    return axes


def _change_cost(setup, values, axes):
    """Size of the change in tuner units (root sum of squares)."""
    steps = []
    for axis, value in zip(axes, values, strict=True):
        unit = abs(KNOBS[axis.key].tuner_step) if axis.key in KNOBS else \
            (axis.high - axis.low) / 10.0
        steps.append((value - value_of(setup, axis.key)) / unit)
    return float(np.sqrt(np.sum(np.square(steps))))


def tune(setup, targets, *, vary=None, parts=None, verify: int = 5, samples: int = 256,
         seeds: int = 12, distance=DRAG_DISTANCE, grade=None, command: str | None = None,
         progress: bool = False, random_seed: int = 0) -> TuneResult:
    """Tunes that meet ``targets``, varying only ``vary``, on real parts, verified.

    Parameters
    ----------
    setup : Setup or str
        A setup, or the name of a bundled example.
    targets : sequence of str or Target
        ``"engagement=2600 rpm"``, ``"held_shift=3100 rpm +- 20 rpm"``, ``"t300<=2.1 s"``
        (:func:`cvtlab.tuning.targets.parse_target`).
    vary : sequence of str or Axis, optional
        Keys (knobs take their default range) or ``KEY=LOW..HIGH UNIT [step S]``; default
        the driving clutch (:data:`cvtlab.tuning.knobs.DRIVING_CLUTCH`).
    parts : str, optional
        A catalogue family (``"gx9"``) or a catalogue file: springs and helices snap to it.
    verify : int
        Snapped tunes run in full (quasi-static curve and time domain).
    samples, seeds : int
        Latin-hypercube samples and seeds of the continuous solve.
    distance : str or float
        Drag distance of a ``drag`` target.
    grade : str or float, optional
        Road grade of the quasi-static metrics (default the setup's).
    command : str, optional
        The command line, for the provenance of the chosen tune.
    progress : bool or callable
        A rich progress bar, or ``progress(done, total, description)`` called after the
        continuous solve, the snap and each verified tune (``total = verify + 2``;
        :mod:`cvtlab.tuning.progress`: what it raises stops the tune and propagates).

    Returns
    -------
    TuneResult

    Raises
    ------
    SetupError
        A bad target or vary text (naming the option and the text), no target.
    """
    from cvtlab.tuning.inverse import blocking, residual_matrix, solve
    from cvtlab.tuning.progress import Progress
    from cvtlab.tuning.snap import catalogue_parts, part_grid, snap

    if isinstance(setup, str):
        from cvtlab.examples import example

        setup = example(setup)
    if isinstance(targets, str):
        targets = [targets]
    targets = [t if hasattr(t, "metric") else parse_target(t) for t in targets]
    if not targets:
        raise SetupError("give at least one target, e.g. --target 'held_shift=3100 rpm'",
                         file="command line", key="--target")
    if isinstance(verify, bool) or not isinstance(verify, int) or verify < 1:
        raise SetupError("expected a whole number >= 1", key="verify", value=verify)
    axes = _axes(setup, vary)
    batch = [t for t in targets if t.metric.tier == "batch"]
    later = [t for t in targets if t.metric.tier != "batch"]
    start = np.array([value_of(setup, a.key) for a in axes])

    def evaluate(values):
        return quasi_static(setup, {a.key: values[:, j] for j, a in enumerate(axes)},
                            grade=grade)

    # steps: the continuous solve, the snap to parts, one per verified tune
    with Progress(progress, 2 + verify, "tune: continuous solve") as bar:
        solution = solve(evaluate, batch, axes, start, samples=samples, seeds=seeds,
                         random_seed=random_seed)
        blocked = [] if solution.met.any() or not batch else \
            blocking(solution, batch, axes, evaluate)
        bar.advance(description="tune: snapping to real parts")
        catalogue, family = catalogue_parts(parts)
        grids = [part_grid(a, setup, catalogue, family) for a in axes]
        rows = snap(solution, evaluate, batch, axes, grids)
        quick = evaluate(rows)
        R = residual_matrix(batch, quick) if batch else np.zeros((len(rows), 0))
        worst = np.max(np.abs(R), axis=1) if batch else np.zeros(len(rows))
        costs = np.array([_change_cost(setup, r, axes) for r in rows])
        order = np.lexsort((costs, np.where(worst <= 1.0, 0.0, worst)))
        chosen_rows = rows[order[:verify]]
        bar.advance(description="tune: verifying tunes in the time domain")
        candidates = _verify(setup, chosen_rows, axes, grids, targets, distance, grade, bar)
        bar.finish()
    candidates.sort(key=lambda c: (not c["targets_met"], c["worst_miss"]
                                   if not c["targets_met"] else 0.0, c["change"]))
    for rank, candidate in enumerate(candidates, 1):
        candidate["rank"] = rank
    if later and not any(c["targets_met"] for c in candidates):
        blocked.extend(_later_blocks(later, candidates))
    result = _result(setup, axes, targets, candidates, solution, blocked, grids)
    if candidates and "setup" in candidates[0]:
        result._setup = _provenance(candidates[0], setup, axes, command, len(candidates))
    result._base = setup
    result._candidates = candidates
    return result


def _verify(setup, rows, axes, grids, targets, distance, grade, bar):
    """Build each snapped tune as a setup (all checks) and run it in full (``bar``
    advanced after each)."""
    from cvtlab.io.overrides import override_setup
    from cvtlab.tuning.bands import calibration_covariance

    covariance = calibration_covariance(setup)
    tiers = ["batch", "curve", "launch"]
    if any(t.metric.tier == "drag" for t in targets):
        tiers.append("drag")
    candidates = []
    for row in rows:
        changed = {a.key: float(v) for a, v in zip(axes, row, strict=True)
                   if not np.isclose(v, value_of(setup, a.key), rtol=1e-12, atol=0.0)}
        texts = overrides(setup, changed, axes)
        candidate = {"values": row, "overrides": texts, "change": _change_cost(
            setup, row, axes), "parts": {a.key: (g.label(v) if g else a.text(v, 5))
                                         for a, g, v in zip(axes, grids, row,
                                                            strict=True)}}
        try:
            tuned = override_setup(setup, texts, option="cvtlab tune") if texts else setup
            metrics = full_metrics(tuned, tiers, distance=distance, grade=grade)
            candidate["setup"] = tuned
        except CvtError as exc:
            metrics = {"error": str(exc)}
        candidate["metrics"] = metrics
        candidate["bands"] = _bands(candidate.get("setup"), covariance, grade)
        misses = [abs(float(t.residual(metrics.get(t.metric.name, np.nan))))
                  for t in targets]
        misses = [m if np.isfinite(m) else np.inf for m in misses]
        candidate["misses"] = misses
        candidate["worst_miss"] = max(misses) if misses else 0.0
        candidate["targets_met"] = bool(all(t.met(metrics.get(t.metric.name, np.nan))
                                            for t in targets))
        candidates.append(candidate)
        bar.advance()
    return candidates


def _bands(tuned, covariance, grade) -> dict:
    """Bands of the quasi-static metrics from the calibration covariance (empty without)."""
    if tuned is None or covariance is None:
        return {}
    from cvtlab.tuning.bands import prediction_bands

    def evaluate(trial):
        found = full_metrics(trial, ("batch", "curve"), grade=grade)
        return {k: v for k, v in found.items() if k in METRICS}

    try:
        return prediction_bands(tuned, evaluate, covariance=covariance)
    except CvtError:
        return {}


def _later_blocks(later, candidates) -> list[str]:
    lines = []
    for target in later:
        values = [c["metrics"].get(target.metric.name, np.nan) for c in candidates]
        finite = [v for v in values if np.isfinite(v)]
        if finite and any(target.met(v) for v in finite):
            continue
        best = (min(finite, key=lambda v: abs(float(target.residual(v)))) if finite
                else np.nan)
        lines.append(f"{target.describe()} is not met by any verified tune (closest "
                     f"{target.metric.text(best)}); vary more knobs (--vary) or verify more "
                     "tunes (--verify)")
    return lines


def _result(setup, axes, targets, candidates, solution, blocked, grids) -> TuneResult:
    shown = list(dict.fromkeys([*SHOWN, *(t.metric.name for t in targets)]))
    columns = {"rank": np.array([c["rank"] for c in candidates], int)}
    for j, axis in enumerate(axes):
        columns[axis.column] = np.array([axis.display(c["values"][j]) for c in candidates],
                                        float)
    for name in shown:
        columns[name] = np.array([c["metrics"].get(name, np.nan) for c in candidates], float)
        columns[f"{name}_band"] = np.array([c["bands"][name].standard_error
                                            if name in c["bands"] else np.nan
                                            for c in candidates], float)
    columns["time_domain_held_shift_speed_rpm"] = np.array(
        [c["metrics"].get("time_domain_held_shift_speed_rpm", np.nan) for c in candidates])
    columns["targets_met"] = np.array([int(c["targets_met"]) for c in candidates])
    columns["worst_miss"] = np.array([c["worst_miss"] for c in candidates], float)
    columns["change"] = np.array([c["change"] for c in candidates], float)
    best = candidates[0] if candidates else None
    summary = {
        "setup": setup.name, "targets": [t.describe() for t in targets],
        "varied": [a.key for a in axes],
        "bounds": {a.key: [a.text(a.low, 5), a.text(a.high, 5)] for a in axes},
        "snapped_to": {a.key: (g.source if g else "continuous")
                       for a, g in zip(axes, grids, strict=True)},
        "continuous_tunes_meeting_targets": int(solution.met.sum()),
        "continuous_best": {a.key: a.text(v, 6)
                            for a, v in zip(axes, solution.values[0], strict=True)},
        "chosen_overrides": best["overrides"] if best else [],
        "chosen_parts": best["parts"] if best else {},
        "chosen_targets_met": bool(best["targets_met"]) if best else False,
        "chosen_metrics": ({k: v for k, v in best["metrics"].items()} if best else {}),
        "blocked": blocked, "model_evaluations": solution.evaluations,
    }
    meta = {"solver": "tune", "setup": setup.name, "axes": [a.key for a in axes],
            "shown_metrics": shown}
    return TuneResult(columns=columns, summary=summary, meta=meta)


def _provenance(best, setup, axes, command, count):
    """The chosen tune with each changed value's source saying where it came from."""
    import dataclasses

    tuned = best["setup"]
    annotations = dict(tuned.annotations)
    where = command or "cvtlab.tune"
    metrics = best["metrics"]
    predicted = ", ".join(f"{name} {METRICS[name].text(metrics[name])}"
                          for name in ("engagement_speed_rpm", "held_shift_speed_rpm")
                          if np.isfinite(metrics.get(name, np.nan)))
    for axis, value in zip(axes, best["values"], strict=True):
        before = value_of(setup, axis.key)
        if np.isclose(value, before, rtol=1e-12, atol=0.0):
            continue
        annotations[axis.key] = {"source": f"{where}: {axis.text(before, 6)} -> "
                                           f"{best['parts'][axis.key]}, rank 1 of {count} "
                                           f"(predicted {predicted})"}
    for text in best["overrides"]:
        key = text.split("=", 1)[0]
        if key not in {a.key for a in axes}:
            annotations[key] = {"source": f"{where}: scaled with primary.flyweight_mass "
                                          "(a weight of the same shape)"}
    return dataclasses.replace(tuned, annotations=annotations)
