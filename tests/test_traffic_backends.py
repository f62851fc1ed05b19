"""User traffic in SUMO XML, the shipped traffic examples, and the TraCI backend."""

from __future__ import annotations

import numpy as np
import pytest

from sumo_scenario.bev import VEHICLE
from sumo_scenario.paths import DATA_DIR
from tests.scenes import EGO_FRONT, env_config, front_for, rows_covering, vehicle


@pytest.fixture
def flows(tmp_path):
    """The role vehicles plus two user flows: one car ahead in the ego lane, one oncoming."""
    path = tmp_path / "flows.rou.xml"
    oncoming_pos = 1000.0 - (EGO_FRONT - 2.4 + 20.0 - 2.4)
    path.write_text(
        "<routes>"
        '<vType id="car" length="4.8" width="1.85" minGap="2.5" sigma="0"/>'
        '<vType id="ego_car" length="4.8" width="1.85" minGap="0" accel="3.5" decel="8" '
        'maxSpeed="13.9" sigma="0"/>'
        '<route id="ego_route" edges="ego_road"/><route id="oncoming_route" edges="oncoming_road"/>'
        + vehicle("ego", EGO_FRONT, "ego", vtype="ego_car")
        + vehicle("f1", front_for(10.0), "leader")
        + f'<flow id="ahead" type="car" route="ego_route" begin="0" end="1" number="1" '
          f'departPos="{front_for(30.0)}" departSpeed="0" insertionChecks="none"/>'
        + f'<flow id="towards" type="car" route="oncoming_route" begin="0" end="1" number="1" '
          f'departPos="{oncoming_pos}" departSpeed="0"/>'
        + "</routes>")
    return path


def test_user_flows_are_simulated_drawn_and_perturbed(make_env, flows):
    env = make_env(env_config(flows))
    obs, _ = env.reset(seed=0)
    ids = set(env.kernel.states().ids)
    assert {"ahead.0", "towards.0"} <= ids
    mask = obs[:100].reshape(25, 4)
    assert (mask[rows_covering(30.0), 2] == VEHICLE).all()   # the flow car ahead
    assert (mask[rows_covering(20.0), 0] == VEHICLE).all()   # the oncoming flow car
    env.close()
    hidden = make_env(env_config(flows, perception="c"))
    mask = hidden.reset(seed=0)[0][:100].reshape(25, 4)
    assert not (mask[rows_covering(30.0), 2] == VEHICLE).any()  # ego lane: removed
    assert not (mask[rows_covering(10.0), 2] == VEHICLE).any()
    assert (mask[rows_covering(20.0), 0] == VEHICLE).all()      # oncoming: kept


@pytest.mark.parametrize("example", ["oncoming.rou.xml", "dense.rou.xml"])
def test_shipped_traffic_examples_run(make_env, example):
    env = make_env({"condition": 2, "sumo": {"route_files": [str(DATA_DIR / example)],
                                             "net_file": str(DATA_DIR / "road.net.xml")}})
    env.reset(seed=4)
    seen: set[str] = set()
    for _ in range(600):
        *_, terminated, truncated, _ = env.step(np.array([0.2], dtype=np.float32))
        seen |= set(env.kernel.states().ids)
        if terminated or truncated:
            break
    extra = seen - {"ego", "b", "f1", "f2"}
    assert extra, f"no background vehicle from {example}"


def test_libsumo_and_traci_give_identical_trajectories(make_env):
    def episode(backend: str):
        env = make_env({"condition": 3, "sumo": {"backend": backend}})
        obs, info = env.reset(seed=9)
        rows = [(obs, info["gap"], info["speed"])]
        for _ in range(300):
            action = np.array([0.6 if info["gap"] > 7 else -0.8], dtype=np.float32)
            obs, reward, terminated, truncated, info = env.step(action)
            rows.append((obs, info["gap"], info["speed"], reward))
            if terminated or truncated:
                break
        env.close()
        return rows

    lib, tra = episode("libsumo"), episode("traci")
    assert len(lib) == len(tra)
    for a, b in zip(lib, tra, strict=True):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:] == pytest.approx(b[1:], rel=1e-9, nan_ok=True)


@pytest.mark.parametrize(("backend", "step_length"), [("libsumo", 0.05), ("traci", 0.1)])
def test_the_kernels_counted_time_is_sumos_step_for_step(make_env, backend, step_length):
    env = make_env({"condition": 3, "sumo": {"backend": backend, "step_length": step_length}})
    for seed in (0, 1):
        env.reset(seed=seed)  # the second reloads the running SUMO
        sumo_time = env.kernel._sumo.simulation.getTime
        assert env.kernel.time() == sumo_time()
        for _ in range(300):
            *_, terminated, truncated, _ = env.step(np.array([0.3], dtype=np.float32))
            assert env.kernel.time() == sumo_time()
            if terminated or truncated:
                break
