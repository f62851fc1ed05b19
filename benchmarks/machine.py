"""What every benchmark prints first and writes to ``--json``: the machine and versions.

A figure means little without the cores it ran on and the libraries that produced it;
the README quotes figures together with this header.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

from agent.train.turns import usable_cores

PACKAGES = ("numpy", "numba", "libsumo", "gymnasium", "torch", "stable_baselines3")


def describe() -> dict[str, Any]:
    """The machine (cores, processor), Python, the library versions and the commit."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "cores": os.cpu_count(),
        "usable_cores": usable_cores(),
        "processor": _processor(),
        "python": platform.python_version(),
        "versions": versions,
        "commit": _commit(),
    }


def print_header(info: dict[str, Any]) -> None:
    """A two-line summary of :func:`describe`."""
    libs = ", ".join(f"{k} {v}" for k, v in info["versions"].items() if v)
    print(f"machine: {info['cores']} cores ({info['usable_cores']} usable), "
          f"{info['processor']}; Python {info['python']}; commit {info['commit']}")
    print(f"libraries: {libs}")


def print_table(rows: list[tuple[str, str]]) -> None:
    """Rows of (measure, figure) as aligned text."""
    width = max(len(measure) for measure, _ in rows)
    for measure, figure in rows:
        print(f"{measure:<{width}}  {figure}")


def write_json(path: str | None, info: dict[str, Any], figures: dict[str, Any]) -> None:
    """Write the header and the figures to ``path`` (nothing if None)."""
    if path:
        Path(path).write_text(json.dumps({**info, "figures": figures}, indent=2) + "\n",
                              encoding="utf-8")


def _processor() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=True, cwd=Path(__file__).parent)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True,
                               cwd=Path(__file__).parent).stdout.strip()
        return out.stdout.strip() + ("+changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
