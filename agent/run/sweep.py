"""Batch sweeps: a grid or list of points, each a full train-and-test study run.

Two executors, one code path: ``local`` (a process pool of points sharing the machine's
cores, see :func:`local_share`) and ``ray`` (each point a Ray task needing one CPU on any
node of a cluster, shipped as data and returned as a run folder, with Ray's scheduling
and retries: :mod:`agent.run.ray_executor`). Finished
points are skipped on a rerun; a failed point is retried and, if it fails again, reported
with its error while the others complete. Results are gathered into one table and one
comparison report.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import json
import logging
import multiprocessing as mp
import re
import traceback
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any, Literal

import pandas as pd
from pydantic import Field

from agent.analyse.calibration import CriterionConfig
from agent.config import deep_merge
from agent.lifetime import START_METHOD, WorkerInit
from agent.run.ray_executor import RayConfig
from agent.run_folder import StudyFolder, SweepFolder, claimed, resolved_study
from agent.tables import (
    read_json,
    read_table,
    with_suffix,
    write_json,
    write_table,
    write_text,
)
from agent.train.turns import usable_cores
from agent.yardsticks import NAMES
from sumo_scenario.config import StrictModel, read_yaml, validate
from sumo_scenario.errors import UserError, one_line

log = logging.getLogger("pudrive")


class SweepConfig(StrictModel):
    """``configs/sweep.yaml``: which study, over which values."""

    output: Path = Path("runs/sweep")
    #: The study config each point runs, relative to the sweep file.
    base: Path
    #: Dotted key → values; the points are their cartesian product.
    grid: dict[str, list[Any]] = Field(default_factory=dict)
    #: Further points, each a mapping of dotted keys to values.
    points: list[dict[str, Any]] = Field(default_factory=list)
    executor: Literal["local", "ray"] = "local"
    #: Ray cluster address (``ray`` executor); None starts a local Ray instance.
    address: str | None = None
    #: What the ``ray`` executor ships to the nodes besides the code.
    ray: RayConfig = Field(default_factory=RayConfig)
    #: Points run at once by the local executor (0: as many as the cores can train side
    #: by side, i.e. the usable cores // the study's experiments, at least 1). Each point's
    #: trainings and tests share the usable cores // this many.
    workers: int = Field(0, ge=0)
    #: How many times a failed point is tried again.
    retries: int = Field(1, ge=0)
    #: The calibration criterion, evaluated in the report (``agent.analyse.calibration``).
    criterion: CriterionConfig | None = None


def expand(config: SweepConfig) -> list[dict[str, Any]]:
    """The points: the grid's product, then the explicit points, as dotted mappings."""
    keys = list(config.grid)
    points = [dict(zip(keys, values, strict=True))
              for values in itertools.product(*(config.grid[k] for k in keys))] if keys else []
    points += [dict(p) for p in config.points]
    if not points:
        raise UserError("a sweep needs a grid or points", key="grid")
    return points


def check_points(points: list[dict[str, Any]], base: Path, path: Path) -> None:
    """Refuse, before anything runs, a point whose keys the study does not take (an
    unknown or impossible value) and two points with the same values."""
    from agent.config import load_study

    seen: dict[str, int] = {}
    for i, point in enumerate(points):
        text = json.dumps(point, sort_keys=True, default=str)
        try:
            study, experiments = load_study(base, nest(point))
        except UserError as exc:
            raise UserError(f"point {i} ({text}): {exc.key or ''}: {exc.message}", path,
                            "grid" if config_key_in_grid(point, exc.key) else "points"
                            ) from None
        resolved = json.dumps(resolved_study(study, experiments), sort_keys=True, default=str)
        if resolved in seen:
            raise UserError(f"points {seen[resolved]} and {i} are the same ({text}); each "
                            "point must differ", path, "grid")
        seen[resolved] = i


def config_key_in_grid(point: dict[str, Any], key: str | None) -> bool:
    """Whether the failing key is one of the point's swept keys."""
    return key is not None and any(key == k or key.startswith(f"{k}.") for k in point)


def failed_points(root: Path) -> list[str]:
    """The names of the sweep's points that failed (``points.json``)."""
    path = SweepFolder(root).points_file
    if not path.is_file():
        return []
    return [p["point"] for p in read_json(path) if p.get("status") == "failed"]


def point_name(index: int, point: dict[str, Any]) -> str:
    """``p003__seed-2__env.limits.t_max-900``: the index and the values, file-safe."""
    parts = [f"p{index:03d}"] + [f"{k}-{_text(v)}" for k, v in point.items()]
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", "__".join(parts))[:180]


def _text(value: Any) -> str:
    if isinstance(value, list | tuple):
        return "+".join(Path(str(v)).stem for v in value)
    return str(value)


def nest(point: dict[str, Any]) -> dict[str, Any]:
    """Dotted keys → the nested overrides ``--set`` would give."""
    out: dict[str, Any] = {}
    for key, value in point.items():
        node = out
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return out


def run_point(base: str, sets: dict[str, Any], name: str) -> dict[str, Any]:
    """Run one point's study (skipped when its report exists); never raises."""
    from agent.run.study import run_study

    output = Path(sets["output"])
    if StudyFolder(output).finished:
        return {"point": name, "status": "done", "error": None, "skipped": True}
    try:
        run_study(Path(base), sets, ["pudrive", "sweep-point", name])
        return {"point": name, "status": "done", "error": None, "skipped": False}
    except Exception as exc:
        log.error("point %s failed: %s", name, exc)
        return {"point": name, "status": "failed", "error": one_line(exc),
                "traceback": traceback.format_exc(), "skipped": False}


def _finished(sets: dict[str, Any], name: str) -> dict[str, Any]:
    """A point's status without running it."""
    output = Path(sets["output"])
    done = StudyFolder(output).finished
    return {"point": name, "status": "done" if done else "not run", "error": None,
            "skipped": True}


def run_sweep(path: Path, sets: dict[str, Any], executor: str | None = None,
              address: str | None = None, report_only: bool = False) -> Path:
    """Run (or resume) a sweep; returns the comparison report's path. ``report_only``
    runs nothing: the report of the points finished so far."""
    data = deep_merge(read_yaml(path), sets)
    if executor:
        data["executor"] = executor
    if address:
        data["address"] = address
    config = validate(SweepConfig, data, path)
    base = config.base if config.base.is_absolute() else path.parent / config.base
    if not base.is_file():
        raise UserError("the base study config does not exist", path, "base")
    try:
        points = expand(config)
    except UserError as exc:
        raise UserError(exc.message, path, exc.key) from None
    check_points(points, base, path)  # before the output folder is claimed
    with claimed(config.output, "sweep", path):
        return _sweep_locked(config, points, base, SweepFolder(config.output), report_only)


def _sweep_locked(config: SweepConfig, points: list[dict[str, Any]], base: Path,
                  folder: SweepFolder, report_only: bool) -> Path:
    if config.executor == "ray":  # each point a one-CPU task
        at_once, resources = 0, {"workers": 1, "test_workers": 1}
    else:
        at_once, share = local_share(config.workers, usable_cores(),
                                     max(_trainings(base, point) for point in points))
        resources = {"cores": share, "test_workers": share}
    jobs = []
    for i, point in enumerate(points):
        name = point_name(i, point)
        overrides = deep_merge(nest(point), {"output": str(folder.point(name)), **resources})
        jobs.append((str(base), overrides, name, point))
    if report_only:
        results = [_finished(sets, name) for _, sets, name, _ in jobs]
    elif config.executor == "ray":
        results = _run_ray(jobs, config, folder.root)
    else:
        results = _run_local(jobs, config, at_once)
    write_json(folder.points_file, [{**r, "values": p}
                                    for r, (*_, p) in zip(results, jobs, strict=True)])
    return write_sweep_report(folder, jobs, results, config.criterion)


def local_share(workers: int, cores: int, trainings: int) -> tuple[int, int]:
    """Points at once and each point's cores, for ``cores`` usable cores and points of up
    to ``trainings`` experiments. ``workers`` > 0 fixes the points at once; 0 runs as
    many as keep every core training (one at a time when a point alone trains on all of
    them, so that no core idles while the last point trains its experiments one by one)."""
    at_once = workers or max(1, cores // max(1, trainings))
    return at_once, max(1, cores // at_once)


def _trainings(base: Path, point: dict[str, Any]) -> int:
    """How many experiments the point's study trains (1 if its config cannot be read:
    the point then fails on its own, with its error in the report)."""
    try:
        return len(deep_merge(read_yaml(base), nest(point)).get("experiments") or ()) or 1
    except (UserError, OSError, TypeError):
        return 1


def _run_local(jobs: list, config: SweepConfig, workers: int) -> list[dict[str, Any]]:
    context = mp.get_context(START_METHOD)
    results: dict[str, dict[str, Any]] = {}
    pending = list(jobs)
    for attempt in range(config.retries + 1):
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                    initializer=WorkerInit()) as pool:
            futures = {pool.submit(run_point, b, s, n): n for b, s, n, _ in pending}
            for future in cf.as_completed(futures):
                result = future.result()
                results[result["point"]] = (result if result["skipped"]
                                            else {**result, "attempts": attempt + 1})
        pending = [j for j in jobs if results[j[2]]["status"] == "failed"]
        if not pending or attempt == config.retries:
            break
        log.warning("retrying %d failed point(s)", len(pending))
    return [results[n] for _, _, n, _ in jobs]


def _run_ray(jobs: list, config: SweepConfig, root: Path) -> list[dict[str, Any]]:
    """The points not finished yet as Ray tasks (``agent.run.ray_executor``)."""
    from agent.run.ray_executor import run_on_ray

    results = {name: _finished(sets, name) for _, sets, name, _ in jobs}
    todo = [job for job in jobs if results[job[2]]["status"] != "done"]
    if todo:
        results.update(run_on_ray(todo, config.address, config.retries, config.ray, root))
    return [results[name] for _, _, name, _ in jobs]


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
        frame.insert(1, f"value:{key}", _text(value))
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
    from agent.analyse.as_trained import as_trained_rows
    from agent.run_folder import load_resolved

    _, experiments = load_resolved(output)
    rows = as_trained_rows(output, experiments, read_table(StudyFolder(output).episodes))
    return pd.DataFrame(rows) if rows else None


def _both_ways(output: Path) -> pd.DataFrame | None:
    from agent.analyse.as_trained import both_ways_summary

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
    from agent.analyse import figures

    table = gather(folder, jobs, results)
    lines = ["# Sweep report", "", "| point | values | status | attempts | error |",
             "|---|---|---|---|---|"]
    for (_, _, name, point), r in zip(jobs, results, strict=True):
        values = ", ".join(f"{k}={_text(v)}" for k, v in point.items())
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
                  "", "![success rates](figures/success_by_point.png)", "",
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
    from agent.analyse import worth

    rows = []
    for output, name, point in _finished_points(jobs, results):
        try:
            figures = worth.task_figures(read_table(StudyFolder(output).episodes),
                                         _step_length(output))
        except ValueError:
            continue
        values = ", ".join(f"{k}={_text(v)}" for k, v in point.items())
        rows.append((f"{name} ({values})", figures))
    if not rows:
        return []
    return ["", "## The scripted yardsticks by point", "",
            "What seeing and being told are worth to the scripted drivers at each point, "
            "against the criteria of a task in which they are worth something "
            "(docs/calibration.md).", "", *worth.task_table(rows)]


def _worth_by_seed(jobs: list, results: list[dict[str, Any]]) -> list[str]:
    """Every finished point's agents beside its scripted bounds (:mod:`agent.analyse.worth`)."""
    from agent.analyse import worth
    from agent.run_folder import load_resolved

    runs = []
    for output, name, _ in _finished_points(jobs, results):
        _, experiments = load_resolved(output)
        runs.append((name, read_table(StudyFolder(output).episodes),
                     {e.name: e.condition for e in experiments}, _step_length(output)))
    return worth.seeds_section(worth.seed_rows(runs))


def _criterion3_by_seed(jobs: list, results: list[dict[str, Any]]) -> list[str]:
    """Every finished point's criterion 3 per experiment (:mod:`agent.analyse.learning`)."""
    from agent.analyse import learning
    from agent.run_folder import load_resolved

    runs = []
    for output, name, point in _finished_points(jobs, results):
        _, experiments = load_resolved(output)
        runs.append((name, point, learning.study_criterion3(
            output, experiments, read_table(StudyFolder(output).episodes),
            _step_length(output))))
    return learning.sweep_section(learning.sweep_table(runs))


def _step_length(output: Path) -> float:
    from agent.analyse.information import step_length
    from agent.run_folder import load_resolved

    return step_length(load_resolved(output)[1])


def _criterion2_section(folder: SweepFolder, table: pd.DataFrame, c: CriterionConfig, jobs: list,
                        results: list[dict[str, Any]]) -> list[str]:
    """Criterion 2 per seed: the criterion's conditions and tested as trained."""
    from agent.analyse import calibration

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
    from agent.analyse import calibration, figures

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
    from agent.analyse import figures
    from agent.analyse.seed_stats import evaluate_seeds, hypothesis_verdicts, verdict_table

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
    from agent.run_folder import load_resolved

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
    from agent.analyse import figures, information

    if experiments is None:
        return []
    informed = next((e.name for e in experiments if e.condition == 3), None)
    uninformed = next((e.name for e in experiments if e.condition == 2), None)
    if informed is None or uninformed is None or "mpc" not in set(table["case"]):
        return []
    per_seed = information.over_seeds(table, informed, uninformed,
                                      information.step_length(experiments))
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
    import numpy as np

    from agent.analyse.report import perception_rows
    from agent.analyse.seed_stats import bootstrap_ci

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
    from agent.analyse import figures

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
