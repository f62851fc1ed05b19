"""``report.md`` of a study run: what was run, outcome rates, figures, hypotheses.

The report is a pure function of the run folder's configs and tables (no clock, no
host names), so the same seed and config give the same report.
"""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from agent.analyse import as_trained, claims, figures, hypotheses
from agent.analyse.deviations import deviations
from agent.analyse.gallery import gallery_section
from agent.evaluate.metrics import shown_in
from agent.run_folder import ExperimentFolder, StudyFolder, load_resolved
from agent.tables import read_json, read_table, with_suffix, write_text
from agent.train.selection import FINAL
from agent.yardsticks import described
from sumo_scenario.cases import label as case_label
from sumo_scenario.cases import ordered

log = logging.getLogger("pudrive")
OUTCOMES = ("success", "collision", "timeout", "stuck")


def make_figures(root: Path, names: list[str], condition_of: dict[str, int],
                 episodes: pd.DataFrame, traces: pd.DataFrame | None) -> dict[str, Path]:
    """Draw every figure the tables allow; returns name → path."""
    out = StudyFolder(root).figures
    train, validation = {}, {}
    for name in names:
        paths = ExperimentFolder(root / name)
        train[name] = _table_or_empty(paths.train_episodes)
        validation[name] = _table_or_empty(paths.validation)
    made = {"reward_progression": figures.reward_progression(train, validation,
                                                             out / "reward_progression.png"),
            "outcomes": figures.outcome_rates(episodes, out / "outcomes.png"),
            "boxplots": figures.boxplots(episodes, out / "boxplots.png")}
    if traces is not None and not traces.empty:
        made["front_distance"] = figures.front_distance(traces, "e", out / "front_distance.png")
        informed = [n for n in names if condition_of[n] == 3] or names
        made["mpc_episode"] = figures.mpc_episode(traces, informed[0], out / "mpc_episode.png")
    return made


def _table_or_empty(stem: Path) -> pd.DataFrame:
    path = with_suffix(stem, ".parquet")
    return read_table(stem) if path.is_file() else pd.DataFrame(
        columns=["episode", "return", "mean_return"])


def outcome_table(episodes: pd.DataFrame) -> str:
    """Markdown: success / collision / timeout / stuck shares per experiment and case."""
    lines = ["| experiment | case | episodes | " + " | ".join(OUTCOMES) + " |",
             "|---|---|---|" + "---|" * len(OUTCOMES)]
    for name in sorted(episodes["experiment"].unique()):
        sub = episodes[episodes["experiment"] == name]
        for case in ordered(set(sub["case"])):
            rows = sub[sub["case"] == case]
            shares = [f"{(rows['outcome'] == o).mean():.0%}" for o in OUTCOMES]
            lines.append(f"| {name} | {case_label(case)} | {len(rows)} | "
                         + " | ".join(shares) + " |")
    return "\n".join(lines)


def metric_table(episodes: pd.DataFrame) -> str:
    """Markdown: means of the behavioural metrics per experiment and case."""
    columns = tuple(m.name for m in shown_in("table"))
    lines = ["| experiment | case | " + " | ".join(columns) + " |",
             "|---|---|" + "---|" * len(columns)]
    grouped = episodes.groupby(["experiment", "case"])[list(columns)].mean()
    for (name, case), row in grouped.iterrows():
        lines.append(f"| {name} | {case_label(case)} | "
                     + " | ".join(f"{row[c]:.2f}" for c in columns) + " |")
    return "\n".join(lines)


def collision_table(episodes: pd.DataFrame) -> str | None:
    """Markdown: who the ego collided with (vehicle ids of the route file), per experiment
    and case; None when the table has no collisions or predates the column."""
    if "collision_with" not in episodes.columns:
        return None
    hits = episodes[episodes["outcome"] == "collision"]
    if hits.empty:
        return None
    counts = hits.groupby(["experiment", "case"])["collision_with"].value_counts()
    lines = ["| experiment | case | collisions | with (vehicle: count) |", "|---|---|---|---|"]
    for (name, case), rows in counts.groupby(level=[0, 1]):
        partners = ", ".join(f"{vid or 'unknown'}: {n}" for (_, _, vid), n in rows.items())
        lines.append(f"| {name} | {case_label(case)} | {rows.sum()} | {partners} |")
    return "\n".join(lines)


#: An agent within this many points of its e success and collision rates when blind
#: "does as well blind as on e".
BLIND_MARGIN = 0.10


def perception_rows(episodes: pd.DataFrame) -> list[dict]:
    """Per agent and reference driver tested on both e and blind: success and collision
    rates on each, and the differences e − blind (the value of perception)."""
    rows = []
    for name in sorted(episodes["experiment"].unique()):
        sub = episodes[episodes["experiment"] == name]
        on = {c: sub[sub["case"] == c]["outcome"] for c in ("e", "blind")}
        if on["e"].empty or on["blind"].empty:
            continue
        rates = {f"{o}_{c}": float((on[c] == o).mean()) for c in on
                 for o in ("success", "collision")}
        rows.append({"experiment": name, **rates,
                     "success_gain": rates["success_e"] - rates["success_blind"],
                     "collision_gain": rates["collision_blind"] - rates["collision_e"]})
    return rows


def perception_section(episodes: pd.DataFrame, agents: list[str]) -> list[str]:
    """The blind control: what the mask alone contributes, per agent and driver."""
    rows = perception_rows(episodes)
    if not rows:
        return ["The blind control (case `blind`, every vehicle but the ego removed from "
                "the mask) was not run: add `blind` to `test.cases` to measure what "
                "perception contributes.", ""]
    lines = ["| experiment | success e | success blind | collisions e | collisions blind | "
             "value of perception (success e − blind) |", "|---|---|---|---|---|---|"]
    blind_ok = []
    for r in rows:
        lines.append(f"| {r['experiment']} | {r['success_e']:.0%} | {r['success_blind']:.0%} "
                     f"| {r['collision_e']:.0%} | {r['collision_blind']:.0%} | "
                     f"{r['success_gain']:+.0%} |")
        if (r["experiment"] in agents and round(r["success_gain"], 9) <= BLIND_MARGIN
                and round(r["collision_gain"], 9) <= BLIND_MARGIN):
            blind_ok.append(r["experiment"])
    lines += ["", "In case `blind` every vehicle but the ego is removed from the mask (an "
              "informed agent is told its perception is correct), so the difference is what "
              "the mask alone contributes to each driver."]
    if blind_ok:
        lines += ["", f"**{', '.join(blind_ok)} did as well blind as on correct perception** "
                  f"(within {BLIND_MARGIN:.0%} in success and collision rate): "
                  "what the mask shows or hides cannot change how such an agent drives, so "
                  "its findings (H2–H6) cannot depend on perception in this run."]
    return [*lines, ""]


def reach_note(episodes: pd.DataFrame, experiments) -> str | None:
    """A sentence per learned agent that kept its front vehicle, on average over correct
    perception (case e), beyond the mask's reach ahead: such an agent barely sees the
    leaders, so removing them from the mask cannot change how it drives."""
    correct = episodes[episodes["case"] == "e"]
    far = []
    for e in experiments:
        rows = correct[correct["experiment"] == e.name]
        reach = e.env_config().bev.ahead
        if not rows.empty and rows["mean_gap"].mean() > reach:
            far.append(f"{e.name} ({rows['mean_speed'].mean():.1f} m/s, front vehicle "
                       f"{rows['mean_gap'].mean():.0f} m ahead on average, beyond the "
                       f"mask's {reach:.0f} m in {(rows['mean_gap'] > reach).mean():.0%} "
                       "of the episodes)")
    if not far:
        return None
    leaders = correct[correct["experiment"] == "idm_true"]
    contrast = (f" For contrast, `idm_true`, which follows the leaders, drives "
                f"{leaders['mean_speed'].mean():.1f} m/s at {leaders['mean_gap'].mean():.0f} "
                "m." if not leaders.empty else "")
    return ("**Reading the verdicts.** On correct perception these agents hang back beyond "
            "the mask's reach ahead: " + "; ".join(far) + ". Whatever the mask shows or "
            "hides of the leaders then barely reaches their decisions, so the findings that "
            "depend on perception (H2–H6) cannot show in this run." + contrast)


def write_report(root: Path) -> Path:
    """Write ``report.md`` (and the figures) for the study in ``root``."""
    study, experiments = load_resolved(root)
    names = [e.name for e in experiments]
    condition_of = {e.name: e.condition for e in experiments}
    episodes = read_table(StudyFolder(root).episodes)
    traces_path = StudyFolder(root).traces.with_suffix(".parquet")
    traces = read_table(StudyFolder(root).traces) if traces_path.is_file() else None
    made = make_figures(root, names, condition_of, episodes, traces)
    verdicts = hypotheses.evaluate(episodes, condition_of)
    parts = [
        "# Does knowledge about perceptual uncertainty help an agent? — study report",
        "",
        *smoke_banner(experiments),
        "This run reproduces on SUMO the study of the paper (CARLA). "
        "All numbers below come from this run folder's tables.",
        "",
        *_worth_section(root, episodes, experiments),
        *_information_section(root, episodes, experiments),
        *_redundancy_section(root),
        "## The value of perception: the blind control",
        "",
        *perception_section(episodes, names),
        *_learning_section(root, episodes, experiments),
        *as_trained.report_section(root, experiments, episodes),
        "## What was run",
        "",
        _run_table(root, experiments),
        "",
        f"Test protocol: {study.test.episodes} paired episodes (seeds {study.test.seed}–"
        f"{study.test.seed + study.test.episodes - 1}) per model and case "
        f"({', '.join(case_label(c) for c in study.test.cases)})"
        + ("; condition 4 (the paper's scenario 4: correct perception, zero information) "
           "for the informed agent."
           if study.test.condition4 else ".")
        + (" Scripted drivers on the same episodes: "
           + described(study.test.reference_drivers)
           + "."
           if study.test.reference_drivers else ""),
        "",
        "## Deviations from the paper",
        "",
        _deviation_table(experiments),
        "",
        "## Outcomes",
        "",
        outcome_table(episodes),
        "",
        "![outcome shares](figures/outcomes.png)",
        "",
        *_collision_section(episodes),
        "## Behaviour",
        "",
        metric_table(episodes),
        "",
        "![reward progression](figures/reward_progression.png)",
        "",
        "![metrics by case and experiment](figures/boxplots.png)",
        "",
    ]
    if "front_distance" in made:
        parts += ["![distance to the front vehicle](figures/front_distance.png)", ""]
    if "mpc_episode" in made:
        parts += ["![one MPC episode](figures/mpc_episode.png)", ""]
    parts += gallery_section(root, experiments, episodes)
    parts += ["## The paper's findings", "",
              "| | claim | verdict | evidence |", "|---|---|---|---|"]
    parts += [f"| {v.id} | {v.claim} | **{v.verdict}** | {v.evidence} |" for v in verdicts]
    note = reach_note(episodes, experiments)
    parts += ["", *([note, ""] if note else []), _thresholds(), ""]
    path = StudyFolder(root).report
    write_text(path, "\n".join(parts))
    return path


#: A training budget below this many steps is a smoke run, not a result.
SMOKE_STEPS = 100_000


def smoke_banner(experiments) -> list[str]:
    """A warning at the top of a report whose trainings are too short to mean anything."""
    steps = min(e.total_steps for e in experiments)
    if steps >= SMOKE_STEPS:
        return []
    return [f"> **Not a result.** A smoke run: {steps:,} training steps per experiment "
            f"(the study's budget is 2,000,000). It checks the pipeline; nothing in it, "
            "the reference drivers' numbers included (a smoke run may cut the episodes "
            "short), is a result.", ""]


def _worth_section(root: Path, episodes: pd.DataFrame, experiments) -> list[str]:
    """The scripted bounds and the agents beside them, with ``blind_best``'s search."""
    from agent.analyse import information, worth

    lines = worth.section(episodes, {e.name: e.condition for e in experiments},
                          information.step_length(experiments))
    return [*lines, *blind_search_lines(root)]


def _learning_section(root: Path, episodes: pd.DataFrame, experiments) -> list[str]:
    """How training went and criterion 3."""
    from agent.analyse import information, learning

    return learning.section(root, experiments, episodes, information.step_length(experiments))


def blind_search_lines(root: Path) -> list[str]:
    """Which constant speed ``blind_best`` drives and what the runners-up returned."""
    from agent.evaluate.testing import chosen_speed

    stem = StudyFolder(root).blind_search
    if not with_suffix(stem, ".parquet").is_file():
        return []
    table = read_table(stem)
    speed = chosen_speed(table)
    top = table.sort_values("mean_return", ascending=False, kind="stable").head(3)
    others = ", ".join(f"{r.speed:g} m/s {r.mean_return:.1f} ({r.success:.0%} success)"
                       for r in top.itertuples())
    return [f"`blind_best` holds **{speed:g} m/s**: the best mean return of "
            f"{len(table)} constant speeds ({table['speed'].min():g}–"
            f"{table['speed'].max():g} m/s) on {int(table['episodes'].iloc[0])} validation "
            f"episodes each, blind (best three: {others}); `test/blind_search` has them all.",
            ""]


def _information_section(root: Path, episodes: pd.DataFrame, experiments) -> list[str]:
    """E3 − E2 on MPC, and the information controls (when tested)."""
    from agent.analyse import information

    stem = StudyFolder(root).information_controls
    controls = read_table(stem) if with_suffix(stem, ".parquet").is_file() else None
    return information.section(episodes, controls, experiments,
                               information.step_length(experiments))


def _redundancy_section(root: Path) -> list[str]:
    """How much the mask already gives away of the information (when it was measured)."""
    from agent.evaluate.redundancy import summary_lines

    stem = StudyFolder(root).redundancy_table
    if not with_suffix(stem, ".parquet").is_file():
        return []
    return ["## How redundant is the information?", "", *summary_lines(read_table(stem))]


def _collision_section(episodes: pd.DataFrame) -> list[str]:
    table = collision_table(episodes)
    if table is None:
        return []
    return ["Collision partners (ids of the route file; in the shipped scenario `f1`, `f2` are "
            "the leaders ahead and `b` the follower behind):", "", table, ""]


def _run_table(root: Path, experiments) -> str:
    lines = ["| experiment | condition | seed | steps | envs | chosen checkpoint | "
             "training episodes |", "|---|---|---|---|---|---|---|"]
    for e in experiments:
        paths = ExperimentFolder(root / e.name)
        chosen, count = "–", "–"
        if paths.selection.is_file():
            episode = read_json(paths.selection)["chosen_episode"]
            chosen = "final policy" if episode == FINAL else f"episode {episode}"
        if with_suffix(paths.train_episodes, ".parquet").is_file():
            count = str(len(read_table(paths.train_episodes)))
        elif paths.selection.is_file():
            count = "**missing** (train_episodes.parquet)"
            log.warning("%s: the training-episode table is missing; the report shows it "
                        "as missing", paths.root)
        lines.append(f"| {e.name} | {e.condition} | {e.seed} | {e.total_steps:,} | {e.n_envs} "
                     f"| {chosen} | {count} |")
    return "\n".join(lines)


def _deviation_table(experiments) -> str:
    """Each deviation once, with the experiments it applies to."""
    lines = ["| experiments | key | paper | used | reason |", "|---|---|---|---|---|"]
    grouped: dict[tuple, list[str]] = {}
    for e in experiments:
        for row in deviations(e):
            key = (row["key"], str(row["paper"]), str(row["used"]), row["reason"])
            grouped.setdefault(key, []).append(e.name)
    for (key, paper, used, reason), names in grouped.items():
        who = "all" if len(names) == len(experiments) > 1 else ", ".join(names)
        lines.append(f"| {who} | `{key}` | {paper} | {used} | {reason} |")
    first = experiments[0]
    p = first.ppo
    lines += ["", f"SB3 settings the paper does not state: {first.n_envs} env(s) × "
              f"n_steps {p.n_steps} per rollout, batch {p.batch_size}, {p.n_epochs} epochs, "
              f"GAE λ {p.gae_lambda}, max grad norm {first.learner.max_grad_norm}. "
              f"Exploration std read as '{first.exploration.reading}'."]
    return "\n".join(lines)


def _thresholds() -> str:
    c = claims
    return ("A hypothesis is supported when each of its claims (the evidence, ✓ or ✗) holds. "
            "Thresholds that turn the paper's words into numbers: 'frequently' ≥ "
            f"{c.FREQUENT:.0%}, 'nearly always' ≥ {c.NEARLY_ALWAYS:.0%}, 'about 70 %' in "
            f"{c.ABOUT_70[0]:.0%}–{c.ABOUT_70[1]:.0%}, 'about a third' in "
            f"{c.ABOUT_A_THIRD[0]:.0%}–{c.ABOUT_A_THIRD[1]:.0%}, 'throttles most of the "
            f"time' = brake frequency < {c.MOST_OF_THE_TIME:.0%}, H6 consistent in ≥ "
            f"{c.CONSISTENT:.0%} of episodes; differences are means over paired episodes. "
            "One seed per experiment: a verdict here is about this run, not a test across "
            "seeds.")
