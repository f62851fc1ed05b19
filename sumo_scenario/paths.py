"""Where the shipped scenario lives and where the SUMO binaries are."""

from __future__ import annotations

import shutil
from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent / "data"
DEFAULT_SUMOCFG = DATA_DIR / "road.sumocfg"


def sumo_binary(name: str) -> str:
    """Path of a SUMO binary (``sumo``, ``sumo-gui``, ``netconvert``).

    The eclipse-sumo wheel carries the binaries in its package (``sumo.SUMO_HOME/bin``);
    no ``SUMO_HOME`` variable is needed. The wheel's console scripts of the same names
    are Python wrappers that start the binary as a child process, so the binary itself
    is preferred (a TraCI SUMO's process is then the simulation).
    """
    try:
        import sumo  # the eclipse-sumo wheel

        binary = Path(sumo.SUMO_HOME) / "bin" / name
        if binary.exists():
            return str(binary)
    except ImportError:
        pass
    found = shutil.which(name)
    return found if found is not None else name
