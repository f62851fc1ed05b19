"""The uncertainty component: the true perturbation case, or an imperfect estimate of it."""

from __future__ import annotations

from collections import deque

import numpy as np

from sumo_scenario.config import EstimatorConfig

#: Uniform draws taken from the generator at a time (the same stream as one per call).
DRAW_BLOCK = 1024


class UncertaintyEstimator:
    """Turns the true case of each step into the agent's uncertainty vector.

    :param config: the estimator's error rates, delay and confidence
    :param informed: the cases with an entry in the vector, in order (``e`` has none)
    :param prior_cases: the cases the MPC draws from (the prior of the calibrated posterior)
    """

    def __init__(self, config: EstimatorConfig, informed: tuple[str, ...],
                 prior_cases: tuple[str, ...]):
        self.config = config
        self.informed = informed
        self._index = {case: i for i, case in enumerate(informed)}
        self._posterior = _posteriors(config, informed, prior_cases)
        self._history: deque[str] = deque(maxlen=config.delay + 1)
        self._rng = np.random.default_rng(0)
        self._perturbed = [c for c in self.informed if c != "e"]
        self._vectors: dict[str, np.ndarray] = {}
        self._draws: list[float] = []
        self._next = 0

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._history.clear()
        self._draws, self._next = [], 0

    def report(self, case: str) -> str:
        """The case the estimator reports at this step, given the true ``case``."""
        self._history.append(case)
        seen = self._history[0]  # the true case ``delay`` steps ago (or the first)
        if self._next == len(self._draws):
            self._draws, self._next = self._rng.random(DRAW_BLOCK).tolist(), 0
        draw = self._draws[self._next]  # one draw per step keeps the stream aligned
        self._next += 1
        perturbed = self._perturbed
        if seen != "e":
            return "e" if draw < self.config.miss_rate else seen
        if draw < self.config.false_alarm_rate and perturbed:
            return perturbed[int(draw / self.config.false_alarm_rate * len(perturbed))
                             % len(perturbed)]
        return "e"

    def vector(self, reported: str) -> np.ndarray:
        """The uncertainty component for a reported case (float32, one entry per case;
        read-only, the same array every time)."""
        vec = self._vectors.get(reported)
        if vec is None:
            vec = self._vectors[reported] = self._vector(reported)
            vec.flags.writeable = False
        return vec

    def _vector(self, reported: str) -> np.ndarray:
        c = self.config.confidence
        out = np.zeros(len(self.informed), dtype=np.float32)
        if c == "calibrated":
            return self._posterior[reported].copy()
        q = 1.0 if c == "one_hot" else float(c)
        if reported == "e":
            if q < 1.0:
                out[:] = (1.0 - q) / len(self.informed)
            return out
        out[self._index[reported]] = q
        return out


def _posteriors(config: EstimatorConfig, informed: tuple[str, ...],
                prior_cases: tuple[str, ...]) -> dict[str, np.ndarray]:
    """P(true case k | reported r) for every report r, over the informed cases."""
    cases = sorted(set(prior_cases) | {"e"} | set(informed))
    prior = {k: (1.0 if k in prior_cases else 0.0) for k in cases}
    total = sum(prior.values()) or 1.0
    perturbed = [c for c in informed if c != "e"]
    m, f = config.miss_rate, config.false_alarm_rate

    def likelihood(r: str, k: str) -> float:
        if k != "e":
            return (1 - m) if r == k else (m if r == "e" else 0.0)
        return (1 - f) if r == "e" else (f / len(perturbed) if r in perturbed else 0.0)

    out = {}
    for r in ["e", *perturbed]:
        joint = {k: prior[k] / total * likelihood(r, k) for k in cases}
        norm = sum(joint.values())
        out[r] = np.array([joint.get(k, 0.0) / norm if norm else 0.0 for k in informed],
                          dtype=np.float32)
    return out
