"""How training went, and criterion 3: did each learner learn its task and converge?

Read from an experiment's training table (``train_episodes``), its validations and the
test tables; nothing here reads H1–H6 or the value of information.

- **Quarters**: the outcome shares of the training episodes in each quarter of the
  training budget (by the step an episode ended at). A training *collapses* when a
  quarter of its second half has at least ``COLLAPSE_STUCK`` of its episodes ``stuck``.
- **The critic**: the median explained variance of the updates in each quarter
  (``updates``, one row per PPO update): how much of the returns the critic predicts.
- **Criterion 3**, per experiment on its own training case (E1 on e, E2 and E3 on MPC):

  (a) *learned*: mean test return ≥ ``RETURN_SHARE`` of the scripted driver with the same
      information (``SAME_INFORMATION``), and success at most ``SUCCESS_BELOW`` under it;
  (b) *converged*: the last ``LAST_SHARE`` of the training episodes succeed within
      ``CONVERGED_GAP`` of the chosen model's test success, and no quarter of the second
      half has ``CONVERGED_STUCK`` or more ``stuck``;
  (c) *final*: the final policy's test success within ``FINAL_GAP`` of the chosen one's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from agent.analyse.worth import best_uninformed
from agent.run_folder import ExperimentFolder, StudyFolder
from agent.tables import read_table, with_suffix
from agent.yardsticks import IDM_INFORMED, IDM_MASK
from sumo_scenario.config import CONDITIONS
from sumo_scenario.reward import COLLISION, STUCK, SUCCESS, TIMEOUT

QUARTERS = 4
OUTCOMES = (SUCCESS, COLLISION, STUCK, TIMEOUT)
COLLAPSE_STUCK = 0.50  # a second-half quarter this stuck: the report's collapse flag
RETURN_SHARE = 0.90  # (a) of the same-information scripted driver's mean return
SUCCESS_BELOW = 0.05  # (a) success at most this far below it
LAST_SHARE = 0.10  # (b) the share of the training episodes, at the end, compared
CONVERGED_GAP = 0.10  # (b) their success within this of the chosen model's test success
CONVERGED_STUCK = 0.05  # (b) no second-half quarter this stuck
FINAL_GAP = 0.10  # (c) final and chosen policies' test success within this


def quarter_shares(episodes: pd.DataFrame, total_steps: int) -> pd.DataFrame:
    """Outcome shares per quarter of the budget (rows: quarter 1–4; columns: the
    outcomes and ``episodes``, their count)."""
    quarter = np.minimum((episodes["timesteps"] - 1) * QUARTERS // total_steps, QUARTERS - 1)
    rows = []
    for q in range(QUARTERS):
        part = episodes[quarter == q]
        shares = {o: float((part["outcome"] == o).mean()) if len(part) else math.nan
                  for o in OUTCOMES}
        rows.append({"quarter": q + 1, **shares, "episodes": len(part)})
    return pd.DataFrame(rows)


def critic_by_quarter(updates: pd.DataFrame, total_steps: int) -> list[float]:
    """The median explained variance of the critic over the updates in each quarter of
    the budget (an update counted in the quarter of its last step; NaN: none there)."""
    quarter = np.minimum((updates["timesteps"] - 1) * QUARTERS // total_steps, QUARTERS - 1)
    return [float(updates.loc[quarter == q, "explained_variance"].median())
            if (quarter == q).any() else math.nan for q in range(QUARTERS)]


def second_half_stuck(quarters: pd.DataFrame) -> float:
    """The largest ``stuck`` share of the second half's quarters (0 with no episodes)."""
    stuck = quarters.loc[quarters["quarter"] > QUARTERS // 2, "stuck"].dropna()
    return float(stuck.max()) if len(stuck) else 0.0


def collapsed(quarters: pd.DataFrame) -> bool:
    """Whether a quarter of the second half is at least ``COLLAPSE_STUCK`` stuck."""
    return second_half_stuck(quarters) >= COLLAPSE_STUCK


def same_information(condition: int, episodes: pd.DataFrame, step_length: float
                     ) -> str | None:
    """The scripted driver with the information of a training condition: IDM on the mask
    (1), the better uninformed driver on MPC (2), IDM reading the one-hot (3)."""
    if condition == 1:
        return IDM_MASK
    if condition == 2:
        return best_uninformed(episodes, step_length)
    return IDM_INFORMED


@dataclass(frozen=True)
class Criterion3:
    """One experiment's criterion 3 (NaN and False where a table is missing)."""

    experiment: str
    case: str
    driver: str
    test_return: float
    driver_return: float
    test_success: float
    driver_success: float
    last_success: float  # the last LAST_SHARE of the training episodes
    stuck: float  # the largest second-half quarter's stuck share
    final_success: float
    #: Each quarter's (success, collision, stuck) shares and episodes (:func:`quarter_shares`).
    quarters: tuple[tuple[float, float, float, int], ...] = ()

    @property
    def collapsed(self) -> bool:
        """The report's collapse flag: a second-half quarter at least ``COLLAPSE_STUCK`` stuck."""
        return self.stuck >= COLLAPSE_STUCK

    @property
    def learned(self) -> bool:
        return (self.test_return >= RETURN_SHARE * self.driver_return
                and self.test_success >= self.driver_success - SUCCESS_BELOW - 1e-9)

    @property
    def converged(self) -> bool:
        return (abs(self.last_success - self.test_success) <= CONVERGED_GAP + 1e-9
                and self.stuck < CONVERGED_STUCK)

    @property
    def final(self) -> bool:
        return abs(self.final_success - self.test_success) <= FINAL_GAP + 1e-9

    @property
    def passes(self) -> bool:
        return self.learned and self.converged and self.final


def criterion3(name: str, condition: int, train: pd.DataFrame, total_steps: int,
               episodes: pd.DataFrame, final: pd.DataFrame | None, step_length: float
               ) -> Criterion3:
    """Criterion 3 of experiment ``name`` from its training table, the test's episodes
    and the final-policy table (``test/final_policy``, or None)."""
    case = CONDITIONS[condition][0]
    driver = same_information(condition, episodes, step_length) or IDM_MASK
    own = _rows(episodes, name, case)
    scripted = _rows(episodes, driver, case)
    last = train.sort_values("episode").tail(max(1, math.ceil(LAST_SHARE * len(train))))
    final_rows = (final[(final["experiment"] == name) & (final["policy"] == "final")]
                  if final is not None else pd.DataFrame(columns=["outcome"]))
    quarters = quarter_shares(train, total_steps)
    return Criterion3(
        name, case, driver, _mean(own, "return"), _mean(scripted, "return"),
        _success(own), _success(scripted), _success(last), second_half_stuck(quarters),
        _success(final_rows), _quarter_figures(quarters))


def _quarter_figures(quarters: pd.DataFrame) -> tuple[tuple[float, float, float, int], ...]:
    return tuple((q.success, q.collision, q.stuck, int(q.episodes))
                 for q in quarters.itertuples())


def quarter_cell(success: float, collision: float, stuck: float, episodes: int) -> str:
    """``success / collision / stuck (episodes)`` of one quarter of a training."""
    return f"{_share(success)} / {_share(collision)} / {_share(stuck)} ({episodes})"


def _rows(episodes: pd.DataFrame, who: str, case: str) -> pd.DataFrame:
    return episodes[(episodes["experiment"] == who) & (episodes["case"] == case)]


def _mean(rows: pd.DataFrame, column: str) -> float:
    return float(rows[column].mean()) if len(rows) else math.nan


def _success(rows: pd.DataFrame) -> float:
    return float((rows["outcome"] == "success").mean()) if len(rows) else math.nan


def study_criterion3(root: Path, experiments, episodes: pd.DataFrame, step_length: float
                     ) -> list[Criterion3]:
    """Criterion 3 of every trained experiment of the study in ``root``."""
    folder = StudyFolder(root)
    final_path = with_suffix(folder.final_policy, ".parquet")
    final = read_table(folder.final_policy) if final_path.is_file() else None
    out = []
    for exp in experiments:
        paths = ExperimentFolder(root / exp.name)
        if exp.condition in (1, 2, 3) and with_suffix(paths.train_episodes, ".parquet").is_file():
            out.append(criterion3(exp.name, exp.condition, read_table(paths.train_episodes),
                                  exp.total_steps, episodes, final, step_length))
    return out


def criterion_rows(results: list[Criterion3]) -> list[dict[str, Any]]:
    """Criterion 3 as table rows (the sweep report's per-seed columns)."""
    return [{"experiment": r.experiment, "learned": r.learned, "converged": r.converged,
             "final": r.final, "passes": r.passes, "collapsed": r.collapsed,
             **{f"quarter {q + 1}": quarter_cell(*figures)
                for q, figures in enumerate(r.quarters)}} for r in results]


def validation_curves(root: Path, experiments, episodes_per_validation: int,
                      path: Path) -> Path | None:
    """Each experiment's validation success over its training steps with a 95 % binomial
    band (normal approximation, ``±1.96·√(p(1−p)/n)`` for ``n`` validation episodes)."""
    from agent.analyse.figures import plt, save

    tables = {}
    for exp in experiments:
        stem = ExperimentFolder(root / exp.name).validation
        if with_suffix(stem, ".parquet").is_file():
            tables[exp.name] = read_table(stem)
    if not tables:
        return None
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for name, table in tables.items():
        p = table["success_rate"].to_numpy(float)
        band = 1.96 * np.sqrt(p * (1 - p) / episodes_per_validation)
        steps = table["timesteps"].to_numpy(float)
        (line,) = ax.plot(steps, p, "o-", ms=3, label=name)
        ax.fill_between(steps, np.clip(p - band, 0, 1), np.clip(p + band, 0, 1),
                        color=line.get_color(), alpha=0.15)
    ax.set(xlabel="training step", ylabel="validation success", ylim=(-0.02, 1.02),
           title=f"validation success ({episodes_per_validation} episodes, 95 % band)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, path)


def section(root: Path, experiments, episodes: pd.DataFrame, step_length: float
            ) -> list[str]:
    """The report's "How training went": outcome shares by quarter of training with the
    collapse flag, the validation curves, and criterion 3 (empty without training)."""
    trained = [e for e in experiments if with_suffix(
        ExperimentFolder(root / e.name).train_episodes, ".parquet").is_file()]
    if not trained:
        return []
    lines = ["## How training went", "",
             "Outcome shares of the training episodes in each quarter of the budget "
             "(success / collision / stuck, and how many episodes); *collapsed*: a quarter "
             f"of the second half with ≥ {COLLAPSE_STUCK:.0%} `stuck`. Every update's KL, "
             "clip fraction, std, explained variance and gradient norm: each experiment's "
             "`updates.csv`.", "",
             "| experiment | " + " | ".join(f"quarter {q + 1}" for q in range(QUARTERS))
             + " | collapsed |", "|---|" + "---|" * (QUARTERS + 1)]
    for exp in trained:
        quarters = quarter_shares(read_table(ExperimentFolder(root / exp.name).train_episodes),
                                  exp.total_steps)
        cells = [quarter_cell(*figures) for figures in _quarter_figures(quarters)]
        lines.append(f"| {exp.name} | " + " | ".join(cells)
                     + f" | {'**yes**' if collapsed(quarters) else 'no'} |")
    lines += _critic_lines(root, trained)
    figure = validation_curves(root, trained, trained[0].validation.episodes,
                               StudyFolder(root).figures / "validation_curves.png")
    if figure is not None:
        lines += ["", "![validation success](figures/validation_curves.png)"]
    lines += ["", *criterion3_lines(study_criterion3(root, trained, episodes, step_length))]
    return lines


def _critic_lines(root: Path, experiments) -> list[str]:
    """Markdown: each training's critic, its explained variance by quarter (none without
    the updates tables)."""
    rows = []
    for exp in experiments:
        updates = ExperimentFolder(root / exp.name).updates
        if with_suffix(updates, ".parquet").is_file():
            medians = critic_by_quarter(read_table(updates), exp.total_steps)
            rows.append(f"| {exp.name} | " + " | ".join(
                "–" if math.isnan(m) else f"{m:.2f}" for m in medians) + " |")
    if not rows:
        return []
    return ["", "How much of the returns the critic explains: the median explained "
            "variance of the updates in each quarter (1: all of it; 0: no better than "
            "their mean).", "",
            "| experiment | " + " | ".join(f"quarter {q + 1}" for q in range(QUARTERS)) + " |",
            "|---|" + "---|" * QUARTERS, *rows]


def criterion3_lines(results: list[Criterion3]) -> list[str]:
    """Markdown: criterion 3 per experiment, each condition with its figures."""
    if not results:
        return []
    lines = [f"**Criterion 3** (each experiment on its training case against the scripted "
             f"driver with the same information): (a) learned: mean test return ≥ "
             f"{RETURN_SHARE:.0%} of the driver's and success at most "
             f"{SUCCESS_BELOW * 100:.0f} points below; (b) converged: the last "
             f"{LAST_SHARE:.0%} of the training episodes succeed within "
             f"{CONVERGED_GAP * 100:.0f} points of the test, and no quarter of the second "
             f"half is ≥ {CONVERGED_STUCK:.0%} `stuck`; (c) the final policy's test success "
             f"within {FINAL_GAP * 100:.0f} points of the chosen one's.", "",
             "| experiment | case | driver | return (driver) | success (driver) | (a) | "
             "last training episodes' success | largest second-half stuck | (b) | final "
             "policy's success | (c) | passes |", "|---|---|---|---|---|---|---|---|---|---|"
             "---|---|"]
    for r in results:
        lines.append(
            f"| {r.experiment} | {r.case} | `{r.driver}` | {r.test_return:.1f} "
            f"({r.driver_return:.1f}) | {_share(r.test_success)} ({_share(r.driver_success)})"
            f" | {_mark(r.learned)} | {_share(r.last_success)} | {_share(r.stuck)} | "
            f"{_mark(r.converged)} | {_share(r.final_success)} | {_mark(r.final)} | "
            f"**{_mark(r.passes)}** |")
    return [*lines, ""]


def _share(value: float) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.0%}"


def _mark(ok: bool) -> str:
    return "✓" if ok else "✗"


def sweep_table(runs: list[tuple[str, dict[str, Any], list[Criterion3]]]) -> pd.DataFrame:
    """Criterion 3 per point and experiment from ``(point, values, results)``: the
    point's setting (its values but the seed), its seed, and each condition."""
    rows = []
    for point, values, results in runs:
        setting = ", ".join(f"{k}={v}" for k, v in values.items() if k != "seed") or "(base)"
        for row in criterion_rows(results):
            rows.append({"point": point, "setting": setting, "seed": values.get("seed", ""),
                         **row})
    return pd.DataFrame(rows)


def passing_settings(table: pd.DataFrame) -> dict[str, bool]:
    """Whether each setting passes criterion 3 on every seed and experiment it ran."""
    return {setting: bool(rows["passes"].all())
            for setting, rows in table.groupby("setting", sort=False)}


def sweep_section(table: pd.DataFrame) -> list[str]:
    """Markdown: criterion 3's conditions per point and experiment, and which settings
    pass on all their seeds."""
    if table.empty:
        return []
    lines = ["## Criterion 3 by seed", "",
             "(a) learned, (b) converged, (c) final policy as the chosen one "
             "(`agent/analyse/learning.py`); a setting passes when every experiment passes "
             "on every seed.", "",
             "| point | setting | seed | experiment | (a) | (b) | (c) | passes |",
             "|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        lines.append(f"| {r.point} | {r.setting} | {r.seed} | {r.experiment} | "
                     f"{_mark(r.learned)} | {_mark(r.converged)} | {_mark(r.final)} | "
                     f"**{_mark(r.passes)}** |")
    lines += ["", "| setting | seeds | passes on all seeds |", "|---|---|---|"]
    for setting, ok in passing_settings(table).items():
        seeds = sorted(set(table.loc[table["setting"] == setting, "seed"]), key=str)
        lines.append(f"| {setting} | {', '.join(map(str, seeds))} | **{_mark(ok)}** |")
    return [*lines, "", *_training_by_seed(table)]


def _training_by_seed(table: pd.DataFrame) -> list[str]:
    """Markdown: each point's trainings by quarter, with the collapse flag."""
    columns = [f"quarter {q + 1}" for q in range(QUARTERS)]
    lines = ["## How training went, by seed", "",
             "Outcome shares of each training's episodes in each quarter of its budget "
             "(success / collision / stuck, and how many episodes); *collapsed*: a quarter "
             f"of the second half with ≥ {COLLAPSE_STUCK:.0%} `stuck`.", "",
             "| point | seed | experiment | " + " | ".join(columns) + " | collapsed |",
             "|---|---|---|" + "---|" * (QUARTERS + 1)]
    for row in table.to_dict("records"):
        cells = [row.get(c) if isinstance(row.get(c), str) else "–" for c in columns]
        lines.append(f"| {row['point']} | {row['seed']} | {row['experiment']} | "
                     + " | ".join(cells)
                     + f" | {'**yes**' if row['collapsed'] else 'no'} |")
    return [*lines, ""]
