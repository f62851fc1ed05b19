"""The paper's findings (specification §9) judged on one study's test table.

A hypothesis is *supported* when every one of its claims (:mod:`agent.analyse.claims`) holds on
this run, *not supported* when one fails, and *not tested* when the table lacks a cell a
claim reads. One seed per experiment: a verdict is about this run, not a test across
seeds (that is :mod:`agent.analyse.seed_stats`).
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from agent.analyse.claims import (
    HYPOTHESES,
    NOT_SUPPORTED,
    NOT_TESTED,
    SUPPORTED,
    Claim,
    Table,
    cell_label,
    claims_of,
    missing_cells,
)


@dataclass
class Verdict:
    id: str
    claim: str
    verdict: str
    evidence: str


def _shown(claim: Claim, value: float) -> str:
    q = claim.quantity
    number = f"{value:.0%}" if q.percent else f"{value:+.2f}" if q.signed else f"{value:.2f}"
    return f"{claim.words}: {number} {'✓' if claim.holds(value) else '✗'}"


def judge(hypothesis: str, table: Table) -> Verdict:
    """One hypothesis's verdict, its evidence each claim's value with ✓ or ✗."""
    claims = claims_of(hypothesis)
    missing = sorted({cell for c in claims for cell in missing_cells(c, table)})
    if missing:
        return Verdict(hypothesis, HYPOTHESES[hypothesis], NOT_TESTED,
                       "no test of " + ", ".join(cell_label(c) for c in missing))
    values = [(c, c.quantity.value(table)) for c in claims]
    verdict = SUPPORTED if all(c.holds(v) for c, v in values) else NOT_SUPPORTED
    return Verdict(hypothesis, HYPOTHESES[hypothesis], verdict,
                   "; ".join(_shown(c, v) for c, v in values))


def evaluate(episodes: pd.DataFrame, condition_of: dict[str, int]) -> list[Verdict]:
    """Every hypothesis's verdict on a test table (``condition_of``: experiment → 1–3)."""
    table = Table(episodes, condition_of)
    return [judge(h, table) for h in HYPOTHESES]

