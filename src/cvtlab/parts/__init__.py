"""Parts of a CVT-driven vehicle: pure data plus the force/torque laws of each part.

No solver code lives here. Each part is a frozen dataclass of SI floats whose
field metadata (see :mod:`cvtlab.parts.spec`) defines the setup-file schema.
"""

from cvtlab.parts.belt import Belt, Layout
from cvtlab.parts.driveline import Driveline, Vehicle
from cvtlab.parts.engine import Engine, TorqueCurve
from cvtlab.parts.primary import Primary
from cvtlab.parts.secondary import Secondary

SECTIONS = {
    "engine": Engine,
    "primary": Primary,
    "secondary": Secondary,
    "belt": Belt,
    "layout": Layout,
    "driveline": Driveline,
    "vehicle": Vehicle,
}

__all__ = ["Belt", "Driveline", "Engine", "Layout", "Primary", "SECTIONS", "Secondary",
           "TorqueCurve", "Vehicle"]
