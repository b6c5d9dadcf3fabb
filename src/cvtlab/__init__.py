"""cvtlab: model, simulate and tune rubber V-belt CVTs.

The pipeline: a setup file (TOML, a unit on every number) -> :func:`load_setup`
-> a validated :class:`Setup` of parts in SI floats -> a solver -> a result
object with named arrays, ``summary``, ``to_dataframe()`` and ``plot()``.

>>> import cvtlab
>>> setup = cvtlab.example("thesis-arctic-cat-2004")
>>> round(setup.ratio_range.low_ratio, 2)
4.0
"""

from cvtlab.errors import CvtError, GeometryError, OutputError, SetupError, SolverError, UnitError
from cvtlab.examples import example, list_examples
from cvtlab.io.setup_file import load_setup
from cvtlab.io.toml_writer import save_setup, setup_to_toml
from cvtlab.setup import Setup
from cvtlab.units import Q_, ureg

__version__ = "0.1.0"

__all__ = [
    "CvtError", "GeometryError", "OutputError", "Q_", "Setup", "SetupError", "SolverError",
    "UnitError", "__version__", "example", "list_examples", "load_setup", "save_setup",
    "setup_to_toml", "ureg",
]
