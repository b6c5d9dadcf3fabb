"""Experiments: what a time-domain run is asked to do, as data (as ``pybamm.Experiment``).

An :class:`Experiment` is a list of :class:`Step` s run one after the other from rest
(engine at idle, vehicle still, the primary sheave open or on its low stop; the throttle
opens at time 0). A step lasts a time, or runs until a distance (the last step only); it
has a throttle (a constant, a table, or a speed held by a PI controller) and the load it
runs under (grade, an extra force, the snow), each absolute or as a change from the step
before. Quantities are SI floats or strings with units (``"30 s"``, ``"500 ft"``,
``"20 mph"``, grades also ``"10 %"``); each is checked by
:func:`cvtlab.conditions.condition`.

The named experiments are constructors: :meth:`Experiment.launch`, :meth:`~Experiment.drag`,
:meth:`~Experiment.hill`, :meth:`~Experiment.load_step`, :meth:`~Experiment.throttle`,
:meth:`~Experiment.cruise`; :func:`named_experiment` builds one from its name.

>>> exp = Experiment([Step(duration="10 s"), Step(duration="20 s", grade_change="20 %")])
>>> exp.duration, round(exp.steps[1].grade_change, 4)
(30.0, 0.1974)
>>> round(Experiment.drag("500 ft").steps[0].until_distance, 6)
152.4
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cvtlab.conditions import MAX_DURATION, condition, optional_condition
from cvtlab.errors import SetupError

#: Default PI gains of the speed-holding driver: throttle per m/s of error, per m of
#: integrated error.
CRUISE_GAINS = (0.25, 0.05)
DEFAULT_DRAG_DISTANCE = "500 ft"
DEFAULT_HILL_GRADE = "15 %"
DEFAULT_STEP_GRADE = "20 %"


def _throttle(value):
    """A constant throttle (0..1) or a table ((t from the step start, throttle), ...)."""
    if isinstance(value, int | float | str) and not isinstance(value, bool):
        return condition("throttle_point", value)
    try:
        table = tuple((condition("time_point", t), condition("throttle_point", u))
                      for t, u in value)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, SetupError):
            raise
        raise SetupError("expected a throttle (0..1) or a table of (time, throttle) pairs",
                         key="throttle", value=value) from None
    times = [t for t, _ in table]
    if not table or any(b <= a for a, b in zip(times, times[1:], strict=False)):
        raise SetupError("a throttle table needs (time, throttle) pairs with increasing times",
                         key="throttle", value=value)
    return table


@dataclass(frozen=True)
class Step:
    """One step of an :class:`Experiment`.

    Parameters
    ----------
    duration : float or str, optional
        How long the step lasts (s). A step that runs ``until_distance`` may leave it out:
        it then lasts as long as the vehicle needs at its top speed, within
        :data:`~cvtlab.conditions.MAX_DURATION`.
    until_distance : float or str, optional
        The step (the last one only) ends when the vehicle has covered this distance since
        time 0 (a drag race's line).
    throttle : float, str or sequence of (time, throttle)
        Constant (0..1, ``"80 %"``) or a piecewise-linear table with times from the step's
        start, held after its last point. Ignored with ``hold_speed``.
    hold_speed : float or str, optional
        A PI driver holds this vehicle speed (throttle 0..1, back-calculation anti-windup).
    grade, grade_change : float or str, optional
        The road grade (absolute), or its change from the step before (from the setup's
        ``vehicle.grade`` for the first step).
    extra_force, force_change : float or str, optional
        An extra resistance on the vehicle (N; negative: a push), absolute or a change.
    snow_condition : str, optional
        Snowmobiles: the snow from this step on (default: as before, the setup's first).
    cruise_gains : (float, float)
        The PI driver's gains (throttle per m/s of error, per m of its integral).
    label : str
    """

    duration: float | str | None = None
    until_distance: float | str | None = None
    throttle: object = 1.0
    hold_speed: float | str | None = None
    grade: float | str | None = None
    grade_change: float | str | None = None
    extra_force: float | str | None = None
    force_change: float | str | None = None
    snow_condition: str | None = None
    cruise_gains: tuple = CRUISE_GAINS
    label: str = ""

    def __post_init__(self):
        from cvtlab.parts.driveline import SNOW_RESISTANCE

        set_ = object.__setattr__
        set_(self, "duration", optional_condition("duration", self.duration))
        set_(self, "until_distance", optional_condition("distance", self.until_distance))
        if self.duration is None and self.until_distance is None:
            raise SetupError("a step needs a duration or an until_distance", key="step",
                             value=self.label or None)
        set_(self, "throttle", _throttle(self.throttle))
        set_(self, "hold_speed", optional_condition("speed", self.hold_speed))
        if self.grade is not None and self.grade_change is not None:
            raise SetupError("give grade or grade_change, not both", key="grade_change",
                             value=self.grade_change)
        if self.extra_force is not None and self.force_change is not None:
            raise SetupError("give extra_force or force_change, not both",
                             key="force_change", value=self.force_change)
        set_(self, "grade", optional_condition("grade", self.grade))
        set_(self, "grade_change", optional_condition("step_grade", self.grade_change))
        set_(self, "extra_force", optional_condition("extra_force", self.extra_force))
        set_(self, "force_change", optional_condition("step_force", self.force_change))
        if self.snow_condition is not None and self.snow_condition not in SNOW_RESISTANCE:
            raise SetupError(f"expected one of {', '.join(SNOW_RESISTANCE)}",
                             key="snow_condition", value=self.snow_condition)
        gains = tuple(float(g) for g in self.cruise_gains)
        if len(gains) != 2 or not all(math.isfinite(g) and g > 0 for g in gains):
            raise SetupError("expected two gains > 0 (kp, ki)", key="cruise_gains",
                             value=self.cruise_gains)
        set_(self, "cruise_gains", gains)


@dataclass(frozen=True)
class Experiment:
    """Steps run one after the other from rest (module docstring).

    Parameters
    ----------
    steps : sequence of Step
    extra_mass : float or str
        Payload on the vehicle for the whole run.
    extra_inertia : float or str
        Inertia added at the wheel axle (an inertia dyno's drum), kg m^2.
    initial_engine_speed : float or str, optional
        Default: the idle speed.
    name : str
    """

    steps: tuple = field(default_factory=tuple)
    extra_mass: float | str = 0.0
    extra_inertia: float | str = 0.0
    initial_engine_speed: float | str | None = None
    name: str = "experiment"

    def __post_init__(self):
        steps = tuple(self.steps)
        if not steps or not all(isinstance(s, Step) for s in steps):
            raise SetupError("an experiment needs one or more Step", key="steps",
                             value=self.steps)
        for step in steps[:-1]:
            if step.until_distance is not None:
                raise SetupError("only the last step may run until a distance",
                                 key="until_distance", value=step.until_distance)
        object.__setattr__(self, "steps", steps)
        object.__setattr__(self, "extra_mass", condition("extra_mass", self.extra_mass))
        object.__setattr__(self, "extra_inertia", condition("extra_inertia",
                                                            self.extra_inertia))
        object.__setattr__(self, "initial_engine_speed", optional_condition(
            "engine_speed", self.initial_engine_speed))
        if self.duration is not None and self.duration > MAX_DURATION:
            raise SetupError(f"the steps add up to {self.duration:g} s; the longest run is "
                             f"{MAX_DURATION:g} s", key="duration", value=self.duration)

    @property
    def duration(self) -> float | None:
        """Total length (s), None while a distance step has no duration of its own."""
        if any(step.duration is None for step in self.steps):
            return None
        return float(sum(step.duration for step in self.steps))

    @property
    def until_distance(self) -> float | None:
        return self.steps[-1].until_distance

    # ---- the named experiments --------------------------------------------------------
    @classmethod
    def launch(cls, duration="30 s", *, throttle=1.0, grade=None, **options) -> Experiment:
        """Full throttle from rest (time 0 = the throttle opens)."""
        return cls([Step(duration=duration, throttle=throttle, grade=grade, label="launch")],
                   name="launch", **options)

    @classmethod
    def drag(cls, distance=DEFAULT_DRAG_DISTANCE, duration=None, *, grade=None,
             **options) -> Experiment:
        """Launch over ``distance``; the run ends at the line (``elapsed_time_s``,
        ``trap_speed_mps``). Without ``duration`` it lasts as long as the distance needs at
        the vehicle's quasi-static top speed (at least 120 s)."""
        return cls([Step(duration=duration, until_distance=distance, grade=grade,
                         label="drag")], name="drag", **options)

    @classmethod
    def hill(cls, grade=DEFAULT_HILL_GRADE, duration="30 s", **options) -> Experiment:
        """Launch on a grade; the vehicle is held until the drive beats the grade."""
        return cls([Step(duration=duration, grade=grade, label="hill")], name="hill",
                   **options)

    @classmethod
    def load_step(cls, step_time="10 s", step_grade=None, step_force=None, step_snow=None,
                  duration=None, speed=None, *, grade=None, **options) -> Experiment:
        """Full throttle (or ``speed`` held), then at ``step_time`` an extra grade, force
        and/or a change of snow: the backshift. Default: +20 % grade, 20 s after the step."""
        if step_grade is None and step_force is None and step_snow is None:
            step_grade = DEFAULT_STEP_GRADE
        first = condition("step_time", step_time)
        total = first + 20.0 if duration is None else condition("duration", duration)
        if not total > first:
            raise SetupError("the step must fall inside the run (step_time < duration)",
                             key="step_time", value=step_time)
        return cls([Step(duration=first, hold_speed=speed, grade=grade, label="before"),
                    Step(duration=total - first, hold_speed=speed, grade_change=step_grade,
                         force_change=step_force, snow_condition=step_snow, label="after")],
                   name="load_step", **options)

    @classmethod
    def throttle(cls, throttle_table, duration=None, **options) -> Experiment:
        """Follow a throttle table ``[(time, throttle), ...]`` (linear between points,
        held after the last); default duration: the last time + 5 s."""
        table = _throttle(throttle_table)
        if not isinstance(table, tuple):
            raise SetupError("the throttle experiment needs a table [(time, throttle), ...]",
                             key="throttle_table", value=table)
        total = table[-1][0] + 5.0 if duration is None else duration
        return cls([Step(duration=total, throttle=table, label="throttle")], name="throttle",
                   **options)

    @classmethod
    def cruise(cls, speed, duration="30 s", **options) -> Experiment:
        """Hold ``speed`` from rest with the PI driver."""
        if speed is None:
            raise SetupError("the cruise experiment needs a speed", key="speed", value=None)
        return cls([Step(duration=duration, hold_speed=speed, label="cruise")],
                   name="cruise", **options)


NAMED = {"launch": Experiment.launch, "drag": Experiment.drag, "hill": Experiment.hill,
         "load_step": Experiment.load_step, "throttle": Experiment.throttle,
         "cruise": Experiment.cruise}


def named_experiment(name: str, **arguments) -> Experiment:
    """The named experiment ``name`` (``launch``, ``drag``, ``hill``, ``load_step`` or
    ``load-step``, ``throttle``, ``cruise``) with its arguments.

    Raises
    ------
    SetupError
        Unknown name (the message lists them) or an argument it does not take.
    """
    key = name.replace("-", "_")
    if key not in NAMED:
        raise SetupError(f"unknown experiment; known: {', '.join(NAMED)}", key="experiment",
                         value=name)
    try:
        return NAMED[key](**arguments)
    except TypeError as exc:
        raise SetupError(f"the {key} experiment: {exc}", key="experiment",
                         value=sorted(arguments)) from None
