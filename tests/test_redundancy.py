"""The redundancy diagnostic on constructed data with a known answer."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from agent.evaluate.redundancy import Samples, classify, split, summary_lines, uninformed

CASES = np.array(list("abcde"))


def _samples(carry: bool, episodes: int = 30, steps: int = 60, seed: int = 1) -> Samples:
    """Per step a random case; the features carry it (one-hot plus noise) or are noise."""
    rng = np.random.default_rng(seed)
    cases = CASES[rng.integers(0, 5, episodes * steps)]
    noise = rng.normal(size=(len(cases), 8)).astype(np.float32)
    if carry:
        noise[:, :5] += 4.0 * (cases[:, None] == CASES[None, :])
    return Samples(noise, cases, np.repeat(np.arange(episodes), steps))


def test_features_that_carry_the_case_are_predicted_nearly_always():
    rows = pd.DataFrame(classify(_samples(carry=True)))
    every = rows[rows["case"] == "all"].set_index("target")
    assert every.loc["case", "accuracy"] > 0.95
    assert every.loc["f1_hidden", "accuracy"] > 0.95
    assert set(rows["case"]) == {"all", *CASES}


def test_features_independent_of_the_case_reach_only_the_base_rate():
    rows = pd.DataFrame(classify(_samples(carry=False)))
    every = rows[rows["case"] == "all"].set_index("target")
    # f1 hidden in 3 of 5 cases: the base rate is about 60 %; the classifier cannot beat it
    assert every.loc["f1_hidden", "base_rate"] == pytest.approx(0.6, abs=0.05)
    assert every.loc["f1_hidden", "accuracy"] < every.loc["f1_hidden", "base_rate"] + 0.03
    assert every.loc["case", "accuracy"] < 0.3  # 5 cases: about 20 %
    lines = summary_lines(rows.assign(driver="idm_true"))
    assert any(line.startswith("| idm_true | f1 hidden |") for line in lines)


def test_held_out_steps_are_whole_episodes():
    samples = _samples(carry=True, episodes=10)
    train, test = split(samples, 0.7, seed=3)
    assert not set(samples.episodes[train]) & set(samples.episodes[test])
    assert len(set(samples.episodes[train])) == 7
    assert (train | test).all()


def test_the_information_entries_are_dropped_from_the_observation():
    from sumo_scenario.spaces import ObservationLayout

    obs = np.arange(110, dtype=np.float32)
    kept = uninformed(obs, ObservationLayout(4, 25, informed=4, history=0))
    assert len(kept) == 106 and 106 not in kept and 105 in kept
    history = np.arange(510, dtype=np.float32)  # with one past mask after the information
    kept = uninformed(history, ObservationLayout(4, 25, informed=4, history=1))
    assert len(kept) == 506 and 109 not in kept and 110 in kept
    assert len(uninformed(obs[:106], ObservationLayout(4, 25, informed=0, history=0))) == 106
