"""Perception perturbation: which vehicles the agent does not see, case by case.

Removal is object-level and restricted to the ego lane, except in the blind control,
which removes every vehicle but the ego. Roles are recomputed every step from lane
positions: ``f1`` is the nearest vehicle ahead of the ego, the front vehicles
all those ahead, the rear vehicles all those behind.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numba
import numpy as np

from sumo_scenario.cases import CASE_CODES, HIDES, ONE_HOT_ORDER, hide_flags
from sumo_scenario.config import Case, MpcConfig

__all__ = ["CASE_CODES", "ONE_HOT_ORDER", "hide", "invisible", "one_hot"]
_F1, _BEHIND, _AHEAD, _ALL = (HIDES[k] for k in ("f1", "behind", "ahead", "all"))


def one_hot(case: str) -> np.ndarray:
    """The uncertainty information of ``case`` (one value per case of ``ONE_HOT_ORDER``,
    float32; all zeros for a case without an entry)."""
    vec = np.zeros(len(ONE_HOT_ORDER), dtype=np.float32)
    if case in ONE_HOT_ORDER:
        vec[ONE_HOT_ORDER.index(case)] = 1.0
    return vec


def invisible(case: str, in_ego_lane: np.ndarray, offset: np.ndarray,
              ego_index: int) -> np.ndarray:
    """Which vehicles ``case`` removes from the mask (its row's ``hides`` in
    ``sumo_scenario.cases``: ego-lane vehicles for a–d, every vehicle but the ego in any
    lane for ``blind``).

    :param in_ego_lane: per vehicle, whether it is in the ego's lane
    :param offset: per vehicle, lane position minus the ego's [m] (> 0 ahead)
    :param ego_index: the ego's index in the arrays (never removed)
    :return: boolean array, True where the vehicle is not drawn
    """
    hidden = np.empty(len(offset), dtype=bool)
    hide(hide_flags(case), in_ego_lane, offset, ego_index, hidden)
    return hidden


@numba.njit(cache=True, nogil=True)
def hide(flags: int, in_ego_lane: np.ndarray, lane_pos: np.ndarray, ego: int,
         hidden: np.ndarray) -> int:
    """Write into ``hidden`` which vehicles a case hiding ``flags`` (bits of
    ``sumo_scenario.cases.HIDES``, :func:`~sumo_scenario.cases.hide_flags`) removes, and
    return ``f1`` (:func:`nearest_ahead`).

    :param in_ego_lane: per vehicle, whether (non-zero) it is in the ego's lane
    :param lane_pos: per vehicle, its position along its lane [m] (or already its offset
        from the ego's)
    :param ego: the ego's index (never removed)
    """
    f1 = nearest_ahead(in_ego_lane, lane_pos, ego)
    here = lane_pos[ego]
    for i in range(len(lane_pos)):
        other = in_ego_lane[i] != 0 and i != ego
        ahead = lane_pos[i] - here > 0
        hidden[i] = i != ego and (
            (flags & _ALL) != 0
            or ((flags & _F1) != 0 and i == f1)
            or ((flags & _BEHIND) != 0 and other and not ahead)
            or ((flags & _AHEAD) != 0 and other and ahead))
    return f1


@numba.njit(cache=True, nogil=True)
def nearest_ahead(in_ego_lane: np.ndarray, lane_pos: np.ndarray, ego: int) -> int:
    """The index of ``f1``, the nearest vehicle ahead of the ego in its lane (the first
    of equals), or −1 if there is none.

    :param in_ego_lane: per vehicle, whether (non-zero) it is in the ego's lane
    :param lane_pos: per vehicle, its position along its lane [m]
    :param ego: the ego's index
    """
    best, nearest = np.inf, -1
    here = lane_pos[ego]
    for i in range(len(lane_pos)):
        offset = lane_pos[i] - here
        if in_ego_lane[i] != 0 and 0.0 < offset < best:
            best, nearest = offset, i
    return nearest


@numba.njit(cache=True, nogil=True)
def front_distances(lane_pos: np.ndarray, length: np.ndarray, ego: int,
                    f1: int) -> tuple[float, float]:
    """The bumper gap and the centre distance [m] from the ego to ``f1`` (NaN if −1).

    :param lane_pos: per vehicle, its front bumper's position along its lane [m]
    :param length: per vehicle [m]
    """
    if f1 < 0:
        return np.nan, np.nan
    gap = (lane_pos[f1] - lane_pos[ego]) - length[f1]
    return gap, gap + (length[f1] + length[ego]) / 2


@dataclass(frozen=True)
class Interval:
    """One stretch of an MPC schedule: ``case`` from step ``start`` for ``length`` steps."""

    start: int
    length: int
    case: Case


class MpcSchedule:
    """The perturbation case at each step of an episode.

    A fixed case is a single endless interval; MPC draws (case, length) pairs uniformly
    with replacement, each time the current interval ends, covering ``horizon`` steps.
    """

    def __init__(self, intervals: list[Interval]):
        self.intervals = intervals
        self._starts = np.array([iv.start for iv in intervals])
        self._cursor = 0

    @classmethod
    def fixed(cls, case: Case, horizon: int) -> MpcSchedule:
        return cls([Interval(0, horizon, case)])

    @classmethod
    def draw(cls, config: MpcConfig, rng: np.random.Generator, horizon: int) -> MpcSchedule:
        intervals, start = [], 0
        while start < horizon:
            case = config.cases[rng.integers(len(config.cases))]
            length = int(config.intervals[rng.integers(len(config.intervals))])
            intervals.append(Interval(start, length, case))
            start += length
        return cls(intervals)

    @classmethod
    def from_records(cls, records: list) -> MpcSchedule:
        """Rebuild a schedule from :meth:`records` (e.g. from an earlier episode's info)."""
        intervals = [Interval(int(s), int(n), str(c)) for s, n, c in records]  # type: ignore[arg-type]
        if not intervals or intervals[0].start != 0:
            raise ValueError("an MPC schedule must start at step 0")
        for prev, nxt in itertools.pairwise(intervals):
            if nxt.start != prev.start + prev.length:
                raise ValueError("MPC schedule intervals must be contiguous")
        return cls(intervals)

    def records(self) -> list[tuple[int, int, str]]:
        """(start step, length, case) per interval: plain data for ``info`` and files."""
        return [(iv.start, iv.length, iv.case) for iv in self.intervals]

    def case_at(self, step: int) -> str:
        """The case in force at 0-based ``step``; the last interval extends to the end."""
        current = self.intervals[self._cursor]
        if not current.start <= step < current.start + current.length:
            i = int(np.searchsorted(self._starts, step, side="right")) - 1
            self._cursor = min(max(i, 0), len(self.intervals) - 1)
        return self.intervals[self._cursor].case

    def interval_at(self, step: int) -> int:
        """The index of the interval in force at ``step`` (after :meth:`case_at`)."""
        self.case_at(step)
        return self._cursor
