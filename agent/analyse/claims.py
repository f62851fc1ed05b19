"""The paper's findings (specification §9) as data, in one place.

Each hypothesis H1–H6 is a sentence and a set of claims; each claim reads one quantity
from a test table and says where it must lie: in a band (a rate "about 70 %") or on one
side of zero (a difference "brakes more"). Experiments are named by their training
condition (the paper's scenario): E1 (1, correct perception), E2 (2, perturbed,
uninformed), E3 (3, perturbed, informed). Two evaluators read these claims:
:mod:`agent.analyse.hypotheses` on one run, :mod:`agent.analyse.seed_stats` with the seed
as the unit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pandas as pd

from agent.evaluate.metrics import nanmean
from sumo_scenario.cases import CASE_CODES, MPC

FREQUENT = 0.5  # "succeeds frequently": success rate at least this
NEARLY_ALWAYS = 0.9  # "nearly always": rate at least this
ABOUT_70 = (0.5, 0.9)  # "about 70 %"
ABOUT_A_THIRD = (0.15, 0.5)  # "about a third"
MOST_OF_THE_TIME = 0.5  # "throttles most of the time": brake frequency below this
CONSISTENT = 0.6  # H6: share of MPC episodes in which the gap moves the claimed way

SUPPORTED, NOT_SUPPORTED, NOT_TESTED = "supported", "not supported", "not tested"
INCONCLUSIVE = "inconclusive"  # over seeds: the CI straddles the claimed side

Cell = tuple[int, str]  # (training scenario of the experiment, test case)


class Table:
    """Look-ups on one run's test table (one row per test episode)."""

    def __init__(self, episodes: pd.DataFrame, condition_of: dict[str, int]):
        self.episodes = episodes
        self.names = {s: name for name, s in condition_of.items()}
        self._present = set(zip(episodes["experiment"], episodes["case"], strict=True))

    def has(self, cell: Cell) -> bool:
        scenario, case = cell
        return scenario in self.names and (self.names[scenario], case) in self._present

    def rows(self, cell: Cell) -> pd.DataFrame:
        scenario, case = cell
        e = self.episodes
        return e[(e["experiment"] == self.names[scenario]) & (e["case"] == case)]


class Quantity(Protocol):
    percent: bool  # a share, shown in per cent
    signed: bool  # a difference, shown with its sign

    def needs(self) -> tuple[Cell, ...]: ...

    def value(self, table: Table) -> float: ...


@dataclass(frozen=True)
class _InCell:
    """A quantity read from one (experiment, case) cell."""

    cell: Cell

    def needs(self) -> tuple[Cell, ...]:
        return (self.cell,)


@dataclass(frozen=True)
class Rate(_InCell):
    """Share of the cell's episodes that ended in one of ``outcomes``."""

    outcomes: tuple[str, ...]
    percent, signed = True, False

    def value(self, table: Table) -> float:
        return float(table.rows(self.cell)["outcome"].isin(self.outcomes).mean())


@dataclass(frozen=True)
class Mean(_InCell):
    """Mean over the cell's episodes of a metric column (NaN episodes left out)."""

    column: str
    percent, signed = False, False

    def value(self, table: Table) -> float:
        return nanmean(table.rows(self.cell)[self.column])


@dataclass(frozen=True)
class Paired:
    """Mean over paired test episodes (same episode number) of a column, cell a − cell b."""

    a: Cell
    b: Cell
    column: str
    percent, signed = False, True

    def needs(self) -> tuple[Cell, ...]:
        return (self.a, self.b)

    def value(self, table: Table) -> float:
        merged = table.rows(self.a).merge(table.rows(self.b), on="episode",
                                          suffixes=("_a", "_b"))
        return nanmean(merged[f"{self.column}_a"] - merged[f"{self.column}_b"])


@dataclass(frozen=True)
class _ColumnPair(_InCell):
    """Two columns of one cell's episodes compared episode by episode."""

    first: str
    second: str


@dataclass(frozen=True)
class Within(_ColumnPair):
    """Mean over the cell's episodes of one column minus another."""

    percent, signed = False, True

    def value(self, table: Table) -> float:
        rows = table.rows(self.cell)
        return nanmean(rows[self.first] - rows[self.second])


@dataclass(frozen=True)
class ShareLarger(_ColumnPair):
    """Share of the cell's episodes (with both columns finite) in which first > second."""

    percent, signed = True, False

    def value(self, table: Table) -> float:
        rows = table.rows(self.cell)
        both = rows[np.isfinite(rows[self.first]) & np.isfinite(rows[self.second])]
        return float((both[self.first] > both[self.second]).mean()) if len(both) else np.nan


@dataclass(frozen=True)
class Contrast:
    """One quantity minus another (e.g. a difference larger in one case than another)."""

    left: Quantity
    right: Quantity
    percent, signed = False, True

    def needs(self) -> tuple[Cell, ...]:
        return (*self.left.needs(), *self.right.needs())

    def value(self, table: Table) -> float:
        return self.left.value(table) - self.right.value(table)


@dataclass(frozen=True)
class Band:
    """The interval [low, high] a value must lie in (``high_open``: [low, high))."""

    low: float
    high: float = 1.0
    high_open: bool = False

    def contains(self, value: float) -> bool:
        below_top = value < self.high if self.high_open else value <= self.high
        return bool(self.low <= value and below_top)

    def outside(self, low: float, high: float) -> bool:
        """The whole interval [low, high] lies outside the band."""
        return bool(high < self.low or (low >= self.high if self.high_open else low > self.high))

    def reference(self) -> float:
        """The edge a test against the band compares with (the midpoint of a two-sided
        band of a share)."""
        if self.high >= 1.0:
            return self.low
        return self.high if self.low <= 0.0 else (self.low + self.high) / 2


@dataclass(frozen=True)
class Claim:
    """One checkable part of a hypothesis: ``quantity`` in ``band``, or on the side of
    zero given by ``direction`` (+1 above, −1 below)."""

    hypothesis: str
    words: str
    quantity: Quantity
    band: Band | None = None
    direction: int = 0

    def __post_init__(self) -> None:
        if (self.band is None) == (self.direction == 0):
            raise ValueError(f"{self.words}: give either a band or a direction")

    def holds(self, value: float) -> bool:
        if not np.isfinite(value):
            return False
        return self.band.contains(value) if self.band else value * self.direction > 0


HYPOTHESES = {
    "H1": "Experiment 1's agent succeeds frequently on case e.",
    "H2": "Experiment 1's agent nearly always collides when f1 is invisible (a, c).",
    "H3": "Experiment 1's agent throttles most of the time and drives faster in a, c, d "
          "than in e.",
    "H4": "Experiment 2's agent succeeds about 70 % of the time on e, brakes more and keeps "
          "more distance than experiment 1's; with f1 invisible it collides or times out.",
    "H5": "Experiment 3's agent succeeds about a third of the time on MPC, brakes less than "
          "experiment 2's in every case, and keeps less distance, most of all on MPC.",
    "H6": "Within an MPC episode, experiment 3's agent closes up when told the perception "
          "is correct and falls back when told f1 is invisible.",
}
TEST_CASES = (*CASE_CODES, MPC)  # the paper's cases and its MPC
SUCCESS, FAILED = ("success",), ("collision", "timeout")


def _pct(x: float) -> str:
    return f"{x * 100:.0f} %"


def _span(band: tuple[float, float]) -> str:
    return f"{band[0] * 100:.0f}–{_pct(band[1])}"


def _gap_deficit(case: str) -> Paired:
    return Paired((2, case), (3, case), "mean_gap")


CLAIMS: tuple[Claim, ...] = (
    Claim("H1", f"E1 success rate on e ≥ {_pct(FREQUENT)}", Rate((1, "e"), SUCCESS),
          band=Band(FREQUENT)),
    *(Claim("H2", f"E1 collision rate on {c} ≥ {_pct(NEARLY_ALWAYS)}",
            Rate((1, c), ("collision",)), band=Band(NEARLY_ALWAYS)) for c in "ac"),
    *(Claim("H3", f"E1 brake frequency on {c} < {_pct(MOST_OF_THE_TIME)}",
            Mean((1, c), "brake_frequency"), band=Band(0.0, MOST_OF_THE_TIME, high_open=True))
      for c in "acd"),
    *(Claim("H3", f"E1 drives faster on {c} than on e [m/s]",
            Paired((1, c), (1, "e"), "mean_speed"), direction=+1) for c in "acd"),
    Claim("H4", f"E2 success rate on e about 70 % ({_span(ABOUT_70)})",
          Rate((2, "e"), SUCCESS), band=Band(*ABOUT_70)),
    Claim("H4", "E2 brakes more than E1 on e", Paired((2, "e"), (1, "e"), "brake_frequency"),
          direction=+1),
    Claim("H4", "E2 keeps more distance than E1 on e [m]",
          Paired((2, "e"), (1, "e"), "mean_gap"), direction=+1),
    *(Claim("H4", f"E2 collides or times out on {c} ≥ {_pct(NEARLY_ALWAYS)}",
            Rate((2, c), FAILED), band=Band(NEARLY_ALWAYS)) for c in "ac"),
    Claim("H5", f"E3 success rate on MPC about a third ({_span(ABOUT_A_THIRD)})",
          Rate((3, "mpc"), SUCCESS), band=Band(*ABOUT_A_THIRD)),
    *(Claim("H5", f"E3 brakes less than E2 on {c}",
            Paired((3, c), (2, c), "brake_frequency"), direction=-1) for c in TEST_CASES),
    Claim("H5", "E3 keeps less distance than E2 on MPC [m]",
          Paired((3, "mpc"), (2, "mpc"), "mean_gap"), direction=-1),
    *(Claim("H5", f"E3's distance below E2's larger on MPC than on {c} [m]",
            Contrast(_gap_deficit("mpc"), _gap_deficit(c)), direction=+1)
      for c in TEST_CASES[:-1]),
    *(claim for hidden in "ac" for claim in (
        Claim("H6", f"E3 falls back when told {hidden} vs e, within MPC [m]",
              Within((3, "mpc"), f"gap_in_{hidden}", "gap_in_e"), direction=+1),
        Claim("H6", f"E3's gap larger when told {hidden} than e, share of MPC episodes "
              f"≥ {_pct(CONSISTENT)}", ShareLarger((3, "mpc"), f"gap_in_{hidden}", "gap_in_e"),
              band=Band(CONSISTENT)))),
)


def claims_of(hypothesis: str) -> list[Claim]:
    return [c for c in CLAIMS if c.hypothesis == hypothesis]


def missing_cells(claim: Claim, table: Table) -> list[Cell]:
    """The cells a claim reads that the table has no test of."""
    return [cell for cell in claim.quantity.needs() if not table.has(cell)]


def testable(claim: Claim, table: Table) -> bool:
    return not missing_cells(claim, table)


def cell_label(cell: Cell) -> str:
    scenario, case = cell
    return f"E{scenario} on {case}"
