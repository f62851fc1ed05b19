"""Behavioural metrics of an episode, from its per-step trace (specification §8).

:data:`METRICS` is the one table of the per-episode quantities: each is computed here,
becomes a column of the test tables, and is shown where its ``shown`` says (the
report's metric table, the boxplots), with its label, format and which way is better.
A new metric is its row.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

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


@dataclass(frozen=True)
class Metric:
    """One per-episode quantity of the test tables.

    :param of: computes it from the episode's trace
    :param fmt: how tables format its mean
    :param better: which way is better (None: neither, e.g. the brake frequency)
    :param shown: ``table`` (the report's metric table), ``boxplot`` (the boxplot grid)
    """

    name: str
    label: str
    of: Callable[[Trace], float]
    fmt: str = ".2f"
    better: Literal["higher", "lower"] | None = None
    shown: tuple[str, ...] = ()


def _gap(trace: Trace) -> np.ndarray:
    return trace.column("gap").astype(float)


#: Every per-episode metric, in the test tables' column order.
METRICS: tuple[Metric, ...] = (
    Metric("travelled", "travelled distance [m]", lambda t: float(t.rows[-1]["travelled"]),
           better="higher", shown=("table", "boxplot")),
    Metric("steps", "time steps", lambda t: int(t.rows[-1]["step"]), ".0f",
           shown=("table", "boxplot")),
    Metric("brake_frequency", "brake frequency",
           lambda t: float(np.mean(t.column("brake") > 0)), shown=("table", "boxplot")),
    Metric("mean_gap", "distance to front vehicle [m]", lambda t: nanmean(_gap(t)), ".1f",
           shown=("table", "boxplot")),
    Metric("mean_centre_distance", "centre distance to front vehicle [m]",
           lambda t: nanmean(t.column("centre_distance").astype(float)), ".1f"),
    Metric("mean_speed", "mean speed [m/s]", lambda t: float(np.mean(t.column("speed"))),
           better="higher", shown=("table",)),
    Metric("return", "return", lambda t: float(np.sum(t.column("reward"))), ".1f",
           better="higher", shown=("table",)),
)
#: Each metric by its name.
BY_METRIC = {m.name: m for m in METRICS}


def shown_in(place: str) -> tuple[Metric, ...]:
    """The metrics shown in ``place`` (``table``, ``boxplot``), in table order."""
    return tuple(m for m in METRICS if place in m.shown)


def episode_metrics(trace: Trace, outcome: str) -> dict[str, Any]:
    """Outcome, travelled distance [m], time steps, brake frequency (share of steps with
    brake > 0), mean bumper gap and centre distance to the true front vehicle [m] (over
    the steps that have one), mean speed [m/s], the return, the mean gap during the
    steps of each perturbation case (``gap_in_a`` …; NaN for a case the episode lacks),
    and how many steps after :data:`REACH_AFTER` there were (``late_steps``) and had the
    true front vehicle inside the mask's reach (``late_in_reach``)."""
    if not trace.rows:
        raise ValueError("an episode has at least one step")
    gap = _gap(trace)
    cases = trace.column("active_case")
    by_case = {f"gap_in_{c}": nanmean(gap[cases == c]) for c in CASES}
    return {
        "outcome": outcome,
        **{m.name: m.of(trace) for m in METRICS},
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
