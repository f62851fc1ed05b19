"""H1–H6 on constructed test tables: supported, not supported and not tested, at the
edges of the bands that turn the paper's words into numbers, judged by both evaluators of
the claims: on one run and with the seed as the unit (three seeds, each this table)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from agent.analyse.claims import CLAIMS, Band, Claim, Rate
from agent.analyse.hypotheses import NOT_SUPPORTED, NOT_TESTED, SUPPORTED, evaluate
from agent.analyse.seed_stats import evaluate_seeds, hypothesis_verdicts

N = 10  # episodes per experiment and case
SCENARIO_OF = {"exp1": 1, "exp2": 2, "exp3": 3}
CASES = ("a", "b", "c", "d", "e", "mpc")


def cell(successes: int = 10, failure: str = "collision", brake: float = 0.1,
         speed: float = 2.0, gap: float = 15.0, gap_in: dict | None = None) -> dict:
    """One (experiment, case) of the table: the first ``successes`` episodes succeed."""
    return {"successes": successes, "failure": failure, "brake": brake, "speed": speed,
            "gap": gap, "gap_in": gap_in or {}}


H6_OK = {"e": 10.0, "a": [25.0] * 6 + [5.0] * 4, "c": [25.0] * 6 + [5.0] * 4}


def supported_everywhere() -> dict:
    """A table on which every hypothesis holds, each at the edge of its band."""
    spec = {}
    for case in CASES:
        spec["exp1", case] = cell(successes=1, brake=0.4, speed=3.0)
        spec["exp2", case] = cell(successes=1, failure="timeout", brake=0.3, gap=20.0)
        spec["exp3", case] = cell(brake=0.1, gap=18.0)
    spec["exp1", "e"] = cell(successes=5, brake=0.1, speed=2.0)        # 50 %: "frequently"
    for case in "ac":
        spec["exp1", case] = cell(successes=1, brake=0.4, speed=3.0)   # 90 % collide
    spec["exp2", "e"] = cell(successes=9, brake=0.3, gap=20.0)         # 90 %: band's top
    # E3 on MPC: 50 % success (band's top), closest to E2 on MPC; in 6 of 10 episodes the
    # gap is larger while f1 is hidden (a, c) than while the perception is correct
    spec["exp3", "mpc"] = cell(successes=5, gap=10.0, gap_in=H6_OK)
    return spec


def build(spec: dict) -> pd.DataFrame:
    rows = []
    for (name, case), c in spec.items():
        for i in range(N):
            row = {"experiment": name, "case": case, "episode": i,
                   "outcome": "success" if i < c["successes"] else c["failure"],
                   "brake_frequency": c["brake"], "mean_speed": c["speed"],
                   "mean_gap": c["gap"]}
            for k in "abcde":
                value = c["gap_in"].get(k, np.nan)
                row[f"gap_in_{k}"] = value[i] if isinstance(value, list) else value
            rows.append(row)
    return pd.DataFrame(rows)


def verdicts(spec: dict) -> dict[str, str]:
    return {v.id: v.verdict for v in evaluate(build(spec), SCENARIO_OF)}


def over_seeds(spec: dict, seeds: int = 3) -> dict[str, str]:
    table = pd.concat([build(spec).assign(**{"value:seed": str(s)}) for s in range(seeds)],
                      ignore_index=True)
    return hypothesis_verdicts(evaluate_seeds(table, SCENARIO_OF))


def test_every_hypothesis_supported_at_the_edges_of_its_bands():
    everywhere = {f"H{i}": SUPPORTED for i in range(1, 7)}
    assert verdicts(supported_everywhere()) == everywhere
    assert over_seeds(supported_everywhere()) == everywhere


@pytest.mark.parametrize(("hypothesis", "change"), [
    ("H1", {("exp1", "e"): cell(successes=4, brake=0.1)}),              # 40 % < 50 %
    ("H2", {("exp1", "a"): cell(successes=2, brake=0.4, speed=3.0)}),   # 80 % < 90 %
    ("H3", {("exp1", "c"): cell(successes=1, brake=0.5, speed=3.0)}),   # brakes half
    ("H3", {("exp1", "d"): cell(successes=1, brake=0.4, speed=2.0)}),   # not faster
    ("H4", {("exp2", "e"): cell(successes=10, brake=0.3, gap=20.0)}),   # 100 % > band
    ("H4", {("exp2", "e"): cell(successes=4, brake=0.3, gap=20.0)}),    # 40 % < band
    ("H4", {("exp2", "e"): cell(successes=9, brake=0.3, gap=14.0)}),    # closer than E1
    ("H4", {("exp2", "c"): cell(successes=2, failure="timeout", brake=0.3,
                                gap=20.0)}),                            # 80 % fail
    ("H5", {("exp3", "mpc"): cell(successes=6, gap=10.0, gap_in=H6_OK)}),  # 60 % > band
    ("H5", {("exp3", "mpc"): cell(successes=1, gap=10.0, gap_in=H6_OK)}),  # 10 % < band
    ("H5", {("exp3", "b"): cell(brake=0.35, gap=18.0)}),                # brakes more in b
    ("H5", {("exp3", "d"): cell(brake=0.1, gap=5.0)}),                  # closest on d
    ("H6", {("exp3", "mpc"): cell(successes=5, gap=10.0, gap_in={
        "e": 10.0, "a": [25.0] * 5 + [5.0] * 5, "c": [25.0] * 6 + [5.0] * 4})}),  # 50 %
    ("H6", {("exp3", "mpc"): cell(successes=5, gap=10.0, gap_in={
        "e": 10.0, "a": [11.0] * 6 + [0.0] * 4, "c": [25.0] * 6 + [5.0] * 4})}),  # mean < 0
])
def test_one_change_breaks_exactly_its_hypothesis(hypothesis, change):
    spec = {**supported_everywhere(), **change}
    result = verdicts(spec)
    assert result[hypothesis] == NOT_SUPPORTED
    assert {k for k, v in result.items() if v != SUPPORTED} == {hypothesis}
    seeds = over_seeds(spec)  # a zero difference is inconclusive there, not refuted
    assert {k for k, v in seeds.items() if v != SUPPORTED} == {hypothesis}


@pytest.mark.parametrize(("dropped", "untested"), [
    ({("exp1", "e")}, {"H1", "H3", "H4"}),
    ({("exp1", "c")}, {"H2", "H3"}),
    ({("exp2", "mpc")}, {"H5"}),
    ({("exp3", "mpc")}, {"H5", "H6"}),
])
def test_missing_tests_give_not_tested(dropped, untested):
    spec = {k: v for k, v in supported_everywhere().items() if k not in dropped}
    result = verdicts(spec)
    assert {k for k, v in result.items() if v == NOT_TESTED} == untested
    assert {k for k, v in over_seeds(spec).items() if v == NOT_TESTED} == untested


def test_bands_include_their_edges_unless_open():
    assert Band(0.5).contains(0.5) and Band(0.5).contains(1.0) and not Band(0.5).contains(0.49)
    below = Band(0.0, 0.5, high_open=True)
    assert below.contains(0.0) and below.contains(0.499) and not below.contains(0.5)
    assert below.outside(0.5, 0.7) and not below.outside(0.4, 0.7)
    assert Band(0.5, 0.9).outside(0.91, 1.0) and Band(0.5, 0.9).outside(0.1, 0.49)


def test_a_claim_has_a_band_or_a_direction_and_fails_on_nan():
    with pytest.raises(ValueError, match="either a band or a direction"):
        Claim("H0", "both", Rate((1, "e"), ("success",)), band=Band(0.5), direction=1)
    assert not CLAIMS[0].holds(float("nan"))
    assert {c.hypothesis for c in CLAIMS} == {f"H{i}" for i in range(1, 7)}
