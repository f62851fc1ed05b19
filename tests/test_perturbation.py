"""Each case removes exactly the vehicles the specification names, with background traffic too."""

from __future__ import annotations

import numpy as np
import pytest

from sumo_scenario.bev import VEHICLE
from sumo_scenario.config import MpcConfig
from sumo_scenario.perturbation import MpcSchedule, invisible, one_hot
from tests.scenes import EGO_FRONT, env_config, front_for, rows_covering, vehicle, write_routes

#: vehicle id → centre offset ahead of the ego centre [m]; all in the ego lane but "onc"
PLACES = {"b": -5.8, "near": 10.0, "mid": 25.0, "far": 38.0}
HIDDEN = {
    "a": {"near"},
    "b": {"b"},
    "c": {"near", "mid", "far"},
    "d": {"b", "near", "mid", "far"},
    "e": set(),
}


@pytest.fixture
def crowded(tmp_path):
    """Ego, follower, two declared leaders (ids swapped: 'f2' is nearer), a background car
    in the ego lane, and an oncoming car."""
    return write_routes(tmp_path / "crowded.rou.xml", [
        vehicle("b", front_for(PLACES["b"]), "follower"),
        vehicle("ego", EGO_FRONT, "ego", vtype="ego_car"),
        vehicle("f2", front_for(PLACES["near"]), "leader"),
        vehicle("f1", front_for(PLACES["mid"]), "leader"),
        vehicle("bg", front_for(PLACES["far"])),
        vehicle("onc", 1000.0 - (EGO_FRONT - 2.4 + 15.0 - 2.4), edge="oncoming_road"),
    ])


def drawn(mask: np.ndarray, centre_ahead: float, col: int = 2) -> bool:
    rows = rows_covering(centre_ahead)
    cells = mask[rows, col] == VEHICLE
    assert cells.all() or not cells.any(), "a vehicle is drawn only in part"
    return bool(cells.all())


@pytest.mark.parametrize("case", sorted(HIDDEN))
@pytest.mark.parametrize("info", [False, True])
def test_case_removes_exactly_its_vehicles(make_env, crowded, case, info):
    env = make_env(env_config(crowded, perception=case, uncertainty_info=info))
    obs, reset_info = env.reset(seed=3)
    assert obs.shape == ((110,) if info else (106,))
    mask = obs[:100].reshape(25, 4)
    for vid, ahead in PLACES.items():
        assert drawn(mask, ahead) == (vid not in HIDDEN[case]), f"{vid} in case {case}"
    assert drawn(mask, 0.0), "the ego is always drawn"
    assert drawn(mask, 15.0, col=0), "the oncoming car is never removed"
    if info:
        np.testing.assert_array_equal(obs[106:], one_hot(case))
    assert reset_info["case"] == case


def test_scenario_four_shows_zeros(make_env, crowded):
    env = make_env(env_config(crowded, condition=4))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (110,)
    assert not obs[106:].any()


def test_invisible_recomputes_roles_from_positions():
    in_lane = np.array([True, True, True, True, False])
    offset = np.array([0.0, 30.0, 12.0, -8.0, 5.0])  # ego, far, near, behind, other lane
    assert invisible("a", in_lane, offset, 0).tolist() == [False, False, True, False, False]
    assert invisible("b", in_lane, offset, 0).tolist() == [False, False, False, True, False]
    assert invisible("c", in_lane, offset, 0).tolist() == [False, True, True, False, False]
    assert invisible("d", in_lane, offset, 0).tolist() == [False, True, True, True, False]
    assert not invisible("e", in_lane, offset, 0).any()


def test_one_hot_order():
    assert one_hot("a").tolist() == [1, 0, 0, 0]
    assert one_hot("b").tolist() == [0, 1, 0, 0]
    assert one_hot("c").tolist() == [0, 0, 1, 0]
    assert one_hot("d").tolist() == [0, 0, 0, 1]
    assert one_hot("e").tolist() == [0, 0, 0, 0]


def test_mpc_schedule_draws_cases_and_intervals():
    rng = np.random.default_rng(0)
    schedule = MpcSchedule.draw(MpcConfig(), rng, 20000)
    cases = [iv.case for iv in schedule.intervals]
    lengths = {iv.length for iv in schedule.intervals}
    assert set(cases) == {"a", "b", "c", "d", "e"}
    assert lengths == {50, 100, 150, 200, 400}
    first = schedule.intervals[1]
    assert schedule.case_at(first.start) == first.case
    assert schedule.case_at(first.start - 1) == schedule.intervals[0].case
    assert MpcSchedule.from_records(schedule.records()).records() == schedule.records()
    with pytest.raises(ValueError):
        MpcSchedule.from_records([(0, 50, "a"), (60, 50, "b")])


@pytest.mark.parametrize("info", [False, True])
def test_blind_hides_every_vehicle_but_the_ego(make_env, crowded, info):
    # an estimator that flags every correct frame: the blind control still tells the
    # informed agent its perception is correct (zeros)
    config = env_config(crowded, perception="blind", uncertainty_info=info,
                        uncertainty={"false_alarm_rate": 1.0})
    env = make_env(config)
    obs, reset_info = env.reset(seed=3)
    for _ in range(3):
        mask = obs[:100].reshape(25, 4)
        assert (mask == VEHICLE).sum() == (mask[rows_covering(0.0), 2] == VEHICLE).sum() == 2
        for vid, ahead in PLACES.items():
            assert not drawn(mask, ahead), vid
        assert not drawn(mask, 15.0, col=0), "the oncoming car is hidden too"
        if info:
            assert not obs[106:].any()
        obs, _, _, _, step_info = env.step(np.zeros(1))
        assert step_info["case"] == "blind" and step_info["reported_case"] == "e"
    assert reset_info["case"] == "blind"


def test_invisible_blind_keeps_only_the_ego():
    in_lane = np.array([True, True, False, True])
    offset = np.array([5.0, 0.0, 3.0, -8.0])
    assert invisible("blind", in_lane, offset, 1).tolist() == [True, False, True, True]


def test_blind_is_a_fixed_case_not_an_mpc_case():
    from sumo_scenario.config import EnvConfig

    with pytest.raises(ValueError):
        EnvConfig.model_validate({"perception": "mpc", "mpc": {"cases": ["a", "blind"]}})


def test_rear_cases_hide_every_rear_vehicle():
    # ego, two rear vehicles, one ahead, one rear vehicle in the other lane
    in_lane = np.array([True, True, True, True, False])
    offset = np.array([0.0, -6.0, -15.0, 12.0, -6.0])
    assert invisible("b", in_lane, offset, 0).tolist() == [False, True, True, False, False]
    assert invisible("d", in_lane, offset, 0).tolist() == [False, True, True, True, False]
    assert invisible("a", in_lane, offset, 0).tolist() == [False, False, False, True, False]


def test_mpc_switches_case_mid_episode(make_env, crowded):
    schedule = [(0, 2, "e"), (2, 2, "a"), (4, 2, "c"), (6, 7494, "b")]
    env = make_env(env_config(crowded, perception="mpc", uncertainty_info=True))
    obs, info = env.reset(seed=3, options={"mpc_schedule": schedule})
    seen = []
    for step in range(8):
        case = info["case"]
        assert case == MpcSchedule.from_records(schedule).case_at(step)
        mask = obs[:100].reshape(25, 4)
        for vid, ahead in PLACES.items():
            assert drawn(mask, ahead) == (vid not in HIDDEN[case]), f"{vid} at step {step}"
        np.testing.assert_array_equal(obs[106:], one_hot(case))
        seen.append(case)
        obs, _, _, _, info = env.step(np.zeros(1))
    assert seen == ["e", "e", "a", "a", "c", "c", "b", "b"]
