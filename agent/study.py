"""The study: train the experiments, test their models by the protocol, write the report.

Each stage skips what is already done, so running the same study again on the same
output folder resumes it: training from the last checkpoint, testing from the last
saved chunk.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import multiprocessing as mp
import platform
import shlex
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import yaml

from agent.config import ExperimentConfig, StudyConfig, load_study
from agent.envs import START_METHOD
from agent.tables import folder_lock, write_json, write_text
from agent.testing import plan, run_test
from agent.training import Paths, train
from agent.turns import Turns, install, usable_cores
from sumo_scenario.errors import UserError

log = logging.getLogger("pudrive")
PACKAGES = ("pudrive", "eclipse-sumo", "libsumo", "sumolib", "gymnasium", "stable-baselines3",
            "torch", "numpy", "pandas", "pyarrow", "matplotlib", "pydantic", "pyyaml")


def versions() -> dict[str, str]:
    """Python and the versions of the libraries a result depends on."""
    found = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def save_run_info(root: Path, study: StudyConfig, experiments: list[ExperimentConfig],
                  argv: list[str]) -> None:
    """Resolved config, command line and library versions, beside the results."""
    resolved = {"study": study.model_dump(mode="json"),
                "experiments": {e.name: e.model_dump(mode="json") for e in experiments}}
    write_text(root / "config.yaml", yaml.safe_dump(resolved, sort_keys=False))
    write_text(root / "command.txt", shlex.join(argv) + "\n")
    write_json(root / "versions.json", versions())


def train_all(study: StudyConfig, experiments: list[ExperimentConfig], root: Path) -> dict:
    """Train the experiments not yet done, side by side in their own processes."""
    models = {e.name: Paths(root / e.name).model for e in experiments}
    todo = [(i, e) for i, e in enumerate(experiments) if not Paths(root / e.name).done]
    for e in experiments:
        if Paths(root / e.name).done:
            log.info("%s: already trained, skipping", e.name)
    if not todo:
        return models
    workers = min(study.workers or len(todo), len(todo))
    context = mp.get_context(START_METHOD)
    cores = study.cores or usable_cores()
    shared = Turns(cores, context) if workers > cores else None
    if shared is not None:
        log.info("%d trainings at once on %d cores: they take turns, rollout by rollout",
                 workers, cores)
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                initializer=install, initargs=(shared,)) as pool:
        futures = [pool.submit(train, exp, root / exp.name, i) for i, exp in todo]
        for future in cf.as_completed(futures):
            future.result()
    return models


def run_study(config_path: Path, sets: dict[str, Any], argv: list[str]) -> Path:
    """Run (or resume) the whole study; returns the report's path."""
    study, experiments = load_study(config_path, sets)
    root = study.output
    _make_folder(root, config_path)
    with folder_lock(root):
        return _run_locked(study, experiments, root, argv)


def _make_folder(root: Path, config_path: Path) -> None:
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create the output folder {root}: {exc.strerror}",
                        config_path, "output") from None


def _run_locked(study: StudyConfig, experiments: list[ExperimentConfig], root: Path,
                argv: list[str]) -> Path:
    from agent.report import write_report

    save_run_info(root, study, experiments, argv)
    timings = {}
    started = time.perf_counter()
    models = train_all(study, experiments, root)
    timings["train_s"] = round(time.perf_counter() - started, 1)
    started = time.perf_counter()
    episodes = run_test(plan(study.test, experiments, models), root / "test",
                        study.test_workers or usable_cores())
    timings["test_s"] = round(time.perf_counter() - started, 1)
    report = write_report(root)
    write_json(root / "timings.json", timings)
    print(summary(root, episodes, report))
    return report


def summary(root: Path, episodes, report: Path) -> str:
    """A few lines for the terminal: success rates per experiment and case."""
    table = (episodes.assign(success=episodes["outcome"] == "success")
             .pivot_table(index="experiment", columns="case", values="success", aggfunc="mean"))
    lines = [f"study finished: {root}", "success rate by experiment and case:",
             table.to_string(float_format=lambda v: f"{v:.0%}"), f"report: {report}"]
    return "\n".join(lines)
