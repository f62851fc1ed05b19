"""The critic's own values (``env.critic_state``): the progress and time at the end of the
observation, read by the critic and never by the actor."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3.common.vec_env import DummyVecEnv

from agent.config import ExperimentConfig
from agent.envs import EnvFactory
from agent.evaluate.redundancy import uninformed
from agent.evaluate.testing import load_policy
from agent.learners import learner_of, model_policy
from agent.learners.policies import ObservationStatistics, ScaledObservation, configure_torch
from agent.train.training import save_model
from sumo_scenario.config import validate
from sumo_scenario.errors import UserError
from sumo_scenario.spaces import ObservationLayout

SHORT = {"limits": {"t_max": 300, "t_bound": 200}}


def _drive(env, seed: int, steps: int) -> list[tuple[np.ndarray, dict]]:
    """Observations and infos of one episode under a fixed throttle-then-brake pattern."""
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for t in range(steps):
        obs, _, done, truncated, info = env.step(
            np.array([0.8 if (t // 40) % 2 == 0 else -0.3], dtype=np.float32))
        out.append((obs, info))
        if done or truncated:
            break
    return out


@pytest.mark.parametrize("history", [[], [6, 1]])
def test_the_critics_values_end_the_observation_and_leave_the_rest_unchanged(make_env,
                                                                          history):
    config = {"perception": "mpc", "uncertainty_info": True, "history": history, **SHORT}
    env = make_env({**config, "critic_state": True})
    layout = ObservationLayout.of(env.config)
    assert layout.critic_values == slice(layout.size - 2, layout.size)
    assert env.observation_space.shape == (layout.size,)
    assert (env.observation_space.high[-2:] == 1.0).all()
    observations = _drive(env, seed=11, steps=120)
    env.close()  # libsumo: one simulation per process
    plain_env = make_env(config)
    plain_layout = ObservationLayout.of(plain_env.config)
    reference = _drive(plain_env, seed=11, steps=120)
    assert len(observations) == len(reference) > 100
    assert observations[-1][1]["travelled"] > 10.0
    for (obs, info), (plain, _) in zip(observations, reference, strict=True):
        np.testing.assert_array_equal(obs[:-2], plain)  # mask, info, past masks unchanged
        np.testing.assert_array_equal(obs[-2:], np.float32(
            [info["travelled"] / 150.0, info["step"] / 300.0]))
        # what the redundancy probe reads is what the actor reads: no progress, no time
        np.testing.assert_array_equal(uninformed(obs, layout), uninformed(plain, plain_layout))


def _tiny(**changes) -> ExperimentConfig:
    env = changes.pop("env", {**SHORT, "critic_state": True, "history": [6, 1],
                              "action": "signed"})
    return ExperimentConfig(
        name="tiny", condition=3, seed=5, total_steps=256, observation_scale=True, env=env,
        ppo={"n_steps": 64, "batch_size": 32, "n_epochs": 2},
        learner={"net_arch": [32], "normalize_observations": True, "past_mask_features": 8},
        validation={"every_episodes": 1000, "episodes": 1}, **changes)


@pytest.mark.parametrize("policy", ["beta_learned", "gaussian_learned"])
def test_the_actor_never_reads_the_critics_values_and_the_critic_does(tmp_path, policy):
    configure_torch()
    config = _tiny(policy=policy)
    venv = DummyVecEnv([EnvFactory(config.env_config())])
    learner = learner_of(config)
    model = learner.make(config, venv, None)
    model.learn(128, callback=ObservationStatistics())  # trained a little, normalising
    obs = np.stack([venv.reset()[0], *(venv.step(np.array([[0.5]]))[0][0] for _ in range(30))])
    venv.close()
    moved = obs.copy()
    moved[:, -2:] = np.float32([0.9, 0.05])  # another progress and time
    policy_net, act = model.policy, model_policy(model)
    with torch.no_grad():
        np.testing.assert_array_equal(policy_net.numpy_actor()(obs),
                                      policy_net.numpy_actor()(moved))
        assert torch.equal(policy_net.actor_mean(torch.as_tensor(obs)),
                           policy_net.actor_mean(torch.as_tensor(moved)))
        assert not torch.equal(policy_net.predict_values(torch.as_tensor(obs)),
                               policy_net.predict_values(torch.as_tensor(moved)))
    path = tmp_path / "model.zip"
    save_model(learner, model, path)
    loaded = load_policy(str(path), config.env_config())
    for row, other in zip(obs, moved, strict=True):
        assert np.array_equal(act(row, {}), act(other, {}))
        assert np.array_equal(loaded(row, {}), act(row, {}))
        assert np.array_equal(loaded(other, {}), act(row, {}))


def test_the_features_keep_the_critics_values_last_past_the_encoded_masks():
    configure_torch()
    torch.manual_seed(0)
    env_config = _tiny().env_config()
    layout = ObservationLayout.of(env_config)
    space = layout.space(env_config)
    with_critic = ScaledObservation(space, past_features=8, critic_only=2)
    plain_space = type(space)(space.low[:-2], space.high[:-2], dtype=np.float32)
    plain = ScaledObservation(plain_space, past_features=8)
    plain.encoder.load_state_dict(with_critic.encoder.state_dict())
    obs = np.random.default_rng(1).uniform(0, 1, (4, layout.size)).astype(np.float32) * 255
    obs[:, -2:] = np.float32([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, 0.8]])
    with torch.no_grad():
        features = with_critic(torch.as_tensor(obs)).numpy()
        expected = plain(torch.as_tensor(obs[:, :-2])).numpy()
    assert features.shape == (4, with_critic.features_dim)
    np.testing.assert_array_equal(features[:, :-2], expected)
    np.testing.assert_array_equal(features[:, -2:], obs[:, -2:])
    np.testing.assert_allclose(with_critic.numpy_forward()(obs), features, rtol=1e-6,
                               atol=1e-6)


def test_a_recurrent_learner_with_the_critics_values_is_refused():
    with pytest.raises(UserError, match="critic_state"):
        validate(ExperimentConfig, {**_tiny().model_dump(), "algorithm": "recurrent_ppo"})


def test_the_critics_values_are_listed_as_a_deviation_with_their_reason():
    from agent.analyse.deviations import deviations

    rows = {r["key"]: r for r in deviations(_tiny(reasons={"env.critic_state": "Why."}))}
    assert rows["env.critic_state"]["used"] is True
    assert rows["env.critic_state"]["reason"] == "Why."
    plain = _tiny(env={**SHORT, "history": [6, 1], "action": "signed"})
    assert "env.critic_state" not in {r["key"] for r in deviations(plain)}
