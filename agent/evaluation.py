"""Deterministic episodes of a policy: validation and test."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from agent.metrics import Trace, episode_metrics

#: ``policy(obs, info) -> action``; learned policies use only ``obs``, the true-state
#: reference driver reads ``info``.
Policy = Callable[[np.ndarray, dict], np.ndarray]


class EpisodeEnv(Protocol):
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict]: ...

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]: ...


@dataclass
class Episode:
    seed: int
    metrics: dict[str, Any]
    trace: Trace
    mpc_schedule: list


def model_policy(model) -> Policy:
    """The deterministic action (the policy mean) of an SB3 model."""
    return lambda obs, info: model.predict(obs, deterministic=True)[0]


def run_episode(env: EpisodeEnv, policy: Policy, seed: int,
                options: dict[str, Any] | None = None) -> Episode:
    """One episode from ``reset(seed=seed)`` to its end."""
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "reset"):
        policy.reset()
    trace = Trace()
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        trace.add(info, float(reward))
        if terminated or truncated:
            return Episode(seed, episode_metrics(trace, info["outcome"]), trace,
                           info.get("mpc_schedule", []))


def validate_policy(env: EpisodeEnv, policy: Policy, seeds: list[int]) -> dict[str, float]:
    """Mean return and outcome rates over deterministic episodes with ``seeds``."""
    episodes = [run_episode(env, policy, s) for s in seeds]
    outcomes = [e.metrics["outcome"] for e in episodes]
    return {
        "mean_return": float(np.mean([e.metrics["return"] for e in episodes])),
        "success_rate": outcomes.count("success") / len(outcomes),
        "collision_rate": outcomes.count("collision") / len(outcomes),
    }
