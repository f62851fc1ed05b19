"""The leaders' braking profile: cruise, brake, hold, accelerate, and the period with jitter,
checked on speed traces of the controller and of a leader driven by the real SUMO."""

from __future__ import annotations

import libsumo
import numpy as np
import pytest

from sumo_scenario.controller import ScenarioController
from sumo_scenario.scenario_files import BrakingProfile

DT = 0.05  # [s], the shipped step length


def command_trace(profile: BrakingProfile, seconds: float, seed: int = 0) -> np.ndarray:
    """The speeds [m/s] commanded to one leader that starts at cruise speed, per step."""
    controller = ScenarioController({"f1": profile})
    rng = np.random.default_rng(seed)
    controller.reset(rng, {"f1": profile.cruise_speed})
    return np.array([controller.commands(k * DT, DT, rng)["f1"]
                     for k in range(round(seconds / DT))])


def runs(trace: np.ndarray, value: float) -> list[tuple[int, int]]:
    """(first step, length) of every run of consecutive steps at ``value`` that starts and
    ends inside the trace."""
    at = np.isclose(trace, value)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], at.astype(int), [0]])))
    return [(int(start), int(end - start)) for start, end in zip(edges[::2], edges[1::2],
                                                                 strict=True)
            if start > 0 and end < len(trace)]


def onsets(trace: np.ndarray, cruise: float) -> np.ndarray:
    """Steps at which a brake starts: the first step below cruise after one at cruise."""
    at_cruise = np.isclose(trace, cruise)
    return np.flatnonzero(at_cruise[:-1] & (trace[1:] < cruise - 1e-9)) + 1


@pytest.mark.parametrize("hold", [1.5, 0.5, 2.0])
def test_each_brake_holds_min_speed_for_exactly_the_hold(hold):
    profile = BrakingProfile(hold=hold)
    trace = command_trace(profile, 120.0)
    holds = runs(trace, profile.min_speed)
    assert len(holds) >= 9
    assert {length for _, length in holds} == {round(hold / DT)}


def test_the_profile_brakes_and_accelerates_at_its_rates_between_cruise_and_min():
    profile = BrakingProfile()
    trace = command_trace(profile, 60.0)
    assert trace.max() == profile.cruise_speed and trace.min() == profile.min_speed
    start = onsets(trace, profile.cruise_speed)[0]
    hold_start = runs(trace[start:], profile.min_speed)[0][0] + start
    braking = np.diff(trace[start - 1:hold_start + 1])
    # every braking step takes decel * dt off, the last one clipped at min_speed
    np.testing.assert_allclose(braking[:-1], -profile.decel * DT)
    assert -profile.decel * DT <= braking[-1] < 0
    assert hold_start - start + 1 == int(np.ceil((profile.cruise_speed - profile.min_speed)
                                                 / (profile.decel * DT)))
    hold_end = hold_start + round(profile.hold / DT)
    back = np.flatnonzero(np.isclose(trace[hold_end:], profile.cruise_speed))[0] + hold_end
    rising = np.diff(trace[hold_end - 1:back + 1])
    np.testing.assert_allclose(rising[:-1], profile.accel * DT)
    assert 0 < rising[-1] <= profile.accel * DT + 1e-12


def test_brakes_start_a_period_apart_without_jitter_and_within_it_with_jitter():
    exact = command_trace(BrakingProfile(period_jitter=0.0), 200.0)
    spacing = np.diff(onsets(exact, 4.0)) * DT
    assert len(spacing) >= 15
    np.testing.assert_allclose(spacing, 10.0, atol=DT + 1e-9)
    jittered = np.concatenate([np.diff(onsets(command_trace(BrakingProfile(), 400.0, seed), 4.0))
                               for seed in range(5)]) * DT
    assert jittered.min() >= 10.0 - 2 * 2.0 - DT and jittered.max() <= 10.0 + 2 * 2.0 + DT
    assert jittered.std() > 0.5  # the jitter is drawn, not ignored
    assert abs(jittered.mean() - 10.0) < 0.5


def test_a_leader_in_sumo_follows_the_profile(make_env):
    """The foremost scripted leader, driven by the real SUMO with the ego standing still,
    holds min speed for 1.5 s and brakes at 3 m/s² (the route file's profile)."""
    env = make_env({"perception": "e", "limits": {"min_progress": 0.0}})
    env.reset(seed=5)
    leader = max(env.controller.profiles, key=libsumo.vehicle.getLanePosition)
    profile = env.controller.profiles[leader]
    speeds = []
    for _ in range(1200):
        _, _, terminated, truncated, _ = env.step(np.full(env.action_space.shape, -1.0,
                                                          dtype=np.float32))
        speeds.append(libsumo.vehicle.getSpeed(leader))
        if terminated or truncated:
            break
    trace = np.array(speeds)
    holds = [length for _, length in runs(trace, profile.min_speed)]
    assert len(holds) >= 4 and set(holds) == {round(profile.hold / DT)}
    drops = np.diff(trace)
    assert np.isclose(drops.min(), -profile.decel * DT)
