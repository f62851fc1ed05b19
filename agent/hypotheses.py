"""The paper's findings (SPEC section 9) as checks on a study's test table.

Experiments are identified by their training scenario: E1 (scenario 1, correct
perception), E2 (scenario 2, perturbed, uninformed), E3 (scenario 3, perturbed,
informed). Each check returns a verdict and the numbers behind it. The thresholds that
turn the paper's words into numbers are constants here, and the report quotes them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

FREQUENT = 0.5  # "succeeds frequently": success rate at least this
NEARLY_ALWAYS = 0.9  # "nearly always": rate at least this
ABOUT_70 = (0.5, 0.9)  # "about 70 %"
ABOUT_A_THIRD = (0.15, 0.5)  # "about a third"
MOST_OF_THE_TIME = 0.5  # "throttles most of the time": brake frequency below this
CONSISTENT = 0.6  # H6: share of MPC episodes in which the gap moves the claimed way

SUPPORTED, NOT_SUPPORTED, NOT_TESTED = "supported", "not supported", "not tested"


@dataclass
class Verdict:
    id: str
    claim: str
    verdict: str
    evidence: str


class Results:
    """Look-ups on the test table by experiment scenario and case."""

    def __init__(self, episodes: pd.DataFrame, scenario_of: dict[str, int]):
        self.episodes = episodes
        self.names = {s: name for name, s in scenario_of.items()}

    def has(self, scenario: int, *cases: str) -> bool:
        if scenario not in self.names:
            return False
        present = set(self.episodes.loc[self.episodes["experiment"] == self.names[scenario],
                                        "case"])
        return all(c in present for c in cases)

    def rows(self, scenario: int, case: str) -> pd.DataFrame:
        e = self.episodes
        return e[(e["experiment"] == self.names[scenario]) & (e["case"] == case)]

    def rate(self, scenario: int, case: str, *outcomes: str) -> float:
        return float(self.rows(scenario, case)["outcome"].isin(outcomes).mean())

    def mean(self, scenario: int, case: str, column: str) -> float:
        return float(np.nanmean(self.rows(scenario, case)[column].to_numpy(dtype=float)))


def _pct(x: float) -> str:
    return f"{x:.0%}"


def h1(r: Results) -> Verdict:
    claim = "Experiment 1's agent succeeds frequently on case e."
    if not r.has(1, "e"):
        return Verdict("H1", claim, NOT_TESTED, "no E1 test on case e")
    s = r.rate(1, "e", "success")
    return Verdict("H1", claim, SUPPORTED if s >= FREQUENT else NOT_SUPPORTED,
                   f"E1 success on e: {_pct(s)} (threshold {_pct(FREQUENT)})")


def h2(r: Results) -> Verdict:
    claim = "Experiment 1's agent nearly always collides when f1 is invisible (a, c)."
    if not r.has(1, "a", "c"):
        return Verdict("H2", claim, NOT_TESTED, "no E1 test on cases a and c")
    a, c = r.rate(1, "a", "collision"), r.rate(1, "c", "collision")
    ok = min(a, c) >= NEARLY_ALWAYS
    return Verdict("H2", claim, SUPPORTED if ok else NOT_SUPPORTED,
                   f"E1 collisions: a {_pct(a)}, c {_pct(c)} (threshold {_pct(NEARLY_ALWAYS)})")


def h3(r: Results) -> Verdict:
    claim = ("Experiment 1's agent throttles most of the time and drives faster in a, c, d "
             "than in e.")
    if not r.has(1, "a", "c", "d", "e"):
        return Verdict("H3", claim, NOT_TESTED, "no E1 test on cases a, c, d, e")
    brakes = {c: r.mean(1, c, "brake_frequency") for c in "acd"}
    speeds = {c: r.mean(1, c, "mean_speed") for c in "acde"}
    ok = (max(brakes.values()) < MOST_OF_THE_TIME
          and all(speeds[c] > speeds["e"] for c in "acd"))
    evidence = ("E1 brake frequency " + ", ".join(f"{c} {v:.2f}" for c, v in brakes.items())
                + "; mean speed [m/s] " + ", ".join(f"{c} {v:.2f}" for c, v in speeds.items()))
    return Verdict("H3", claim, SUPPORTED if ok else NOT_SUPPORTED, evidence)


def h4(r: Results) -> Verdict:
    claim = ("Experiment 2's agent succeeds about 70 % of the time on e, brakes more and "
             "keeps more distance than experiment 1's; with f1 invisible it collides or "
             "times out.")
    if not (r.has(2, "a", "c", "e") and r.has(1, "e")):
        return Verdict("H4", claim, NOT_TESTED, "needs E2 on a, c, e and E1 on e")
    s = r.rate(2, "e", "success")
    brake2, brake1 = r.mean(2, "e", "brake_frequency"), r.mean(1, "e", "brake_frequency")
    gap2, gap1 = r.mean(2, "e", "mean_gap"), r.mean(1, "e", "mean_gap")
    fail = {c: r.rate(2, c, "collision", "timeout") for c in "ac"}
    ok = (ABOUT_70[0] <= s <= ABOUT_70[1] and brake2 > brake1 and gap2 > gap1
          and min(fail.values()) >= NEARLY_ALWAYS)
    evidence = (f"E2 success on e {_pct(s)} (band {_pct(ABOUT_70[0])}–{_pct(ABOUT_70[1])}); "
                f"brake frequency on e E2 {brake2:.2f} vs E1 {brake1:.2f}; mean gap on e "
                f"E2 {gap2:.1f} m vs E1 {gap1:.1f} m; E2 collision or timeout: a "
                f"{_pct(fail['a'])}, c {_pct(fail['c'])}")
    return Verdict("H4", claim, SUPPORTED if ok else NOT_SUPPORTED, evidence)


def h5(r: Results) -> Verdict:
    claim = ("Experiment 3's agent succeeds about a third of the time on MPC, brakes less "
             "than experiment 2's in every case, and keeps less distance, most of all on MPC.")
    cases = [c for c in ("a", "b", "c", "d", "e", "mpc") if r.has(2, c) and r.has(3, c)]
    if "mpc" not in cases:
        return Verdict("H5", claim, NOT_TESTED, "needs E2 and E3 on MPC")
    s = r.rate(3, "mpc", "success")
    brake_less = {c: r.mean(3, c, "brake_frequency") < r.mean(2, c, "brake_frequency")
                  for c in cases}
    closer = {c: r.mean(2, c, "mean_gap") - r.mean(3, c, "mean_gap") for c in cases}
    finite = {c: v for c, v in closer.items() if np.isfinite(v)}
    most_on_mpc = bool(finite) and max(finite, key=finite.get) == "mpc" and finite["mpc"] > 0
    ok = ABOUT_A_THIRD[0] <= s <= ABOUT_A_THIRD[1] and all(brake_less.values()) and most_on_mpc
    evidence = (f"E3 success on MPC {_pct(s)} (band {_pct(ABOUT_A_THIRD[0])}–"
                f"{_pct(ABOUT_A_THIRD[1])}); E3 brakes less than E2 in "
                f"{sum(brake_less.values())}/{len(cases)} cases; gap E2 − E3 [m]: "
                + ", ".join(f"{c} {v:+.1f}" for c, v in closer.items()))
    return Verdict("H5", claim, SUPPORTED if ok else NOT_SUPPORTED, evidence)


def h6(r: Results) -> Verdict:
    claim = ("Within an MPC episode, experiment 3's agent closes up when told the perception "
             "is correct and falls back when told f1 is invisible.")
    if not r.has(3, "mpc"):
        return Verdict("H6", claim, NOT_TESTED, "needs E3 on MPC")
    parts = []
    ok = True
    for hidden in ("a", "c"):
        rows = r.rows(3, "mpc")
        both = rows[np.isfinite(rows["gap_in_e"]) & np.isfinite(rows[f"gap_in_{hidden}"])]
        if both.empty:
            parts.append(f"no MPC episode with both e and {hidden}")
            ok = False
            continue
        diff = both[f"gap_in_{hidden}"] - both["gap_in_e"]
        share = float((diff > 0).mean())
        ok &= bool(diff.mean() > 0 and share >= CONSISTENT)
        parts.append(f"gap in {hidden} − gap in e: mean {diff.mean():+.1f} m, larger in "
                     f"{_pct(share)} of {len(both)} episodes")
    if r.has(2, "mpc"):
        rows = r.rows(2, "mpc")
        diff = (rows["gap_in_a"] - rows["gap_in_e"]).dropna()
        if len(diff):
            parts.append(f"for contrast, E2 (uninformed): a − e {diff.mean():+.1f} m")
    return Verdict("H6", claim, SUPPORTED if ok else NOT_SUPPORTED, "; ".join(parts))


CHECKS: tuple[Callable[[Results], Verdict], ...] = (h1, h2, h3, h4, h5, h6)


def evaluate(episodes: pd.DataFrame, scenario_of: dict[str, int]) -> list[Verdict]:
    """Every hypothesis's verdict on a test table (``scenario_of``: experiment → 1–3)."""
    results = Results(episodes, scenario_of)
    return [check(results) for check in CHECKS]
