"""Perceptual failures beyond removed vehicles: ghosts, position error, cell dropout.

Each is a perturbation case applied to the perceived mask only: ``g`` draws a phantom
car in the ego lane, ``p`` draws the ego-lane vehicles displaced along their heading,
``x`` turns random cells into road. Draws for g and p are made when the case begins (a
new stretch of the schedule) and held while it lasts; x draws every step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from sumo_scenario import cases as case_table
from sumo_scenario.bev import ROAD
from sumo_scenario.config import FailureConfig


@dataclass(frozen=True)
class Drawables:
    """What ``BevRasterizer.render`` draws: the ego's pose and one rectangle per vehicle
    (index i: vehicle i of the step's states), complex centres and unit headings, half
    lengths and half widths [m]."""

    ego_centre: complex
    ego_heading: complex
    centres: np.ndarray
    headings: np.ndarray
    half_lengths: np.ndarray
    half_widths: np.ndarray

    def args(self) -> tuple:
        """``BevRasterizer.render``'s positional arguments."""
        return (self.ego_centre, self.ego_heading, self.centres, self.headings,
                self.half_lengths, self.half_widths)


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

    def mask(self, case: str, drawn: Drawables, ids: list[str], in_lane: np.ndarray,
             ego: int, render: Callable[[Drawables], np.ndarray]) -> np.ndarray:
        """The mask the agent sees in failure ``case``: its failure applied to what is
        drawn (``render``, the rasteriser) or to the drawn mask (:data:`FAILURES`)."""
        self.begin_step(case)
        failure = FAILURES[case]
        if failure.redraw is not None:
            drawn = failure.redraw(self, drawn, ids, in_lane, ego)
        mask = render(drawn)
        return mask if failure.corrupt is None else failure.corrupt(self, mask)


def _displaced(failures: PerceptionFailures, drawn: Drawables, ids: list[str],
               in_lane: np.ndarray, ego: int) -> Drawables:
    return replace(drawn, centres=failures.displace(ids, drawn.centres, drawn.headings,
                                                    in_lane, ego))


def _with_ghost(failures: PerceptionFailures, drawn: Drawables, ids: list[str],
                in_lane: np.ndarray, ego: int) -> Drawables:
    """``drawn`` and a phantom of the ego's size ahead of it in its lane."""
    return Drawables(drawn.ego_centre, drawn.ego_heading,
                     np.append(drawn.centres, failures.ghost(drawn.ego_centre,
                                                             drawn.ego_heading)),
                     np.append(drawn.headings, drawn.ego_heading),
                     np.append(drawn.half_lengths, drawn.half_lengths[ego]),
                     np.append(drawn.half_widths, drawn.half_widths[ego]))


@dataclass(frozen=True)
class Failure:
    """How one failure case changes perception: ``redraw`` what the mask draws, or
    ``corrupt`` the drawn mask (either may be None)."""

    redraw: Callable[..., Drawables] | None = None
    corrupt: Callable[[PerceptionFailures, np.ndarray], np.ndarray] | None = None


#: Each failure case of the case table (``sumo_scenario.cases``) and what it does.
FAILURES: dict[str, Failure] = {
    "g": Failure(redraw=_with_ghost),
    "p": Failure(redraw=_displaced),
    "x": Failure(corrupt=PerceptionFailures.dropout),
}
if set(FAILURES) != set(case_table.FAILURES):
    raise ImportError(f"the failure cases {sorted(case_table.FAILURES)} of the case table "
                      f"and those failures.py applies {sorted(FAILURES)} differ")
