"""Statistics over seeds: the seed is the unit, paired test episodes sharpen comparisons.

For a multi-seed study (a sweep over ``seed``), each hypothesis H1–H6 becomes one or more
claims on per-seed values: a threshold on a rate (the bootstrap 95 % CI of the mean over
seeds must clear it), or a difference between experiments or cases in a stated direction
(per seed, the mean over paired episodes — same test seed, same MPC schedule — of the
difference; then across seeds its mean, bootstrap CI, effect size and a one-sample t
test across seeds). A claim is *supported* when its CI lies on the claimed side,
*not supported* when it lies on the other, *inconclusive* otherwise.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

SUPPORTED, NOT_SUPPORTED, INCONCLUSIVE = "supported", "not supported", "inconclusive"
ALPHA = 0.05
BOOTSTRAP = 10_000


@dataclass
class ClaimResult:
    hypothesis: str
    claim: str
    per_seed: list[float]
    mean: float
    ci: tuple[float, float]
    effect_size: float  # Cohen's d of the per-seed values (differences: against 0)
    p_value: float
    verdict: str


def bootstrap_ci(values: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """Bootstrap 95 % CI of the mean (scipy's BCa; the percentile interval where BCa is
    undefined, as with few distinct values; a point when every value is the same)."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2 or np.ptp(values) == 0:
        return float(values.mean()), float(values.mean())
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a degenerate BCa interval: NaN and a warning
            interval = stats.bootstrap((values,), np.mean, n_resamples=BOOTSTRAP,
                                       confidence_level=0.95, method=method,
                                       rng=rng).confidence_interval
        if np.isfinite(interval.low) and np.isfinite(interval.high):
            break
    return float(interval.low), float(interval.high)


def cohens_d(values: np.ndarray, reference: float = 0.0) -> float:
    sd = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
    diff = float(np.mean(values)) - reference
    return float(np.sign(diff) * np.inf) if sd == 0 and diff else (diff / sd if sd else 0.0)


def seed_test_p(values: np.ndarray) -> float:
    """Two-sided p of a one-sample t test of per-seed differences against 0.

    (A sign-flip permutation or Wilcoxon test cannot go below p = 0.0625 with 5 seeds.)
    """
    if len(values) < 2 or np.std(values) == 0:
        return 0.0 if len(values) > 1 and np.all(values != 0) else 1.0
    return float(stats.ttest_1samp(values, 0.0).pvalue)


def threshold_claim(hypothesis: str, claim: str, per_seed: np.ndarray, low: float,
                    high: float = 1.0) -> ClaimResult:
    """Per-seed values whose mean should lie within [low, high]."""
    rng = np.random.default_rng(0)
    lo, hi = bootstrap_ci(per_seed, rng)
    if lo >= low and hi <= high:
        verdict = SUPPORTED
    elif hi < low or lo > high:
        verdict = NOT_SUPPORTED
    else:
        verdict = INCONCLUSIVE
    reference = low if high >= 1.0 else (low + high) / 2
    p = float(stats.ttest_1samp(per_seed, reference).pvalue) if np.std(per_seed) > 0 else 1.0
    return ClaimResult(hypothesis, claim, per_seed.tolist(), float(per_seed.mean()), (lo, hi),
                       cohens_d(per_seed, reference), p, verdict)


def difference_claim(hypothesis: str, claim: str, per_seed: np.ndarray,
                     direction: int) -> ClaimResult:
    """Per-seed differences whose mean should have the sign ``direction`` (+1 or −1)."""
    rng = np.random.default_rng(0)
    lo, hi = bootstrap_ci(per_seed, rng)
    p = seed_test_p(per_seed)
    if direction * lo > 0 and direction * hi > 0 and p < ALPHA:
        verdict = SUPPORTED
    elif direction * lo < 0 and direction * hi < 0 and p < ALPHA:
        verdict = NOT_SUPPORTED
    else:
        verdict = INCONCLUSIVE
    return ClaimResult(hypothesis, claim, per_seed.tolist(), float(per_seed.mean()), (lo, hi),
                       cohens_d(per_seed), p, verdict)


def _nanmean(values) -> float:
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    return float(finite.mean()) if finite.size else float("nan")


class SeedTable:
    """Per-seed look-ups on a sweep's gathered test table (column ``value:seed``)."""

    def __init__(self, episodes: pd.DataFrame, names: dict[int, str]):
        self.e = episodes
        self.names = names  # scenario → experiment name
        self.seeds = sorted(episodes["value:seed"].unique(), key=str)

    def rows(self, scenario: int, case: str) -> pd.DataFrame:
        e = self.e
        return e[(e["experiment"] == self.names[scenario]) & (e["case"] == case)]

    def rate(self, scenario: int, case: str, outcome: str) -> np.ndarray:
        rows = self.rows(scenario, case)
        return np.array([(rows[rows["value:seed"] == s]["outcome"] == outcome).mean()
                         for s in self.seeds])

    def mean(self, scenario: int, case: str, column: str) -> np.ndarray:
        rows = self.rows(scenario, case)
        return np.array([_nanmean(rows[rows["value:seed"] == s][column]) for s in self.seeds])

    def paired(self, a: tuple[int, str], b: tuple[int, str], column: str) -> np.ndarray:
        """Per seed: the mean over paired test episodes of ``column`` of a minus b."""
        left, right = self.rows(*a), self.rows(*b)
        merged = left.merge(right, on=["value:seed", "episode"], suffixes=("_a", "_b"))
        diff = merged[f"{column}_a"] - merged[f"{column}_b"]
        return np.array([_nanmean(diff[merged["value:seed"] == s]) for s in self.seeds])

    def within(self, scenario: int, case: str, first: str, second: str) -> np.ndarray:
        """Per seed: the mean over episodes of column ``first`` minus ``second``."""
        rows = self.rows(scenario, case)
        diff = rows[first] - rows[second]
        return np.array([_nanmean(diff[rows["value:seed"] == s]) for s in self.seeds])


def evaluate_seeds(episodes: pd.DataFrame, scenario_of: dict[str, int]) -> list[ClaimResult]:
    """Every claim of H1–H6 that the table allows, seed as the unit."""
    names = {s: n for n, s in scenario_of.items()}
    t = SeedTable(episodes, names)
    out: list[ClaimResult] = []
    present = set(zip(t.e["experiment"], t.e["case"], strict=True))

    def ok(*pairs: tuple[int, str]) -> bool:
        return all(s in names and (names[s], c) in present for s, c in pairs)

    if ok((1, "e")):
        out.append(threshold_claim("H1", "E1 success rate on e ≥ 50 %", t.rate(1, "e", "success"),
                                   0.5))
    for case in ("a", "c"):
        if ok((1, case)):
            out.append(threshold_claim("H2", f"E1 collision rate on {case} ≥ 90 %",
                                       t.rate(1, case, "collision"), 0.9))
    for case in ("a", "c", "d"):
        if ok((1, case), (1, "e")):
            out.append(difference_claim("H3", f"E1 drives faster on {case} than on e [m/s]",
                                        t.paired((1, case), (1, "e"), "mean_speed"), +1))
    if ok((2, "e")):
        out.append(threshold_claim("H4", "E2 success rate on e about 70 % (50–90 %)",
                                   t.rate(2, "e", "success"), 0.5, 0.9))
    if ok((2, "e"), (1, "e")):
        out.append(difference_claim("H4", "E2 brakes more than E1 on e",
                                    t.paired((2, "e"), (1, "e"), "brake_frequency"), +1))
        out.append(difference_claim("H4", "E2 keeps more distance than E1 on e [m]",
                                    t.paired((2, "e"), (1, "e"), "mean_gap"), +1))
    if ok((3, "mpc")):
        out.append(threshold_claim("H5", "E3 success rate on MPC about a third (15–50 %)",
                                   t.rate(3, "mpc", "success"), 0.15, 0.5))
    for case in ("a", "b", "c", "d", "e", "mpc"):
        if ok((3, case), (2, case)):
            out.append(difference_claim("H5", f"E3 brakes less than E2 on {case}",
                                        t.paired((3, case), (2, case), "brake_frequency"), -1))
    if ok((3, "mpc"), (2, "mpc")):
        out.append(difference_claim("H5", "E3 keeps less distance than E2 on MPC [m]",
                                    t.paired((3, "mpc"), (2, "mpc"), "mean_gap"), -1))
    for hidden in ("a", "c"):
        if ok((3, "mpc")):
            out.append(difference_claim(
                "H6", f"E3 falls back when told {hidden} vs e, within MPC [m]",
                t.within(3, "mpc", f"gap_in_{hidden}", "gap_in_e"), +1))
    return out


def verdict_table(results: list[ClaimResult]) -> str:
    """Markdown: one row per claim with the numbers behind its verdict."""
    lines = ["| | claim | per seed | mean | 95 % CI | effect size | p | verdict |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results:
        seeds = ", ".join(f"{v:.2f}" for v in r.per_seed)
        lines.append(f"| {r.hypothesis} | {r.claim} | {seeds} | {r.mean:.3f} | "
                     f"[{r.ci[0]:.3f}, {r.ci[1]:.3f}] | {r.effect_size:.2f} | "
                     f"{r.p_value:.3f} | **{r.verdict}** |")
    return "\n".join(lines)
