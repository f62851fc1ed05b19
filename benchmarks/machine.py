"""What every benchmark prints first and writes to ``--json``: the machine and versions.

A figure means little without the cores it ran on and the libraries that produced it;
the README quotes figures together with this header.
"""

from __future__ import annotations

import json
import os
import platform
from importlib import metadata
from pathlib import Path
from typing import Any

from agent.provenance import commit, processor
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
        "processor": processor(),
        "python": platform.python_version(),
        "versions": versions,
        "commit": commit(),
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
