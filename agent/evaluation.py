"""Episodes of a policy, acting deterministically or sampled: validation and test."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import pickle
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, get_args

import numpy as np
import torch

from agent.config import Evaluation
from agent.lifetime import WorkerInit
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


#: Entropy mixed with an episode's seed for a sampled policy's noise, so that it is a
#: stream of its own beside the env's (``UncertainPerceptionEnv.reset``).
NOISE_STREAM = 0x5A3D1E

#: ``ExperimentConfig.evaluation``'s values.
EVALUATIONS = get_args(Evaluation)


def model_policy(model, evaluation: str = "deterministic") -> Policy:
    """The policy of an SB3 model as validation and test episodes run it."""
    return evaluation_policy(model.policy, evaluation)


def evaluation_policy(policy, evaluation: str) -> Policy:
    """A trained policy (a model's ``policy``) acting ``deterministic`` or ``sampled``, as
    its learner does it (``agent.learners``)."""
    from agent.learners import learner_of_policy

    if evaluation not in EVALUATIONS:
        raise ValueError(f"evaluation must be one of {EVALUATIONS}, got {evaluation!r}")
    return learner_of_policy(policy).acting(policy, evaluation)


def _mean_action(policy) -> Callable[[np.ndarray], np.ndarray]:
    """``obs -> mean action`` (float32, unclipped) of an SB3 actor-critic policy, for
    this project's policy (:class:`agent.ppo.FixedStdPolicy`) without building the
    action distribution (together half of the cost per step)."""
    mean_of = getattr(policy, "actor_mean", None) or (
        lambda batch: policy.get_distribution(batch).get_actions(deterministic=True))

    def mean(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return mean_of(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0)).numpy()[0]

    return mean


def deterministic_policy(policy) -> Policy:
    """The mean action of an SB3 actor-critic policy for one observation, clipped to the
    action space: what ``model.predict(obs, deterministic=True)`` returns, without its
    input checks."""
    low, high = policy.action_space.low, policy.action_space.high
    mean = _mean_action(policy)

    def act(obs: np.ndarray, info: dict) -> np.ndarray:
        return np.clip(mean(obs), low, high)

    return act


class SampledPolicy:
    """Actions drawn from the policy's own distribution as it trained, clipped to the
    action space: the mean plus Gaussian noise at the fixed std (``exp(log_std)``, the
    exploration std its checkpoint trained with), or for a Beta policy
    (:class:`agent.beta.BetaPolicy`) ``2x − 1`` with ``x ~ Beta(α, β)``. An episode's
    draws come from a generator seeded by its seed (:meth:`reset`), so they are the same
    whichever process runs it, and paired episodes share them."""

    def __init__(self, policy) -> None:
        self._policy = policy
        self._beta = hasattr(policy, "observation_parameters")
        if not self._beta:
            self._mean = _mean_action(policy)
            self._std = policy.log_std.detach().exp().numpy().astype(float)
        self._low, self._high = policy.action_space.low, policy.action_space.high
        self._rng: np.random.Generator | None = None

    def reset(self, seed: int) -> None:
        """Start the draws of the episode with ``seed``."""
        self._rng = np.random.default_rng([NOISE_STREAM, seed])

    def __call__(self, obs: np.ndarray, info: dict) -> np.ndarray:
        if self._rng is None:
            raise RuntimeError("reset(seed) before the first action")
        if self._beta:
            return np.clip(2.0 * self._rng.beta(*self._parameters(obs)) - 1.0,
                           self._low, self._high)
        noise = self._std * self._rng.standard_normal(self._std.shape)
        return np.clip(self._mean(obs) + noise, self._low, self._high)

    def _parameters(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with torch.no_grad():
            alpha, beta = self._policy.observation_parameters(
                torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0))
        return alpha.numpy()[0].astype(float), beta.numpy()[0].astype(float)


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

    :param env_config: the env config dict of the validation episodes
    :param start_method: multiprocessing start method of the worker
    """

    def __init__(self, env_config: dict[str, Any], start_method: str):
        self._pool = cf.ProcessPoolExecutor(max_workers=1,
                                            mp_context=mp.get_context(start_method),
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


def _open_worker_env(env_config: dict[str, Any]) -> None:
    import gymnasium as gym

    import sumo_scenario
    from agent.policy import configure_torch

    global _worker_env
    configure_torch()
    _worker_env = gym.make(sumo_scenario.ENV_ID, config=env_config)


def _validate_in_worker(policy: bytes, seeds: list[int], evaluation: str,
                        ) -> dict[str, float]:
    return validate_policy(_worker_env, evaluation_policy(pickle.loads(policy), evaluation),
                           seeds)
