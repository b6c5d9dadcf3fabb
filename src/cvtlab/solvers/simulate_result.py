"""The result of a time-domain run (:func:`cvtlab.solvers.simulate.simulate`)."""

from __future__ import annotations

import numpy as np

from cvtlab.results import Result


class SimulationResult(Result):
    """Time series of a simulation on a uniform grid, with summary metrics.

    ``columns``: time_s, engine_speed_rpm, secondary_speed_rpm, wheel_speed_rpm,
    vehicle_speed_mps, vehicle_speed_kmh, distance_m, cvt_ratio, sheave_travel_mm,
    sheave_speed_mm_s, slip_speed_mps (belt slip at the primary pitch line), belt_locked (0/1),
    vehicle_held (0/1), throttle, engine_torque_nm, belt_torque_nm (primary),
    primary_capacity_nm, primary_clamp_n (available, >= 0), primary_required_clamp_n,
    secondary_clamp_n, road_load_n, engine_power_kw, ground_power_kw (belt power at the
    secondary x driveline efficiency), slip_loss_kw, engine_work_j, kinetic_energy_j,
    road_work_j, slip_loss_j, driveline_loss_j, shift_work_j, belt_pull_n (T1 - T2 =
    belt torque / r_p), belt_tight_tension_n, belt_slack_tension_n (their level and split
    from creep theory at the secondary clamp, :meth:`CvtModel.belt_state`). With a
    traction-limited tyre (``vehicle.tire_friction``, docs/tyre.md) also tire_slip_speed_mps
    (tread minus vehicle speed), tire_traction_n, tire_normal_load_n,
    tire_traction_coefficient, tire_spinning (0/1), wheel_surface_speed_mps,
    tire_slip_loss_kw and tire_slip_loss_j; vehicle_speed_mps is then the vehicle's own speed
    and wheel_speed_rpm the axle's.

    ``summary``: see :func:`simulate`. ``meta``: options, solver statistics and the list of
    mode ``transitions`` (time, event, mode).
    """

    def plot(self, path=None, **kwargs):
        """2x2 figure: rpm vs time (thesis Figures 31-33 style), speed and distance, ratio,
        and the engine-rpm-vs-speed path over the quasi-static shift curve.

        Forwards to :func:`cvtlab.plotting.simulate.plot_simulation`.
        """
        from cvtlab.plotting.simulate import plot_simulation

        return plot_simulation(self, path, **kwargs)

    @property
    def setup(self):
        """The :class:`~cvtlab.setup.Setup` simulated (not serialised), or None."""
        return getattr(self, "_setup", None)

    def states_at(self, times):
        """Raw states (``n_states x len(times)``) from the dense solution (None if the
        segments were not kept)."""
        segments = getattr(self, "_segments", None)
        if segments is None:
            return None
        return dense_states(segments, np.atleast_1d(np.asarray(times, float)))


def dense_states(segments, times):
    """States (n_states x len(times)) from the segments' dense solutions, and the
    segment index of each time."""
    starts = [seg.t0 for seg in segments]
    index = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(segments) - 1)
    states = np.empty((np.size(segments[0].sol(segments[0].t0)), times.size))
    for k in np.unique(index):
        sel = index == k
        states[:, sel] = segments[k].sol(times[sel])
    return states, index
