"""A sweep's comparison report: the points' status, the scripted yardsticks, success by
point, the calibration criteria, criterion 3 and the agents beside their scripted
bounds per seed, the statistics over seeds, and metrics against a swept value.

``jobs`` are the sweep's points as :mod:`agent.run.sweep` runs them, ``(base config,
overrides with the point's output folder, name, values)``; ``results`` their statuses
(``status`` "done", "failed", "not run" or "to test again" (finished under another
test protocol; its results left out), with ``error`` and ``attempts``).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from agent.analyse import calibration, figures, information, learning, worth
from agent.analyse.as_trained import as_trained_rows, both_ways_summary
from agent.analyse.calibration import CriterionConfig
from agent.analyse.information import step_length
from agent.analyse.report import perception_rows
from agent.analyse.seed_stats import (
    bootstrap_ci,
    evaluate_seeds,
    hypothesis_verdicts,
    verdict_table,
)
from agent.run_folder import StudyFolder, SweepFolder, load_resolved, value_text
from agent.tables import read_table, with_suffix, write_table, write_text
from agent.yardsticks import NAMES, described


def gather(folder: SweepFolder, jobs: list, results: list[dict[str, Any]]) -> pd.DataFrame:
    """Every finished point's test episodes, with the point and its values as columns."""
    frames = []
    for (_, sets, name, point), result in zip(jobs, results, strict=True):
        if result["status"] != "done":
            continue
        frames.append(_with_values(read_table(StudyFolder(Path(sets["output"])).episodes),
                                   name, point))
    table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    if not table.empty:
        write_table(table, folder.episodes)
    return table


def _finished_points(jobs: list, results: list[dict[str, Any]]):
    """(output folder, name, values) of each finished point."""
    for (_, sets, name, point), result in zip(jobs, results, strict=True):
        if result["status"] == "done":
            yield Path(sets["output"]), name, point


def _with_values(frame: pd.DataFrame, name: str, point: dict[str, Any]) -> pd.DataFrame:
    frame = frame.copy()
    frame.insert(0, "point", name)
    for key, value in point.items():
        frame.insert(1, f"value:{key}", value_text(value))
    return frame


def _gather_points(jobs: list, results: list[dict[str, Any]],
                   table_of: Callable[[Path], pd.DataFrame | None]) -> pd.DataFrame:
    """``table_of(point folder)`` of each finished point, tagged with its values (empty
    when no point has one; ``table_of`` returns None for a point without it)."""
    frames = [_with_values(frame, name, point)
              for output, name, point in _finished_points(jobs, results)
              if (frame := table_of(output)) is not None]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def _stored(stem: Callable[[StudyFolder], Path]) -> Callable[[Path], pd.DataFrame | None]:
    """A point folder's table ``stem(StudyFolder)``, None when it was not written."""
    def table_of(output: Path) -> pd.DataFrame | None:
        path = stem(StudyFolder(output))
        return read_table(path) if with_suffix(path, ".parquet").is_file() else None
    return table_of


def _as_trained(output: Path) -> pd.DataFrame | None:

    _, experiments = load_resolved(output)
    rows = as_trained_rows(output, experiments, read_table(StudyFolder(output).episodes))
    return pd.DataFrame(rows) if rows else None


def _both_ways(output: Path) -> pd.DataFrame | None:

    table = _stored(lambda f: f.both_ways)(output)
    return None if table is None else both_ways_summary(table)


def gather_as_trained(jobs: list, results: list[dict[str, Any]]) -> pd.DataFrame:
    """Each finished point's tested-as-trained rows (``agent.analyse.as_trained``)."""
    return _gather_points(jobs, results, _as_trained)


def gather_both_ways(jobs: list, results: list[dict[str, Any]]) -> pd.DataFrame:
    """Each finished point's deterministic and sampled summary (``test/both_ways``)."""
    return _gather_points(jobs, results, _both_ways)


def _cell(row: pd.Series, quantity: str, evaluation: str, fmt: str) -> str:
    value = row.get((quantity, evaluation), float("nan"))
    return format(value, fmt) if value == value else "–"


def _both_ways_section(folder: SweepFolder, jobs: list, results: list[dict[str, Any]]) -> list[str]:
    """Every point's agents acting deterministically and sampled, side by side."""
    table = gather_both_ways(jobs, results)
    if table.empty:
        return []
    write_table(table, folder.both_ways)
    wide = table.pivot_table(index=["point", "experiment", "case"], columns="evaluation",
                             values=["success", "collision", "mean_speed"]).reset_index()
    lines = ["## Deterministic and sampled, per point", "",
             "| point | experiment | case | success det. | success sampled | collisions det. "
             "| collisions sampled | speed det. | speed sampled |",
             "|---|---|---|---|---|---|---|---|---|"]
    for _, r in wide.iterrows():
        cell = partial(_cell, r)
        lines.append(f"| {r[('point', '')]} | {r[('experiment', '')]} | {r[('case', '')]} | "
                     f"{cell('success', 'deterministic', '.0%')} | "
                     f"{cell('success', 'sampled', '.0%')} | "
                     f"{cell('collision', 'deterministic', '.0%')} | "
                     f"{cell('collision', 'sampled', '.0%')} | "
                     f"{cell('mean_speed', 'deterministic', '.2f')} | "
                     f"{cell('mean_speed', 'sampled', '.2f')} |")
    return [*lines, ""]


def _drivers_line(table: pd.DataFrame) -> list[str]:
    """What the scripted drivers among the table's rows read and do (a line and a blank),
    or nothing if it has none."""
    drivers = [name for name in NAMES if name in set(table["experiment"])]
    return [f"Scripted drivers beside the agents: {described(drivers)}.", ""] if drivers else []


def _attempts(result: dict[str, Any]) -> str:
    """The report's attempts cell: this run's tries at the point, or that it had
    finished in an earlier run (skipped now)."""
    if "attempts" in result:
        return str(result["attempts"])
    return "earlier run" if result.get("skipped") and result["status"] == "done" else "–"


def write_sweep_report(folder: SweepFolder, jobs: list, results: list[dict[str, Any]],
                       criterion: CriterionConfig | None = None) -> Path:
    """``report.md`` comparing the points, with figures (and the calibration criterion
    when the sweep has one)."""
    table = gather(folder, jobs, results)
    lines = ["# Sweep report", "", "| point | values | status | attempts | error |",
             "|---|---|---|---|---|"]
    for (_, _, name, point), r in zip(jobs, results, strict=True):
        values = ", ".join(f"{k}={value_text(v)}" for k, v in point.items())
        lines.append(f"| {name} | {values} | {r['status']} | {_attempts(r)} | "
                     f"{r.get('error') or ''} |")
    lines += _yardsticks_section(jobs, results)
    # a sweep of scripted-only studies has no agents: the section above is its report
    if not table.empty and not set(table["experiment"]) <= set(NAMES):
        experiments = _seed_sweep_experiments(table, jobs, results)
        lines += ["", *_information_over_seeds(folder, table, jobs, results, experiments)][:-1]
        rates = (table.assign(success=table["outcome"] == "success")
                 .pivot_table(index=["point", "experiment"], columns="case", values="success",
                              aggfunc="mean"))
        write_table(rates.reset_index(), folder.success_rates)
        lines += ["", "## Success rate by point, experiment and case", "",
                  rates.to_markdown(floatfmt=".0%") if _has_tabulate() else
                  "```\n" + rates.to_string(float_format=lambda v: f"{v:.0%}") + "\n```",
                  "", *_drivers_line(table),
                  "![success rates](figures/success_by_point.png)", "",
                  "![brake frequency](figures/brake_by_point.png)", ""]
        figures.by_point(table, "outcome", folder.figures / "success_by_point.png")
        figures.by_point(table, "brake_frequency", folder.figures / "brake_by_point.png")
        if criterion is not None:
            lines += _criterion_section(folder, table, criterion)
            lines += _criterion2_section(folder, table, criterion, jobs, results)
        lines += _both_ways_section(folder, jobs, results)
        lines += ["", *_criterion3_by_seed(jobs, results)]
        lines += ["", *_worth_by_seed(jobs, results)]
        lines += _seed_section(folder, table, experiments)
        lines += _value_section(folder, table, jobs)
    path = folder.report
    write_text(path, "\n".join(lines) + "\n")
    return path


def _yardsticks_section(jobs: list, results: list[dict[str, Any]]) -> list[str]:
    """Each finished point's task figures from its scripted drivers' test episodes
    (points without them are left out)."""
    rows = []
    for output, name, point in _finished_points(jobs, results):
        try:
            task = worth.task_figures(read_table(StudyFolder(output).episodes),
                                      _step_length(output))
        except ValueError:
            continue
        values = ", ".join(f"{k}={value_text(v)}" for k, v in point.items())
        rows.append((f"{name} ({values})", task))
    if not rows:
        return []
    return ["", "## The scripted yardsticks by point", "",
            "What seeing and being told are worth to the scripted drivers at each point, "
            "against the criteria of a task in which they are worth something "
            "(docs/calibration.md).", "", *worth.task_table(rows)]


def _worth_by_seed(jobs: list, results: list[dict[str, Any]]) -> list[str]:
    """Every finished point's agents beside its scripted bounds (:mod:`agent.analyse.worth`)."""
    runs = []
    for output, name, _ in _finished_points(jobs, results):
        _, experiments = load_resolved(output)
        runs.append((name, read_table(StudyFolder(output).episodes),
                     {e.name: e.condition for e in experiments}, _step_length(output)))
    return worth.seeds_section(worth.seed_rows(runs))


def _criterion3_by_seed(jobs: list, results: list[dict[str, Any]]) -> list[str]:
    """Every finished point's criterion 3 per experiment (:mod:`agent.analyse.learning`)."""
    runs = []
    for output, name, point in _finished_points(jobs, results):
        _, experiments = load_resolved(output)
        runs.append((name, point, learning.study_criterion3(
            output, experiments, read_table(StudyFolder(output).episodes),
            _step_length(output))))
    return learning.sweep_section(learning.sweep_table(runs))


def _step_length(output: Path) -> float:

    return step_length(load_resolved(output)[1])


def _criterion2_section(folder: SweepFolder, table: pd.DataFrame, c: CriterionConfig, jobs: list,
                        results: list[dict[str, Any]]) -> list[str]:
    """Criterion 2 per seed: the criterion's conditions and tested as trained."""
    seeds = calibration.per_seed(table, c)
    if seeds.empty:
        return []
    trained = gather_as_trained(jobs, results)
    points = calibration.criterion2(seeds, trained, c)
    write_table(points, folder.criterion2_per_seed)
    if not trained.empty:
        write_table(trained, folder.as_trained)
    return ["## Criterion 2: every seed", "", *calibration.criterion2_lines(points, trained, c),
            ""]


def _criterion_section(folder: SweepFolder, table: pd.DataFrame, c: CriterionConfig) -> list[str]:
    """The calibration criterion per setting, its table and figure."""
    result = calibration.evaluate(table, c)
    if result.empty:
        return ["## Calibration criterion", "", f"No test episodes of {c.experiment} on "
                f"case {c.case} beside {c.reference}: the criterion cannot be computed.", ""]
    keys = calibration.setting_columns(table)
    seeds = calibration.per_seed(table, c)
    write_table(result, folder.criterion)
    write_table(seeds, folder.criterion_per_seed)
    figures.criterion(seeds, result, keys, {"success": c.min_success, "reach": c.min_reach,
                                            "speed_ratio": c.min_speed_ratio},
                      folder.figures / "criterion.png")
    return ["## Calibration criterion", "", *calibration.summary_lines(result, c, keys), "",
            "![criterion per setting, seeds as points](figures/criterion.png)", ""]


def _seed_section(folder: SweepFolder, table: pd.DataFrame, experiments) -> list[str]:
    """Statistics over seeds, when the sweep varies the seed and nothing else
    (``experiments``: ``_seed_sweep_experiments``)."""
    if experiments is None:
        return []
    condition_of = {e.name: e.condition for e in experiments}
    claims = evaluate_seeds(table, condition_of)
    figures.seed_points(table, folder.figures / "seed_points.png")
    return [*_perception_over_seeds(folder, table), "## The paper's findings over seeds", "",
            "Each seed is one full study; per-seed values are means over its paired test "
            "episodes. CIs are BCa bootstrap 95 % over seeds (scipy; the percentile "
            "interval where BCa is undefined); p from a one-sample t test across seeds "
            "(differences against 0, rates against the threshold). A hypothesis is "
            "supported when every claim is, not supported when one is not.", "",
            "| hypothesis | verdict over seeds |", "|---|---|",
            *(f"| {h} | **{v}** |" for h, v in hypothesis_verdicts(claims).items()), "",
            verdict_table(claims), "",
            "![per-seed values: points, mean and bootstrap 95 % band](figures/seed_points.png)",
            ""]


def _seed_sweep_experiments(table: pd.DataFrame, jobs: list, results: list[dict[str, Any]]):
    """The experiments of a sweep that varies the seed and nothing else, over two seeds
    or more (one finished point's resolved configs); None for any other sweep."""
    varied = {k for *_, point in jobs for k in point}
    if varied != {"seed"} or table["value:seed"].nunique() < 2:
        return None
    output, _, _ = next(_finished_points(jobs, results))
    return load_resolved(output)[1]


def _information_over_seeds(folder: SweepFolder, table: pd.DataFrame, jobs: list,
                            results: list[dict[str, Any]], experiments) -> list[str]:
    """How redundant the information was and E3 − E2 on MPC (with the controls) per seed
    and over seeds, when the sweep varies the seed only (``experiments``:
    ``_seed_sweep_experiments``) and its study has E2 and E3."""
    if experiments is None:
        return []
    informed = next((e.name for e in experiments if e.condition == 3), None)
    uninformed = next((e.name for e in experiments if e.condition == 2), None)
    if informed is None or uninformed is None or "mpc" not in set(table["case"]):
        return []
    per_seed = information.over_seeds(table, informed, uninformed,
                                      step_length(experiments))
    write_table(per_seed, folder.information_per_seed)
    controls = _gather_points(jobs, results, _stored(lambda f: f.information_controls))
    if not controls.empty:
        controls = information.controls_over_seeds(controls, informed)
        write_table(controls, folder.information_controls_per_seed)
    redundancy = _gather_points(jobs, results, _stored(lambda f: f.redundancy_table))
    if not redundancy.empty:
        redundancy = information.redundancy_over_seeds(redundancy)
        write_table(redundancy, folder.redundancy_per_seed)
    lines = information.seeds_section(per_seed, informed, uninformed, controls, redundancy)
    figures.information_over_seeds(per_seed, controls, informed, uninformed,
                                   folder.figures / "information_over_seeds.png")
    return [*lines, "![the value of information and the controls over seeds: per-seed "
            "differences, mean and BCa 95 % band](figures/information_over_seeds.png)", ""]


def _perception_over_seeds(folder: SweepFolder, table: pd.DataFrame) -> list[str]:
    """The blind control over seeds: per agent and driver, success on e and on blind
    per seed, and the value of perception (their difference) with its CI."""


    rows = [{"seed": seed, **row} for seed, sub in table.groupby("value:seed", sort=True)
            for row in perception_rows(sub)]
    if not rows:
        return []
    per_seed = pd.DataFrame(rows)
    write_table(per_seed, folder.perception_per_seed)
    lines = ["## The value of perception over seeds", "",
             "Success on correct perception (e) and with every vehicle but the ego removed "
             "from the mask (blind), per seed; the value of perception is their difference. "
             "CI: BCa bootstrap 95 % over seeds.", "",
             "| experiment | success e per seed | success blind per seed | value of perception "
             "(mean) | 95 % CI |", "|---|---|---|---|---|"]
    for name, sub in per_seed.groupby("experiment", sort=True):
        gain = sub["success_gain"].to_numpy(dtype=float)
        low, high = bootstrap_ci(gain, np.random.default_rng(0))
        lines.append(f"| {name} | {', '.join(f'{v:.0%}' for v in sub['success_e'])} | "
                     f"{', '.join(f'{v:.0%}' for v in sub['success_blind'])} | "
                     f"{gain.mean():+.0%} | [{low:+.0%}, {high:+.0%}] |")
    return [*lines, ""]


def _value_section(folder: SweepFolder, table: pd.DataFrame, jobs: list) -> list[str]:
    """Metrics against the swept value, when one numeric key (not the seed) is varied."""
    varied = sorted({k for *_, point in jobs for k in point})
    if len(varied) != 1 or varied[0] == "seed":
        return []
    key = varied[0]
    if pd.to_numeric(table[f"value:{key}"], errors="coerce").isna().any():
        return []
    figures.against_value(table, key, folder.figures / "against_value.png")
    return [f"## Success rate, brake frequency and distance to the front vehicle against "
            f"`{key}`", "",
            "![against the swept value](figures/against_value.png)", ""]


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return False
    return True
