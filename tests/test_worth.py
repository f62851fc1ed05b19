"""The scripted yardsticks' protocol and the worth section's arithmetic, on constructed
tables and configs (no SUMO)."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from agent.analyse import worth
from agent.config import ExperimentConfig, TestConfig
from agent.evaluate.testing import blind_search_table, chosen_speed, plan, search_jobs

EXPERIMENTS = [ExperimentConfig(name=f"exp{c}", condition=c) for c in (1, 2, 3)]


def test_blind_best_is_searched_on_the_validation_seeds_only():
    base = TestConfig(blind_search={"speeds": [1.0, 2.0], "episodes": 3})
    jobs = search_jobs(base, EXPERIMENTS)
    assert {s for j in jobs for s in j.seeds} == {100_000, 100_001, 100_002}
    moved_test = TestConfig(seed=7, episodes=99, blind_search={"speeds": [1.0, 2.0],
                                                               "episodes": 3})
    assert search_jobs(moved_test, EXPERIMENTS) == jobs  # the test seeds do not enter
    moved_validation = [e.model_copy(update={"validation": e.validation.model_copy(
        update={"seed": 5})}) for e in EXPERIMENTS]
    assert {s for j in search_jobs(base, moved_validation) for s in j.seeds} == {5, 6, 7}
    # the test then drives the chosen speed on the test seeds
    tested = plan(base, EXPERIMENTS, {e.name: "m.zip" for e in EXPERIMENTS}, 2.0)
    blind = [j for j in tested if j.experiment == "blind_best"]
    assert {j.model for j in blind} == {"driver:blind_best@2.0"}
    assert min(s for j in blind for s in j.seeds) == base.seed


def test_the_chosen_speed_is_the_best_mean_return_the_lower_on_a_tie():
    rows = pd.DataFrame({
        "experiment": ["blind_best@1.0"] * 2 + ["blind_best@2.0"] * 2 + ["blind_best@3.0"] * 2,
        "return": [10.0, 20.0, 30.0, 40.0, 35.0, 35.0],
        "outcome": ["success", "timeout", "success", "success", "collision", "success"],
        "steps": [100, 200, 50, 50, 30, 40]})
    table = blind_search_table(rows)
    assert list(table["speed"]) == [1.0, 2.0, 3.0]
    assert list(table["mean_return"]) == [15.0, 35.0, 35.0]
    assert list(table["collision"]) == [0.0, 0.0, 0.5]
    assert chosen_speed(table) == 2.0


def _episodes(rows: list[tuple[str, str, float, str, int]]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=["experiment", "case", "return", "outcome", "steps"])


TABLE = _episodes([
    ("idm_true", "e", 1000.0, "success", 400), ("idm_true", "e", 1000.0, "success", 600),
    ("idm_mask", "e", 900.0, "success", 400), ("idm_mask", "e", 700.0, "success", 800),
    ("blind_best", "e", 600.0, "success", 1000), ("blind_best", "e", 600.0, "success", 1200),
    ("idm_mask", "mpc", 100.0, "collision", 100), ("idm_mask", "mpc", 300.0, "collision", 300),
    ("blind_best", "mpc", 600.0, "success", 1000), ("blind_best", "mpc", 600.0, "success", 1200),
    ("idm_informed", "mpc", 800.0, "success", 600), ("idm_informed", "mpc", 600.0,
                                                      "collision", 200),
    ("exp1", "e", 700.0, "success", 800), ("exp1", "e", 700.0, "success", 800),
    ("exp1", "blind", 500.0, "success", 1400), ("exp1", "blind", 300.0, "collision", 300),
    ("exp2", "mpc", 600.0, "success", 1000), ("exp2", "mpc", 600.0, "success", 1000),
    ("exp3", "mpc", 650.0, "success", 900), ("exp3", "mpc", 650.0, "success", 900),
])


def test_scripted_values_of_perception_and_information():
    perception, information = worth.scripted(TABLE, step_length=0.05)
    # idm_mask on e (800, 100 %, 30 s) − blind_best on e (600, 100 %, 55 s)
    assert (perception.mean_return, perception.success) == (200.0, 0.0)
    assert perception.time_to_goal == pytest.approx(-25.0)
    # the best uninformed on MPC is blind_best (600 > idm_mask's 200)
    assert worth.best_uninformed(TABLE, 0.05) == "blind_best"
    assert information.reference == "blind_best on mpc"
    assert (information.mean_return, information.success) == (100.0, -0.5)
    assert information.time_to_goal == pytest.approx(30.0 - 55.0)
    assert worth.scale(TABLE, 0.05) == 1000.0


def test_agents_figures_and_their_share_of_the_scripted_ones():
    e1, e3 = worth.agents(TABLE, {"exp1": 1, "exp2": 2, "exp3": 3}, step_length=0.05)
    assert (e1.better, e1.reference, e1.mean_return, e1.success) == (
        "exp1 on e", "exp1 on blind", 300.0, 0.5)
    assert (e3.mean_return, e3.success) == (50.0, 0.0)
    lines = worth.section(TABLE, {"exp1": 1, "exp2": 2, "exp3": 3}, 0.05)
    assert lines[0] == "## What seeing and being told are worth"
    rows = {line.split(" | ")[0].lstrip("| "): line for line in lines if line.startswith("| ")}
    # the agent's share: 300 of the scripted 200 (150 %); 50 of 100 (50 %); of idm_true's
    # 1000: 20 %, 10 %, 30 %, 5 %
    assert rows["scripted value of perception"].endswith("| +200.0 | +0% | -25.0 | 20% |  |")
    assert rows["agent's value of perception"].endswith("| 30% | 150% |")
    assert rows["agent's value of information"].endswith("| +50.0 | +0% | -5.0 | 5% | 50% |")


def test_a_table_without_the_yardsticks_has_no_section():
    plain = TABLE[~TABLE["experiment"].isin(["blind_best", "idm_informed"])]
    assert worth.section(plain, {"exp1": 1}, 0.05) == []
    assert math.isnan(worth.share(1.0, None))


def test_the_sweeps_rows_by_seed_and_their_mean_over_seeds():
    conditions = {"exp1": 1, "exp2": 2, "exp3": 3}
    better = TABLE.copy()
    better.loc[better["experiment"] == "exp3", "return"] = 750.0  # E3 − E2: +150
    table = worth.seed_rows([("s1", TABLE, conditions, 0.05), ("s2", better, conditions, 0.05)])
    assert list(table["agent information"]) == [50.0, 150.0]
    assert list(table["share of information"]) == [0.5, 1.5]
    assert list(table["scripted perception"]) == [200.0, 200.0]
    lines = worth.seeds_section(table)
    assert lines[-2].startswith("| over seeds | +300.0 [+300.0, +300.0] |")
    assert "| +100.0 [" in lines[-2]  # the mean of E3 − E2 over the two seeds
