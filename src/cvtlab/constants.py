"""Conversion factors for SI floats, defined once for the whole package.

The SI value of one unit: ``speed_rpm = omega / RPM``, ``force_n = value_lbf * LBF``. Kept
apart from :mod:`cvtlab.units` so that code on SI floats does not import pint. Each value
is the exact definition (NIST SP 811), and ``tests/test_equations.py`` holds every one to
pint's own.
"""

import math

RPM = math.pi / 30.0  #: rad/s per rpm
MPH = 0.44704  #: m/s per mile per hour
KMH = 1.0 / 3.6  #: m/s per km/h
INCH = 0.0254  #: m per inch
FOOT = 0.3048  #: m per foot
POUND = 0.45359237  #: kg per pound (mass)
LBF = 4.4482216152605  #: N per pound-force
LBF_FT = LBF * FOOT  #: N*m per pound-force foot
DEG = math.pi / 180.0  #: rad per degree
HP = 745.69987158227022  #: W per mechanical horsepower
GRAVITY = 9.80665  #: m/s^2, standard gravity

