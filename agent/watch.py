"""Watch a trained agent drive: in ``sumo-gui`` when a display is present, else as a GIF
of the mask (true and perceived side by side) with the speed and the gap written on."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from agent.config import ExperimentConfig
from agent.evaluation import model_policy
from agent.tables import atomic_write
from agent.testing import test_env_config

FRAME_EVERY = 4  # record every 4th step: 5 frames per simulated second at 20 Hz


def has_display() -> bool:
    from sumo_scenario.paths import sumo_binary

    gui = sumo_binary("sumo-gui")
    return bool(os.environ.get("DISPLAY")) and (Path(gui).exists() or shutil.which(gui))


def watch(root: Path, experiment: ExperimentConfig, case: str, seed: int,
          output: Path | None, gui: bool | None = None) -> Path | None:
    """Drive one episode of ``experiment``'s chosen model on ``case``.

    :return: the GIF written, or None when the episode was shown in sumo-gui
    """
    import gymnasium as gym
    from stable_baselines3 import PPO

    import sumo_scenario
    from agent.policy import configure_torch

    configure_torch()
    model = PPO.load(root / experiment.name / "model.zip", device="cpu")
    config = test_env_config(experiment, case)
    show = has_display() if gui is None else gui
    if show:
        config = {**config, "sumo": {**config.get("sumo", {}), "backend": "traci", "gui": True}}
    env = gym.make(sumo_scenario.ENV_ID, config=config,
                   render_mode=None if show else "rgb_array")
    policy = model_policy(model)
    frames = []
    try:
        obs, info = env.reset(seed=seed)
        while True:
            if not show and info["step"] % FRAME_EVERY == 0:
                frames.append(annotate(env.render(), info))
            obs, _, terminated, truncated, info = env.step(policy(obs, info))
            if terminated or truncated:
                break
    finally:
        env.close()
    if show:
        return None
    if not frames:
        raise RuntimeError("the episode produced no frame")
    path = output or root / "videos" / f"{experiment.name}_{case}_{seed}.gif"
    write_gif(frames, path, info["outcome"])
    return path


def annotate(picture: np.ndarray, info: dict) -> np.ndarray:
    """The render with a text band: step, case, speed, gap, throttle and brake."""
    from PIL import Image, ImageDraw

    band = 46
    canvas = Image.new("RGB", (max(picture.shape[1], 190), picture.shape[0] + band), "white")
    canvas.paste(Image.fromarray(picture), (0, band))
    draw = ImageDraw.Draw(canvas)
    gap = "–" if np.isnan(info["gap"]) else f"{info['gap']:.1f} m"
    draw.text((3, 2), f"t {info['step']}  case {info['case']}", fill="black")
    draw.text((3, 16), f"v {info['speed']:.1f} m/s  gap {gap}", fill="black")
    draw.text((3, 30), f"thr {info['throttle']:.2f}  brk {info['brake']:.2f}", fill="black")
    return np.asarray(canvas)


def write_gif(frames: list[np.ndarray], path: Path, outcome: str) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]

    def write(tmp: Path) -> None:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(1000 * FRAME_EVERY / 20), loop=0,
                       comment=f"outcome: {outcome}".encode())

    atomic_write(path, write)
