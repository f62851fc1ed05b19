"""Statistics over seeds on constructed data with known answers."""

from __future__ import annotations

import numpy as np
import pandas as pd

from agent.analyse.claims import Band
from agent.analyse.seed_stats import (
    INCONCLUSIVE,
    NOT_SUPPORTED,
    SUPPORTED,
    difference_claim,
    evaluate_seeds,
    threshold_claim,
)

SCENARIO_OF = {"exp1": 1, "exp2": 2, "exp3": 3}


def constructed(seeds: int = 5, episodes: int = 20) -> pd.DataFrame:
    """E3 brakes clearly less than E2 everywhere; their gaps differ only by noise; E1
    succeeds on e in every episode."""
    rng = np.random.default_rng(0)
    rows = []
    for seed in range(1, seeds + 1):
        for name in SCENARIO_OF:
            for case in ("a", "c", "d", "e", "mpc"):
                for ep in range(episodes):
                    brake = {"exp1": 0.1, "exp2": 0.5, "exp3": 0.3}[name] + rng.normal(0, 0.05)
                    rows.append({"value:seed": str(seed), "experiment": name, "case": case,
                                 "episode": ep,
                                 "outcome": "success" if case == "e" or name != "exp1"
                                 else "collision",
                                 "brake_frequency": brake, "mean_gap": 10 + rng.normal(0, 2),
                                 "mean_speed": 4 + (case != "e") + rng.normal(0, 0.1),
                                 "gap_in_a": 12 + rng.normal(0, 1),
                                 "gap_in_c": 12 + rng.normal(0, 1),
                                 "gap_in_e": 8 + rng.normal(0, 1)})
    return pd.DataFrame(rows)


def by_claim(results):
    return {r.claim: r for r in results}


def test_a_real_difference_is_found_and_noise_is_not():
    claims = by_claim(evaluate_seeds(constructed(), SCENARIO_OF))
    for case in ("a", "e", "mpc"):
        brake = claims[f"E3 brakes less than E2 on {case}"]
        assert brake.verdict == SUPPORTED
        assert brake.mean == pytest_approx(-0.2, 0.03) and brake.p_value < 0.05
    gap = claims["E3 keeps less distance than E2 on MPC [m]"]
    assert gap.verdict == INCONCLUSIVE and gap.ci[0] < 0 < gap.ci[1]
    assert claims["E1 success rate on e ≥ 50 %"].verdict == SUPPORTED
    assert claims["E1 collision rate on a ≥ 90 %"].verdict == SUPPORTED
    assert claims["E3 falls back when told a vs e, within MPC [m]"].verdict == SUPPORTED
    assert claims["E1 drives faster on c than on e [m/s]"].verdict == SUPPORTED


def test_the_opposite_direction_is_not_supported():
    result = difference_claim("H", "x", np.array([1.0, 1.2, 0.9, 1.1, 1.05]), direction=-1)
    assert result.verdict == NOT_SUPPORTED
    below = threshold_claim("H", "rate", np.array([0.1, 0.2, 0.15, 0.1, 0.2]), Band(0.5))
    assert below.verdict == NOT_SUPPORTED
    spread = threshold_claim("H", "rate", np.array([0.2, 0.9, 0.4, 0.8, 0.6]), Band(0.5))
    assert spread.verdict == INCONCLUSIVE


def pytest_approx(value, tol):
    import pytest

    return pytest.approx(value, abs=tol)


def test_bootstrap_ci_is_scipys_bca_with_degenerate_cases_handled():
    from scipy import stats

    from agent.analyse.seed_stats import BOOTSTRAP, bootstrap_ci

    values = np.array([0.1, 0.5, 0.3, 0.2, 0.9])
    expected = stats.bootstrap((values,), np.mean, n_resamples=BOOTSTRAP, method="BCa",
                               rng=np.random.default_rng(0)).confidence_interval
    assert bootstrap_ci(values, np.random.default_rng(0)) == (expected.low, expected.high)
    assert bootstrap_ci(np.array([1.0, 1.0, 1.0]), np.random.default_rng(0)) == (1.0, 1.0)
    low, high = bootstrap_ci(np.array([0.9, 1.0, 1.0]), np.random.default_rng(0))
    assert 0.9 - 1e-12 <= low < high <= 1.0  # BCa undefined here: the percentile interval
