"""Experiment and study configuration: YAML validated once into frozen models.

An experiment file (``configs/exp1.yaml``) holds the scenario, the learner's settings
(``learner:`` what every learner reads, ``ppo:`` the PPO update), the exploration
schedule, the budget and the seed; a study file (``configs/study.yaml``)
names the experiments, the test protocol and the output folder. ``--set KEY=VALUE``
overrides single keys; every resolved config is saved with its run.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args

import yaml
from pydantic import Field, StrictBool, model_validator

from agent import yardsticks
from sumo_scenario import cases as case_table
from sumo_scenario.config import (
    EnvConfig,
    LimitsConfig,
    RewardConfig,
    StrictModel,
    read_yaml,
    renamed,
    validate,
)
from sumo_scenario.errors import UserError

#: The paper's values (specification §7), against which the report lists deviations.
PAPER = {
    "learner.learning_rate": 1e-5,
    "learner.gamma": 0.999,
    "ppo.clip_range": 0.2,
    "ppo.vf_coef": 0.5,
    "ppo.ent_coef": 0.01,
    "learner.net_arch": [500, 300, 100],
    "learner.activation": "tanh",
    "exploration.initial": 0.1,
    "exploration.decrement": 0.025,
    "exploration.every": 500_000,
    "exploration.floor": 0.025,
    "exploration.reading": "std",
    "exploration.schedule": "steps",
    "exploration.reset_optimizer": False,
    "validation.validated_k": 0,
    "observation_scale": False,
    "total_steps": 2_000_000,
    "n_envs": 1,
    "validation.include_final": False,
    "validation.selection_episodes": 0,  # candidates validated on the periodic episodes
    "env.action": "signed",  # the text's one value (the paper's code had two pedals)
    "evaluation": "deterministic",  # σ set to zero in validation and test
    "policy": "gaussian",  # a fixed, scheduled std
    "env.history": [],  # one frame: the current mask only
    "env.critic_state": False,  # the critic reads what the actor reads
    "learner.past_mask_features": 0,  # the paper's MLP reads its input whole
    "algorithm": "ppo",  # a feed-forward policy
    **{f"env.reward.{k}": v for k, v in RewardConfig().model_dump().items()},
    "env.limits.t_max": LimitsConfig().t_max,
    "env.limits.t_bound": LimitsConfig().t_bound,
}
#: Values the paper does not state, against Stable-Baselines3's defaults.
SB3_DEFAULTS = {
    "ppo.n_steps": 2048,
    "ppo.batch_size": 64,
    "ppo.n_epochs": 10,
    "ppo.gae_lambda": 0.95,
    "learner.max_grad_norm": 0.5,
    "learner.lr_schedule": "constant",
    "ppo.target_kl": None,
    "learner.normalize_observations": False,  # SB3 trains on the raw observation
    "learner.normalize_rewards": False,  # (VecNormalize is opt-in)
}


class LearnerConfig(StrictModel):
    """What every learner reads, whichever algorithm trains (SB3 names): the networks,
    the optimiser, the discount and the normalisations. An earlier version kept these
    under ``ppo:``; ``ppo.<key>`` is still read as ``learner.<key>``."""

    learning_rate: float = Field(1e-5, gt=0)
    #: ``constant``, or ``linear``: from learning_rate down to 0 over the budget.
    lr_schedule: Literal["constant", "linear"] = "constant"
    #: Torch's fused CPU Adam: the same algorithm, about 30 % faster training here.
    fused_adam: StrictBool = True
    #: Clip each update's gradient to this global norm (before the optimiser's step).
    max_grad_norm: float = Field(0.5, gt=0)
    gamma: float = Field(0.999, gt=0, le=1)
    #: Hidden layers of the actor and, separately, of the critic.
    net_arch: tuple[int, ...] = (500, 300, 100)
    activation: Literal["tanh", "relu"] = "tanh"
    #: With past masks (``env.history``): each goes through one linear layer (and tanh)
    #: shared by all of them, to this many features, before the actor's and critic's
    #: layers; 0: they enter the layers whole, as the current mask does. Keeps the first
    #: layer near the single frame's size (the training benchmark's history rows).
    past_mask_features: int = Field(0, ge=0, le=1000)
    #: Normalise the (scaled) observation inside the policy by running statistics of the
    #: training observations (SB3's ``VecNormalize``: ``(x − mean)/√(var + 1e-8)``,
    #: clipped to ±``observation_clip``), updated between rollouts, saved with the model
    #: and applied wherever it acts (validation, test, watch, gallery).
    normalize_observations: StrictBool = False
    observation_clip: float = Field(10.0, gt=0)  # VecNormalize's clip_obs
    #: Divide the training rewards by the running std of the discounted return (SB3's
    #: ``VecNormalize(norm_reward=True)`` at ``gamma``), clipped to ±``reward_clip``. The
    #: tables and validations keep the env's own rewards.
    normalize_rewards: StrictBool = False
    reward_clip: float = Field(10.0, gt=0)  # VecNormalize's clip_reward


class PPOConfig(StrictModel):
    """The PPO update, for both PPO learners (Stable-Baselines3 names)."""

    n_steps: int = Field(2048, ge=8, le=1_000_000)  # per env, per rollout
    batch_size: int = Field(64, ge=2)
    n_epochs: int = Field(10, ge=1)
    gae_lambda: float = Field(0.95, gt=0, le=1)
    clip_range: float = Field(0.2, gt=0)
    vf_coef: float = Field(0.5, ge=0)
    ent_coef: float = Field(0.01, ge=0)
    #: Stop a rollout's epochs early once the approximate KL exceeds 1.5 × this (SB3).
    target_kl: float | None = Field(None, gt=0)


#: Keys an earlier version kept under ``ppo:`` that every learner reads now under
#: ``learner:`` (saved run folders and older configs still read).
FORMER_PPO_KEYS = frozenset(LearnerConfig.model_fields)


def learner_keys_from_ppo(data: Any) -> Any:
    """An experiment mapping with ``ppo.<key>`` of :data:`FORMER_PPO_KEYS` moved to
    ``learner.<key>`` (replacing a value there: the former name is what the older file or
    override said), and the same for the keys of its ``reasons``."""
    if not isinstance(data, dict):
        return data
    ppo = data.get("ppo")
    if isinstance(ppo, dict) and FORMER_PPO_KEYS.intersection(ppo):
        learner = dict(data.get("learner") or {})
        learner.update({k: v for k, v in ppo.items() if k in FORMER_PPO_KEYS})
        rest = {k: v for k, v in ppo.items() if k not in FORMER_PPO_KEYS}
        data = {**{k: v for k, v in data.items() if k != "ppo"}, "learner": learner,
                **({"ppo": rest} if rest else {})}
    reasons = data.get("reasons")
    if isinstance(reasons, dict):
        data = {**data, "reasons": {_now_key(k): v for k, v in reasons.items()}}
    return data


def _now_key(key: Any) -> Any:
    """A dotted config key under its name now (``ppo.gamma`` → ``learner.gamma``)."""
    if isinstance(key, str) and key.startswith("ppo.") and key[4:] in FORMER_PPO_KEYS:
        return "learner." + key[4:]
    return key


class ExplorationConfig(StrictModel):
    """The fixed, scheduled exploration noise of the Gaussian policy (not learned)."""

    #: The std (or variance, see ``reading``) at step 0.
    initial: float = Field(0.1, gt=0)
    #: Lowered by this much per ``every`` steps.
    decrement: float = Field(0.025, ge=0)
    every: int = Field(500_000, ge=1)  # [steps]
    #: Never below this.
    floor: float = Field(0.025, gt=0)
    #: ``std``: the values are standard deviations (the paper's text); ``variance``: they
    #: are variances, so the policy samples with their square root (the paper's code).
    reading: Literal["std", "variance"] = "std"
    #: ``steps``: lowered by ``decrement`` every ``every`` steps (the paper's text);
    #: ``linear``: the same line without the steps, ``initial − decrement·t/every`` down
    #: to the floor, set at the start of each rollout.
    schedule: Literal["steps", "linear"] = "steps"
    #: Clear Adam's running moments whenever the std changes (the scale of the
    #: log-probability gradients changes with it).
    reset_optimizer: StrictBool = False

    @property
    def initial_std(self) -> float:
        """The std at step 0 (``initial``, or its square root when it is a variance)."""
        return math.sqrt(self.initial) if self.reading == "variance" else self.initial

    @model_validator(mode="after")
    def _reset_with_steps(self) -> ExplorationConfig:
        if self.reset_optimizer and self.schedule != "steps":
            raise ValueError("reset_optimizer goes with schedule 'steps' (a linear schedule "
                             "changes the std every rollout)")
        return self


class ValidationConfig(StrictModel):
    """Validation during training and model selection (specification §8)."""

    #: Validate after every this many training episodes.
    every_episodes: int = Field(100, ge=1)
    #: Episodes per validation (the same seeds every time; acting as ``evaluation`` says).
    episodes: int = Field(20, ge=1, le=10_000)
    #: Checkpoints of the highest training returns kept as candidates.
    top_k: int = Field(3, ge=1)
    #: Also keep as candidates the checkpoints of this many best periodic validations
    #: (by their mean validation return; the paper validates every 100 episodes).
    validated_k: int = Field(0, ge=0)
    #: Also validate the final policy as a candidate (not the paper's rule, which picks
    #: only among the top-k training returns; see the configs for why one may want it).
    include_final: StrictBool = False
    #: Episode seed of the first validation episode.
    seed: int = Field(100_000, ge=0)
    #: Validate the selection's candidates on this many episodes of their own, from
    #: ``selection_seed`` on, instead of the periodic validations' (the paper's rule, 0):
    #: the candidates that are the best periodic validations won on those very episodes,
    #: so there their score is partly the luck they were chosen for.
    selection_episodes: int = Field(0, ge=0, le=10_000)
    selection_seed: int = Field(150_000, ge=0)

    @model_validator(mode="after")
    def _apart(self) -> ValidationConfig:
        periodic = range(self.seed, self.seed + self.episodes)
        held_out = range(self.selection_seed, self.selection_seed + self.selection_episodes)
        if held_out and (held_out.start < periodic.stop and periodic.start < held_out.stop):
            raise ValueError(f"selection_seed: the selection's episodes "
                             f"{held_out.start}-{held_out.stop - 1} overlap the periodic "
                             f"validations' {periodic.start}-{periodic.stop - 1}")
        return self


#: How validation and test episodes act (``ExperimentConfig.evaluation``).
Evaluation = Literal["deterministic", "sampled"]
#: ``Evaluation``'s values.
EVALUATIONS = get_args(Evaluation)
#: The policy's action distribution (``ExperimentConfig.policy``).
ActionDistribution = Literal["gaussian", "gaussian_learned", "beta", "beta_learned"]
#: The Gaussian policies (``ExperimentConfig.policy``), on either action axis.
GAUSSIAN = ("gaussian", "gaussian_learned")


@dataclass(frozen=True)
class LearnerEntry:
    """Where the learner of one ``algorithm`` value lives (``agent.learners``; its module
    is imported when first used) and the action distributions (``policy``) it trains."""

    module: str
    cls: str
    policies: tuple[str, ...]
    #: How the config names those policies when it refuses another.
    kind: str = "any"


#: Every learner: a new one is its module in ``agent/learners/`` and its line here.
LEARNERS: dict[str, LearnerEntry] = {
    "ppo": LearnerEntry("agent.learners.ppo", "PpoLearner", get_args(ActionDistribution)),
    "recurrent_ppo": LearnerEntry("agent.learners.recurrent", "RecurrentPpoLearner",
                                  GAUSSIAN, "a Gaussian"),
}
#: The learner (``ExperimentConfig.algorithm``): a key of :data:`LEARNERS`.
Algorithm = Literal[tuple(LEARNERS)]  # type: ignore[valid-type]


class RecurrentConfig(StrictModel):
    """The LSTM of ``algorithm: recurrent_ppo`` (sb3-contrib's ``RecurrentPPO`` names and
    defaults), between the scaled observation and the ``learner.net_arch`` layers."""

    lstm_hidden_size: int = Field(256, ge=1, le=4096)
    n_lstm_layers: int = Field(1, ge=1, le=8)
    #: One LSTM for the actor and the critic (else each its own, or the critic none).
    shared_lstm: StrictBool = False
    #: The critic's own LSTM (when not shared); without it the critic is feed-forward.
    enable_critic_lstm: StrictBool = True

    @model_validator(mode="after")
    def _one_critic(self) -> RecurrentConfig:
        if self.shared_lstm and self.enable_critic_lstm:
            raise ValueError("shared_lstm gives the critic the actor's LSTM: set "
                             "recurrent.enable_critic_lstm: false")
        return self


class ExperimentConfig(StrictModel):
    """One experiment: an agent trained in one condition (the paper's scenario 1–3)."""

    #: The experiment's folder name in a run folder.
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    #: The training condition, the paper's scenario 1–3: 1 correct perception, 2 MPC, 3
    #: MPC with information (an earlier version's ``scenario`` key is read as this).
    condition: Literal[1, 2, 3]
    #: Seeds the networks, PPO's sampling and the training episodes.
    seed: int = Field(1, ge=0)
    #: Training budget [env steps].
    total_steps: int = Field(2_000_000, ge=1, le=1_000_000_000)
    #: Training envs: one runs in the trainer's process, more run each in a worker process
    #: and pay a pipe round trip per step (one env in a worker trains at 0.37 of its
    #: in-process speed on the 2-core VM of README's Performance).
    n_envs: int = Field(1, ge=1, le=64)
    #: Scale the mask by 1/255 (and the speeds to about [0, 1]) inside the policy.
    observation_scale: StrictBool = False
    #: Overrides of the env config (see ``sumo_scenario.config.EnvConfig``).
    env: dict[str, Any] = Field(default_factory=dict)
    learner: LearnerConfig = LearnerConfig()
    ppo: PPOConfig = PPOConfig()
    exploration: ExplorationConfig = ExplorationConfig()
    validation: ValidationConfig = ValidationConfig()
    #: How validation and test episodes act: ``deterministic``, the policy's mean (the
    #: paper: σ set to zero); ``sampled``, the mean plus Gaussian noise at the std the
    #: checkpoint trained with (``agent.learners.acting.SampledPolicy``).
    evaluation: Evaluation = "deterministic"
    #: The action distribution: ``gaussian``, the paper's, a fixed std on the exploration
    #: schedule; ``gaussian_learned``, a Gaussian whose state-independent log-std is
    #: trained (from ``exploration.initial``, with ``ppo.ent_coef``'s entropy bonus; SB3's
    #: default Gaussian, as RL Zoo and CleanRL train it); ``beta``, a Beta on the signed
    #: axis whose concentration follows the same schedule (its std at the axis' centre
    #: is the schedule's); ``beta_learned``, a Beta whose α and β the actor outputs
    #: (trained). Both Betas need ``env.action: signed`` and act deterministically with
    #: their mean (``agent.learners.beta``).
    policy: ActionDistribution = "gaussian"
    #: The learner: ``ppo``, the paper's (feed-forward policy); ``recurrent_ppo``,
    #: sb3-contrib's RecurrentPPO (an LSTM before the layers, a Gaussian policy).
    algorithm: Algorithm = "ppo"
    recurrent: RecurrentConfig = RecurrentConfig()
    #: A resumable checkpoint at the first rollout start after every this many steps.
    checkpoint_every: int = Field(50_000, ge=1)  # [steps]
    #: Why a value differs from the paper's: ``{"learner.learning_rate": "reason"}``.
    reasons: dict[str, str] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _former_names(cls, data: Any) -> Any:
        return learner_keys_from_ppo(renamed(data, "scenario", "condition"))

    @model_validator(mode="after")
    def _check_env(self) -> ExperimentConfig:
        if {"condition", "scenario", "perception"} & set(self.env):
            raise ValueError("set the condition with the top-level 'condition' key, not in "
                             "env")
        try:
            env = validate(EnvConfig, self.env_config_dict(), prefix="env")
        except UserError as exc:
            raise ValueError(f"{exc.key}: {exc.message}") from None
        if self.learner.past_mask_features and not env.history:
            raise ValueError("learner.past_mask_features encodes past masks: set env.history")
        if env.critic_state and self.algorithm != "ppo":
            raise ValueError(f"env.critic_state gives a feed-forward critic its own values; "
                             f"algorithm {self.algorithm} has none: set algorithm: ppo")
        trains = LEARNERS[self.algorithm]
        if self.policy not in trains.policies:
            raise ValueError(f"algorithm {self.algorithm} has {trains.kind} policy, not "
                             f"{self.policy!r}: set policy: {' or '.join(trains.policies)}")
        if self.policy not in GAUSSIAN and env.action != "signed":
            raise ValueError(f"policy {self.policy!r} acts on the signed axis: set "
                             "env.action: signed")
        if self.policy not in GAUSSIAN and self.exploration.initial_std >= 1.0:
            raise ValueError(f"exploration.initial: a Beta policy's std on [-1, 1] is below "
                             f"1, got {self.exploration.initial_std:g}")
        return self

    def env_config(self, **overrides: Any) -> EnvConfig:
        """The env config of this experiment's training condition, with ``overrides``
        (nested mappings merged key by key), validated: what every env of the experiment
        is built from."""
        return validate(EnvConfig, self.env_config_dict(**overrides), prefix="env")

    def env_config_dict(self, **overrides: Any) -> dict[str, Any]:
        """The overrides :meth:`env_config` validates: ``env`` with the condition and
        ``overrides`` merged in."""
        return deep_merge({**self.env, "condition": self.condition}, overrides)


#: A case the test protocol runs (``sumo_scenario.cases.TESTED``).
TestCase = Literal[case_table.TESTED]  # type: ignore[valid-type]
#: The scripted drivers the protocol can test beside the agents (``agent.yardsticks``).
ReferenceDriver = Literal[yardsticks.NAMES]  # type: ignore[valid-type]


class BlindSearchConfig(StrictModel):
    """How ``blind_best``'s constant speed is found: every speed of the grid drives the
    episodes of the validation seeds (the first experiment's ``validation.seed`` on),
    blind; the speed of the highest mean return wins (the lower on a tie). The test
    seeds are never used."""

    #: The candidate speeds [m/s] (default 0.5 to 8 m/s by 0.25).
    speeds: tuple[float, ...] = Field(tuple(0.5 + 0.25 * i for i in range(31)), min_length=1)
    #: Validation episodes per speed.
    episodes: int = Field(20, ge=1, le=10_000)

    @model_validator(mode="after")
    def _positive(self) -> BlindSearchConfig:
        if min(self.speeds) <= 0:
            raise ValueError("speeds must be positive [m/s]")
        if len(set(self.speeds)) != len(self.speeds):
            raise ValueError("speeds must differ")
        return self


class TestConfig(StrictModel):
    """The test protocol: paired episodes per case and model (specification §8)."""

    #: Paired test episodes per model and case.
    episodes: int = Field(60, ge=1, le=100_000)
    #: ``blind``: the control case, every vehicle but the ego removed from the mask.
    cases: tuple[TestCase, ...] = Field(case_table.TESTED, min_length=1)
    #: Also test the condition-3 agent on correct perception told zeros: condition 4, the
    #: paper's scenario 4 (an earlier version's ``scenario4`` key is read as this).
    condition4: StrictBool = True
    #: Episode seed of the first test episode (then +1 per episode).
    seed: int = Field(200_000, ge=0)
    #: Per-step traces kept for this many episodes per model and case (for the figures).
    traces: int = Field(3, ge=0)
    #: Also test each informed agent on MPC told "correct" at every step and told a
    #: random case per interval (``env.uncertainty.told``; ``test/information_controls``).
    information_controls: StrictBool = True
    #: Cases on which every agent is also tested acting the other way than its
    #: ``evaluation`` (deterministic and sampled side by side: ``test/both_ways``).
    both_ways: tuple[TestCase, ...] = ("e", "mpc", "blind")
    #: Scripted drivers tested beside the agents, on the same episodes (``agent.yardsticks``):
    #: IDM on the true state, on the mask, on the mask and the one-hot, and the best
    #: constant speed, blind.
    reference_drivers: tuple[ReferenceDriver, ...] = get_args(ReferenceDriver)
    #: How ``blind_best`` finds its speed (on the validation seeds, never the test's).
    blind_search: BlindSearchConfig = BlindSearchConfig()

    @model_validator(mode="before")
    @classmethod
    def _former_names(cls, data: Any) -> Any:
        return renamed(data, "scenario4", "condition4")


class RedundancyConfig(StrictModel):
    """The redundancy diagnostic (``agent.evaluate.redundancy``): how well the uninformed
    observation predicts the case, on MPC episodes of the study's scenario."""

    #: MPC episodes per driver (``idm_true`` and each agent); 0 skips the diagnostic.
    episodes: int = Field(40, ge=0, le=10_000)
    #: Episode seed of the first (then +1 per episode): apart from the test's.
    seed: int = Field(300_000, ge=0)
    #: Share of the episodes the classifier trains on; the rest are held out.
    train_share: float = Field(0.7, gt=0, lt=1)
    #: Keep every this many steps of an episode.
    every: int = Field(1, ge=1, le=1000)

    @model_validator(mode="after")
    def _two_episodes(self) -> RedundancyConfig:
        if self.episodes == 1:
            raise ValueError("episodes must be 0 (skip) or at least 2 (train and hold out)")
        return self


class StudyConfig(StrictModel):
    """The whole study: experiments, test protocol, output folder."""

    #: The run folder: configs, models, tables, figures and report.md.
    output: Path = Path("runs/study")
    #: Experiment config files, relative to the study file.
    experiments: tuple[Path, ...] = Field(min_length=1)
    #: Experiments trained at once, each in its own process (0: one per experiment).
    workers: int = Field(0, ge=0)
    #: CPU cores the trainings share: when more train at once than this, they take turns
    #: (a turn: one rollout and its update), so that at most this many compute at any
    #: moment; results are unchanged (0: this machine's usable cores).
    cores: int = Field(0, ge=0)
    #: Test worker processes (0: one per usable CPU core).
    test_workers: int = Field(0, ge=0)
    #: A folder of the scripted drivers' test chunks shared between studies (a local
    #: sweep's points): a chunk saved there under the key this study computes for it is
    #: copied in instead of run, and each one this study runs is saved there too. Says
    #: how to run, not what: the tables are the same (None: not shared).
    driver_parts: Path | None = None
    test: TestConfig = TestConfig()
    redundancy: RedundancyConfig = RedundancyConfig()
    #: Keys applied to every experiment (e.g. ``total_steps`` for a short study).
    overrides: dict[str, Any] = Field(default_factory=dict)
    #: Test the scripted drivers only (no training, no agents, no redundancy
    #: diagnostic): a task's yardsticks and its criteria (``docs/calibration.md``). The
    #: experiments still give the scenario and the validation seeds.
    scripted_only: StrictBool = False

    @model_validator(mode="before")
    @classmethod
    def _former_names(cls, data: Any) -> Any:
        if isinstance(data, dict) and isinstance(data.get("overrides"), dict):
            return {**data, "overrides": learner_keys_from_ppo(data["overrides"])}
        return data

    @model_validator(mode="after")
    def _scripted_drivers(self) -> StudyConfig:
        if self.scripted_only and not self.test.reference_drivers:
            raise ValueError("scripted_only tests the scripted drivers: list some in "
                             "test.reference_drivers")
        return self


def deep_merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    """Deep-merge ``extra`` into a copy of ``base``."""
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def parse_sets(items: list[str] | None) -> dict[str, Any]:
    """``["learner.learning_rate=3e-5", ...]`` → a nested dict of overrides."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise UserError(f"--set wants KEY=VALUE, got {item!r}")
        try:
            value = yaml.safe_load(text) if text else ""
        except yaml.YAMLError:
            raise UserError(f"--set {key}: the value {text!r} is not valid YAML") from None
        if isinstance(value, str):
            with contextlib.suppress(ValueError):
                value = float(value)  # YAML 1.1 reads 3e-5 as a string
        node = out
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return out


def read_experiment(path: str | Path, chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """An experiment file's keys, merged over those of its ``base:`` file (relative to
    it; a base may have a base of its own)."""
    path = Path(path)
    data = read_yaml(path)
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise UserError(f"must be a file name, got {base!r}", path, "base")
    full = path.parent / base
    if full.resolve() in chain:
        raise UserError("base files refer to each other in a loop", path, "base")
    return deep_merge(read_experiment(full, (*chain, path.resolve())), data)


def load_experiment(path: str | Path, sets: dict[str, Any] | None = None,
                    extra: dict[str, Any] | None = None) -> ExperimentConfig:
    """Read and validate an experiment file (over its base), with ``extra`` then ``sets``
    merged in."""
    data = deep_merge(deep_merge(read_experiment(path), extra or {}), sets or {})
    if "experiments" in data and "name" not in data:
        raise UserError("a study config (it lists experiments), not an experiment's: run "
                        "`pudrive study` on it", path)
    return validate(ExperimentConfig, data, path)


EXPERIMENT_KEYS = set(ExperimentConfig.model_fields)


def load_study(path: str | Path, sets: dict[str, Any] | None = None,
               ) -> tuple[StudyConfig, list[ExperimentConfig]]:
    """Read a study file and its experiments.

    ``sets`` keys that are experiment keys (``learner``, ``ppo``, ``total_steps``, …) apply
    to every experiment; keys starting with an experiment's name to that one; others to
    the study.
    """
    path = Path(path)
    sets = dict(sets or {})
    data = read_yaml(path)
    names = set()
    for exp in data.get("experiments", []) or []:
        names.add(Path(str(exp)).stem)
    common = {k: sets.pop(k) for k in list(sets) if k in EXPERIMENT_KEYS}
    per_exp = {k: sets.pop(k) for k in list(sets) if k in names}
    study = validate(StudyConfig, deep_merge(data, sets), path)
    extra = deep_merge(study.overrides, common)
    experiments = []
    for exp_path in study.experiments:
        full = exp_path if exp_path.is_absolute() else path.parent / exp_path
        if not full.is_file() and (Path.cwd() / exp_path).is_file():
            full = Path.cwd() / exp_path
        experiments.append(load_experiment(full, per_exp.get(full.stem), extra))
    seen = [e.name for e in experiments]
    if len(set(seen)) != len(seen):
        raise UserError(f"experiment names must differ, got {seen}", path, "experiments")
    return study, experiments


def flatten(data: dict[str, Any], prefix: str = "", keep: tuple[str, ...] = ()
            ) -> dict[str, Any]:
    """Nested mappings → dotted keys; mappings under a key in ``keep`` stay whole."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and key not in keep:
            out.update(flatten(value, f"{name}.", keep))
        else:
            out[name] = value
    return out
