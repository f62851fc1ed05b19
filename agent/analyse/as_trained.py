"""Tested as trained: is the policy the protocol tests the one that training shaped?

Two views of one run folder:

- **Both ways**: each agent's success, collisions and mean speed on the ``both_ways``
  cases (e, MPC, blind by default) acting deterministically and sampled, on the same
  paired episodes (``test/both_ways``).
- **As trained**: each experiment's chosen model, tested on its own training scenario
  (e for condition 1, MPC for 2 and 3) the way the protocol acts, against the success
  of the ``WINDOW`` training episodes that ended just before the chosen checkpoint was
  saved (the last ``WINDOW`` for the final policy): what that policy did while it
  trained. The two agree within ``MAX_GAP`` when the tested policy is the trained one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from agent.run_folder import ExperimentFolder, StudyFolder
from agent.tables import read_json, read_table, with_suffix
from agent.train.selection import FINAL
from sumo_scenario.config import CONDITIONS

#: Training episodes before the chosen checkpoint whose success is compared.
WINDOW = 100
#: Largest difference [share] between test and training success that passes.
MAX_GAP = 0.15
#: The test case of each paper training scenario (its perception in training).
OWN_CASE = {condition: CONDITIONS[condition][0] for condition in (1, 2, 3)}
QUANTITIES = ("success", "collision", "mean_speed")


def training_success(train_episodes: pd.DataFrame, chosen_episode: int,
                     window: int = WINDOW) -> tuple[float, int]:
    """Success share of the ``window`` training episodes that ended at or before
    ``chosen_episode`` (the last ``window`` for ``FINAL``), and how many there were."""
    rows = train_episodes.sort_values("episode")
    if chosen_episode != FINAL:
        rows = rows[rows["episode"] <= chosen_episode]
    rows = rows.tail(window)
    if rows.empty:
        return float("nan"), 0
    return float((rows["outcome"] == "success").mean()), len(rows)


def as_trained_rows(root: Path, experiments, episodes: pd.DataFrame) -> list[dict[str, Any]]:
    """Per experiment with a chosen model and a training table: its test success on its
    own training scenario, the training success before its checkpoint, and the gap."""
    rows = []
    for exp in experiments:
        paths = ExperimentFolder(root / exp.name)
        table = with_suffix(paths.train_episodes, ".parquet")
        if not (paths.selection.is_file() and table.is_file()):
            continue
        chosen = read_json(paths.selection)["chosen_episode"]
        trained, count = training_success(read_table(paths.train_episodes), chosen)
        case = OWN_CASE[exp.condition]
        tested = episodes[(episodes["experiment"] == exp.name) & (episodes["case"] == case)]
        if tested.empty:
            continue
        test_success = float((tested["outcome"] == "success").mean())
        gap = test_success - trained
        rows.append({"experiment": exp.name, "case": case, "chosen_episode": chosen,
                     "evaluation": exp.evaluation, "test_success": test_success,
                     "train_success": trained, "train_window": count, "gap": gap,
                     "passes": bool(abs(gap) <= MAX_GAP + 1e-9)})
    return rows


def as_trained_section(root: Path, experiments, episodes: pd.DataFrame) -> list[str]:
    """Markdown: the as-trained comparison per experiment."""
    rows = as_trained_rows(root, experiments, episodes)
    if not rows:
        return []
    lines = ["| experiment | tested on | chosen checkpoint | acting | test success | "
             f"success of the {WINDOW} training episodes before it | gap | within "
             f"{MAX_GAP:.0%} |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        episode = r["chosen_episode"]
        chosen = "final policy" if episode == FINAL else f"episode {episode}"
        lines.append(f"| {r['experiment']} | {r['case']} | {chosen} | {r['evaluation']} | "
                     f"{r['test_success']:.0%} | {r['train_success']:.0%} "
                     f"({r['train_window']} episodes) | {r['gap']:+.0%} | "
                     f"{'yes' if r['passes'] else '**no**'} |")
    return lines


def both_ways_summary(both: pd.DataFrame) -> pd.DataFrame:
    """Success and collision shares and mean speed per experiment, case and evaluation."""
    return (both.assign(success=both["outcome"] == "success",
                        collision=both["outcome"] == "collision")
            .groupby(["experiment", "case", "evaluation"], sort=True)[list(QUANTITIES)]
            .mean().reset_index())


def both_ways_section(both: pd.DataFrame) -> list[str]:
    """Markdown: deterministic and sampled side by side per experiment and case."""
    summary = both_ways_summary(both)
    lines = ["| experiment | case | success det. | success sampled | collisions det. | "
             "collisions sampled | speed det. [m/s] | speed sampled [m/s] |",
             "|---|---|---|---|---|---|---|---|"]
    for (name, case), rows in summary.groupby(["experiment", "case"], sort=True):
        by = rows.set_index("evaluation")
        cell = {(q, e): by.loc[e, q] if e in by.index else float("nan")
                for q in QUANTITIES for e in ("deterministic", "sampled")}
        lines.append(f"| {name} | {case} | {cell['success', 'deterministic']:.0%} | "
                     f"{cell['success', 'sampled']:.0%} | "
                     f"{cell['collision', 'deterministic']:.0%} | "
                     f"{cell['collision', 'sampled']:.0%} | "
                     f"{cell['mean_speed', 'deterministic']:.2f} | "
                     f"{cell['mean_speed', 'sampled']:.2f} |")
    return lines


def report_section(root: Path, experiments, episodes: pd.DataFrame) -> list[str]:
    """The report's "Tested as trained" section (empty when the run has neither table)."""
    both_path = StudyFolder(root).both_ways.with_suffix(".parquet")
    trained = as_trained_section(root, experiments, episodes)
    if not trained and not both_path.is_file():
        return []
    lines = ["## Tested as trained", ""]
    if trained:
        lines += ["Each chosen model on its own training scenario, tested as the protocol "
                  "acts (`evaluation`), against what the same policy did in the "
                  f"{WINDOW} training episodes that ended just before its checkpoint was "
                  "saved (sampled, as it trained):", "", *trained, ""]
    if both_path.is_file():
        lines += ["Every agent acting deterministically (its mean action) and sampled "
                  "(drawn from its own distribution, as it trained) on the same paired "
                  "episodes:", "", *both_ways_section(read_table(StudyFolder(root).both_ways)),
                  ""]
    return lines
