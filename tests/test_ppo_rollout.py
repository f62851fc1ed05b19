"""The actor-only rollout with deferred critic values computes what SB3's PPO would."""

from __future__ import annotations

import multiprocessing

import numpy as np
import pytest
import torch

from agent.config import ExperimentConfig
from agent.envs import EnvFactory, training_env, vectorize
from agent.learners.gaussian import gaussian_log_prob
from agent.learners.policies import configure_torch, make_model, set_std


@pytest.fixture
def rollout():
    """A model and its first full rollout on the real env (the networks not yet updated)."""
    config = ExperimentConfig(name="rollout", condition=3, seed=5, total_steps=128,
                              observation_scale=True, ppo={"n_steps": 128, "batch_size": 32})
    configure_torch()
    venv = training_env(config.env_config(), 1, config.seed)
    model = make_model(config, venv, None)
    _, callback = model._setup_learn(128, None)
    assert model.collect_rollouts(venv, callback, model.rollout_buffer, 128)
    yield model, model.rollout_buffer
    venv.close()


def test_values_are_the_critics_values_of_the_rollout(rollout):
    model, buffer = rollout
    obs = torch.as_tensor(buffer.observations.reshape(128, -1))
    with torch.no_grad():
        expected = model.policy.predict_values(obs).numpy().reshape(128, 1)
    assert not np.isnan(buffer.values).any()
    np.testing.assert_allclose(buffer.values, expected, rtol=1e-5, atol=1e-5)


def test_log_probs_are_the_distributions_log_probs(rollout):
    model, buffer = rollout
    obs = torch.as_tensor(buffer.observations.reshape(128, -1))
    actions = torch.as_tensor(buffer.actions.reshape(128, -1))
    with torch.no_grad():
        _, log_prob, _ = model.policy.evaluate_actions(obs, actions)
    np.testing.assert_allclose(buffer.log_probs.reshape(-1), log_prob.numpy(), rtol=1e-5,
                               atol=1e-5)


def test_advantages_are_gae_of_the_filled_values(rollout):
    """Generalised advantage estimation written out here, on the buffer's values."""
    model, buffer = rollout
    gamma, lam = model.gamma, model.gae_lambda
    values, rewards = buffer.values[:, 0], buffer.rewards[:, 0]
    starts = buffer.episode_starts[:, 0]
    with torch.no_grad():
        last_value = model.policy.predict_values(
            torch.as_tensor(model._last_obs)).item()
    last_start = float(model._last_episode_starts[0])
    advantages = np.zeros(128)
    running = 0.0
    for t in reversed(range(128)):
        next_value = last_value if t == 127 else values[t + 1]
        next_live = 1.0 - (last_start if t == 127 else starts[t + 1])
        delta = rewards[t] + gamma * next_value * next_live - values[t]
        running = delta + gamma * lam * next_live * running
        advantages[t] = running
    np.testing.assert_allclose(buffer.advantages[:, 0], advantages, rtol=1e-4, atol=1e-3)
    np.testing.assert_allclose(buffer.returns[:, 0], advantages + values, rtol=1e-4, atol=1e-3)


def test_gaussian_log_prob_matches_torch():
    mean, log_std = torch.tensor([[0.3], [-0.2]]), torch.tensor([-2.0])
    actions = torch.tensor([[0.25], [0.1]])
    expected = torch.distributions.Normal(mean, log_std.exp()).log_prob(actions).sum(-1)
    torch.testing.assert_close(gaussian_log_prob(actions, mean, log_std), expected)


def test_envs_in_worker_processes_train_too():
    """More than one env: each SUMO in a worker process, the same PPO."""
    config = ExperimentConfig(name="sub", condition=1, seed=2, total_steps=128, n_envs=2,
                              ppo={"n_steps": 64, "batch_size": 64, "n_epochs": 1})
    configure_torch()
    venv = training_env(config.env_config(), 2, config.seed)
    try:
        model = make_model(config, venv, None)
        model.learn(128)
        assert model.num_timesteps == 128
        assert not np.isnan(model.rollout_buffer.values).any()
    finally:
        venv.close()



def test_the_lean_rollout_step_computes_what_sb3s_layers_compute(rollout):
    """The actor's mean through the layers' ``forward`` and the cached ``exp(±log_std)``
    equal SB3's modules called as usual, bit for bit, before and after the std changes."""
    model, buffer = rollout
    policy = model.policy
    obs = torch.as_tensor(buffer.observations.reshape(128, -1)[:16])
    for std in (None, 0.05):
        if std is not None:
            set_std(model, std)
        with torch.no_grad():
            features = policy.extract_features(obs, policy.pi_features_extractor)
            expected_mean = policy.action_net(policy.mlp_extractor.forward_actor(features))
            torch.manual_seed(3)
            actions, _, log_prob = policy(obs)
            torch.manual_seed(3)
            noise = policy.log_std.exp() * torch.randn_like(expected_mean)
        assert torch.equal(policy.actor_mean(obs), expected_mean)
        assert torch.equal(actions, expected_mean + noise)
        assert torch.equal(log_prob, gaussian_log_prob(actions, expected_mean, policy.log_std))


def test_the_test_protocols_policy_acts_as_sb3s_deterministic_predict(rollout):
    """``deterministic_policy`` (the actor's mean, clipped) gives what
    ``model.predict(obs, deterministic=True)`` gives, bit for bit, for this project's
    policy and through SB3's distribution for any other actor-critic policy."""
    import copy

    from stable_baselines3.common.policies import ActorCriticPolicy

    from agent.learners.acting import deterministic_policy

    model, buffer = rollout
    observations = buffer.observations.reshape(128, -1)[:32]
    policy = copy.deepcopy(model.policy)
    with torch.no_grad():  # half the means beyond the action space, to be clipped
        means = policy.actor_mean(torch.as_tensor(observations))[:, 0]
        policy.action_net.bias += 1.0 - means.median()
    plain = ActorCriticPolicy(model.observation_space, model.action_space, lambda _: 1e-3)
    clipped = 0
    for p in (policy, plain):
        act = deterministic_policy(p)
        for obs in observations:
            action = act(obs, {})
            assert np.array_equal(action, p.predict(obs, deterministic=True)[0])
            clipped += int((action == 1.0).any())
    assert 0 < clipped < 2 * len(observations)


def test_a_sampled_policy_adds_the_checkpoints_own_noise_seeded_by_the_episode(rollout):
    """``SampledPolicy``: the mean plus noise of the policy's std, clipped; the same
    episode seed draws the same noise, another seed other noise."""
    import copy

    from agent.learners import evaluation_policy
    from agent.learners.acting import SampledPolicy, deterministic_policy

    model, buffer = rollout
    observations = buffer.observations.reshape(128, -1)
    policy = copy.deepcopy(model.policy)
    set_std_of(policy, 0.05)
    mean = deterministic_policy(policy)
    sampled = evaluation_policy(policy, "sampled")
    assert isinstance(sampled, SampledPolicy)

    def actions(seed: int) -> np.ndarray:
        sampled.reset(seed)
        return np.array([sampled(obs, {}) for obs in observations])

    first = actions(7)
    assert np.array_equal(first, actions(7))
    assert not np.array_equal(first, actions(8))
    means = np.array([mean(obs, {}) for obs in observations])
    inside = (np.abs(first) < 1.0) & (np.abs(means) < 0.9)
    noise = (first - means)[inside]
    assert len(noise) > 50 and 0.035 < noise.std() < 0.065  # std 0.05
    assert np.all(np.abs(first) <= 1.0)
    with pytest.raises(ValueError, match="evaluation"):
        evaluation_policy(policy, "greedy")


def set_std_of(policy, std: float) -> None:
    with torch.no_grad():
        policy.log_std.fill_(np.log(std))


def test_validation_in_its_worker_acts_as_the_experiment_says():
    """The validator's episodes: sampled ones are reproducible and not the deterministic
    ones (the sampled policy's noise reaches the worker)."""
    from agent.evaluate.episodes import Validator

    config = ExperimentConfig(name="v", condition=1, seed=3, total_steps=128,
                              env={"limits": {"t_max": 60, "t_bound": 30}})
    configure_torch()
    venv = vectorize([EnvFactory(config.env_config())], config.seed)
    model = make_model(config, venv, None)
    venv.close()
    set_std_of(model.policy, 0.5)
    validator = Validator(config.env_config(), multiprocessing.get_context("spawn"))
    try:
        runs = [validator.validate(model.policy, [1, 2], mode)
                for mode in ("sampled", "sampled", "deterministic")]
    finally:
        validator.close()
    assert runs[0] == runs[1]
    assert runs[0]["mean_return"] != runs[2]["mean_return"]


def test_a_replayed_episode_continues_exactly_as_the_recorded_one():
    """EpisodeRecorder: a fresh env replaying a record (seedless reset drawn from the
    env's RNG, then the actions) gives the same next steps and the same next episode."""
    from agent.envs import EnvFactory

    factory = EnvFactory({"condition": 3, "action": "pedals"}, restart=True)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (200, 2)).astype(np.float32)

    def run(env, start: int, stop: int) -> list:
        out = []
        for action in actions[start:stop]:
            obs, reward, terminated, truncated, info = env.step(action)
            out.append((obs, reward, info["episode_seed"]))
            if terminated or truncated:
                obs, info = env.reset()
                out.append((obs, None, info["episode_seed"]))
        return out

    first = factory()
    first.reset(seed=4)
    for _ in range(3):  # two episodes in: the current one began with a seedless reset
        first.step(actions[0])
    first.reset()
    run(first, 0, 40)
    record = first.get_wrapper_attr("episode_record")()
    expected = [*run(first, 40, 200), first.reset()[1]["episode_seed"]]
    first.close()
    second = factory()
    second.get_wrapper_attr("replay_episode")(record)
    got = [*run(second, 40, 200), second.reset()[1]["episode_seed"]]
    second.close()
    assert len(got) == len(expected)
    for (o1, r1, s1), (o2, r2, s2) in zip(got[:-1], expected[:-1], strict=True):
        assert np.array_equal(o1, o2) and r1 == r2 and s1 == s2
    assert got[-1] == expected[-1]


class _TimeLimitedFactory:
    """Training envs whose episodes are cut (truncated) after ``steps`` steps."""

    def __init__(self, config: dict, steps: int):
        self.factory, self.steps = EnvFactory(config, restart=True), steps

    def __call__(self):
        import gymnasium as gym

        return gym.wrappers.TimeLimit(self.factory(), max_episode_steps=self.steps)


def _sb3_rollout(model, env, callback, buffer, n_rollout_steps) -> bool:
    """The reference: SB3's own ``collect_rollouts`` (acting through
    ``FixedStdPolicy.forward``, one step at a time), then the critic's values."""
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    from agent.learners.lean_rollout import fill_values

    complete = OnPolicyAlgorithm.collect_rollouts(model, env, callback, buffer, n_rollout_steps)
    fill_values(model.policy, buffer)
    with torch.no_grad():
        last = model.policy.predict_values(torch.as_tensor(model._last_obs))
    buffer.compute_returns_and_advantage(last_values=last, dones=model._last_episode_starts)
    return complete


#: Three rollouts and updates with two-pedal actions, truncated episodes (their rewards
#: bootstrapped) and the std lowered mid-rollout.
LEAN = ExperimentConfig(name="lean", condition=3, seed=7, total_steps=384,
                        env={"action": "pedals"},
                        exploration={"every": 100, "schedule": "steps"},
                        ppo={"n_steps": 128, "batch_size": 64, "n_epochs": 2})


def _train_lean(loop: str, config: ExperimentConfig = LEAN) -> dict[str, np.ndarray]:
    """The last rollout buffer's arrays and the trained parameters after ``config``'s
    training with the rollout loop ``loop``: ``sb3`` (SB3's own, the critic's values
    filled in afterwards), ``sb3 whole`` (SB3's own as it is, values and log-probabilities
    at every step), ``torch`` (the lean loop acting through torch's layers) or ``numpy``
    (the lean loop as it trains)."""
    import types

    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    from agent.learners.policies import ExplorationSchedule

    configure_torch()
    venv = vectorize([_TimeLimitedFactory(config.env_config(), 50)], config.seed)
    model = make_model(config, venv, None)
    if loop == "sb3":
        model.collect_rollouts = types.MethodType(_sb3_rollout, model)
    if loop == "sb3 whole":
        model.collect_rollouts = types.MethodType(OnPolicyAlgorithm.collect_rollouts, model)
    model.numpy_acting = loop == "numpy"
    model.learn(config.total_steps, callback=ExplorationSchedule(config.exploration))
    buffer = model.rollout_buffer
    venv.close()
    return {
        **{name: getattr(buffer, name).copy() for name in (
            "observations", "actions", "rewards", "episode_starts", "values",
            "log_probs", "advantages", "returns")},
        **{f"param {k}": v.detach().numpy().copy()
           for k, v in model.policy.state_dict().items()},
    }


def test_the_lean_rollout_loop_trains_exactly_as_sb3s_loop():
    """Acting through torch's layers, the lean loop's buffer and the trained parameters
    equal, bit for bit, those of SB3's loop."""
    from agent.learners.policies import exploration_std

    lean, sb3 = _train_lean("torch"), _train_lean("sb3")
    stds = {exploration_std(LEAN.exploration, t) for t in range(256, 384)}
    assert len(stds) == 2  # the std changed within the last rollout
    assert sb3["episode_starts"].sum() >= 2  # episodes ended (truncated) in it
    for name in sb3:
        assert np.array_equal(lean[name], sb3[name]), name


def test_acting_through_numpy_trains_as_torch_up_to_rounding():
    """The loop as it trains (the actor's numpy copy) gives the torch-acting loop's
    buffer and parameters up to float32 rounding: the same draws, the same algorithm."""
    numpy_run, torch_run = _train_lean("numpy"), _train_lean("torch")
    assert np.array_equal(numpy_run["episode_starts"], torch_run["episode_starts"])
    for name in torch_run:
        np.testing.assert_allclose(numpy_run[name], torch_run[name], rtol=1e-4, atol=1e-5,
                                   err_msg=name)


@pytest.mark.parametrize("overrides", [
    {},
    {"env": {"history": [6, 1]}, "learner": {"past_mask_features": 8, "activation": "relu"},
     "observation_scale": True},
    {"env": {"history": [3]}, "observation_scale": True},
], ids=["one frame", "past masks encoded, relu, scaled", "past masks whole, scaled"])
def test_the_numpy_actor_computes_the_actors_mean(overrides):
    """``FixedStdPolicy.numpy_actor`` equals ``actor_mean`` up to float32 rounding on
    observations of the env's range, for each observation layout and activation."""
    config = ExperimentConfig(name="numpy", condition=3, seed=1, total_steps=64,
                              ppo={"n_steps": 64, **overrides.pop("ppo", {})}, **overrides)
    venv = training_env(config.env_config(), 1, config.seed)
    model = make_model(config, venv, None)
    venv.close()
    space = model.observation_space
    rng = np.random.default_rng(0)
    with torch.no_grad():  # biases away from their initial zeros
        for parameter in model.policy.parameters():
            parameter += 0.05 * torch.as_tensor(rng.standard_normal(parameter.shape),
                                                dtype=torch.float32)
    obs = rng.uniform(space.low, np.minimum(space.high, 255.0), (8, *space.shape)
                      ).astype(np.float32)
    with torch.no_grad():
        expected = model.policy.actor_mean(torch.as_tensor(obs)).numpy()
    got = model.policy.numpy_actor()(obs)
    assert got.dtype == np.float32 and got.shape == expected.shape
    np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-6)
    assert not np.array_equal(got[0], got[1])


#: :data:`LEAN`'s training with the Betas on the signed axis.
BETAS = {policy: ExperimentConfig(**{**LEAN.model_dump(exclude={"env"}), "policy": policy,
                                     "env": {"action": "signed"}})
         for policy in ("beta", "beta_learned")}


#: The rounding of a Beta's float32 log-density at the schedule's floor (concentration
#: 1,599): it subtracts log-gamma values near 10⁴, whose float32 spacing is 2⁻¹⁰, and
#: torch's batched and one-at-a-time log-gamma differ by that spacing.
LOG_DENSITY_ULP = 2.0 ** -10


@pytest.mark.parametrize("policy", sorted(BETAS))
def test_the_beta_rolls_out_as_sb3s_loop_up_to_rounding(policy):
    """The lean loop with a Beta (through torch's layers, and through numpy as it
    trains) gives SB3's own loop's buffer and parameters up to float32 rounding: the same
    draws, the same episodes, the same algorithm."""
    config = BETAS[policy]
    assert config.env_config().action == "signed" and config.ppo == LEAN.ppo
    sb3 = _train_lean("sb3 whole", config)
    assert sb3["episode_starts"].sum() >= 2  # episodes ended (truncated) in the last rollout
    for loop in ("torch", "numpy"):
        lean = _train_lean(loop, config)
        assert np.array_equal(lean["episode_starts"], sb3["episode_starts"]), loop
        for name in sb3:
            np.testing.assert_allclose(lean[name], sb3[name], rtol=1e-4,
                                       atol=LOG_DENSITY_ULP if name == "log_probs" else 1e-5,
                                       err_msg=f"{loop}: {name}")


@pytest.mark.parametrize("policy", sorted(BETAS))
def test_the_beta_numpy_actor_gives_the_torch_actors_parameters(policy):
    """``BetaPolicy.numpy_actor`` and ``output_parameters`` give the (α, β) of
    ``observation_parameters`` up to float32 rounding."""
    config = BETAS[policy]
    venv = training_env(config.env_config(), 1, config.seed)
    model = make_model(config, venv, None)
    venv.close()
    space = model.observation_space
    rng = np.random.default_rng(1)
    with torch.no_grad():
        for parameter in model.policy.parameters():
            parameter += 0.05 * torch.as_tensor(rng.standard_normal(parameter.shape),
                                                dtype=torch.float32)
        obs = rng.uniform(space.low, np.minimum(space.high, 255.0), (8, *space.shape)
                          ).astype(np.float32)
        expected = model.policy.observation_parameters(torch.as_tensor(obs))
        got = model.policy.output_parameters(torch.from_numpy(model.policy.numpy_actor()(obs)))
    for g, e in zip(got, expected, strict=True):
        np.testing.assert_allclose(g.numpy(), e.numpy(), rtol=1e-5, atol=1e-6)
    assert not np.array_equal(got[0][0], got[0][1])


@pytest.mark.parametrize("policy", sorted(BETAS))
def test_the_beta_rollouts_numpy_concentrations_are_torchs_bit_for_bit(policy):
    """``BetaPolicy.numpy_concentrations`` (a rollout step's (α, β), torch's activation
    and numpy's arithmetic) equals ``output_parameters`` stacked (α, β) last, exactly."""
    config = BETAS[policy]
    venv = training_env(config.env_config(), 1, config.seed)
    model = make_model(config, venv, None)
    venv.close()
    rng = np.random.default_rng(2)
    out = rng.normal(0.0, 3.0, (64, model.policy.action_net.out_features)).astype(np.float32)
    with torch.no_grad():
        expected = torch.stack(model.policy.output_parameters(torch.from_numpy(out)), dim=-1)
    got = model.policy.numpy_concentrations(out)
    assert got.dtype == np.float32 and got.flags.c_contiguous
    assert np.array_equal(got, expected.numpy())


def _train_entropy_gradient(monkeypatch, ent_coef: float, forced: bool | None
                            ) -> dict[str, np.ndarray]:
    """:func:`_train_lean` of the learned Beta with ``ent_coef``; ``forced``: the entropy
    differentiated (True) or not (False) whatever the coefficient (None: as it trains)."""
    from agent.learners.beta import BetaPolicy

    if forced is not None:
        original = BetaPolicy.set_entropy_gradient
        monkeypatch.setattr(BetaPolicy, "set_entropy_gradient",
                            lambda self, on: original(self, forced))
    config = BETAS["beta_learned"]
    config = config.model_copy(update={"ppo": config.ppo.model_copy(
        update={"ent_coef": ent_coef})})
    try:
        return _train_lean("numpy", config)
    finally:
        monkeypatch.undo()


def test_an_entropy_of_weight_zero_is_not_differentiated_and_trains_the_same(monkeypatch):
    """With ``ent_coef`` 0 the Beta's update leaves the entropy out of the gradient and
    trains exactly as differentiating it (its gradient is zeros); with a weight it is
    differentiated, and leaving it out would train differently."""
    assert all(np.array_equal(a, b) for a, b in zip(
        _train_entropy_gradient(monkeypatch, 0.0, None).values(),
        _train_entropy_gradient(monkeypatch, 0.0, True).values(), strict=True))
    weighted = _train_entropy_gradient(monkeypatch, 0.01, None)
    assert all(np.array_equal(a, b) for a, b in zip(
        weighted.values(), _train_entropy_gradient(monkeypatch, 0.01, True).values(),
        strict=True))
    without = _train_entropy_gradient(monkeypatch, 0.01, False)
    assert not all(np.array_equal(weighted[k], without[k]) for k in weighted
                   if k.startswith("param"))
