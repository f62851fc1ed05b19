"""The PPO agent: the paper's networks, observation scaling and the exploration schedule."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.vec_env import VecEnv
from threadpoolctl import threadpool_limits

from agent.config import GAUSSIAN, ExperimentConfig, ExplorationConfig
from agent.learners.beta import BetaPolicy
from agent.learners.gaussian import FixedStdPolicy
from agent.learners.lean_rollout import DeferredValuePPO
from agent.learners.numpy_layers import NumpyForward, numpy_layers
from sumo_scenario.spaces import MASK_HIGH, ObservationLayout

SPEED_SCALE = 50.0  # [km/h], about the ego's top speed


def configure_torch() -> None:
    """One thread per process for torch and numpy's BLAS (experiments run side by side;
    the rollout acts through numpy) and no argument validation in torch distributions (a
    third of SB3's per-step cost on a small policy)."""
    torch.set_num_threads(1)
    threadpool_limits(1, user_api="blas")
    torch.distributions.Distribution.set_default_validate_args(False)


class ScaledObservation(BaseFeaturesExtractor):
    """Scales the raw observation (``sumo_scenario.spaces.ObservationLayout``) inside the
    policy: every mask cell (the current mask's and the past ones', the entries bounded
    by ``MASK_HIGH``) by 1/255 and the speed in km/h by 1/50; everything else is already
    about [0, 1]. The env's space stays raw.

    With ``normalize`` the scaled observation is then normalised by running statistics
    of the training observations (buffers, so saved and loaded with the policy):
    ``(x − mean)/√(var + 1e-8)`` clipped to ±``clip``, as SB3's ``VecNormalize``. They
    start at mean 0, variance 1 and change only through :meth:`add_statistics`.

    With ``past_features`` > 0 each past mask (the masks after the uncertainty
    information) goes through one linear layer and tanh, the same for all of them, to
    that many features; the rest of the observation passes as it is.

    The last ``critic_only`` values of the observation (the env's ``critic_state``) are
    the last features, scaled and normalised as the rest; the policy's actor drops them
    (:class:`agent.learners.critic_state.CriticStateMlp`)."""

    def __init__(self, observation_space: gym.spaces.Box, enabled: bool = True,
                 past_features: int = 0, normalize: bool = False, clip: float = 10.0,
                 critic_only: int = 0):
        size = int(np.prod(observation_space.shape))
        is_mask = np.asarray(observation_space.high).reshape(-1) == MASK_HIGH
        cells = int(np.argmin(is_mask))  # the current mask: the leading cells
        past = int(is_mask.sum()) // cells - 1 if past_features else 0
        super().__init__(observation_space, size - past * (cells - past_features))
        self.critic_only = critic_only
        scale = np.ones(size, dtype=np.float32)
        if enabled:
            scale[is_mask] = 1.0 / 255.0
            scale[cells + ObservationLayout.SPEED_KMH] = 1.0 / SPEED_SCALE
        self.register_buffer("scale", torch.as_tensor(scale))
        self._scale64 = scale.astype(np.float64)  # a constant of the layout, as ``scale``
        self.normalize, self.clip = normalize, clip
        if normalize:
            self.register_buffer("obs_count", torch.zeros((), dtype=torch.float64))
            self.register_buffer("obs_mean", torch.zeros(size, dtype=torch.float64))
            self.register_buffer("obs_var", torch.ones(size, dtype=torch.float64))
            self.register_buffer("shift", torch.zeros(size))
            self.register_buffer("inverse_std", torch.ones(size))
        self._whole, self._past, self._cells = size - past * cells - critic_only, past, cells
        if past:
            self.encoder = torch.nn.Sequential(torch.nn.Linear(cells, past_features),
                                               torch.nn.Tanh())

    def add_statistics(self, count: int, total: np.ndarray, squares: np.ndarray) -> None:
        """Merge ``count`` scaled observations, given by their sum and sum of squares per
        entry, into the running mean and variance (Chan et al.'s parallel update, as
        SB3's ``RunningMeanStd``; its first batch replaces the initial mean 0, var 1)."""
        if not self.normalize or count == 0:
            return
        mean = total / count
        var = np.maximum(squares / count - mean * mean, 0.0)
        old = float(self.obs_count)
        if old == 0.0:
            new_mean, new_var = mean, var
        else:
            delta = mean - self.obs_mean.numpy()
            whole = old + count
            new_mean = self.obs_mean.numpy() + delta * count / whole
            new_var = (self.obs_var.numpy() * old + var * count
                       + delta * delta * old * count / whole) / whole
        with torch.no_grad():
            self.obs_count.fill_(old + count)
            self.obs_mean.copy_(torch.from_numpy(new_mean))
            self.obs_var.copy_(torch.from_numpy(new_var))
            self.shift.copy_(self.obs_mean.float())
            self.inverse_std.copy_(torch.rsqrt(self.obs_var + 1e-8).float())

    def scaled(self, observations: np.ndarray) -> np.ndarray:
        """The observations as the statistics count them: flat and scaled (float64)."""
        return observations.reshape(len(observations), -1) * self._scale64

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        scaled = torch.flatten(observations, start_dim=1) * self.scale
        if self.normalize:
            scaled = torch.clamp((scaled - self.shift) * self.inverse_std, -self.clip, self.clip)
        if not self._past:
            return scaled
        whole, end = self._whole, self._whole + self._past * self._cells
        masks = scaled[:, whole:end].reshape(-1, self._past, self._cells)
        return torch.cat([scaled[:, :whole], torch.flatten(self.encoder(masks), start_dim=1),
                          scaled[:, end:]], dim=1)

    def numpy_forward(self) -> NumpyForward:
        """:meth:`forward` on numpy arrays, with a copy of the current parameters."""
        scale = self.scale.numpy().copy()
        if self.normalize:
            shift, inverse, clip = self.shift.numpy().copy(), self.inverse_std.numpy().copy(), (
                np.float32(self.clip))

            def normalized(observations: np.ndarray) -> np.ndarray:
                scaled = (observations.reshape(len(observations), -1) * scale - shift) * inverse
                np.maximum(scaled, -clip, out=scaled)  # np.clip's values, at less cost
                return np.minimum(scaled, clip, out=scaled)
        else:
            def normalized(observations: np.ndarray) -> np.ndarray:
                return observations.reshape(len(observations), -1) * scale
        if not self._past:
            return normalized
        encoder = numpy_layers(self.encoder)
        whole, past, cells = self._whole, self._past, self._cells
        end = whole + past * cells

        def forward(observations: np.ndarray) -> np.ndarray:
            scaled = normalized(observations)
            masks = encoder(scaled[:, whole:end].reshape(-1, cells))
            return np.concatenate([scaled[:, :whole], masks.reshape(-1, past * masks.shape[1]),
                                   scaled[:, end:]], axis=1)

        return forward


class ObservationStatistics(BaseCallback):
    """Feeds the training observations to the policy's :class:`ScaledObservation`
    statistics: each step's new observations are summed, and the sums merged at the
    start of the next rollout, so that a rollout and the update after it see one set of
    statistics (as its parameters). Put it before the checkpointing callback: a
    checkpoint then holds every observation counted so far."""

    def _on_training_start(self) -> None:
        self._extractor = self.model.policy.features_extractor
        self._clear()

    def _clear(self) -> None:
        size = int(self._extractor.scale.numel())
        self._count, self._sum, self._squares = 0, np.zeros(size), np.zeros(size)

    def _on_step(self) -> bool:
        scaled = self._extractor.scaled(np.asarray(self.locals["new_obs"]))
        self._count += len(scaled)
        row = scaled[0] if len(scaled) == 1 else scaled.sum(axis=0)  # equal at one env
        np.add(self._sum, row, out=self._sum)
        squares = scaled * scaled
        np.add(self._squares, squares[0] if len(scaled) == 1 else squares.sum(axis=0),
               out=self._squares)
        return True

    def _on_rollout_start(self) -> None:
        self._extractor.add_statistics(self._count, self._sum, self._squares)
        self._clear()


def observation_statistics(config: ExperimentConfig) -> ObservationStatistics | None:
    """The callback that feeds the running observation statistics, when the config
    normalises the observations (``learner.normalize_observations``)."""
    return ObservationStatistics() if config.learner.normalize_observations else None


def exploration_std(config: ExplorationConfig, steps: int) -> float:
    """The policy's standard deviation after ``steps`` training steps."""
    periods = steps // config.every if config.schedule == "steps" else steps / config.every
    value = max(config.initial - config.decrement * periods, config.floor)
    return math.sqrt(value) if config.reading == "variance" else value


def set_std(model: PPO, std: float) -> None:
    """Set the std the policy samples with: the Gaussian's ``log_std`` (not trained), or
    the Beta's concentration whose std at the axis' centre is ``std``."""
    model.policy.set_exploration_std(std)


class ExplorationSchedule(BaseCallback):
    """Applies :func:`exploration_std` before every rollout step (the ``steps``
    schedule) or at the start of every rollout (``linear``, which changes a little each
    step: one std per rollout keeps a rollout's log-probabilities consistent)."""

    def __init__(self, config: ExplorationConfig, current: float | None = None):
        """:param current: the std already in force (a resumed training's)"""
        super().__init__()
        self.config = config
        self._current = float("nan") if current is None else current

    @property
    def current(self) -> float | None:
        """The std last applied (None before the first)."""
        return self._current if math.isfinite(self._current) else None

    def _on_rollout_start(self) -> None:
        self._apply()

    def _on_step(self) -> bool:
        if self.config.schedule == "steps":
            self._apply()
        return True

    def _apply(self) -> None:
        std = exploration_std(self.config, self.num_timesteps)
        if std != self._current:
            if self.config.reset_optimizer and math.isfinite(self._current):
                self.model.policy.optimizer.state.clear()
            set_std(self.model, std)
            self._current = std
            self.logger.record("train/exploration_std", std)


def policy_kwargs(config: ExperimentConfig) -> dict[str, Any]:
    """The paper's actor and critic layers over the scaled observation, for any learner,
    and the action distribution's start: a Gaussian's log-std, or a Beta's concentration
    (both from the exploration std at step 0)."""
    p = config.learner
    initial_std = exploration_std(config.exploration, 0)
    start = ({"log_std_init": math.log(initial_std)} if config.policy in GAUSSIAN else
             {"learned_concentration": config.policy == "beta_learned",
              "initial_std": initial_std})
    return {
        "net_arch": {"pi": list(p.net_arch), "vf": list(p.net_arch)},
        "activation_fn": {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[p.activation],
        "features_extractor_class": ScaledObservation,
        "features_extractor_kwargs": {
            "enabled": config.observation_scale,
            **({"past_features": p.past_mask_features} if p.past_mask_features else {}),
            **({"normalize": True, "clip": p.observation_clip}
               if p.normalize_observations else {}),
            **({"critic_only": ObservationLayout.CRITIC_VALUES}
               if config.env_config().critic_state else {})},
        "share_features_extractor": True,
        "optimizer_kwargs": {"fused": True} if p.fused_adam else {},
        **start,
    }


def ppo_kwargs(config: ExperimentConfig) -> dict[str, Any]:
    """PPO's hyperparameters as SB3 takes them (the learner's and the update's), and the
    seed."""
    learner, p = config.learner, config.ppo
    rate = learner.learning_rate
    learning_rate = ((lambda remaining: rate * remaining) if learner.lr_schedule == "linear"
                     else rate)
    return {"learning_rate": learning_rate, "gamma": learner.gamma,
            "max_grad_norm": learner.max_grad_norm, "n_steps": p.n_steps,
            "target_kl": p.target_kl, "batch_size": p.batch_size, "n_epochs": p.n_epochs,
            "gae_lambda": p.gae_lambda, "clip_range": p.clip_range, "ent_coef": p.ent_coef,
            "vf_coef": p.vf_coef, "seed": config.seed}


def make_model(config: ExperimentConfig, env: VecEnv, tensorboard: str | None) -> PPO:
    """A fresh PPO with the config's hyperparameters and policy: the paper's Gaussian
    with a fixed, untrained std, a Gaussian with a trained state-independent std, or a
    Beta on the signed axis (:mod:`agent.learners.beta`)."""
    policy_class = FixedStdPolicy if config.policy in GAUSSIAN else BetaPolicy
    model = DeferredValuePPO(policy_class, env, policy_kwargs=policy_kwargs(config),
                             tensorboard_log=tensorboard, device="cpu", verbose=0,
                             **ppo_kwargs(config))
    freeze_std(model, config)
    return model


def freeze_std(model: PPO, config: ExperimentConfig | None = None) -> None:
    """Keep the Gaussian's ``log_std`` out of training (unless ``config`` trains it,
    ``policy: gaussian_learned``): with no gradient, the optimizer never moves it. (Not
    saved with a model: call again after ``PPO.load``.) A Beta policy's fixed
    concentration is a buffer, which no optimizer moves."""
    log_std = getattr(model.policy, "log_std", None)
    if log_std is not None:
        log_std.requires_grad_(config is not None and config.policy == "gaussian_learned")
