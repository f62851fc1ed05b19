"""The env's action and observation types: each owns its space, its conversion and its
documentation, chosen by the env config (``action``; the observation's parts by
``bev``, ``uncertainty_info`` and ``history``). The policy, the reference drivers and
the renderer read layouts from here, never from copies.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

if TYPE_CHECKING:
    from sumo_scenario.config import EnvConfig

#: The bound of a mask cell in the observation space (a class value in 0–255).
MASK_HIGH = 255.0


class ActionType(ABC):
    """How the agent's action becomes the ego's one signed pedal value ``ã`` in [−1, 1]
    (throttle for ≥ 0, brake for < 0), before inertia and the longitudinal model."""

    #: The ``action`` key's value.
    name: str
    #: Values in the action.
    size: int

    def space(self) -> gym.spaces.Box:
        """The action space: ``size`` values in [−1, 1]."""
        return gym.spaces.Box(-1.0, 1.0, shape=(self.size,), dtype=np.float32)

    def to_signed(self, action) -> float:
        """The action as ``ã``.

        :raises ValueError: an action of the wrong shape, or not finite real numbers
        """
        values = action if type(action) is np.ndarray and action.ndim == 1 else (
            _vector(action))
        if values.dtype.kind not in "fiu":
            raise ValueError(f"the action must be real numbers, got {action!r}")
        if values.shape[0] != self.size:
            raise ValueError(f"a {self.name!r} action has shape ({self.size},), got "
                             f"{np.shape(action)}")
        return self._signed(values)

    @abstractmethod
    def _signed(self, values: np.ndarray) -> float:
        """``ã`` of a 1-D action of the right size."""

    @abstractmethod
    def encode(self, signed: float) -> np.ndarray:
        """The action that :meth:`to_signed` reads as ``signed`` rounded to float32 (for
        scripted drivers): every action type then applies exactly the same value."""


class SignedAction(ActionType):
    """One value: ``ã`` itself, clipped to [−1, 1] (the paper's text; Roach's and
    MetaDrive's acceleration axis)."""

    name, size = "signed", 1

    def _signed(self, values: np.ndarray) -> float:
        first = float(values[0])
        if first - first != 0.0:  # NaN or ±inf
            raise ValueError(f"the action must be finite, got {values!r}")
        return min(max(first, -1.0), 1.0)

    def encode(self, signed: float) -> np.ndarray:
        return np.array([signed], dtype=np.float32)


class PedalsAction(ActionType):
    """Two values, throttle and brake, each mapped from [−1, 1] to [0, 1]; the larger is
    applied (a tie applies the throttle) (the paper's code)."""

    name, size = "pedals", 2

    def _signed(self, values: np.ndarray) -> float:
        first, second = float(values[0]), float(values[1])
        if first - first != 0.0 or second - second != 0.0:
            raise ValueError(f"the action must be finite, got {values!r}")
        throttle = min(max((first + 1.0) / 2.0, 0.0), 1.0)
        brake = min(max((second + 1.0) / 2.0, 0.0), 1.0)
        return throttle if throttle >= brake else -brake

    def encode(self, signed: float) -> np.ndarray:
        rounded = float(np.float32(signed))
        throttle, brake = (rounded, 0.0) if rounded >= 0 else (0.0, -rounded)
        return np.array([2.0 * throttle - 1.0, 2.0 * brake - 1.0])  # float64: exact


#: ``action`` → its type.
ACTIONS: dict[str, ActionType] = {t.name: t for t in (SignedAction(), PedalsAction())}


def _vector(action) -> np.ndarray:
    """``action`` as a 1-D float array (a list or a 1-D array of another type)."""
    if np.iscomplexobj(action):
        raise ValueError(f"the action must be real numbers, got {action!r}")
    try:
        values = np.asarray(action, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"the action must be numbers, got {action!r}") from None
    if values.ndim != 1:
        raise ValueError(f"the action must be one-dimensional, got shape {values.shape}")
    return values


@dataclass(frozen=True)
class ObservationLayout:
    """Where each value of the observation vector ``o_t`` sits: the current mask's cells
    (row-major, class values 0–255), the non-visual values (throttle and brake in
    [0, 1], speed [km/h], speed / ``observation.speed_scale``, heading and lateral
    offset over their scales), the uncertainty information (one value per informed
    case, if ``uncertainty_info``), the past masks (``history``, oldest first), then the
    critic's values (progress and time, if ``critic_state``)."""

    rows: int
    cols: int
    informed: int
    history: int
    critic: int = 0

    #: The non-visual values' offsets after the mask, and how many there are.
    THROTTLE, BRAKE, SPEED_KMH, SPEED_SCALED, HEADING, LATERAL = range(6)
    NON_VISUAL = 6
    #: The critic's values' offsets in :attr:`critic_values`, and how many there are.
    PROGRESS, TIME = range(2)
    CRITIC_VALUES = 2

    @classmethod
    def of(cls, config: EnvConfig) -> ObservationLayout:
        """The layout of an env config's observation."""
        informed = len(config.informed_cases) if config.uncertainty_info else 0
        critic = cls.CRITIC_VALUES if config.critic_state else 0
        return cls(config.bev.rows, config.bev.cols, informed, len(config.history), critic)

    @property
    def cells(self) -> int:
        return self.rows * self.cols

    @property
    def size(self) -> int:
        return self.cells * (1 + self.history) + self.NON_VISUAL + self.informed + self.critic

    def at(self, value: int) -> int:
        """The index of a non-visual value (``THROTTLE``, ``SPEED_KMH``, ...)."""
        return self.cells + value

    @property
    def information(self) -> slice:
        start = self.cells + self.NON_VISUAL
        return slice(start, start + self.informed)

    @property
    def past(self) -> slice:
        return slice(self.actor_size - self.cells * self.history, self.actor_size)

    @property
    def critic_values(self) -> slice:
        """The values for the critic only (empty without ``critic_state``)."""
        return slice(self.actor_size, self.size)

    @property
    def actor_size(self) -> int:
        """The observation's values a policy's actor reads: all but the critic's."""
        return self.size - self.critic

    def mask(self, obs: np.ndarray) -> np.ndarray:
        """The current mask of an observation, (rows, cols)."""
        return obs[:self.cells].reshape(self.rows, self.cols)

    def space(self, config: EnvConfig) -> gym.spaces.Box:
        """The observation space of ``config``'s env (bounds from its dynamics and
        scales)."""
        kmh = config.dynamics.v_max * 3.6
        scales = config.observation
        low = np.zeros(self.size, np.float32)
        high = np.full(self.size, MASK_HIGH, np.float32)
        high[self.cells:self.cells + self.NON_VISUAL] = (
            1.0, 1.0, kmh, kmh / scales.speed_scale, 180.0 / scales.heading_scale,
            10.0 / scales.lateral_scale)
        high[self.information] = 1.0
        high[self.critic_values] = 1.0
        return gym.spaces.Box(low, high, dtype=np.float32)
