"""Agent pieces on constructed inputs: metrics, selection, config handling, exploration."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np
import pytest

from agent.analyse.deviations import deviations
from agent.config import ExperimentConfig, ExplorationConfig, TestConfig, parse_sets
from agent.evaluate.metrics import Trace, episode_metrics
from agent.learners.policies import exploration_std
from agent.lifetime import WorkerError, portable_errors
from agent.train.selection import Candidate, choose, merge, update_top
from sumo_scenario.config import EnvConfig
from sumo_scenario.errors import UserError
from tests.runs import ROOT


def step(t, brake, speed, gap, case="e", travelled=0.0, throttle=0.0, time=None):
    return {"step": t, "time": t * 0.05 if time is None else time, "throttle": throttle,
            "brake": brake, "speed": speed, "gap": gap, "centre_distance": gap + 4.8,
            "front_in_reach": bool(gap + 2.4 < 40.0), "travelled": travelled, "case": case}


def test_metrics_from_a_known_trace():
    trace = Trace()
    rows = [step(1, 0.0, 2.0, 10.0, "e", 0.1), step(2, 0.5, 4.0, 6.0, "a", 0.3),
            step(3, 0.2, 3.0, float("nan"), "a", 0.45), step(4, 0.0, 1.0, 8.0, "e", 0.5)]
    for row, reward in zip(rows, (1.0, 2.0, 0.5, -50.0), strict=True):
        trace.add(row, reward)
    m = episode_metrics(trace, "collision")
    assert m["outcome"] == "collision"
    assert m["steps"] == 4 and m["travelled"] == 0.5
    assert m["brake_frequency"] == 0.5          # 2 of 4 steps brake
    assert m["mean_gap"] == pytest.approx(8.0)  # (10 + 6 + 8) / 3, the NaN step skipped
    assert m["mean_centre_distance"] == pytest.approx(12.8)
    assert m["mean_speed"] == pytest.approx(2.5)
    assert m["return"] == pytest.approx(-46.5)
    assert m["gap_in_e"] == pytest.approx(9.0) and m["gap_in_a"] == pytest.approx(6.0)
    assert math.isnan(m["gap_in_c"])
    assert m["late_steps"] == 0  # all four steps lie inside the first 20 s


def test_reach_counts_only_steps_after_the_start_up():
    trace = Trace()
    # 20.0 s is not after the start-up; a NaN gap (no front vehicle) is out of reach
    for t, time, gap in [(1, 19.0, 5.0), (2, 20.0, 5.0), (3, 21.0, 5.0), (4, 22.0, 39.0),
                         (5, 23.0, float("nan")), (6, 24.0, 30.0)]:
        trace.add(step(t, 0.0, 1.0, gap, time=time), 0.0)
    m = episode_metrics(trace, "success")
    assert (m["late_steps"], m["late_in_reach"]) == (4, 2)


def test_top_k_keeps_highest_returns_and_drops_the_rest():
    top: list[Candidate] = []
    dropped = []
    for episode, ret in enumerate([5.0, 9.0, 1.0, 9.0, 7.0, 2.0], start=1):
        top, out = update_top(top, Candidate(episode, ret, f"p{episode}"), k=3)
        dropped.append(out.episode if out else None)
    assert [c.episode for c in top] == [2, 4, 5]  # 9 (earlier first), 9, 7
    assert dropped == [None, None, None, 3, 1, 6]


def test_selection_picks_highest_validation_return():
    top = [Candidate(10, 900.0, "a"), Candidate(20, 850.0, "b"), Candidate(30, 800.0, "c")]
    assert choose({10: 100.0, 20: 400.0, 30: 399.0}, top).episode == 20
    # a tie in validation goes to the higher training return
    assert choose({10: 400.0, 20: 400.0, 30: 0.0}, top).episode == 10
    with pytest.raises(ValueError):
        choose({}, [])


def test_exploration_schedule_values():
    text = ExplorationConfig()
    assert [exploration_std(text, s) for s in (0, 499_999, 500_000, 1_000_000, 1_500_000,
                                                5_000_000)] == pytest.approx(
        [0.1, 0.1, 0.075, 0.05, 0.025, 0.025])
    code = ExplorationConfig(reading="variance")
    assert exploration_std(code, 0) == pytest.approx(math.sqrt(0.1))
    smooth = ExplorationConfig(schedule="linear")
    assert [exploration_std(smooth, s) for s in (0, 250_000, 499_999, 1_000_000, 1_500_000,
                                                  2_000_000)] == pytest.approx(
        [0.1, 0.0875, 0.1 - 0.025 * 499_999 / 500_000, 0.05, 0.025, 0.025])
    with pytest.raises(ValueError, match="reset_optimizer"):
        ExplorationConfig(schedule="linear", reset_optimizer=True)


def test_selection_with_validated_checkpoints_as_candidates():
    """The best periodic validations join the top-k by training return; one rule picks."""
    by_return: list[Candidate] = []
    validated: list[Candidate] = []
    # (episode, training return, periodic validation return or None)
    history = [(100, 700.0, 300.0), (150, 950.0, None), (200, 800.0, 820.0),
               (250, 940.0, None), (300, 600.0, 500.0), (350, 930.0, None),
               (400, 650.0, 810.0)]
    for episode, ret, val in history:
        by_return, _ = update_top(by_return, Candidate(episode, ret, f"r{episode}"), k=3)
        if val is not None:
            validated, _ = update_top(validated, Candidate(episode, ret, f"v{episode}", val),
                                      k=2, by="validation_return")
    assert [c.episode for c in by_return] == [150, 250, 350]
    assert [c.episode for c in validated] == [200, 400]
    candidates = merge(by_return, validated)
    assert [c.episode for c in candidates] == [150, 250, 350, 200, 400]
    # validation at selection: the periodically validated episode 200 is the best
    scores = {150: 100.0, 250: 90.0, 350: 80.0, 200: 820.0, 400: 810.0}
    assert choose(scores, candidates).episode == 200
    # without the validated candidates the rule picks among the top-3 by return only
    assert choose(scores, by_return).episode == 150
    # an episode in both lists is one candidate, with the first list's checkpoint
    both = merge([Candidate(5, 1.0, "top")], [Candidate(5, 1.0, "val", 3.0)])
    assert [c.path for c in both] == ["top"]


def test_set_overrides_parse_numbers_and_nesting():
    assert parse_sets(["learner.learning_rate=3e-5", "seed=4", "env.limits.t_max=900",
                       "name=abc"]) == {"learner": {"learning_rate": 3e-5}, "seed": 4,
                                        "env": {"limits": {"t_max": 900}}, "name": "abc"}
    with pytest.raises(UserError, match="KEY=VALUE"):
        parse_sets(["nonsense"])


def test_experiment_config_validates_env_and_lists_deviations():
    with pytest.raises(Exception, match="t_max"):
        ExperimentConfig(name="x", condition=1, env={"limits": {"t_max": "soon"}})
    config = ExperimentConfig(name="x", condition=1, learner={"learning_rate": 3e-4},
                              ppo={"n_epochs": 5}, reasons={"learner.learning_rate": "learns"})
    rows = {r["key"]: r for r in deviations(config)}
    assert rows["learner.learning_rate"]["reason"] == "learns"
    assert "learner.gamma" not in rows and "ppo.n_steps" not in rows
    assert np.isclose(rows["learner.learning_rate"]["paper"], 1e-5)
    # where the paper is silent, SB3's default is the reference
    assert rows["ppo.n_epochs"]["paper"] == "not stated (SB3 default 10)"
    assert rows["ppo.n_epochs"]["reason"] == "(no reason given in the config)"
    assert "env.action" not in rows
    # the shipped route file's leaders cruise at 2.1 m/s, first decided 4 m/s
    assert rows["leaders.cruise_speed"]["used"] == 2.1
    assert not any(k.startswith("leaders.") and k != "leaders.cruise_speed" for k in rows)
    assert "evaluation" not in rows
    sampled = ExperimentConfig(name="x", condition=1, evaluation="sampled")
    assert {r["key"]: r for r in deviations(sampled)}["evaluation"]["paper"] == "deterministic"


def test_test_chunks_act_as_their_experiment_says_and_are_keyed_by_it():
    """A model's test chunks carry its experiment's ``evaluation`` (drivers act as they
    do), and a chunk saved under one evaluation is not reused for the other."""
    import dataclasses

    from agent.config import TestConfig
    from agent.evaluate.testing import DRIVER, job_key, plan

    experiments = [ExperimentConfig(name="one", condition=1),
                   ExperimentConfig(name="two", condition=2, evaluation="sampled")]
    models = {"one": Path("one.zip"), "two": Path("two.zip")}
    jobs = plan(TestConfig(episodes=10, cases=("e",)), experiments, models, blind_speed=2.0)
    modes = {j.experiment if not j.model.startswith(DRIVER) else "driver": j.evaluation
             for j in jobs if j.protocol}
    assert modes == {"driver": "deterministic", "one": "deterministic", "two": "sampled"}
    other_way = {(j.experiment, j.evaluation) for j in jobs if not j.protocol}
    assert other_way == {("one", "sampled"), ("two", "deterministic")}
    assert len({j.stem for j in jobs}) == len(jobs)
    job = next(j for j in jobs if j.experiment == "two")
    digests = {"two.zip": "same bytes"}
    other = dataclasses.replace(job, evaluation="deterministic")
    assert job_key(job, digests) != job_key(other, digests)


def test_scenario_deviations_come_from_the_effective_env_and_are_listed_once():
    from agent.analyse.report import _deviation_table

    exps = [ExperimentConfig(name=n, condition=s, env={"action": "pedals",
                                                      "leaders": {"cruise_speed": 2.1}},
                             reasons={"leaders.cruise_speed": "the paper's code"})
            for n, s in (("x", 1), ("y", 2))]
    rows = {r["key"]: r for r in deviations(exps[0])}
    assert rows["env.action"]["used"] == "pedals" and rows["env.action"]["paper"] == "signed"
    assert rows["leaders.cruise_speed"]["used"] == 2.1
    assert rows["leaders.cruise_speed"]["paper"] == "not stated (decided default 4.0)"
    assert rows["leaders.cruise_speed"]["reason"] == "the paper's code"
    assert "leaders.decel" not in rows  # the route file's 3 m/s², the decided default's
    table = _deviation_table(exps)
    assert table.count("`leaders.cruise_speed`") == 1
    assert "| all | `leaders.cruise_speed` | not stated (decided default 4.0) | 2.1 |" in table
    # a traffic draw sets cruise speed, period and deceleration per episode: listed as
    # its ranges, with the draw's reason, not as the route file's values
    drawn = ExperimentConfig(name="u", condition=1, env={"traffic": {"cruise_speed": [2, 9]}},
                             reasons={"env.traffic": "uncertain traffic",
                                      "leaders.cruise_speed": "the paper's code"})
    rows = {r["key"]: r for r in deviations(drawn)}
    assert rows["leaders.cruise_speed"]["used"] == "drawn per episode from [2, 9]"
    assert rows["leaders.cruise_speed"]["reason"] == "uncertain traffic"
    assert rows["leaders.period"]["used"] == "drawn per episode from [6, 14]"


def test_collision_table_counts_partners_per_experiment_and_case():
    import pandas as pd

    from agent.analyse.report import collision_table

    episodes = pd.DataFrame({
        "experiment": ["exp3"] * 4 + ["exp1"] * 2,
        "case": ["b", "b", "b", "e", "a", "a"],
        "outcome": ["collision", "collision", "success", "collision", "collision", "timeout"],
        "collision_with": ["b", "f1", "", "b", "f1", ""],
    })
    lines = collision_table(episodes).splitlines()
    assert lines[2:] == ["| exp1 | a (VEXV) | 1 | f1: 1 |",
                         "| exp3 | b (XEVV) | 2 | b: 1, f1: 1 |",
                         "| exp3 | e (VEVV) | 1 | b: 1 |"]
    assert collision_table(episodes[episodes["outcome"] != "collision"]) is None
    assert collision_table(episodes.drop(columns="collision_with")) is None


def test_reach_note_names_agents_that_hang_back_beyond_the_mask():
    import pandas as pd

    from agent.analyse.report import reach_note

    exp1, exp2 = (ExperimentConfig(name=n, condition=s) for n, s in (("exp1", 1), ("exp2", 2)))
    episodes = pd.DataFrame({
        "experiment": ["exp1", "exp1", "exp2", "exp2", "idm_true", "exp1"],
        "case": ["e", "e", "e", "e", "e", "a"],
        "mean_gap": [50.0, 38.0, 10.0, 12.0, 7.0, 5.0],
        "mean_speed": [2.0, 2.2, 3.0, 3.0, 2.8, 9.0],
    })
    note = reach_note(episodes, [exp1, exp2])
    assert ("exp1 (2.1 m/s, front vehicle 44 m ahead on average, beyond the mask's 40 m in "
            "50% of the episodes)") in note
    assert "exp2" not in note and "`idm_true`, which follows the leaders, drives 2.8 m/s at 7 m" \
        in note
    close = episodes.assign(mean_gap=episodes["mean_gap"].clip(upper=30))
    assert reach_note(close, [exp1, exp2]) is None


def test_against_value_draws_the_swept_value(tmp_path):
    import pandas as pd

    from agent.analyse.figures import against_value

    table = pd.DataFrame({"value:env.uncertainty.miss_rate": ["0.0", "0.5", "0.0", "0.5"],
                          "experiment": "exp3", "case": ["a", "a", "s4", "s4"],
                          "outcome": ["success", "collision", "success", "success"],
                          "brake_frequency": [0.0, 0.3, 0.0, 0.1],
                          "mean_gap": [70.0, 12.0, 72.0, 25.0]})
    path = against_value(table, "env.uncertainty.miss_rate", tmp_path / "f.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(KeyError, match="mean_gap"):  # the gap panel reads its column
        against_value(table.drop(columns="mean_gap"), "env.uncertainty.miss_rate",
                      tmp_path / "g.png")


def test_experiment_files_share_one_base(tmp_path):
    from agent.config import load_experiment
    from sumo_scenario.errors import UserError

    configs = Path(__file__).resolve().parents[1] / "configs"
    loaded = [load_experiment(configs / f"exp{i}.yaml") for i in (1, 2, 3)]
    # one seed for all: seed s of configs/study-seeds.yaml is the default study at seed s
    assert [(e.name, e.condition, e.seed) for e in loaded] == [("exp1", 1, 1), ("exp2", 2, 1),
                                                              ("exp3", 3, 1)]
    assert loaded[0].ppo == loaded[1].ppo == loaded[2].ppo
    assert loaded[0].learner == loaded[1].learner == loaded[2].learner
    assert loaded[0].learner.learning_rate == 3e-4  # from base.yaml, not the model's default
    (tmp_path / "a.yaml").write_text("base: b.yaml\nname: x\ncondition: 1\n"
                                     "ppo: {n_epochs: 3}\n")
    (tmp_path / "b.yaml").write_text("ppo: {n_epochs: 7, batch_size: 32}\nseed: 9\n")
    merged = load_experiment(tmp_path / "a.yaml")
    assert (merged.ppo.n_epochs, merged.ppo.batch_size, merged.seed) == (3, 32, 9)
    (tmp_path / "b.yaml").write_text("base: a.yaml\n")
    with pytest.raises(UserError, match="loop"):
        load_experiment(tmp_path / "a.yaml")


def test_a_run_folder_is_reused_only_for_the_same_config(tmp_path):
    import yaml

    from agent.run_folder import check_same_config
    from sumo_scenario.errors import UserError

    config = ExperimentConfig(name="x", condition=1).model_dump(mode="json")
    check_same_config(tmp_path / "config.yaml", config)  # nothing saved yet: fine
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    check_same_config(tmp_path / "config.yaml", config)
    changed = ExperimentConfig(name="x", condition=1, env={"action": "pedals"}
                               ).model_dump(mode="json")
    with pytest.raises(UserError, match="another config") as err:
        check_same_config(tmp_path / "config.yaml", changed)
    assert err.value.key == "env.action"
    # a folder saved before a key existed: the key counts at its default
    older = {**config, "ppo": {k: v for k, v in config["ppo"].items() if k != "target_kl"}}
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(older, sort_keys=False))
    check_same_config(tmp_path / "config.yaml", config)
    check_same_config(tmp_path / "config.yaml", {**config, "reasons": {"x": "reworded"}})
    with pytest.raises(UserError, match="target_kl"):
        check_same_config(tmp_path / "config.yaml", ExperimentConfig(
            name="x", condition=1, ppo={"target_kl": 0.01}).model_dump(mode="json"))
    # a folder saved when the condition was called "scenario" resumes; a user's config
    # with the former names reads the same
    former = {("scenario" if k == "condition" else k): v for k, v in config.items()}
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(former, sort_keys=False))
    check_same_config(tmp_path / "config.yaml", config)
    assert ExperimentConfig(name="x", scenario=2).condition == 2
    assert TestConfig(scenario4=False).condition4 is False
    assert EnvConfig(scenario=3) == EnvConfig(condition=3)


def test_the_learner_keys_former_place_under_ppo_reads_as_learner(tmp_path):
    """``ppo.learning_rate`` and the other learner keys an earlier version kept under
    ``ppo:``: a saved run folder resumes, a study's saved overrides compare equal, an
    older file's value wins over its new base's, and the reasons follow their keys."""
    import yaml

    from agent.config import StudyConfig, load_experiment
    from agent.run_folder import check_same_config, check_same_study, resolved_study

    now = ExperimentConfig(name="x", condition=1, learner={"learning_rate": 3e-5,
                                                            "gamma": 0.99},
                           ppo={"n_epochs": 3}, reasons={"learner.gamma": "why"})
    former = ExperimentConfig(name="x", condition=1, ppo={"learning_rate": 3e-5,
                                                         "gamma": 0.99, "n_epochs": 3},
                              reasons={"ppo.gamma": "why"})
    assert former == now
    assert "gamma" not in now.ppo.model_dump()
    dump = now.model_dump(mode="json")
    saved = {**dump, "learner": {}, "ppo": {**dump["ppo"], **dump["learner"]}}
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(saved, sort_keys=False))
    check_same_config(tmp_path / "config.yaml", dump)
    (tmp_path / "base.yaml").write_text("learner: {learning_rate: 3.0e-4}\n")
    (tmp_path / "old.yaml").write_text("base: base.yaml\nname: x\ncondition: 1\n"
                                       "ppo: {learning_rate: 1.0e-5}\n")
    assert load_experiment(tmp_path / "old.yaml").learner.learning_rate == 1e-5
    study = StudyConfig(experiments=["e.yaml"], overrides={"learner": {"gamma": 0.99}})
    old = {**study.model_dump(mode="json"), "overrides": {"ppo": {"gamma": 0.99}}}
    root = tmp_path / "study"
    root.mkdir()
    (root / "config.yaml").write_text(yaml.safe_dump(
        {"study": old, "experiments": {"x": saved}}, sort_keys=False))
    check_same_study(root, resolved_study(study, [now]))

def test_blind_control_table_and_the_does_as_well_blind_statement():
    import pandas as pd

    from agent.analyse.report import perception_rows, perception_section

    def rows(name, case, outcomes):
        return [{"experiment": name, "case": case, "outcome": o} for o in outcomes]

    table = pd.DataFrame(
        rows("seer", "e", ["success"] * 10) + rows("seer", "blind", ["collision"] * 10)
        + rows("numb", "e", ["success"] * 9 + ["collision"])
        + rows("numb", "blind", ["success"] * 8 + ["collision"] * 2)
        + rows("idm_true", "e", ["success"] * 10) + rows("idm_true", "blind", ["collision"] * 10)
        + rows("untested", "e", ["success"] * 10))
    by_name = {r["experiment"]: r for r in perception_rows(table)}
    assert set(by_name) == {"seer", "numb", "idm_true"}  # no blind test: no row
    assert by_name["seer"]["success_gain"] == 1.0 and by_name["seer"]["collision_gain"] == 1.0
    assert by_name["numb"]["success_gain"] == pytest.approx(0.1)  # at the margin: as well
    text = "\n".join(perception_section(table, ["seer", "numb"]))
    assert "| seer | 100% | 0% | 0% | 100% | +100% |" in text
    assert "**numb did as well blind" in text and "seer did" not in text
    assert "idm_true did" not in text  # reference drivers are not agents
    assert "was not run" in "\n".join(perception_section(table[table["case"] == "e"], ["x"]))


def test_a_missing_or_corrupted_resume_state_is_one_clear_error(tmp_path):
    from agent.run_folder import ExperimentFolder
    from agent.train.training import _load_resume_snapshot

    paths = ExperimentFolder(tmp_path)
    paths.checkpoints.mkdir()
    state = {"model": "model-00001.zip", "resume": "resume-00001.pkl"}
    with pytest.raises(UserError, match=r"resume-00001\.pkl, which is missing"):
        _load_resume_snapshot(paths, state)
    paths.resume_file(1).write_bytes(b"not a pickle")
    with pytest.raises(UserError, match="not a readable resume state") as error:
        _load_resume_snapshot(paths, state)
    assert str(paths.resume_file(1)) in str(error.value)
    assert _load_resume_snapshot(paths, {"model": "latest.zip"}) is None  # an older folder


def test_resuming_with_other_versions_warns_and_keeps_the_earlier_record(tmp_path, caplog):
    from agent.run.study import record_versions

    path = tmp_path / "versions.json"
    first = {"commit": "abc1234", "processor": "AMD EPYC", "torch": "2.13.0"}
    record_versions(path, first)
    record_versions(path, dict(first))  # resumed with the same code: nothing to say
    assert json.loads(path.read_text()) == first and not caplog.records
    second = {**first, "commit": "def5678"}
    with caplog.at_level(logging.WARNING, logger="pudrive"):
        record_versions(path, second)
    assert "commit abc1234 -> def5678" in caplog.text and "processor" not in caplog.text
    assert json.loads(path.read_text()) == {**second, "earlier": [first]}
    third = {**second, "processor": "Intel Xeon"}
    record_versions(path, third)
    assert json.loads(path.read_text()) == {**third, "earlier": [first, second]}


@portable_errors
def _ask_libsumo_without_a_simulation() -> float:
    import libsumo

    return libsumo.vehicle.getSpeed("ego")


@portable_errors
def _refuse(message: str) -> None:
    raise UserError(message, "road.rou.xml", "departPos")


def test_an_error_raised_by_libsumo_in_a_worker_arrives_as_its_own_message():
    import concurrent.futures as cf
    import multiprocessing as mp

    with cf.ProcessPoolExecutor(1, mp_context=mp.get_context("forkserver")) as pool:
        # libsumo's exceptions do not pickle: without the guard a TypeError about pickling
        with pytest.raises(WorkerError, match="FatalTraCIError: A network was not yet"):
            pool.submit(_ask_libsumo_without_a_simulation).result()
        with pytest.raises(UserError) as refused:  # one that pickles travels as itself
            pool.submit(_refuse, "past the road's end").result()
    assert refused.value.key == "departPos" and str(refused.value) == (
        "road.rou.xml: departPos: past the road's end")


def test_a_full_device_is_one_line_and_leaves_the_file_as_it_was(tmp_path, monkeypatch):
    import errno
    import shutil
    from collections import namedtuple

    from agent import tables

    path = tmp_path / "state.json"
    tables.write_text(path, "before\n")

    def full(tmp):
        tmp.write_text("half")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(UserError, match=r"no space left on the device writing state\.json; "):
        tables.atomic_write(path, full)
    assert path.read_text() == "before\n" and sorted(p.name for p in tmp_path.iterdir()) == [
        "state.json"]  # no temporary file left

    def torch_full(tmp):  # what torch.save raises on a full device
        raise RuntimeError("[enforce fail at inline_container.cc:672] . PytorchStreamWriter "
                           "failed writing file data/0: file write failed")

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda folder: usage(10**9, 10**9, 4096))
    with pytest.raises(UserError, match="no space left"):
        tables.atomic_write(path, torch_full)
    monkeypatch.setattr(shutil, "disk_usage", lambda folder: usage(10**9, 0, 10**9))
    with pytest.raises(RuntimeError, match="enforce fail"):  # not full: a real error
        tables.atomic_write(path, torch_full)


def test_writing_a_report_needs_neither_torch_nor_stable_baselines3():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", (
        "import sys, agent.analyse.report\n"
        "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))")],
        capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]", done.stdout


@pytest.mark.parametrize("command", [
    ["study", "{bad}"], ["sweep", "{bad}"], ["train", "{bad}"],
    ["study", "configs/smoke.yaml", "--set", "learner.learning_rate=inf"]])
def test_a_refused_config_is_refused_before_torch_is_loaded(tmp_path, command):
    """A config the CLI refuses is refused in about a second: neither torch nor
    stable_baselines3 is imported before the config is read."""
    import subprocess
    import sys

    bad = tmp_path / "bad.yaml"
    bad.write_text("experiments: []\nbase: x\nname: x\n")
    args = [part.format(bad=bad) for part in command]
    done = subprocess.run([sys.executable, "-c", (
        f"import sys\nfrom agent.cli import main\ncode = main({args!r})\n"
        "print(code, sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))"
    )], capture_output=True, text=True, check=True, cwd=ROOT)
    assert done.stdout.strip() == "2 []", (done.stdout, done.stderr[-2000:])


def test_every_worker_starts_with_torch_sb3_and_libsumo_loaded():
    """Pools start their workers from a forkserver that imported the heavy modules once
    (``worker_context``), a pool whose workers build models also PyTorch's compiler
    stack (which an optimiser imports); a plain forkserver's worker starts without them.
    Each in a fresh interpreter: a process starts its forkserver once, with the preload
    then."""
    import subprocess
    import sys

    check = ("[name in __import__('sys').modules for name in "
             "('torch', 'stable_baselines3', 'libsumo', 'agent.evaluate.testing', "
             "'torch._dynamo')]")
    found = {}
    for how in ("worker_context()", "worker_context(models=True)",
                "multiprocessing.get_context(START_METHOD)"):
        code = ("import concurrent.futures as cf, multiprocessing\n"
                "from agent.lifetime import START_METHOD, worker_context\n"
                f"with cf.ProcessPoolExecutor(1, mp_context={how}) as pool:\n"
                f"    print(pool.submit(eval, {check!r}).result())\n")
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=300, check=False)
        assert done.returncode == 0, done.stderr[-2000:]
        found[how] = done.stdout.strip()
    assert found["worker_context()"] == "[True, True, True, True, False]"
    assert found["worker_context(models=True)"] == "[True, True, True, True, True]"
    assert found["multiprocessing.get_context(START_METHOD)"] == \
        "[False, False, False, False, False]"


def test_a_study_whose_overrides_resolve_to_the_same_experiments_reuses_their_trainings(
        tmp_path):
    """A folder trained under one study's overrides (a sweep point's values on a base)
    holds the trainings of another study whose overrides resolve to the same experiments:
    it is tested again, not refused; an experiment that resolves otherwise is refused."""
    from agent.config import StudyConfig
    from agent.run_folder import check_same_study, resolved_study, save_config
    from sumo_scenario.errors import UserError

    trained = ExperimentConfig(name="x", condition=1, total_steps=5, ppo={"gae_lambda": 0.99})
    point = StudyConfig(experiments=["e.yaml"], overrides={"total_steps": 5})
    save_config(tmp_path, resolved_study(point, [trained]))
    study = StudyConfig(experiments=["e.yaml"],
                        overrides={"total_steps": 5, "ppo": {"gae_lambda": 0.99}},
                        test={"episodes": 7})
    change = check_same_study(tmp_path, resolved_study(study, [trained]))
    assert change is not None and "overrides" in change  # tested again, the same trainings
    other = trained.model_copy(update={"ppo": trained.ppo.model_copy(
        update={"gae_lambda": 0.95})})
    with pytest.raises(UserError, match="gae_lambda"):
        check_same_study(tmp_path, resolved_study(study, [other]))


def test_a_study_folders_wall_times_add_up_over_its_runs_and_a_retest_keeps_the_training(
        tmp_path):
    """A resumed study's timings count its earlier runs' work; testing again under
    another protocol drops the test stages' times and keeps the training's."""
    import time

    from agent.run.study import add_time
    from agent.run_folder import StudyFolder
    from agent.tables import read_json

    folder = StudyFolder(tmp_path)
    add_time(folder, "train_s", time.perf_counter() - 2.0)
    add_time(folder, "train_s", time.perf_counter() - 3.0)  # the resumed run's
    add_time(folder, "test_s", time.perf_counter() - 1.0)
    add_time(folder, "redundancy_s", time.perf_counter() - 1.0)
    timings = read_json(folder.timings)
    assert 5.0 <= timings["train_s"] < 5.5 and 1.0 <= timings["test_s"] < 1.5
    folder.forget_tests()
    assert read_json(folder.timings) == {"train_s": timings["train_s"]}
