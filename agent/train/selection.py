"""Model selection (specification §8): of the checkpoints taken during the training episodes
with the highest returns (and, optionally, the best periodically validated ones), the one
with the highest mean validation return."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

#: The "episode" of the final policy among the selection's candidates.
FINAL = 0


@dataclass(frozen=True)
class Candidate:
    """A checkpoint taken at the end of a training episode."""

    episode: int
    train_return: float
    path: str
    #: The mean return of its periodic validation, for a periodically validated one.
    validation_return: float | None = None


def update_top(top: list[Candidate], new: Candidate, k: int,
               by: Literal["train_return", "validation_return"] = "train_return",
               ) -> tuple[list[Candidate], Candidate | None]:
    """Keep the ``k`` highest values of ``by``; an earlier episode wins a tie.

    :return: the new list (best first) and the candidate that dropped out (maybe ``new``),
        or None
    """
    ranked = sorted([*top, new], key=lambda c: (-getattr(c, by), c.episode))
    return ranked[:k], (ranked[k] if len(ranked) > k else None)


def merge(*lists: list[Candidate]) -> list[Candidate]:
    """The candidates of several lists, each episode once (the first list's entry wins)."""
    seen: dict[int, Candidate] = {}
    for candidates in lists:
        for c in candidates:
            seen.setdefault(c.episode, c)
    return list(seen.values())


def choose(validated: dict[int, float], top: list[Candidate]) -> Candidate:
    """The candidate with the highest mean validation return; ties go to the higher
    training return, then to the earlier episode."""
    if not top:
        raise ValueError("no checkpoint to choose from")
    return max(top, key=lambda c: (validated[c.episode], c.train_return, -c.episode))
