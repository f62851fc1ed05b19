"""Trainings take turns on the cores: never more holders than cores, first come first
served, and a stopped holder's turn is given back."""

from __future__ import annotations

import multiprocessing as mp
import time

import pytest

from agent.train.training import TakeTurns
from agent.train.turns import Turns

FORK = mp.get_context("fork")


def _hold_turns(turns: Turns, start, log, name: int, count: int) -> None:
    start.wait()
    for _ in range(count):
        turns.acquire()
        log.put((name, "in", time.monotonic()))
        time.sleep(0.02)
        log.put((name, "out", time.monotonic()))
        turns.release()


def _run(cores: int, holders: int, count: int) -> list[tuple[int, str, float]]:
    turns = Turns(cores, FORK)
    start, log = FORK.Barrier(holders), FORK.Queue()
    procs = [FORK.Process(target=_hold_turns, args=(turns, start, log, i, count))
             for i in range(holders)]
    for p in procs:
        p.start()
    events = [log.get(timeout=30) for _ in range(2 * holders * count)]
    for p in procs:
        p.join(timeout=30)
    return sorted(events, key=lambda e: e[2])


@pytest.mark.parametrize("cores", [1, 2])
def test_never_more_holders_than_cores(cores):
    events = _run(cores, holders=3, count=6)
    inside, most = 0, 0
    for _, kind, _ in events:
        inside += 1 if kind == "in" else -1
        most = max(most, inside)
    assert most == cores


def test_waiting_holders_are_served_in_turn():
    """With one core and three holders always asking again, the turns rotate: no holder
    gets a second turn while another has been waiting."""
    order = [name for name, kind, _ in _run(1, holders=3, count=6) if kind == "in"]
    for i in range(3, len(order)):
        assert sorted(order[i - 3:i]) == [0, 1, 2], order


def test_a_training_gives_its_turn_back_at_the_next_rollout_and_at_the_end():
    import threading

    turns = Turns(1, FORK)
    first, second = TakeTurns(turns), TakeTurns(turns)
    states = []

    def trainings() -> None:
        first._on_rollout_start()
        first._on_rollout_start()  # the next rollout: its turn given back, then taken
        states.append((first.holding, turns._issued.value, turns._released.value))
        first._on_training_end()
        second._on_rollout_start()  # waits forever if first still held its turn
        second.give_back()
        second.give_back()  # twice is harmless
        states.append((second.holding, turns._issued.value, turns._released.value))

    thread = threading.Thread(target=trainings, daemon=True)
    thread.start()
    thread.join(timeout=10)
    assert not thread.is_alive(), "a turn was never given back"
    assert states == [(True, 2, 1), (False, 3, 3)]
    with pytest.raises(ValueError):
        Turns(0, FORK)
