"""Inertia model, longitudinal model and reward, against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from sumo_scenario.config import DynamicsConfig, LimitsConfig, RewardConfig
from sumo_scenario.dynamics import apply_inertia, next_speed, split_action
from sumo_scenario.reward import outcome, progress_reward, reward_terms
from sumo_scenario.spaces import ACTIONS


@pytest.mark.parametrize(("action", "previous", "expected"), [
    (1.0, 0.0, 0.9),          # sign(1) ≠ sign(0): no carry-over
    (0.5, 0.9, 0.54),         # 0.45 + 0.09
    (-1.0, 0.54, -0.9),       # sign flip
    (-0.2, -0.9, -0.27),      # −0.18 − 0.09
    (0.0, 0.3, 0.0),          # sign(0) ≠ sign(0.3)
])
def test_inertia(action, previous, expected):
    assert apply_inertia(action, previous) == pytest.approx(expected)


def test_split_action():
    assert split_action(0.4) == (0.4, 0.0)
    assert split_action(-0.3) == (0.0, 0.3)


@pytest.mark.parametrize(("action", "mode", "expected"), [
    ([0.4], "signed", 0.4),
    ([-1.7], "signed", -1.0),           # clipped
    ([0.0, -1.0], "pedals", 0.5),       # throttle (0 + 1)/2, no brake
    ([-1.0, 0.6], "pedals", -0.8),      # brake (0.6 + 1)/2 beats no throttle
    ([0.2, 0.4], "pedals", -0.7),       # the larger pedal wins: brake 0.7 > throttle 0.6
    ([0.4, 0.4], "pedals", 0.7),        # a tie applies the throttle
    ([-3.0, -3.0], "pedals", 0.0),      # both clipped to 0
])
def test_signed_action(action, mode, expected):
    assert ACTIONS[mode].to_signed(np.array(action)) == pytest.approx(expected)


@pytest.mark.parametrize("signed", [0.0, 0.35, 1.0, -0.25, -1.0])
@pytest.mark.parametrize("mode", ["signed", "pedals"])
def test_encode_action_round_trips(signed, mode):
    encoded = ACTIONS[mode].encode(signed)
    assert encoded.shape == (ACTIONS[mode].size,)
    assert ACTIONS[mode].to_signed(encoded) == pytest.approx(signed)


def test_longitudinal_model():
    cfg = DynamicsConfig()
    # half throttle at 5 m/s: 0.5·3.5·(1 − (5/13.9)²) = 1.523545 m/s² over 0.05 s
    assert next_speed(5.0, 0.5, 0.0, 0.05, cfg) == pytest.approx(5.0 + 0.05 * 1.5235442)
    assert next_speed(5.0, 0.0, 1.0, 0.05, cfg) == pytest.approx(4.6)
    assert next_speed(0.1, 0.0, 1.0, 0.05, cfg) == 0.0
    assert next_speed(13.9, 1.0, 0.0, 0.05, cfg) == pytest.approx(13.9)


def test_progress_reward_and_terms():
    r, lim = RewardConfig(), LimitsConfig()
    # (3 + 2·(1 − 750/7500))·0.2 = 4.8·0.2
    assert progress_reward(750, 0.2, r, lim) == pytest.approx(0.96)
    assert reward_terms(750, 0.2, None, r, lim) == {"progress": pytest.approx(0.96),
                                                   "success": 0.0, "failure": 0.0}
    assert sum(reward_terms(10, 0.2, "success", r, lim).values()) == 100.0
    for failure in ("collision", "timeout", "stuck"):
        assert sum(reward_terms(10, 0.2, failure, r, lim).values()) == -50.0


def test_outcome_rules():
    lim = LimitsConfig()
    assert outcome(10, 5.0, True, lim) == "collision"
    assert outcome(10, 150.0, False, lim) == "success"
    assert outcome(7500, 100.0, False, lim) == "timeout"
    assert outcome(500, 2.9, False, lim) == "stuck"
    assert outcome(499, 0.0, False, lim) is None
    assert outcome(500, 3.0, False, lim) is None
