"""Quick probe: does a governor that has not yet acted during the fast rev-up after the grab
raise bin 1 of the 28/4 tune (at 3400+ rpm, inside the governor band) and leave the 38/6 one
(below the band) alone? Crude: the governor's torque cut is off before ``T_OFF`` s and on
after (a step, not a lag; an upper bound of the effect of a governor lag of that order).

``python governor_lag_probe.py [T_OFF ...]``
"""
import sys

from runs import table

from cvtlab.solvers.simulate_model import SimulationModel

original_evaluate = SimulationModel.evaluate
original_torque = SimulationModel.engine_torque


def patched(t_off):
    def evaluate(self, t, y, mode):
        self._now = t
        return original_evaluate(self, t, y, mode)

    def engine_torque(self, we, throttle):
        torque = original_torque(self, we, throttle)
        if getattr(self, "_now", 1e9) >= t_off:
            return torque
        engine = self.built.setup.engine
        band, top, p = engine.governor_band, engine.governed_speed, engine.governor_exponent
        depth = min(max(1.0 - (top - we) / band, 0.0), 1.0)
        cut = 1.0 - depth ** p
        return torque / cut if cut > 0.05 else torque

    return evaluate, engine_torque


for t_off in [float(a) for a in sys.argv[1:]] or [0.0, 0.8, 1.2]:
    SimulationModel.evaluate, SimulationModel.engine_torque = patched(t_off)
    lines, _, _ = table(None)
    print(f"governor off before {t_off} s |", " || ".join(lines), flush=True)
