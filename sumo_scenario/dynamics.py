"""The ego's action inertia and longitudinal model (specification §1–2)."""

from __future__ import annotations

import numpy as np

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


def signed_action(action: np.ndarray, mode: str) -> float:
    """The agent's action as one signed value ``ã`` in [−1, 1] (throttle ≥ 0, brake < 0).

    ``signed``: the single value, clipped. ``pedals``: throttle and brake, each mapped
    from [−1, 1] to [0, 1]; the larger is applied (a tie applies the throttle).

    :raises ValueError: an action of the wrong shape, or not finite numbers
    """
    values = action if type(action) is np.ndarray and action.ndim == 1 else (
        _vector(action))
    if values.shape[0] != (1 if mode == "signed" else 2):
        raise ValueError(f"a {mode!r} action has shape ({action_size(mode)},), got "
                         f"{np.shape(action)}")
    first = float(values[0])
    if mode == "signed":
        if first - first != 0.0:  # NaN or ±inf
            raise ValueError(f"the action must be finite, got {values!r}")
        return min(max(first, -1.0), 1.0)
    second = float(values[1])
    if first - first != 0.0 or second - second != 0.0:
        raise ValueError(f"the action must be finite, got {values!r}")
    throttle = min(max((first + 1.0) / 2.0, 0.0), 1.0)
    brake = min(max((second + 1.0) / 2.0, 0.0), 1.0)
    return throttle if throttle >= brake else -brake


def _vector(action) -> np.ndarray:
    """``action`` as a 1-D float array (a list or a 1-D array of another type)."""
    try:
        values = np.asarray(action, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"the action must be numbers, got {action!r}") from None
    if values.ndim != 1:
        raise ValueError(f"the action must be one-dimensional, got shape {values.shape}")
    return values


def encode_action(signed: float, mode: str) -> np.ndarray:
    """The action that :func:`signed_action` reads as ``signed`` rounded to float32 (for
    scripted drivers): both modes then apply exactly the same value."""
    rounded = np.array([signed], dtype=np.float32)
    if mode == "signed":
        return rounded
    throttle, brake = split_action(float(rounded[0]))
    return np.array([2.0 * throttle - 1.0, 2.0 * brake - 1.0])  # float64: exact


def action_size(mode: str) -> int:
    """Values in the action of ``mode``."""
    return 1 if mode == "signed" else 2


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

