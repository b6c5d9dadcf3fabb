"""Traction of the driven tyres: a friction limit on the driven axle's normal load.

The rigid tyre of the time-domain model rolls without slip (``v = omega_w r_w``). A
traction-limited tyre (``vehicle.tire_friction``) grips as long as the force it must pass,
``F_need = m a + F_road``, stays within ``mu_peak N``; beyond it the driven wheels spin and
pass the sliding force ``F_t = sign(u - v) mu_slip N`` (``u = omega_w r_w`` the tread
speed, ``v`` the vehicle's): Coulomb friction with a static peak above the sliding value, the
two-coefficient idealisation of a tyre's longitudinal force-slip curve (H. B. Pacejka, *Tire
and Vehicle Dynamics*, 3rd ed., 2012, ch. 1: the force peaks at a few % to ~20 % slip on
loose ground and falls toward the sliding value at full spin; J. Y. Wong, *Theory of Ground
Vehicles*, 4th ed., 2008, ch. 2 and 1.4: the same on soil and snow).

Normal load on the driven axle (the rear axle; all wheels with ``driven_load_share = 1``),
moments about the front contact patch of a rigid body with the centre of mass at height
``h``, wheelbase ``L`` (T. D. Gillespie, *Fundamentals of Vehicle Dynamics*, 1992, eq. 2-4,
aerodynamic drag taken through the centre of mass)::

    N = psi W cos(theta) + (h / L) (m a + W sin(theta)),   clipped to [0, W cos(theta)]

``psi`` the static share, ``theta`` the grade, ``a`` the vehicle's acceleration. At the
upper clip the front wheels carry nothing (a wheelie). With the tyre spinning,
``m a = F_t - F_road`` closes the loop and the sliding force has the closed form
(:meth:`TyreModel.sliding_force`)::

    F_t = sigma mu_slip (psi W cos(theta) + (h / L) (W sin(theta) - F_road))
          / (1 - sigma mu_slip h / L)

Arrays or floats in, SI everywhere. The time-domain fast path has a scalar twin
(:mod:`cvtlab.solvers.simulate_tyre`), held to these functions by the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cvtlab.constants import GRAVITY


@dataclass(frozen=True)
class TyreModel:
    """The traction law of the driven tyres (SI floats).

    Parameters
    ----------
    peak_friction : float
        ``mu_peak``: the largest traction force per unit normal load while gripping.
    slip_friction : float
        ``mu_slip <= mu_peak``: the traction per unit normal load while spinning.
    driven_share : float
        ``psi``: the static share of the weight on the driven wheels.
    transfer : float
        ``h / L``: load transfer per unit of (inertial + grade) force; 0 with all-wheel
        drive (``psi = 1``) or no centre-of-mass height.
    """

    peak_friction: float
    slip_friction: float
    driven_share: float
    transfer: float

    @classmethod
    def of(cls, vehicle) -> TyreModel | None:
        """The law of a :class:`~cvtlab.parts.driveline.Vehicle` part (None: rigid tyre)."""
        if vehicle.tire_friction is None:
            return None
        slip = vehicle.tire_slip_friction
        share = float(vehicle.driven_load_share)
        transfer = (vehicle.cg_height / vehicle.wheelbase
                    if vehicle.wheelbase is not None and share < 1.0 else 0.0)
        return cls(peak_friction=float(vehicle.tire_friction),
                   slip_friction=float(vehicle.tire_friction if slip is None else slip),
                   driven_share=share, transfer=float(transfer))

    def normal_load(self, mass, grade, acceleration):
        """Normal load (N) on the driven wheels of a vehicle of ``mass`` (kg) on ``grade``
        (rad) accelerating at ``acceleration`` (m/s^2)."""
        weight = mass * GRAVITY
        upright = weight * math.cos(grade)
        load = self.driven_share * upright + self.transfer * (
            mass * np.asarray(acceleration, float) + weight * math.sin(grade))
        return np.clip(load, 0.0, upright)

    def sliding_force(self, sign, mass, grade, road_load):
        """Traction force (N) of the spinning tyres, in the direction ``sign`` of the tread's
        slip (+1: the wheels turn faster than the vehicle moves), with ``road_load`` (N, grade
        included) on the vehicle: the closed form of the module docstring, with the normal
        load clipped as :meth:`normal_load` does."""
        weight = mass * GRAVITY
        upright = weight * math.cos(grade)
        mu = sign * self.slip_friction
        k = self.transfer
        free = self.driven_share * upright + k * (weight * math.sin(grade)
                                                  - np.asarray(road_load, float))
        denominator = 1.0 - mu * k
        load = np.where(denominator > 0.0, free / np.where(denominator > 0.0, denominator, 1.0),
                        upright)
        return mu * np.clip(load, 0.0, upright)

    def peak_force(self, mass, grade, acceleration):
        """Largest traction force (N) the tyres can pass while gripping at
        ``acceleration``."""
        return self.peak_friction * self.normal_load(mass, grade, acceleration)
