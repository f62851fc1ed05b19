"""Where a result came from: the processor and the code's commit.

Training is deterministic for a seed on one machine and one commit; the BLAS kernels
(and so the last bits of every product) depend on the processor, and a change to the
code may change them too. Run folders and benchmark records keep both beside the library
versions, so that a reader can tell which results are comparable bit for bit.
"""

from __future__ import annotations

import platform
import subprocess
from pathlib import Path


def processor() -> str:
    """The CPU's model name (``/proc/cpuinfo``; ``platform.processor()`` elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def checkout() -> Path | None:
    """The source checkout this package runs from (it holds ``pyproject.toml``), or
    ``None`` for an installed copy."""
    root = Path(__file__).resolve().parents[1]
    return root if (root / "pyproject.toml").is_file() else None


def without_local_paths(text: str) -> str:
    """``text`` with every ``<working directory>/`` and ``<checkout>/`` removed, the
    longer first: what an export writes, and how a run folder's config is compared with
    an exported one."""
    roots = {Path.cwd().resolve(), checkout()} - {None}
    for prefix in sorted((f"{root}/" for root in roots), key=len, reverse=True):
        text = text.replace(prefix, "")
    return text


def commit() -> str:
    """The short commit of the checkout this package runs from, ``+changes`` if tracked
    files differ from it; ``unknown`` outside a git checkout."""
    here = Path(__file__).parent
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=True, cwd=here)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True,
                               cwd=here).stdout.strip()
        return out.stdout.strip() + ("+changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
