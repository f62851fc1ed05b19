"""The benchmark scripts run, print the machine and versions, and write their figures
as JSON (timings are measured by the scripts, never asserted here)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(module: str, *args: str, tmp_path: Path) -> tuple[str, dict]:
    out = tmp_path / f"{module}.json"
    done = subprocess.run([sys.executable, "-m", f"benchmarks.{module}", *args,
                           "--json", str(out)], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout, json.loads(out.read_text(encoding="utf-8"))


def test_env_benchmark_reports_every_figure(tmp_path):
    stdout, data = _run("env_throughput", "--steps", "200", "--repeats", "1",
                        tmp_path=tmp_path)
    assert stdout.startswith("machine: ") and "libsumo" in stdout
    assert data["cores"] >= 1 and data["versions"]["numba"]
    figures = data["figures"]
    assert figures["env_steps_per_s"] > 0 and figures["bare_steps_per_s"] > 0
    assert set(figures["step_us"]) == {"0", "10", "50", "200"}
    assert figures["sumo_calls_us"] > 0 and "libsumo calls of one env step" in stdout
    assert figures["reload_ms"] > 0 and "SUMO's reload of the scene" in stdout
    floor_us = figures["sumo_calls_us"] + figures["reload_ms"] * 1e3 * figures["resets"] / 200
    assert figures["libsumo_ceiling_steps_per_s"] == 1e6 / floor_us
    assert figures["env_over_bare"] == figures["env_steps_per_s"] / figures["bare_steps_per_s"]
    mixed = figures["interleaved_step_us"]
    assert min(mixed["alone"], mixed["after_actor"], mixed["after_read"]) > 0
    assert 0.5 < mixed["actor_weights_MB"] < 2  # the 500-300-100 actor: 0.94 MB
    assert "step time after one actor forward" in stdout
    for mode in ("blocking", "polling"):
        worker = figures["worker_us"][mode]
        assert worker["round_trip"] > worker["worker_step"] > 0  # the trip holds the step
        assert f"step through a pipe to a worker process, {mode}" in stdout


def test_training_benchmark_reports_every_env_and_phase(tmp_path):
    tiny = tmp_path / "tiny.yaml"  # experiment 3, short rollouts; two null-env episodes
    tiny.write_text(f"base: {ROOT / 'configs' / 'exp3.yaml'}\n"
                    "ppo: {n_steps: 128, batch_size: 64, n_epochs: 1}\n")
    stdout, data = _run("train_throughput", "--config", str(tiny), "--steps", "1600",
                        "--repeats", "1", tmp_path=tmp_path)
    assert "ratio real / null" in stdout and "ratio worker / real" in stdout
    assert "ratio bare libsumo loop / null" in stdout
    assert "ratio bare loop with the real env's episodes / null" in stdout
    figures = data["figures"]
    for env in ("real", "null", "bare", "bare_episodes", "worker"):
        assert figures[env]["steps_per_s"] > 0
        assert figures[env]["rollout_us"] > 0 and figures[env]["update_us"] > 0
    assert figures["null"]["steps_per_episode"] == 800  # the null env's episodes
    assert figures["over_ceiling"]["real"] == (figures["real"]["steps_per_s"]
                                               / figures["bare_episodes"]["steps_per_s"])
    assert figures["update_gflops"] > 0 and figures["matmul_gflops"] > 0
    assert "ratios / the ceiling" in stdout and "GFLOP/s against" in stdout
    assert figures["bare_episodes_over_null"] == (figures["bare_episodes"]["steps_per_s"]
                                                  / figures["null"]["steps_per_s"])
    assert min(data["figures"]["actor_forward_us"].values()) > 0
    assert "ratio history with encoded past masks / real (aim >= 0.9)" in stdout
    assert figures["encoded_over_real"] == (figures["encoded"]["steps_per_s"]
                                            / figures["real"]["steps_per_s"])
    assert "actor forward at batch 1" in stdout
    # the stabilised learner's row: the calibration study's learner keys on the same env
    assert "ratio stabilised learner / real (aim >= 0.95)" in stdout
    assert figures["stabilised_over_real"] == (figures["stabilised"]["steps_per_s"]
                                               / figures["real"]["steps_per_s"])
    # and on the null env (its own cost: the null row's episodes), and with the Beta
    assert "ratio stabilised learner on the null env / null" in stdout
    assert figures["stabilised_null"]["steps_per_episode"] == 800
    assert figures["stabilised_null_over_null"] == (figures["stabilised_null"]["steps_per_s"]
                                                    / figures["null"]["steps_per_s"])
    assert "ratio stabilised learner with the learned Beta / real" in stdout
    assert figures["stabilised_beta"]["steps_per_s"] > 0
    # the history's own cost: the env's row drives the one-frame row's very episodes
    own = figures["history_own_cost"]
    assert own["same_episodes"] is True
    assert figures["history_env"]["reward_sum"] == figures["real"]["reward_sum"] != 0
    assert min(own["whole"], own["encoded"], own["learner_whole"]) > 0
    assert "the history's own cost on identical episodes" in stdout
    # the whole-training row: the committed study's trainings, 2e6 steps each
    assert "ratio bare loop with a whole training's episodes / null" in stdout
    assert figures["bare_training"]["steps_per_s"] > 0
    assert figures["bare_training_over_null"] == (figures["bare_training"]["steps_per_s"]
                                                  / figures["null"]["steps_per_s"])
    one = figures["one_update_us"]
    updates = sorted(figures[env]["update_us"] for env in ("real", "null", "bare",
                                                           "bare_episodes", "worker",
                                                           "bare_training", "history_env"))
    assert one == updates[3]  # the median of the seven one-frame rows' updates
    assert set(figures["over_null_one_update"]) == {"real", "bare", "bare_episodes", "worker",
                                                    "bare_training", "history_env"}
    assert figures["over_null_one_update"]["real"] == (
        (figures["null"]["rollout_us"] + one) / (figures["real"]["rollout_us"] + one))
    assert "one update time for all" in stdout
    episodes = [pd.read_csv(ROOT / "results/study" / exp / "train_episodes.csv")
                for exp in ("exp1", "exp2", "exp3")]
    assert figures["study_steps_per_episode"] == pytest.approx(
        sum(e["length"].sum() for e in episodes) / sum(len(e) for e in episodes), rel=1e-12)


def test_the_stabilised_pairs_give_each_pairs_ratio_and_their_median(tmp_path):
    tiny = tmp_path / "tiny.yaml"
    tiny.write_text(f"base: {ROOT / 'configs' / 'exp3.yaml'}\n"
                    "ppo: {n_steps: 128, batch_size: 64, n_epochs: 1}\n")
    stdout, data = _run("train_throughput", "--config", str(tiny), "--steps", "512",
                        "--stabilised-pairs", "3", "--set", "ppo.gae_lambda=0.99",
                        "--set", "env.critic_state=true", tmp_path=tmp_path)
    figures = data["figures"]
    # a calibration point's values on top of the stabilised learner, as trained
    assert figures["sets"] == {"ppo": {"gae_lambda": 0.99}, "env": {"critic_state": True}}
    trained = figures["stabilised_config"]
    assert trained["ppo.gae_lambda"] == 0.99 and trained["env.critic_state"] is True
    assert trained["learner.normalize_observations"] is True
    for env in ("real", "null"):
        ratios = figures[f"stabilised_{env}_ratios"]
        assert len(ratios) == 3 and min(ratios) > 0
        assert figures[f"stabilised_over_{env}"] == sorted(ratios)[1]
        for phase in ("rollout", "update"):
            assert math.isfinite(figures[f"stabilised_{env}_extra_{phase}_us"])
        assert f"default, {env} env, median of 3 pairs" in stdout
    assert "ratio real / null" not in stdout  # the pairs alone


def test_whole_training_episodes_are_every_experiments_steps_over_its_episodes(tmp_path):
    from agent.tables import write_table
    from benchmarks.train_throughput import study_episode_steps

    assert study_episode_steps(tmp_path) is None  # no trainings: the row is skipped
    write_table([{"length": 100}, {"length": 300}], tmp_path / "exp1" / "train_episodes")
    write_table([{"length": 800}], tmp_path / "exp2" / "train_episodes")
    (tmp_path / "test").mkdir()
    assert study_episode_steps(tmp_path) == 400.0
    assert study_episode_steps(tmp_path / "missing") is None


def test_history_own_cost_adds_the_envs_and_the_learners_extra_time_per_step():
    from benchmarks.train_throughput import history_own_cost

    def row(steps_per_s, episode=300.0):
        return {"steps_per_s": steps_per_s, "steps_per_episode": episode, "reward_sum": -7.5}

    # one frame 1,000 us per step (null 500); the env keeps the past masks in +100 us,
    # the learner fed them whole +500 us (null 1,000 us), encoded +250 us (750 us)
    figures = {"real": row(1000.0), "null": row(2000.0, 800.0),
               "history_env": row(1e6 / 1100), "history_null": row(1000.0, 800.0),
               "encoded_null": row(1e6 / 750, 800.0)}
    own = history_own_cost(figures)
    assert own["env_us"] == pytest.approx(100.0)
    assert own["same_episodes"] is True
    assert own["learner_whole"] == 0.5 and own["learner_encoded"] == pytest.approx(2 / 3)
    assert own["whole"] == pytest.approx(1000 / 1600)
    assert own["encoded"] == pytest.approx(1000 / 1350)
    figures["history_env"]["reward_sum"] = -7.25
    assert history_own_cost(figures)["same_episodes"] is False
    figures["history_env"]["reward_sum"] = -7.5
    figures["history_env"]["steps_per_episode"] = 301.0
    assert history_own_cost(figures)["same_episodes"] is False


def test_worker_startup_benchmark_times_both_modes(tmp_path):
    stdout, data = _run("worker_startup", "--workers", "2", "--repeats", "1",
                        tmp_path=tmp_path)
    figures = data["figures"]
    for mode in ("models", "preloaded", "plain"):
        assert figures[mode]["first_worker_s"] > 0 and figures[mode]["later_worker_s"] > 0
        assert f"{mode}: each later worker" in stdout
    assert figures["preloaded_over_plain"]["all_workers"] == (
        figures["preloaded"]["all_workers_s"] / figures["plain"]["all_workers_s"])
    assert figures["models_over_preloaded"]["all_workers"] == (
        figures["models"]["all_workers_s"] / figures["preloaded"]["all_workers_s"])
    assert "models / preloaded, all workers" in stdout
