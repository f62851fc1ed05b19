"""Reward and termination (specification §6)."""

from __future__ import annotations

from sumo_scenario.config import LimitsConfig, RewardConfig

SUCCESS, COLLISION, TIMEOUT, STUCK = "success", "collision", "timeout", "stuck"
FAILURES = (COLLISION, TIMEOUT, STUCK)


def progress_reward(t: int, v_mom: float, config: RewardConfig, limits: LimitsConfig) -> float:
    """``(β + β̃·(1 − t/t_max))·v_mom`` for 1-based step ``t`` and ``v_mom`` [m/step]."""
    return (config.beta + config.beta_tilde * (1.0 - t / limits.t_max)) * v_mom


def outcome(t: int, travelled: float, collided: bool, limits: LimitsConfig) -> str | None:
    """The episode's outcome after 1-based step ``t``, or None while it runs.

    A collision is checked first, then success (``travelled`` [m] ≥ the route length),
    then the time limit, then whether the ego is stuck at ``t ≥ t_bound``.
    """
    if collided:
        return COLLISION
    if travelled >= limits.route_length:
        return SUCCESS
    if t >= limits.t_max:
        return TIMEOUT
    if t >= limits.t_bound and travelled < limits.min_progress:
        return STUCK
    return None


def reward_terms(t: int, v_mom: float, result: str | None, config: RewardConfig,
                 limits: LimitsConfig) -> dict[str, float]:
    """The named reward terms of one step; the reward is their sum.

    On the final step the sparse term replaces the progress term, as in the paper's
    case definition.
    """
    if result == SUCCESS:
        return {"progress": 0.0, "success": config.alpha_tilde, "failure": 0.0}
    if result in FAILURES:
        return {"progress": 0.0, "success": 0.0, "failure": -config.alpha}
    return {"progress": progress_reward(t, v_mom, config, limits), "success": 0.0, "failure": 0.0}
