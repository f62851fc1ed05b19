"""Trust: a run folder is never taken over or rewritten by another config, workers die
with their study, and bad input is one line. Through the real CLI, on tiny budgets."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from agent.run_folder import StudyFolder
from agent.tables import read_table
from sumo_scenario.errors import UserError
from tests.runs import (
    CONFIGS,
    ROOT,
    one_line,
    pudrive,
    read_state,
    session,
    tiny_study,
    wait_for,
)

#: One test process runs this module's tests: its module fixture is built once.
pytestmark = pytest.mark.xdist_group("trust")


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished tiny study (exp3 alone), to be copied, never changed."""
    folder = tmp_path_factory.mktemp("finished")
    done = pudrive("study", str(tiny_study(folder, folder / "run")))
    assert done.returncode == 0, done.stderr[-3000:]
    return folder / "run"


def _copy(finished: Path, where: Path) -> tuple[Path, Path]:
    """A copy of the finished run and a study config that points at it."""
    run = where / "run"
    shutil.copytree(finished, run)
    return run, tiny_study(where, run)


def _snapshot(run: Path) -> dict[str, bytes]:
    return {str(p.relative_to(run)): p.read_bytes() for p in sorted(run.rglob("*"))
            if p.is_file() and p.name != ".lock"}


@pytest.mark.parametrize("change", ["total_steps=4096", "exp3.validation.episodes=3",
                                    "exp3.ppo.n_epochs=3"])
def test_a_changed_config_is_refused_before_anything_is_written(finished, tmp_path, change):
    run, config = _copy(finished, tmp_path)
    before = _snapshot(run)
    key = change.split("=")[0].split(".")[-1]
    one_line(pudrive("study", str(config), "--set", change, timeout=120),
             "another config", key)
    assert _snapshot(run) == before


def test_a_changed_test_protocol_tests_the_same_trainings_again(finished, tmp_path):
    """Tested on fewer episodes and keeping no traces: nothing of the training is
    rewritten, the episodes kept are the ones tested before, value for value, no trace of
    the former protocol outlives it, and the folder records the new protocol."""
    run, config = _copy(finished, tmp_path)
    trained = {k: v for k, v in _snapshot(run).items() if k.startswith("exp3/")}
    before = read_table(StudyFolder(run).episodes)
    assert StudyFolder(run).traces.with_suffix(".parquet").is_file()
    done = pudrive("study", str(config), "--set", "test.episodes=1", "--set", "test.traces=0",
                   timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert ("tested before under another protocol or study config (study.test.episodes: 2 "
            "there, 1 now)") in done.stderr
    assert not StudyFolder(run).traces.with_suffix(".parquet").exists()
    assert {k: v for k, v in _snapshot(run).items() if k.startswith("exp3/")} == trained
    after = read_table(StudyFolder(run).episodes)
    pd.testing.assert_frame_equal(
        after, before[before["episode"] == 0].reset_index(drop=True))
    assert yaml.safe_load((run / "config.yaml").read_text())["study"]["test"]["episodes"] == 1


def test_a_changed_config_with_a_model_deleted_leaves_the_record(finished, tmp_path):
    run, config = _copy(finished, tmp_path)
    (run / "exp3" / "model.zip").unlink()
    before = _snapshot(run)
    one_line(pudrive("study", str(config), "--set", "total_steps=4096", timeout=120),
             "another config", "total_steps")
    assert _snapshot(run) == before


def test_a_half_cut_saved_config_is_damaged_not_another(finished, tmp_path):
    run, config = _copy(finished, tmp_path)
    saved = run / "config.yaml"
    text = saved.read_text()
    # halfway to the last experiment's reasons: a cut inside them would lose only prose,
    # which a saved config may differ in
    saved.write_text(text[: text.rindex("\n    reasons:") // 2])
    before = _snapshot(run)
    one_line(pudrive("study", str(config), timeout=120), str(saved), "damaged")
    assert _snapshot(run) == before
    # an experiment's saved config, as the trainer checks it
    from agent.run_folder import check_same_config

    experiment = run / "exp3" / "config.yaml"
    whole = experiment.read_text()
    for kept in (whole[:3], whole[: whole.index("total_steps")]):  # not a mapping; too short
        experiment.write_text(kept)
        with pytest.raises(UserError, match="damaged"):
            check_same_config(experiment, yaml.safe_load(whole))


def test_the_same_config_resumes_and_changes_nothing(finished, tmp_path):
    run, config = _copy(finished, tmp_path)
    tables = {t: pd.read_parquet(run / f"{t}.parquet") for t in ("test/episodes",
                                                                  "exp3/train_episodes")}
    done = pudrive("study", str(config), "--set", "test_workers=1")  # how, not what
    assert done.returncode == 0 and "already trained" in done.stderr, done.stderr[-2000:]
    for name, table in tables.items():
        pd.testing.assert_frame_equal(table, pd.read_parquet(run / f"{name}.parquet"),
                                      check_exact=True)


def test_an_empty_output_and_a_foreign_folder_are_refused(tmp_path):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "config.yaml").write_text("my: own\n")
    (user / "command.txt").write_text("mine\n")
    for output, part in ((f"{user}", "pudrive did not write"), ("", "current directory")):
        done = pudrive("study", str(CONFIGS / "smoke.yaml"), "--set", f"output={output}",
                       timeout=120, )
        one_line(done, "smoke.yaml", "output", part)
    assert (user / "config.yaml").read_text() == "my: own\n"
    assert sorted(p.name for p in user.iterdir()) == ["command.txt", "config.yaml"]
    assert not (ROOT / "command.txt").exists()
    # a folder pudrive made for a study is not a training's
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / ".pudrive").write_text('{"kind": "study"}\n')
    one_line(pudrive("train", str(CONFIGS / "exp1.yaml"), "--output", str(tmp_path / "study"),
                     timeout=120), "study folder, not an experiment folder")


def _start(config: Path, stderr=subprocess.DEVNULL) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "agent.cli", "study", str(config)],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=stderr, text=True,
                            start_new_session=True)


def test_ctrl_c_to_the_main_process_alone_ends_the_study_at_once(tmp_path):
    """SIGINT to the main process only (not its group): it does not wait for the running
    training to finish; it says it was interrupted and exits 130 at once, and no process
    of its session is left."""
    config = tiny_study(tmp_path, tmp_path / "run")
    config.write_text(config.read_text().replace("total_steps: 1024", "total_steps: 65536")
                      + "  checkpoint_every: 256\n")
    proc = _start(config, stderr=subprocess.PIPE)
    state = tmp_path / "run" / "exp3" / "checkpoints" / "state.json"
    wait_for(lambda: state.is_file() or proc.poll() is not None)
    assert proc.poll() is None, "the study ended before it could be interrupted"
    os.kill(proc.pid, signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=10)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130 and "interrupted; run the same command again" in err, err
    assert "leaked" not in err, err  # multiprocessing's tracker cleans up without a word
    wait_for(lambda: not session(proc.pid), seconds=10)
    assert read_state(tmp_path / "run" / "exp3")["timesteps"] < 65536


def test_train_into_a_running_studys_experiment_is_refused(tmp_path):
    config = tiny_study(tmp_path, tmp_path / "run")
    config.write_text(config.read_text().replace("total_steps: 1024", "total_steps: 8192"))
    proc = _start(config)
    try:
        exp = tmp_path / "run" / "exp3"
        wait_for(lambda: (exp / "config.yaml").is_file() or proc.poll() is not None)
        before = (exp / "config.yaml").read_bytes()
        done = pudrive("train", str(CONFIGS / "exp3.yaml"), "--output", str(exp),
                       "--set", "total_steps=512", timeout=120)
        one_line(done, "in use by pudrive")
        assert (exp / "config.yaml").read_bytes() == before
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    # finished or not, a study's experiment folder takes only its own config
    done = pudrive("train", str(CONFIGS / "exp3.yaml"), "--output", str(exp),
                   "--set", "total_steps=512", timeout=120)
    one_line(done, "another config")
    done = pudrive("train", str(CONFIGS / "exp1.yaml"), "--output",
                   str(tmp_path / "run" / "exp9"), timeout=120)
    one_line(done, "inside the study run folder")


@pytest.mark.parametrize(("sets", "key"), [
    (["learner.learning_rate=inf"], "learner.learning_rate"),
    (["test.episodes=1e12"], "test.episodes"),
    (["env.leaders.cruise_speed=.inf"], "env.leaders.cruise_speed"),
    (["test.cases=[a,"], "test.cases"),
    (["test.cases=[]", "test.condition4=false"], "test.cases"),
    (["exploration.initial=nan"], "exploration.initial"),
])
def test_values_that_would_mean_nothing_are_one_line(tmp_path, sets, key):
    args = [a for s in sets for a in ("--set", s)]
    one_line(pudrive("study", str(CONFIGS / "smoke.yaml"), "--set",
                     f"output={tmp_path / 'x'}", *args, timeout=120), key)
    assert not (tmp_path / "x").exists()


def test_sweeps_are_validated_before_they_run_and_fail_loudly(tmp_path):
    study = tiny_study(tmp_path, tmp_path / "unused")
    sweep = tmp_path / "sweep.yaml"
    base = f"base: {study.name}\noutput: {tmp_path / 'sweep'}\nretries: 0\n"
    sweep.write_text(base + "grid: {sede: [1, 2]}\n")
    one_line(pudrive("sweep", str(sweep), timeout=120), "sede", "unknown key")
    assert not (tmp_path / "sweep").exists()  # refused before the folder is claimed
    sweep.write_text(base + "grid: {seed: []}\n")
    one_line(pudrive("sweep", str(sweep), timeout=120), "grid")
    assert not (tmp_path / "sweep").exists()
    sweep.write_text(base + "grid: {seed: [1, 1]}\n")
    one_line(pudrive("sweep", str(sweep), timeout=120), "points 0 and 1 are the same")
    # the same value written two ways is the same point: compared as the study reads it
    sweep.write_text(base + "grid: {seed: [1, 1.0]}\n")
    one_line(pudrive("sweep", str(sweep), timeout=120), "points 0 and 1 are the same")
    assert not (tmp_path / "sweep").exists()
    sweep.write_text(base + "grid: {env.sumo.route_files: [[" + str(tmp_path / "no.rou.xml")
                     + "]]}\n")
    done = pudrive("sweep", str(sweep), timeout=300)
    assert done.returncode == 1 and "1 point(s) failed" in done.stderr, done.stderr[-2000:]
    assert "retrying" not in done.stderr  # retries: 0


def test_the_env_refuses_nan_and_wrong_shaped_actions(make_env):
    import numpy as np

    env = make_env({"condition": 1, "action": "pedals"})
    env.reset(seed=1)
    for bad in (np.array([np.nan, np.nan]), np.zeros((2, 2)), [None, None], np.zeros(3),
                np.array([np.inf, 0.0]), np.array([1 + 2j, 0.0]), [0.5j, 0.0],
                np.array(["a", "b"])):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    obs, *_ = env.step(np.array([0.5, -1.0]))
    assert np.isfinite(obs).all()


def test_strings_are_not_booleans(make_env):
    from sumo_scenario.errors import UserError

    with pytest.raises(UserError, match="uncertainty_info"):
        make_env({"perception": "e", "uncertainty_info": "yes"})


def test_scenario_check_is_as_strict_as_the_env(tmp_path):
    from tests.scenes import vehicle, write_routes

    ego = vehicle("ego", 30, "ego", vtype="ego_car")
    files = {
        "two": [ego, vehicle("ego2", 10, "ego", vtype="ego_car")],
        "late": [ego.replace('depart="0"', 'depart="5000"')],
        "far": [vehicle("ego", 900, "ego", vtype="ego_car")],
        "beyond": [vehicle("ego", 5000, "ego", vtype="ego_car")],
        # files whose episodes would differ from what they say
        "leader beyond": [ego, vehicle("f2", 5000, "leader")],
        "leader before the road": [ego, vehicle("f2", -5000, "leader")],
        "not a number": [ego, vehicle("f2", 70, "leader", extra=(
            '<param key="brake.cruise_speed" value="nan"/>'
            '<param key="brake.period" value="6"/>'))],
        "ego elsewhere": [vehicle("ego", 30, "ego", edge="oncoming_road", vtype="ego_car")],
    }
    for name, cars in files.items():
        path = write_routes(tmp_path / f"{name.replace(' ', '_')}.rou.xml",
                            [*cars, vehicle("f1", 45, "leader")])
        done = pudrive("scenario", "check", str(path), timeout=120)
        assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, \
            (name, done.stderr)
    routes = write_routes(tmp_path / "ok.rou.xml", [ego, vehicle("f1", 45, "leader")])
    assert pudrive("scenario", "check", str(routes), timeout=120).returncode == 0
    one_line(pudrive("scenario", "check", str(routes), "--net", str(routes), timeout=120),
             "expected a SUMO net")
    empty = tmp_path / "empty.net.xml"
    empty.write_text("<net></net>")
    one_line(pudrive("scenario", "check", str(empty), timeout=120), str(empty))


def test_a_study_on_files_the_env_refuses_writes_nothing(tmp_path):
    from tests.scenes import vehicle, write_routes

    beyond = write_routes(tmp_path / "beyond.rou.xml",
                          [vehicle("ego", 5000, "ego", vtype="ego_car"),
                           vehicle("f1", 45, "leader")])
    for routes, says in ((tmp_path / "missing.rou.xml", "file not found"),
                         (beyond, "left the simulation at its first step")):
        out = tmp_path / "out"
        one_line(pudrive("study", str(CONFIGS / "smoke.yaml"), "--set", f"output={out}",
                         "--set", f"env.sumo.route_files=[{routes}]", timeout=120),
                 str(routes), says)
        assert not out.exists()


def test_damaged_and_impossible_inputs_to_the_other_commands_are_one_line(finished, tmp_path):
    run, _ = _copy(finished, tmp_path)
    one_line(pudrive("watch", str(run), "--seed", "-4", timeout=120), "--seed")
    one_line(pudrive("watch", str(run), "--episode", "-1", timeout=120), "--episode")
    one_line(pudrive("watch", str(run), "--episode", "99999999999", timeout=120), "--episode")
    # the file is what its name says: a still is a PNG, a video MP4 or GIF
    one_line(pudrive("watch", str(run), "--still", "3", "--output", str(tmp_path / "w.mp4"),
                     timeout=120), "w.mp4", "--output", "PNG")
    one_line(pudrive("watch", str(run), "--output", str(tmp_path / "w.avi"), timeout=120),
             "w.avi", "--output")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    one_line(pudrive("watch", str(run), "--output", str(blocker / "v.mp4"), timeout=120),
             "--output")
    one_line(pudrive("export", str(run), str(blocker), timeout=120), "is a file")
    one_line(pudrive("export", str(run), str(run), timeout=120), "export elsewhere")
    user = tmp_path / "user"
    user.mkdir()
    (user / "report.md").write_text("my report\n")
    one_line(pudrive("export", str(run), str(user), timeout=120), "pudrive did not write")
    assert (user / "report.md").read_text() == "my report\n"
    selection = run / "exp3" / "selection.json"
    kept = selection.read_bytes()
    selection.write_bytes(kept[: len(kept) // 2])
    one_line(pudrive("report", str(run), timeout=120), "selection.json", "damaged")
    selection.write_bytes(kept)
    for table in ("traces.parquet", *(f"gallery/{p.name}" for p in (run / "test" / "gallery")
                                      .glob("*.npz"))):
        damaged = run / "test" / table
        kept = damaged.read_bytes()
        damaged.write_bytes(kept[: len(kept) // 2])  # cut short: a full disk, a lost copy
        one_line(pudrive("report", str(run), timeout=120), table, "damaged")
        damaged.write_bytes(kept)
    episodes = run / "test" / "episodes.parquet"
    episodes.write_bytes(b"garbage")
    one_line(pudrive("report", str(run), timeout=120), "episodes.parquet", "damaged")
    config = run / "config.yaml"
    text = config.read_text()
    config.write_text(text[: text.index("  exp3:") + len("  exp3:")] + " {}\n")
    one_line(pudrive("report", str(run), timeout=120), "config.yaml")
    # export reads a run folder by the same rule as report and watch
    one_line(pudrive("export", str(run), str(tmp_path / "exported"), timeout=120),
             "config.yaml")
    assert not (tmp_path / "exported").exists()


def test_a_deleted_training_table_is_reported_as_missing(finished, tmp_path):
    run, _ = _copy(finished, tmp_path)
    (run / "exp3" / "train_episodes.parquet").unlink()
    done = pudrive("report", str(run), timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "training-episode table is missing" in done.stderr
    assert "**missing** (train_episodes.parquet)" in (run / "report.md").read_text()


def test_an_unreachable_ray_cluster_is_one_line(tmp_path):
    pytest.importorskip("ray")
    study = tiny_study(tmp_path, tmp_path / "unused")
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"base: {study.name}\noutput: {tmp_path / 'sweep'}\ngrid: {{seed: [1]}}\n")
    one_line(pudrive("sweep", str(sweep), "--executor", "ray", "--address", "127.0.0.1:1",
                     timeout=300), "cannot start or reach Ray")
