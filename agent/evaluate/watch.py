"""Watch one test episode: a video (MP4 through imageio-ffmpeg, or GIF) of the road view,
the masks and a strip chart, or, with ``gui``, the episode in ``sumo-gui``.

The episode is the test protocol's: the same env config, episode seed and so MPC
schedule, so the video shows a row of the test table.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from agent.config import ExperimentConfig, StudyConfig
from agent.evaluate.testing import (
    chosen_speed,
    driver_env_config,
    driver_model,
    load_policy,
    test_env_config,
)
from agent.run_folder import StudyFolder
from agent.tables import atomic_write, read_table, with_suffix
from agent.yardsticks import BY_NAME
from sumo_scenario.cases import BY_LETTER, CONDITION4, MPC, label
from sumo_scenario.config import CONDITIONS, EnvConfig
from sumo_scenario.errors import UserError

DRIVERS = tuple(BY_NAME)


@dataclass(frozen=True)
class Episode:
    """The episode a video shows."""

    name: str  # experiment or reference driver
    case: str
    number: int | None  # the test episode number (None: a seed given directly)
    seed: int
    config: EnvConfig
    model: str  # a model path or driver:NAME
    evaluation: str = "deterministic"  # how a model acts (ExperimentConfig.evaluation)

    @property
    def title(self) -> str:
        which = f"test episode {self.number}" if self.number is not None else "episode"
        case = case_title(self.case)
        return f"{self.name}   {case}   {which} (seed {self.seed})"


def case_title(case: str) -> str:
    """How a video's title names its case: ``case mpc (MPC): cases a-e switched at
    random, schedule in the strip chart``."""
    row = BY_LETTER.get(case)
    text = f"case {label(case)}" + (f": {row.label}" if row else "")
    return text + (", schedule in the strip chart" if case == MPC else "")


def real_time_fps(config: EnvConfig, every: int) -> float:
    """The frame rate at which a video with a frame every ``every`` steps plays in real
    time: 1 / (every × step length)."""
    return 1.0 / (every * config.sumo.step_length)


@dataclass(frozen=True)
class Video:
    path: Path | None  # None: shown in sumo-gui
    frames: int
    steps: int
    outcome: str


def has_display() -> bool:
    from sumo_scenario.paths import sumo_binary

    gui = sumo_binary("sumo-gui")
    return bool(os.environ.get("DISPLAY")) and bool(Path(gui).exists() or shutil.which(gui))


def searched_speed(root: Path) -> float:
    """``blind_best``'s speed [m/s] as the run's search chose it."""
    table = StudyFolder(root).blind_search
    if not with_suffix(table, ".parquet").is_file():
        raise UserError("this run has no blind_best search; run the study's test first",
                        root, "experiment")
    return chosen_speed(read_table(table))


def choose(root: Path, study: StudyConfig, experiments: list[ExperimentConfig],
           name: str | None, case: str, number: int, seed: int | None) -> Episode:
    """The test episode ``number`` (or the episode ``seed``) of ``name`` on ``case``."""
    by_name = {e.name: e for e in experiments}
    name = name or next((e.name for e in experiments if e.condition == 3), experiments[0].name)
    evaluation = "deterministic"
    if name in DRIVERS:
        model = driver_model(name, searched_speed(root) if BY_NAME[name].searched else None)
        config = driver_env_config(experiments, case, name)
        if case == CONDITION4:
            raise UserError("condition 4 tests the informed agent, not a driver", root, "case")
    elif name in by_name:
        exp = by_name[name]
        if case == CONDITION4 and not CONDITIONS[exp.condition][1]:
            raise UserError(f"condition 4 tests an informed agent; {name} is not one", root,
                            "case")
        model = str(StudyFolder(root).experiment(name).model)
        config = test_env_config(exp, case)
        evaluation = exp.evaluation
        if not Path(model).is_file():
            raise UserError(f"no trained model for {name}; run the study first", root)
    else:
        raise UserError(f"no experiment {name!r}; have {', '.join([*by_name, *DRIVERS])}",
                        root, "experiment")
    if seed is not None and not 0 <= seed < 2**31:
        raise UserError(f"an episode seed is in [0, 2**31), got {seed}", root, "--seed")
    if seed is None and not 0 <= number < 2**31 - study.test.seed:
        raise UserError(f"a test episode number is in [0, {2**31 - study.test.seed}) (its "
                        f"seed, {study.test.seed} + the number, in [0, 2**31)), got {number}",
                        root, "--episode")
    chosen = study.test.seed + number if seed is None else seed
    return Episode(name, case, None if seed is not None else number, chosen, config, model,
                   evaluation)


def record(episode: Episode, output: Path, every: int = 4, fps: float | None = None,
           gui: bool = False, still: int | None = None) -> Video:
    """Drive ``episode``; write a frame every ``every`` steps (and at step 0) as MP4 (or
    GIF when ``output`` ends in .gif) at ``fps`` (None: real time), or show it in
    sumo-gui; with ``still``, write only the frame of that step as a PNG (the episode
    stops there)."""
    fps = fps or real_time_fps(episode.config, every)
    from agent.envs import make_env
    from agent.evaluate.episodes import run_episode
    from agent.learners.policies import configure_torch

    configure_torch()
    config = episode.config
    if gui:
        config = config.model_copy(update={"sumo": config.sumo.model_copy(
            update={"backend": "traci", "gui": True})})
    env = make_env(config, render_mode=None if gui else "rgb_array")
    policy = load_policy(episode.model, env.unwrapped.config, episode.evaluation)
    try:
        if gui:
            result = run_episode(env, policy, episode.seed)
            return Video(None, 0, result.metrics["steps"], result.metrics["outcome"])
        frames, info = _frames(env, policy, episode, every, still)
    finally:
        env.close()
    if still is not None:
        write_still(frames[-1], output)
        return Video(output, 1, info["step"], info["outcome"] or "running")
    write_video(frames, output, fps)
    return Video(output, len(frames), info["step"], info["outcome"])


def _frames(env, policy, episode: Episode, every: int, still: int | None = None,
            ) -> tuple[list[np.ndarray], dict]:
    """The kept frames and the last info; with ``still``, stop at that step."""
    unwrapped = env.unwrapped
    obs, info = env.reset(seed=episode.seed)
    if hasattr(policy, "reset"):
        policy.reset(episode.seed)
    frames = [unwrapped.frame(episode.title)]
    bar = tqdm(desc=f"render {episode.name} {episode.case}", unit="step", dynamic_ncols=True)
    while still is None or info["step"] < still:
        obs, _, terminated, truncated, info = env.step(policy(obs, info))
        bar.update(1)
        if info["step"] % every == 0 or info["step"] == still:
            frames.append(unwrapped.frame(episode.title))
        if terminated or truncated:
            break
    bar.close()
    if still is not None and info["step"] != still:
        raise UserError(f"the episode ended at step {info['step']}, before step {still}",
                        key="--still")
    return frames, info


def write_still(frame: np.ndarray, path: Path) -> None:
    """One frame as a PNG, written atomically."""
    from PIL import Image

    atomic_write(path, lambda tmp: Image.fromarray(frame).save(tmp, format="PNG"))


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> None:
    """MP4 (H.264, yuv420p) or, for a .gif path, an animated GIF; written atomically."""
    if not frames:
        raise RuntimeError("the episode produced no frame")
    if path.suffix.lower() == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]

        def gif(tmp: Path) -> None:
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=int(1000 / fps), loop=0)

        atomic_write(path, gif)
        return
    import imageio_ffmpeg

    height, width = frames[0].shape[:2]

    def mp4(tmp: Path) -> None:
        writer = imageio_ffmpeg.write_frames(str(tmp), (width, height), fps=fps,
                                             codec="libx264", pix_fmt_out="yuv420p",
                                             output_params=["-f", "mp4"], quality=7,
                                             macro_block_size=16)
        writer.send(None)
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
        writer.close()

    atomic_write(path, mp4)


def default_output(root: Path, episode: Episode, fmt: str) -> Path:
    number = f"ep{episode.number}" if episode.number is not None else f"seed{episode.seed}"
    return StudyFolder(root).videos / f"{episode.name}_{episode.case}_{number}.{fmt}"
