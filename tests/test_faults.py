"""A dead or failing SUMO mid-episode: a clear env error, and training carries on."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from agent.envs import LOST, RestartOnFailure
from sumo_scenario.errors import SimulationError


def kill_sumo(env) -> None:
    os.kill(env.kernel.pid, signal.SIGKILL)
    os.waitpid(env.kernel.pid, 0)


def test_dead_sumo_gives_a_clear_error_and_reset_recovers(make_env):
    env = make_env({"condition": 1, "sumo": {"backend": "traci"}})
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.array([0.5], dtype=np.float32))
    kill_sumo(env)
    with pytest.raises(SimulationError, match="SUMO failed during the episode"):
        env.step(np.array([0.5], dtype=np.float32))
    obs, info = env.reset(seed=0)  # a fresh SUMO
    assert info["step"] == 0 and obs.shape == (106,)
    env.step(np.array([0.5], dtype=np.float32))


def test_training_wrapper_restarts_and_counts_the_lost_episode(make_env):
    env = make_env({"condition": 1, "sumo": {"backend": "traci"}})
    wrapped = RestartOnFailure(env)
    wrapped.reset(seed=0)
    wrapped.step(np.array([0.5], dtype=np.float32))
    kill_sumo(env)
    _, reward, terminated, truncated, info = wrapped.step(np.array([0.5], dtype=np.float32))
    assert truncated and not terminated and reward == 0.0
    assert info["outcome"] == LOST and "SUMO failed" in info["error"]
    assert wrapped.lost == 1 and info["step"] == 0
    *_, info = wrapped.step(np.array([0.5], dtype=np.float32))
    assert info["step"] == 1
