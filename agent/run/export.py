"""``pudrive export``: copy what a reader needs to check a run's numbers into a folder
that can be committed (``results/``): the report, its figures, the configs, the test
table, the gallery's snapshots and the training bookkeeping; not models, checkpoints or
per-step traces.

A sweep's export keeps the sweep's layout, so a sweep pointed at it (``--set
output=...``) skips the points whose results it holds and completes the rest. In the
text files (report, configs, command line) the absolute paths of the working directory
and of this checkout (where its configs are) are cut to relative paths: an export names
no folder of the machine it was made on, from wherever it is run.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from agent.provenance import without_local_paths
from agent.run_folder import ExperimentFolder, StudyFolder, SweepFolder, claim, load_resolved
from sumo_scenario.errors import UserError


def export_run(source: Path, dest: Path) -> list[Path]:
    """Copy a study or sweep run folder's results to ``dest`` (a new or empty folder, or
    an earlier export); returns the files written."""
    sweep = SweepFolder(source).points_file.is_file()
    if not sweep and not (StudyFolder(source).report.is_file()
                          and StudyFolder(source).config.is_file()):
        raise UserError("not a finished study or sweep (no report.md and config.yaml)", source)
    there, here = dest.resolve(), source.resolve()
    if there == here or here in there.parents:
        raise UserError(f"is the run folder {source} or inside it; export elsewhere", dest)
    for study in _studies(source) if sweep else [source]:
        load_resolved(study)  # the rule of report and watch: a damaged config is refused
    claim(dest, "export", dest, None)
    return _export_sweep(source, dest) if sweep else _export_study(source, dest)


def _export_study(source: Path, dest: Path) -> list[Path]:
    src, out = StudyFolder(source), StudyFolder(dest)
    written = _copy(src.results(), source, dest) + _copy_pngs(src.figures, out.figures)
    for folder in sorted(p for p in source.iterdir() if ExperimentFolder(p).selection.is_file()):
        written += _copy(ExperimentFolder(folder).results(), source, dest)
    return written


def _studies(sweep: Path) -> list[Path]:
    """The finished points (those with a report) of the sweep run folder ``sweep``."""
    points = SweepFolder(sweep).points
    return [p for p in sorted(points.iterdir()) if StudyFolder(p).report.is_file()
            ] if points.is_dir() else []


def _export_sweep(source: Path, dest: Path) -> list[Path]:
    src, out = SweepFolder(source), SweepFolder(dest)
    written = _copy(src.results(), source, dest) + _copy_pngs(src.figures, out.figures)
    for point in _studies(source):
        written += _export_study(point, out.point(point.name))
    return written


#: The suffixes of the exported text files in which absolute paths are made relative.
TEXT_SUFFIXES = (".md", ".yaml", ".txt", ".json")


def _copy(files: list[Path], source: Path, dest: Path) -> list[Path]:
    """The files of ``files`` that exist (under ``source``), to the same place under
    ``dest``; in text files the working directory's absolute path made relative."""
    written = []
    for path in files:
        if path.is_file():
            target = dest / path.relative_to(source)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, target)
            if target.suffix in TEXT_SUFFIXES:
                _relative_paths(target)
            written.append(target)
    return written


def _relative_paths(path: Path) -> None:
    """Rewrite ``path`` without the absolute paths of the working directory and of the
    checkout (a no-op when the file names neither)."""
    text = path.read_text(encoding="utf-8")
    relative = without_local_paths(text)
    if relative != text:
        path.write_text(relative, encoding="utf-8")


def _copy_pngs(source: Path, dest: Path) -> list[Path]:
    return _copy(sorted(source.glob("*.png")), source, dest) if source.is_dir() else []
