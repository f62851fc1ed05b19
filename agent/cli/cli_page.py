"""The command-line reference (``docs/cli.md``), generated from ``pudrive``'s parser.

Every subcommand with its usage and help as ``pudrive COMMAND --help`` prints them, so
the page cannot drift from the code (a test compares the committed page with this
output). Regenerate with::

    python -m agent.cli.cli_page > docs/cli.md
"""

from __future__ import annotations

import argparse
import os
import sys

#: Help is wrapped at this width, whatever the terminal that regenerates the page.
WIDTH = "88"


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, argparse.ArgumentParser]]:
    """(``pudrive NAME ...``, parser) of every subcommand, depth first, in parser order."""
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                out.append((name, child))
                out += [(f"{name} {sub}", p) for sub, p in _subcommands(child)]
    return out


def cli_reference() -> str:
    """The page's Markdown."""
    from agent.cli import build_parser

    previous = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = WIDTH
    try:
        parser = build_parser()
        parts = ["# Command line", "",
                 "Generated from the parser (`python -m agent.cli.cli_page > docs/cli.md`); "
                 "`pudrive COMMAND --help` prints the same. The commands in the order of "
                 "the work: run the study (or one stage of it), look at a run, compare "
                 "many runs. A user error (bad config, bad files, a folder that is not a "
                 "run folder of this config) is one line on stderr and exit status 2.", "",
                 "```text", parser.format_help().rstrip(), "```", ""]
        for name, child in _subcommands(parser):
            parts += [f"## pudrive {name}", "", "```text", child.format_help().rstrip(),
                      "```", ""]
    finally:
        if previous is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = previous
    return "\n".join(parts)


if __name__ == "__main__":
    sys.stdout.write(cli_reference())
