"""Training one experiment: its learner (``agent.learners``) with validation, top-k
checkpoints, resume, selection.

The run folder of an experiment holds its resolved config, TensorBoard logs, the
training-episode and validation tables, the top-k checkpoints, a resumable checkpoint,
and, when done, the chosen ``model.zip`` with ``selection.json``.
"""

from __future__ import annotations

import logging
import math
import pickle
import random
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import VecNormalize
from tqdm import tqdm

from agent.config import ExperimentConfig
from agent.envs import LOST, training_env
from agent.evaluate.episodes import Validator
from agent.learners import Learner, learner_of
from agent.learners.policies import ExplorationSchedule, configure_torch, observation_statistics
from agent.lifetime import portable_errors
from agent.run_folder import ExperimentFolder, check_same_config
from agent.tables import atomic_write, read_json, write_json, write_table, write_text
from agent.train.diagnostics import UpdateLog
from agent.train.rewards import reward_scaling, reward_scaling_state
from agent.train.selection import FINAL, Candidate, choose, merge, update_top
from agent.train.turns import Turns, installed
from sumo_scenario.errors import UserError

log = logging.getLogger("pudrive")


class TakeTurns(BaseCallback):
    """Holds a turn of ``turns`` (:mod:`agent.train.turns`) from the start of each
    rollout to the start of the next (the update in between), and gives it back when
    training ends."""

    def __init__(self, turns: Turns):
        super().__init__()
        self.turns = turns
        self.holding = False

    def _on_rollout_start(self) -> None:
        self.give_back()
        self.turns.acquire()
        self.holding = True

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self.give_back()

    def give_back(self) -> None:
        """Release the turn if held (safe to call more than once)."""
        if self.holding:
            self.holding = False
            self.turns.release()


class TrainingMonitor(BaseCallback):
    """Per-episode bookkeeping: tables, TensorBoard scalars, top-k checkpoints,
    validation every N episodes, resumable checkpoints, and a progress bar.

    A resumable checkpoint is written at the start of a rollout (after an update), once
    ``checkpoint_every`` steps have passed since the last: the model with its optimizer,
    this bookkeeping, and :meth:`resume_snapshot`'s generators and episodes, so that a
    resumed training continues step for step as the interrupted one would have.
    """

    def __init__(self, config: ExperimentConfig, paths: ExperimentFolder, validator: Validator,
                 state: dict[str, Any] | None, position: int = 0,
                 schedule: ExplorationSchedule | None = None,
                 running: dict[str, Any] | None = None):
        super().__init__()
        self.config = config
        self.learner = learner_of(config)
        self.paths = paths
        self.validator = validator
        state = state or {}
        self.episodes: list[dict[str, Any]] = state.get("episodes", [])
        self.validations: list[dict[str, Any]] = state.get("validations", [])
        self.top = [Candidate(**c) for c in state.get("top", [])]
        self.validated_top = [Candidate(**c) for c in state.get("validated_top", [])]
        self.lost_episodes = state.get("lost_episodes", 0)
        self.updates = UpdateLog(state.get("updates"))
        self.generation = state.get("generation", 0)
        self.position = position
        self.schedule = schedule
        self._running = running  # the interrupted episodes' returns and lengths so far
        self._next_checkpoint = 0
        self._bar: tqdm | None = None

    def _on_training_start(self) -> None:
        n = self.training_env.num_envs
        self._returns = np.zeros(n)
        self._lengths = np.zeros(n, dtype=int)
        if self._running is not None:
            self._returns[:] = self._running["returns"]
            self._lengths[:] = self._running["lengths"]
        self._next_checkpoint = self.num_timesteps + self.config.checkpoint_every
        self.updates.attach(self.model)
        self._bar = tqdm(total=self.config.total_steps, initial=self.num_timesteps,
                         desc=self.config.name, unit="step", position=self.position,
                         mininterval=1.0 if sys.stderr.isatty() else 30.0,
                         dynamic_ncols=True, leave=True)

    def _on_step(self) -> bool:
        rewards, dones, infos = self.locals["rewards"], self.locals["dones"], self.locals["infos"]
        if isinstance(self.training_env, VecNormalize):
            rewards = self.training_env.get_original_reward()
        self._returns += rewards
        self._lengths += 1
        for i in np.flatnonzero(dones):
            self._episode_done(int(i), infos[int(i)])
        self._bar.update(self.training_env.num_envs)
        return True

    def _on_rollout_start(self) -> None:
        self.updates.collect(self.model, self.num_timesteps)
        if self.num_timesteps >= self._next_checkpoint:
            self.save_checkpoint()
            self._next_checkpoint = self.num_timesteps + self.config.checkpoint_every

    def _on_training_end(self) -> None:
        self.updates.collect(self.model, self.num_timesteps)
        self.updates.detach()
        self._bar.close()

    def _episode_done(self, env_index: int, info: dict[str, Any]) -> None:
        if info.get("outcome") == LOST:
            self.lost_episodes += 1
            self._returns[env_index] = 0.0
            self._lengths[env_index] = 0
            self.logger.record("charts/lost_episodes", self.lost_episodes)
            log.warning("%s: SUMO failed (%s); env restarted, %d episode(s) lost so far",
                        self.config.name, info.get("error", "?"), self.lost_episodes)
            return
        number = len(self.episodes) + 1
        row = {"episode": number, "timesteps": self.num_timesteps,
               "return": float(self._returns[env_index]),
               "length": int(self._lengths[env_index]), "outcome": info.get("outcome"),
               "travelled": float(info.get("travelled", np.nan))}
        self.episodes.append(row)
        self._returns[env_index] = 0.0
        self._lengths[env_index] = 0
        self.logger.record("charts/episodic_return", row["return"])
        self.logger.record("charts/episode_length", row["length"])
        self.logger.record("charts/success", float(row["outcome"] == "success"))
        self._keep_if_top(number, row["return"])
        recent = self.episodes[-100:]
        self._bar.set_postfix(ep=number, success=f"{_rate(recent, 'success'):.0%}",
                              collision=f"{_rate(recent, 'collision'):.0%}", refresh=False)
        if number % self.config.validation.every_episodes == 0:
            self._validate(number)

    def _keep_if_top(self, episode: int, ret: float) -> None:
        name = self.paths.candidate(f"episode_{episode}.pt")
        candidate = Candidate(episode, ret, name)
        self.top, dropped = update_top(self.top, candidate, self.config.validation.top_k)
        self._store(candidate, dropped)

    def _keep_if_validated_top(self, episode: int, validation_return: float) -> None:
        k = self.config.validation.validated_k
        if k == 0:
            return
        name = self.paths.candidate(f"validated_{episode}.pt")
        candidate = Candidate(episode, self.episodes[-1]["return"], name, validation_return)
        self.validated_top, dropped = update_top(self.validated_top, candidate, k,
                                                 by="validation_return")
        self._store(candidate, dropped)

    def _store(self, candidate: Candidate, dropped: Candidate | None) -> None:
        """Save the current policy as ``candidate`` (the one that dropped out is deleted at
        the next checkpoint, once no saved state refers to it)."""
        if dropped is candidate:
            return
        state = {k: v.clone() for k, v in self.model.policy.state_dict().items()}
        atomic_write(self.paths.candidate_file(candidate.path), lambda tmp: torch.save(state, tmp))

    def _validate(self, episode: int) -> None:
        result = self.validator.validate(self.model.policy, validation_seeds(self.config),
                                         self.config.evaluation)
        self.validations.append({"episode": episode, "timesteps": self.num_timesteps, **result})
        self._keep_if_validated_top(episode, result["mean_return"])
        for key, value in result.items():
            self.logger.record(f"validation/{key}", value)
        self.logger.dump(self.num_timesteps)

    def state(self) -> dict[str, Any]:
        return {"episodes": self.episodes, "validations": self.validations,
                "top": [asdict(c) for c in self.top],
                "validated_top": [asdict(c) for c in self.validated_top],
                "lost_episodes": self.lost_episodes,
                "timesteps": self.num_timesteps, "updates": self.updates.rows}

    def save_checkpoint(self) -> None:
        """The model (with optimizer) under a new generation number, then the bookkeeping
        that names it, then the files no checkpoint refers to any more: a kill at any
        moment leaves a state and the model it names."""
        self.generation += 1
        model = self.paths.checkpoint(self.generation)
        resume = self.paths.resume_file(self.generation)
        save_model(self.learner, self.model, model)
        atomic_write(resume, lambda tmp: tmp.write_bytes(pickle.dumps(self.resume_snapshot())))
        self.write_tables()
        # unsorted: the rows keep their columns' order, so a resumed table is the same
        write_json(self.paths.state, {**self.state(), "generation": self.generation,
                                      "model": model.name, "resume": resume.name},
                   sort_keys=False)
        self._remove_unreferenced(model, resume)

    def resume_snapshot(self) -> dict[str, Any]:
        """The generators (torch, numpy's global, Python's), the exploration schedule's
        current std, each training env's current episode (:class:`EpisodeRecorder`)
        and what this monitor has summed of it, and SB3's episode-start flags."""
        return {
            "torch": torch.get_rng_state(), "numpy": np.random.get_state(),
            "random": random.getstate(),
            "std": None if self.schedule is None else self.schedule.current,
            "episodes": self.training_env.env_method("episode_record"),
            "returns": self._returns.copy(), "lengths": self._lengths.copy(),
            "episode_starts": np.array(self.model._last_episode_starts, copy=True),
            "learner": self.learner.rollout_state(self.model),
            "reward_scaling": reward_scaling_state(self.training_env),
        }

    def _remove_unreferenced(self, model: Path, resume: Path) -> None:
        for old in (*self.paths.checkpoints.glob("*.zip"),
                    *self.paths.checkpoints.glob("*.pkl")):
            if old not in (model, resume):
                old.unlink(missing_ok=True)
        kept = {Path(c.path).name for c in (*self.top, *self.validated_top)}
        for candidate in self.paths.top.glob("*.pt"):
            if candidate.name not in kept:
                candidate.unlink(missing_ok=True)

    def write_tables(self) -> None:
        if self.episodes:
            write_table(self.episodes, self.paths.train_episodes)
        if self.validations:
            write_table(self.validations, self.paths.validation)
        if self.updates.rows:
            write_table(self.updates.rows, self.paths.updates)


def save_model(learner: Learner, model: BaseAlgorithm, path: Path) -> None:
    """The learner's save of ``model`` to ``path``, atomically."""

    def write(tmp: Path) -> None:
        with tmp.open("wb") as handle:
            learner.save(model, handle)

    atomic_write(path, write)


def validation_seeds(config: ExperimentConfig) -> list[int]:
    """The same validation episodes at every periodic validation."""
    return [config.validation.seed + i for i in range(config.validation.episodes)]


def selection_seeds(config: ExperimentConfig) -> list[int]:
    """The episodes the selection validates its candidates on: their own
    (``validation.selection_episodes``), or the periodic validations'."""
    v = config.validation
    if not v.selection_episodes:
        return validation_seeds(config)
    return [v.selection_seed + i for i in range(v.selection_episodes)]


def _rate(rows: list[dict[str, Any]], outcome: str) -> float:
    return sum(r["outcome"] == outcome for r in rows) / len(rows) if rows else 0.0


@portable_errors
def train(config: ExperimentConfig, root: Path, position: int = 0) -> Path:
    """Train (or resume, or skip if done) one experiment; returns the chosen model's path."""
    import yaml

    configure_torch()
    paths = ExperimentFolder(root)
    resolved = config.model_dump(mode="json")
    check_same_config(paths.config, resolved)
    if paths.done:
        log.info("%s: already trained, skipping", config.name)
        return paths.model
    root.mkdir(parents=True, exist_ok=True)
    write_text(paths.config, yaml.safe_dump(resolved, sort_keys=False))
    env_config = config.env_config()
    venv = reward_scaling(config, training_env(env_config, config.n_envs, config.seed))
    validator = Validator(env_config)
    try:
        model, state = _model(config, paths, venv)
        resume = _load_resume_snapshot(paths, state)
        schedule = ExplorationSchedule(config.exploration,
                                       current=resume["std"] if resume else None
                                       ) if learner_of(config).uses_schedule(config) else None
        monitor = TrainingMonitor(config, paths, validator, state, position, schedule,
                                  running=resume)
        remaining = config.total_steps - model.num_timesteps
        if remaining > 0:
            if resume is not None:
                _continue_where_stopped(learner_of(config), model, venv, resume)
            started = time.perf_counter()
            turns = installed()
            taking = TakeTurns(turns) if turns is not None else None
            statistics = observation_statistics(config)
            callbacks = [c for c in (taking, schedule, statistics, monitor) if c is not None]
            try:
                model.learn(remaining, callback=CallbackList(callbacks),
                            reset_num_timesteps=state is None, tb_log_name=config.name,
                            progress_bar=False)
            finally:
                if taking is not None:
                    taking.give_back()
            log.info("%s: %d steps in %.0f s", config.name, remaining,
                     time.perf_counter() - started)
            monitor.save_checkpoint()
        _select(config, paths, model, monitor, validator)
    finally:
        venv.close()
        validator.close()
    return paths.model


def _model(config: ExperimentConfig, paths: ExperimentFolder, venv
           ) -> tuple[BaseAlgorithm, dict | None]:
    """A resumed model and its bookkeeping, or a fresh model and None."""
    if paths.state.is_file():
        state = read_json(paths.state)
        checkpoint = paths.checkpoints / state.get("model", "latest.zip")  # older folders
        if not checkpoint.is_file():
            raise UserError(f"names the model {checkpoint.name}, which is missing; delete "
                            "the checkpoints folder to start this training again", paths.state)
        model = learner_of(config).load(checkpoint, config, venv, str(paths.tensorboard))
        log.info("%s: resuming at step %d", config.name, model.num_timesteps)
        return model, state
    return learner_of(config).make(config, venv, str(paths.tensorboard)), None


def _load_resume_snapshot(paths: ExperimentFolder, state: dict | None) -> dict[str, Any] | None:
    """The checkpoint's :meth:`TrainingMonitor.resume_snapshot`, or None (a fresh training,
    or a folder from before resume states: it resumes with a fresh episode)."""
    if state is None or "resume" not in state:
        return None
    path = paths.checkpoints / state["resume"]
    try:
        return pickle.loads(path.read_bytes())
    except FileNotFoundError:
        raise UserError(f"names the resume state {path.name}, which is missing; delete the "
                        "checkpoints folder to start this training again", paths.state) from None
    except (pickle.UnpicklingError, EOFError, ValueError, TypeError, AttributeError) as exc:
        raise UserError(f"not a readable resume state ({type(exc).__name__}); delete the "
                        "checkpoints folder to start this training again", path) from None


def _continue_where_stopped(learner: Learner, model: BaseAlgorithm, venv,
                            resume: dict[str, Any]) -> None:
    """Bring the fresh envs to the interrupted episodes' current steps and restore the
    generators, as they were when the checkpoint was written."""
    observations = [venv.env_method("replay_episode", record, indices=i)[0]
                    for i, record in enumerate(resume["episodes"])]
    model._last_obs = np.stack(observations)
    model._last_episode_starts = resume["episode_starts"]
    learner.restore_rollout_state(model, resume.get("learner", {}))
    if resume.get("reward_scaling") is not None:
        venv.ret_rms = resume["reward_scaling"]["ret_rms"]
        venv.returns = resume["reward_scaling"]["returns"]
    torch.set_rng_state(resume["torch"])
    np.random.set_state(resume["numpy"])
    random.setstate(resume["random"])


def _select(config: ExperimentConfig, paths: ExperimentFolder, model: BaseAlgorithm,
            monitor: TrainingMonitor,
            validator: Validator) -> None:
    """Validate each candidate (the top-k checkpoints by training return, the best
    periodically validated ones, the final policy) and save the best as ``model.zip``,
    the final policy as ``final.zip``."""
    final_candidate = Candidate(FINAL, float("-inf"), "")  # path "": the policy in memory
    candidates = merge(monitor.top, monitor.validated_top)
    if not candidates or config.validation.include_final:
        candidates.append(final_candidate)
    final = {k: v.clone() for k, v in model.policy.state_dict().items()}
    validated: dict[int, float] = {}
    results = {}
    seeds = selection_seeds(config)
    for candidate in candidates:
        weights = (torch.load(paths.candidate_file(candidate.path), weights_only=True)
                   if candidate.path else final)
        model.policy.load_state_dict(weights)
        results[candidate.episode] = validator.validate(model.policy, seeds, config.evaluation)
        validated[candidate.episode] = results[candidate.episode]["mean_return"]
    best = choose(validated, candidates)
    model.policy.load_state_dict(final)
    save_model(learner_of(config), model, paths.final)
    model.policy.load_state_dict(torch.load(paths.candidate_file(best.path), weights_only=True)
                                 if best.path else final)
    save_model(learner_of(config), model, paths.model)
    write_json(paths.selection, {
        "chosen_episode": best.episode,
        "seeds": [seeds[0], len(seeds)],  # the first episode seed and how many
        "candidates": [{**asdict(c), "validation": results[c.episode],
                        "train_return": c.train_return if math.isfinite(c.train_return) else None}
                       for c in candidates],
        "lost_episodes": monitor.lost_episodes,
    })
