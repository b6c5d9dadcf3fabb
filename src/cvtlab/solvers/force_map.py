"""Clutch force map: primary clamp available vs the clamp the belt needs, across travel.

At each engine speed the flyweights minus the pressure spring give the primary's clamp
(:meth:`CvtModel.primary_available`); the belt, tensioned by the helix at the torque the
engine makes at that speed, needs :meth:`CvtModel.primary_required`. Where the two cross
the sheaves balance: the quasi-static shift point for that engine speed.
"""

from __future__ import annotations

import numpy as np

from cvtlab.constants import RPM
from cvtlab.physics.cvt import CvtModel
from cvtlab.results import Result


def clutch_force_map(model: CvtModel, engine_torque, engine_speeds, *, throttle: float = 1.0,
                     direction: float = 1.0, points: int = 121) -> Result:
    """Available and required primary clamp (N) over travel at several engine speeds.

    Parameters
    ----------
    model : CvtModel
    engine_torque : callable
        ``f(omega, throttle)`` in N m.
    engine_speeds : sequence of float
        rad/s.
    """
    travel = np.linspace(model.low_travel, model.high_travel, points)
    columns = {"primary_travel_mm": travel * 1e3, "cvt_ratio": model.ratio_at(travel)}
    balance = {}
    for omega in engine_speeds:
        torque = np.full(points, float(engine_torque(omega, throttle)))
        available = model.primary_available(omega, travel)
        required = model.primary_required(torque, omega, travel, direction)
        rpm = omega / RPM
        columns[f"available_{rpm:.0f}rpm_n"] = available
        columns[f"required_{rpm:.0f}rpm_n"] = required
        gap = available - required
        crossing = np.flatnonzero(np.diff(np.sign(gap)) < 0)
        balance[f"balance_travel_{rpm:.0f}rpm_mm"] = (
            float(np.interp(0.0, [gap[crossing[0] + 1], gap[crossing[0]]],
                            [travel[crossing[0] + 1], travel[crossing[0]]]) * 1e3)
            if crossing.size else None)
    return Result(columns, summary=balance,
                  meta={"engine_speeds_rpm": [w / RPM for w in engine_speeds]})


def force_map(built, engine_speeds=None, *, throttle: float = 1.0) -> Result:
    """The clutch force map of a :class:`~cvtlab.model.Model` at several engine speeds
    (rad/s; default five from just above engagement to the governed speed)."""
    model = built.cvt
    if engine_speeds is None:
        low = float(model.flyweight_speed_for_clamp(0.0, model.low_travel))
        engine_speeds = np.linspace(max(low, built.engine.idle_speed) * 1.1,
                                    built.engine.governed_speed, 5)
    result = clutch_force_map(model, built.engine.torque, engine_speeds, throttle=throttle)
    result.meta.update(setup=built.name)
    return result
