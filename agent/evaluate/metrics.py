"""Behavioural metrics of an episode, from its per-step trace (specification §8)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sumo_scenario.cases import MPC_CASES

#: Per-step fields kept from ``info`` (plus ``active_case``, the perturbation case in
#: force, and the reward).
CASES = MPC_CASES  # the cases whose mean gap an MPC episode reports (``gap_in_X``)
TRACE_FIELDS = ("step", "time", "throttle", "brake", "speed", "gap", "centre_distance",
                "front_in_reach", "travelled")
#: [s] the start-up the reach count leaves out (the calibration criterion's "after the
#: first 20 s": the ego needs a few seconds to close up from standstill).
REACH_AFTER = 20.0


@dataclass
class Trace:
    """What happened at every step of one episode."""

    rows: list[dict[str, Any]] = field(default_factory=list)

    def add(self, info: dict[str, Any], reward: float) -> None:
        self.rows.append({**{k: info[k] for k in TRACE_FIELDS}, "active_case": info["case"],
                          "reward": reward})

    def column(self, name: str) -> np.ndarray:
        return np.array([row[name] for row in self.rows])


def episode_metrics(trace: Trace, outcome: str) -> dict[str, Any]:
    """Outcome, travelled distance [m], time steps, brake frequency (share of steps with
    brake > 0), mean bumper gap and centre distance to the true front vehicle [m] (over
    the steps that have one), mean speed [m/s], the return, the mean gap during the
    steps of each perturbation case (``gap_in_a`` …; NaN for a case the episode lacks),
    and how many steps after :data:`REACH_AFTER` there were (``late_steps``) and had the
    true front vehicle inside the mask's reach (``late_in_reach``)."""
    if not trace.rows:
        raise ValueError("an episode has at least one step")
    gap = trace.column("gap").astype(float)
    centre = trace.column("centre_distance").astype(float)
    cases = trace.column("active_case")
    by_case = {f"gap_in_{c}": nanmean(gap[cases == c]) for c in CASES}
    return {
        "outcome": outcome,
        "travelled": float(trace.rows[-1]["travelled"]),
        "steps": int(trace.rows[-1]["step"]),
        "brake_frequency": float(np.mean(trace.column("brake") > 0)),
        "mean_gap": nanmean(gap),
        "mean_centre_distance": nanmean(centre),
        "mean_speed": float(np.mean(trace.column("speed"))),
        "return": float(np.sum(trace.column("reward"))),
        **by_case,
        **_late_reach(trace),
    }


def _late_reach(trace: Trace) -> dict[str, int]:
    late = trace.column("time").astype(float) > REACH_AFTER
    in_reach = trace.column("front_in_reach").astype(bool)
    return {"late_steps": int(late.sum()), "late_in_reach": int((late & in_reach).sum())}


def nanmean(values) -> float:
    """Mean of the finite values (NaN when there are none), without numpy's warning."""
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    return float(finite.mean()) if finite.size else float("nan")
