"""The value of information on constructed paired episodes with a known answer."""

from __future__ import annotations

import pandas as pd
import pytest

from agent.analyse.information import over_seeds, seeds_section, value_rows


def _episodes(seed: int = 1, e3_success: int = 8, e2_success: int = 4, n: int = 10) -> list:
    rows = []
    for name, wins, speed in (("exp3", e3_success, 2.0), ("exp2", e2_success, 1.5)):
        for i in range(n):
            rows.append({"value:seed": seed, "experiment": name, "case": "mpc", "episode": i,
                         "outcome": "success" if i < wins else "collision",
                         "return": 100.0 if i < wins else -50.0, "mean_speed": speed,
                         "steps": 1000 if name == "exp3" else 1500})
    rows.append({**rows[0], "case": "e", "mean_speed": 99.0})  # another case: ignored
    return rows


def test_differences_are_the_paired_means():
    rows = {r["quantity"]: r for r in value_rows(pd.DataFrame(_episodes()), "exp3", "exp2",
                                                 step_length=0.05)}
    assert rows["success"]["difference"] == pytest.approx(0.4)
    assert rows["collision"]["difference"] == pytest.approx(-0.4)
    assert rows["mean_speed"]["difference"] == pytest.approx(0.5)
    assert rows["mean_speed"]["low"] == rows["mean_speed"]["high"] == pytest.approx(0.5)
    assert rows["time_to_goal"]["difference"] == pytest.approx(50.0 - 75.0)
    low, high = rows["success"]["low"], rows["success"]["high"]
    assert low < 0.4 < high and rows["success"]["episodes"] == 10


def test_over_seeds_one_difference_per_seed():
    table = pd.DataFrame(_episodes(1, 8, 4) + _episodes(2, 6, 6) + _episodes(3, 10, 2))
    per_seed = over_seeds(table, "exp3", "exp2")
    success = per_seed[per_seed["quantity"] == "success"]["difference"].tolist()
    assert success == pytest.approx([0.4, 0.0, 0.8])
    lines = seeds_section(per_seed, "exp3", "exp2")
    assert any(line.startswith("| success | +40%, +0%, +80% | +40% |") for line in lines)
