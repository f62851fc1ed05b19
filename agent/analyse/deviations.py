"""The deviations table of a report: every value an experiment uses that differs from
the paper's (or, where the paper is silent, from SB3's default or the scenario's first
decided default), with the reason its config gives; and the scenario values (action,
reward, limits, the leaders' braking) it is compared on."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from agent.config import PAPER, SB3_DEFAULTS, ExperimentConfig, flatten
from sumo_scenario.config import DRAWN_BY_TRAFFIC, EnvConfig
from sumo_scenario.scenario_files import BrakingProfile, leader_profiles

#: The scenario as first decided (specification §1), where the paper leaves it open:
#: the scripted leaders' braking profile (``leaders.*``, read from the route file with
#: the env's overrides), against which a calibrated scenario is listed.
SPEC_SCENARIO = {f"leaders.{k}": v for k, v in asdict(BrakingProfile()).items()}


def drawn_per_episode(env: EnvConfig) -> tuple[str, ...]:
    """The leaders' braking values this env draws per episode (none without a traffic draw)."""
    return DRAWN_BY_TRAFFIC if env.traffic is not None else ()


def scenario_values(env: EnvConfig) -> dict[str, Any]:
    """The action mode, the past masks, the critic's own values, the reward constants,
    the time limits and the leaders' braking values ``env`` uses (a value the leaders do
    not share is listed as their sorted list; one that a traffic draw sets per episode,
    as its range)."""
    profiles = list(leader_profiles(env).values())
    out: dict[str, Any] = {"env.action": env.action, "env.history": list(env.history),
                           "env.critic_state": env.critic_state,
                           **{f"env.reward.{k}": v for k, v in env.reward.model_dump().items()},
                           "env.limits.t_max": env.limits.t_max,
                           "env.limits.t_bound": env.limits.t_bound}
    drawn = drawn_per_episode(env)
    for key in SPEC_SCENARIO:
        name = key.removeprefix("leaders.")
        values = sorted({getattr(p, name) for p in profiles})
        if name in drawn:
            low, high = getattr(env.traffic, name)
            out[key] = f"drawn per episode from [{low:g}, {high:g}]"
        elif values:
            out[key] = values[0] if len(values) == 1 else values
    return out


def deviations(config: ExperimentConfig) -> list[dict[str, Any]]:
    """Every value that differs from the paper's (or, where the paper is silent, from
    SB3's default or the scenario's first decided defaults), with the reason the config gives."""
    env = config.env_config()
    flat = {**flatten(config.model_dump(mode="json"), keep=("env", "reasons")),
            **scenario_values(env)}
    drawn = drawn_per_episode(env)
    references = [(key, value, value) for key, value in PAPER.items()]
    references += [(key, value, f"not stated (SB3 default {value})")
                   for key, value in SB3_DEFAULTS.items()]
    references += [(key, value, f"not stated (decided default {value})")
                   for key, value in SPEC_SCENARIO.items()]
    rows = []
    for key, reference, shown in references:
        used = flat.get(key)
        if isinstance(reference, list):
            used = list(used)
        if used != reference:
            why = "env.traffic" if key.removeprefix("leaders.") in drawn else key
            rows.append({"key": key, "paper": shown, "used": used,
                         "reason": config.reasons.get(why, "(no reason given in the config)")})
    return rows
