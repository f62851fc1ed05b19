"""The information controls tell an informed agent exactly what they say they do."""

from __future__ import annotations

import numpy as np

from sumo_scenario.perturbation import MpcSchedule

CELLS, NON_VISUAL = 100, 6


def _episode(env, seed: int, steps: int = 1200):
    obs, info = env.reset(seed=seed)
    rows = [(obs, info)]
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(np.array([-1.0, 1.0]))  # stand still
        rows.append((obs, info))
        if terminated or truncated:
            break
    return rows


def test_told_zeros_says_correct_at_every_step(make_env):
    env = make_env({"condition": 3, "action": "pedals", "uncertainty": {"told": "zeros"},
                    "limits": {"t_max": 7500, "t_bound": 7500}})
    rows = _episode(env, seed=5, steps=600)
    assert {info["case"] for _, info in rows} != {"e"}  # the truth does switch
    for obs, info in rows:
        assert info["reported_case"] == "e"
        assert not obs[CELLS + NON_VISUAL:].any()


def test_told_random_is_a_drawn_case_per_interval(make_env):
    env = make_env({"condition": 3, "action": "pedals", "uncertainty": {"told": "random"},
                    "limits": {"t_max": 7500, "t_bound": 7500}})
    vectors = env.estimator
    same, intervals = 0, 0
    for seed in range(6):
        rows = _episode(env, seed, steps=3000)
        schedule = MpcSchedule.from_records(rows[0][1]["mpc_schedule"])
        told_per_interval: dict[int, set[str]] = {}
        for obs, info in rows:
            k = schedule.interval_at(info["step"])
            told_per_interval.setdefault(k, set()).add(info["reported_case"])
            np.testing.assert_array_equal(obs[CELLS + NON_VISUAL:],
                                          vectors.vector(info["reported_case"]))
        for k, told in told_per_interval.items():
            assert len(told) == 1, "the told case switches only when the interval does"
            intervals += 1
            same += told == {schedule.intervals[k].case}
    # independent of the truth: told == true in about 1 of 5 intervals (5 MPC cases)
    assert intervals > 40
    assert 0.05 < same / intervals < 0.4
    # the same seed tells the same
    first = [i["reported_case"] for _, i in _episode(env, 3, 500)]
    assert first == [i["reported_case"] for _, i in _episode(env, 3, 500)]
