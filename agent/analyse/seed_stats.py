"""Statistics over seeds: the seed is the unit, paired test episodes sharpen comparisons.

For a multi-seed study (a sweep over ``seed``), each claim of H1–H6 (:mod:`agent.analyse.claims`)
is read on every seed's test table: a value that should lie in a band (the bootstrap 95 %
CI of its mean over seeds must lie inside), or a difference — between experiments or
cases on paired episodes (same test seed, same MPC schedule), or between two columns
within episodes — in a stated direction (across seeds its mean, bootstrap CI, effect
size and a one-sample t test). A claim is *supported* when its CI lies on the claimed
side (or inside the band), *not supported* when it lies on the other (outside),
*inconclusive* otherwise."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from agent.analyse.claims import (
    CLAIMS,
    INCONCLUSIVE,
    NOT_SUPPORTED,
    NOT_TESTED,
    SUPPORTED,
    Band,
    Claim,
    Table,
    testable,
)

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
    if len(values) < 2 or np.ptp(values) == 0:
        return 0.0 if len(values) > 1 and np.all(values != 0) else 1.0
    return float(stats.ttest_1samp(values, 0.0).pvalue)


def threshold_claim(hypothesis: str, claim: str, per_seed: np.ndarray,
                    band: Band) -> ClaimResult:
    """Per-seed values whose mean should lie in ``band``."""
    rng = np.random.default_rng(0)
    lo, hi = bootstrap_ci(per_seed, rng)
    if band.contains(lo) and band.contains(hi):
        verdict = SUPPORTED
    elif band.outside(lo, hi):
        verdict = NOT_SUPPORTED
    else:
        verdict = INCONCLUSIVE
    reference = band.reference()
    p = float(stats.ttest_1samp(per_seed, reference).pvalue) if np.ptp(per_seed) > 0 else 1.0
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


def per_seed_tables(episodes: pd.DataFrame, condition_of: dict[str, int]) -> list[Table]:
    """One table per training seed (column ``value:seed`` of a sweep's gathered table)."""
    seeds = sorted(episodes["value:seed"].unique(), key=str)
    return [Table(episodes[episodes["value:seed"] == s], condition_of) for s in seeds]


def judge_claim(claim: Claim, tables: list[Table]) -> ClaimResult:
    """One claim with the seed as the unit: its quantity on each seed's table (not tested
    when a seed lacks a cell the claim reads)."""
    if not all(testable(claim, t) for t in tables):
        nan = float("nan")
        return ClaimResult(claim.hypothesis, claim.words, [], nan, (nan, nan), nan, nan,
                           NOT_TESTED)
    per_seed = np.array([claim.quantity.value(t) for t in tables])
    if claim.band is not None:
        return threshold_claim(claim.hypothesis, claim.words, per_seed, claim.band)
    return difference_claim(claim.hypothesis, claim.words, per_seed, claim.direction)


def evaluate_seeds(episodes: pd.DataFrame, condition_of: dict[str, int]) -> list[ClaimResult]:
    """Every claim of H1–H6, seed as the unit."""
    tables = per_seed_tables(episodes, condition_of)
    return [judge_claim(c, tables) for c in CLAIMS]


def hypothesis_verdicts(results: list[ClaimResult]) -> dict[str, str]:
    """Per hypothesis: not tested when a claim is, else supported when every claim is,
    not supported when one is not, inconclusive otherwise."""
    out: dict[str, str] = {}
    for h in dict.fromkeys(r.hypothesis for r in results):
        verdicts = {r.verdict for r in results if r.hypothesis == h}
        out[h] = next((v for v in (NOT_TESTED, NOT_SUPPORTED) if v in verdicts),
                      SUPPORTED if verdicts == {SUPPORTED} else INCONCLUSIVE)
    return out


def verdict_table(results: list[ClaimResult]) -> str:
    """Markdown: one row per claim with the numbers behind its verdict."""
    lines = ["| | claim | per seed | mean | 95 % CI | effect size | p | verdict |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results:
        if r.verdict == NOT_TESTED:
            lines.append(f"| {r.hypothesis} | {r.claim} | – | – | – | – | – | **{r.verdict}** |")
            continue
        seeds = ", ".join(f"{v:.2f}" for v in r.per_seed)
        lines.append(f"| {r.hypothesis} | {r.claim} | {seeds} | {r.mean:.3f} | "
                     f"[{r.ci[0]:.3f}, {r.ci[1]:.3f}] | {r.effect_size:.2f} | "
                     f"{r.p_value:.3f} | **{r.verdict}** |")
    return "\n".join(lines)
