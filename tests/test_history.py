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


def test_the_past_mask_encoder_reads_the_past_masks_and_only_them(make_env):
    """``learner.past_mask_features``: each past mask through one shared layer; the current
    mask, the non-visual values and the information pass through scaled as before."""
    import torch

    from agent.config import ExperimentConfig
    from agent.learners.policies import ScaledObservation

    env = make_env({"perception": "mpc", "uncertainty_info": True, "history": [16, 11, 6, 1]})
    obs = np.asarray(_drive(env, 3, 40)[-1], dtype=np.float32)
    torch.manual_seed(0)
    plain = ScaledObservation(env.observation_space, True)
    encoded = ScaledObservation(env.observation_space, True, past_features=16)
    whole = CELLS + NON_VISUAL + 4
    assert encoded.features_dim == whole + 4 * 16 and plain.features_dim == whole + 4 * CELLS
    batch = torch.as_tensor(np.stack([obs, obs]))
    batch[1, whole + 2 * CELLS + 7] += 255.0  # one cell of the third past mask
    out, reference = encoded(batch).detach(), plain(batch[:1]).detach()
    assert torch.equal(out[0, :whole], reference[0, :whole])  # passed through as before
    changed = (out[0] != out[1]).nonzero().flatten().tolist()
    assert changed and all(whole + 2 * 16 <= i < whole + 3 * 16 for i in changed)
    # the same layer for every past mask
    masks = batch[:1, whole:].reshape(4, CELLS) * encoded.scale[whole:].reshape(4, CELLS)
    assert torch.allclose(out[0, whole:], encoded.encoder(masks).flatten())
    with pytest.raises(ValueError, match=r"set env\.history"):
        ExperimentConfig(name="x", condition=1, learner={"past_mask_features": 16})
