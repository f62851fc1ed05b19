"""One case table: a case added to ``sumo_scenario/cases.py`` alone reaches the env, the
test tables, the report and the figures."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sumo_scenario import cases
from tests.test_cli_study import ROOT

ROW = ('    CaseRow("h", "f1 and every vehicle behind hidden", "removal", code="XEXV",\n'
       '            colour="#00bcd4", hides=("f1", "behind"), informed=True),\n')
ANCHOR = '    CaseRow("e", "correct perception"'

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


@pytest.fixture(scope="module")
def with_case_h(tmp_path_factory) -> Path:
    """A copy of the project whose case table has one more row, ``h``."""
    copy = tmp_path_factory.mktemp("added") / "repo"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns(
        ".git", ".venv", "runs", "results", "docs", "__pycache__", "*.egg-info", "site"))
    table = copy / "sumo_scenario" / "cases.py"
    text = table.read_text()
    assert ANCHOR in text
    table.write_text(text.replace(ANCHOR, ROW + ANCHOR, 1))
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


def test_a_case_added_to_the_table_alone_is_tested_reported_and_drawn(with_case_h):
    out = with_case_h / "run"
    study = with_case_h / "tiny.yaml"
    study.write_text(
        f"output: {out}\nexperiments: [configs/exp3.yaml]\n"
        "test: {episodes: 1, cases: [h, e], condition4: false, traces: 1,"
        " both_ways: [e], information_controls: false,"
        " blind_search: {speeds: [2.0], episodes: 1}}\n"
        "redundancy: {episodes: 0}\n"
        "overrides:\n  total_steps: 256\n  n_envs: 1\n"
        "  ppo: {n_steps: 128, batch_size: 64, n_epochs: 1}\n"
        "  validation: {every_episodes: 1000, episodes: 1, top_k: 1}\n"
        "  env: {limits: {t_max: 400, t_bound: 200}}\n")
    _run(with_case_h, "-m", "agent.cli", "study", str(study))
    import pandas as pd

    episodes = pd.read_parquet(out / "test" / "episodes.parquet")
    assert set(episodes["case"]) == {"h", "e"}
    report = (out / "report.md").read_text()
    assert "| exp3 | h (XEXV) |" in report
    labels = json.loads(_run(with_case_h, "-c", FIGURE_CHECK,
                             str(out / "test" / "episodes.parquet")).stdout)
    assert "h (XEXV)" in labels and labels.index("h (XEXV)") < labels.index("e (VEVV)")
