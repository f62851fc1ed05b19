"""``pudrive export``: copy what a reader needs to check a run's numbers into a folder
that can be committed (``results/``): the report, its figures, the configs, the test
table, the gallery's snapshots and the training bookkeeping; not models, checkpoints or
per-step traces.

A sweep's export keeps the sweep's layout, so a sweep pointed at it (``--set
output=...``) skips the points whose results it holds and completes the rest.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from agent.run_folder import StudyFolder
from sumo_scenario.errors import UserError

#: Files of a study run folder worth keeping, relative to it.
STUDY_FILES = ("report.md", "config.yaml", "command.txt", "versions.json", "timings.json",
               "test/episodes.parquet", "test/episodes.csv", "test/both_ways.parquet",
               "test/both_ways.csv", "redundancy/redundancy.parquet",
               "test/information_controls.parquet", "test/information_controls.csv",
               "redundancy/redundancy.csv")
#: Files of each experiment's folder.
EXPERIMENT_FILES = ("config.yaml", "selection.json", "validation.csv", "validation.parquet",
                    "train_episodes.csv", "train_episodes.parquet")
#: Files of a sweep's folder.
SWEEP_FILES = ("report.md", "points.json", "episodes.parquet", "episodes.csv",
               "success_rates.csv", "criterion.csv", "criterion_per_seed.csv",
               "perception_per_seed.csv", "criterion2_per_seed.csv", "as_trained.csv",
               "information_per_seed.csv",
               "both_ways.csv")


def export_run(source: Path, dest: Path) -> list[Path]:
    """Copy a study or sweep run folder's results to ``dest`` (a new or empty folder, or
    an earlier export); returns the files written."""
    from agent.run_folder import claim

    sweep = (source / "points.json").is_file()
    if not sweep and not ((source / "report.md").is_file()
                          and (source / "config.yaml").is_file()):
        raise UserError("not a finished study or sweep (no report.md and config.yaml)", source)
    there, here = dest.resolve(), source.resolve()
    if there == here or here in there.parents:
        raise UserError(f"is the run folder {source} or inside it; export elsewhere", dest)
    claim(dest, "export", dest, None)
    return _export_sweep(source, dest) if sweep else _export_study(source, dest)


def _export_study(source: Path, dest: Path) -> list[Path]:
    written = (_copy(source, dest, STUDY_FILES)
               + _copy_folder(source / "figures", dest / "figures")
               + _copy_folder(StudyFolder(source).gallery, StudyFolder(dest).gallery,
                              "*.npz"))
    for folder in sorted(p for p in source.iterdir() if (p / "selection.json").is_file()):
        written += _copy(folder, dest / folder.name, EXPERIMENT_FILES)
    return written


def _export_sweep(source: Path, dest: Path) -> list[Path]:
    written = _copy(source, dest, SWEEP_FILES) + _copy_folder(source / "figures",
                                                              dest / "figures")
    points = source / "points"
    for point in sorted(points.iterdir()) if points.is_dir() else []:
        if (point / "report.md").is_file():
            written += _export_study(point, dest / "points" / point.name)
    return written


def _copy(source: Path, dest: Path, names: tuple[str, ...]) -> list[Path]:
    written = []
    for name in names:
        if (source / name).is_file():
            target = dest / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source / name, target)
            written.append(target)
    return written


def _copy_folder(source: Path, dest: Path, pattern: str = "*.png") -> list[Path]:
    if not source.is_dir():
        return []
    return _copy(source, dest, tuple(p.name for p in sorted(source.glob(pattern))))
