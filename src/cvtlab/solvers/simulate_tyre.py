"""The traction-limited tyre in the time-domain model: scalar laws per load case.

The scalar twin of :class:`cvtlab.physics.tyre.TyreModel` (same equations, plain floats,
one load case each), for :class:`cvtlab.solvers.simulate_model.SimulationModel`'s
right-hand side. The tyre modes there (see that module's docstring):

*grip* (``Mode.tyre = 0``): the rigid tyre, ``v = omega_s r_w / G``; the tyre passes
``F_need = m a_v + F_road`` and the event ``tyre_spin`` ends the grip when
``mu_peak N(a_v) - |F_need|`` falls through zero.

*spin* (``Mode.tyre = sigma = +-1``, the sign of the tread's slip ``u - v``): the vehicle
speed ``v`` is a state, ``m v' = F_t - F_road`` with ``F_t = sigma mu_slip N`` (closed form
with the load transfer); the secondary carries the rotating inertia alone against the
traction torque. The event ``tyre_grip`` fires when the slip speed crosses zero; the tyre
then grips again if the force gripping needs is within the peak (a Karnopp stick test, as
the belt's).
"""

from __future__ import annotations

import math

from cvtlab.constants import GRAVITY


class ScalarTyre:
    """Traction law of ``tyre`` (:class:`~cvtlab.physics.tyre.TyreModel`) for a vehicle of
    ``mass`` (kg) under each load case's grade (``grades``, rad)."""

    def __init__(self, tyre, mass, grades):
        self.peak = tyre.peak_friction
        self.slide = tyre.slip_friction
        self.transfer = k = tyre.transfer
        self.mass = mass
        weight = mass * GRAVITY
        # per case: (static driven load + k W sin(grade), W cos(grade))
        self._cases = []
        for grade in grades:
            upright = weight * math.cos(grade)
            self._cases.append((tyre.driven_share * upright + k * weight * math.sin(grade),
                                upright))
        self._denominator = {1: 1.0 - self.slide * k, -1: 1.0 + self.slide * k}

    def export(self) -> dict:
        """The law's numbers (for the compiled path): the frictions, the load transfer, the
        mass, the sliding denominators per sign and per case (static driven load, upright
        weight)."""
        return {"peak": self.peak, "slide": self.slide, "transfer": self.transfer,
                "mass": self.mass, "den_up": self._denominator[1],
                "den_down": self._denominator[-1], "cases": [list(c) for c in self._cases]}

    def normal_load(self, case, acceleration):
        """Normal load (N) on the driven wheels at vehicle ``acceleration`` (m/s^2)."""
        base, upright = self._cases[case]
        load = base + self.transfer * self.mass * acceleration
        return 0.0 if load < 0.0 else (upright if load > upright else load)

    def sliding(self, sign, case, road_load):
        """``(F_t, N)``: the spinning tyres' traction (N, sign ``sign``) and normal load (N)
        with ``road_load`` (N) on the vehicle."""
        base, upright = self._cases[case]
        denominator = self._denominator[sign]
        load = (base - self.transfer * road_load) / denominator if denominator > 0.0 \
            else upright
        load = 0.0 if load < 0.0 else (upright if load > upright else load)
        return sign * self.slide * load, load
