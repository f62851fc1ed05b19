"""The uncertain-traffic scenario: per-episode draws, reproducible and paired."""

from __future__ import annotations

import numpy as np

from sumo_scenario.paths import DATA_DIR

CONFIG = {"sumo": {"sumocfg": str(DATA_DIR / "uncertain.sumocfg")}, "traffic": {},
          "perception": "e"}
LEADERS = ("f1", "f2", "f3")


def _start(env, seed: int) -> dict:
    """Who is ahead and behind at the episode's first step, their gaps and profiles."""
    _, info = env.reset(seed=seed)
    states = env.unwrapped._episode.states
    ego = states.index("ego")
    here = states.lane_pos[ego]
    ahead = sorted((states.lane_pos[states.index(v)] - here, v) for v in LEADERS
                   if v in states.ids)
    profiles = {leader.vid: (leader.profile.cruise_speed, leader.profile.period,
                             leader.profile.decel) for leader in env.unwrapped.controller.leaders}
    return {"ahead": ahead, "follower": "b" in states.ids, "profiles": profiles,
            "gap": info["gap"], "mask": env.unwrapped._episode.perceived.copy()}


def _same(a: dict, b: dict) -> bool:
    return (a["ahead"] == b["ahead"] and a["follower"] == b["follower"]
            and a["profiles"] == b["profiles"] and np.array_equal(a["mask"], b["mask"]))


def test_draws_are_reproducible_differ_between_seeds_and_include_an_empty_lane(make_env):
    env = make_env(CONFIG)
    starts = [_start(env, seed) for seed in range(30)]
    assert _same(starts[4], _start(env, 4))  # the same seed: the same traffic
    counts = {len(s["ahead"]) for s in starts}
    assert counts == {0, 1, 2, 3}
    assert {s["follower"] for s in starts} == {True, False}
    assert len({s["ahead"][0][0] for s in starts if s["ahead"]}) > 10  # gaps vary
    first = [s["ahead"][0][0] - 4.8 for s in starts if s["ahead"]]  # f1's bumper gap
    assert min(first) < 20 and max(first) > 40  # from close to beyond the mask's reach
    speeds = {p[0] for s in starts for p in s["profiles"].values()}
    assert len(speeds) > 10 and all(1.5 <= v <= 12.0 for v in speeds)
    empty = next(s for s in starts if not s["ahead"])
    assert np.isnan(empty["gap"]) and not empty["profiles"]
    ego_column = empty["mask"][:, 2]
    assert (ego_column[:18] != 42).all()  # nothing ahead of the ego in its lane is drawn


def test_a_paired_episode_is_the_same_for_every_agent(make_env):
    env = make_env({**CONFIG, "perception": "mpc", "uncertainty_info": True})
    informed = _start(env, 11)
    env.close()
    plain = _start(make_env({**CONFIG, "perception": "mpc"}), 11)
    assert informed["ahead"] == plain["ahead"] and informed["profiles"] == plain["profiles"]


def test_without_draws_the_file_traffic_is_unchanged(make_env):
    env = make_env({"sumo": {"sumocfg": str(DATA_DIR / "uncertain.sumocfg")},
                    "perception": "e"})
    start = _start(env, 2)
    assert [v for _, v in start["ahead"]] == list(LEADERS) and start["follower"]
    assert {p[0] for p in start["profiles"].values()} == {2.1}


def test_draws_the_files_and_the_road_cannot_give_are_refused(make_env):
    import pytest

    from sumo_scenario.errors import UserError

    uncertain = {"sumocfg": str(DATA_DIR / "uncertain.sumocfg")}
    for config, says in (
            ({"sumo": uncertain, "traffic": {"leaders": [5, 9]}}, "env.traffic.leaders"),
            ({"traffic": {"leaders": [3, 3]}}, "has 2 scripted leaders"),
            ({"traffic": {"followers": [2, 2]}}, "env.traffic.followers"),
            ({"traffic": {"first_gap": [500, 500]}}, "beyond what the env observes"),
            ({"traffic": {"spacing": [500, 500], "leaders": [2, 2]}}, "sumo.observe_range")):
        env = make_env({**config, "perception": "e"})
        with pytest.raises(UserError, match=says):
            env.reset(seed=1)
        env.close()
    for fine in ({"sumo": uncertain, "traffic": {}}, {"traffic": {"leaders": [2, 2]}}):
        env = make_env({**fine, "perception": "e"})
        env.reset(seed=1)
        env.close()
