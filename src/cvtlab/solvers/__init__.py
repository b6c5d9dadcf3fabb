"""Solvers: fixed-ratio rigid body (the thesis's Adams models) and more."""

from cvtlab.solvers.fixed_ratio import (
    FixedRatioModel,
    FixedRatioResult,
    equilibrium_damping,
    settled_duration,
    simulate_fixed_ratio,
)

__all__ = ["FixedRatioModel", "FixedRatioResult", "equilibrium_damping", "settled_duration",
           "simulate_fixed_ratio"]
