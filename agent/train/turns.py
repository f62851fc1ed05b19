"""Trainings side by side that take turns on the CPU cores, rollout by rollout.

When more trainings run at once than there are cores, the operating system time-slices
them every few milliseconds, and each slice starts with caches the others have filled:
three trainings on two cores each ran at about half the speed of two on two (the
default study, README). Here a training computes only while it holds one of ``cores``
turns; a turn lasts one rollout and the update after it, and the waiting trainings are
served in the order they asked. Waiting changes no computation, so every result is the
same as without turns.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from typing import Any


class Turns:
    """At most ``cores`` holders at once across processes, admitted first come, first
    served (a ticket queue). Pass it to a process when it is created (e.g. a pool's
    ``initargs``)."""

    def __init__(self, cores: int, context: Any = None):
        if cores < 1:
            raise ValueError(f"cores must be at least 1, got {cores}")
        context = context or mp.get_context()
        self.cores = cores
        self._changed = context.Condition()
        self._issued = context.RawValue("q", 0)  # tickets handed out
        self._released = context.RawValue("q", 0)  # turns given back

    def acquire(self) -> None:
        """Wait for a turn."""
        with self._changed:
            ticket = self._issued.value
            self._issued.value += 1
            while ticket >= self._released.value + self.cores:
                self._changed.wait()

    def release(self) -> None:
        """Give the turn back (the longest waiting holder-to-be gets it)."""
        with self._changed:
            self._released.value += 1
            self._changed.notify_all()


_installed: Turns | None = None


def install(turns: Turns | None) -> None:
    """Make ``turns`` this process's (a worker pool's initializer)."""
    global _installed
    _installed = turns


def installed() -> Turns | None:
    """The turns this process's trainings take, if any."""
    return _installed


def usable_cores() -> int:
    """CPU cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)
