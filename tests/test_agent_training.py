"""Training on the real env: the exploration std reaches the sampler; runs are repeatable."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from agent.config import ExperimentConfig
from agent.envs import EnvFactory
from agent.learners.policies import ExplorationSchedule, configure_torch, make_model


@pytest.fixture
def tiny() -> ExperimentConfig:
    return ExperimentConfig(
        name="tiny", condition=1, seed=3, total_steps=256, observation_scale=True,
        ppo={"n_steps": 64, "batch_size": 32, "n_epochs": 2}, learner={"learning_rate": 1e-3},
        exploration={"initial": 0.1, "decrement": 0.025, "every": 64, "floor": 0.025},
    )


def test_scheduled_std_is_the_one_the_policy_samples_with(tiny):
    from stable_baselines3.common.vec_env import DummyVecEnv

    configure_torch()
    venv = DummyVecEnv([EnvFactory(tiny.env_config())])
    try:
        model = make_model(tiny, venv, None)
        obs = torch.as_tensor(venv.reset())
        assert _sampled_std(model, obs) == pytest.approx(0.1)
        model.learn(200, callback=ExplorationSchedule(tiny.exploration))
        # 200 steps: three decrements of 0.025 from 0.1, held at the 0.025 floor; the
        # optimizer, having updated the networks, has not moved it
        assert _sampled_std(model, obs) == pytest.approx(0.025)
        # the rollout samples through the policy's forward pass
        with torch.no_grad():
            actions = np.array([model.policy(obs)[0].item() for _ in range(2000)])
            mean = model.policy(obs, deterministic=True)[0].item()
        assert np.std(actions - mean) == pytest.approx(0.025, rel=0.1)
        assert mean == pytest.approx(model.policy.get_distribution(obs).distribution.mean.item())
    finally:
        venv.close()


def _sampled_std(model, obs) -> float:
    with torch.no_grad():
        return float(model.policy.get_distribution(obs).distribution.stddev.mean())


def test_log_std_is_not_trained(tiny):
    from stable_baselines3.common.vec_env import DummyVecEnv

    configure_torch()
    venv = DummyVecEnv([EnvFactory(tiny.env_config())])
    try:
        model = make_model(tiny, venv, None)
        before = [p.detach().clone() for p in model.policy.mlp_extractor.parameters()]
        model.learn(128)
        assert model.policy.log_std.item() == pytest.approx(math.log(0.1))
        after = list(model.policy.mlp_extractor.parameters())
        assert any(not torch.equal(a, b) for a, b in zip(before, after, strict=True))
    finally:
        venv.close()


def test_linear_std_is_set_per_rollout_and_optimizer_reset_clears_moments(tiny):
    from stable_baselines3.common.vec_env import DummyVecEnv

    configure_torch()
    venv = DummyVecEnv([EnvFactory(tiny.env_config(action="pedals"))])
    try:
        smooth = tiny.model_copy(update={"exploration": tiny.exploration.model_copy(
            update={"schedule": "linear", "every": 256})})
        model = make_model(smooth, venv, None)
        assert model.action_space.shape == (2,)
        obs = torch.as_tensor(venv.reset())
        model.learn(128, callback=ExplorationSchedule(smooth.exploration))
        # set at the start of the second 64-step rollout: 0.1 − 0.025·64/256
        assert _sampled_std(model, obs) == pytest.approx(0.09375)
        stepped = tiny.model_copy(update={"exploration": tiny.exploration.model_copy(
            update={"reset_optimizer": True})})
        model = make_model(stepped, venv, None)
        schedule = ExplorationSchedule(stepped.exploration)
        model.learn(64, callback=schedule)  # one rollout, 2 epochs × 2 minibatches
        assert _adam_steps(model) == {4}
        model.learn(1, callback=schedule, reset_num_timesteps=False)  # std drops at 64
        assert _adam_steps(model) == {4}  # counted again from the reset, not 8
    finally:
        venv.close()


def _adam_steps(model) -> set[int]:
    return {int(state["step"]) for state in model.policy.optimizer.state.values()}


def test_learning_rate_schedule_and_target_kl(tiny):
    from stable_baselines3.common.vec_env import DummyVecEnv

    configure_torch()
    venv = DummyVecEnv([EnvFactory(tiny.env_config())])
    try:
        config = tiny.model_copy(update={
            "learner": tiny.learner.model_copy(update={"lr_schedule": "linear"}),
            "ppo": tiny.ppo.model_copy(update={"target_kl": 0.02})})
        model = make_model(config, venv, None)
        assert model.lr_schedule(1.0) == pytest.approx(1e-3)
        assert model.lr_schedule(0.25) == pytest.approx(2.5e-4)
        assert model.target_kl == 0.02
    finally:
        venv.close()
