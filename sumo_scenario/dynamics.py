"""The ego's action inertia and longitudinal model (specification §1–2)."""

from __future__ import annotations

from sumo_scenario.config import DynamicsConfig


def apply_inertia(action: float, previous: float, weight: float = 0.9) -> float:
    """Damp the agent's action ``ã`` with the previous applied action ``a_{t−1}``.

    ``a_t = w·ã`` if the signs differ, else ``w·ã + (1 − w)·a_{t−1}``; ``sign(0) = 0``.
    """
    if _sign(action) != _sign(previous):
        return weight * action
    return weight * action + (1.0 - weight) * previous


def _sign(x: float) -> int:
    return (x > 0) - (x < 0)


def split_action(applied: float) -> tuple[float, float]:
    """(throttle, brake) intensities in [0, 1] of an applied action in [−1, 1]."""
    return (applied, 0.0) if applied >= 0 else (0.0, -applied)


def next_speed(speed: float, throttle: float, brake: float, dt: float,
               config: DynamicsConfig) -> float:
    """The ego speed [m/s] after one step of ``dt`` [s].

    ``acc = throttle·a_max·(1 − (v/v_max)²) − brake·b_max``; ``v ← clip(v + acc·dt, 0, v_max)``.
    """
    acc = throttle * config.a_max * (1.0 - (speed / config.v_max) ** 2) - brake * config.b_max
    return min(max(speed + acc * dt, 0.0), config.v_max)


def pedals_for_acceleration(acc: float, speed: float,
                            config: DynamicsConfig) -> tuple[float, float]:
    """(throttle, brake) that would produce ``acc`` [m/s²] at ``speed`` (reference drivers)."""
    if acc >= 0:
        room = config.a_max * max(1.0 - (speed / config.v_max) ** 2, 1e-6)
        return min(acc / room, 1.0), 0.0
    return 0.0, min(-acc / config.b_max, 1.0)

