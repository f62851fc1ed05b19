"""Whole-program tests: the real ``pudrive`` CLI as a subprocess, on tiny budgets."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from agent.yardsticks import NAMES
from tests.runs import CONFIGS, ROOT, kill_when, one_line, pudrive, read_state, tiny_study


def test_smoke_study_end_to_end(tmp_path):
    out = tmp_path / "smoke"
    done = pudrive("study", str(CONFIGS / "smoke.yaml"), "--set", f"output={out}")
    assert done.returncode == 0, done.stderr[-3000:]
    assert "report:" in done.stdout
    report = (out / "report.md").read_text()
    assert report.splitlines()[2].startswith("> **Not a result.** A smoke run: 2,048 training")
    for figure in ("reward_progression", "boxplots", "front_distance", "mpc_episode",
                   "outcomes"):
        assert (out / "figures" / f"{figure}.png").stat().st_size > 1000
        assert f"figures/{figure}.png" in report
    for hypothesis in ("H1", "H2", "H3", "H4", "H5", "H6"):
        assert f"| {hypothesis} |" in report
    # each deviation once, for all experiments, with the reason of the value used
    assert report.count("`ppo.n_epochs`") == 1
    assert "| all | `ppo.n_epochs` | not stated (SB3 default 10) | 2 | A smoke run's" in report
    # the gallery: each agent's first collision with f1 hidden, drawn, or said to be none
    gallery = report[report.index("## Gallery"):report.index("## The paper's findings")]
    for name in ("exp1", "exp2", "exp3"):
        drawn = f"figures/collision_{name}.png"
        assert (drawn in gallery and (out / drawn).stat().st_size > 10_000) or \
            f"- {name}: no collision on a case with f1 hidden." in gallery
    episodes = pd.read_parquet(out / "test" / "episodes.parquet")
    # (3 models + 4 scripted drivers) × 7 cases (a–e, MPC, blind) × 2 episodes, plus
    # condition 4 for the informed model
    assert len(episodes) == 7 * 7 * 2 + 2
    # what seeing and being told are worth comes first, every scripted driver in it
    sections = [line for line in report.splitlines() if line.startswith("## ")]
    assert sections[0] == "## What seeing and being told are worth"
    worth = report[report.index(sections[0]):report.index(sections[1])]
    for row in ("| scripted value of perception | idm_mask on e | blind_best on e |",
                "| scripted value of information | idm_informed on mpc |",
                "| agent's value of perception | exp1 on e | exp1 on blind |",
                "| agent's value of information | exp3 on mpc | exp2 on mpc |"):
        assert row in worth, worth
    assert "`blind_best` holds **" in worth
    assert set(pd.read_parquet(out / "test" / "blind_search.parquet")["speed"]) == {1, 2, 4}
    # how training went: quarters, collapse flag and criterion 3 with the final policy,
    # which is tested beside the chosen one on each experiment's training case
    training = report[report.index("## How training went"):report.index("## What was run")]
    for name, case, driver in (("exp1", "e", "idm_mask"), ("exp3", "mpc", "idm_informed")):
        assert f"| {name} | {case} | `{driver}` | " in training
        assert (out / name / "final.zip").is_file() and (out / name / "updates.csv").is_file()
    assert "final policy's success" in training and "| collapsed |" in training
    critic = training[training.index("How much of the returns the critic explains"):]
    assert all(f"\n| {name} | " in critic for name in ("exp1", "exp2", "exp3"))
    final = pd.read_parquet(out / "test" / "final_policy.parquet")
    assert set(final.groupby(["experiment", "case", "policy"]).size().index) == {
        (name, case, policy) for name, case in (("exp1", "e"), ("exp2", "mpc"), ("exp3", "mpc"))
        for policy in ("chosen", "final")}
    # the blind control's table comes first, one row per agent and driver
    first = report.index("## The value of perception")
    assert first < report.index("## What was run")
    for name in ("exp1", "exp2", "exp3", "idm_true", "idm_mask"):
        assert f"\n| {name} | " in report[first:report.index("## What was run")]
    assert set(NAMES) <= set(episodes["experiment"])
    assert set(episodes.groupby(["experiment", "case"]).size()) == {2}
    assert (out / "test" / "episodes.csv").is_file()
    traces = pd.read_parquet(out / "test" / "traces.parquet")
    assert set(traces["episode"]) == {0}
    for name in ("exp1", "exp2", "exp3"):
        assert (out / name / "model.zip").is_file()
        assert len(pd.read_parquet(out / name / "train_episodes.parquet")) > 0
        assert len(pd.read_parquet(out / name / "validation.parquet")) > 0
        assert any((out / name / "tensorboard").rglob("events.out.tfevents.*"))
    for saved in ("config.yaml", "command.txt", "versions.json"):
        assert (out / saved).is_file()
    from agent.provenance import commit, processor

    provenance = json.loads((out / "versions.json").read_text())
    assert (provenance["processor"], provenance["commit"]) == (processor(), commit())
    # every agent on e, MPC and blind both ways; the two ways are different policies
    both = pd.read_parquet(out / "test" / "both_ways.parquet")
    assert set(both.groupby(["experiment", "case", "evaluation"]).size()) == {2}
    assert set(both["experiment"]) == {"exp1", "exp2", "exp3"}
    assert set(both["case"]) == {"e", "mpc", "blind"}
    assert set(both["evaluation"]) == {"deterministic", "sampled"}
    speeds = both.pivot_table(index=["experiment", "case", "episode"], columns="evaluation",
                              values="mean_speed")
    assert (speeds["deterministic"] != speeds["sampled"]).any()
    redundancy = pd.read_parquet(out / "redundancy" / "redundancy.parquet")
    assert set(redundancy["driver"]) == {"idm_true", "exp1", "exp2", "exp3"}
    assert set(redundancy["target"]) == {"case", "f1_hidden"}
    assert set(redundancy["features"]) == {"observation", "masks"}
    assert "| idm_true | masks | f1 hidden |" in report
    assert report.index("## The value of information") < report.index(
        "## How redundant is the information?") < report.index("## The value of perception")
    controls = pd.read_parquet(out / "test" / "information_controls.parquet")
    assert set(controls["experiment"]) == {"exp3"}
    assert set(controls.groupby("told").size()) == {2}
    assert set(controls["told"]) == {"truth", "zeros", "random"}
    section = report[report.index("## Tested as trained"):report.index("## What was run")]
    assert "| success det. | success sampled |" in section
    for name in ("exp1", "exp2", "exp3"):
        assert f"\n| {name} | e |" in section and f"\n| {name} | mpc |" in section
    # a video of one test episode of the informed agent
    gif = out / "watch.gif"
    watched = pudrive("watch", str(out), "--case", "c", "--every", "10", "--output", str(gif))
    assert watched.returncode == 0, watched.stderr[-2000:]
    from PIL import Image

    steps = int(watched.stdout.split(" after ")[1].split()[0])
    with Image.open(gif) as image:
        assert image.n_frames == steps // 10 + 1
    # the report draws its gallery from the test's saved snapshots: the same frames
    # without the models (no episode is run again)
    frames = {p.name: p.read_bytes() for p in (out / "figures").glob("collision_*.png")}
    assert frames, "no agent collided with f1 hidden: the gallery is not exercised"
    for name in ("exp1", "exp2", "exp3"):
        (out / name / "model.zip").rename(out / name / "moved.zip")
        (out / "figures" / f"collision_{name}.png").unlink(missing_ok=True)
    redone = pudrive("report", str(out))
    assert redone.returncode == 0, redone.stderr[-2000:]
    assert {p.name: p.read_bytes() for p in (out / "figures").glob("collision_*.png")} == frames


def test_killed_training_resumes_from_its_checkpoint(tmp_path):
    out = tmp_path / "run"
    args = ["train", str(CONFIGS / "exp1.yaml"), "--output", str(out),
            "--set", "total_steps=2048", "--set", "n_envs=1", "--set", "checkpoint_every=512",
            "--set", "ppo.n_steps=256", "--set", "ppo.n_epochs=1",
            "--set", "validation.every_episodes=1000"]
    proc = subprocess.Popen([sys.executable, "-m", "agent.cli", *args], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    state = out / "checkpoints" / "state.json"
    deadline = time.monotonic() + 300
    while not state.is_file() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert state.is_file(), "no checkpoint written"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "model.zip").exists()
    # as if killed while writing the next checkpoint's model, before its state: the
    # state still names its own model, so the half-written one is ignored and removed
    (out / "checkpoints" / "model-99999.zip").write_bytes(b"half a zip")
    done = pudrive(*args)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "resuming at step" in done.stderr
    assert (out / "model.zip").is_file()
    episodes = pd.read_parquet(out / "train_episodes.parquet")
    assert list(episodes["episode"]) == list(range(1, len(episodes) + 1))
    assert episodes["timesteps"].is_monotonic_increasing
    assert [p.name for p in (out / "checkpoints").glob("*.zip")] == [
        read_state(out)["model"]]


def test_a_study_killed_on_other_cores_resumes_to_the_tables_of_an_uninterrupted_run(
        tmp_path):
    """The same study twice, acting sampled (the default: validation and test episodes
    draw their noise from their own seeds), every stabiliser on (their running statistics
    must resume exactly too). The second run's two trainings take turns on one core and
    its test runs on two workers instead of one; its main process alone is killed at a
    random moment after its first checkpoint (its workers are gone within seconds), its
    whole group at a random moment of the test stage, and it resumes
    (the training envs replayed to where they were, the generators restored): its tables
    and report are the uninterrupted run's, whichever process ran what. A saved test
    chunk is then reused only for the model file that produced it."""
    import random

    rng = random.Random()
    stabilised = ("ppo: {n_steps: 128, batch_size: 64, n_epochs: 2, target_kl: 0.02}\n"
                  "  learner: {normalize_observations: true, normalize_rewards: true, "
                  "lr_schedule: linear}")
    whole, broken = tmp_path / "whole", tmp_path / "broken"
    config = tiny_study(tmp_path, whole, ("exp1", "exp3"), n_envs=2)  # two envs to restore
    config.write_text(config.read_text()
                      .replace("ppo: {n_steps: 128, batch_size: 64, n_epochs: 2}", stabilised)
                      + "  checkpoint_every: 256\n  policy: gaussian_learned\n")
    done = pudrive("study", str(config), "--set", "test_workers=1")
    assert done.returncode == 0, done.stderr[-3000:]
    assert "take turns" not in done.stderr, done.stderr[-3000:]
    resumed = tmp_path / "resumed.yaml"
    resumed.write_text(config.read_text().replace(str(whole), str(broken)))
    other_cores = [str(resumed), "--set", "cores=1", "--set", "test_workers=2"]
    state = broken / "exp3" / "checkpoints" / "state.json"
    log = tmp_path / "first.log"
    assert kill_when(broken, lambda _: state.is_file(), other_cores, rng.uniform(0, 1), log,
                     main_only=True)
    assert "take turns" in log.read_text(), log.read_text()[-3000:]
    assert read_state(broken / "exp3")["timesteps"] < 1024, "killed after learning"
    # the second kill may come after the study ended: the tables must match either way
    kill_when(broken, lambda o: any((o / "test" / "parts").glob("*.key")), other_cores,
              rng.uniform(0, 1))
    last = pudrive("study", *other_cores)
    assert last.returncode == 0, last.stderr[-3000:]
    for table in ("exp1/train_episodes", "exp3/train_episodes", "exp1/validation",
                  "exp3/validation", "exp3/updates", "test/episodes", "test/traces"):
        pd.testing.assert_frame_equal(pd.read_parquet(whole / f"{table}.parquet"),
                                      pd.read_parquet(broken / f"{table}.parquet"),
                                      check_exact=True, obj=table)
    assert len(pd.read_parquet(whole / "exp1" / "train_episodes.parquet")) > 2
    for text in ("exp3/selection.json", "report.md"):
        assert (whole / text).read_text().replace(str(whole), "") == \
            (broken / text).read_text().replace(str(broken), ""), text
    assert "| all | `evaluation` | deterministic | sampled |" in (whole / "report.md").read_text()
    # a saved test chunk is reused only for the model file that produced it
    model = whole / "exp3" / "model.zip"
    with model.open("ab") as handle:
        handle.write(b"\0")  # other bytes, the same policy
    again = pudrive("test", str(whole))
    assert again.returncode == 0 and "running them again" in again.stderr, again.stderr
    pd.testing.assert_frame_equal(pd.read_parquet(whole / "test" / "episodes.parquet"),
                                  pd.read_parquet(broken / "test" / "episodes.parquet"),
                                  check_exact=True)
    model.write_bytes(model.read_bytes()[:1000])  # truncated
    refused = pudrive("test", str(whole))
    assert refused.returncode == 2
    last_line = refused.stderr.strip().splitlines()[-1]
    assert last_line.startswith("pudrive: error: ") and f"{model}: not a readable model" \
        in last_line


@pytest.mark.parametrize(("content", "expected"), [
    ("name: x\ncondition: 1\nppo: {learning_rat: 1}\n", "ppo.learning_rat: unknown key"),
    ("name: x\ncondition: 5\n", "condition"),
    ("name: x\ncondition: 1\nppo: {batch_size: many}\n", "ppo.batch_size"),
    ("name: x\ncondition: 1\nppo: [1, 2\n", "malformed YAML"),
    ("name: x\ncondition: 1\nenv: {limits: {t_max: -1}}\n", "env.limits.t_max"),
    # combinations the learners cannot build, refused by the config
    ("name: x\ncondition: 1\nalgorithm: recurrent_ppo\nrecurrent: {shared_lstm: true}\n",
     "recurrent.enable_critic_lstm: false"),
    ("name: x\ncondition: 1\npolicy: beta\nenv: {action: signed}\nexploration: {initial: 5}\n",
     "exploration.initial: a Beta policy's std"),
    # a study file given to train: said so, not the whole config dict as a missing name
    ("experiments: [exp1.yaml]\ntest: {episodes: 60, cases: [a, b, c, d, e, mpc, blind]}\n",
     "run `pudrive study` on it"),
    ("condition: 1\nppo: {n_steps: 128, batch_size: 64, n_epochs: 2}\n"
     "learner: {net_arch: [5, 5]}\n",
     "name: Field required"),
])
def test_bad_experiment_config_is_one_line(tmp_path, content, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(content)
    done = pudrive("train", str(path), "--output", str(tmp_path / "out"), timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and expected in lines[0], done.stderr
    assert len(lines[0]) < 250 + len(str(path)), lines[0]  # the error, not the input
    assert not (tmp_path / "out").exists()  # refused before the folder is claimed


def test_missing_study_config_and_bad_set(tmp_path):
    missing = tmp_path / "none.yaml"
    one_line(pudrive("study", str(missing), timeout=120), str(missing), "file not found")
    one_line(pudrive("study", str(CONFIGS / "smoke.yaml"), "--set", "test.episodes=-3",
                     timeout=120), "smoke.yaml", "test.episodes")


@pytest.mark.parametrize(("content", "key"), [
    ("experiments: [exp1.yaml]\ntest: {casse: [e]}\n", "test.casse: unknown key"),
    ("experiments: [exp1.yaml]\ntest: {cases: [z]}\n", "test.cases.0"),
    ("experiments: []\n", "experiments"),
    ("experiments: [nowhere.yaml]\n", "nowhere.yaml: file not found"),
    ("experiments: [exp1.yaml]\noverrides: {ppo: {n_epochs: 0}}\n", "ppo.n_epochs"),
])
def test_bad_study_config_is_one_line(tmp_path, content, key):
    path = tmp_path / "study.yaml"
    (tmp_path / "exp1.yaml").write_text("name: exp1\ncondition: 1\n")
    path.write_text(content)
    one_line(pudrive("study", str(path), timeout=120), str(tmp_path), key)  # file and key


@pytest.mark.parametrize(("content", "key"), [
    ("base: study.yaml\ngrid: {seed: [1]}\nworkerz: 2\n", "workerz: unknown key"),
    ("base: missing.yaml\ngrid: {seed: [1]}\n", "base"),
    ("base: study.yaml\n", "a sweep needs a grid or points"),
    ("base: study.yaml\ngrid: {seed: [1]}\ncriterion: {min_reach: 2}\n",
     "criterion.min_reach"),
])
def test_bad_sweep_config_is_one_line(tmp_path, content, key):
    path = tmp_path / "sweep.yaml"
    (tmp_path / "study.yaml").write_text("experiments: [exp1.yaml]\n")
    path.write_text(content)
    one_line(pudrive("sweep", str(path), timeout=120), str(path), key)


def test_a_second_run_on_the_same_folder_stops_at_once(tmp_path):
    out = tmp_path / "run"
    config = tiny_study(tmp_path, out, redundancy_episodes=0)
    first = subprocess.Popen([sys.executable, "-m", "agent.cli", "study", str(config)],
                             cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    try:
        lock = out / ".lock"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (lock.is_file() and lock.read_text()):
            time.sleep(0.1)
        second = pudrive("study", str(config), timeout=120)
        assert second.returncode == 2
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1, second.stderr
        assert f"{out}: in use by pudrive (pid {first.pid})" in lines[0]
    finally:
        os.killpg(first.pid, signal.SIGKILL)
        first.wait()
    # the killed run's lock went with it: the same command takes the folder (that a
    # killed study resumes to the uninterrupted tables, the kill tests show)
    def taken(folder: Path) -> bool:
        return (folder / ".lock").read_text().strip() not in ("", str(first.pid))

    assert kill_when(out, taken, [str(config)], 0) and taken(out)


@pytest.mark.parametrize("command", ["study", "sweep", "train"])
def test_an_output_folder_that_cannot_be_made_is_one_line(tmp_path, command):
    config = {"study": CONFIGS / "smoke.yaml", "sweep": CONFIGS / "study-seeds.yaml",
              "train": CONFIGS / "exp1.yaml"}[command]
    where = ["--output", "/proc/x/y"] if command == "train" else ["--set", "output=/proc/x/y"]
    done = pudrive(command, str(config), *where, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "/proc/x/y" in lines[0] and "cannot create" in lines[0], \
        done.stderr


@pytest.mark.parametrize("command", ["report", "test"])
def test_a_run_folder_of_another_version_is_one_line(tmp_path, command):
    run = tmp_path / "old"
    (run / "test").mkdir(parents=True)
    (run / "test" / "episodes.parquet").write_bytes(b"")
    (run / "config.yaml").write_text("experiments: {}\n")  # no study section
    done = pudrive(command, str(run), timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{run / 'config.yaml'}: not a run folder of this version" \
        in lines[0], done.stderr
