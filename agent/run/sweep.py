"""Batch sweeps: a grid or list of points, each a full train-and-test study run.

Two executors, one code path: ``local`` (a process pool of points sharing the machine's
cores, see :func:`local_share`) and ``ray`` (each point a Ray task needing one CPU on any
node of a cluster, shipped as data and returned as a run folder, with Ray's scheduling
and retries: :mod:`agent.run.ray_executor`). Finished points are skipped on a rerun
(one whose trainings' saved config is not what the sweep now resolves for it, its base
changed since, is reported failed and left as it is; one whose test protocol alone
changed is tested again, its trainings reused); a failed point is retried and, if
it fails again, reported with its error while the others complete. Results are gathered
into one table and one comparison report.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import json
import logging
import re
import traceback
from pathlib import Path
from typing import Any, Literal

from pydantic import Field

from agent.analyse.calibration import CriterionConfig
from agent.config import EXPERIMENT_KEYS, deep_merge
from agent.lifetime import WorkerInit, worker_context
from agent.run.ray_executor import RayConfig
from agent.run_folder import StudyFolder, SweepFolder, claimed, resolved_study, value_text
from agent.tables import (
    read_json,
    write_json,
)
from agent.train.turns import usable_cores
from sumo_scenario.config import StrictModel, read_yaml, validate
from sumo_scenario.errors import UserError, one_line

log = logging.getLogger("pudrive")
#: The status of a finished point whose test protocol changed since it was tested.
RETEST = "to test again"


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
    parts = [f"p{index:03d}"] + [f"{k}-{value_text(v)}" for k, v in point.items()]
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", "__".join(parts))[:180]


def point_reasons(point: dict[str, Any], name: str, sweep: Path) -> dict[str, str]:
    """The reason the deviations table gives for each experiment key the point sets: the
    point itself (a reason in the base study was written for the base's value)."""
    keys = EXPERIMENT_KEYS - {"seed", "reasons"}
    return {key: f"The value of point {name} of the sweep {sweep} (its comments say why)."
            for key in point if key.split(".")[0] in keys}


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
    """Run one point's study (skipped when finished under the same config; tested again
    when only its test protocol changed); never raises."""
    from agent.run.study import run_study

    output = Path(sets["output"])
    if StudyFolder(output).finished:
        status = _finished(sets, name, base)
        if status["status"] != RETEST:
            return status
    try:
        run_study(Path(base), sets, ["pudrive", "sweep-point", name])
        return {"point": name, "status": "done", "error": None, "skipped": False}
    except Exception as exc:
        log.error("point %s failed: %s", name, exc)
        return {"point": name, "status": "failed", "error": one_line(exc),
                "traceback": traceback.format_exc(), "skipped": False}


def _finished(sets: dict[str, Any], name: str, base: str | Path) -> dict[str, Any]:
    """A point's status without running it: done; not run; to be tested again
    (:data:`RETEST`) when its folder was tested under another test protocol than the
    base now gives; failed when its trainings had another config (the base changed
    since it ran)."""
    if not StudyFolder(Path(sets["output"])).finished:
        return {"point": name, "status": "not run", "error": None, "skipped": True}
    from agent.config import load_study
    from agent.run_folder import check_same_study

    try:
        change = check_same_study(Path(sets["output"]),
                                  resolved_study(*load_study(Path(base), sets)))
    except UserError as exc:
        return {"point": name, "status": "failed", "skipped": True,
                "error": f"finished with another config: {one_line(exc)}"}
    if change is not None:
        return {"point": name, "status": RETEST, "skipped": True,
                "error": f"tested under another protocol or study config ({change}); a run "
                         "tests it again"}
    return {"point": name, "status": "done", "error": None, "skipped": True}


def run_sweep(path: Path, sets: dict[str, Any], executor: str | None = None,
              address: str | None = None, report_only: bool = False,
              only: list[str] | None = None) -> Path:
    """Run (or resume) a sweep; returns the comparison report's path. ``report_only``
    runs nothing: the report of the points finished so far. ``only`` runs just those
    points (names or their ``pNNN`` index), the others reported as they stand."""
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
    chosen = chosen_points([point_name(i, p) for i, p in enumerate(points)], only, path)
    # --report-only runs nothing and writes only the comparison report's files: beside a
    # running sweep too (which rewrites them when it ends)
    with claimed(config.output, "sweep", path, lock=not report_only):
        return _sweep_locked(config, points, base, SweepFolder(config.output),
                             set() if report_only else chosen, path)


def chosen_points(names: list[str], only: list[str] | None, path: Path) -> set[str]:
    """The point names ``only`` picks, each given whole or by its ``pNNN`` index (all of
    them when None); a name that picks none is a user error naming the sweep file."""
    if only is None:
        return set(names)
    picked: set[str] = set()
    for want in only:
        match = {n for n in names if want in (n, n.split("__")[0])}
        if not match:
            raise UserError(f"--points: the sweep has no point {want!r} (its points: "
                            f"p000-p{len(names) - 1:03d})", path)
        picked |= match
    return picked


def _sweep_locked(config: SweepConfig, points: list[dict[str, Any]], base: Path,
                  folder: SweepFolder, chosen: set[str], path: Path) -> Path:
    """Run the ``chosen`` points (none: a report only) and report every point."""
    if config.executor == "ray":  # each point a one-CPU task
        at_once, resources = 0, {"workers": 1, "test_workers": 1}
    else:
        at_once, share = local_share(config.workers, usable_cores(),
                                     max(_trainings(base, point) for point in points))
        resources = {"cores": share, "test_workers": share,
                     "driver_parts": str(folder.driver_parts)}
    jobs = []
    for i, point in enumerate(points):
        name = point_name(i, point)
        overrides = deep_merge(nest(point), {"output": str(folder.point(name)), **resources,
                                             "reasons": point_reasons(point, name, path)})
        jobs.append((str(base), overrides, name, point))
    todo = [job for job in jobs if job[2] in chosen]
    if not todo:
        ran = []
    elif config.executor == "ray":
        ran = _run_ray(todo, config, folder.root)
    else:
        ran = _run_local(todo, config, at_once)
    by_name = {r["point"]: r for r in ran}
    results = [by_name.get(name) or _finished(sets, name, base)
               for base, sets, name, _ in jobs]
    write_json(folder.points_file, [{**r, "values": p}
                                    for r, (*_, p) in zip(results, jobs, strict=True)])
    from agent.analyse.sweep_report import write_sweep_report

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
    context = worker_context()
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

    results = {name: _finished(sets, name, base) for base, sets, name, _ in jobs}
    todo = [job for job in jobs if results[job[2]]["status"] != "done"]
    if todo:
        results.update(run_on_ray(todo, config.address, config.retries, config.ray, root))
    return [results[name] for _, _, name, _ in jobs]
