"""Solvers: fixed-ratio rigid body (the thesis's Adams models) and more."""

from cvtlab.solvers.fixed_ratio import (
    FixedRatioModel,
    FixedRatioResult,
    equilibrium_damping,
    simulate_fixed_ratio,
)

__all__ = ["FixedRatioModel", "FixedRatioResult", "equilibrium_damping", "simulate_fixed_ratio"]
