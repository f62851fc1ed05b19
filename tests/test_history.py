"""The history observation: the env's own past masks at the stated offsets."""

from __future__ import annotations

import numpy as np
import pytest

from sumo_scenario.errors import UserError

CELLS = 100
NON_VISUAL = 6


def _drive(env, seed: int, steps: int) -> list[np.ndarray]:
    """Observations of one episode under a fixed throttle-then-brake pattern."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for t in range(steps):
        action = np.array([0.6 if (t // 30) % 2 == 0 else -0.4], dtype=np.float32)
        obs, *_ = env.step(action)
        out.append(obs)
    return out


@pytest.mark.parametrize("info", [False, True])
def test_past_masks_are_the_envs_masks_at_the_offsets(make_env, info):
    offsets = [16, 11, 6, 1]
    config = {"perception": "mpc", "uncertainty_info": info, "history": [1, 16, 6, 11]}
    env = make_env(config)
    informed = 4 if info else 0
    assert env.observation_space.shape == (CELLS + NON_VISUAL + informed + 4 * CELLS,)
    assert (env.observation_space.high[-4 * CELLS:] == 255).all()
    observations = _drive(env, seed=7, steps=80)
    env.close()  # libsumo: one simulation per process
    reference = _drive(make_env({"perception": "mpc", "uncertainty_info": info}), 7, 80)
    masks = [o[:CELLS] for o in observations]
    assert len({m.tobytes() for m in masks}) > 5  # the mask changes over the episode
    start = CELLS + NON_VISUAL + informed
    for t, obs in enumerate(observations):
        np.testing.assert_array_equal(obs[:start], reference[t])  # current part unchanged
        for i, back in enumerate(offsets):  # oldest first; before step 0: step 0's mask
            past = obs[start + i * CELLS:start + (i + 1) * CELLS]
            np.testing.assert_array_equal(past, masks[max(t - back, 0)])


def test_reset_clears_the_history(make_env):
    env = make_env({"perception": "e", "history": [5, 1]})
    _drive(env, seed=3, steps=40)
    obs, _ = env.reset(seed=4)
    first = obs[:CELLS]
    np.testing.assert_array_equal(obs[-CELLS:], first)
    np.testing.assert_array_equal(obs[-2 * CELLS:-CELLS], first)


@pytest.mark.parametrize("history", [[0], [3, 3], [-1], [8000]])
def test_impossible_history_is_refused(make_env, history):
    with pytest.raises(UserError, match="history"):
        make_env({"perception": "e", "history": history})
