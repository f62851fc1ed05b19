"""The environment on the real SUMO: API contract, outcomes, determinism, processes."""

from __future__ import annotations

import multiprocessing as mp

import gymnasium as gym
import numpy as np
import pytest

import sumo_scenario
from sumo_scenario.config import LimitsConfig
from sumo_scenario.errors import UserError
from sumo_scenario.perturbation import MpcSchedule


@pytest.mark.parametrize("condition", [1, 2, 3, 4])
def test_gymnasium_and_sb3_checkers(condition):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(sumo_scenario.ENV_ID, condition=condition)
    try:
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    finally:
        env.close()


def run(env, policy, seed: int, options: dict | None = None, limit: int = 10_000):
    """Drive one episode; returns observations, rewards and infos."""
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards, infos = [obs], [], [info]
    for _ in range(limit):
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            return observations, rewards, infos, terminated, truncated
    raise AssertionError("episode did not end")


def gap_keeper(obs, info):
    """Throttle while the true gap exceeds 8 m, else brake."""
    gap = info["gap"]
    return np.array([1.0 if np.isnan(gap) or gap > 8.0 else -1.0], dtype=np.float32)


def constant(value: float):
    return lambda obs, info: np.array([value], dtype=np.float32)


def test_first_step_matches_hand_computation(make_env):
    env = make_env({"condition": 1})
    _, info0 = env.reset(seed=5)
    _, reward, *_, info = env.step(np.array([1.0], dtype=np.float32))
    speed = 0.9 * 3.5 * 0.05  # applied 0.9 throttle from rest for one step [m/s]
    assert info["throttle"] == pytest.approx(0.9)
    assert info["speed"] == pytest.approx(speed, rel=1e-6)
    assert info["travelled"] == pytest.approx(speed * 0.05, rel=1e-4)
    assert reward == pytest.approx((3 + 2 * (1 - 1 / 7500)) * speed * 0.05, rel=1e-3)
    assert info["reward_terms"]["progress"] == pytest.approx(reward)
    assert info0["gap"] == pytest.approx(10.0, abs=2.0 + 1e-6)


def test_outcomes_reached_by_scripted_drivers(make_env):
    env = make_env({"condition": 1})
    *_, rewards, infos, terminated, _ = run(env, gap_keeper, seed=1)
    assert infos[-1]["outcome"] == "success" and terminated and rewards[-1] == 100.0
    assert infos[-1]["travelled"] >= 150.0
    *_, rewards, infos, terminated, _ = run(env, constant(1.0), seed=1)
    assert infos[-1]["outcome"] == "collision" and terminated and rewards[-1] == -50.0
    *_, rewards, infos, terminated, _ = run(env, constant(-1.0), seed=1)
    assert infos[-1]["outcome"] == "stuck" and terminated and rewards[-1] == -50.0
    assert infos[-1]["step"] == 500
    env.close()
    short = make_env({"condition": 1, "limits": LimitsConfig(t_max=600).model_dump()})

    def creep(obs, info):  # drive 4 m, then stand
        return np.array([0.3 if info["travelled"] < 4.0 else -1.0], dtype=np.float32)

    *_, rewards, infos, terminated, truncated = run(short, creep, seed=1)
    assert infos[-1]["outcome"] == "timeout" and truncated and not terminated
    assert rewards[-1] == -50.0 and infos[-1]["step"] == 600


def test_same_seed_same_episode_different_seed_different_leaders(make_env):
    env = make_env({"condition": 2})
    obs_a, rew_a, info_a, *_ = run(env, gap_keeper, seed=11)
    obs_b, rew_b, info_b, *_ = run(env, gap_keeper, seed=11)
    assert rew_a == rew_b
    assert all(np.array_equal(x, y) for x, y in zip(obs_a, obs_b, strict=True))
    assert _comparable(info_a) == _comparable(info_b)
    _, _, info_c, *_ = run(env, gap_keeper, seed=12)
    assert [i["gap"] for i in info_c[:400]] != [i["gap"] for i in info_a[:400]]
    assert info_c[0]["mpc_schedule"] != info_a[0]["mpc_schedule"]


def _comparable(infos):
    return [{k: v for k, v in i.items() if k != "gap" and k != "centre_distance"}
            | {"gap": round(i["gap"], 9)} for i in infos]


def test_replayed_mpc_schedule_gives_the_same_episode(make_env):
    env = make_env({"condition": 3})
    obs_a, rew_a, info_a, *_ = run(env, gap_keeper, seed=21)
    schedule = info_a[-1]["mpc_schedule"]
    assert schedule == info_a[0]["mpc_schedule"]
    assert [i["case"] for i in info_a] == [
        MpcSchedule.from_records(schedule).case_at(i["step"]) for i in info_a]
    obs_b, rew_b, *_ = run(env, gap_keeper, seed=21, options={"mpc_schedule": schedule})
    assert rew_a == rew_b and all(np.array_equal(x, y) for x, y in zip(obs_a, obs_b, strict=True))
    # on another seed, whose own schedule differs, the replayed schedule is the one in force
    *_, own, _, _ = run(env, gap_keeper, seed=22)
    assert own[0]["mpc_schedule"] != schedule
    *_, replayed, _, _ = run(env, gap_keeper, seed=22, options={"mpc_schedule": schedule})
    assert replayed[0]["mpc_schedule"] == schedule
    assert [i["case"] for i in replayed] == [
        MpcSchedule.from_records(schedule).case_at(i["step"]) for i in replayed]
    other = [(0, 7500, "c")]
    *_, info_c, _, _ = run(env, gap_keeper, seed=21, options={"mpc_schedule": other})
    assert {i["case"] for i in info_c} == {"c"}


def test_sumo_driver_completes_route_without_collision(make_env):
    env = make_env({"condition": 1, "ego_driver": "sumo"})
    for seed in range(3):
        *_, infos, _, _ = run(env, constant(0.0), seed=seed)
        assert infos[-1]["outcome"] == "success", infos[-1]


def test_second_live_libsumo_env_is_refused(make_env):
    first = make_env({"condition": 1})
    first.reset(seed=0)
    second = make_env({"condition": 1})
    with pytest.raises(RuntimeError, match="one simulation per process"):
        second.reset(seed=0)
    first.close()
    second.reset(seed=0)  # works once the first is closed


def test_render_draws_a_frame_and_masks_hold_true_and_perceived(make_env):
    from sumo_scenario.render import FRAME_SIZE

    env = make_env({"perception": "c"}, render_mode="rgb_array")
    env.reset(seed=0)
    picture = env.render()
    assert picture.shape == (FRAME_SIZE[1], FRAME_SIZE[0], 3) and picture.dtype == np.uint8
    true_mask, perceived = env.masks()
    assert (true_mask == 42).sum() > (perceived == 42).sum()
    assert make_env({"perception": "e"}).render() is None  # no render mode: no frame


@pytest.mark.parametrize("method", ["spawn", "forkserver"])
def test_subprocess_vector_env(method):
    from stable_baselines3.common.vec_env import SubprocVecEnv

    if method not in mp.get_all_start_methods():
        pytest.skip(f"{method} unavailable")
    vec = SubprocVecEnv([_make_env_fn(s) for s in (3, 4)], start_method=method)
    try:
        assert [c.condition for c in vec.get_attr("config")] == [3, 4]
        vec.seed(7)
        obs = vec.reset()
        assert obs.shape == (2, 110)
        for _ in range(5):
            obs, _, _, infos = vec.step(np.ones((2, 1), dtype=np.float32))
        assert obs.shape == (2, 110) and len(infos) == 2
        assert infos[1]["case"] == "e" and not obs[1, 106:].any()  # condition 4: zeros
    finally:
        vec.close()


def _make_env_fn(condition: int):
    return _EnvFactory(condition)


class _EnvFactory:
    def __init__(self, condition: int):
        self.condition = condition

    def __call__(self):
        import sumo_scenario  # registers the id in the child

        return gym.make(sumo_scenario.ENV_ID, condition=self.condition)


def test_config_errors_are_one_line(make_env):
    from sumo_scenario.env import UncertainPerceptionEnv

    cases = [({"conditionn": 1}, "conditionn: unknown key"),
             ({"limits": {"t_max": -5}}, "limits.t_max"),
             ({"limits": {"t_bound": 900, "t_max": 600}}, "t_bound (900) must not exceed"),
             ({"condition": 7}, "condition"),
             ({"sumo": {"observe_range": 10}}, "sumo.observe_range: must be at least"),
             ({"condition": 1, "perception": "mpc"}, "condition 1 means perception='e'")]
    for config, expected in cases:
        with pytest.raises(UserError) as err:
            UncertainPerceptionEnv(config)
        assert expected in str(err.value) and "\n" not in str(err.value)
