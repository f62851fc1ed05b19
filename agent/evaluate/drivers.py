"""Classical reference drivers: the Intelligent Driver Model (IDM) on the true state and
on the perceived mask.

They run through the same test protocol as the agents, so a reader sees what perception
failure does to a controller that was never trained. Both turn IDM's acceleration into
the env's throttle/brake action with the env's own longitudinal model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sumo_scenario.bev import VEHICLE
from sumo_scenario.config import EnvConfig
from sumo_scenario.dynamics import pedals_for_acceleration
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


class IdmDriver:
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
        self.source = source
        self.p = parameters
        self.dynamics = config.dynamics
        self.bev = config.bev
        self.layout = ObservationLayout.of(config)
        self.step_length = config.sumo.step_length  # [s]: the closing speed from two gaps
        self.action = ACTIONS[config.action]
        self.ego_half = ego_length / 2
        self._previous_gap = math.inf

    def reset(self, seed: int | None = None) -> None:
        """Forget the last episode (``seed``: unused, the driver draws nothing)."""
        self._previous_gap = math.inf

    def __call__(self, obs: np.ndarray, info: dict) -> np.ndarray:
        speed = float(obs[self.layout.at(self.layout.SPEED_KMH)]) / 3.6
        gap = self._true_gap(info) if self.source == "true" else self.mask_gap(obs)
        closing = 0.0
        if math.isfinite(gap) and math.isfinite(self._previous_gap):
            closing = (self._previous_gap - gap) / self.step_length
        self._previous_gap = gap
        throttle, brake = pedals_for_acceleration(
            idm_acceleration(speed, gap, closing, self.p), speed, self.dynamics)
        return self.action.encode(throttle - brake)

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
