"""The recurrent learner: ``RecurrentPPO`` from sb3-contrib, an LSTM between the scaled
observation and the paper's actor and critic layers (a deviation from the paper's
single-frame MLP), with the Gaussian's std fixed on the exploration schedule as the
paper's."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import torch
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

from agent.learners import Learner


class FixedStdRecurrentPolicy(RecurrentActorCriticPolicy):
    """sb3-contrib's LSTM actor-critic with the exploration std set from outside
    (``log_std``, kept out of training by :func:`agent.learners.policies.freeze_std`)."""

    def set_exploration_std(self, std: float) -> None:
        with torch.no_grad():
            self.log_std.fill_(math.log(std))


class RecurrentPpoLearner(Learner):
    name = "recurrent_ppo"

    def make(self, config, env, tensorboard):
        from agent.learners.policies import freeze_std, policy_kwargs, ppo_kwargs

        kwargs = {**policy_kwargs(config), **config.recurrent.model_dump()}
        model = RecurrentPPO(FixedStdRecurrentPolicy, env, policy_kwargs=kwargs,
                             tensorboard_log=tensorboard, device="cpu", verbose=0,
                             **ppo_kwargs(config))
        freeze_std(model, config)
        return model

    def load(self, path: Path | str, config=None, env=None, tensorboard=None):
        from agent.learners import accept_former_modules, exact_parameters
        from agent.learners.policies import freeze_std

        accept_former_modules()
        with exact_parameters():
            model = RecurrentPPO.load(path, env=env, device="cpu", tensorboard_log=tensorboard)
        freeze_std(model, config)
        return model

    def acting(self, policy: Any, evaluation: str):
        return RecurrentActing(policy, evaluation)

    def owns(self, policy: Any) -> bool:
        return isinstance(policy, RecurrentActorCriticPolicy)

    def rollout_state(self, model) -> dict[str, Any]:
        return {"lstm_states": model._last_lstm_states}

    def restore_rollout_state(self, model, state: dict[str, Any]) -> None:
        model._last_lstm_states = state["lstm_states"]


class RecurrentActing:
    """A recurrent policy acting through an episode: its LSTM state starts at zero at
    :meth:`reset` and carries from step to step. ``deterministic`` takes the mean
    action; ``sampled`` adds Gaussian noise at the fixed std, drawn from a generator
    seeded by the episode's seed (as :class:`agent.learners.acting.SampledPolicy`)."""

    def __init__(self, policy: RecurrentActorCriticPolicy, evaluation: str) -> None:
        from agent.config import EVALUATIONS

        if evaluation not in EVALUATIONS:
            raise ValueError(f"evaluation must be one of {EVALUATIONS}, got {evaluation!r}")
        self._policy = policy
        self._sampled = evaluation == "sampled"
        self._std = policy.log_std.detach().exp().numpy().astype(float)
        self._low, self._high = policy.action_space.low, policy.action_space.high
        self._states: tuple[torch.Tensor, torch.Tensor] | None = None
        self._rng: np.random.Generator | None = None

    def reset(self, seed: int) -> None:
        """Start the episode with ``seed``: a zero LSTM state and its own draws."""
        from agent.learners.acting import NOISE_STREAM

        shape = self._policy.lstm_hidden_state_shape
        self._states = (torch.zeros(shape), torch.zeros(shape))
        self._rng = np.random.default_rng([NOISE_STREAM, seed])

    def __call__(self, obs: np.ndarray, info: dict) -> np.ndarray:
        if self._states is None or self._rng is None:
            raise RuntimeError("reset(seed) before the first action")
        with torch.no_grad():
            batch = torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0)
            distribution, self._states = self._policy.get_distribution(
                batch, self._states, torch.zeros(1))
            action = distribution.get_actions(deterministic=True).numpy()[0]
        if self._sampled:
            action = action + self._std * self._rng.standard_normal(self._std.shape)
        return np.clip(action, self._low, self._high)
