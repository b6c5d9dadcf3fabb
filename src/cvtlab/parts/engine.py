"""The engine: torque curve (the thesis's "spline file"), idle, governor, inertia, and the
air it breathes (altitude and temperature, :mod:`cvtlab.parts.air`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtlab.constants import RPM
from cvtlab.errors import SetupError
from cvtlab.numerics import Pchip
from cvtlab.parts import air
from cvtlab.parts.spec import flag, number, quantity, special, text

POWER_BAND_FRACTION = 0.95
GOVERNOR_DROOP = 0.03


@dataclass(frozen=True)
class TorqueCurve:
    """Full-throttle engine torque vs speed, shape-preserving (PCHIP) between points.

    Parameters
    ----------
    speeds : array of float
        Engine speeds, rad/s, strictly increasing.
    torques : array of float
        Net torque at those speeds, N*m.

    Notes
    -----
    PCHIP (monotone piecewise cubic Hermite) does not overshoot between dyno
    points, unlike a cubic spline. Outside the table the torque is held at the
    end values below the first point and falls linearly to zero over 10 % of
    the top speed above the last one (the engine cannot pull past its map).
    """

    speeds: tuple[float, ...]
    torques: tuple[float, ...]

    def __post_init__(self):
        speeds = np.asarray(self.speeds, dtype=float)
        if speeds.size < 2:
            raise SetupError("a torque curve needs at least two points",
                             key="engine.torque_curve", value=len(speeds))
        if np.any(np.diff(speeds) <= 0):
            raise SetupError("torque curve speeds must increase strictly",
                             key="engine.torque_curve")
        object.__setattr__(self, "_interp", Pchip(speeds, np.asarray(self.torques,
                                                                    dtype=float)))

    def torque(self, speed):
        """Torque (N*m) at engine speed ``speed`` (rad/s); scalar or array."""
        speed_arr = np.asarray(speed, dtype=float)
        low, high = self.speeds[0], self.speeds[-1]
        inside = np.clip(speed_arr, low, high)
        value = self._interp(inside)
        fade = np.clip(1.0 - (speed_arr - high) / (0.1 * high), 0.0, 1.0)
        value = np.where(speed_arr > high, self.torques[-1] * fade, value)
        return float(value) if np.ndim(value) == 0 else value

    def power(self, speed):
        """Power (W) at engine speed ``speed`` (rad/s): P = T omega (thesis eq 10)."""
        return np.asarray(self.torque(speed)) * np.asarray(speed)

    def power_peak(self, points: int = 4001) -> tuple[float, float]:
        """(speed rad/s, power W) of the power peak on the table's speed range."""
        grid = np.linspace(self.speeds[0], self.speeds[-1], points)
        power = self.power(grid)
        index = int(np.argmax(power))
        return float(grid[index]), float(power[index])

    def power_band(self, fraction: float = POWER_BAND_FRACTION,
                   points: int = 4001) -> tuple[float, float]:
        """(low, high) engine speeds, rad/s, where power >= ``fraction`` x peak power."""
        grid = np.linspace(self.speeds[0], self.speeds[-1], points)
        power = self.power(grid)
        inside = grid[power >= fraction * power.max()]
        return float(inside[0]), float(inside[-1])


@dataclass(frozen=True)
class Engine:
    """Engine: full-throttle torque curve, idle and governed speed, rotating inertia."""

    idle_speed: float = quantity("angular_speed", "Idle speed; the clutch must not engage "
                                 "below it.", minimum=0.0, exclusive_minimum=True, unit="rpm")
    inertia: float = quantity("inertia", "Rotating inertia of the crankshaft and everything "
                              "turning with it, less the primary clutch.", minimum=0.0,
                              exclusive_minimum=True, unit="kg*m^2")
    torque_curve: TorqueCurve | None = special(
        "torque_curve", "Full-throttle torque: inline `[[engine.torque_curve]]` tables "
        "with `speed` and `torque`, strictly increasing speed.")
    torque_curve_file: str = text("CSV next to the setup holding the torque curve (the thesis's "
                                  "'spline file'), header with units, e.g. "
                                  "`speed_rpm,torque_lbf_ft`. Use this or `torque_curve`.")
    governed_speed: float | None = quantity(
        "angular_speed", "Governor / rev-limiter speed; default: the top of the torque curve.",
        minimum=0.0, exclusive_minimum=True, unit="rpm", optional=True)
    governor_band: float | None = quantity(
        "angular_speed", "Proportional (mechanical flyweight) governor: the governor closes "
        "the throttle from full at governed_speed - governor_band to shut at governed_speed, "
        "which is then the no-load speed (a droop of governor_band / governed_speed). "
        "Default: none, only a 3 % droop above governed_speed (an electronic limiter).",
        minimum=0.0, exclusive_minimum=True, unit="rpm", optional=True)
    governor_exponent: float = number(
        "Shape of the governor's torque cut over its band: torque fraction 1 - x^p with x the "
        "depth into the band (0 at its start, 1 at the no-load speed). p = 1: torque in "
        "proportion to the throttle the governor leaves; p = 2: a linear governor on a "
        "throttle whose torque is flat near wide open, T/T_wot = phi (2 - phi).",
        default=2.0, minimum=0.5, maximum=4.0)
    governor_time_constant: float | None = quantity(
        "time", "Response time of the mechanical governor: its flyweights, linkage and "
        "throttle follow the engine speed as a first-order lag with this time constant, "
        "so a fast-rising engine overshoots into the band before the governor closes the "
        "throttle (docs/physics.md, Governor). Needs governor_band. Default: none, the "
        "governor acts at once.", minimum=0.0, exclusive_minimum=True, unit="s",
        optional=True)
    torque_scale: float = number("Multiplies the whole torque curve (restrictor, wear, "
                                 "calibration; for the air use altitude and air_temperature).",
                                 default=1.0, minimum=0.0, exclusive_minimum=True, maximum=3.0)
    altitude: float | None = quantity(
        "length", "Altitude the engine runs at: scales the torque curve (taken as rated at the "
        "SAE J1349 reference, 99 kPa dry air and 25 degC) by the standard-atmosphere air "
        "there (docs/altitude.md). Default: no correction (or sea level when only "
        "air_temperature is given).", minimum=-1000.0, maximum=air.TROPOPAUSE, unit="ft",
        optional=True)
    air_temperature: float | None = quantity(
        "temperature", "Intake air temperature for the power correction. Default: the "
        "standard-atmosphere temperature at the altitude (15 degC at sea level).",
        minimum=213.15, maximum=333.15, unit="degC", optional=True)
    cycle: str = text("'four-stroke' (SAE J1349 correction) or 'two-stroke' (power taken "
                      "proportional to air density) for the air correction.",
                      default="four-stroke", choices=air.CYCLES)
    aspiration: str = text("'natural' or 'turbo' (no air correction up to critical_altitude).",
                           default="natural", choices=air.ASPIRATIONS)
    critical_altitude: float | None = quantity(
        "length", "Turbo: altitude up to which the boost control holds the rated intake "
        "pressure; needed for an air correction of a turbo engine.", minimum=-1000.0,
        maximum=air.TROPOPAUSE, unit="ft", optional=True)
    source: str = text("Where the numbers come from.")
    estimated: bool = flag("True when the numbers are typical values, not measured.")
    note: str = text("Free text: assumptions and reasons.")

    def __post_init__(self):
        if self.critical_altitude is not None and self.aspiration != "turbo":
            raise SetupError("critical_altitude is for a turbocharged engine; set "
                             "engine.aspiration = \"turbo\" or remove it",
                             key="engine.critical_altitude")
        if self.corrected_for_air and self.aspiration == "turbo" and \
                self.critical_altitude is None:
            raise SetupError("a turbocharged engine needs engine.critical_altitude (up to "
                             "where its boost control holds the rated intake pressure) for "
                             "an altitude or air-temperature correction",
                             key="engine.critical_altitude")
        top = self.governed_speed if self.governed_speed is not None else (
            self.torque_curve.speeds[-1] if self.torque_curve is not None else None)
        if top is not None and self.idle_speed >= top:
            raise SetupError(f"idle must lie below the {top / RPM:.0f} rpm the engine is "
                             "governed to (or the top of its torque curve)",
                             key="engine.idle_speed", value=f"{self.idle_speed / RPM:g} rpm")
        if self.governor_band is None:
            if self.governor_time_constant is not None:
                raise SetupError("a governor time constant is the response of a mechanical "
                                 "governor: add governor_band (and governed_speed)",
                                 key="engine.governor_time_constant",
                                 value=f"{self.governor_time_constant:g} s")
            return
        if self.governed_speed is None:
            raise SetupError("a governor band needs the governed (no-load) speed: add "
                             "governed_speed", key="engine.governor_band",
                             value=f"{self.governor_band / RPM:g} rpm")
        if self.governor_band >= self.governed_speed:
            raise SetupError(f"expected a band below the {self.governed_speed / RPM:g} rpm "
                             "governed speed", key="engine.governor_band",
                             value=f"{self.governor_band / RPM:g} rpm")

    @property
    def corrected_for_air(self) -> bool:
        """True when altitude or air temperature is given (the curve is then scaled)."""
        return self.altitude is not None or self.air_temperature is not None

    @property
    def air_temperature_used(self) -> float:
        """Intake air temperature of the correction, K (the ISA one when not given)."""
        if self.air_temperature is not None:
            return self.air_temperature
        return air.isa_temperature(self.altitude or 0.0)

    @property
    def air_correction(self) -> float:
        """Share of the rated torque the engine makes in its air (1 without altitude or air
        temperature): ``1 / CF`` of :func:`cvtlab.parts.air.power_ratio`, at every speed."""
        if not self.corrected_for_air:
            return 1.0
        cached = self.__dict__.get("_air_correction")
        if cached is None:
            cached = air.power_ratio(self.altitude or 0.0, self.air_temperature_used,
                                     cycle=self.cycle, aspiration=self.aspiration,
                                     critical_altitude=self.critical_altitude)
            object.__setattr__(self, "_air_correction", cached)
        return cached

    @property
    def curve(self) -> TorqueCurve:
        if self.torque_curve is None:
            raise SetupError("the engine has no torque curve", key="engine.torque_curve")
        return self.torque_curve

    @property
    def top_speed(self) -> float:
        """The governed speed, or the top of the curve (rad/s)."""
        return self.governed_speed if self.governed_speed is not None else self.curve.speeds[-1]

    @property
    def max_speed(self) -> float:
        """Highest engine speed with any full-throttle torque (rad/s): the end of the
        governor's droop, or where the curve has faded to zero above its last point."""
        fade_end = 1.1 * self.curve.speeds[-1]
        if self.governed_speed is None:
            return fade_end
        if self.governor_band is not None:
            return min(self.governed_speed, fade_end)
        return min((1.0 + GOVERNOR_DROOP) * self.governed_speed, fade_end)

    def governor_share(self, speed):
        """Share ``1 - x^p`` of the torque the proportional governor leaves at the speed
        (rad/s) it senses, ``x`` the depth into its band (1 without a ``governor_band``)."""
        speed = np.asarray(speed, dtype=float)
        if self.governed_speed is None or self.governor_band is None:
            return np.ones_like(speed) if speed.ndim else 1.0
        depth = np.clip(1.0 - (self.governed_speed - speed) / self.governor_band, 0.0, 1.0)
        share = 1.0 - depth ** self.governor_exponent
        return float(share) if share.ndim == 0 else share

    def torque(self, speed, throttle: float = 1.0, governor: bool = True):
        """Engine torque (N*m) at ``speed`` (rad/s), scaled by throttle, torque_scale and
        the air correction (:attr:`air_correction`).

        With a ``governor_band`` the mechanical governor takes the fraction ``x^p`` of the
        torque away, ``x`` the depth into the band below the no-load (governed) speed and
        ``p`` the ``governor_exponent``: a proportional governor, whose speed droops with
        load (docs/physics.md, "Governor"); ``governor=False`` leaves that cut out (the
        throttle wide open: the time domain applies it at the speed a lagging governor
        senses, :attr:`governor_time_constant`). Without a band, the torque is cut linearly
        to zero over GOVERNOR_DROOP x the governed speed above it (a 3 % droop).
        """
        speed = np.asarray(speed, dtype=float)
        scale = throttle * self.torque_scale * self.air_correction
        torque = scale * np.asarray(self.curve.torque(speed))
        if self.governed_speed is not None and self.governor_band is not None:
            if governor:
                torque = torque * self.governor_share(speed)
        elif self.governed_speed is not None:
            band = GOVERNOR_DROOP * self.governed_speed
            torque = torque * np.clip((self.governed_speed + band - speed) / band, 0.0, 1.0)
        return float(torque) if np.ndim(torque) == 0 else torque

    def _delivered_power(self, points: int = 4001):
        top = min(self.max_speed, self.curve.speeds[-1])
        grid = np.linspace(self.curve.speeds[0], top, points)
        return grid, grid * np.asarray(self.torque(grid), float)

    def power_peak(self) -> tuple[float, float]:
        """(speed rad/s, power W) of the peak of the power delivered at full throttle (the
        torque scale and the governor included)."""
        grid, power = self._delivered_power()
        index = int(np.argmax(power))
        return float(grid[index]), float(power[index])

    def power_band(self, fraction: float = POWER_BAND_FRACTION) -> tuple[float, float]:
        """(low, high) engine speeds, rad/s, where the delivered power is at least
        ``fraction`` of its peak."""
        grid, power = self._delivered_power()
        inside = grid[power >= fraction * power.max()]
        return float(inside[0]), float(inside[-1])
