"""Tables and files written atomically: a run interrupted at any moment loses nothing."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pandas as pd

from sumo_scenario.errors import UserError


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then move it into place.
    A full device is one :class:`UserError` (what was written before is whole, so the
    rerun resumes)."""
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would hide results from others
        os.replace(tmp, path)
    except (OSError, RuntimeError) as exc:
        if not _out_of_space(exc, path.parent):
            raise
        raise UserError(f"no space left on the device writing {path.name}; free space and "
                        "rerun to resume", path) from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


#: [bytes] A failed write with less free space than this counts as a full device (torch
#: reports one as a RuntimeError that does not say why).
NEARLY_FULL = 16 * 2**20


def _out_of_space(exc: BaseException, folder: Path) -> bool:
    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return True
    if isinstance(exc, RuntimeError) and "write" in str(exc):
        try:
            return shutil.disk_usage(folder).free < NEARLY_FULL
        except OSError:
            return False
    return False


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_json(path: Path, data: Any, sort_keys: bool = True) -> None:
    """``data`` as indented JSON (``sort_keys=False`` keeps the dicts' order)."""
    write_text(path, json.dumps(data, indent=2, sort_keys=sort_keys, default=str) + "\n")


def read_json(path: Path) -> Any:
    """A JSON file; a missing, truncated or garbled one is one :class:`UserError` line."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserError("file not found", path) from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"not readable JSON ({type(exc).__name__}); the file is damaged: "
                        "delete it and run the command that writes it again", path) from None


def write_table(rows: list[dict[str, Any]] | pd.DataFrame, stem: Path) -> pd.DataFrame:
    """Write ``stem.parquet`` and a ``stem.csv`` copy; returns the frame."""
    frame = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(rows)
    atomic_write(with_suffix(stem, ".parquet"), lambda tmp: frame.to_parquet(tmp, index=False))
    atomic_write(with_suffix(stem, ".csv"), lambda tmp: frame.to_csv(tmp, index=False))
    return frame


def read_table(stem: Path) -> pd.DataFrame:
    """``stem.parquet``; a missing or damaged file is one :class:`UserError` line."""
    path = with_suffix(stem, ".parquet")
    try:
        return pd.read_parquet(path)
    except FileNotFoundError:
        raise UserError("file not found", path) from None
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise UserError(f"not a readable table ({type(exc).__name__}); the file is damaged: "
                        "delete it and run the command that writes it again", path) from None


def with_suffix(stem: Path, suffix: str) -> Path:
    """``stem`` + ``suffix`` (dots in the stem are kept, unlike ``Path.with_suffix``)."""
    return stem.parent / f"{stem.name}{suffix}"


@contextlib.contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold ``folder/.lock`` for the duration: a second run on the same output folder
    stops at once (one line naming the process that holds it) instead of corrupting it."""
    import fcntl

    path = folder / ".lock"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle = path.open("a+", encoding="utf-8")
    except OSError as exc:
        raise UserError(f"cannot write into this folder: {exc.strerror}", folder) from None
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise UserError(f"in use by pudrive (pid {holder}); wait for it or stop it",
                            folder) from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        yield
    finally:
        handle.close()
