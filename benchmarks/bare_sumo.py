"""The bare libsumo loop the benchmarks hold the env against: the env's own scene in SUMO,
driven with nothing of the env around it."""

from __future__ import annotations

from sumo_scenario.env import UncertainPerceptionEnv
from sumo_scenario.kernel import SPEED_MODE_NO_CHECKS, SumoKernel
from sumo_scenario.scenario_files import load_scenario

#: Steps of one episode's worth of driving, after which the loop reloads the scene.
EPISODE_STEPS = 700


class BareSumoLoop:
    """The env's SUMO files in libsumo, driven bare: a step sets the ego's speed, advances
    SUMO and reads every vehicle's position; :meth:`start` (re)loads the scene as the
    env's reset does."""

    def __init__(self, config: dict) -> None:
        import libsumo

        env = UncertainPerceptionEnv(config)
        self.ego = env.ego_id
        self.kernel = SumoKernel(env.config.sumo, load_scenario(env.config.sumo))
        env.close()
        self.sumo = libsumo
        self._starts = 0

    def start(self) -> None:
        """Load the scene (SUMO seed: the number of earlier starts) and take the ego."""
        self.kernel.start(self._starts)
        self._starts += 1
        self.sumo.simulationStep()
        self.sumo.vehicle.setSpeedMode(self.ego, SPEED_MODE_NO_CHECKS)

    def step(self, speed: float) -> None:
        """Command the ego's ``speed`` [m/s], advance one step, read the positions."""
        vehicle = self.sumo.vehicle
        vehicle.setSpeed(self.ego, speed)
        self.sumo.simulationStep()
        for vid in vehicle.getIDList():
            vehicle.getPosition(vid)

    def close(self) -> None:
        self.kernel.close()
