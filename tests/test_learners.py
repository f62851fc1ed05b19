"""Learners behind one interface: RecurrentPPO trains, acts, resumes and is found by its
model file, through the same stages as PPO."""

from __future__ import annotations

import random

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import sumo_scenario
from agent.config import ExperimentConfig
from agent.envs import EnvFactory
from agent.evaluate.testing import load_policy
from agent.learners import learner, learner_of, learner_of_model, learner_of_policy
from agent.learners.policies import configure_torch
from agent.learners.ppo import PpoLearner
from agent.learners.recurrent import RecurrentPpoLearner
from agent.train.training import save_model
from sumo_scenario.config import EnvConfig
from tests.runs import kill_when, pudrive, read_state, tiny_study

RECURRENT = ("  algorithm: recurrent_ppo\n"
             "  recurrent: {lstm_hidden_size: 16}\n")


def _tiny(algorithm: str) -> ExperimentConfig:
    return ExperimentConfig(
        name="tiny", condition=3, seed=4, algorithm=algorithm,
        recurrent={"lstm_hidden_size": 8},
        env={"limits": {"t_max": 200, "t_bound": 50}},
        ppo={"n_steps": 64, "batch_size": 32, "n_epochs": 1}, learner={"net_arch": [16]})


@pytest.fixture
def models(tmp_path):
    """A saved model of each learner (untrained), by algorithm name."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    configure_torch()
    saved = {}
    for name in ("ppo", "recurrent_ppo"):
        config = _tiny(name)
        venv = DummyVecEnv([EnvFactory(config.env_config())])
        try:
            model = learner_of(config).make(config, venv, None)
            saved[name] = tmp_path / f"{name}.zip"
            save_model(learner_of(config), model, saved[name])
        finally:
            venv.close()
    return saved


def test_a_model_file_names_its_learner_and_a_foreign_file_is_refused(models, tmp_path):
    assert isinstance(learner_of_model(models["ppo"]), PpoLearner)
    assert isinstance(learner_of_model(models["recurrent_ppo"]), RecurrentPpoLearner)
    policy = learner("recurrent_ppo").load(models["recurrent_ppo"]).policy
    assert isinstance(learner_of_policy(policy), RecurrentPpoLearner)
    assert isinstance(learner_of_policy(learner("ppo").load(models["ppo"]).policy),
                      PpoLearner)
    junk = tmp_path / "junk.zip"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ValueError):
        learner_of_model(junk)


@pytest.mark.parametrize(("algorithm", "policy"), [
    ("ppo", "gaussian"), ("ppo", "gaussian_learned"), ("recurrent_ppo", "gaussian"),
    ("recurrent_ppo", "gaussian_learned"), ("ppo", "beta")])
def test_every_learner_starts_at_the_exploration_std(algorithm, policy):
    """A fresh model's action std (a Beta's at the axis' centre) is the exploration
    schedule's at step 0, whichever learner makes it."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agent.learners.beta import centre_std

    configure_torch()
    config = _tiny(algorithm).model_copy(update={
        "policy": policy, "env": {**_tiny(algorithm).env, "action": "signed"},
        "exploration": _tiny(algorithm).exploration.model_copy(update={"initial": 0.3})})
    venv = DummyVecEnv([EnvFactory(config.env_config())])
    try:
        policy_net = learner_of(config).make(config, venv, None).policy
    finally:
        venv.close()
    std = (centre_std(float(policy_net.concentration)) if policy == "beta"
           else float(policy_net.log_std.exp().mean()))
    assert std == pytest.approx(0.3)


def test_a_recurrent_policy_carries_its_memory_within_an_episode_and_forgets_it_at_reset(
        models):
    env = gym.make(sumo_scenario.ENV_ID, config=_tiny("recurrent_ppo").env_config())
    try:
        obs, info = env.reset(seed=3)
        later, _, *_ = env.step(np.array([1.0], dtype=np.float32))
        for evaluation in ("deterministic", "sampled"):
            act = load_policy(str(models["recurrent_ppo"]), EnvConfig(), evaluation)
            act.reset(7)
            first = act(obs, info)
            again = [act(later, info) for _ in range(5)]
            # the same observation, another memory: another action
            assert not np.array_equal(again[0], again[-1])
            act.reset(7)
            assert np.array_equal(act(obs, info), first)
            assert [act(later, info) for _ in range(5)][-1].tolist() == again[-1].tolist()
    finally:
        env.close()


def test_a_recurrent_learner_takes_only_the_gaussian_policy():
    with pytest.raises(ValueError, match="recurrent_ppo has a Gaussian policy"):
        ExperimentConfig(name="x", condition=1, algorithm="recurrent_ppo", policy="beta",
                         env={"action": "signed"})


def test_a_recurrent_study_runs_end_to_end_and_resumes_after_a_kill_to_identical_tables(
        tmp_path):
    """Train, validate, select, test and report with RecurrentPPO through the CLI; a
    copy killed at a random moment after its first checkpoint resumes (the LSTM's
    rollout state restored with the envs and generators) to the same tables."""
    whole, broken = tmp_path / "whole", tmp_path / "broken"
    config = tiny_study(tmp_path, whole, redundancy_episodes=0)
    config.write_text(config.read_text() + "  checkpoint_every: 256\n" + RECURRENT)
    done = pudrive("study", str(config))
    assert done.returncode == 0, done.stderr[-3000:]
    report = (whole / "report.md").read_text()
    assert "| exp3 | `algorithm` | ppo | recurrent_ppo |" in report, report
    assert isinstance(learner_of_model(whole / "exp3" / "model.zip"), RecurrentPpoLearner)
    resumed = tmp_path / "resumed.yaml"
    resumed.write_text(config.read_text().replace(str(whole), str(broken)))
    state = broken / "exp3" / "checkpoints" / "state.json"
    assert kill_when(broken, lambda _: state.is_file(), [str(resumed)],
                      random.uniform(0, 1))
    at = read_state(broken / "exp3")["timesteps"]
    assert at < 1024, "killed after learning"
    last = pudrive("study", str(resumed))
    assert last.returncode == 0, last.stderr[-3000:]
    assert f"| {at}/1024 [" in last.stderr, "did not resume from the checkpoint"
    for table in ("exp3/train_episodes", "exp3/validation", "test/episodes", "test/traces"):
        pd.testing.assert_frame_equal(pd.read_parquet(whole / f"{table}.parquet"),
                                      pd.read_parquet(broken / f"{table}.parquet"),
                                      check_exact=True, obj=table)
    assert (whole / "exp3" / "selection.json").read_bytes() == \
        (broken / "exp3" / "selection.json").read_bytes()
