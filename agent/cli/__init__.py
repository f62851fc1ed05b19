"""``pudrive``: the command line of the project.

User errors (bad config, bad SUMO files, missing files) are printed as one line on
stderr with exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sumo_scenario.errors import UserError


def _scenario_build(args: argparse.Namespace) -> int:
    from sumo_scenario.netbuild import build_net

    print(f"wrote {build_net()}")
    return 0


def _scenario_check(args: argparse.Namespace) -> int:
    from sumo_scenario.checks import check_files

    net = Path(args.net) if args.net else None
    for line in check_files([Path(f) for f in args.files], net):
        print(line)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pudrive",
        description="Does an RL agent drive better when it knows its perception is uncertain?",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_study_commands(sub)
    scenario = sub.add_parser("scenario", help="build or check SUMO scenario files")
    scen_sub = scenario.add_subparsers(dest="scenario_command", required=True)
    build = scen_sub.add_parser("build", help="regenerate the net with netconvert")
    build.set_defaults(func=_scenario_build)
    check = scen_sub.add_parser("check", help="validate SUMO files (.sumocfg, .rou.xml, .net.xml)")
    check.add_argument("files", nargs="+", metavar="FILE",
                       help="SUMO files: a .sumocfg, route files (.rou.xml) or nets (.net.xml)")
    check.add_argument("--net", help="net for the dry run of route files (default: shipped)")
    check.set_defaults(func=_scenario_check)
    return parser


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("pudrive")
    except metadata.PackageNotFoundError:
        return "unknown"


def _add_study_commands(sub: argparse._SubParsersAction) -> None:
    """The study's subcommands, if the agent side provides them."""
    try:
        from agent.cli import commands
    except ImportError:
        return
    commands.add_to(sub)


INTERRUPTED = "pudrive: interrupted; run the same command again to resume"
#: The commands that run worker pools: Ctrl-C ends them at once (:func:`_interrupted`).
POOLED = ("study", "train", "test", "sweep")


def _interrupted(signum: int, frame: Any) -> None:
    """Ctrl-C or SIGINT to this process alone: end at once. Unwinding would first wait
    for the running trainings in the worker pools; the workers end with this process
    instead (``agent.lifetime``), and every file is written atomically, so a rerun
    resumes."""
    print(INTERRUPTED, file=sys.stderr, flush=True)
    os._exit(130)


#: A warnings filter that multiprocessing's resource tracker inherits (it starts with
#: the interpreter's ``-W`` options): after a kill or Ctrl-C it cleans up the pools'
#: semaphores and would say so in two lines after the command's own.
QUIET_TRACKER = "ignore:resource_tracker:UserWarning"


def main(argv: list[str] | None = None) -> int:
    if QUIET_TRACKER not in sys.warnoptions:
        sys.warnoptions.append(QUIET_TRACKER)
    args = build_parser().parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    previous = signal.getsignal(signal.SIGINT)
    if args.command in POOLED:
        signal.signal(signal.SIGINT, _interrupted)
    try:
        return func(args)
    except UserError as exc:
        print(f"pudrive: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # the other commands: their cleanup has run
        print(INTERRUPTED, file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGINT, previous)
