"""Reference drivers: IDM on the true state never collides in case e; IDM on the
perceived mask collides in case a, where it cannot see the braking leader."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from agent.evaluate.drivers import IdmDriver, IdmParameters, idm_acceleration
from agent.evaluate.episodes import run_episode
from sumo_scenario.config import EnvConfig


def test_idm_acceleration_values():
    p = IdmParameters()
    assert idm_acceleration(0.0, math.inf, 0.0, p) == pytest.approx(1.5)
    # at the desired gap s* = 2 + 5·1.5 = 9.5 m and no closing speed: free term minus 1
    free = 1 - (5 / 13.9) ** 4
    assert idm_acceleration(5.0, 9.5, 0.0, p) == pytest.approx(1.5 * (free - 1))
    assert idm_acceleration(5.0, 3.0, 2.0, p) < -3.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_true_state_idm_never_collides_on_correct_perception(make_env, seed):
    env = make_env({"perception": "e"})
    episode = run_episode(env, IdmDriver("true"), seed=300 + seed)
    assert episode.metrics["outcome"] == "success"
    assert episode.metrics["brake_frequency"] > 0  # it did brake for the leaders


@pytest.mark.parametrize("seed", [0, 1])
def test_mask_idm_collides_when_f1_is_invisible(make_env, seed):
    env = make_env({"perception": "a"})
    episode = run_episode(env, IdmDriver("mask"), seed=300 + seed)
    assert episode.metrics["outcome"] == "collision"
    assert episode.metrics["collision_with"] == "f1"  # it drove into the hidden leader
    env.close()
    seen = make_env({"perception": "e"})
    safe = run_episode(seen, IdmDriver("mask"), seed=300 + seed).metrics
    assert (safe["outcome"], safe["collision_with"]) == ("success", "")


def test_mask_gap_reads_the_ego_lane_column():
    driver = IdmDriver("mask")
    obs = np.zeros(106, dtype=np.float32)
    mask = obs[:100].reshape(25, 4)
    mask[:] = 90
    mask[19:21, 2] = 42  # the ego
    assert driver.mask_gap(obs) == math.inf
    mask[13:15, 2] = 42  # a car whose nearest cell is row 14: its rear edge 10 m ahead
    assert driver.mask_gap(obs) == pytest.approx(10.0 - 2.4)
    mask[5, 0] = 42  # an oncoming car does not count
    assert driver.mask_gap(obs) == pytest.approx(7.6)


def test_pedal_actions_drive_the_same_episode_as_signed_ones(make_env):
    """The two action modes are one model: a driver that encodes its signed action as
    pedals drives the same episode, step for step."""
    runs = {}
    for mode in ("signed", "pedals"):
        env = make_env({"perception": "e", "action": mode, "leaders": {"cruise_speed": 2.1}})
        assert env.action_space.shape == ((1,) if mode == "signed" else (2,))
        episode = run_episode(env, IdmDriver("true", EnvConfig(action=mode)), seed=301)
        runs[mode] = episode.trace.column("speed"), episode.metrics
        env.close()
    np.testing.assert_array_equal(runs["signed"][0], runs["pedals"][0])
    assert pd.Series(runs["signed"][1]).equals(pd.Series(runs["pedals"][1]))  # NaN == NaN
    # the leaders' cruise override took effect: IDM cannot average more than 2.1 m/s
    assert runs["signed"][1]["mean_speed"] < 2.1


def test_leader_override_replaces_the_route_files_profile(make_env):
    env = make_env({"perception": "e", "leaders": {"cruise_speed": 2.1, "hold": 0.5}})
    profiles = env.controller.profiles
    assert {p.cruise_speed for p in profiles.values()} == {2.1}
    assert {p.hold for p in profiles.values()} == {0.5}
    assert {p.decel for p in profiles.values()} == {3.0}  # the file's value stays
