"""Learners: what trains an experiment's policy and how a trained policy acts.

Every stage talks to a learner through :class:`Learner`, chosen by the experiment's
``algorithm`` key: training makes, checkpoints and resumes its model; validation, the
test, the redundancy diagnostic and ``pudrive watch`` load its models and let them act
deterministically or sampled; the report lists it. A new learner is one module with a
:class:`Learner` subclass plus its line in :data:`agent.config.LEARNERS` (which also
says the policies it trains; the config's ``algorithm`` values come from it).
"""

from __future__ import annotations

import contextlib
import importlib
import json
import warnings
import zipfile
from abc import ABC, abstractmethod
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agent.config import EVALUATIONS, LEARNERS
from agent.learners.acting import Policy

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecEnv

    from agent.config import ExperimentConfig

#: The attribute a model file names its learner by (absent: ``ppo``, the first).
MODEL_TAG = "pudrive_learner"
#: Where the classes that model files name by module lived before ``agent/`` had
#: folders, and where they live now: a model saved then still loads.
FORMER_MODULES = {
    "agent.ppo": "agent.learners.gaussian",
    "agent.policy": "agent.learners.policies",
    "agent.beta": "agent.learners.beta",
}


@contextlib.contextmanager
def exact_parameters() -> Iterator[None]:
    """Load a model only with every parameter and buffer its policy has: SB3 otherwise
    retries a model that lacks some (written by SB3 < 1.7) without them, with a warning,
    so a policy missing its normalisation statistics would act silently differently."""
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message="You are probably loading")
        yield


def accept_former_modules() -> None:
    """Let the unpickling of a model file find classes under their former modules."""
    import sys

    for former, now in FORMER_MODULES.items():
        sys.modules.setdefault(former, importlib.import_module(now))


class Learner(ABC):
    """One learning algorithm behind the stages."""

    #: The ``algorithm`` key's value.
    name: str

    @abstractmethod
    def make(self, config: ExperimentConfig, env: VecEnv, tensorboard: str | None
             ) -> BaseAlgorithm:
        """A fresh model with the experiment's hyperparameters, seeded by its seed."""

    @abstractmethod
    def load(self, path: Path | str, config: ExperimentConfig | None = None,
             env: VecEnv | None = None, tensorboard: str | None = None) -> BaseAlgorithm:
        """A saved model: to resume training (``config`` and ``env`` given) or to act."""

    @abstractmethod
    def acting(self, policy: Any, evaluation: str) -> Policy:
        """``policy`` (the model's ``policy``) acting ``deterministic`` (its mean action)
        or ``sampled`` (from its distribution, drawn from a generator seeded per
        episode by ``reset(seed)``)."""

    @abstractmethod
    def owns(self, policy: Any) -> bool:
        """Whether ``policy`` is one of this learner's."""

    def uses_schedule(self, config: ExperimentConfig) -> bool:
        """Whether the exploration schedule sets the policy's spread (not when it is
        trained)."""
        return config.policy in ("gaussian", "beta")

    def rollout_state(self, model: BaseAlgorithm) -> dict[str, Any]:
        """What else a checkpoint needs to continue the interrupted rollout exactly."""
        return {}

    def restore_rollout_state(self, model: BaseAlgorithm, state: dict[str, Any]) -> None:
        """Put back :meth:`rollout_state`'s values (none by default)."""
        del model, state

    def save(self, model: BaseAlgorithm, handle: Any) -> None:
        """Write ``model`` to an open binary file, naming its learner."""
        setattr(model, MODEL_TAG, self.name)
        model.save(handle, include=[MODEL_TAG])


def learner(name: str) -> Learner:
    """The learner of ``algorithm: name``."""
    entry = LEARNERS[name]
    return getattr(importlib.import_module(entry.module), entry.cls)()


def learner_of(config: ExperimentConfig) -> Learner:
    """The experiment's learner."""
    return learner(config.algorithm)


def learner_of_model(path: Path | str) -> Learner:
    """The learner that saved the model file at ``path`` (raises ``ValueError`` for a
    file that is not a model)."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (OSError, KeyError, zipfile.BadZipFile, json.JSONDecodeError,
            UnicodeDecodeError) as exc:
        raise ValueError(f"{type(exc).__name__}: {exc}") from None
    name = data.get(MODEL_TAG, "ppo") if isinstance(data, dict) else "ppo"
    if name not in LEARNERS:
        raise ValueError(f"saved by an unknown learner {name!r}")
    return learner(name)


def learner_of_policy(policy: Any) -> Learner:
    """The learner whose policy ``policy`` is."""
    for name in LEARNERS:
        found = learner(name)
        if found.owns(policy):
            return found
    raise TypeError(f"no learner acts with a {type(policy).__name__}")


def model_policy(model, evaluation: str = "deterministic") -> Policy:
    """The policy of an SB3 model as validation and test episodes run it."""
    return evaluation_policy(model.policy, evaluation)


def evaluation_policy(policy, evaluation: str) -> Policy:
    """A trained policy (a model's ``policy``) acting ``deterministic`` or ``sampled``, as
    its learner does it."""
    if evaluation not in EVALUATIONS:
        raise ValueError(f"evaluation must be one of {EVALUATIONS}, got {evaluation!r}")
    return learner_of_policy(policy).acting(policy, evaluation)
