"""The paper's Gaussian policy: a fixed, scheduled std (or a trained state-independent
one, ``gaussian_learned``), its action step the actor's mean alone.

It rolls out through :class:`agent.learners.lean_rollout.DeferredValuePPO`: a step needs
only the actor's mean (through numpy copies of its layers) and torch's normal draw
around it; the log-probabilities are computed once the rollout is complete. Acting
through torch's own layers, buffer, random draws and trained parameters are those of
SB3's loop, bit for bit; through numpy, the actor's means differ from torch's by float32
rounding only (tests/test_ppo_rollout.py).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.preprocessing import preprocess_obs

from agent.learners.critic_state import build_mlp_extractor, critic_only
from agent.learners.numpy_layers import NumpyForward, numpy_actor

LOG_SQRT_2PI = math.log(math.sqrt(2.0 * math.pi))


class FixedStdPolicy(ActorCriticPolicy):
    """An actor-critic policy whose action step (``forward``) runs the actor only.

    ``forward`` returns NaN as the values (``DeferredValuePPO``, whose rollout loop acts
    through :meth:`rollout_record` and defers the log-probabilities, fills them in for
    the whole rollout at once). It calls the layers' ``forward`` directly (the same operations
    without ``nn.Module``'s call machinery) and reuses ``exp(±log_std)`` while ``log_std``
    is unchanged. Everything else (``evaluate_actions``, ``predict``, ``predict_values``)
    is SB3's.
    """

    _std_of: torch.Tensor | None = None  # the log_std the cached terms are of
    _std_terms: tuple[torch.Tensor, torch.Tensor] | None = None

    def _build_mlp_extractor(self) -> None:
        build_mlp_extractor(self)

    def forward(self, obs: torch.Tensor, deterministic: bool = False
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        mean, actions, inverse = self.sample(obs, deterministic)
        log_prob = gaussian_log_prob(actions, mean, self.log_std, inverse)
        values = torch.full((obs.shape[0], 1), float("nan"))
        return actions, values, log_prob

    def sample(self, obs: torch.Tensor, deterministic: bool = False
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The actor's mean, an action drawn around it with the fixed std (the mean
        itself if ``deterministic``) and ``exp(−log_std)``."""
        mean = self.actor_mean(obs)
        std, inverse = self.std_and_inverse()
        noise = 0.0 if deterministic else std * torch.randn_like(mean)
        return mean, mean + noise, inverse

    def actor_mean(self, obs: torch.Tensor) -> torch.Tensor:
        """The actor's mean action: what SB3's ``extract_features``, ``forward_actor``
        and ``action_net`` compute, operation for operation."""
        x = self.pi_features_extractor.forward(
            preprocess_obs(obs, self.observation_space, normalize_images=self.normalize_images))
        if drop := critic_only(self):
            x = x[..., :-drop]
        for layer in self.mlp_extractor.policy_net:
            x = layer.forward(x)
        return self.action_net.forward(x)

    def numpy_actor(self) -> NumpyForward:
        """:meth:`actor_mean` on a float32 numpy batch of observations, through numpy
        copies of the current parameters (:func:`agent.learners.numpy_layers.numpy_actor`)."""
        return numpy_actor(self)

    def rollout_record(self, steps: int, shape: tuple[int, ...]) -> GaussianRecord:
        """What a rollout of ``steps`` steps of actions of ``shape`` (envs, dims) draws
        and keeps (``agent.learners.lean_rollout``)."""
        return GaussianRecord(self, steps, shape)

    def set_exploration_std(self, std: float) -> None:
        """Set the fixed std the policy samples with (``log_std``, not trained)."""
        with torch.no_grad():
            self.log_std.fill_(math.log(std))

    def std_and_inverse(self) -> tuple[torch.Tensor, torch.Tensor]:
        """``exp(log_std)`` and ``exp(−log_std)`` (no gradient: they serve the rollout),
        recomputed when ``log_std``'s value changes (set, or trained: ``gaussian_learned``;
        compared by value, since the fused Adam updates it without bumping its version)."""
        with torch.no_grad():
            if self._std_terms is None or not torch.equal(self._std_of, self.log_std):
                self._std_terms = (self.log_std.exp(), torch.exp(-self.log_std))
                self._std_of = self.log_std.detach().clone()
        return self._std_terms


def gaussian_log_prob(actions: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor,
                      inverse_std: torch.Tensor | None = None) -> torch.Tensor:
    """Log-density of ``actions`` under a diagonal Gaussian, summed over action dims
    (``inverse_std``: ``exp(−log_std)`` if already at hand)."""
    inverse = torch.exp(-log_std) if inverse_std is None else inverse_std
    z = (actions - mean) * inverse
    return (-0.5 * z * z - log_std - LOG_SQRT_2PI).sum(dim=-1)


class GaussianRecord:
    """Each rollout step's actor mean, action and std terms, for the log-probabilities
    computed once the rollout is complete (element-wise, so each row's value is the one
    the step itself would have computed)."""

    def __init__(self, policy: FixedStdPolicy, steps: int, shape: tuple[int, ...]):
        self.policy = policy
        self.means = np.empty((steps, *shape), np.float32)
        self.actions = np.empty((steps, *shape), np.float32)
        self.log_std = np.empty((steps, shape[-1]), np.float32)
        self.inverse = np.empty((steps, shape[-1]), np.float32)

    def draw(self, step: int, obs: np.ndarray, actor: NumpyForward | None) -> np.ndarray:
        """The mean (through ``actor`` if given) and the action drawn around it:
        :meth:`FixedStdPolicy.sample`'s operations; both kept."""
        policy = self.policy
        if actor is None:
            with torch.no_grad():
                mean, actions, inverse = policy.sample(torch.as_tensor(obs))
            mean, actions = mean.numpy(), actions.numpy()
        else:
            mean = actor(obs)
            std, inverse = policy.std_and_inverse()
            actions = mean + std.numpy() * torch.randn(mean.shape).numpy()
        self.means[step] = mean
        self.actions[step] = actions
        self.log_std[step] = policy.log_std.detach().numpy()
        self.inverse[step] = inverse.numpy()
        return actions

    def fill_log_probs(self, buffer: RolloutBuffer) -> None:
        """The buffer's log-probabilities of the recorded actions, in place."""
        per_env = (slice(None), None)  # one std per step, the same for each env
        log_prob = gaussian_log_prob(torch.from_numpy(self.actions),
                                     torch.from_numpy(self.means),
                                     torch.from_numpy(self.log_std[per_env]),
                                     torch.from_numpy(self.inverse[per_env]))
        buffer.log_probs[: len(self.actions)] = log_prob.numpy()
