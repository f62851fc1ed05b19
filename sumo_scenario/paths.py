"""Where the shipped scenario lives and where the SUMO binaries are."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent / "data"
DEFAULT_SUMOCFG = DATA_DIR / "road.sumocfg"


def sumo_binary(name: str) -> str:
    """Path of a SUMO binary (``sumo``, ``sumo-gui``, ``netconvert``).

    The eclipse-sumo wheel installs them beside the Python interpreter; no ``SUMO_HOME``
    is needed.
    """
    beside = Path(sys.executable).parent / name
    if beside.exists():
        return str(beside)
    found = shutil.which(name)
    if found is None:
        import sumo  # the eclipse-sumo wheel

        found = str(Path(sumo.SUMO_HOME) / "bin" / name)
    return found
