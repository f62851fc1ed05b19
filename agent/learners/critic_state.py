"""The critic's own values (the env's ``critic_state``): an actor that never reads them.

With ``critic_state`` the observation ends with the episode's progress and time
(``sumo_scenario.spaces.ObservationLayout.critic_values``), and the features of
:class:`agent.learners.policies.ScaledObservation` end with them too. The critic's
network reads every feature; the actor's network is built for the features without
them and is given only those, so the policy acts on what the experiment's condition
shows and nothing else, whatever the critic knows (asymmetric actor-critic: Pinto et
al. 2018).
"""

from __future__ import annotations

import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import MlpExtractor
from torch import nn


class CriticStateMlp(MlpExtractor):
    """SB3's ``MlpExtractor`` whose actor drops the last ``critic_only`` features.

    :param critic_only: how many of the features (the last) only the critic reads
    """

    def __init__(self, feature_dim: int, net_arch, activation_fn: type[nn.Module],
                 device: torch.device | str, critic_only: int):
        super().__init__(feature_dim, net_arch, activation_fn, device)
        arch = net_arch["pi"] if isinstance(net_arch, dict) else net_arch
        self.policy_net = MlpExtractor(feature_dim - critic_only, {"pi": arch, "vf": []},
                                       activation_fn, device).policy_net
        self.critic_only = critic_only

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        return self.policy_net(features[..., :-self.critic_only])


def build_mlp_extractor(policy: ActorCriticPolicy) -> None:
    """``policy._build_mlp_extractor``: SB3's, or :class:`CriticStateMlp` when the
    policy's features extractor ends with values for the critic only."""
    critic_only = getattr(policy.features_extractor, "critic_only", 0)
    if not critic_only:
        ActorCriticPolicy._build_mlp_extractor(policy)
        return
    policy.mlp_extractor = CriticStateMlp(policy.features_dim, policy.net_arch,
                                          policy.activation_fn, policy.device, critic_only)


def critic_only(policy: ActorCriticPolicy) -> int:
    """How many of the policy's features (the last) its actor does not read."""
    return getattr(policy.mlp_extractor, "critic_only", 0)
