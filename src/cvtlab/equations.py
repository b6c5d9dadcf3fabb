"""The thesis's CVT equations, unit-aware.

Each function takes pint Quantities (of :data:`cvtlab.units.ureg`) or strings such
as ``"100 lbf*ft"`` or ``"5500 rpm"`` (scalars) and returns a Quantity in SI (N,
N*m, W, kg*m^2; efficiency dimensionless); callers convert with ``.to()``. A bare
number for a dimensional argument raises :class:`~cvtlab.errors.UnitError`
naming the argument.

Numbers are the thesis's (docs/thesis.md): its section 3.3 lists
eqs 10-16, some printed earlier (sections 2.1.1, 2.2.3) as eqs 1-4; section
4.2.1 works a sample of each. Errors in the print are in each function's Notes.

=========  ========  ==============================  ============================
Thesis eq  Earlier   Printed form                    Function
=========  ========  ==============================  ============================
10         1         HP = T * V                      :func:`power`
11         --        T = P * r                       :func:`torque`
12         --        I = k * m * R^2                 :func:`moment_of_inertia`
13         2         SF = T*SR*12 / (2 r tan a)      :func:`secondary_side_force`
14         3         Fbp = Ffw - Fps                 :func:`belt_pressure_force`
15         --        Fpt = Rs * (lf - li)            :func:`spring_pretension`
16         --        eta = driven HP / driver HP     :func:`efficiency`
--         4         Fc = M * R * V^2 (wrong)        :func:`centrifugal_force`
=========  ========  ==============================  ============================
"""

from __future__ import annotations

import math

import pint

from cvtlab.errors import SetupError, UnitError
from cvtlab.units import parse_quantity, ureg

__all__ = ["belt_pressure_force", "centrifugal_force", "efficiency", "moment_of_inertia",
           "power", "secondary_side_force", "spring_pretension", "torque"]


def _arg(value: object, dimension: str, name: str) -> pint.Quantity:
    """Parse argument ``name``; a UnitError names the argument."""
    try:
        quantity = parse_quantity(value, dimension)
    except UnitError as exc:
        raise UnitError(exc.detail, key=name, value=value) from None
    if dimension == "angular_speed" and not any(
        unit.startswith("revolutions_per") or ureg.Unit(unit).dimensionless
        for unit, _ in quantity.unit_items()
    ):
        # pint reads 1 Hz (or 1/s) as 1 rad/s, not 1 rev/s: refuse to guess.
        raise UnitError("an angular speed needs an angle in its unit, e.g. 'rpm' or 'rad/s' "
                        "(pint takes Hz and 1/s as rad/s)", key=name, value=value)
    return quantity


def centrifugal_force(mass: object, radius: object, angular_speed: object) -> pint.Quantity:
    """Centrifugal force on a flyweight, thesis eq 4 (section 2.2.3) in its correct form.

    Parameters
    ----------
    mass, radius : str or pint.Quantity
        Flyweight mass and distance of its centre of mass from the spin axis.
    angular_speed : str or pint.Quantity
        Spin speed of the clutch, e.g. ``"5000 rpm"``.

    Returns
    -------
    pint.Quantity
        ``m * r * omega**2`` in N.

    Notes
    -----
    The thesis prints ``Fc = M * R * V^2`` with V "the velocity": mass*length^3/
    time^2, not a force. Correct: ``m r omega^2`` = ``m v^2 / r``, ``v = omega r``.

    Examples
    --------
    Thesis flyweight (0.12 lb, section 3.2.3) at 2 in and 5000 rpm:

    >>> round(centrifugal_force("0.12 lb", "2 in", "5000 rpm").to("lbf").magnitude, 1)
    170.4
    """
    m = _arg(mass, "mass", "mass")
    r = _arg(radius, "length", "radius")
    omega = _arg(angular_speed, "angular_speed", "angular_speed")
    return (m * r * omega**2).to("N")


def power(torque: object, speed: object) -> pint.Quantity:
    """Power from torque and shaft speed, thesis eq 10 (= eq 1, section 2.1.1).

    Parameters
    ----------
    torque, speed : str or pint.Quantity
        Shaft torque (``"1 lbf*ft"``); angular speed of the pulley (``"5500 rpm"``).

    Returns
    -------
    pint.Quantity
        ``P = T * omega`` in W.

    Notes
    -----
    The thesis's sample (section 4.2.1) computes 1 lb*ft * 1 rpm / 33,000 =
    1/33,000 hp. That drops 2*pi: 1 rpm is 2*pi rad/min, so 1 lb*ft at 1 rpm is
    2*pi lb*ft/min = 1/5252 hp = 1.904e-4 hp. Pint's ``rpm`` carries the 2*pi.

    Examples
    --------
    >>> f"{power('1 lbf*ft', '1 rpm').to('hp').magnitude:.4g}"
    '0.0001904'
    """
    t = _arg(torque, "torque", "torque")
    omega = _arg(speed, "angular_speed", "speed")
    return (t * omega).to("W")


def torque(force: object, lever_arm: object) -> pint.Quantity:
    """Torque of a force about an axis, thesis eq 11 (section 3.3).

    Parameters
    ----------
    force, lever_arm : str or pint.Quantity
        Load P and moment arm r; P perpendicular to r (as the thesis assumes).

    Returns
    -------
    pint.Quantity
        ``T = P * r`` in N*m.

    Examples
    --------
    Section 4.2.1 sample, 1 lb at 1 ft:

    >>> round(torque("1 lbf", "1 ft").to("lbf*ft").magnitude, 12)
    1.0
    """
    p = _arg(force, "force", "force")
    r = _arg(lever_arm, "length", "lever_arm")
    return (p * r).to("N*m")


def moment_of_inertia(shape_factor: object, mass: object, radius: object) -> pint.Quantity:
    """Mass moment of inertia, thesis eq 12 (section 3.3).

    Parameters
    ----------
    shape_factor : float, str or pint.Quantity
        Dimensionless inertial constant k (0.5 for a solid cylinder about its axis).
    mass, radius : str or pint.Quantity
        Mass m and distance R from the axis.

    Returns
    -------
    pint.Quantity
        ``I = k * m * R**2`` in kg*m^2.

    Examples
    --------
    Section 4.2.1 sample, solid cylinder of 1 lb and 1 in:

    >>> round(moment_of_inertia(0.5, "1 lb", "1 in").to("lb*in**2").magnitude, 12)
    0.5
    """
    k = _arg(shape_factor, "dimensionless", "shape_factor")
    m = _arg(mass, "mass", "mass")
    r = _arg(radius, "length", "radius")
    return (k * m * r**2).to("kg*m**2")


def secondary_side_force(torque: object, shift_ratio: object, ramp_radius: object,
                         ramp_angle: object) -> pint.Quantity:
    """Side force the secondary's torque ramp puts on the belt, thesis eq 13 (= eq 2).

    Parameters
    ----------
    torque : str or pint.Quantity
        T; the thesis says only "the torque in ft-lb". It is the torque into the
        primary (engine torque): ``T * SR`` is then the secondary's torque.
    shift_ratio : float, str or pint.Quantity
        SR, the dimensionless shift ratio, driven:driver (section 2.1.1: 4:1 in
        low, the secondary sees 4x the primary's torque; < 1 in overdrive).
    ramp_radius, ramp_angle : str or pint.Quantity
        r, the radius the ramp (helix) works at; alpha, its angle (``"33 deg"``).

    Returns
    -------
    pint.Quantity
        ``SF = T * SR / (2 r tan(alpha))`` in N.

    Raises
    ------
    ValueError
        ``ramp_radius <= 0`` or ``ramp_angle`` outside (0, 90) deg.

    Notes
    -----
    Printed ``SF = T*SR*12 / (2 r tan(alpha))``: the 12 turns lb*ft into lb*in
    for r in inches and drops out with units. The 4.2.1 sample prints r = "1 ft"
    but means 1 in (1 ft gives 0.5 lb, not 6 lb). The text after eq 2 says smaller
    ramp angles give less side force; the equation says more. The factor 2 is
    not derived in the thesis.

    Examples
    --------
    Section 4.2.1 sample, T = 1 lb*ft, SR = 1, r = 1 in, alpha = 45 deg:

    >>> round(secondary_side_force("1 lbf*ft", 1, "1 in", "45 deg").to("lbf").magnitude, 9)
    6.0
    """
    t = _arg(torque, "torque", "torque")
    sr = _arg(shift_ratio, "dimensionless", "shift_ratio")
    r = _arg(ramp_radius, "length", "ramp_radius")
    alpha = _arg(ramp_angle, "angle", "ramp_angle").to("rad").magnitude
    if r.magnitude <= 0:
        raise SetupError("expected a radius > 0", key="ramp_radius", value=str(r))
    if not 0.0 < alpha < math.pi / 2:
        raise SetupError("expected an angle between 0 and 90 deg", key="ramp_angle",
                         value=str(ramp_angle))
    return (t * sr / (2 * r * math.tan(alpha))).to("N")


def belt_pressure_force(flyweight_force: object, spring_force: object) -> pint.Quantity:
    """Net primary belt pressure force, thesis eq 14 (= eq 3, section 2.2.3).

    Parameters
    ----------
    flyweight_force, spring_force : str or pint.Quantity
        Ffw, the flyweights' axial force on the movable sheave; Fps, the spring's.

    Returns
    -------
    pint.Quantity
        ``Fbp = Ffw - Fps`` in N (negative: the spring wins, no clamping).

    Examples
    --------
    >>> belt_pressure_force("1 lbf", "1 lbf").to("lbf").magnitude
    0.0
    """
    ffw = _arg(flyweight_force, "force", "flyweight_force")
    fps = _arg(spring_force, "force", "spring_force")
    return (ffw - fps).to("N")


def spring_pretension(rate: object, free_length: object,
                      installed_length: object) -> pint.Quantity:
    """Pretension of the primary pressure spring, thesis eq 15 (section 3.3).

    Parameters
    ----------
    rate : str or pint.Quantity
        Rs, the spring rate ("rate of travel"), e.g. ``"60 lbf/in"``.
    free_length, installed_length : str or pint.Quantity
        lf, the unloaded length, and li, the length installed in the clutch.

    Returns
    -------
    pint.Quantity
        ``Fpt = Rs * (lf - li)`` in N.

    Examples
    --------
    >>> round(spring_pretension("60 lbf/in", "3 in", "1.875 in").to("lbf").magnitude, 9)
    67.5
    """
    rs = _arg(rate, "stiffness", "rate")
    lf = _arg(free_length, "length", "free_length")
    li = _arg(installed_length, "length", "installed_length")
    return (rs * (lf - li)).to("N")


def efficiency(driven_power: object, driver_power: object) -> pint.Quantity:
    """Drive efficiency of the CVT, thesis eq 16 (section 3.3).

    Parameters
    ----------
    driven_power, driver_power : str or pint.Quantity
        Power at the driven (secondary) and at the driver (primary) clutch.

    Returns
    -------
    pint.Quantity
        ``eta = driven / driver``, dimensionless.

    Raises
    ------
    ValueError
        ``driver_power`` is zero.

    Examples
    --------
    >>> efficiency("60 hp", "120 hp").magnitude
    0.5
    """
    out = _arg(driven_power, "power", "driven_power")
    into = _arg(driver_power, "power", "driver_power")
    if into.magnitude == 0:
        raise SetupError("driver power is zero: efficiency is undefined",
                         key="driver_power")
    return (out / into).to("dimensionless")
