"""How training went and criterion 3, on constructed tables."""

from __future__ import annotations

import pandas as pd
import pytest

from agent.analyse import learning

TOTAL = 1000  # training steps of the constructed trainings


def _train(outcomes_by_quarter: list[list[str]]) -> pd.DataFrame:
    """A training table with the given outcomes in each quarter of ``TOTAL`` steps."""
    rows = []
    for q, outcomes in enumerate(outcomes_by_quarter):
        for i, outcome in enumerate(outcomes):
            step = q * TOTAL // 4 + (i + 1) * (TOTAL // 4) // (len(outcomes) + 1)
            rows.append({"episode": len(rows) + 1, "timesteps": step, "outcome": outcome})
    return pd.DataFrame(rows)


def _tested(who: str, case: str, successes: int, ret: float, n: int = 20) -> pd.DataFrame:
    return pd.DataFrame({"experiment": who, "case": case, "return": ret, "steps": 100,
                         "outcome": ["success"] * successes + ["collision"] * (n - successes)})


GOOD_TRAIN = [["collision"] * 5 + ["stuck"] * 5, ["success"] * 10, ["success"] * 20,
              ["success"] * 20]


def _e1(train=GOOD_TRAIN, successes: int = 20, ret: float = 950.0,
        final_successes: int = 20) -> learning.Criterion3:
    """Experiment 1 against idm_mask (20 of 20, return 1000) on e."""
    episodes = pd.concat([_tested("exp1", "e", successes, ret),
                          _tested("idm_mask", "e", 20, 1000.0)], ignore_index=True)
    final = _tested("exp1", "e", final_successes, ret).assign(policy="final")
    return learning.criterion3("exp1", 1, _train(train), TOTAL, episodes, final, 0.1)


def test_quarters_and_the_collapse_flag():
    half = [["success"] * 4] * 2 + [["stuck"] * 5 + ["success"] * 5, ["success"] * 4]
    quarters = learning.quarter_shares(_train(half), TOTAL)
    assert list(quarters["episodes"]) == [4, 4, 10, 4]
    assert quarters.loc[2, "stuck"] == 0.5
    assert learning.collapsed(quarters)
    almost = [["success"] * 4] * 2 + [["stuck"] * 4 + ["success"] * 5, ["success"] * 4]
    assert not learning.collapsed(learning.quarter_shares(_train(almost), TOTAL))
    # stuck in the first half only is learning, not a collapse
    early = [["stuck"] * 4] * 2 + [["success"] * 4] * 2
    assert not learning.collapsed(learning.quarter_shares(_train(early), TOTAL))


def test_the_critics_explained_variance_is_the_median_of_each_quarters_updates():
    updates = pd.DataFrame({"timesteps": [100, 200, 250, 600, 700, 800, 1000],
                            "explained_variance": [0.1, 0.5, -0.2, 0.3, 0.1, 0.6, 0.9]})
    medians = learning.critic_by_quarter(updates, TOTAL)
    assert medians[0] == 0.1 and medians[2] == pytest.approx(0.2) and medians[3] == 0.75
    assert medians[1] != medians[1]  # no update ended in the second quarter: NaN


def test_criterion3_passes_and_each_condition_fails_alone():
    assert _e1().passes
    low = _e1(ret=899.0)  # below 90 % of idm_mask's 1000
    assert (low.learned, low.converged, low.final) == (False, True, True)
    behind = _e1(successes=18)  # 10 points under idm_mask's success, and the training's
    assert not behind.learned
    late_stuck = [*GOOD_TRAIN[:3], ["stuck"] + ["success"] * 19]  # 5 % stuck in quarter 4
    stuck = _e1(train=late_stuck)
    assert (stuck.learned, stuck.converged, stuck.final) == (True, False, True)
    apart = _e1(train=[*GOOD_TRAIN[:3], ["success"] * 10 + ["collision"] * 10])
    assert apart.last_success == 0.0  # the last 10 % of 60 episodes: the collisions
    assert not apart.converged
    final = _e1(final_successes=17)  # 15 points under the chosen policy
    assert (final.learned, final.converged, final.final) == (True, True, False)


def test_an_uninformed_agent_is_held_to_the_better_uninformed_driver():
    episodes = pd.concat([_tested("exp2", "mpc", 20, 950.0),
                          _tested("idm_mask", "mpc", 0, 100.0),
                          _tested("blind_best", "mpc", 20, 1000.0),
                          _tested("idm_informed", "mpc", 20, 2000.0)], ignore_index=True)
    result = learning.criterion3("exp2", 2, _train(GOOD_TRAIN), TOTAL, episodes, None, 0.1)
    assert result.driver == "blind_best" and result.learned
    assert not result.final  # no final-policy table: not shown to pass
    informed = learning.criterion3("exp3", 3, _train(GOOD_TRAIN), TOTAL,
                                   episodes.replace({"exp2": "exp3"}), None, 0.1)
    assert informed.driver == "idm_informed" and not informed.learned


@pytest.mark.parametrize("failing", ["learned", "converged", "final"])
def test_a_setting_fails_when_one_seed_fails_one_condition(failing):
    bad = {"learned": _e1(ret=800.0), "converged": _e1(train=[*GOOD_TRAIN[:3], ["stuck"] * 20]),
           "final": _e1(final_successes=10)}[failing]
    runs = [("p0", {"seed": 1}, [_e1()]), ("p1", {"seed": 2}, [_e1()]),
            ("p2", {"seed": 1, "policy": "beta"}, [_e1()]),
            ("p3", {"seed": 2, "policy": "beta"}, [bad])]
    table = learning.sweep_table(runs)
    assert learning.passing_settings(table) == {"(base)": True, "policy=beta": False}
    row = table[table["point"] == "p3"].iloc[0]
    assert not row[failing] and sum(not row[c] for c in ("learned", "converged", "final")) == 1
    text = "\n".join(learning.sweep_section(table))
    assert "| policy=beta | 1, 2 | **✗** |" in text and "| (base) | 1, 2 | **✓** |" in text
    training = text[text.index("## How training went, by seed"):]
    assert ("| p0 | 1 | exp1 | 0% / 50% / 50% (10) | 100% / 0% / 0% (10) | "
            "100% / 0% / 0% (20) | 100% / 0% / 0% (20) | no |") in training
    stuck_late = "| p3 | 2 | exp1 | 0% / 50% / 50% (10) |" in training
    assert stuck_late and ("100% / 0% / 0% (20) | 0% / 0% / 100% (20) | **yes** |"
                           in training) == (failing == "converged")
