"""A stored trace of the env (observations, rewards, info) that any rewrite of the step
must reproduce exactly. Regenerate only for a change meant to alter episodes:

    python -m tests.reference_trace      # writes tests/data/reference_trace.npz
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

PATH = Path(__file__).parent / "data" / "reference_trace.npz"
STEPS = 400
#: (name, env config, episode seed): informed MPC with the shipped traffic, a fixed case
#: with oncoming traffic, the pedal action on the blind control, and dense traffic.
EPISODES = (
    ("mpc", {"condition": 3}, 11),
    ("oncoming_c", {"perception": "c", "sumo": {"route_files": ["ONCOMING"]}}, 12),
    ("pedals_blind", {"perception": "blind", "action": "pedals"}, 13),
    ("dense_mpc", {"condition": 2, "sumo": {"route_files": ["DENSE"]}}, 14),
)
INFO_NUMBERS = ("step", "time", "throttle", "brake", "travelled", "gap", "centre_distance",
                "speed", "front_in_reach")
INFO_TEXT = ("case", "reported_case")


def _config(config: dict) -> dict:
    from sumo_scenario.paths import DATA_DIR

    files = {"ONCOMING": str(DATA_DIR / "oncoming.rou.xml"),
             "DENSE": str(DATA_DIR / "dense.rou.xml")}
    sumo = config.get("sumo")
    if sumo is None:
        return config
    return {**config, "sumo": {"route_files": [files[f] for f in sumo["route_files"]]}}


def _action(t: int, size: int) -> np.ndarray:
    """A fixed, varied action sequence: throttle, coast and brake phases."""
    signed = 0.6 * np.sin(t / 23.0) + 0.2 * np.sin(t / 5.0)
    if size == 1:
        return np.array([signed], dtype=np.float32)
    return np.array([np.sin(t / 23.0), np.sin(t / 17.0 + 1.0)], dtype=np.float32)


def record() -> dict[str, np.ndarray]:
    """Run the reference episodes; arrays keyed ``NAME/field``."""
    from sumo_scenario.env import UncertainPerceptionEnv

    out: dict[str, np.ndarray] = {}
    for name, config, seed in EPISODES:
        env = UncertainPerceptionEnv(_config(config))
        try:
            obs, info = env.reset(seed=seed)
            rows = {"obs": [obs], "reward": [], "done": []}
            infos = [info]
            for t in range(STEPS):
                obs, reward, terminated, truncated, info = env.step(
                    _action(t, env.action_space.shape[0]))
                rows["obs"].append(obs)
                rows["reward"].append(reward)
                rows["done"].append(terminated or truncated)
                infos.append(info)
                if terminated or truncated:
                    obs, info = env.reset(seed=seed + 1000 + t)
                    rows["obs"].append(obs)
                    infos.append(info)
        finally:
            env.close()
        out[f"{name}/obs"] = np.array(rows["obs"], dtype=np.float32)
        out[f"{name}/reward"] = np.array(rows["reward"], dtype=np.float64)
        out[f"{name}/done"] = np.array(rows["done"], dtype=bool)
        for key in INFO_NUMBERS:
            out[f"{name}/{key}"] = np.array([float(i[key]) for i in infos])
        for key in INFO_TEXT:
            out[f"{name}/{key}"] = np.array([i[key] for i in infos])
    return out


if __name__ == "__main__":
    PATH.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(PATH, **record())
    print(f"wrote {PATH}")
