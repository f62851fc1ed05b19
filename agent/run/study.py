"""The study: train the experiments, test their models by the protocol, write the report.

Each stage skips what is already done, so running the same study again on the same
output folder resumes it: training from the last checkpoint, testing from the last
saved chunk.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import logging
import platform
import shlex
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from agent.config import ExperimentConfig, StudyConfig, load_study
from agent.lifetime import WorkerInit, worker_context
from agent.provenance import commit, processor
from agent.run_folder import (
    REDUNDANCY_TIME,
    TEST_TIME,
    TRAIN_TIME,
    StudyFolder,
    check_same_config,
    check_same_study,
    claimed,
    resolved_study,
    save_config,
)
from agent.tables import read_json, write_json, write_text
from agent.train.turns import Turns, install, usable_cores

log = logging.getLogger("pudrive")
PACKAGES = ("pudrive", "eclipse-sumo", "libsumo", "sumolib", "gymnasium", "stable-baselines3",
            "torch", "numpy", "pandas", "pyarrow", "matplotlib", "pydantic", "pyyaml")


def versions() -> dict[str, str]:
    """Python, the versions of the libraries a result depends on, the processor and the
    code's commit (:mod:`agent.provenance`)."""
    found = {"python": platform.python_version(), "processor": processor(),
             "commit": commit()}
    for name in PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def save_run_info(root: Path, study: StudyConfig, experiments: list[ExperimentConfig],
                  argv: list[str]) -> None:
    """Resolved config, command line and library versions, beside the results."""
    folder = StudyFolder(root)
    save_config(root, resolved_study(study, experiments))
    write_text(folder.command, shlex.join(argv) + "\n")
    record_versions(folder.versions, versions())


def record_versions(path: Path, current: dict[str, str]) -> None:
    """Write ``current`` to ``path``; when it resumes a folder whose recorded versions
    differ (another commit, processor or library), warn and keep each earlier distinct
    record under ``earlier``, oldest first: what was trained before and after may differ
    in its last bits (:mod:`agent.provenance`)."""
    earlier: list[dict[str, str]] = []
    if path.exists():
        recorded = read_json(path)
        earlier = recorded.pop("earlier", [])
        if recorded != current:
            changed = sorted(key for key in recorded.keys() | current.keys()
                             if recorded.get(key) != current.get(key))
            log.warning("%s: resuming work begun with other versions (%s); results made "
                        "before and after may differ in their last bits, and %s keeps both",
                        path.parent, ", ".join(f"{k} {recorded.get(k)} -> {current.get(k)}"
                                               for k in changed), path.name)
            earlier.append(recorded)
    write_json(path, {**current, "earlier": earlier} if earlier else current)


def train_all(study: StudyConfig, experiments: list[ExperimentConfig], root: Path) -> dict:
    """Train the experiments not yet done, side by side in their own processes."""
    from agent.train.training import train

    folder = StudyFolder(root)
    models = {e.name: folder.experiment(e.name).model for e in experiments}
    todo = [(i, e) for i, e in enumerate(experiments) if not folder.experiment(e.name).done]
    for e in experiments:
        if folder.experiment(e.name).done:
            log.info("%s: already trained, skipping", e.name)
    if not todo:
        return models
    workers = min(study.workers or len(todo), len(todo))
    context = worker_context(models=True)
    cores = study.cores or usable_cores()
    shared = Turns(cores, context) if workers > cores else None
    if shared is not None:
        log.info("%d trainings at once on %d cores: they take turns, rollout by rollout",
                 workers, cores)
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                initializer=WorkerInit(install, shared)) as pool:
        futures = [pool.submit(train, exp, root / exp.name, i) for i, exp in todo]
        for future in cf.as_completed(futures):
            future.result()
    return models


def run_study(config_path: Path, sets: dict[str, Any], argv: list[str]) -> Path:
    """Run (or resume) the whole study; returns the report's path."""
    study, experiments = load_study(config_path, sets)
    check_scenarios(experiments)
    return run_resolved(study, experiments, argv, config_path)


def check_scenarios(experiments: list[ExperimentConfig]) -> None:
    """Start one episode of each experiment's training env before the output folder is
    claimed: SUMO files the env refuses (missing, malformed, vehicles that would not
    drive) are refused before anything is written."""
    from sumo_scenario.checks import start_episode

    seen = set()
    for exp in experiments:
        config = exp.env_config()
        key = json.dumps(config.model_dump(mode="json"), sort_keys=True)
        if key not in seen:
            seen.add(key)
            start_episode(config)


def run_resolved(study: StudyConfig, experiments: list[ExperimentConfig], argv: list[str],
                 source: str | Path | None = None) -> Path:
    """Run (or resume) a study from its resolved configs into ``study.output`` (what a
    Ray task does with a point shipped as data); returns the report's path."""
    root = study.output
    with claimed(root, "study", source):
        change = check_resumable(root, study, experiments)
        if change is not None:
            log.info("%s: tested before under another protocol or study config (%s): "
                     "testing the same trainings again, reusing the saved test chunks that "
                     "are unchanged",
                     root, change)
            StudyFolder(root).forget_tests()
        return _run_locked(study, experiments, root, argv)


def check_resumable(root: Path, study: StudyConfig, experiments: list[ExperimentConfig]
                    ) -> str | None:
    """Refuse a folder holding a study, or any of its experiments, with another config:
    checked before any stage skips or writes anything. Returns how the test protocol
    differs from the one the folder was tested under (None if it does not)."""
    change = check_same_study(root, resolved_study(study, experiments))
    for exp in experiments:
        check_same_config(StudyFolder(root).experiment(exp.name).config,
                          exp.model_dump(mode="json"))
    return change


def _run_locked(study: StudyConfig, experiments: list[ExperimentConfig], root: Path,
                argv: list[str]) -> Path:
    from agent.analyse.report import write_report
    from agent.evaluate import redundancy
    from agent.evaluate.testing import run_test_stage

    folder = StudyFolder(root)
    save_run_info(root, study, experiments, argv)
    if study.scripted_only:
        return _run_scripted(study, experiments, root)
    started = time.perf_counter()
    models = train_all(study, experiments, root)
    add_time(folder, TRAIN_TIME, started)
    started = time.perf_counter()
    episodes = run_test_stage(study.test, experiments, models, folder,
                              study.test_workers or usable_cores(), study.driver_parts)
    add_time(folder, TEST_TIME, started)
    if study.redundancy.episodes:
        started = time.perf_counter()
        redundancy.run(study.redundancy, experiments, models, folder,
                       study.test_workers or usable_cores())
        add_time(folder, REDUNDANCY_TIME, started)
    report = write_report(root)
    print(summary(root, episodes, report))
    return report


def add_time(folder: StudyFolder, stage: str, started: float) -> None:
    """Add the wall time since ``started`` [s, ``time.perf_counter``] to ``stage``'s in
    the folder's timings: each stage's figure is summed over the invocations that ran it,
    so a resumed study counts its earlier runs' work too (trainings copied in from
    another folder count there, not here)."""
    timings = read_json(folder.timings) if folder.timings.is_file() else {}
    timings[stage] = round(timings.get(stage, 0.0) + time.perf_counter() - started, 1)
    write_json(folder.timings, timings)


def _run_scripted(study: StudyConfig, experiments: list[ExperimentConfig], root: Path
                  ) -> Path:
    """A scripted-only study: the blind search, the drivers' test, their report."""
    from agent.analyse.yardstick_report import write_scripted_report
    from agent.evaluate.testing import run_test_stage

    folder = StudyFolder(root)
    started = time.perf_counter()
    episodes = run_test_stage(study.test, experiments, None, folder,
                              study.test_workers or usable_cores(), study.driver_parts)
    add_time(folder, TEST_TIME, started)
    report = write_scripted_report(root)
    print(summary(root, episodes, report))
    return report


def summary(root: Path, episodes, report: Path) -> str:
    """A few lines for the terminal: success rates per experiment and case."""
    table = (episodes.assign(success=episodes["outcome"] == "success")
             .pivot_table(index="experiment", columns="case", values="success", aggfunc="mean"))
    lines = [f"study finished: {root}", "success rate by experiment and case:",
             table.to_string(float_format=lambda v: f"{v:.0%}"), f"report: {report}"]
    return "\n".join(lines)
