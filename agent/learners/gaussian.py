"""PPO with a fixed exploration std and the rollout's bookkeeping done once per rollout.

The paper's policy samples with a fixed, scheduled std, so a rollout step needs only the
actor's mean. Stable-Baselines3 also runs the critic and builds a ``Normal``
distribution at every step, and its loop copies and reshapes each step's data; at batch
size 1 on the 500-300-100 networks that costs more than the actor itself. Here a rollout
step runs the actor alone, through numpy copies of its layers (torch's fixed cost per
operation is most of the actor's time at batch 1), and writes the buffer's row in place;
the log-probabilities and the critic's values of the rollout come from one batched pass
each when it is complete, before returns and advantages are computed. Acting through
torch's own layers, buffer, random draws and trained parameters are those of SB3's loop,
bit for bit; through numpy, the actor's means differ from torch's by float32 rounding
only (tests/test_ppo_rollout.py).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.preprocessing import preprocess_obs
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

from agent.learners.numpy_layers import NumpyForward, numpy_layers

LOG_SQRT_2PI = math.log(math.sqrt(2.0 * math.pi))


class FixedStdPolicy(ActorCriticPolicy):
    """An actor-critic policy whose action step (``forward``) runs the actor only.

    ``forward`` returns NaN as the values (:class:`DeferredValuePPO`, whose rollout loop
    acts through :meth:`sample` and defers the log-probabilities, fills them in for the
    whole rollout at once). It calls the layers' ``forward`` directly (the same operations
    without ``nn.Module``'s call machinery) and reuses ``exp(±log_std)`` while ``log_std``
    is unchanged. Everything else (``evaluate_actions``, ``predict``, ``predict_values``)
    is SB3's.
    """

    _std_of: torch.Tensor | None = None  # the log_std the cached terms are of
    _std_terms: tuple[torch.Tensor, torch.Tensor] | None = None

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
        for layer in self.mlp_extractor.policy_net:
            x = layer.forward(x)
        return self.action_net.forward(x)

    def numpy_actor(self) -> NumpyForward:
        """:meth:`actor_mean` on a float32 numpy batch of observations, through numpy
        copies of the current parameters (:mod:`agent.learners.numpy_layers`); needs a
        features extractor with a ``numpy_forward`` (``ScaledObservation``)."""
        extractor = getattr(self.pi_features_extractor, "numpy_forward", None)
        if extractor is None:
            raise TypeError(f"{type(self.pi_features_extractor).__name__} has no numpy form")
        features = extractor()
        layers = numpy_layers([*self.mlp_extractor.policy_net, self.action_net])
        return lambda obs: layers(features(np.asarray(obs, dtype=np.float32)))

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


class DeferredValuePPO(PPO):
    """SB3's PPO with :class:`FixedStdPolicy` and a leaner rollout loop.

    A rollout step draws its action with ``FixedStdPolicy.sample``, steps the env and
    writes the buffer's row in place. What the step does not need waits for the rollout
    to be complete: the log-probabilities of its actions (one batched pass of the same
    element-wise operations, with each step's own std) and the critic's values (one
    batched pass), then returns and advantages. The buffer, the random draws and the
    callbacks' calls are those of SB3's ``collect_rollouts``; callbacks see the step's
    ``new_obs``, ``actions``, ``clipped_actions``, ``rewards``, ``dones`` and ``infos``
    in ``self.locals`` (not yet its values or log-probabilities).

    The actor's mean comes from numpy copies of its layers taken as the rollout starts
    (``FixedStdPolicy.numpy_actor``; the parameters change only in the update), equal to
    torch's up to float32 rounding; the noise is torch's draw, as in SB3. With
    ``numpy_acting`` False the rollout acts through torch's layers and trains exactly as
    SB3's loop does, bit for bit.
    """

    #: Act through numpy copies of the actor's layers (False: torch's own layers).
    numpy_acting: bool = True

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback,
                         rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        policy = self.policy
        if not isinstance(policy, FixedStdPolicy):
            raise TypeError("DeferredValuePPO needs a FixedStdPolicy")
        if not isinstance(self.action_space, spaces.Box) or policy.squash_output:
            raise TypeError("DeferredValuePPO needs an unsquashed Box action space")
        policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        record = _RolloutRecord(n_rollout_steps, rollout_buffer.actions.shape[1:])
        actor = policy.numpy_actor() if self.numpy_acting else None
        for step in range(n_rollout_steps):
            if not self._rollout_step(env, callback, rollout_buffer, record, step, actor):
                return False
        record.fill_log_probs(rollout_buffer)
        fill_values(policy, rollout_buffer)
        with torch.no_grad():
            last = policy.predict_values(obs_as_tensor(self._last_obs, self.device))
        rollout_buffer.compute_returns_and_advantage(last_values=last,
                                                     dones=self._last_episode_starts)
        callback.on_rollout_end()
        return True

    def _rollout_step(self, env: VecEnv, callback: BaseCallback, buffer: RolloutBuffer,
                      record: _RolloutRecord, step: int, actor: NumpyForward | None) -> bool:
        """Act (through ``actor`` if given), step the envs, call back and write row
        ``step``; False if a callback stops training."""
        mean, actions, inverse = self._act(actor)
        record.keep(step, mean, actions, self.policy.log_std, inverse)
        clipped_actions = np.clip(actions, self.action_space.low, self.action_space.high)
        new_obs, rewards, dones, infos = env.step(clipped_actions)
        self.num_timesteps += env.num_envs
        callback.update_locals({"new_obs": new_obs, "actions": actions,
                                "clipped_actions": clipped_actions, "rewards": rewards,
                                "dones": dones, "infos": infos})
        if not callback.on_step():
            return False
        self._update_info_buffer(infos, dones)
        self._bootstrap_timeouts(rewards, dones, infos)
        _write_row(buffer, step, self._last_obs, actions, rewards, self._last_episode_starts)
        self._last_obs = new_obs
        self._last_episode_starts = dones
        return True

    def _act(self, actor: NumpyForward | None
             ) -> tuple[np.ndarray, np.ndarray, torch.Tensor]:
        """The actor's mean for the last observations, the action drawn around it and
        ``exp(−log_std)``: :meth:`FixedStdPolicy.sample`'s operations, the mean through
        ``actor`` if given."""
        policy = self.policy
        if actor is None:
            with torch.no_grad():
                mean, sampled, inverse = policy.sample(torch.as_tensor(self._last_obs))
            return mean.numpy(), sampled.numpy(), inverse
        mean = actor(self._last_obs)
        std, inverse = policy.std_and_inverse()
        noise = std.numpy() * torch.randn(mean.shape).numpy()
        return mean, mean + noise, inverse

    def _bootstrap_timeouts(self, rewards: np.ndarray, dones: np.ndarray,
                            infos: list[dict]) -> None:
        """SB3's handling of truncated episodes: add the discounted critic's value of the
        terminal observation to the step's reward, in place."""
        for i, done in enumerate(dones):
            info = infos[i]
            if (done and info.get("terminal_observation") is not None
                    and info.get("TimeLimit.truncated", False)):
                terminal = self.policy.obs_to_tensor(info["terminal_observation"])[0]
                with torch.no_grad():
                    value = self.policy.predict_values(terminal)[0]
                rewards[i] += self.gamma * value


class _RolloutRecord:
    """Each rollout step's actor mean, action and std terms, for the log-probabilities
    computed once the rollout is complete (element-wise, so each row's value is the one
    the step itself would have computed)."""

    def __init__(self, steps: int, shape: tuple[int, ...]):
        self.means = np.empty((steps, *shape), np.float32)
        self.actions = np.empty((steps, *shape), np.float32)
        self.log_std = np.empty((steps, shape[-1]), np.float32)
        self.inverse = np.empty((steps, shape[-1]), np.float32)

    def keep(self, step: int, mean: np.ndarray, actions: np.ndarray,
             log_std: torch.Tensor, inverse: torch.Tensor) -> None:
        self.means[step] = mean
        self.actions[step] = actions
        self.log_std[step] = log_std.detach().numpy()
        self.inverse[step] = inverse.numpy()

    def fill_log_probs(self, buffer: RolloutBuffer) -> None:
        """The buffer's log-probabilities of the recorded actions, in place."""
        per_env = (slice(None), None)  # one std per step, the same for each env
        log_prob = gaussian_log_prob(torch.from_numpy(self.actions),
                                     torch.from_numpy(self.means),
                                     torch.from_numpy(self.log_std[per_env]),
                                     torch.from_numpy(self.inverse[per_env]))
        buffer.log_probs[: len(self.actions)] = log_prob.numpy()


def _write_row(buffer: RolloutBuffer, step: int, obs: np.ndarray, actions: np.ndarray,
               rewards: np.ndarray, episode_starts: np.ndarray) -> None:
    """What ``RolloutBuffer.add`` writes, except the values and log-probabilities."""
    buffer.observations[step] = obs
    buffer.actions[step] = actions.reshape(buffer.actions.shape[1:])
    buffer.rewards[step] = rewards
    buffer.episode_starts[step] = episode_starts
    buffer.pos = step + 1
    buffer.full = buffer.pos == buffer.buffer_size


def fill_values(policy: ActorCriticPolicy, buffer: RolloutBuffer) -> None:
    """The critic's value of every observation in a full rollout buffer, in place."""
    steps, envs = buffer.values.shape
    flat = buffer.observations.reshape(steps * envs, *buffer.obs_shape)
    with torch.no_grad():
        values = policy.predict_values(torch.as_tensor(flat, device=policy.device))
    buffer.values[:] = values.cpu().numpy().reshape(steps, envs).astype(np.float32)
