"""Episodes of a policy (acting as :mod:`agent.learners.acting` says): validation and
test."""

from __future__ import annotations

import concurrent.futures as cf
import pickle
from dataclasses import dataclass
from multiprocessing.context import BaseContext
from typing import Any, Protocol

import numpy as np

from agent.evaluate.metrics import Trace, episode_metrics
from agent.learners import evaluation_policy
from agent.learners.acting import Policy
from agent.lifetime import WorkerInit, portable_errors, worker_context
from sumo_scenario.config import EnvConfig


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


def run_episode(env: EpisodeEnv, policy: Policy, seed: int,
                options: dict[str, Any] | None = None) -> Episode:
    """One episode from ``reset(seed=seed)`` to its end."""
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "reset"):
        policy.reset(seed)
    trace = Trace()
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        trace.add(info, float(reward))
        if terminated or truncated:
            metrics = {**episode_metrics(trace, info["outcome"]),
                       "collision_with": info.get("collision_with") or ""}
            return Episode(seed, metrics, trace, info.get("mpc_schedule", []))


def validate_policy(env: EpisodeEnv, policy: Policy, seeds: list[int]) -> dict[str, float]:
    """Mean return and outcome rates over the episodes with ``seeds``."""
    episodes = [run_episode(env, policy, s) for s in seeds]
    outcomes = [e.metrics["outcome"] for e in episodes]
    return {
        "mean_return": float(np.mean([e.metrics["return"] for e in episodes])),
        "success_rate": outcomes.count("success") / len(outcomes),
        "collision_rate": outcomes.count("collision") / len(outcomes),
    }


class Validator:
    """Validation episodes in a worker process of their own (libsumo holds one simulation
    per process), the policy running there too, so a step costs no round trip.

    :param env_config: the env config of the validation episodes
    :param context: multiprocessing context of the worker (default: every pool's,
        :func:`agent.lifetime.worker_context`)
    """

    def __init__(self, env_config: EnvConfig, context: BaseContext | None = None):
        self._pool = cf.ProcessPoolExecutor(max_workers=1,
                                            mp_context=context or worker_context(),
                                            initializer=WorkerInit(_open_worker_env,
                                                                   env_config))

    def validate(self, policy, seeds: list[int], evaluation: str = "deterministic",
                 ) -> dict[str, float]:
        """:func:`validate_policy` of ``policy`` (an SB3 policy, sent to the worker as a
        pickled copy: plain bytes, not torch's shared-memory tensors) acting as
        ``evaluation`` says (:func:`evaluation_policy`)."""
        return self._pool.submit(_validate_in_worker, pickle.dumps(policy), seeds,
                                 evaluation).result()

    def close(self) -> None:
        self._pool.shutdown(cancel_futures=True)


_worker_env = None


def _open_worker_env(env_config: EnvConfig) -> None:
    from agent.envs import make_env
    from agent.learners.policies import configure_torch

    global _worker_env
    configure_torch()
    _worker_env = make_env(env_config)


@portable_errors
def _validate_in_worker(policy: bytes, seeds: list[int], evaluation: str,
                        ) -> dict[str, float]:
    return validate_policy(_worker_env, evaluation_policy(pickle.loads(policy), evaluation),
                           seeds)
