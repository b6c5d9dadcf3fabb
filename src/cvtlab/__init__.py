"""cvtlab: model, simulate and tune rubber V-belt CVTs.

The pipeline: a setup file (TOML, a unit on every number) -> :func:`load_setup`
-> a validated :class:`Setup` of parts in SI floats -> a solver -> a result
object with named arrays, ``summary``, ``to_dataframe()`` and ``plot()``.

>>> import cvtlab
>>> setup = cvtlab.example("thesis-arctic-cat-2004")
>>> round(setup.ratio_range.low_ratio, 2)
4.0

The names below are imported on first use, so ``import cvtlab`` (and the
CLI's start-up) stays fast.
"""

from importlib import import_module

__version__ = import_module("importlib.metadata").version(__name__)

_LAZY = {
    "CvtError": "cvtlab.errors", "GeometryError": "cvtlab.errors",
    "OutputError": "cvtlab.errors", "SetupError": "cvtlab.errors",
    "SolverError": "cvtlab.errors", "UnitError": "cvtlab.errors",
    "CvtWarning": "cvtlab.errors",
    "example": "cvtlab.examples", "list_examples": "cvtlab.examples",
    "example_logs": "cvtlab.examples",
    "load_setup": "cvtlab.io.setup_file", "save_setup": "cvtlab.io.toml_writer",
    "setup_to_toml": "cvtlab.io.toml_writer", "override_setup": "cvtlab.io.overrides",
    "Setup": "cvtlab.setup",
    "build_model": "cvtlab.model", "Model": "cvtlab.model",
    "ModelOptions": "cvtlab.model", "Conditions": "cvtlab.model",
    "Experiment": "cvtlab.experiments", "Step": "cvtlab.experiments",
    "SolverOptions": "cvtlab.solvers.simulate",
    "simulate": "cvtlab.api", "shift_curve": "cvtlab.api", "shift_metrics": "cvtlab.api",
    "prediction_bands": "cvtlab.api",
    "force_map": "cvtlab.api", "fixed_ratio": "cvtlab.api",
    "gearbox_comparison": "cvtlab.api", "tune": "cvtlab.api", "sweep": "cvtlab.api",
    "sensitivity": "cvtlab.api", "advise": "cvtlab.api", "procedure": "cvtlab.api",
    "checks": "cvtlab.setup_checks",
    "run_metrics": "cvtlab.metrics", "read_log": "cvtlab.io.logs",
    "Q_": "cvtlab.units", "ureg": "cvtlab.units",
}

__all__ = sorted([*_LAZY, "__version__"])


def __getattr__(name):
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'cvtlab' has no attribute {name!r}")


def __dir__():
    return __all__
