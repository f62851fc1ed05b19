"""Regenerate the road network from its plain XML sources with ``netconvert``."""

from __future__ import annotations

import subprocess
from pathlib import Path

from sumo_scenario.errors import UserError
from sumo_scenario.paths import DATA_DIR, sumo_binary

NETCONVERT_OPTIONS = ("--no-turnarounds", "true", "--no-internal-links", "true")


def build_net(
    nodes: Path = DATA_DIR / "road.nod.xml",
    edges: Path = DATA_DIR / "road.edg.xml",
    output: Path = DATA_DIR / "road.net.xml",
) -> Path:
    """Run netconvert on ``nodes`` and ``edges`` and write ``output`` (atomically)."""
    for source in (nodes, edges):
        if not source.is_file():
            raise UserError("file not found", source)
    tmp = output.with_name(output.name + ".tmp")
    cmd = [
        sumo_binary("netconvert"),
        "--node-files", str(nodes),
        "--edge-files", str(edges),
        "--output-file", str(tmp),
        *NETCONVERT_OPTIONS,
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        lines = [ln for ln in (done.stderr + done.stdout).splitlines() if ln.strip()]
        error = next((ln for ln in lines if ln.startswith("Error")), lines[-1] if lines else "")
        tmp.unlink(missing_ok=True)
        raise UserError(f"netconvert failed: {error}", edges)
    tmp.replace(output)
    return output


def net_body(path: Path) -> str:
    """The net XML from its ``<net`` element on, without netconvert's dated header."""
    text = path.read_text(encoding="utf-8")
    return text[text.index("<net ") :]
