"""Sweeps: the local and the Ray executor give the same tables; reruns skip and retry."""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import pytest

from agent.config import deep_merge, load_study
from agent.run.sweep import (
    SweepConfig,
    _trainings,
    expand,
    local_share,
    nest,
    point_name,
    point_reasons,
)
from agent.run_folder import StudyFolder, SweepFolder
from agent.tables import folder_lock, read_table
from agent.yardsticks import NAMES
from tests.runs import CONFIGS, pudrive


def tiny_sweep(folder: Path, output: Path, extra: str = "", seeds: str = "[1, 2]") -> Path:
    """A sweep over ``seeds`` of a study of experiment 1 at 256 steps, tested on a, e and
    blind (one episode each), written into ``folder``."""
    study = folder / "study.yaml"
    study.write_text(
        f"experiments: [{CONFIGS / 'exp1.yaml'}]\n"
        "test: {episodes: 1, cases: [a, e, blind], condition4: false, traces: 0,\n"
        "       blind_search: {speeds: [2.0], episodes: 1}}\n"
        "redundancy: {episodes: 2}\n"
        "overrides:\n"
        "  total_steps: 256\n"
        "  n_envs: 1\n"
        "  ppo: {n_steps: 128, batch_size: 64, n_epochs: 1}\n"
        "  validation: {every_episodes: 1000, episodes: 1, top_k: 1}\n"
        "  env: {limits: {t_max: 400, t_bound: 200}}\n")
    sweep = folder / "sweep.yaml"
    sweep.write_text(f"output: {output}\nbase: study.yaml\ngrid:\n  seed: {seeds}\n{extra}")
    return sweep


def test_local_points_share_the_cores_so_that_none_idles(tmp_path):
    # three experiments per point on two cores: one point at a time, its trainings taking
    # turns on both cores (two points at once would leave a core idle for the third
    # point's three trainings in a row)
    assert local_share(0, cores=2, trainings=3) == (1, 2)
    assert local_share(0, cores=2, trainings=1) == (2, 1)  # one training each: side by side
    assert local_share(0, cores=8, trainings=3) == (2, 4)
    assert local_share(3, cores=2, trainings=1) == (3, 1)  # the user's choice stands
    study = tmp_path / "study.yaml"
    study.write_text("experiments: [exp1.yaml, exp2.yaml, exp3.yaml]\n")
    assert _trainings(study, {}) == 3
    assert _trainings(study, {"experiments": ["exp1.yaml"]}) == 1
    study.write_text("experiments: [unclosed\n")
    assert _trainings(study, {}) == 1  # the point fails on its own, with its error


def test_points_expand_and_name():
    config = SweepConfig(base=Path("s.yaml"), grid={"seed": [1, 2], "ppo.n_epochs": [3]},
                         points=[{"seed": 9}])
    points = expand(config)
    assert points == [{"seed": 1, "ppo.n_epochs": 3}, {"seed": 2, "ppo.n_epochs": 3},
                      {"seed": 9}]
    assert point_name(0, points[0]) == "p000__seed-1__ppo.n_epochs-3"
    assert nest(points[0]) == {"seed": 1, "ppo": {"n_epochs": 3}}


def test_a_swept_value_is_a_deviation_for_the_sweeps_reason_not_the_bases(tmp_path):
    """The base study gives a reason for its own ``ppo.ent_coef``; a point that sets
    another value is listed with the sweep point as its reason, the base's other
    reasons kept, and its study key (the seed) given none."""
    study = tmp_path / "study.yaml"
    study.write_text(f"experiments: [{CONFIGS / 'exp1.yaml'}]\n"
                     "overrides:\n  ppo: {ent_coef: 0.0}\n"
                     "  learner: {gamma: 0.99}\n"
                     "  reasons: {ppo.ent_coef: the base's why, learner.gamma: why gamma}\n")
    point = {"seed": 2, "ppo.ent_coef": 0.05}
    reasons = point_reasons(point, "p000__seed-2__ppo.ent_coef-0.05", Path("s.yaml"))
    assert reasons == {"ppo.ent_coef": "The value of point p000__seed-2__ppo.ent_coef-0.05 "
                                       "of the sweep s.yaml (its comments say why)."}
    _, (exp,) = load_study(study, deep_merge(nest(point), {"reasons": reasons}))
    assert exp.ppo.ent_coef == 0.05 and exp.reasons["ppo.ent_coef"] == reasons["ppo.ent_coef"]
    assert exp.reasons["learner.gamma"] == "why gamma"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


class RayCluster:
    """A Ray cluster on loopback: a head with no CPUs for work and worker nodes added one
    by one, each ``ray start --block`` in its own process group (so that only these are
    stopped, never another Ray on the host), each in its own folder under ``scratch`` (its
    working and temporary directory, where a point's scratch folder shows that it runs
    there). ``scratch`` is short: a point's worker processes put their AF_UNIX sockets in
    the temporary directory, whose path may hold at most 107 bytes."""

    def __init__(self, port: int, head: subprocess.Popen, scratch: Path):
        self.address = f"127.0.0.1:{port}"
        self.head = head
        self.scratch = scratch
        self.nodes: list[subprocess.Popen] = []

    def add_node(self, name: str) -> subprocess.Popen:
        folder = self.scratch / name
        folder.mkdir(parents=True, exist_ok=True)
        node = subprocess.Popen(
            [str(RAY), "start", "--address", self.address, "--block", "--num-cpus", "1",
             "--node-ip-address", "127.0.0.1", "--disable-usage-stats"],
            cwd=folder, env={**os.environ, "TMPDIR": str(folder)},
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        self.nodes.append(node)
        return node

    def stop(self) -> None:
        for node in (*self.nodes, self.head):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(node.pid, signal.SIGKILL)
            node.wait()


RAY = Path(sys.executable).parent / "ray"


@pytest.fixture
def ray_cluster(tmp_path, monkeypatch):
    """A head on loopback with no CPUs (only worker nodes train). Ray ≥ 2.61 wants an
    auth token: a fresh one, shared with the nodes and the client via
    RAY_AUTH_TOKEN_PATH. A port taken between choosing it and Ray binding it is retried
    with another."""
    token = tmp_path / "ray_auth_token"
    token.write_text(secrets.token_hex(32))
    monkeypatch.setenv("RAY_AUTH_TOKEN_PATH", str(token))
    for _ in range(3):
        port = free_port()
        head = subprocess.Popen(
            [str(RAY), "start", "--head", "--block", "--num-cpus", "0", "--port",
             str(port), "--node-ip-address", "127.0.0.1", "--include-dashboard", "false",
             "--disable-usage-stats"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        deadline = time.monotonic() + 600  # the other test process may hold the cores
        while head.poll() is None and not _listening(port) and time.monotonic() < deadline:
            time.sleep(0.5)
        if head.poll() is None and _listening(port):
            break
        _stop(head)
    else:
        pytest.fail("could not start a Ray head on loopback")
    cluster = RayCluster(port, head, Path(tempfile.mkdtemp(prefix="pudrive-ray-")))
    try:
        yield cluster
    finally:
        cluster.stop()
        shutil.rmtree(cluster.scratch, ignore_errors=True)


def _stop(process: subprocess.Popen) -> None:
    """Stop a Ray node and every process of its group (GCS, raylet, workers)."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)  # anything of the group still left


def _wait_for(found, seconds: float, running: subprocess.Popen | None = None) -> None:
    """Wait until ``found()``; fail on the deadline, or at once with its error output
    when the ``running`` process ends first."""
    deadline = time.monotonic() + seconds
    while not found():
        if running is not None and running.poll() is not None:
            _, err = running.communicate()
            pytest.fail(f"exited with {running.returncode} before that: {err[-3000:]}")
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.2)


#: The tests that read the finished local sweep run in one test process: it is made once.
LOCAL_SWEEP = pytest.mark.xdist_group("local_sweep")


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory) -> Path:
    """A finished local sweep of seeds 1 and 2 (its ``sweep.yaml`` and ``out``), to be
    read or copied, never changed."""
    folder = tmp_path_factory.mktemp("local")
    done = pudrive("sweep", str(tiny_sweep(folder, folder / "out")))
    assert done.returncode == 0, done.stderr[-3000:]
    return folder


@LOCAL_SWEEP
def test_a_cluster_without_shared_files_gives_the_local_tables_and_survives_a_lost_node(
        tmp_path, ray_cluster, local_sweep):
    """The head has no CPUs and shares no folder with the nodes: the code goes through
    ``runtime_env``, the point as data, the run folder comes back to the head's output.
    The node running the point (seed 2) is killed mid-point; the point is retried on a
    node started after it, and every table equals the local executor's seed 2 byte for
    byte. The local sweep (seeds 1 and 2) also gives the report over seeds."""
    local = local_sweep / "out"
    project = tmp_path / "project"
    project.mkdir()
    tiny_sweep(project, Path("out"), "retries: 2\n", seeds="[2]")
    lost = ray_cluster.add_node("node-a")
    sweep = subprocess.Popen(
        [sys.executable, "-m", "agent.cli", "sweep", "sweep.yaml", "--executor", "ray",
         "--address", ray_cluster.address], cwd=project, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        node_a = ray_cluster.scratch / "node-a"
        # generous: beside this test the other test process keeps both cores busy
        _wait_for(lambda: any(node_a.glob("pudrive-point-*/run/exp1")), 900, sweep)
        ray_cluster.add_node("node-b")
        os.killpg(lost.pid, signal.SIGKILL)
        _, err = sweep.communicate(timeout=1800)
    finally:
        _stop(sweep)
    assert sweep.returncode == 0, err[-3000:]
    remote = project / "out"
    assert sorted(p.name for p in (local / "points").iterdir()) == ["p000__seed-1",
                                                                     "p001__seed-2"]
    assert [p.name for p in (remote / "points").iterdir()] == ["p000__seed-2"]
    ours, theirs = local / "points" / "p001__seed-2", remote / "points" / "p000__seed-2"
    tables = sorted(p.relative_to(ours) for p in ours.rglob("*")
                    if p.suffix in (".parquet", ".csv", ".npz") or p.name == "selection.json")
    assert len(tables) > 8 and Path("exp1/train_episodes.parquet") in tables
    for table in tables:
        assert (ours / table).read_bytes() == (theirs / table).read_bytes(), table
    assert "out/points" in (theirs / "config.yaml").read_text()
    seed_2 = pd.read_parquet(local / "episodes.parquet").query("`value:seed` == '2'")
    pd.testing.assert_frame_equal(seed_2.drop(columns="point").reset_index(drop=True),
                                  pd.read_parquet(remote / "episodes.parquet")
                                  .drop(columns="point"), check_exact=True)
    points = json.loads((remote / "points.json").read_text())
    assert {p["status"] for p in points} == {"done"}
    assert all("runtime_resources" in p["code"] and p["host"] for p in points), points
    assert not list((ray_cluster.scratch / "node-b").glob("pudrive-point-*"))  # scratch cleaned up
    a = pd.read_parquet(local / "episodes.parquet")
    # 2 points × (1 model + the scripted drivers) × 3 cases × 1 episode
    assert len(a) == 2 * (1 + len(NAMES)) * 3 and set(a["value:seed"]) == {"1", "2"}
    assert (local / "figures" / "success_by_point.png").is_file()
    report = (local / "report.md").read_text()
    assert "p000__seed-1" in report
    assert "## The paper's findings over seeds" in report and "| H1 |" in report
    assert (local / "figures" / "seed_points.png").is_file()
    from agent.run.export import export_run

    exported = tmp_path / "exported"
    export_run(local, exported)
    assert {p.name for p in local.glob("*.csv")} == {p.name for p in exported.glob("*.csv")}


@LOCAL_SWEEP
def test_a_sweep_report_says_what_its_scripted_drivers_read_and_do(local_sweep):
    """Beside the success table, each scripted driver's rule (``idm_informed``'s whole-
    episode cases, where it never arrives, included)."""
    report = (local_sweep / "out" / "report.md").read_text()
    drivers = report[report.index("Scripted drivers beside the agents: "):].split("\n")[0]
    assert all(f"`{name}` (" in drivers for name in NAMES), drivers
    assert "for a whole episode (a, c, d) it creeps" in drivers


@LOCAL_SWEEP
def test_rerun_skips_finished_points_and_reports_a_failing_one(tmp_path, local_sweep):
    """The finished sweep, moved, and grown by a point that fails when it runs (a
    missing route file, valid as a config): the finished points are skipped, the new
    one is tried twice and reported; a deleted point is run again, but not while
    ``--points`` leaves it out."""
    folder = tmp_path / "sweep"
    shutil.copytree(local_sweep, folder)
    out = folder / "out"
    sweep = folder / "sweep.yaml"
    missing = tmp_path / "missing.rou.xml"
    sweep.write_text(sweep.read_text().replace(str(local_sweep), str(folder))
                     + f"points:\n  - {{seed: 3, env.sumo.route_files: [{missing}]}}\n")
    done = pudrive("sweep", str(sweep))
    assert done.returncode == 1 and "1 point(s) failed" in done.stderr, done.stderr[-3000:]
    report = (out / "report.md").read_text()
    assert "| failed | 2 |" in report and "missing.rou.xml" in report  # tried twice
    assert report.count("| done | earlier run |") == 2
    marker = out / "points" / "p000__seed-1" / "report.md"
    stamp = marker.stat().st_mtime_ns
    shutil.rmtree(out / "points" / "p001__seed-2")
    chosen = pudrive("sweep", str(sweep), "--points", "p000,p002")
    assert chosen.returncode == 1 and "1 point(s) failed" in chosen.stderr
    assert "| p001__seed-2 | seed=2 | not run |" in (out / "report.md").read_text()
    assert not (out / "points" / "p001__seed-2").exists()  # not chosen: not run
    unknown = pudrive("sweep", str(sweep), "--points", "p009")
    assert unknown.returncode == 2 and "Traceback" not in unknown.stderr
    assert f"{sweep}: --points: the sweep has no point 'p009'" in unknown.stderr
    again = pudrive("sweep", str(sweep))
    assert again.returncode == 1  # the failing point fails again
    assert marker.stat().st_mtime_ns == stamp  # finished point skipped
    report = (out / "report.md").read_text()
    assert "| p000__seed-1 | seed=1 | done | earlier run |" in report
    assert "| p001__seed-2 | seed=2 | done | 1 |" in report
    assert (out / "points" / "p001__seed-2" / "report.md").is_file()  # redone


def _moved_sweep(local_sweep: Path, folder: Path) -> Path:
    """A copy of the finished local sweep in ``folder``; its sweep file's path."""
    shutil.copytree(local_sweep, folder)
    sweep = folder / "sweep.yaml"
    sweep.write_text(sweep.read_text().replace(str(local_sweep), str(folder)))
    return sweep


@LOCAL_SWEEP
def test_a_finished_point_of_another_base_is_reported_not_reused(tmp_path, local_sweep):
    """The finished sweep, moved, its base study since training longer: neither finished
    point passes for done (their trainings answer the old base); each is reported with
    the key that differs and left as it was, here and in ``--report-only``."""
    folder = tmp_path / "sweep"
    sweep = _moved_sweep(local_sweep, folder)
    study = folder / "study.yaml"
    study.write_text(study.read_text().replace("total_steps: 256", "total_steps: 384"))
    marker = folder / "out" / "points" / "p000__seed-1" / "report.md"
    stamp = marker.stat().st_mtime_ns
    for args in ((), ("--report-only",)):
        done = pudrive("sweep", str(sweep), *args)
        report = (folder / "out" / "report.md").read_text()
        assert "finished with another config" in report, args
        assert "experiments.exp1.total_steps: 256 there, 384 now" in report, args
        assert report.count("| failed |") == 2 and "| done |" not in report, args
        assert done.returncode == 1 and "2 point(s) failed" in done.stderr, args
    assert marker.stat().st_mtime_ns == stamp


@LOCAL_SWEEP
def test_a_finished_point_under_another_test_protocol_is_tested_again(tmp_path, local_sweep):
    """The base study since tested on one more case and without the redundancy
    diagnostic: ``--report-only`` names the points to test again (beside a sweep holding
    the folder's lock); a run tests the same
    trainings (models untouched), reusing every saved chunk of the cases tested before
    (their rows equal, their files not rewritten), and no table of the former protocol
    outlives it."""
    folder = tmp_path / "sweep"
    sweep = _moved_sweep(local_sweep, folder)
    study = folder / "study.yaml"
    study.write_text(study.read_text().replace("cases: [a, e, blind]", "cases: [a, e, blind, d]")
                     .replace("redundancy: {episodes: 2}", "redundancy: {episodes: 0}"))
    point = StudyFolder(folder / "out" / "points" / "p000__seed-1")
    before = read_table(point.episodes)
    chunks = {p: p.stat().st_mtime_ns for p in point.test_parts.glob("*.parquet")}
    model = point.experiment("exp1").model.read_bytes()
    assert point.redundancy_table.with_suffix(".parquet").is_file()
    with folder_lock(folder / "out"):  # as a running sweep holds it: the report still reads
        listed = pudrive("sweep", str(sweep), "--report-only")
    assert listed.returncode == 0, listed.stderr[-2000:]
    report = (folder / "out" / "report.md").read_text()
    assert report.count("| to test again |") == 2 and "| done |" not in report
    assert "(study.redundancy.episodes: 2 there, 0 now)" in report  # the first that differs
    done = pudrive("sweep", str(sweep))
    assert done.returncode == 0, done.stderr[-3000:]
    # the points log
    assert done.stderr.count("tested before under another protocol or study config") == 2
    report = (folder / "out" / "report.md").read_text()
    assert report.count("| done |") == 2 and "to test again" not in report
    after = read_table(point.episodes)
    assert set(after["case"]) == {"a", "e", "blind", "d"}
    pd.testing.assert_frame_equal(after[after["case"] != "d"].reset_index(drop=True), before)
    assert {p: p.stat().st_mtime_ns for p in chunks} == chunks
    assert point.experiment("exp1").model.read_bytes() == model
    assert not point.redundancy_table.with_suffix(".parquet").exists()
    assert point.finished


def test_studies_share_the_scripted_drivers_chunks_through_their_folder(tmp_path):
    """A driver's chunk saved in the shared folder under the key a study computes is
    copied in, not run (a marked copy comes back marked); one under another key is run;
    each chunk a study runs is saved there too."""
    from agent.config import ExperimentConfig, TestConfig
    from agent.evaluate.testing import driver_jobs, run_jobs

    experiments = [ExperimentConfig(name="exp1", condition=1,
                                    env={"limits": {"t_max": 60, "t_bound": 30}})]
    jobs = driver_jobs(TestConfig(episodes=2, cases=("e",), reference_drivers=("idm_true",)),
                       experiments)
    shared = tmp_path / "shared"
    first = StudyFolder(tmp_path / "first")
    run_jobs(jobs, first, 1, "test", shared)
    stem = jobs[0].stem
    assert (shared / f"{stem}.key").read_text() == (first.test_parts / f"{stem}.key").read_text()
    marked = read_table(shared / stem).assign(travelled=-1.0)
    marked.to_parquet(shared / f"{stem}.parquet", index=False)
    second = StudyFolder(tmp_path / "second")
    run_jobs(jobs, second, 1, "test", shared)
    assert (read_table(second.test_parts / stem)["travelled"] == -1.0).all()  # copied
    other = driver_jobs(TestConfig(episodes=2, cases=("e",), reference_drivers=("idm_true",),
                                   seed=7), experiments)
    third = StudyFolder(tmp_path / "third")
    run_jobs(other, third, 1, "test", shared)
    assert (read_table(third.test_parts / other[0].stem)["travelled"] > 0).all()  # run


def test_the_value_of_perception_over_seeds_from_a_constructed_table(tmp_path):
    from agent.analyse.sweep_report import _perception_over_seeds

    rows = []
    for seed, (on_e, on_blind) in {"1": (4, 0), "2": (3, 1), "3": (4, 4)}.items():
        for case, successes in (("e", on_e), ("blind", on_blind)):
            for ep in range(4):
                rows.append({"value:seed": seed, "experiment": "exp1", "case": case,
                             "episode": ep,
                             "outcome": "success" if ep < successes else "collision"})
    lines = _perception_over_seeds(SweepFolder(tmp_path), pd.DataFrame(rows))
    row = next(line for line in lines if line.startswith("| exp1 |"))
    # per seed: e 100/75/100 %, blind 0/25/100 %, gains +100/+50/0 %: mean +50 %
    assert row.startswith("| exp1 | 100%, 75%, 100% | 0%, 25%, 100% | +50% | [")
    per_seed = pd.read_parquet(tmp_path / "perception_per_seed.parquet")
    assert list(per_seed["success_gain"]) == [1.0, 0.5, 0.0]
    only_e = pd.DataFrame(rows)[lambda t: t["case"] == "e"]
    assert _perception_over_seeds(SweepFolder(tmp_path), only_e) == []


def test_a_seed_sweep_report_opens_with_the_information_over_seeds(tmp_path):
    """Each point's episodes, information controls and redundancy table are gathered
    (constructed point folders of the shipped study) into the report's first section."""
    from agent.analyse.sweep_report import _information_over_seeds, _seed_sweep_experiments
    from agent.config import load_study
    from agent.run_folder import StudyFolder, resolved_study, save_config
    from agent.tables import write_table
    from tests.tables import mpc_episodes, told_episodes

    jobs, results, frames = [], [], []
    for seed, (e3_wins, zeros_wins) in {"1": (8, 10), "2": (6, 8)}.items():
        root = tmp_path / "points" / f"p00{seed}__seed-{seed}"
        save_config(root, resolved_study(*load_study(CONFIGS / "study.yaml")))
        point = StudyFolder(root)
        episodes = pd.DataFrame(mpc_episodes(int(seed), e3_wins, 4)).drop(columns="value:seed")
        write_table(episodes, point.episodes)
        write_table(pd.DataFrame(told_episodes(seed, zeros_wins, 5)).drop(columns="value:seed"),
                    point.information_controls)
        write_table(pd.DataFrame([{"driver": "idm_true", "features": "observation",
                                   "target": "f1_hidden", "case": "all", "steps": 10,
                                   "accuracy": 0.7 if seed == "1" else 0.6,
                                   "base_rate": 0.6}]), point.redundancy_table)
        jobs.append((None, {"output": str(root)}, root.name, {"seed": seed}))
        results.append({"status": "done"})
        frames.append(episodes.assign(**{"value:seed": seed}))
    table = pd.concat(frames)
    experiments = _seed_sweep_experiments(table, jobs, results)
    lines = _information_over_seeds(SweepFolder(tmp_path), table, jobs, results, experiments)
    text = "\n".join(lines)
    assert lines[0] == "## The information over seeds: how redundant, how much it was worth"
    assert "under each driver's states: idm_true 65% (base rate 60%)." in lines[2]
    assert "exp3 − exp2 in MPC success +30% (BCa 95 % CI over 2 seeds [" in lines[2]
    assert "| success | +40%, +20% | +30% |" in text
    assert "| zeros | success | +0%, -20% | -10% |" in text
    assert "| idm_true | observation | 70%, 60% | 65% | 60% |" in text
    for table in ("information_per_seed", "information_controls_per_seed",
                  "redundancy_per_seed"):
        assert (tmp_path / f"{table}.parquet").is_file(), table
    assert "](figures/information_over_seeds.png)" in text
    assert (tmp_path / "figures" / "information_over_seeds.png").stat().st_size > 10_000
