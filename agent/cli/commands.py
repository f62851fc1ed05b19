"""The study's subcommands of ``pudrive``: study, train, test, report, sweep, watch,
export."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sumo_scenario.cases import CASES
from sumo_scenario.errors import UserError

DEFAULT_STUDY = Path("configs/study.yaml")


def _setup_logging() -> None:
    from agent.lifetime import configure_logging

    configure_logging()


def _sets(args: argparse.Namespace) -> dict:
    from agent.config import parse_sets

    return parse_sets(args.set)


def cmd_study(args: argparse.Namespace) -> int:
    from agent.run.study import run_study

    _setup_logging()
    sets = _sets(args)
    if args.output is not None:
        sets["output"] = args.output
    run_study(Path(args.config), sets, ["pudrive", *sys.argv[1:]])
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from agent.config import load_experiment
    from agent.run_folder import ExperimentFolder, claimed, study_of
    from agent.tables import folder_lock

    _setup_logging()
    config = load_experiment(args.config, _sets(args))
    from agent.train.training import train  # after the config is read: a refusal is quick
    out = Path(args.output) if args.output else Path("runs") / config.name
    study = study_of(out)
    if study is None:
        with claimed(out, "experiment", out, None):
            model = train(config, out)
    else:  # an experiment of a study run folder: under the study's lock, its own config
        if not ExperimentFolder(out).config.is_file():
            raise UserError(f"inside the study run folder {study}, which holds no such "
                            "experiment; train into a folder of its own", out)
        with folder_lock(study):
            model = train(config, out)
    print(f"trained {config.name}: {model}")
    return 0


def cmd_test(args: argparse.Namespace) -> int:
    from agent.evaluate.testing import run_test_stage
    from agent.run_folder import StudyFolder, load_resolved
    from agent.tables import folder_lock
    from agent.train.turns import usable_cores

    _setup_logging()
    root = _run_dir(args.run_dir)
    study, experiments = load_resolved(root)
    models = {e.name: StudyFolder(root).experiment(e.name).model for e in experiments}
    missing = [n for n, p in models.items() if not p.is_file()]
    if missing:
        raise UserError(f"no trained model for {', '.join(missing)}; run `pudrive study` first",
                        root)
    with folder_lock(root):
        episodes = run_test_stage(study.test, experiments, models, StudyFolder(root),
                                  study.test_workers or usable_cores(), study.driver_parts)
    print(f"tested {len(episodes)} episodes: {StudyFolder(root).episodes}.parquet")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from agent.analyse.report import write_report
    from agent.run_folder import StudyFolder
    from agent.tables import folder_lock

    root = _run_dir(args.run_dir)
    if not StudyFolder(root).episodes.with_suffix(".parquet").is_file():
        raise UserError("no test table (test/episodes.parquet); run `pudrive test` first", root)
    with folder_lock(root):
        report = write_report(root)
    print(f"report: {report}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from agent.run.sweep import failed_points, run_sweep

    _setup_logging()
    only = [n for part in args.points for n in part.split(",") if n] if args.points else None
    report = run_sweep(Path(args.config), _sets(args), args.executor, args.address,
                       args.report_only, only)
    print(f"sweep report: {report}")
    failed = failed_points(report.parent)
    if failed:
        print(f"pudrive: error: {len(failed)} point(s) failed: {', '.join(failed)} (see "
              f"{report.parent / 'points.json'}); run the sweep again to retry them",
              file=sys.stderr)
        return 1
    return 0


def cmd_watch(args: argparse.Namespace) -> int:
    from agent.evaluate.watch import choose, default_output, has_display, real_time_fps, record
    from agent.run_folder import load_resolved

    root = _run_dir(args.run_dir)
    study, experiments = load_resolved(root)
    episode = choose(root, study, experiments, args.experiment, args.case, args.episode,
                     args.seed)
    gui = args.gui
    if gui and not has_display():
        raise UserError("--gui needs a display (DISPLAY) and sumo-gui", root)
    if args.every < 1 or (args.fps is not None and not 0 < args.fps < 1000):
        raise UserError("--every must be at least 1 and --fps in (0, 1000)", root)
    fmt = "png" if args.still is not None else args.format
    output = Path(args.output) if args.output else default_output(root, episode, fmt)
    _check_suffix(output, (".png",) if args.still is not None else (".mp4", ".gif"))
    if not gui:
        _check_writable(output, "--output")
    if args.still is not None and (args.still < 0 or gui):
        raise UserError("--still takes a step >= 0, and not with --gui", root, "--still")
    fps = args.fps or real_time_fps(episode.config, args.every)
    video = record(episode, output, args.every, fps, gui, args.still)
    if args.still is not None:
        print(f"wrote {video.path}: {episode.title}, step {video.steps}")
        return 0
    speed = fps / real_time_fps(episode.config, args.every)
    pace = "real time" if abs(speed - 1) < 1e-9 else f"{speed:g}x real time"
    where = (f"wrote {video.path} ({video.frames} frames at {fps:g} fps: {pace})"
             if video.path else "shown in sumo-gui")
    print(f"{where}: {episode.title}, case {episode.case}: {video.outcome} after "
          f"{video.steps} steps")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from agent.run.export import export_run

    written = export_run(Path(args.run_dir), Path(args.dest))
    print(f"exported {len(written)} files to {args.dest}")
    return 0


def _check_suffix(path: Path, suffixes: tuple[str, ...]) -> None:
    """Refuse an output whose suffix is not what will be written into it."""
    if path.suffix.lower() not in suffixes:
        raise UserError(f"writes {' or '.join(s.lstrip('.').upper() for s in suffixes)}: "
                        f"name the file {' or '.join(f'*{s}' for s in suffixes)}", path,
                        "--output")


def _check_writable(path: Path, key: str) -> None:
    """Refuse a file path whose folder cannot be made or written, before any work."""
    import os
    import tempfile

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create the folder {path.parent}: {exc.strerror}", path,
                        key) from None
    if path.is_dir():
        raise UserError("is a folder; give a file name", path, key)
    try:
        fd, probe = tempfile.mkstemp(dir=path.parent, prefix=".pudrive-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UserError(f"cannot write into {path.parent}: {exc.strerror}", path,
                        key) from None


def _run_dir(text: str) -> Path:
    from agent.run_folder import require_study

    return require_study(Path(text))


#: ``watch --case``: every case a test episode can run, and what each shows.
WATCH_CASES = {row.letter: row.label for row in CASES}


class DefaultsShown(argparse.HelpFormatter):
    """Help that shows each argument's default, where it has one worth showing."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (action.default not in (None, False, argparse.SUPPRESS) and "default" not in text
                and action.dest != "help"):
            text += " (default: %(default)s)"
        return text


def _parser(sub: argparse._SubParsersAction, name: str, text: str) -> argparse.ArgumentParser:
    return sub.add_parser(name, help=text, description=text, formatter_class=DefaultsShown)


def add_to(sub: argparse._SubParsersAction) -> None:
    """Register the subcommands on ``pudrive``'s parser, in the order of the workflow:
    run the study (or its stages), look at it, compare many."""
    study = _parser(sub, "study", "train, select, test and report the whole study")
    study.add_argument("config", nargs="?", default=str(DEFAULT_STUDY),
                       help="study config")
    study.add_argument("--output", help="run folder (default: the config's output)")
    train = _parser(sub, "train", "train one experiment (a stage of the study)")
    train.add_argument("config", help="experiment config, e.g. configs/exp1.yaml")
    train.add_argument("--output", help="run folder (default runs/NAME)")
    test = _parser(sub, "test", "run the test protocol on a study's models")
    test.add_argument("run_dir", help="a study run folder")
    test.set_defaults(func=cmd_test)
    report = _parser(sub, "report", "write figures and report.md of a study run")
    report.add_argument("run_dir", help="a study run folder")
    report.set_defaults(func=cmd_report)
    watch = _parser(sub, "watch", "render one test episode as a video (MP4 or GIF), or "
                    "show it in sumo-gui")
    watch.add_argument("run_dir", help="a study run folder")
    watch.add_argument("--experiment", help="an experiment or reference driver (idm_true, "
                       "idm_mask); default: the informed (condition 3) agent")
    watch.add_argument("--case", default="mpc", choices=list(WATCH_CASES),
                       help="the case: " + "; ".join(f"{k}: {v}"
                                                     for k, v in WATCH_CASES.items()))
    watch.add_argument("--episode", type=int, default=0,
                       help="the test episode number (its seed: test.seed + N)")
    watch.add_argument("--seed", type=int, help="an episode seed instead of --episode")
    watch.add_argument("--every", type=int, default=4, help="a frame every N steps")
    watch.add_argument("--fps", type=float, help="frames per second (default: real time, "
                       "1 / (every x step length), 5 fps at --every 4)")
    watch.add_argument("--format", choices=["mp4", "gif"], default="mp4",
                       help="the video format when --output is not given")
    watch.add_argument("--output", help="video path (default RUN_DIR/videos/...; .gif: GIF)")
    watch.add_argument("--still", type=int, metavar="STEP",
                       help="write only the frame of this step, as a PNG (--output X.png)")
    watch.add_argument("--gui", action="store_true",
                       help="drive in sumo-gui (needs a display) instead of a video")
    watch.set_defaults(func=cmd_watch)
    export = _parser(sub, "export", "copy a run's report, figures and tables (no models) "
                     "to a folder to commit, e.g. results/study")
    export.add_argument("run_dir", help="a study or sweep run folder")
    export.add_argument("dest", help="a new or empty folder, or an earlier export")
    export.set_defaults(func=cmd_export)
    sweep = _parser(sub, "sweep", "run a grid of studies (local processes or Ray)")
    sweep.add_argument("config", help="sweep config, e.g. configs/sweep.yaml")
    sweep.add_argument("--executor", choices=["local", "ray"], help="override the config's")
    sweep.add_argument("--address", help="Ray cluster address, e.g. 10.0.0.5:6379")
    sweep.add_argument("--report-only", action="store_true",
                       help="run nothing; rewrite the report from the finished points "
                            "(beside a running sweep too)")
    sweep.add_argument("--points", action="append", metavar="NAMES",
                       help="run only these points (names or indexes, e.g. p007,p014); "
                            "the others are reported as they stand")
    sweep.set_defaults(func=cmd_sweep)
    for parser in (study, train, sweep):
        parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                            help="override one config key, e.g. learner.learning_rate=3e-5")
    study.set_defaults(func=cmd_study)
    train.set_defaults(func=cmd_train)
