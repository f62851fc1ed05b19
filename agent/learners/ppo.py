"""The paper's learner: Stable-Baselines3's PPO with this project's policies (the fixed-std
Gaussian of :mod:`agent.learners.gaussian`, the Betas of :mod:`agent.learners.beta`), built by
:mod:`agent.learners.policies`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy

from agent.learners import Learner


class PpoLearner(Learner):
    name = "ppo"

    def make(self, config, env, tensorboard):
        from agent.learners.policies import make_model

        return make_model(config, env, tensorboard)

    def load(self, path: Path | str, config=None, env=None, tensorboard=None
             ) -> BaseAlgorithm:
        from stable_baselines3 import PPO

        from agent.learners import accept_former_modules, exact_parameters
        from agent.learners.lean_rollout import DeferredValuePPO
        from agent.learners.policies import freeze_std

        accept_former_modules()
        algorithm = PPO if config is None else DeferredValuePPO
        with exact_parameters():
            model = algorithm.load(path, env=env, device="cpu", tensorboard_log=tensorboard)
        freeze_std(model, config)
        return model

    def acting(self, policy: Any, evaluation: str):
        from agent.learners.acting import SampledPolicy, deterministic_policy

        return deterministic_policy(policy) if evaluation == "deterministic" else (
            SampledPolicy(policy))

    def save(self, model: BaseAlgorithm, handle) -> None:
        """A model file without a learner's name is PPO's (the same bytes as before
        learners had names); a learner built on this one names itself."""
        if self.name != PpoLearner.name:
            super().save(model, handle)
            return
        model.save(handle)

    def owns(self, policy: Any) -> bool:
        return isinstance(policy, ActorCriticPolicy) and not hasattr(policy, "lstm_actor")
