"""The jobs of the facade: one call per job, from a setup (or an already built model) to a
result, each through one solver.

Each function builds the :class:`~cvtlab.model.Model` of a :class:`~cvtlab.setup.Setup`
once (:func:`cvtlab.model.build_model`, cached per setup and options) and hands it to one
solver; quantities may be SI floats or strings with units (``"500 ft"``, ``"10 %"``).
:mod:`cvtlab.api` exports these with the tuning commands built on them; the tuning modules
call these, so the layers run one way (jobs, then tuning, then the facade).

>>> import cvtlab
>>> setup = cvtlab.example("baja-gx9-ch440")
>>> run = simulate(setup, "drag", distance="100 ft")
>>> run.success and 3.0 < run.summary["elapsed_time_s"] < 6.0
True
"""


from __future__ import annotations

from cvtlab.conditions import optional_condition
from cvtlab.errors import SetupError
from cvtlab.model import Conditions, ModelOptions, build_model


def model_of(setup_or_model, model_options: ModelOptions | None = None):
    """A :class:`~cvtlab.model.Model`: built from a Setup, or the Model itself."""
    from cvtlab.model import Model

    if isinstance(setup_or_model, Model):
        if model_options is not None and model_options != setup_or_model.options:
            return build_model(setup_or_model.setup, model_options)
        return setup_or_model
    if not hasattr(setup_or_model, "primary"):
        raise SetupError("expected a Setup (cvtlab.load_setup, cvtlab.example) or a Model",
                         key="setup", value=type(setup_or_model).__name__)
    return build_model(setup_or_model, model_options)


def _conditions(grade=None, extra_mass=0.0, snow_condition=None, extra_force=0.0):
    return Conditions(grade=grade, extra_mass=extra_mass, extra_force=extra_force,
                      snow_condition=snow_condition)


def simulate(setup, experiment="launch", *, model_options: ModelOptions | None = None,
             solver_options=None, **arguments):
    """Run an experiment on a setup in the time domain.

    Parameters
    ----------
    setup : Setup or Model
    experiment : str or Experiment
        A named experiment (``launch``, ``drag``, ``hill``, ``load_step``, ``throttle``,
        ``cruise``) built with ``arguments`` (e.g. ``distance="500 ft"``), or an
        :class:`~cvtlab.experiments.Experiment`.
    model_options : ModelOptions, optional
        The physics (shift model, sheave damping and mass, ...).
    solver_options : SolverOptions, optional
        Tolerances, method, output grid.

    Returns
    -------
    SimulationResult
    """
    from cvtlab.experiments import Experiment, named_experiment
    from cvtlab.solvers.simulate import simulate as run

    if isinstance(experiment, str):
        experiment = named_experiment(experiment, **arguments)
    elif arguments:
        raise SetupError("arguments go with a named experiment; an Experiment carries its "
                         "own", key="experiment", value=sorted(arguments))
    if not isinstance(experiment, Experiment):
        raise SetupError("expected an experiment name or an Experiment", key="experiment",
                         value=type(experiment).__name__)
    return run(model_of(setup, model_options), experiment, solver_options)


def shift_curve(setup, *, throttle=1.0, grade=None, extra_mass=0.0, snow_condition=None,
                mode: str = "accelerate", direction: str = "up", points: int = 200,
                model_options: ModelOptions | None = None):
    """The quasi-static shift curve (engine rpm vs vehicle speed from the hardware).

    Parameters
    ----------
    setup : Setup or Model
    throttle : float or str
        0 < throttle <= 1 (``"80 %"``).
    grade, extra_mass, snow_condition : optional
        The load (default: the setup's grade and snow, no payload).
    mode : {"accelerate", "steady"}
        Full-throttle acceleration (belt carries the engine torque) or steady speed (belt
        carries the road load): see :mod:`cvtlab.solvers.shift_curve`.
    direction : {"up", "down"}
        Upshift or backshift (helix friction hysteresis).

    Returns
    -------
    ShiftCurve
    """
    from cvtlab.conditions import condition
    from cvtlab.solvers.shift_curve import shift_curve as solve

    return solve(model_of(setup, model_options),
                 _conditions(grade, extra_mass, snow_condition),
                 throttle=condition("throttle", throttle), mode=mode, direction=direction,
                 points=points)


def shift_metrics(setup, *, grade=None, extra_mass=0.0, snow_condition=None,
                  model_options: ModelOptions | None = None, **tunes):
    """Shift metrics of many tunes at once (the quasi-static batch,
    :func:`cvtlab.solvers.shift_batch.shift_metrics_batch`; tune arrays in SI)."""
    from cvtlab.solvers.shift_batch import shift_metrics as solve

    return solve(model_of(setup, model_options),
                 _conditions(grade, extra_mass, snow_condition), **tunes)


def force_map(setup, engine_speeds=None, *, throttle=1.0,
              model_options: ModelOptions | None = None):
    """The clutch force map at several engine speeds (rad/s; default five from just above
    engagement to the governed speed)."""
    from cvtlab.conditions import condition
    from cvtlab.solvers.force_map import force_map as solve

    return solve(model_of(setup, model_options), engine_speeds,
                 throttle=condition("throttle", throttle))


def fixed_ratio(setup, ratio="low", *, torque=None, duration=None, driven_damping=0.0,
                equilibrium_speed=None, include_vehicle: bool = True, samples: int = 401):
    """The thesis's fixed-ratio model (section 3.2): RPM vs time at one ratio.

    Examples
    --------
    >>> import cvtlab
    >>> run = cvtlab.fixed_ratio(cvtlab.example("thesis-arctic-cat-2004"), "low",
    ...                          torque="100 lbf*ft", equilibrium_speed="153 rpm",
    ...                          include_vehicle=False)
    >>> round(run.summary["equilibrium_driven_speed_rpm"], 2)
    38.25
    """
    from cvtlab.conditions import condition
    from cvtlab.solvers.fixed_ratio import run_fixed_ratio

    return run_fixed_ratio(
        model_of(setup), ratio, torque=optional_condition("torque", torque),
        duration=optional_condition("duration", duration),
        driven_damping=condition("driven_damping", driven_damping),
        equilibrium_speed=optional_condition("engine_speed", equilibrium_speed),
        include_vehicle=include_vehicle, samples=samples)


def gearbox_comparison(setup, ratios=None, *, shift_speed=None, shift_time=0.3, duration=30.0):
    """The setup's engine and vehicle with an N-speed gearbox instead of the CVT (thesis
    section 2.1.2): returns (GearboxRun, ShiftCurve, comparison dict)."""
    from cvtlab.conditions import condition
    from cvtlab.solvers.gearbox import gearbox_comparison as solve

    return solve(model_of(setup), ratios,
                 shift_speed=optional_condition("shift_speed", shift_speed),
                 shift_time=condition("shift_time", shift_time),
                 duration=condition("duration", duration))


__all__ = ["build_model", "fixed_ratio", "force_map", "gearbox_comparison", "model_of",
           "shift_curve", "shift_metrics", "simulate"]
