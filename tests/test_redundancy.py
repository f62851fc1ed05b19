"""The redundancy diagnostic on constructed data with a known answer."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from agent.evaluate.redundancy import (
    Samples,
    classify,
    feature_columns,
    split,
    summary_lines,
    uninformed,
)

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
    lines = summary_lines(rows.assign(driver="idm_true"))  # a table saved before "features"
    assert any(line.startswith("| idm_true | observation | f1 hidden |") for line in lines)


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
    history = np.arange(510, dtype=np.float32)  # with four past masks after the information
    kept = uninformed(history, ObservationLayout(4, 25, informed=4, history=4))
    assert len(kept) == 506 and 109 not in kept and 110 in kept
    assert len(uninformed(obs[:106], ObservationLayout(4, 25, informed=0, history=0))) == 106


def test_the_masks_alone_are_the_current_and_past_cells_without_the_non_visual_values():
    from sumo_scenario.spaces import ObservationLayout

    layout = ObservationLayout(4, 25, informed=4, history=2)  # 100 + 6 + 4 + 200 values
    obs = np.arange(layout.size, dtype=np.float32)
    kept = uninformed(obs, layout)
    masks = kept[feature_columns(layout, "masks")]
    assert list(masks) == [*range(100), *range(110, 310)]  # no speed, pedals nor one-hot
    assert list(kept[feature_columns(layout, "observation")]) == list(kept)
    one_frame = ObservationLayout(4, 25, informed=0, history=0)
    assert list(feature_columns(one_frame, "masks")) == list(range(100))


def test_a_case_carried_only_by_the_driver_s_speed_is_hidden_from_the_masks_alone():
    """Constructed: the masks are noise, a non-visual value (the speed) carries the case,
    as under a driver that reacts to the hidden car: from the whole observation it is
    predicted, from the masks alone only at the base rate."""
    from sumo_scenario.spaces import ObservationLayout

    layout = ObservationLayout(1, 4, informed=0, history=0)  # 4 cells + 6 non-visual
    rng = np.random.default_rng(2)
    cases = CASES[rng.integers(0, 5, 30 * 60)]
    features = rng.normal(size=(len(cases), layout.size)).astype(np.float32)
    features[:, layout.at(layout.SPEED_KMH)] += 4.0 * np.isin(cases, ["a", "c", "d"])
    rows = {}
    for name in ("observation", "masks"):
        columns = feature_columns(layout, name)
        chosen = Samples(features[:, columns], cases, np.repeat(np.arange(30), 60))
        every = pd.DataFrame(classify(chosen)).query("case == 'all' and target == 'f1_hidden'")
        rows[name] = every.iloc[0]
    assert rows["observation"]["accuracy"] > 0.95
    assert rows["masks"]["accuracy"] < rows["masks"]["base_rate"] + 0.03
