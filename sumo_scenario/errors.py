"""User-facing errors: one line naming the file, the key and what is wrong."""

from __future__ import annotations

from pathlib import Path


class UserError(Exception):
    """A mistake in the user's input (config, SUMO files, command line).

    The CLI prints ``str(error)`` as one line and exits non-zero, with no traceback.
    """

    def __init__(self, message: str, path: str | Path | None = None, key: str | None = None):
        self.path = None if path is None else str(path)
        self.key = key
        self.message = message
        where = ": ".join(part for part in (self.path, key) if part)
        super().__init__(f"{where}: {message}" if where else message)


class SimulationError(RuntimeError):
    """SUMO failed or died during a run (not the user's input)."""


def one_line(exc: BaseException) -> str:
    """An unexpected error as one line: its type and the last line of its message."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[-1] if text else ''}"
