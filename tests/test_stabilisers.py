"""The training stabilisers on the real env: a learned std, observation and reward
normalisation, the learning-rate schedule and target_kl, and the per-update table."""

from __future__ import annotations

import io
import math
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch

from agent.config import ExperimentConfig
from agent.envs import EnvFactory
from agent.evaluate.testing import load_policy
from agent.learners import learner_of, model_policy
from agent.learners.policies import ObservationStatistics, configure_torch
from agent.train.training import save_model, train
from sumo_scenario.errors import UserError

SHORT = {"limits": {"t_max": 40, "t_bound": 20}}  # episodes that end inside a rollout


def _tiny(**changes) -> ExperimentConfig:
    ppo = {"n_steps": 64, "batch_size": 32, "n_epochs": 2, **changes.pop("ppo", {})}
    learner = {"learning_rate": 1e-3, "net_arch": [32], **changes.pop("learner", {})}
    return ExperimentConfig(name="tiny", condition=1, seed=3, total_steps=256,
                            observation_scale=True, env=SHORT, ppo=ppo, learner=learner,
                            validation={"every_episodes": 1000, "episodes": 1,
                                        **changes.pop("validation", {})}, **changes)


@pytest.fixture
def venv():
    from stable_baselines3.common.vec_env import DummyVecEnv

    configure_torch()
    env = DummyVecEnv([EnvFactory(_tiny().env_config())])
    yield env
    env.close()


def test_a_learned_std_trains_and_the_paper_std_does_not(venv):
    for policy, trained in (("gaussian_learned", True), ("gaussian", False)):
        config = _tiny(policy=policy, exploration={"initial": 0.3})
        assert learner_of(config).uses_schedule(config) is not trained
        model = learner_of(config).make(config, venv, None)
        model.learn(128)
        moved = model.policy.log_std.item() != pytest.approx(math.log(0.3), abs=1e-7)
        assert moved is trained, policy
        # the rollout samples with the std as trained (the fused Adam moves log_std
        # without bumping its version: the rollout's cache must notice all the same)
        with torch.no_grad():
            assert torch.equal(model.policy.std_and_inverse()[0], model.policy.log_std.exp())


def test_normalisation_statistics_travel_with_the_model(venv, tmp_path):
    config = _tiny(learner={"normalize_observations": True})
    learner = learner_of(config)
    model = learner.make(config, venv, None)
    model.learn(192, callback=ObservationStatistics())  # three rollouts, two merges
    extractor = model.policy.features_extractor
    assert float(extractor.obs_count) == 128
    assert np.abs(extractor.obs_mean.numpy()).max() > 0
    obs = np.stack([venv.reset()[0], *(venv.step(np.array([[0.5]]))[0][0] for _ in range(20))])
    # the rollout's numpy actor normalises as the torch policy does
    numpy_mean = model.policy.numpy_actor()(obs)
    with torch.no_grad():
        torch_mean = model.policy.actor_mean(torch.as_tensor(obs)).numpy()
    np.testing.assert_allclose(numpy_mean, torch_mean, rtol=1e-5, atol=1e-6)
    before = model_policy(model)
    path = tmp_path / "model.zip"
    save_model(learner, model, path)
    after = load_policy(str(path), config.env_config())
    for row in obs:
        assert np.array_equal(before(row, {}), after(row, {}))
    # normalised differently from a policy without the statistics
    plain = torch.as_tensor(obs) * extractor.scale
    assert not torch.allclose(extractor(torch.as_tensor(obs)), plain)
    # a model file without its statistics is refused, not acted with mean 0 and var 1
    stripped = tmp_path / "stripped.zip"
    _copy_without_statistics(path, stripped)
    with pytest.raises(UserError, match="not a readable model"):
        load_policy(str(stripped), config.env_config())


def _copy_without_statistics(source: Path, target: Path) -> None:
    """``source``'s model file with the normalisation statistics left out of its policy."""
    with zipfile.ZipFile(source) as original, zipfile.ZipFile(target, "w") as copy:
        for item in original.namelist():
            data = original.read(item)
            if item == "policy.pth":
                state = torch.load(io.BytesIO(data), weights_only=True)
                buffer = io.BytesIO()
                torch.save({k: v for k, v in state.items() if "obs_" not in k}, buffer)
                data = buffer.getvalue()
            copy.writestr(item, data)


def test_kl_limit_stops_epochs_early_and_the_rate_decays_to_zero(tmp_path):
    config = _tiny(ppo={"n_epochs": 10, "target_kl": 1e-9}, learner={"lr_schedule": "linear"})
    train(config, tmp_path / "run")
    updates = pd.read_parquet(tmp_path / "run" / "updates.parquet")
    assert list(updates["update"]) == [1, 2, 3, 4]  # 256 steps in rollouts of 64
    # stopped in the first of ten epochs; the last update, at rate 0, moves nothing
    assert list(updates["epochs"]) == [1, 1, 1, 10]
    assert updates["learning_rate"].iloc[0] == pytest.approx(1e-3 * 0.75)
    assert updates["learning_rate"].iloc[-1] == 0.0
    assert np.isfinite(updates[["approx_kl", "clip_fraction", "std", "explained_variance",
                                "value_loss", "grad_norm"]].to_numpy()).all()
    assert (updates["grad_norm_max"] >= updates["grad_norm"]).all()
    unlimited = _tiny(ppo={"n_epochs": 3})
    train(unlimited, tmp_path / "plain")
    assert (pd.read_parquet(tmp_path / "plain" / "updates.parquet")["epochs"] == 3).all()


def test_normalised_rewards_train_but_the_tables_keep_the_envs_rewards(tmp_path):
    runs = {}
    for name, normalize in (("raw", False), ("scaled", True)):
        train(_tiny(learner={"normalize_rewards": normalize}), tmp_path / name)
        runs[name] = pd.read_parquet(tmp_path / name / "train_episodes.parquet")
    # the same policy acts until the first update: its episodes are the same
    first = {name: rows[rows["timesteps"] <= 64] for name, rows in runs.items()}
    assert len(first["raw"]) >= 1
    pd.testing.assert_frame_equal(first["raw"], first["scaled"], check_exact=True)
    assert not runs["raw"].equals(runs["scaled"])  # the updates differ


class _Replay(gym.Env):
    """Replays a recorded stream of the real env's rewards and ends."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, steps: list[tuple[float, bool]]):
        self._steps, self._at = steps, 0

    def reset(self, seed=None, options=None):
        return np.zeros(1, np.float32), {}

    def step(self, action):
        reward, done = self._steps[self._at]
        self._at += 1
        return np.full(1, self._at, np.float32), reward, done, False, {}


def test_the_reward_scaling_is_sb3s_vecnormalize_bit_for_bit():
    """The lean reward scaling gives VecNormalize's rewards, original rewards, return
    statistics and returns, bit for bit, on the real env's rewards (ends included)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from agent.envs import InProcessVecEnv, vectorize
    from agent.train.rewards import RewardScaling

    real = vectorize([EnvFactory(_tiny().env_config())], 4)
    real.reset()
    steps = []
    shape = (150, 1, *real.action_space.shape)
    for action in np.random.default_rng(0).uniform(-1, 1, shape).astype(np.float32):
        _, reward, done, _ = real.step(action)
        steps.append((float(reward[0]), bool(done[0])))
    real.close()
    sb3 = VecNormalize(InProcessVecEnv([lambda: _Replay(steps)]), norm_obs=False,
                       norm_reward=True, clip_reward=1.0, gamma=0.99)
    lean = RewardScaling(InProcessVecEnv([lambda: _Replay(steps)]), clip_reward=1.0, gamma=0.99)
    for venv in (sb3, lean):
        venv.reset()
    clipped = 0
    for _ in steps:
        action = np.zeros((1, 1), np.float32)
        (obs_a, rew_a, done_a, _), (obs_b, rew_b, done_b, _) = sb3.step(action), lean.step(action)
        assert np.array_equal(obs_a, obs_b) and np.array_equal(done_a, done_b)
        assert np.array_equal(rew_a, rew_b) and rew_a.dtype == rew_b.dtype
        assert np.array_equal(sb3.get_original_reward(), lean.get_original_reward())
        for name in ("mean", "var", "count"):
            assert getattr(sb3.ret_rms, name) == getattr(lean.ret_rms, name), name
        assert np.array_equal(sb3.returns, lean.returns)
        clipped += int(abs(rew_a[0]) == 1.0)
    assert sum(done for _, done in steps) >= 2 and clipped >= 1  # ends, and the clip bit
    assert len({reward for reward, _ in steps}) > 10


def test_the_selection_validates_its_candidates_on_episodes_of_their_own(tmp_path):
    """``validation.selection_episodes``: the candidates (here the final policy too) are
    validated on held-out episodes, not on those the periodic validations chose by."""
    from agent.config import ValidationConfig
    from agent.evaluate.episodes import Validator
    from agent.tables import read_json
    from agent.train.selection import FINAL
    from agent.train.training import selection_seeds, validation_seeds

    plain = _tiny()
    assert selection_seeds(plain) == validation_seeds(plain)  # the paper's rule
    config = _tiny(validation={"include_final": True, "selection_episodes": 2})
    assert selection_seeds(config) == [150_000, 150_001]
    train(config, tmp_path / "run")
    selection = read_json(tmp_path / "run" / "selection.json")
    assert selection["seeds"] == [150_000, 2]
    final = next(c for c in selection["candidates"] if c["episode"] == FINAL)
    validator = Validator(config.env_config())
    try:
        final_model = learner_of(config).load(tmp_path / "run" / "final.zip")
        again = validator.validate(final_model.policy, [150_000, 150_001], config.evaluation)
    finally:
        validator.close()
    assert final["validation"] == again
    with pytest.raises(ValueError, match=r"selection_seed: .* overlap"):
        ValidationConfig(seed=150_000, episodes=5, selection_episodes=3)
    ValidationConfig(seed=100_000, episodes=20, selection_episodes=60)
