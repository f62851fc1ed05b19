"""The calibration criterion on constructed test tables with known answers."""

from __future__ import annotations

import pandas as pd
import pytest

from agent.analyse.calibration import (
    CriterionConfig,
    criterion2,
    criterion2_settings,
    evaluate,
    per_seed,
    summary_lines,
)


def episodes(setting: str, seed: int, successes: int, in_reach: int, speed: float,
             reference_speed: float = 2.0, n: int = 10) -> list[dict]:
    """``n`` paired episodes of exp1 and idm_true on case e of one sweep point: the
    first ``successes`` succeed, each has 100 late steps of which ``in_reach`` in reach."""
    point = f"{setting}-s{seed}"
    rows = []
    for i in range(n):
        common = {"point": point, "value:setting": setting, "value:seed": seed, "case": "e",
                  "episode": i, "seed": 200_000 + i, "late_steps": 100}
        rows.append({**common, "experiment": "exp1", "mean_speed": speed,
                     "outcome": "success" if i < successes else "collision",
                     "late_in_reach": in_reach})
        rows.append({**common, "experiment": "idm_true", "mean_speed": reference_speed,
                     "outcome": "success", "late_in_reach": 100})
    # noise the criterion must ignore: another case, another experiment
    rows.append({**common, "experiment": "exp1", "case": "blind", "mean_speed": 9.0,
                 "outcome": "collision", "late_in_reach": 0})
    rows.append({**common, "experiment": "exp2", "mean_speed": 0.1,
                 "outcome": "collision", "late_in_reach": 0})
    return rows


@pytest.fixture
def table() -> pd.DataFrame:
    rows = []
    for seed in (1, 2):
        rows += episodes("good", seed, successes=9 if seed == 1 else 7, in_reach=95,
                         speed=1.8)                                   # 80 %, 95 %, 0.90
        rows += episodes("crash", seed, successes=7, in_reach=95, speed=1.8)   # 70 %
        rows += episodes("far", seed, successes=10, in_reach=89, speed=1.8)    # 89 %
        rows += episodes("slow", seed, successes=10, in_reach=95, speed=1.68)  # 0.84
    return pd.DataFrame(rows)


def test_one_setting_passes_and_each_condition_fails_one(table):
    result = evaluate(table, CriterionConfig()).set_index("value:setting")
    assert result.loc["good", "success"] == pytest.approx(0.8)
    assert result.loc["good", "reach"] == pytest.approx(0.95)
    assert result.loc["good", "speed_ratio"] == pytest.approx(0.9)
    assert result["passes"].to_dict() == {"good": True, "crash": False, "far": False,
                                          "slow": False}
    assert not result.loc["crash", "success_ok"] and result.loc["crash", "reach_ok"]
    assert not result.loc["far", "reach_ok"] and result.loc["far", "success_ok"]
    assert not result.loc["slow", "speed_ratio_ok"] and result.loc["slow", "reach_ok"]
    assert (result["seeds"] == 2).all() and (result["episodes"] == 20).all()


def test_per_seed_rows_and_the_closest_failing_setting(table):
    seeds = per_seed(table, CriterionConfig())
    good = seeds[seeds["value:setting"] == "good"].set_index("value:seed")
    assert good.loc[1, "success"] == pytest.approx(0.9)
    assert good.loc[2, "success"] == pytest.approx(0.7)
    failing = table[table["value:setting"] != "good"]
    lines = summary_lines(evaluate(failing, CriterionConfig()), CriterionConfig(),
                          ["value:setting"])
    # far misses 0.9 by 1 %, slow 0.85 by 1.2 %, crash 0.8 by 12.5 %
    assert lines[-1].startswith("No setting passes. The closest: setting=far")


def _trained(point: str, gaps: dict[str, float]) -> list[dict]:
    """Tested-as-trained rows of one point: experiment -> test minus training success."""
    return [{"point": point, "experiment": name, "case": "e" if name == "exp1" else "mpc",
             "evaluation": "deterministic", "test_success": 0.5 + gap, "train_success": 0.5,
             "gap": gap, "passes": abs(gap) <= 0.15} for name, gap in gaps.items()]


def test_criterion2_needs_every_condition_on_every_seed():
    from agent.analyse.calibration import criterion2, criterion2_lines, criterion2_settings

    rows = []
    for seed in (1, 2):
        rows += episodes("pass", seed, successes=9, in_reach=95, speed=1.8)
        rows += episodes("success", seed, successes=9 if seed == 1 else 7, in_reach=95,
                         speed=1.8)
        rows += episodes("reach", seed, successes=9, in_reach=95 if seed == 1 else 85,
                         speed=1.8)
        rows += episodes("speed", seed, successes=9, in_reach=95,
                         speed=1.8 if seed == 1 else 1.6)
        rows += episodes("trained", seed, successes=9, in_reach=95, speed=1.8)
    c = CriterionConfig()
    seeds = per_seed(pd.DataFrame(rows), c)
    ok = {"exp1": 0.1, "exp2": -0.15, "exp3": 0.0}
    trained = pd.DataFrame([r for s in ("pass", "success", "reach", "speed", "trained")
                            for seed in (1, 2)
                            for r in _trained(f"{s}-s{seed}", ok if (s, seed) != (
                                "trained", 2) else {**ok, "exp3": -0.2})])
    points = criterion2(seeds, trained, c)
    by_point = points.set_index("point")
    failed = {"success-s2": "success_ok", "reach-s2": "reach_ok", "speed-s2": "speed_ratio_ok",
              "trained-s2": "as_trained_ok"}
    for point, row in by_point.iterrows():
        assert row["passes"] == (point not in failed), point
        if point in failed:
            wrong = [k for k in ("success_ok", "reach_ok", "speed_ratio_ok", "as_trained_ok")
                     if not row[k]]
            assert wrong == [failed[point]], point
    assert by_point.loc["trained-s2", "as_trained_failing"] == "exp3"
    settings = criterion2_settings(points).set_index("value:setting")
    assert settings["passes_all_seeds"].to_dict() == {
        "pass": True, "success": False, "reach": False, "speed": False, "trained": False}
    assert "Passing on all their seeds: setting=pass." in "\n".join(
        criterion2_lines(points, trained, c))
    # none passing: the closest has the most passing seeds, then the smallest worst miss
    # (success misses 80 % by 10 points on seed 2, trained's exp3 15 points by 5)
    close = points[points["point"].str.startswith(("success", "trained"))]
    assert by_point.loc["success-s2", "miss"] == pytest.approx(0.1)
    assert by_point.loc["trained-s2", "miss"] == pytest.approx(0.05)
    assert by_point.loc["pass-s1", "miss"] == 0.0
    verdict = next(line for line in criterion2_lines(close, trained, c)
                   if line.startswith("No setting passes"))
    assert "then the smallest worst miss): setting=trained (1 of 2 seeds" in verdict
    # a point without a tested-as-trained table does not pass (b)
    assert not criterion2(seeds, trained[trained["point"] != "pass-s1"], c).set_index(
        "point").loc["pass-s1", "as_trained_ok"]


def test_training_success_is_that_of_the_episodes_before_the_checkpoint():
    from agent.analyse.as_trained import training_success
    from agent.train.selection import FINAL

    table = pd.DataFrame({"episode": range(1, 301),
                          "outcome": ["success" if e <= 150 else "collision"
                                      for e in range(1, 301)]})
    assert training_success(table, 150) == (1.0, 100)
    assert training_success(table, 200) == (0.5, 100)
    assert training_success(table, FINAL) == (0.0, 100)
    assert training_success(table, 40) == (1.0, 40)


def test_points_that_set_different_keys_are_each_a_setting(table):
    """A sweep's later points may set a key the earlier ones leave to the base (here
    ``evaluation``): the earlier points stay settings of their own, labelled without it."""
    extra = pd.DataFrame(episodes("good", 1, successes=10, in_reach=95, speed=1.8)).assign(
        **{"point": "good-sampled-s1", "value:evaluation": "sampled"})
    mixed = pd.concat([table, extra], ignore_index=True)  # value:evaluation empty elsewhere
    result = evaluate(mixed, CriterionConfig())
    assert len(result) == 5 and result["episodes"].sum() == 90
    seeds = per_seed(mixed, CriterionConfig())
    assert len(seeds) == 9
    settings = criterion2_settings(criterion2(seeds, pd.DataFrame(), CriterionConfig()))
    assert len(settings) == 5 and settings["seeds"].sum() == 9
    lines = summary_lines(result, CriterionConfig(), ["value:setting", "value:evaluation"])
    assert any(line.startswith("| setting=good, evaluation=sampled |") for line in lines)
    assert any(line.startswith("| setting=good |") for line in lines)
