"""Imperfect uncertainty information and the failure cases g, p, x."""

from __future__ import annotations

import numpy as np
import pytest

from sumo_scenario.bev import ROAD, VEHICLE
from sumo_scenario.config import EnvConfig, EstimatorConfig
from sumo_scenario.errors import UserError
from sumo_scenario.estimator import UncertaintyEstimator
from tests.scenes import EGO_FRONT, env_config, front_for, rows_covering, vehicle, write_routes

CASES = ("a", "b", "c", "d")
N = 20_000


def truth(rng: np.random.Generator) -> list[str]:
    """A long MPC-like sequence of true cases, in stretches of 50 steps."""
    return [c for c in rng.choice(["a", "b", "c", "d", "e"], N // 50) for _ in range(50)]


def binomial_ok(hits: int, n: int, p: float) -> bool:
    return abs(hits - n * p) <= 4 * np.sqrt(n * p * (1 - p)) + 1


@pytest.mark.parametrize(("miss", "false_alarm"), [(0.0, 0.0), (0.1, 0.0), (0.3, 0.05),
                                                  (0.5, 0.2)])
def test_estimator_rates_match_the_config(miss, false_alarm):
    est = UncertaintyEstimator(EstimatorConfig(miss_rate=miss, false_alarm_rate=false_alarm),
                               CASES, ("a", "b", "c", "d", "e"))
    est.reset(np.random.default_rng(7))
    cases = truth(np.random.default_rng(1))
    reports = [est.report(c) for c in cases]
    perturbed = [r for c, r in zip(cases, reports, strict=True) if c != "e"]
    correct = [r for c, r in zip(cases, reports, strict=True) if c == "e"]
    assert binomial_ok(perturbed.count("e"), len(perturbed), miss)
    assert binomial_ok(sum(r != "e" for r in correct), len(correct), false_alarm)
    # a perturbed frame that is flagged is flagged as its own case
    assert all(r in ("e", c) for c, r in zip(cases, reports, strict=True) if c != "e")


def test_estimator_delay_shifts_the_report():
    est = UncertaintyEstimator(EstimatorConfig(delay=7), CASES, ("a", "b", "c", "d", "e"))
    est.reset(np.random.default_rng(0))
    cases = truth(np.random.default_rng(2))
    reports = [est.report(c) for c in cases]
    assert reports[7:] == cases[:-7]


def test_confidence_vectors():
    prior = ("a", "b", "c", "d", "e")
    onehot = UncertaintyEstimator(EstimatorConfig(), CASES, prior)
    assert onehot.vector("c").tolist() == [0, 0, 1, 0] and not onehot.vector("e").any()
    miscal = UncertaintyEstimator(EstimatorConfig(confidence=0.8), CASES, prior)
    assert miscal.vector("a") == pytest.approx([0.8, 0, 0, 0])
    assert miscal.vector("e") == pytest.approx([0.05] * 4)
    cal = UncertaintyEstimator(EstimatorConfig(miss_rate=0.3, false_alarm_rate=0.2,
                                               confidence="calibrated"), CASES, prior)
    # report a: P(a | a) = 0.2·0.7 / (0.2·0.7 + 0.2·0.2/4)
    assert cal.vector("a")[0] == pytest.approx(0.14 / (0.14 + 0.01))
    # report e: P(a | e) = 0.2·0.3 / (4·0.2·0.3 + 0.2·0.8)
    assert cal.vector("e") == pytest.approx([0.06 / 0.4] * 4)


def test_uncertainty_vector_in_the_observation(make_env):
    env = make_env({"condition": 3, "uncertainty": {"miss_rate": 1.0}})
    obs, info = env.reset(seed=0)
    for _ in range(300):
        obs, *_, info = env.step(np.array([0.0], dtype=np.float32))
        assert not obs[106:].any() and info["reported_case"] == "e"


@pytest.fixture
def lane(tmp_path):
    return write_routes(tmp_path / "lane.rou.xml", [
        vehicle("ego", EGO_FRONT, "ego", vtype="ego_car"),
        vehicle("f1", front_for(20.0), "leader"),
    ])


def vehicle_rows(obs: np.ndarray) -> set[int]:
    return {int(r) for r in np.flatnonzero(obs[:100].reshape(25, 4)[:, 2] == VEHICLE)}


def test_ghost_adds_a_car_in_the_ego_lane(make_env, lane):
    env = make_env(env_config(lane, perception="g", uncertainty_info=True,
                              failures={"extra_cases": ["g"], "ghost_distance": [10.0, 10.0]}))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (111,) and obs[106:].tolist() == [0, 0, 0, 0, 1]
    expected = set(rows_covering(0.0)) | set(rows_covering(20.0)) | set(rows_covering(10.0))
    assert vehicle_rows(obs) == expected


@pytest.fixture
def two_lanes(tmp_path):
    """The ego, f1 20 m ahead, and a parked car in the opposite lane 15 m ahead."""
    return write_routes(tmp_path / "two.rou.xml", [
        vehicle("ego", EGO_FRONT, "ego", vtype="ego_car"),
        vehicle("f1", front_for(20.0), "leader"),
        vehicle("onc", 1000.0 - (EGO_FRONT - 2.4 + 15.0 - 2.4), edge="oncoming_road"),
    ])


def column_rows(obs: np.ndarray, col: int) -> set[int]:
    return {int(r) for r in np.flatnonzero(obs[:100].reshape(25, 4)[:, col] == VEHICLE)}


def test_position_error_moves_ego_lane_vehicles_only(make_env, two_lanes):
    error = 6.0  # [m]: at most 3 cells of 2 m either way
    env = make_env(env_config(two_lanes, perception="p", failures={"position_error": error}))
    true_f1, true_onc = set(rows_covering(20.0)), set(rows_covering(15.0))
    shifts = set()
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        assert column_rows(obs, 0) == true_onc  # the other lane's car is never moved
        f1 = column_rows(obs, 2) - set(rows_covering(0.0))  # the ego stays where it is
        assert set(rows_covering(0.0)) <= column_rows(obs, 2)
        # rows count down the road: a shift of s metres moves f1 by about s / 2 rows
        shift = 2.0 * (min(true_f1) - min(f1))
        assert abs(shift) <= error + 2.0 and len(f1) in (2, 3)  # a 4.8 m car, 2 m cells
        shifts.add(shift)
    assert len(shifts) > 2  # drawn per episode, not a fixed offset


def test_dropout_turns_cells_into_road(make_env, lane):
    rate = 0.5
    correct = make_env(env_config(lane, perception="e"))
    true_mask = correct.reset(seed=0)[0][:100]
    correct.close()
    env = make_env(env_config(lane, perception="x", failures={"dropout_rate": rate}))
    mask = env.reset(seed=0)[0][:100]
    changed = mask != true_mask
    assert (mask[changed] == ROAD).all()  # a dropped cell becomes road, nothing else
    droppable = int((true_mask != ROAD).sum())
    assert binomial_ok(int(changed.sum()), droppable, rate)  # about half of them
    env.close()
    none = make_env(env_config(lane, perception="x", failures={"dropout_rate": 0.0}))
    np.testing.assert_array_equal(none.reset(seed=0)[0][:100], true_mask)


def test_failure_cases_in_mpc_need_an_entry():
    with pytest.raises(ValueError, match=r"failures\.extra_cases"):
        EnvConfig(perception="mpc", uncertainty_info=True, mpc={"cases": ["a", "g", "e"]})
    config = EnvConfig(perception="mpc", uncertainty_info=True,
                       mpc={"cases": ["a", "g", "x", "e"]},
                       failures={"extra_cases": ["g", "x"]})
    assert config.informed_cases == ("a", "b", "c", "d", "g", "x")
    with pytest.raises(UserError):
        from sumo_scenario.config import validate

        validate(EnvConfig, {"uncertainty": {"confidence": 1.5}})
