"""Constructed episode tables with a known answer, for the statistics' tests."""

from __future__ import annotations


def mpc_episodes(seed: int = 1, e3_success: int = 8, e2_success: int = 4, n: int = 10) -> list:
    """exp3's and exp2's paired MPC episodes of one seed: ``e3_success`` and
    ``e2_success`` of ``n`` succeed (return 100, else a collision at -50), exp3 at
    2 m/s in 1000 steps, exp2 at 1.5 m/s in 1500; one row on another case."""
    rows = []
    for name, wins, speed in (("exp3", e3_success, 2.0), ("exp2", e2_success, 1.5)):
        for i in range(n):
            rows.append({"value:seed": seed, "experiment": name, "case": "mpc", "episode": i,
                         "outcome": "success" if i < wins else "collision",
                         "return": 100.0 if i < wins else -50.0, "mean_speed": speed,
                         "steps": 1000 if name == "exp3" else 1500})
    rows.append({**rows[0], "case": "e", "mean_speed": 99.0})  # another case: ignored
    return rows


def told_episodes(seed: str, zeros_wins: int, random_wins: int, n: int = 10) -> list[dict]:
    """exp3's MPC episodes told the truth (all succeed), zeros and random."""
    rows = []
    for told, wins in (("truth", n), ("zeros", zeros_wins), ("random", random_wins)):
        rows += [{"value:seed": seed, "experiment": "exp3", "told": told, "case": "mpc",
                  "episode": i, "outcome": "success" if i < wins else "collision",
                  "return": 10.0, "mean_speed": 2.0 if told == "truth" else 1.5}
                 for i in range(n)]
    return rows
