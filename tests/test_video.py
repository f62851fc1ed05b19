"""Videos of episodes: the frames decode at their size, hidden vehicles are drawn as
outlines, the video's episode is the test table's, and Gymnasium's RecordVideo works."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agent.config import load_study
from agent.evaluate.testing import DRIVER, driver_env_config, run_job
from agent.evaluate.testing import TestJob as Job
from agent.run.study import save_run_info
from sumo_scenario.render import FRAME_SIZE, ROLE_COLOURS
from tests.runs import CONFIGS, pudrive


@pytest.fixture
def run_folder(tmp_path) -> Path:
    """A study run folder (configs only): enough for the reference drivers' videos."""
    study_file = tmp_path / "study.yaml"
    study_file.write_text(f"output: {tmp_path / 'run'}\nexperiments: [{CONFIGS / 'exp1.yaml'}]\n"
                          "test: {episodes: 2, cases: [a, e]}\n"
                          "overrides: {env: {limits: {t_max: 400, t_bound: 300}}}\n")
    study, experiments = load_study(study_file)
    save_run_info(study.output, study, experiments, ["pudrive", "study"])
    return study.output


def decoded(path: Path) -> tuple[tuple[int, int], int]:
    import imageio_ffmpeg

    frames = imageio_ffmpeg.read_frames(str(path))
    meta = next(frames)
    return tuple(meta["size"]), sum(1 for _ in frames)


def test_video_shows_the_test_tables_episode(run_folder, tmp_path):
    from agent.evaluate.watch import choose, record
    from agent.run_folder import load_resolved

    study, experiments = load_resolved(run_folder)
    episode = choose(run_folder, study, experiments, "idm_mask", "a", 1, None)
    every = 25
    video = record(episode, tmp_path / "v.mp4", every=every, fps=10)
    assert video.frames == video.steps // every + 1
    assert decoded(video.path) == (FRAME_SIZE, video.frames)
    # the same episode through the test protocol: the same end at the same step
    job = Job("idm_mask", f"{DRIVER}idm_mask", "a", driver_env_config(experiments, "a"),
                  (study.test.seed + 1,), 1, 0)
    (row,), _, _ = run_job(job)
    assert (row["steps"], row["outcome"]) == (video.steps, video.outcome)


def test_watch_command_writes_a_gif(run_folder):
    out = run_folder / "clip.gif"
    done = pudrive("watch", str(run_folder), "--experiment", "idm_true", "--case", "e",
                   "--every", "100", "--output", str(out))
    assert done.returncode == 0, done.stderr[-2000:]
    from PIL import Image

    with Image.open(out) as image:
        assert image.size == FRAME_SIZE
        steps = int(done.stdout.split(" after ")[1].split()[0])
        assert image.n_frames == steps // 100 + 1
    bad = pudrive("watch", str(run_folder), "--experiment", "exp9")
    assert bad.returncode == 2 and "no experiment 'exp9'" in bad.stderr


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)])


@pytest.mark.parametrize(("case", "filled"), [("e", True), ("a", False)])
def test_hidden_vehicles_are_outlines_visible_ones_filled(make_env, case, filled):
    env = make_env({"perception": case}, render_mode="rgb_array")
    env.reset(seed=3)
    frame = env.render()
    assert frame.shape == (FRAME_SIZE[1], FRAME_SIZE[0], 3)
    x, y = env._renderer.pixels["f1"]
    centre = frame[round(y), round(x)].astype(int)
    leader = _rgb(ROLE_COLOURS["leader"])
    assert (np.abs(centre - leader).max() <= 10) == filled
    ego_x, ego_y = env._renderer.pixels["ego"]
    ego = frame[round(ego_y), round(ego_x)].astype(int)
    assert np.abs(ego - _rgb(ROLE_COLOURS["ego"])).max() <= 10  # the ego is always drawn


def test_record_video_wrapper_writes_a_decodable_video(tmp_path):
    import gymnasium as gym

    import sumo_scenario

    env = gym.make(sumo_scenario.ENV_ID, render_mode="rgb_array",
                   config={"perception": "c", "limits": {"t_max": 12, "t_bound": 12}})
    env = gym.wrappers.RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda _: True,
                                   disable_logger=True)
    env.reset(seed=1)
    steps = 0
    while True:
        _, _, terminated, truncated, _ = env.step(np.array([0.3], dtype=np.float32))
        steps += 1
        if terminated or truncated:
            break
    env.close()
    (video,) = (tmp_path / "videos").glob("*.mp4")
    size, frames = decoded(video)
    assert size == FRAME_SIZE and frames == steps + 1


def test_watch_plays_in_real_time_and_writes_a_still(run_folder):
    from PIL import Image

    gif = run_folder / "real.gif"
    done = pudrive("watch", str(run_folder), "--experiment", "idm_true", "--case", "mpc",
                   "--every", "20", "--output", str(gif))
    assert done.returncode == 0, done.stderr[-2000:]
    assert "at 1 fps: real time" in done.stdout  # 1 / (20 x 0.05 s)
    with Image.open(gif) as image:
        assert image.info["duration"] == 1000
    still = run_folder / "frame.png"
    done = pudrive("watch", str(run_folder), "--experiment", "idm_true", "--case", "mpc",
                   "--still", "37", "--output", str(still))
    assert done.returncode == 0, done.stderr[-2000:]
    assert "step 37" in done.stdout and "MPC" in done.stdout
    with Image.open(still) as image:
        assert image.size == FRAME_SIZE


def test_a_kept_snapshot_draws_the_frame_the_episode_ended_on(run_folder, tmp_path):
    """The gallery's frames come from the test stage's saved snapshot: saved and loaded,
    it draws the very frame of the episode's last step, without running it again."""
    import dataclasses

    from agent.run_folder import load_resolved
    from sumo_scenario.render import FrameRenderer, load_snapshot, save_snapshot
    from sumo_scenario.scenario_files import load_scenario

    study, experiments = load_resolved(run_folder)
    job = Job("idm_mask", f"{DRIVER}idm_mask", "a", driver_env_config(experiments, "a"),
              (study.test.seed + 1,), 1, 0, frame=True)
    (row,), _, snapshot = run_job(job)
    assert row["outcome"] == "collision" and snapshot is not None
    assert len(snapshot.time) == row["steps"] + 1  # the strip chart: the start and every step
    save_snapshot(snapshot, tmp_path / "frame.npz")
    loaded = load_snapshot(tmp_path / "frame.npz")
    for field in dataclasses.fields(snapshot):
        mine, theirs = getattr(snapshot, field.name), getattr(loaded, field.name)
        assert np.array_equal(np.asarray(mine), np.asarray(theirs)), field.name
        assert type(mine) is type(theirs) or isinstance(mine, np.ndarray), field.name

    sumo = driver_env_config(experiments, "a").sumo
    renderer = FrameRenderer(load_scenario(sumo).net_file)
    assert np.array_equal(renderer.draw(loaded), renderer.draw(snapshot))
    # a cut file (a full disk, a lost copy) is one clear error naming it
    from sumo_scenario.errors import UserError

    whole = (tmp_path / "frame.npz").read_bytes()
    (tmp_path / "frame.npz").write_bytes(whole[: len(whole) // 2])
    with pytest.raises(UserError, match=r"frame\.npz: not a readable snapshot"):
        load_snapshot(tmp_path / "frame.npz")
