"""Model selection (SPEC section 8): of the checkpoints taken during the training episodes
with the highest returns, the one with the highest mean validation return."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Candidate:
    """A checkpoint taken at the end of a training episode."""

    episode: int
    train_return: float
    path: str


def update_top(top: list[Candidate], new: Candidate, k: int) -> tuple[list[Candidate],
                                                                       Candidate | None]:
    """Keep the ``k`` highest training returns; an earlier episode wins a tie.

    :return: the new list (best first) and the candidate that dropped out (maybe ``new``),
        or None
    """
    ranked = sorted([*top, new], key=lambda c: (-c.train_return, c.episode))
    return ranked[:k], (ranked[k] if len(ranked) > k else None)


def choose(validated: dict[int, float], top: list[Candidate]) -> Candidate:
    """The candidate with the highest mean validation return; ties go to the higher
    training return, then to the earlier episode."""
    if not top:
        raise ValueError("no checkpoint to choose from")
    return max(top, key=lambda c: (validated[c.episode], c.train_return, -c.episode))
