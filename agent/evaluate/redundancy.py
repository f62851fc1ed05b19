"""How much of the uncertainty information does the mask already give away?

The informed agent is told the perturbation case in force. If the uninformed
observation already shows it (in the paper's scene an empty ego lane can only mean that
the leaders are hidden), telling the agent can add almost nothing, whatever it learns.
This diagnostic measures that bound: on MPC episodes of the study's own scenario it
trains a classifier (scikit-learn's gradient boosting) to predict, from the uninformed
observation alone, the case in force and whether ``f1`` is hidden (cases a, c, d),
holds out whole episodes, and reports the held-out accuracy against the base rate
(always guessing the most common answer), per true case. It does so under the state
distribution of ``idm_true`` and of each trained agent (each drives its own MPC
episodes; the observations recorded are the uninformed ones, whatever the agent saw).

Accuracy near the base rate: the mask says little about the case, so the information
can be worth something. Accuracy near 100 %: the information is redundant, and an
informed agent cannot gain much from being told.

Each is measured twice (``FEATURES``): from the whole uninformed observation, and from
its masks alone (without speed, pedals, heading and lateral offset). A driver that
reacts to the true state (``idm_true``) gives a hidden car away through its own speed
and pedals; the masks alone show what the scene itself gives away.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from agent.lifetime import portable_errors
from sumo_scenario.cases import HIDES_F1
from sumo_scenario.spaces import ObservationLayout

TARGETS = ("case", "f1_hidden")
#: What the classifier reads: the uninformed observation, or only its masks.
FEATURES = ("observation", "masks")


@dataclass(frozen=True)
class Samples:
    """Per step of the recorded episodes: the uninformed observation, the true case and
    the episode it belongs to."""

    features: np.ndarray  # (steps, observation size without the information)
    cases: np.ndarray  # (steps,) case letters
    episodes: np.ndarray  # (steps,) episode seeds


def uninformed(obs: np.ndarray, layout: ObservationLayout) -> np.ndarray:
    """What the actor reads of the observation, without its uncertainty entries
    (``layout.information``; the critic's values, ``layout.critic_values``, are no
    perception either)."""
    where = layout.information
    seen = obs[:layout.actor_size]
    if where.start == where.stop:
        return seen
    return np.concatenate([seen[:where.start], seen[where.stop:]])


def feature_columns(layout: ObservationLayout, features: str) -> np.ndarray:
    """The columns of the uninformed observation (:func:`uninformed`) that ``features``
    names: all of them, or the current and past masks' cells."""
    size = layout.actor_size - layout.informed
    if features == "observation":
        return np.arange(size)
    after = layout.cells + layout.NON_VISUAL  # the past masks follow the non-visual values
    return np.concatenate([np.arange(layout.cells), np.arange(after, size)])


def record(env, policy, seeds: list[int], every: int = 1) -> Samples:
    """Drive ``policy`` on ``env`` (an MPC env) for the episodes ``seeds``; keep every
    ``every``-th step's uninformed observation and true case."""
    layout = ObservationLayout.of(env.unwrapped.config)
    features, cases, episodes = [], [], []
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        if hasattr(policy, "reset"):
            policy.reset(seed)
        while True:
            if info["step"] % every == 0:
                features.append(uninformed(obs, layout))
                cases.append(info["case"])
                episodes.append(seed)
            obs, _, terminated, truncated, info = env.step(policy(obs, info))
            if terminated or truncated:
                break
    return Samples(np.asarray(features, np.float32), np.asarray(cases),
                   np.asarray(episodes))


def split(samples: Samples, train_share: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks of the training and held-out steps: whole episodes, drawn with
    ``seed`` (at least one episode on each side)."""
    episodes = np.unique(samples.episodes)
    if len(episodes) < 2:
        raise ValueError("the diagnostic needs at least two episodes")
    rng = np.random.default_rng(seed)
    count = min(max(1, round(train_share * len(episodes))), len(episodes) - 1)
    train = set(rng.permutation(episodes)[:count].tolist())
    is_train = np.isin(samples.episodes, list(train))
    return is_train, ~is_train


def classify(samples: Samples, train_share: float = 0.7, seed: int = 0
             ) -> list[dict[str, Any]]:
    """Held-out accuracy against the base rate, for each target, overall and per true
    case: rows of ``target``, ``case`` (``all`` or a letter), ``steps``, ``accuracy``,
    ``base_rate``."""
    from sklearn.ensemble import HistGradientBoostingClassifier

    is_train, is_test = split(samples, train_share, seed)
    rows = []
    for target in TARGETS:
        labels = (samples.cases if target == "case"
                  else np.isin(samples.cases, HIDES_F1))
        model = HistGradientBoostingClassifier(random_state=seed, max_iter=100)
        if len(np.unique(labels[is_train])) < 2:  # one class only: the guess is the model
            predicted = np.full(is_test.sum(), labels[is_train][0])
        else:
            model.fit(samples.features[is_train], labels[is_train])
            predicted = model.predict(samples.features[is_test])
        truth = labels[is_test]
        values, counts = np.unique(labels[is_train], return_counts=True)
        guess = values[np.argmax(counts)]
        held_cases = samples.cases[is_test]
        for case in ("all", *sorted(np.unique(held_cases))):
            pick = np.ones(len(truth), bool) if case == "all" else held_cases == case
            rows.append({"target": target, "case": case, "steps": int(pick.sum()),
                         "accuracy": float((predicted[pick] == truth[pick]).mean()),
                         "base_rate": float((truth[pick] == guess).mean())})
    return rows


def summary_lines(table: pd.DataFrame) -> list[str]:
    """Markdown: the report's redundancy section (a table saved before the masks-alone
    rows were measured has the whole observation's rows only)."""
    if "features" not in table.columns:
        table = table.assign(features="observation")
    lines = ["How much the uninformed observation already tells about the perturbation: a "
             "classifier trained on held-out-split MPC episodes predicts the case in force "
             f"and whether f1 is hidden (cases {', '.join(HIDES_F1)}) from the mask and "
             "the non-visual values alone (*observation*), and from the masks alone, "
             "without speed and pedals (*masks*: what the scene gives away, where a "
             "driver that reacts to the true state gives a hidden car away by its own "
             "speed). Accuracy near 100 % means the information an informed agent is "
             "given is redundant with what it sees, so being told can add little; "
             "accuracy near the base rate (guessing the most common answer) means it is "
             "not.", "",
             "| driving | from | target | held-out steps | accuracy | base rate | accuracy per "
             "true case |", "|---|---|---|---|---|---|---|"]
    for (driver, features, target), rows in table.groupby(["driver", "features", "target"],
                                                          sort=False):
        every = rows[rows["case"] == "all"].iloc[0]
        per_case = ", ".join(f"{r['case']} {r['accuracy']:.0%}"
                             for _, r in rows[rows["case"] != "all"].iterrows())
        what = "the case (a–e)" if target == "case" else "f1 hidden"
        lines.append(f"| {driver} | {features} | {what} | {int(every['steps']):,} | "
                     f"**{every['accuracy']:.1%}** | {every['base_rate']:.1%} | "
                     f"{per_case} |")
    return [*lines, ""]


@portable_errors
def job_result(job, every: int, train_share: float, seed: int) -> list[dict[str, Any]]:
    """One driver's diagnostic in this process: record its MPC episodes, classify."""
    from agent.envs import make_env
    from agent.evaluate.testing import load_policy
    from agent.learners.policies import configure_torch

    configure_torch()
    env = make_env(job.env_config)
    try:
        policy = load_policy(job.model, env.unwrapped.config, job.evaluation)
        samples = record(env, policy, list(job.seeds), every)
        layout = ObservationLayout.of(env.unwrapped.config)
    finally:
        env.close()
    rows = []
    for features in FEATURES:
        columns = feature_columns(layout, features)
        chosen = Samples(samples.features[:, columns], samples.cases, samples.episodes)
        rows += [{"driver": job.experiment, "features": features, **row}
                 for row in classify(chosen, train_share, seed)]
    return rows


def plan(config, experiments, models: dict[str, Any]) -> list:
    """The diagnostic's jobs: ``idm_true`` and each experiment's model on MPC episodes
    (``TestJob``s: their key is what produced them)."""
    from agent.evaluate.testing import DRIVER, TestJob, driver_env_config, test_env_config

    seeds = tuple(config.seed + i for i in range(config.episodes))
    jobs = [TestJob("idm_true", f"{DRIVER}idm_true", "mpc",
                    driver_env_config(experiments, "mpc"), seeds, 0, 0)]
    jobs += [TestJob(e.name, str(models[e.name]), "mpc", test_env_config(e, "mpc"), seeds,
                     0, 0, e.evaluation) for e in experiments]
    return jobs


def run(config, experiments, models: dict[str, Any], folder, workers: int) -> pd.DataFrame:
    """Run the jobs not yet saved in the study folder ``folder`` (a
    :class:`~agent.run_folder.StudyFolder`) by what now produces them; write and return
    the whole table (its ``redundancy_table``)."""
    import concurrent.futures as cf
    import hashlib
    import json
    from pathlib import Path

    from agent.evaluate.testing import DRIVER, file_digest, job_key
    from agent.lifetime import WorkerInit, worker_context
    from agent.tables import read_table, write_table, write_text

    jobs = plan(config, experiments, models)
    digests = {j.model: file_digest(Path(j.model)) for j in jobs
               if not j.model.startswith(DRIVER)}
    settings = json.dumps([config.every, config.train_share, config.seed, FEATURES])
    keys = {j.experiment: hashlib.sha256((job_key(j, digests) + settings).encode()).hexdigest()
            for j in jobs}
    parts = folder.redundancy_parts

    def saved(job) -> bool:
        marker = parts / f"{job.experiment}.key"
        return (marker.is_file() and (parts / f"{job.experiment}.parquet").is_file()
                and marker.read_text(encoding="utf-8").strip() == keys[job.experiment])

    todo = [j for j in jobs if not saved(j)]
    if todo:
        context = worker_context(models=True)
        with cf.ProcessPoolExecutor(max_workers=max(1, workers), mp_context=context,
                                    initializer=WorkerInit()) as pool:
            futures = {pool.submit(job_result, j, config.every, config.train_share,
                                   config.seed): j for j in todo}
            for future in cf.as_completed(futures):
                job = futures[future]
                write_table(future.result(), parts / job.experiment)
                write_text(parts / f"{job.experiment}.key", keys[job.experiment] + "\n")
    table = pd.concat([read_table(parts / j.experiment) for j in jobs], ignore_index=True)
    write_table(table, folder.redundancy_table)
    return table
