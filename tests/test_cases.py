"""One table each: a case added to ``sumo_scenario/cases.py`` alone reaches the env, the
test tables, the report and the figures; a failure is its row and its entry in
``failures.py``; a metric is one row of ``agent/evaluate/metrics.py``; a learner is its
module and its line in ``agent/config.py``."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sumo_scenario import cases
from tests.runs import ROOT

#: One test process runs this module's tests: its module fixture is built once.
pytestmark = pytest.mark.xdist_group("cases")

ROW = ('    CaseRow("h", "f1 and every vehicle behind hidden", "removal", code="XEXV",\n'
       '            colour="#00bcd4", hides=("f1", "behind"), informed=True),\n')
ANCHOR = '    CaseRow("e", "correct perception"'
METRIC_ROW = ('    Metric("top_speed", "top speed [m/s]",\n'
              '           lambda t: float(np.max(t.column("speed"))), better="higher",\n'
              '           shown=("table",)),\n')
METRIC_ANCHOR = ")\n#: Each metric by its name."
LEARNER_ROW = ('    "ppo_twin": LearnerEntry("agent.learners.twin", "TwinLearner",\n'
               '                             get_args(ActionDistribution)),\n')
LEARNER_ANCHOR = '    "recurrent_ppo": LearnerEntry('
LEARNER_MODULE = textwrap.dedent('''
    """PPO under another name: a learner added in its module and its line."""

    from agent.learners.ppo import PpoLearner


    class TwinLearner(PpoLearner):
        name = "ppo_twin"
''').lstrip()

ENV_CHECK = textwrap.dedent("""
    import json
    import gymnasium as gym
    import numpy as np
    import sumo_scenario
    from sumo_scenario.config import EnvConfig

    seen = {}
    for perception in ("h", "e"):
        env = gym.make(sumo_scenario.ENV_ID, config={"perception": perception,
                                                     "uncertainty_info": True})
        obs, info = env.reset(seed=5)
        for _ in range(60):
            obs, *_ = env.step(np.array([0.5], dtype=np.float32))
        snap = env.unwrapped.snapshot()
        seen[perception] = {
            "hidden": sorted(r for r, h in zip(snap.roles, snap.hidden) if h),
            "leaders": sum(r == "leader" for r in snap.roles),
            "one_hot": obs[-len(EnvConfig().informed_cases):].tolist(),
            "informed": list(EnvConfig().informed_cases)}
        env.close()
    print(json.dumps(seen))
""")

FIGURE_CHECK = textwrap.dedent("""
    import json, sys
    import pandas as pd
    import agent.analyse.figures as figures

    labels = []
    def keep(fig, path):
        labels.extend(t.get_text() for ax in fig.axes for t in ax.get_xticklabels())
        labels.extend(ax.get_title() for ax in fig.axes)
    figures.save = keep
    episodes = pd.read_parquet(sys.argv[1])
    figures.outcome_rates(episodes, None)
    figures.boxplots(episodes, None)
    print(json.dumps(labels))
""")


def test_the_shipped_table_gives_the_lists_every_stage_uses():
    assert cases.FIXED == ("a", "b", "c", "d", "e", "g", "p", "x")
    assert cases.TESTED == ("a", "b", "c", "d", "e", "mpc", "blind")
    assert cases.ONE_HOT_ORDER == ("a", "b", "c", "d") and cases.FAILURES == ("g", "p", "x")
    assert cases.MPC_CASES == ("a", "b", "c", "d", "e")
    assert [cases.label(c) for c in ("a", "mpc", "blind", "g")] == [
        "a (VEXV)", "mpc (MPC)", "blind", "g (ghost)"]
    assert cases.ordered({"zz", "blind", "a"}) == ["a", "blind", "zz"]


def _insert(path: Path, anchor: str, text: str) -> None:
    source = path.read_text()
    assert anchor in source, (path, anchor)
    path.write_text(source.replace(anchor, text + anchor, 1))


@pytest.fixture(scope="module")
def with_case_h(tmp_path_factory) -> Path:
    """A copy of the project whose case table has one more row, ``h``, whose metric
    table one more row, ``top_speed``, and with one more learner, ``ppo_twin`` (its
    module and its line): the case alone reaches the env, whose code is untouched."""
    copy = tmp_path_factory.mktemp("added") / "repo"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns(
        ".git", ".venv", "runs", "results", "docs", "__pycache__", "*.egg-info", "site"))
    table = copy / "sumo_scenario" / "cases.py"
    text = table.read_text()
    assert ANCHOR in text
    table.write_text(text.replace(ANCHOR, ROW + ANCHOR, 1))
    _insert(copy / "agent" / "evaluate" / "metrics.py", METRIC_ANCHOR, METRIC_ROW)
    _insert(copy / "agent" / "config.py", LEARNER_ANCHOR, LEARNER_ROW)
    (copy / "agent" / "learners" / "twin.py").write_text(LEARNER_MODULE)
    return copy


def _run(copy: Path, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    done = subprocess.run([sys.executable, *args], cwd=copy, capture_output=True, text=True,
                          timeout=timeout, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    return done


def test_a_case_added_to_the_table_alone_hides_its_vehicles_and_is_told(with_case_h):
    seen = json.loads(_run(with_case_h, "-c", ENV_CHECK).stdout)
    assert seen["h"]["informed"] == ["a", "b", "c", "d", "h"]
    assert seen["h"]["hidden"] == ["follower", "leader"] and seen["h"]["leaders"] >= 2
    assert seen["e"]["hidden"] == []
    assert seen["h"]["one_hot"] == [0, 0, 0, 0, 1] and seen["e"]["one_hot"] == [0] * 5


def test_a_case_a_metric_and_a_learner_added_are_trained_tested_reported_and_drawn(
        with_case_h):
    out = with_case_h / "run"
    study = with_case_h / "tiny.yaml"
    study.write_text(
        f"output: {out}\nexperiments: [configs/exp3.yaml]\n"
        "test: {episodes: 1, cases: [h, e], condition4: false, traces: 1,"
        " both_ways: [e], information_controls: false,"
        " blind_search: {speeds: [2.0], episodes: 1}}\n"
        "redundancy: {episodes: 0}\n"
        "overrides:\n  total_steps: 256\n  n_envs: 1\n  algorithm: ppo_twin\n"
        "  ppo: {n_steps: 128, batch_size: 64, n_epochs: 1}\n"
        "  validation: {every_episodes: 1000, episodes: 1, top_k: 1}\n"
        "  env: {limits: {t_max: 400, t_bound: 200}}\n")
    _run(with_case_h, "-m", "agent.cli", "study", str(study))
    import pandas as pd

    episodes = pd.read_parquet(out / "test" / "episodes.parquet")
    assert set(episodes["case"]) == {"h", "e"}
    assert episodes["top_speed"].between(0, 14).all()  # the metric: a column of the tables
    report = (out / "report.md").read_text()
    assert "| exp3 | h (XEXV) |" in report
    header = next(ln for ln in report.splitlines()
                  if ln.startswith("| experiment | case | travelled"))
    assert header.endswith("| return | top_speed |")  # ... and of the report's metric table
    assert "| exp3 | `algorithm` | ppo | ppo_twin |" in report  # the learner, trained
    named = ("import sys; from agent.learners import learner_of_model; "
             "print(learner_of_model(sys.argv[1]).name)")
    model = _run(with_case_h, "-c", named, str(out / "exp3" / "model.zip")).stdout.strip()
    assert model == "ppo_twin"
    labels = json.loads(_run(with_case_h, "-c", FIGURE_CHECK,
                             str(out / "test" / "episodes.parquet")).stdout)
    assert "h (XEXV)" in labels and labels.index("h (XEXV)") < labels.index("e (VEVV)")


FAILURE_ROW = ('    CaseRow("z", "the mask blacked out", "failure", tag="blackout",\n'
               '            colour="#000080", tested=False),\n')
FAILURE_CODE = textwrap.dedent('''

    def _blackout(failures, mask):
        return np.full_like(mask, ROAD)


    FAILURES["z"] = Failure(corrupt=_blackout)
''')
FAILURE_CHECK = textwrap.dedent("""
    import json
    import gymnasium as gym
    import numpy as np
    import sumo_scenario
    from sumo_scenario.bev import ROAD

    env = gym.make(sumo_scenario.ENV_ID, config={
        "perception": "z", "uncertainty_info": True, "failures": {"extra_cases": ["z"]}})
    obs, info = env.reset(seed=5)
    for _ in range(20):
        obs, *_ = env.step(np.array([0.5], dtype=np.float32))
    cells = env.unwrapped.layout.cells
    print(json.dumps({"road": bool((obs[:cells] == ROAD).all()),
                      "one_hot": obs[-5:].tolist(), "case": info["case"]}))
""")


def test_a_failure_added_in_two_files_corrupts_the_mask_and_is_told(tmp_path):
    """A failure case is a row of the case table and an entry of ``failures.FAILURES``:
    the env applies it and an informed agent's one-hot has its entry."""
    copy = tmp_path / "repo"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns(
        ".git", ".venv", "runs", "results", "docs", "tests", "__pycache__", "*.egg-info",
        "site"))
    table = copy / "sumo_scenario" / "cases.py"
    table.write_text(table.read_text().replace(ANCHOR, FAILURE_ROW + ANCHOR, 1))
    failures = copy / "sumo_scenario" / "failures.py"
    text = failures.read_text()
    at = text.index("if set(FAILURES) != set(case_table.FAILURES):")
    failures.write_text(text[:at] + FAILURE_CODE.lstrip("\n") + "\n\n" + text[at:])
    seen = json.loads(_run(copy, "-c", FAILURE_CHECK).stdout)
    assert seen == {"road": True, "one_hot": [0, 0, 0, 0, 1], "case": "z"}
    # the table alone is refused at import: the env would not know what the case does
    failures.write_text(text)
    done = subprocess.run([sys.executable, "-c", "import sumo_scenario.env"], cwd=copy,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode != 0 and "failures.py applies" in done.stderr
