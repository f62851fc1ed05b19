"""Scripted drivers, the yardsticks an experiment is held to: the Intelligent Driver
Model (IDM) on the true state, on the perceived mask and on the mask with the
uncertainty one-hot, and a blind driver holding a constant speed.

They run through the same test protocol as the agents, on the same paired episodes, so a
reader sees what perception and being told are worth to a controller that was never
trained (the table :data:`agent.yardsticks.DRIVERS`). Each turns its acceleration into
the env's throttle/brake action with the env's own longitudinal model.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from agent.yardsticks import NAMES
from sumo_scenario.bev import VEHICLE
from sumo_scenario.cases import HIDES_F1
from sumo_scenario.config import EnvConfig
from sumo_scenario.dynamics import pedals_for_acceleration
from sumo_scenario.scenario_files import leader_envelope
from sumo_scenario.spaces import ACTIONS, ObservationLayout


@dataclass(frozen=True)
class IdmParameters:
    """IDM (Treiber et al. 2000) with values for a cautious urban driver."""

    desired_speed: float = 13.9  # [m/s]
    time_headway: float = 1.5  # [s]
    min_gap: float = 2.0  # [m]
    max_accel: float = 1.5  # [m/s²]
    comfortable_decel: float = 3.0  # [m/s²]
    exponent: float = 4.0


def idm_acceleration(speed: float, gap: float, closing: float, p: IdmParameters) -> float:
    """IDM's acceleration [m/s²] at ``speed`` [m/s] with ``gap`` [m] (inf: free road) to a
    leader approached at ``closing`` [m/s] (own speed minus the leader's)."""
    free = 1.0 - (speed / p.desired_speed) ** p.exponent
    if not math.isfinite(gap):
        return p.max_accel * free
    wanted = p.min_gap + max(0.0, speed * p.time_headway + speed * closing
                             / (2.0 * math.sqrt(p.max_accel * p.comfortable_decel)))
    return p.max_accel * (free - (wanted / max(gap, 0.1)) ** 2)


class ScriptedDriver:
    """What every scripted driver shares: it reads the ego's speed from the observation
    and turns an acceleration into the action of the env of ``config`` (its layout,
    longitudinal model and action type).

    :param config: the env's config (default: the default env's)
    """

    def __init__(self, config: EnvConfig | None = None,
                 parameters: IdmParameters = IdmParameters()):
        config = config or EnvConfig()
        self.p = parameters
        self.dynamics = config.dynamics
        self.layout = ObservationLayout.of(config)
        self.action = ACTIONS[config.action]

    def reset(self, seed: int | None = None) -> None:
        """Forget the last episode (``seed``: unused, the drivers draw nothing)."""

    def speed(self, obs: np.ndarray) -> float:
        """The ego's speed [m/s] the observation gives."""
        return float(obs[self.layout.at(self.layout.SPEED_KMH)]) / 3.6

    def act(self, speed: float, acceleration: float) -> np.ndarray:
        """The env's action that produces ``acceleration`` [m/s²] at ``speed`` [m/s]."""
        throttle, brake = pedals_for_acceleration(acceleration, speed, self.dynamics)
        return self.action.encode(throttle - brake)


class IdmDriver(ScriptedDriver):
    """IDM as a policy ``(obs, info) -> action`` in the env of ``config``: its mask, its
    observation layout, its longitudinal model, its step length and its action type.

    :param source: ``"true"`` reads the true bumper gap from ``info``; ``"mask"`` estimates
        it from the vehicle cells it sees ahead of the ego in the ego-lane column of the
        (perhaps perturbed) mask, and so brakes for nothing it cannot see
    :param config: the env's config (default: the default env's)
    :param ego_length: [m]
    """

    def __init__(self, source: str, config: EnvConfig | None = None,
                 parameters: IdmParameters = IdmParameters(), ego_length: float = 4.8):
        if source not in ("true", "mask"):
            raise ValueError(f"source must be 'true' or 'mask', got {source!r}")
        config = config or EnvConfig()
        super().__init__(config, parameters)
        self.source = source
        self.bev = config.bev
        self.step_length = config.sumo.step_length  # [s]: the closing speed from two gaps
        self.ego_half = ego_length / 2
        self._previous_gap = math.inf

    def reset(self, seed: int | None = None) -> None:
        """Forget the last episode (``seed``: unused, the driver draws nothing)."""
        self._previous_gap = math.inf

    def __call__(self, obs: np.ndarray, info: dict) -> np.ndarray:
        speed = self.speed(obs)
        gap = self._true_gap(info) if self.source == "true" else self.mask_gap(obs)
        return self.act(speed, idm_acceleration(speed, gap, self.closing(gap), self.p))

    def closing(self, gap: float) -> float:
        """The closing speed [m/s] from this gap and the last step's (0 unless both are
        finite); remembers ``gap``."""
        closing = 0.0
        if math.isfinite(gap) and math.isfinite(self._previous_gap):
            closing = (self._previous_gap - gap) / self.step_length
        self._previous_gap = gap
        return closing

    @staticmethod
    def _true_gap(info: dict) -> float:
        gap = info["gap"]
        return math.inf if gap is None or not math.isfinite(gap) else float(gap)

    def mask_gap(self, obs: np.ndarray) -> float:
        """The gap [m] to the nearest vehicle cell ahead of the ego in its column."""
        b = self.bev
        column = self.layout.mask(obs)[:, self._ego_column()]
        centres = b.ahead - b.cell_size * (np.arange(b.rows) + 0.5)  # [m] ahead of the ego
        ahead = np.flatnonzero((column == VEHICLE) & (centres > self.ego_half))
        if not ahead.size:
            return math.inf
        near_edge = b.ahead - b.cell_size * (ahead[-1] + 1)  # the nearest cell's rear edge
        return max(near_edge - self.ego_half, 0.0)

    def _ego_column(self) -> int:
        return int(self.bev.left // self.bev.cell_size)


class InformedIdmDriver(IdmDriver):
    """IDM on the mask that reads the uncertainty one-hot (condition 3's information).

    Told a case that hides f1 (:data:`sumo_scenario.cases.HIDES_F1`), it drives behind a
    *phantom*: the leaders' worst case of where the unseen f1 may be. The phantom starts
    where f1 was last seen, at the speed it was last seen driving (its position's change
    over up to the last :attr:`TRACK` steps of one sighting, as the mask's 2 m cells give
    it; its lowest speed below), and brakes at the leaders' hardest deceleration down to
    their lowest braking speed (:func:`sumo_scenario.scenario_files.leader_envelope`). When
    the last step told a case that shows f1 showed no vehicle ahead in the ego lane, the
    phantom starts at the edge of what the mask shows, at that lowest speed; when no step
    has shown the lane yet (an episode that starts with f1 hidden), right at the ego's front
    bumper: it creeps behind it until it sees. (A phantom at the mask's edge there collided
    in 4 of 20 MPC validation episodes of the uncertain traffic, each with f1 hidden from
    the first step and nearer than the edge.) It follows the nearer of the phantom and what
    it sees. Told a case that does not hide f1, it is :class:`IdmDriver` on the mask, step
    for step.

    :param config: the env's config; it must carry the uncertainty information
    """

    #: Steps of one sighting over which f1's speed is estimated (1 s at 0.05 s steps).
    TRACK = 20

    def __init__(self, config: EnvConfig, parameters: IdmParameters = IdmParameters(),
                 ego_length: float = 4.8):
        if not config.uncertainty_info:
            raise ValueError("idm_informed reads the uncertainty information: the env "
                             "needs uncertainty_info")
        super().__init__("mask", config, parameters, ego_length)
        envelope = leader_envelope(config)
        self.decel, self.floor = envelope.max_decel, envelope.min_speed  # [m/s²], [m/s]
        self.hiding = np.array([c in HIDES_F1 for c in config.informed_cases])
        self.view = self.bev.ahead - self.ego_half  # [m] the farthest gap the mask shows
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self._odometer = 0.0  # [m] the ego's distance so far, from its speeds
        self._sighting: tuple[float, float] | None = None  # f1's position [m], speed [m/s]
        self._track: deque[float] = deque(maxlen=self.TRACK + 1)  # f1's positions [m]
        self._phantom: tuple[float, float] | None = None  # its position [m], speed [m/s]

    def __call__(self, obs: np.ndarray, info: dict) -> np.ndarray:
        speed = self.speed(obs)
        self._odometer += speed * self.step_length
        seen = self.mask_gap(obs)
        if not self.told_f1_hidden(obs):
            self._phantom = None
            self._remember(seen)
            return self.act(speed, idm_acceleration(speed, seen, self.closing(seen), self.p))
        position, phantom_speed = self._advance_phantom()
        gap = position - self._odometer
        if gap < seen:
            self.closing(gap)  # keep the gap history continuous
            return self.act(speed, idm_acceleration(speed, max(gap, 0.0),
                                                    speed - phantom_speed, self.p))
        return self.act(speed, idm_acceleration(speed, seen, self.closing(seen), self.p))

    def told_f1_hidden(self, obs: np.ndarray) -> bool:
        """Whether the one-hot says a case that hides f1 is in force."""
        told = obs[self.layout.information]
        return bool(np.any((told > 0.5) & self.hiding))

    def _remember(self, gap: float) -> None:
        """Where f1 is seen now (its rear, on the ego's odometer) and how fast it drives
        (the leaders' lowest speed until it has been seen for two steps)."""
        if not math.isfinite(gap):
            self._track.clear()
            self._sighting = (self._odometer + self.view, self.floor)
            return
        self._track.append(self._odometer + gap)
        speed = self.floor
        if len(self._track) > 1:
            speed = (self._track[-1] - self._track[0]) / ((len(self._track) - 1)
                                                          * self.step_length)
        self._sighting = (self._track[-1], max(speed, self.floor))

    def _advance_phantom(self) -> tuple[float, float]:
        """The phantom's position [m] and speed [m/s] one step on (placed at the last
        sighting on the first step told f1 hidden)."""
        if self._phantom is None:
            self._phantom = self._sighting or (self._odometer, self.floor)
        position, speed = self._phantom
        if speed > self.floor:
            speed = max(speed - self.decel * self.step_length, self.floor)
        self._phantom = (position + speed * self.step_length, speed)
        return self._phantom


class ConstantSpeedDriver(ScriptedDriver):
    """A blind driver: it accelerates to ``speed`` and holds it, whatever it sees.

    :param speed: the target speed [m/s]
    :param gain: how hard it corrects a speed error [1/s], within IDM's acceleration and
        comfortable deceleration
    """

    def __init__(self, speed: float, config: EnvConfig | None = None,
                 parameters: IdmParameters = IdmParameters(), gain: float = 1.0):
        if not (math.isfinite(speed) and speed >= 0):
            raise ValueError(f"speed must be a finite number >= 0, got {speed}")
        super().__init__(config, parameters)
        self.target, self.gain = speed, gain

    def __call__(self, obs: np.ndarray, info: dict) -> np.ndarray:
        speed = self.speed(obs)
        return self.act(speed, min(max(self.gain * (self.target - speed),
                                       -self.p.comfortable_decel), self.p.max_accel))


def make_driver(name: str, config: EnvConfig, speed: float | None = None):
    """The scripted driver ``name`` for the env of ``config`` (``speed`` [m/s]: a
    searched driver's target speed)."""
    if name == "idm_true":
        return IdmDriver("true", config)
    if name == "idm_mask":
        return IdmDriver("mask", config)
    if name == "idm_informed":
        return InformedIdmDriver(config)
    if name == "blind_best":
        if speed is None:
            raise ValueError("blind_best drives at a searched speed: give it")
        return ConstantSpeedDriver(speed, config)
    raise ValueError(f"no scripted driver {name!r}; have {', '.join(NAMES)}")
