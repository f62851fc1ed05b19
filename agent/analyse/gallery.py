"""The report's gallery: for each agent, the frame of its first collision with f1 hidden.

The test stage kept the last step of that episode (``test/gallery/NAME.npz``, see
:func:`agent.evaluate.testing.first_collision`); the gallery draws it, no episode is run
again. The frame is the one the episode's video ends on; the caption gives the command
that renders the whole video.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from agent.config import ExperimentConfig
from agent.evaluate.testing import first_collision, test_env_config
from agent.evaluate.watch import case_title
from agent.run_folder import StudyFolder


def collision_frame(snapshot: Path, experiment: ExperimentConfig, row: pd.Series,
                    output: Path) -> None:
    """Draw the saved snapshot of the episode in ``row`` (a test table row) as PNG."""
    import dataclasses

    from PIL import Image

    from sumo_scenario.render import FrameRenderer, load_snapshot
    from sumo_scenario.scenario_files import load_scenario

    env = test_env_config(experiment, row["case"])
    title = (f"{experiment.name}   {case_title(row['case'])}   test episode "
             f"{int(row['episode'])} (seed {int(row['seed'])})   collision at step "
             f"{int(row['steps'])}")
    frame = dataclasses.replace(load_snapshot(snapshot), title=title)
    picture = FrameRenderer(load_scenario(env.sumo).net_file).draw(frame)
    output.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(picture).save(output)


def gallery_section(root: Path, experiments: list[ExperimentConfig],
                    episodes: pd.DataFrame) -> list[str]:
    """Markdown: one frame per agent at its first collision with f1 hidden."""
    folder = StudyFolder(root)
    lines = ["## Gallery: the first collision with f1 hidden", ""]
    for exp in experiments:
        row = first_collision(episodes, exp.name)
        if row is None:
            lines += [f"- {exp.name}: no collision on a case with f1 hidden.", ""]
            continue
        command = (f"`pudrive watch {root} --experiment {exp.name} --case {row['case']} "
                   f"--episode {int(row['episode'])}`")
        snapshot = folder.gallery_frame(exp.name)
        if not snapshot.is_file():
            lines += [f"- {exp.name}: first collision in test episode {int(row['episode'])} "
                      f"of case {row['case']} (its last step was not kept by this run's "
                      f"test; video: {command}).", ""]
            continue
        path = folder.figures / f"collision_{exp.name}.png"
        collision_frame(snapshot, exp, row, path)
        lines += [f"**{exp.name}**, case {row['case']}, test episode {int(row['episode'])}: "
                  f"collides with {row.get('collision_with') or 'a vehicle'} at step "
                  f"{int(row['steps'])}. Video: {command}", "",
                  f"![{exp.name}'s first collision](figures/{path.name})", ""]
    return lines
