"""The scenario controller: scripts the leaders' periodic braking.

Each scripted leader cruises, brakes to a crawl, holds, and accelerates back, on a
schedule with a per-episode phase offset and per-brake jitter drawn from the env's
seeded RNG. Unscripted vehicles (the follower, background flows, plain leaders) are
left to SUMO's car-following model. The commanded speed goes through SUMO's default
speed mode, so a leader never drives into the vehicle ahead of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from sumo_scenario.scenario_files import BrakingProfile


class Phase(Enum):
    CRUISE = "cruise"  # accelerating to, or at, cruise speed
    BRAKE = "brake"
    HOLD = "hold"


@dataclass
class BrakingLeader:
    """One scripted leader's state machine; speeds in [m/s], times in [s]."""

    vid: str
    profile: BrakingProfile
    next_brake: float
    speed: float = 0.0
    phase: Phase = Phase.CRUISE
    hold_until: float = 0.0
    scheduled: float = 0.0  # the nominal onset the current jitter was added to

    def advance(self, time: float, dt: float, rng: np.random.Generator) -> float:
        """The speed to command for the step that starts at ``time``."""
        p = self.profile
        if self.phase is Phase.CRUISE and time >= self.next_brake:
            self.phase = Phase.BRAKE
        if self.phase is Phase.BRAKE:
            self.speed = max(self.speed - p.decel * dt, p.min_speed)
            if self.speed <= p.min_speed:
                self.phase, self.hold_until = Phase.HOLD, time + p.hold
            return self.speed
        if self.phase is Phase.HOLD:
            # The step that reached min_speed is the hold's first; half a step of
            # tolerance keeps the count exact under float times.
            if time + dt / 2 < self.hold_until:
                return self.speed
            self.phase = Phase.CRUISE
            self._schedule_next(time, rng)
        self.speed = min(self.speed + p.accel * dt, p.cruise_speed)
        return self.speed

    def _schedule_next(self, time: float, rng: np.random.Generator) -> None:
        self.scheduled += self.profile.period
        jitter = rng.uniform(-self.profile.period_jitter, self.profile.period_jitter)
        self.next_brake = max(self.scheduled + jitter, time)


class ScenarioController:
    """Scripts every leader that has a braking profile."""

    def __init__(self, leaders: dict[str, BrakingProfile]):
        self.profiles = leaders
        self.leaders: list[BrakingLeader] = []

    def reset(self, rng: np.random.Generator, speeds: dict[str, float],
              profiles: dict[str, BrakingProfile] | None = None) -> None:
        """Draw this episode's phase offsets; ``speeds`` are the leaders' start speeds;
        ``profiles`` replaces the file's for this episode (drawn traffic)."""
        self.leaders = []
        for vid, profile in (self.profiles if profiles is None else profiles).items():
            first = rng.uniform(0.0, profile.period)
            jitter = rng.uniform(-profile.period_jitter, profile.period_jitter)
            self.leaders.append(BrakingLeader(vid, profile, next_brake=max(first + jitter, 0.0),
                                              speed=speeds.get(vid, 0.0), scheduled=first))

    def commands(self, time: float, dt: float, rng: np.random.Generator) -> dict[str, float]:
        """Speed commands [m/s] for the step starting at ``time`` [s]."""
        return {leader.vid: leader.advance(time, dt, rng) for leader in self.leaders}

    def schedule(self) -> dict[str, float]:
        """Each leader's next brake onset [s] (for ``info`` and tests)."""
        return {leader.vid: leader.next_brake for leader in self.leaders}
