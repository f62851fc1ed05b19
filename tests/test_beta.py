"""The signed Beta distribution against scipy.stats.beta, and the Beta policy's actions."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from scipy import stats

from agent.learners.beta import (
    SignedBetaDistribution,
    centre_std,
    concentration_for_std,
)

ALPHA = torch.tensor([[0.7], [2.0], [45.0], [5.0]])
BETA = torch.tensor([[0.9], [3.5], [54.0], [1.2]])


def _dist() -> SignedBetaDistribution:
    return SignedBetaDistribution(1).proba_distribution(ALPHA, BETA)


def test_log_prob_is_scipys_on_the_signed_axis() -> None:
    actions = torch.tensor([[-0.8], [0.1], [-0.05], [0.9]])
    got = _dist().log_prob(actions).numpy()
    x = (actions.numpy()[:, 0] + 1) / 2
    want = stats.beta(ALPHA.numpy()[:, 0], BETA.numpy()[:, 0]).logpdf(x) - math.log(2)
    np.testing.assert_allclose(got, want, rtol=1e-5)


def test_entropy_is_scipys_plus_log_2() -> None:
    want = stats.beta(ALPHA.numpy()[:, 0], BETA.numpy()[:, 0]).entropy() + math.log(2)
    np.testing.assert_allclose(_dist().entropy().numpy(), want, rtol=1e-5, atol=1e-4)


def test_deterministic_action_is_the_mean() -> None:
    want = 2 * stats.beta(ALPHA.numpy()[:, 0], BETA.numpy()[:, 0]).mean() - 1
    dist = _dist()
    np.testing.assert_allclose(dist.get_actions(deterministic=True).numpy()[:, 0], want,
                               rtol=1e-6)
    np.testing.assert_allclose(dist.mode().numpy()[:, 0], want, rtol=1e-6)


def test_samples_have_scipys_moments_and_stay_on_the_axis() -> None:
    torch.manual_seed(0)
    alpha, beta = torch.full((200_000, 1), 2.0), torch.full((200_000, 1), 3.5)
    samples = SignedBetaDistribution(1).proba_distribution(alpha, beta).sample().numpy()
    ref = stats.beta(2.0, 3.5)
    assert samples.min() >= -1 and samples.max() <= 1
    assert abs(samples.mean() - (2 * ref.mean() - 1)) < 0.005
    assert abs(samples.std() - 2 * ref.std()) < 0.005


@pytest.mark.parametrize("std", [0.1, 0.05, 0.025])
def test_concentration_gives_the_schedules_std_at_the_centre(std: float) -> None:
    kappa = concentration_for_std(std)
    assert centre_std(kappa) == pytest.approx(std)
    assert 2 * stats.beta(kappa / 2, kappa / 2).std() == pytest.approx(std)


def test_beta_policy_acts_with_its_mean_and_samples_within_bounds() -> None:
    import gymnasium as gym

    from agent.learners.beta import BetaPolicy

    obs_space = gym.spaces.Box(0.0, 1.0, shape=(5,), dtype=np.float32)
    act_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    policy = BetaPolicy(obs_space, act_space, lambda _: 3e-4, initial_std=0.1)
    assert float(policy.concentration) == pytest.approx(99.0)
    policy.set_exploration_std(0.025)
    assert float(policy.concentration) == pytest.approx(1599.0)
    obs = torch.rand(8, 5)
    with torch.no_grad():
        alpha, beta = policy.observation_parameters(obs)
        mean = policy.actor_mean(obs)
        deterministic = policy.get_distribution(obs).get_actions(deterministic=True)
    torch.testing.assert_close(mean, deterministic)
    torch.testing.assert_close(alpha + beta, torch.full_like(alpha, 1599.0))
    learned = BetaPolicy(obs_space, act_space, lambda _: 3e-4, learned_concentration=True)
    with torch.no_grad():
        a, b = learned.observation_parameters(obs)
    assert (a >= 1).all() and (b >= 1).all()
