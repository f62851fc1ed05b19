"""Perceptual failures beyond removed vehicles: ghosts, position error, cell dropout.

Each is a perturbation case applied to the perceived mask only: ``g`` draws a phantom
car in the ego lane, ``p`` draws the ego-lane vehicles displaced along their heading,
``x`` turns random cells into road. Draws for g and p are made when the case begins (a
new stretch of the schedule) and held while it lasts; x draws every step.
"""

from __future__ import annotations

import numpy as np

from sumo_scenario.bev import ROAD
from sumo_scenario.config import FailureConfig


class PerceptionFailures:
    """The state of cases g, p and x within one episode."""

    def __init__(self, config: FailureConfig):
        self.config = config
        self._rng = np.random.default_rng(0)
        self._case: str | None = None
        self._ghost_offset = 0.0  # [m] ahead of the ego's centre
        self._shifts: dict[str, float] = {}  # vehicle id → [m] along its heading

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._case = None

    def begin_step(self, case: str) -> None:
        """Note the case in force; a newly begun case draws its ghost and shifts."""
        if case == self._case:
            return
        self._case = case
        self._shifts.clear()
        if case == "g":
            self._ghost_offset = float(self._rng.uniform(*self.config.ghost_distance))

    def displace(self, ids: list[str], centres: np.ndarray, headings: np.ndarray,
                 in_lane: np.ndarray, ego: int) -> np.ndarray:
        """Centres with each ego-lane vehicle (not the ego) shifted along its heading."""
        moved = centres.copy()
        s = self.config.position_error
        for i in np.flatnonzero(in_lane):
            if i == ego:
                continue
            shift = self._shifts.get(ids[i])
            if shift is None:
                shift = self._shifts[ids[i]] = float(self._rng.uniform(-s, s))
            moved[i] += shift * headings[i]
        return moved

    def ghost(self, ego_centre: complex, ego_heading: complex) -> complex:
        """The phantom car's centre, ahead of the ego in its lane."""
        return ego_centre + self._ghost_offset * ego_heading

    def dropout(self, mask: np.ndarray) -> np.ndarray:
        """The mask with each cell replaced by road with the dropout probability."""
        hit = self._rng.random(mask.shape) < self.config.dropout_rate
        out = mask.copy()
        out[hit] = ROAD
        return out
