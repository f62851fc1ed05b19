"""The value of information on constructed paired episodes with a known answer."""

from __future__ import annotations

import pandas as pd
import pytest

from agent.analyse.information import (
    controls_over_seeds,
    over_seeds,
    redundancy_over_seeds,
    seeds_section,
    value_rows,
)
from tests.tables import mpc_episodes, told_episodes


def test_differences_are_the_paired_means():
    rows = {r["quantity"]: r for r in value_rows(pd.DataFrame(mpc_episodes()), "exp3", "exp2",
                                                 step_length=0.05)}
    assert rows["success"]["difference"] == pytest.approx(0.4)
    assert rows["collision"]["difference"] == pytest.approx(-0.4)
    assert rows["mean_speed"]["difference"] == pytest.approx(0.5)
    assert rows["mean_speed"]["low"] == rows["mean_speed"]["high"] == pytest.approx(0.5)
    assert rows["time_to_goal"]["difference"] == pytest.approx(50.0 - 75.0)
    low, high = rows["success"]["low"], rows["success"]["high"]
    assert low < 0.4 < high and rows["success"]["episodes"] == 10


def test_over_seeds_one_difference_per_seed():
    table = pd.DataFrame(mpc_episodes(1, 8, 4) + mpc_episodes(2, 6, 6) + mpc_episodes(3, 10, 2))
    per_seed = over_seeds(table, "exp3", "exp2", step_length=0.05)
    success = per_seed[per_seed["quantity"] == "success"]["difference"].tolist()
    assert success == pytest.approx([0.4, 0.0, 0.8])
    lines = seeds_section(per_seed, "exp3", "exp2")
    assert any(line.startswith("| success | +40%, +0%, +80% | +40% |") for line in lines)
    # time to goal in s: 1000 against 1500 steps of 0.05 s on every seed
    assert any(line.startswith("| time to goal [s] | -25.0, -25.0, -25.0 | -25.0 | [-25.0, "
                               "-25.0] |") for line in lines)
    assert lines[2].startswith("**How much it was worth:** exp3 − exp2 in MPC success +40% "
                               "(BCa 95 % CI over 3 seeds [")


def test_a_seed_without_successes_has_no_time_to_goal_and_is_left_out():
    table = pd.DataFrame(mpc_episodes(1, 8, 4) + mpc_episodes(2, 0, 6))
    lines = seeds_section(over_seeds(table, "exp3", "exp2", 0.05), "exp3", "exp2")
    assert any(line.startswith("| time to goal [s] | -25.0, – | -25.0 |") for line in lines)


def test_the_controls_over_seeds_are_paired_differences_from_the_truth():
    told = pd.DataFrame(told_episodes("1", 10, 5) + told_episodes("2", 8, 3))
    controls = controls_over_seeds(told, "exp3")
    success = controls[controls["quantity"] == "success"].set_index(["seed", "told"])
    assert success["difference"].to_dict() == pytest.approx(
        {("1", "zeros"): 0.0, ("1", "random"): -0.5, ("2", "zeros"): -0.2,
         ("2", "random"): -0.7})
    speed = controls[controls["quantity"] == "mean_speed"]["difference"]
    assert speed.tolist() == pytest.approx([-0.5] * 4)
    per_seed = over_seeds(pd.DataFrame(mpc_episodes(1) + mpc_episodes(2)), "exp3", "exp2", 0.05)
    lines = seeds_section(per_seed, "exp3", "exp2", controls)
    assert "| zeros | success | +0%, -20% | -10% |" in "\n".join(lines)
    assert "| random | success | -50%, -70% | -60% |" in "\n".join(lines)


def test_redundancy_over_seeds_reads_f1_hidden_over_all_cases():
    rows = []
    for seed, accuracy in (("1", 0.9), ("2", 0.7)):
        for driver in ("idm_true", "exp1"):
            for target, case in (("f1_hidden", "all"), ("f1_hidden", "a"), ("case", "all")):
                rows.append({"value:seed": seed, "driver": driver, "features": "observation",
                             "target": target, "case": case, "steps": 100,
                             "accuracy": accuracy if (target, case) == ("f1_hidden", "all")
                             else 0.0, "base_rate": 0.6})
    redundancy = redundancy_over_seeds(pd.DataFrame(rows))
    assert len(redundancy) == 4 and redundancy["accuracy"].tolist() == [0.9, 0.9, 0.7, 0.7]
    per_seed = over_seeds(pd.DataFrame(mpc_episodes(1) + mpc_episodes(2)), "exp3", "exp2", 0.05)
    lines = seeds_section(per_seed, "exp3", "exp2", redundancy=redundancy)
    assert lines[2].startswith("**How redundant the information was:** \"f1 hidden\" "
                               "predicted from the uninformed observation")
    assert "idm_true 80% (base rate 60%); exp1 80% (base rate 60%)" in lines[2]
    assert "| idm_true | observation | 90%, 70% | 80% | 60% |" in lines
