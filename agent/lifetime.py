"""Worker processes die with the process that started them.

The study's trainings, validations and tests run in worker processes started through
multiprocessing's forkserver, so a worker's parent is the forkserver, not the process
that made its pool, and the forkserver lives as long as any worker does. Each worker
therefore watches its owner (the process that created the pool) itself: a daemon thread
waits on a Linux pidfd of the owner, which becomes readable when the owner exits, and
then ends the worker at once. When the main process is killed (SIGKILL leaves it no
chance to clean up) its workers go, then theirs, then the forkservers; none keeps
training beside a rerun. What a worker wrote is whole (every file is written
atomically), so a rerun resumes. A worker also logs as its owner does (the same level
and format on standard error), so that its progress lines reach the same log.
"""

from __future__ import annotations

import functools
import logging
import multiprocessing
import os
import pickle
import select
import signal
import sys
import threading
from collections.abc import Callable
from typing import Any, TypeVar

from sumo_scenario.errors import one_line

Function = TypeVar("Function", bound=Callable[..., Any])

#: Exit status of a worker whose owner died.
ORPHANED = 137
#: How every pool starts its workers (libsumo holds one simulation per process: a fork
#: of a process with a live simulation would share it).
START_METHOD = "forkserver"
#: What a forkserver imports once, before it forks any worker: every worker starts with
#: PyTorch, SB3, libsumo and the worker code loaded instead of importing them itself
#: (seconds per worker; a study starts dozens). A module that fails to import here is
#: imported, and fails, in the worker that needs it.
PRELOAD = ("__main__", "torch", "stable_baselines3", "libsumo", "sumo_scenario.env",
           "agent.envs", "agent.learners", "agent.evaluate.drivers", "agent.evaluate.episodes",
           "agent.evaluate.testing", "agent.train.training")
#: What a worker that builds a model also needs: PyTorch's optimiser imports its
#: compiler stack (``torch._dynamo``, over a second) the first time one is made, which
#: every training and every loaded model does; a validation's unpickled policy does not.
MODEL_PRELOAD = ("torch._dynamo",)


def worker_context(models: bool = False) -> multiprocessing.context.BaseContext:
    """The multiprocessing context every pool and vector env starts its workers from:
    :data:`START_METHOD`, its server preloading :data:`PRELOAD`, and
    :data:`MODEL_PRELOAD` too if ``models`` (the pool's workers build or load models).
    A process has one forkserver, started by its first pool: its preload holds for every
    later pool of that process."""
    multiprocessing.set_forkserver_preload(list(PRELOAD + (MODEL_PRELOAD if models else ())))
    return multiprocessing.get_context(START_METHOD)


def _quiet_exit(signum: int, frame: Any) -> None:
    os._exit(128 + signum)


def die_with(owner: int) -> None:
    """End this process as soon as process ``owner`` exits (at once if it is already
    gone). Also make Ctrl-C (SIGINT, sent to the whole process group) end this worker at
    once and quietly: the main process reports the interruption once."""
    signal.signal(signal.SIGINT, _quiet_exit)
    try:
        handle = os.pidfd_open(owner)
    except ProcessLookupError:
        os._exit(ORPHANED)
    except (AttributeError, OSError):  # no pidfd here: poll the owner instead
        threading.Thread(target=_poll, args=(owner,), daemon=True,
                         name="die-with-owner").start()
        return
    threading.Thread(target=_wait, args=(handle,), daemon=True,
                     name="die-with-owner").start()


def _wait(handle: int) -> None:
    select.select([handle], [], [])
    os._exit(ORPHANED)


def _poll(owner: int, every: float = 0.5) -> None:
    event = threading.Event()
    while True:
        try:
            os.kill(owner, 0)
        except ProcessLookupError:
            os._exit(ORPHANED)
        except PermissionError:
            pass
        event.wait(every)


class WorkerInit:
    """A pool's ``initializer``: the worker dies with the process that made this object
    (:func:`die_with`), then ``then(*args)`` runs if given. Picklable, for forkserver
    pools."""

    def __init__(self, then: Callable[..., None] | None = None, *args: Any):
        self.owner = os.getpid()
        root = logging.getLogger()
        #: The owner's log level when it logs (None: Python's default, warnings only).
        self.log_level = root.level if root.handlers else None
        self.then = then
        self.args = args

    def __call__(self) -> None:
        die_with(self.owner)
        if self.log_level is not None:
            configure_logging(self.log_level)
        if self.then is not None:
            self.then(*self.args)


def configure_logging(level: int = logging.INFO) -> None:
    """Log lines of ``level`` and above to standard error as ``HH:MM:SS message``: the
    command line's, and its workers' (:class:`WorkerInit`)."""
    logging.basicConfig(level=level, format="%(asctime)s %(message)s", datefmt="%H:%M:%S",
                        stream=sys.stderr)


class WorkerError(Exception):
    """An error raised in a worker process that could not travel back as itself (its
    pickle failed, as libsumo's exceptions' do): its type's name and message."""


def portable_errors(function: Function) -> Function:
    """``function`` as a worker runs it: an exception it raises that would not pickle
    (and so would reach the pool's owner as a ``TypeError`` about pickling) is raised as
    a :class:`WorkerError` with the original's type and message instead."""

    @functools.wraps(function)
    def call(*args: Any, **kwargs: Any) -> Any:
        try:
            return function(*args, **kwargs)
        except Exception as exc:
            try:
                pickle.loads(pickle.dumps(exc))
            except Exception:
                raise WorkerError(one_line(exc)) from None
            raise

    return call  # type: ignore[return-value]
