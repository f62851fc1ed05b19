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


UNCERTAIN = {"sumo": {"sumocfg": "sumo_scenario/data/uncertain.sumocfg"}, "traffic": {}}


@pytest.mark.parametrize("seed", [100_004, 100_014])
def test_informed_idm_told_correct_throughout_drives_exactly_as_mask_idm(make_env, seed):
    """Told "correct" at every step (the zeros control) on the MPC, ``idm_informed`` is
    ``idm_mask``: the same actions, hence the same episode, step for step."""
    from agent.evaluate.drivers import make_driver

    runs = []
    for name, extra in (("idm_informed", {"uncertainty_info": True,
                                          "uncertainty": {"told": "zeros"}}),
                        ("idm_mask", {})):
        env = make_env({**UNCERTAIN, "perception": "mpc", **extra})
        runs.append(run_episode(env, make_driver(name, env.config), seed))
        env.close()
    assert set(runs[0].trace.column("active_case")) != {"e"}  # perception did fail
    for column in ("speed", "throttle", "brake"):
        np.testing.assert_array_equal(runs[0].trace.column(column),
                                      runs[1].trace.column(column))
    assert runs[0].metrics["return"] == runs[1].metrics["return"]


def test_informed_idm_slows_behind_the_hidden_leader_where_mask_idm_does_not(make_env):
    """Case a all episode long in the paper's scene: ``idm_mask`` drives into the f1 it
    cannot see; told a, ``idm_informed`` follows a phantom of f1 and does not."""
    from agent.evaluate.drivers import make_driver

    runs = {}
    for name, informed in (("idm_mask", False), ("idm_informed", True)):
        env = make_env({"perception": "a", "uncertainty_info": informed})
        runs[name] = run_episode(env, make_driver(name, env.config), seed=300)
        env.close()
    blind, told = (runs[n] for n in ("idm_mask", "idm_informed"))
    assert blind.metrics["outcome"] == "collision"
    assert told.metrics["outcome"] != "collision"
    steps = len(blind.trace.rows)
    faster = blind.trace.column("speed") - told.trace.column("speed")[:steps]
    assert faster.max() > 1.0  # [m/s]: it slowed where idm_mask did not


def test_informed_idm_phantom_starts_at_the_last_sighting_and_brakes(make_env):
    """A constructed observation: f1 seen 10 m ahead while told e, then told a with the
    mask empty. The phantom starts where f1 was and brakes at the leaders' hardest
    deceleration, so the driver brakes; ``idm_mask`` on the same frames speeds up."""
    from agent.evaluate.drivers import InformedIdmDriver, make_driver

    config = EnvConfig(perception="mpc", uncertainty_info=True)
    informed, mask = InformedIdmDriver(config), make_driver("idm_mask", config)
    layout = informed.layout
    seen = np.zeros(layout.size, dtype=np.float32)
    grid = layout.mask(seen)
    grid[:] = 90
    grid[19:21, 2] = 42  # the ego
    grid[13:15, 2] = 42  # f1, its rear edge 10 m ahead of the ego's centre
    seen[layout.at(layout.SPEED_KMH)] = 5.0 * 3.6
    hidden = seen.copy()
    layout.mask(hidden)[13:15, 2] = 90
    hidden[layout.information] = [1, 0, 0, 0]  # told a
    for driver in (informed, mask):
        for _ in range(25):
            driver(seen, {})
    # seen at a constant 7.6 m gap while the ego drove 25 steps at 5 m/s: f1 at 5 m/s
    assert informed._sighting == pytest.approx((25 * 0.25 + 7.6, 5.0))
    told, untold = informed(hidden, {}), mask(hidden, {})
    assert float(told[0]) < 0 < float(untold[0])  # brakes; idm_mask accelerates
    assert informed._phantom == pytest.approx((25 * 0.25 + 7.6 + 4.85 * 0.05, 5.0 - 0.15))


def test_blind_best_drives_a_constant_speed_whatever_it_sees(make_env):
    from agent.evaluate.drivers import make_driver

    env = make_env({"perception": "e"})
    episode = run_episode(env, make_driver("blind_best", env.config, 2.0), seed=301)
    speeds = episode.trace.column("speed")
    assert speeds.max() <= 2.0 + 0.05
    assert np.mean(np.abs(speeds[len(speeds) // 2:] - 2.0)) < 0.05
    with pytest.raises(ValueError, match="searched speed"):
        make_driver("blind_best", env.config)
