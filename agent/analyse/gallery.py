"""The report's gallery: for each agent, the frame of its first collision with f1 hidden.

The episode is replayed from the test table's seed with the agent's model (episodes are
deterministic), and the frame at its last step is the one the video of that episode
ends on; the caption gives the command that renders the whole video.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from agent.config import ExperimentConfig, StudyConfig
from agent.run_folder import StudyFolder

HIDDEN_F1 = ("a", "c", "d")  # the cases that remove f1


def first_collision(episodes: pd.DataFrame, name: str) -> pd.Series | None:
    """The agent's first collision on a case with f1 hidden (a, then c, then d)."""
    mine = episodes[(episodes["experiment"] == name) & (episodes["outcome"] == "collision")]
    for case in HIDDEN_F1:
        rows = mine[mine["case"] == case].sort_values("episode")
        if not rows.empty:
            return rows.iloc[0]
    return None


def collision_frame(root: Path, study: StudyConfig, experiments: list[ExperimentConfig],
                    name: str, case: str, number: int, output: Path) -> int:
    """Replay the test episode and save its last frame as PNG; returns its step."""
    import gymnasium as gym
    from PIL import Image

    import sumo_scenario
    from agent.evaluate.episodes import run_episode
    from agent.evaluate.testing import load_policy
    from agent.evaluate.watch import choose

    episode = choose(root, study, experiments, name, case, number, None)
    env = gym.make(sumo_scenario.ENV_ID, config=episode.config, render_mode="rgb_array")
    try:
        policy = load_policy(episode.model, env.unwrapped.config, episode.evaluation)
        metrics = run_episode(env, policy, episode.seed).metrics
        picture = env.unwrapped.frame(f"{episode.title}   {metrics['outcome']} at step "
                                      f"{metrics['steps']}")
    finally:
        env.close()
    output.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(picture).save(output)
    return int(metrics["steps"])


def gallery_section(root: Path, study: StudyConfig, experiments: list[ExperimentConfig],
                    episodes: pd.DataFrame) -> list[str]:
    """Markdown: one frame per agent at its first collision with f1 hidden."""
    lines = ["## Gallery: the first collision with f1 hidden", ""]
    for exp in experiments:
        row = first_collision(episodes, exp.name)
        command = (f"`pudrive watch {root} --experiment {exp.name} --case {row['case']} "
                   f"--episode {int(row['episode'])}`" if row is not None else "")
        if row is None:
            lines += [f"- {exp.name}: no collision on a case with f1 hidden.", ""]
            continue
        if not StudyFolder(root).experiment(exp.name).model.is_file():
            lines += [f"- {exp.name}: first collision in test episode {int(row['episode'])} "
                      f"of case {row['case']} (no model here to draw it; video: {command}).",
                      ""]
            continue
        path = StudyFolder(root).figures / f"collision_{exp.name}.png"
        step = collision_frame(root, study, experiments, exp.name, row["case"],
                               int(row["episode"]), path)
        lines += [f"**{exp.name}**, case {row['case']}, test episode {int(row['episode'])}: "
                  f"collides with {row.get('collision_with') or 'a vehicle'} at step {step}. "
                  f"Video: {command}", "",
                  f"![{exp.name}'s first collision](figures/{path.name})", ""]
    return lines
