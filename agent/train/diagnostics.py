"""How each PPO update went: one row per update in the experiment's ``updates.csv``.

SB3's ``train()`` records the update's approximate KL, clip fraction, std, entropy,
explained variance and losses in the logger (and so in TensorBoard); :class:`UpdateLog`
copies them into a row at the start of the next rollout, with the epochs the update ran
(fewer than ``n_epochs`` when ``target_kl`` stopped it) and the gradient's norm before
clipping, which SB3 does not report (the mean and the largest over its minibatches).
"""

from __future__ import annotations

import math
from typing import Any

import torch
from stable_baselines3.common.base_class import BaseAlgorithm

#: The logger's keys copied into each row (SB3's names without ``train/``).
LOGGED = ("approx_kl", "clip_fraction", "std", "entropy_loss", "explained_variance",
          "value_loss", "policy_gradient_loss", "learning_rate", "clip_range")


class UpdateLog:
    """The rows of the updates so far (``rows``, kept across a resume), filled in from a
    model being trained (:meth:`attach`, then :meth:`collect` after each update)."""

    def __init__(self, rows: list[dict[str, Any]] | None = None):
        self.rows: list[dict[str, Any]] = list(rows or [])
        self._squares = 0.0
        self._norms: list[float] = []
        self._handles: list[Any] = []
        self._updates_seen = 0

    def attach(self, model: BaseAlgorithm) -> None:
        """Start measuring ``model``'s gradient norms (hooks, removed by :meth:`detach`)."""
        self.detach()
        self._updates_seen = model._n_updates
        for parameter in model.policy.parameters():
            if parameter.requires_grad:
                self._handles.append(parameter.register_post_accumulate_grad_hook(self._add))
        self._handles.append(model.policy.optimizer.register_step_pre_hook(self._step))

    def detach(self) -> None:
        for handle in self._handles:
            handle.remove()
        self._handles = []

    def _add(self, parameter: torch.Tensor) -> None:
        self._squares += float(parameter.grad.detach().pow(2).sum())

    def _step(self, optimizer, args, kwargs) -> None:
        self._norms.append(math.sqrt(self._squares))
        self._squares = 0.0

    def collect(self, model: BaseAlgorithm, timesteps: int) -> None:
        """Add the row of the update ``model`` last made, if it made one since the last."""
        epochs = model._n_updates - self._updates_seen
        if epochs <= 0:
            return
        self._updates_seen = model._n_updates
        logged = model.logger.name_to_value
        row: dict[str, Any] = {"update": len(self.rows) + 1, "timesteps": timesteps,
                               "epochs": epochs}
        row.update({key: float(logged.get(f"train/{key}", math.nan)) for key in LOGGED})
        norms, self._norms = self._norms, []
        row["grad_norm"] = sum(norms) / len(norms) if norms else math.nan
        row["grad_norm_max"] = max(norms) if norms else math.nan
        model.logger.record("train/grad_norm", row["grad_norm"])
        model.logger.record("train/epochs", epochs)
        self.rows.append(row)
