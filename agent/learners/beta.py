"""A Beta-distribution policy on the signed acceleration axis (Chou et al. 2017; Roach).

The env's ``signed`` action is one value ``a`` in [−1, 1] (throttle for a ≥ 0, brake for
a < 0). The policy draws ``x ~ Beta(α, β)`` on (0, 1) and acts ``a = 2x − 1``: every
sample and the mean are valid actions, so nothing is clipped, and the deterministic
action is the distribution's **mean** ``2α/(α+β) − 1`` (not the mode), which the samples
average to.

Two ways to set (α, β) from the actor's output layer:

- ``beta`` (fixed concentration): the actor gives the mean ``m = sigmoid(o)`` of x; the
  concentration ``κ = α + β`` is not learned but follows the exploration schedule, chosen
  so that at the centre of the axis (m = ½) the std of ``a`` is the schedule's σ:
  ``std(a) = 2·sqrt(m(1−m)/(κ+1)) = 1/sqrt(κ+1)`` at m = ½, so ``κ = 1/σ² − 1``
  (σ = 0.1 → κ = 99; σ = 0.025 → κ = 1,599). Away from the centre the std shrinks as
  ``2·sqrt(m(1−m)/(κ+1))``.
- ``beta_learned``: the actor gives α and β themselves, ``1 + softplus(o)`` each (both
  ≥ 1: a unimodal density, Chou et al.), and they are trained (a deviation from the
  paper's fixed exploration std).
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.preprocessing import preprocess_obs
from torch import nn

from agent.learners.critic_state import build_mlp_extractor
from agent.learners.numpy_layers import NumpyForward, numpy_actor

#: x is kept in [EDGE, 1 − EDGE] where its log-density is evaluated (a float32 sample
#: can round to 0 or 1, where the density of α or β < 1 is infinite).
EDGE = 1e-6
LOG_2 = math.log(2.0)


def concentration_for_std(std: float) -> float:
    """κ = α + β whose action std at the centre of the axis is ``std`` (module doc)."""
    if not 0 < std < 1:
        raise ValueError(f"the std of a Beta policy on [-1, 1] must be in (0, 1), got {std}")
    return 1.0 / (std * std) - 1.0


def centre_std(concentration: float) -> float:
    """The action std at the centre of the axis for concentration κ: 1/sqrt(κ + 1)."""
    return 1.0 / math.sqrt(concentration + 1.0)


class SignedBetaDistribution(Distribution):
    """``a = 2x − 1`` with ``x ~ Beta(α, β)``, independent per action dimension; the
    log-probability and entropy are those of ``a`` (x's minus log 2), summed over
    dimensions."""

    def __init__(self, action_dim: int):
        super().__init__()
        self.action_dim = action_dim
        self.distribution: torch.distributions.Beta | None = None
        #: Differentiate the entropy. Off, :meth:`entropy` gives the same values without
        #: a gradient: what PPO does when the entropy's weight in its loss is 0, where
        #: the gradient it would add is zeros (``DeferredValuePPO.train``).
        self.entropy_gradient = True

    def proba_distribution_net(self, latent_dim: int, outputs: int = 1) -> nn.Module:
        """The actor's output layer: ``outputs`` values per action dimension."""
        return nn.Linear(latent_dim, outputs * self.action_dim)

    def proba_distribution(self, alpha: torch.Tensor, beta: torch.Tensor
                           ) -> SignedBetaDistribution:
        # validate_args off: (α, β) ≥ 1 by construction, and the checks cost a dozen
        # operations an update's minibatch
        self.distribution = torch.distributions.Beta(alpha, beta, validate_args=False)
        return self

    def log_prob(self, actions: torch.Tensor) -> torch.Tensor:
        x = ((actions + 1.0) * 0.5).clamp(EDGE, 1.0 - EDGE)
        return (self.distribution.log_prob(x) - LOG_2).sum(dim=-1)

    def entropy(self) -> torch.Tensor:
        with torch.set_grad_enabled(self.entropy_gradient and torch.is_grad_enabled()):
            return (self.distribution.entropy() + LOG_2).sum(dim=-1)

    def sample(self) -> torch.Tensor:
        return 2.0 * self.distribution.rsample() - 1.0

    def mode(self) -> torch.Tensor:
        """The deterministic action: the distribution's **mean** (see the module doc)."""
        return 2.0 * self.distribution.mean - 1.0

    def actions_from_params(self, alpha: torch.Tensor, beta: torch.Tensor,
                            deterministic: bool = False) -> torch.Tensor:
        self.proba_distribution(alpha, beta)
        return self.get_actions(deterministic=deterministic)

    def log_prob_from_params(self, alpha: torch.Tensor, beta: torch.Tensor
                             ) -> tuple[torch.Tensor, torch.Tensor]:
        actions = self.actions_from_params(alpha, beta)
        return actions, self.log_prob(actions)


class BetaPolicy(ActorCriticPolicy):
    """SB3's actor-critic with a :class:`SignedBetaDistribution` head.

    :param learned_concentration: the actor outputs α and β (``beta_learned``); otherwise
        it outputs the mean and the concentration is the ``concentration`` buffer, set by
        :meth:`set_exploration_std` (saved with the model's parameters)
    :param initial_std: the action std at the axis' centre before the first rollout
    """

    def __init__(self, *args, learned_concentration: bool = False, initial_std: float = 0.1,
                 **kwargs):
        self.learned_concentration = learned_concentration
        self._initial_concentration = concentration_for_std(initial_std)
        super().__init__(*args, **kwargs)

    def _get_constructor_parameters(self) -> dict:
        return {**super()._get_constructor_parameters(),
                "learned_concentration": self.learned_concentration,
                "initial_std": centre_std(float(self.concentration))}

    def _build(self, lr_schedule) -> None:
        if not isinstance(self.action_space, spaces.Box):
            raise TypeError("a Beta policy needs a Box action space")
        dim = int(np.prod(self.action_space.shape))
        self.action_dist = SignedBetaDistribution(dim)
        self.register_buffer("concentration",
                             torch.tensor(self._initial_concentration, dtype=torch.float32))
        self._build_mlp_extractor()
        self.action_net = self.action_dist.proba_distribution_net(
            self.mlp_extractor.latent_dim_pi, outputs=2 if self.learned_concentration else 1)
        self.value_net = nn.Linear(self.mlp_extractor.latent_dim_vf, 1)
        if self.ortho_init:  # SB3's gains: small for the action output, so m starts near ½
            gains = {self.features_extractor: np.sqrt(2), self.mlp_extractor: np.sqrt(2),
                     self.action_net: 0.01, self.value_net: 1.0}
            for module, gain in gains.items():
                module.apply(partial(self.init_weights, gain=gain))
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),
                                              **self.optimizer_kwargs)

    def _build_mlp_extractor(self) -> None:
        build_mlp_extractor(self)

    def beta_parameters(self, latent_pi: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(α, β) of x for the actor's latent code."""
        return self.output_parameters(self.action_net(latent_pi))

    def output_parameters(self, out: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(α, β) of x for the actor's output layer ``out`` (module doc)."""
        if self.learned_concentration:
            alpha, beta = (1.0 + nn.functional.softplus(out)).chunk(2, dim=-1)
            return alpha, beta
        mean = torch.sigmoid(out)
        return mean * self.concentration, (1.0 - mean) * self.concentration

    def numpy_concentrations(self, out: np.ndarray) -> np.ndarray:
        """:meth:`output_parameters` on a float32 numpy array, bit for bit, stacked as
        Beta's Dirichlet holds them: shape (…, dims, 2), α then β. Torch's activation, then
        the same float32 arithmetic in numpy (at a rollout step's batch of 1, torch's fixed
        cost per operation is more than the arithmetic)."""
        *batch, outputs = out.shape
        if self.learned_concentration:
            parameters = nn.functional.softplus(torch.from_numpy(out)).numpy()
            parameters += 1.0
            dims = outputs // 2  # α of every dimension, then β of every dimension
            return np.ascontiguousarray(
                parameters.reshape(*batch, 2, dims).swapaxes(-1, -2))
        mean = torch.sigmoid(torch.from_numpy(out)).numpy()
        concentration = self.concentration.numpy()
        stacked = np.empty((*batch, outputs, 2), np.float32)
        np.multiply(mean, concentration, out=stacked[..., 0])
        np.multiply(1.0 - mean, concentration, out=stacked[..., 1])
        return stacked

    def set_entropy_gradient(self, on: bool) -> None:
        """Differentiate the entropy in updates, or only report it (off: for a loss in
        which its weight is 0)."""
        self.action_dist.entropy_gradient = on

    def _get_action_dist_from_latent(self, latent_pi: torch.Tensor) -> SignedBetaDistribution:
        return self.action_dist.proba_distribution(*self.beta_parameters(latent_pi))

    def observation_parameters(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(α, β) for a batch of observations (evaluation's sampled policy)."""
        features = self.pi_features_extractor(
            preprocess_obs(obs, self.observation_space, normalize_images=self.normalize_images))
        return self.beta_parameters(self.mlp_extractor.forward_actor(features))

    def actor_mean(self, obs: torch.Tensor) -> torch.Tensor:
        """The deterministic action (the mean of ``a``) for a batch of observations."""
        alpha, beta = self.observation_parameters(obs)
        return 2.0 * alpha / (alpha + beta) - 1.0

    def numpy_actor(self) -> NumpyForward:
        """The actor's output layer on a float32 numpy batch of observations, through
        numpy copies of the current parameters (:func:`agent.learners.numpy_layers.numpy_actor`)."""
        return numpy_actor(self)

    def rollout_record(self, steps: int, shape: tuple[int, ...]) -> BetaRecord:
        """What a rollout of ``steps`` steps of actions of ``shape`` (envs, dims) draws
        and keeps (``agent.learners.lean_rollout``)."""
        return BetaRecord(self, steps, shape)

    def set_exploration_std(self, std: float) -> None:
        """Set the concentration whose centre std is ``std`` (no effect when learned)."""
        if not self.learned_concentration:
            with torch.no_grad():
                self.concentration.fill_(concentration_for_std(std))


class BetaRecord:
    """Each rollout step's (α, β) and action, for the log-probabilities computed once the
    rollout is complete (element-wise, as the step's own distribution computes them)."""

    def __init__(self, policy: BetaPolicy, steps: int, shape: tuple[int, ...]):
        self.policy = policy
        self.concentrations = np.empty((steps, *shape, 2), np.float32)  # (α, β) last
        self.actions = np.empty((steps, *shape), np.float32)

    def draw(self, step: int, obs: np.ndarray, actor: NumpyForward | None) -> np.ndarray:
        """(α, β) from the actor's output (through ``actor`` if given) and the action
        ``2x − 1`` with x drawn from Beta(α, β) as SB3's step draws it; all kept."""
        if actor is None:
            with torch.no_grad():
                alpha, beta = self.policy.observation_parameters(torch.as_tensor(obs))
            concentrations = torch.stack([alpha, beta], dim=-1).numpy()
        else:
            concentrations = self.policy.numpy_concentrations(actor(obs))
        # Beta(α, β).rsample()'s own draw (torch's generator), without the distribution
        x = torch._sample_dirichlet(torch.from_numpy(concentrations)).numpy()[..., 0]
        actions = 2.0 * x - 1.0
        self.concentrations[step] = concentrations
        self.actions[step] = actions
        return actions

    def fill_log_probs(self, buffer: RolloutBuffer) -> None:
        """The buffer's log-probabilities of the recorded actions, in place."""
        distribution = SignedBetaDistribution(self.actions.shape[-1]).proba_distribution(
            *torch.from_numpy(self.concentrations).unbind(dim=-1))
        with torch.no_grad():
            log_prob = distribution.log_prob(torch.from_numpy(self.actions))
        buffer.log_probs[: len(self.actions)] = log_prob.numpy()
