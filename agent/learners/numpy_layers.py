"""Numpy copies of a policy's feed-forward layers, for acting one step at a time.

At batch size 1 torch's fixed cost per operation is most of a small network's forward
pass (``benchmarks.train_throughput`` times the paper's 500-300-100 actor both ways). A
rollout's parameters do not change until its update, so the rollout can act through a
copy of them taken when it starts. The copy computes the same operations in float32;
the results differ from torch's only by the rounding of a different summation order
(tests/test_ppo_rollout.py).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
import torch

from agent.learners.critic_state import critic_only

#: ``x -> y`` on float32 arrays of shape (batch, features).
NumpyForward = Callable[[np.ndarray], np.ndarray]


def _relu(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0, out=x)


def _tanh(x: np.ndarray) -> np.ndarray:
    return np.tanh(x, out=x)


_ACTIVATIONS: dict[type[torch.nn.Module], Callable[[np.ndarray], np.ndarray]] = {
    torch.nn.Tanh: _tanh, torch.nn.ReLU: _relu}


def numpy_layers(modules: Iterable[torch.nn.Module]) -> NumpyForward:
    """The forward pass of a chain of ``Linear``, ``Tanh`` and ``ReLU`` modules (as
    SB3's ``mlp_extractor.policy_net`` and ``action_net`` hold them) on a copy of
    their current parameters."""
    steps: list[Callable[[np.ndarray], np.ndarray]] = []
    for module in modules:
        if isinstance(module, torch.nn.Linear):
            steps.append(_linear(module))
        elif type(module) in _ACTIVATIONS:
            steps.append(_ACTIVATIONS[type(module)])
        else:
            raise TypeError(f"no numpy form for {type(module).__name__}")

    def forward(x: np.ndarray) -> np.ndarray:
        for step in steps:
            x = step(x)
        return x

    return forward


def _linear(module: torch.nn.Linear) -> Callable[[np.ndarray], np.ndarray]:
    """``x @ Wᵀ + b`` with a transposed, contiguous copy of the weights."""
    weight_t = np.ascontiguousarray(module.weight.detach().numpy().T, dtype=np.float32)
    bias = (np.zeros(weight_t.shape[1], np.float32) if module.bias is None
            else module.bias.detach().numpy().astype(np.float32))

    def linear(x: np.ndarray) -> np.ndarray:
        y = x @ weight_t
        y += bias
        return y

    return linear


def numpy_actor(policy) -> NumpyForward:
    """The actor's output layer of an SB3 actor-critic ``policy`` (its features
    extractor, ``mlp_extractor.policy_net`` and ``action_net``) on a float32 numpy batch
    of observations, through copies of the current parameters; the features extractor
    needs a ``numpy_forward`` (``agent.learners.policies.ScaledObservation``). Features
    for the critic only are dropped, as the actor's network drops them
    (:mod:`agent.learners.critic_state`)."""
    extractor = getattr(policy.pi_features_extractor, "numpy_forward", None)
    if extractor is None:
        raise TypeError(f"{type(policy.pi_features_extractor).__name__} has no numpy form")
    features = extractor()
    layers = numpy_layers([*policy.mlp_extractor.policy_net, policy.action_net])
    drop = critic_only(policy)
    if drop:
        return lambda obs: layers(features(np.asarray(obs, dtype=np.float32))[:, :-drop])
    return lambda obs: layers(features(np.asarray(obs, dtype=np.float32)))
