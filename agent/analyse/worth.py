"""What seeing and being told are worth: the scripted yardsticks and the agents' share.

Four differences of paired test episodes, each in mean return, success share and mean
time to the goal [s] (over the successful episodes):

- the scripted value of perception: ``idm_mask`` on e − ``blind_best`` on e;
- the scripted value of information: ``idm_informed`` on MPC − the better (by mean
  return) of ``idm_mask`` and ``blind_best`` on MPC, the best uninformed scripted driver;
- the agents': experiment 1 on e − experiment 1 blind, and experiment 3 − experiment 2
  on MPC, each with its share of the scripted figure's return.

Every figure is also given as a share of ``idm_true``'s mean return on e, the task's
scale (the calibration's criteria, ``docs/calibration.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from agent.yardsticks import BLIND_BEST, IDM_INFORMED, IDM_MASK, IDM_TRUE
from sumo_scenario.cases import BLIND, MPC


@dataclass(frozen=True)
class Driving:
    """One model's or driver's episodes on one case, summarised."""

    mean_return: float
    success: float  # share
    collision: float  # share
    time_to_goal: float  # [s], mean over the successful episodes (NaN: none)


@dataclass(frozen=True)
class Worth:
    """One difference ``better − reference`` of :class:`Driving` figures."""

    name: str
    better: str  # who, on which case
    reference: str
    mean_return: float
    success: float  # points of share
    time_to_goal: float  # [s], negative: sooner


def driving(episodes: pd.DataFrame, who: str, case: str, step_length: float
            ) -> Driving | None:
    """``who`` on ``case`` (None when the table lacks it); ``step_length`` [s]."""
    rows = episodes[(episodes["experiment"] == who) & (episodes["case"] == case)]
    if rows.empty:
        return None
    done = rows[rows["outcome"] == "success"]
    time = float(done["steps"].mean()) * step_length if not done.empty else math.nan
    return Driving(float(rows["return"].mean()), float((rows["outcome"] == "success").mean()),
                   float((rows["outcome"] == "collision").mean()), time)


def difference(name: str, better: tuple[str, str], reference: tuple[str, str],
               episodes: pd.DataFrame, step_length: float) -> Worth | None:
    """``better`` − ``reference``, each ``(who, case)`` (None when either is missing)."""
    a, b = (driving(episodes, *x, step_length) for x in (better, reference))
    if a is None or b is None:
        return None
    return Worth(name, f"{better[0]} on {better[1]}", f"{reference[0]} on {reference[1]}",
                 a.mean_return - b.mean_return, a.success - b.success,
                 a.time_to_goal - b.time_to_goal)


def best_uninformed(episodes: pd.DataFrame, step_length: float) -> str | None:
    """The better of ``idm_mask`` and ``blind_best`` on MPC by mean return (None: neither
    was tested)."""
    found = {d: driving(episodes, d, MPC, step_length) for d in (IDM_MASK, BLIND_BEST)}
    found = {d: v for d, v in found.items() if v is not None}
    return max(found, key=lambda d: found[d].mean_return) if found else None


def scripted(episodes: pd.DataFrame, step_length: float) -> list[Worth]:
    """The scripted value of perception and of information (those the table allows)."""
    out = [difference("scripted value of perception", (IDM_MASK, "e"), (BLIND_BEST, "e"),
                      episodes, step_length)]
    uninformed = best_uninformed(episodes, step_length)
    if uninformed is not None:
        out.append(difference("scripted value of information", (IDM_INFORMED, MPC),
                              (uninformed, MPC), episodes, step_length))
    return [w for w in out if w is not None]


def agents(episodes: pd.DataFrame, condition_of: dict[str, int], step_length: float
           ) -> list[Worth]:
    """Experiment 1's value of perception (e − blind) and experiment 3 − 2 on MPC."""
    by_condition = {c: n for n, c in sorted(condition_of.items(), reverse=True)}
    out = []
    if 1 in by_condition:
        e1 = by_condition[1]
        out.append(difference("agent's value of perception", (e1, "e"), (e1, BLIND),
                              episodes, step_length))
    if 2 in by_condition and 3 in by_condition:
        out.append(difference("agent's value of information", (by_condition[3], MPC),
                              (by_condition[2], MPC), episodes, step_length))
    return [w for w in out if w is not None]


def scale(episodes: pd.DataFrame, step_length: float) -> float | None:
    """``idm_true``'s mean return on e: the task's scale (None when not tested)."""
    found = driving(episodes, IDM_TRUE, "e", step_length)
    return None if found is None else found.mean_return


def share(part: float, whole: float | None) -> float:
    """``part / whole`` (NaN when the whole is missing or zero)."""
    return part / whole if whole else math.nan


def section(episodes: pd.DataFrame, condition_of: dict[str, int], step_length: float,
            ) -> list[str]:
    """The report's first section: the scripted bounds, the agents' figures beside them
    and their share of the bound."""
    bounds = {w.name.removeprefix("scripted "): w for w in scripted(episodes, step_length)}
    if not bounds:
        return []
    whole = scale(episodes, step_length)
    lines = ["## What seeing and being told are worth", "",
             "Scripted drivers bound what an agent can gain on these episodes: the value of "
             "perception is what IDM on the perceived mask gains over the best blind "
             "constant speed on e; the value of information, what IDM that reads the one-hot "
             "gains on the MPC over the best uninformed scripted driver. The agents' figures "
             "are experiment 1 on e − blind and experiment 3 − experiment 2 on MPC; *share* "
             "is an agent's return difference over the scripted one. Time to goal: mean over "
             "the successful episodes [s].", "",
             "| figure | better | reference | return | success | time to goal [s] | "
             "of `idm_true`'s return | share of the scripted |",
             "|---|---|---|---|---|---|---|---|"]
    for w in [*bounds.values(), *agents(episodes, condition_of, step_length)]:
        bound = bounds.get(w.name.removeprefix("agent's "))
        part = "" if w.name.startswith("scripted") or bound is None else \
            _percent(share(w.mean_return, bound.mean_return))
        lines.append(f"| {w.name} | {w.better} | {w.reference} | {w.mean_return:+.1f} | "
                     f"{w.success:+.0%} | {_signed(w.time_to_goal)} | "
                     f"{_percent(share(w.mean_return, whole))} | {part} |")
    return [*lines, ""]


def _percent(value: float) -> str:
    return "–" if math.isnan(value) else f"{value:.0%}"


def _signed(value: float) -> str:
    return "–" if math.isnan(value) else f"{value:+.1f}"


#: A task in which seeing and being told are worth something, by the scripted drivers
#: alone (``docs/calibration.md``): each figure's bound.
PERCEPTION_SHARE = 0.15  # scripted value of perception ≥ this of idm_true's return
INFORMATION_SHARE = 0.05  # scripted value of information ≥ this of idm_true's return
IDM_TRUE_SUCCESS = 0.97  # idm_true on e succeeds at least this often
INFORMED_SUCCESS = 0.90  # idm_informed on MPC succeeds at least this often
BLIND_COLLISIONS = 0.10  # blind_best on e collides at most this often


def task_figures(episodes: pd.DataFrame, step_length: float) -> dict[str, float | bool]:
    """The task criteria's figures on one run's scripted drivers, and whether each holds
    (``passes``: all of them)."""
    values = {w.name: w for w in scripted(episodes, step_length)}
    whole = scale(episodes, step_length)
    true = driving(episodes, IDM_TRUE, "e", step_length)
    informed = driving(episodes, IDM_INFORMED, MPC, step_length)
    blind = driving(episodes, BLIND_BEST, "e", step_length)
    if whole is None or len(values) < 2 or None in (true, informed, blind):
        raise ValueError("the task criteria need idm_true, idm_mask and blind_best on e "
                         "and idm_informed on MPC")
    perception = values["scripted value of perception"]
    information = values["scripted value of information"]
    out: dict[str, float | bool] = {
        "idm_true_return": whole,
        "perception_return": perception.mean_return,
        "perception_share": share(perception.mean_return, whole),
        "perception_success": perception.success,
        "perception_time": perception.time_to_goal,
        "information_return": information.mean_return,
        "information_share": share(information.mean_return, whole),
        "information_success": information.success,
        "information_time": information.time_to_goal,
        "idm_true_success": true.success,
        "idm_informed_success": informed.success,
        "blind_best_collision": blind.collision,
    }
    out["i"] = out["perception_share"] >= PERCEPTION_SHARE
    out["ii"] = out["information_share"] >= INFORMATION_SHARE
    out["iii"] = (true.success >= IDM_TRUE_SUCCESS and informed.success >= INFORMED_SUCCESS)
    out["iv"] = blind.collision <= BLIND_COLLISIONS
    out["passes"] = all(out[k] for k in ("i", "ii", "iii", "iv"))
    return out


def task_table(rows: list[tuple[str, dict]]) -> list[str]:
    """Markdown: each run's (name, :func:`task_figures`) with the four criteria."""
    lines = [f"| run | `idm_true` return | (i) perception ≥ {PERCEPTION_SHARE:.0%} (success, "
             f"time [s]) | (ii) information ≥ {INFORMATION_SHARE:.0%} (success, time [s]) | "
             f"(iii) `idm_true` ≥ {IDM_TRUE_SUCCESS:.0%}, `idm_informed` ≥ "
             f"{INFORMED_SUCCESS:.0%} | (iv) `blind_best` collides ≤ {BLIND_COLLISIONS:.0%} "
             "| all |", "|---|---|---|---|---|---|---|"]
    mark = {True: "✓", False: "✗"}
    for name, f in rows:
        lines.append(
            f"| {name} | {f['idm_true_return']:.1f} | {f['perception_share']:.1%} "
            f"({f['perception_success']:+.0%}, {_signed(f['perception_time'])}) "
            f"{mark[f['i']]} | {f['information_share']:.1%} ({f['information_success']:+.0%}, "
            f"{_signed(f['information_time'])}) {mark[f['ii']]} | "
            f"{f['idm_true_success']:.0%}, {f['idm_informed_success']:.0%} {mark[f['iii']]} | "
            f"{f['blind_best_collision']:.0%} {mark[f['iv']]} | **{mark[f['passes']]}** |")
    return lines


def seed_rows(runs: list[tuple[str, pd.DataFrame, dict[str, int], float]]) -> pd.DataFrame:
    """Per run (name, test episodes, condition of each experiment, step length [s]): the
    scripted values and the agents' beside them, in return, with the agents' shares."""
    rows = []
    for name, episodes, condition_of, step in runs:
        row: dict[str, object] = {"point": name}
        bounds = {w.name.removeprefix("scripted value of "): w.mean_return
                  for w in scripted(episodes, step)}
        for w in agents(episodes, condition_of, step):
            kind = w.name.removeprefix("agent's value of ")
            row[f"agent {kind}"] = w.mean_return
            row[f"agent {kind} success"] = w.success
            if kind in bounds:
                row[f"scripted {kind}"] = bounds[kind]
                row[f"share of {kind}"] = share(w.mean_return, bounds[kind])
        rows.append(row)
    return pd.DataFrame(rows)


def seeds_section(table: pd.DataFrame, rng_seed: int = 0) -> list[str]:
    """Markdown: each seed's row of :func:`seed_rows`, then the mean and BCa 95 % CI
    over the seeds of every column."""
    import numpy as np

    from agent.analyse.seed_stats import bootstrap_ci

    columns = [c for c in table.columns if c != "point"]
    if table.empty or not columns:
        return []
    lines = ["## What seeing and being told are worth, by seed", "",
             "Return differences per seed (success in points), the scripted bound beside "
             "the agents' figure where the point tested the scripted drivers; the last row "
             "is the mean over the seeds with its BCa 95 % CI.", "",
             "| point | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    for _, row in table.iterrows():
        lines.append(f"| {row['point']} | " + " | ".join(_cell(c, row[c]) for c in columns)
                     + " |")
    summary = []
    for c in columns:
        values = pd.to_numeric(table[c], errors="coerce").dropna().to_numpy(float)
        if not len(values):
            summary.append("–")
            continue
        low, high = bootstrap_ci(values, np.random.default_rng(rng_seed))
        summary.append(f"{_cell(c, values.mean())} [{_cell(c, low)}, {_cell(c, high)}]")
    lines.append("| over seeds | " + " | ".join(summary) + " |")
    return [*lines, ""]


def _cell(column: str, value: object) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if column.endswith("success"):
        return f"{float(value):+.0%}"
    return f"{float(value):.0%}" if column.startswith("share") else f"{float(value):+.1f}"
