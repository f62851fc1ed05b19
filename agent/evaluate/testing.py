"""The test protocol: every experiment's model on every case, on paired episodes.

All models meet the same episodes: the same seeds, hence the same start gaps, leader
schedules and MPC schedules (all drawn from the episode seed). Work is split into
chunks that run in worker processes (one SUMO each) and are saved as they finish, so
an interrupted test resumes where it stopped.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
from tqdm import tqdm

from agent.config import EVALUATIONS, ExperimentConfig, TestConfig
from agent.lifetime import WorkerInit, portable_errors, worker_context
from agent.run_folder import ExperimentFolder, StudyFolder
from agent.tables import atomic_write, read_table, write_table, write_text
from agent.yardsticks import BLIND_BEST, BY_NAME
from sumo_scenario.cases import BLIND, CONDITION4, HIDES_F1
from sumo_scenario.config import CONDITIONS, EnvConfig
from sumo_scenario.errors import UserError

log = logging.getLogger("pudrive")
CHUNK = 10  # episodes per job
DRIVER = "driver:"  # a job's model that is a reference driver, not a file
#: The information controls an informed agent is tested with on MPC (besides the truth).
CONTROLS = ("zeros", "random")


@dataclass(frozen=True)
class TestJob:
    experiment: str
    model: str
    case: str
    env_config: EnvConfig
    seeds: tuple[int, ...]
    first_episode: int
    traces: int  # keep traces for episodes numbered below this
    evaluation: str = "deterministic"  # how a model acts (ExperimentConfig.evaluation)
    #: False: the model acting the other way than its protocol's (the both-ways table),
    #: or told something else than the truth (the information controls)
    protocol: bool = True
    #: What an informed agent is told (``uncertainty.told``): the controls' column
    told: str = "truth"
    #: Keep the last step of the chunk's first collision (the report's gallery)
    frame: bool = False
    #: ``final``: the policy as training left it (``final.zip``), not the chosen one
    final: bool = False

    @property
    def stem(self) -> str:
        name = f"{self.experiment}__{self.case}__{self.first_episode:04d}"
        if self.final:
            return f"{name}__final"
        if self.told != "truth":
            return f"{name}__told-{self.told}"
        return name if self.protocol else f"{name}__{self.evaluation}"


def test_env_config(experiment: ExperimentConfig, case: str, **overrides: Any) -> EnvConfig:
    """The env config that tests ``experiment``'s model on ``case`` (or condition 4), with
    ``overrides`` (e.g. ``uncertainty={"told": "zeros"}``)."""
    if case == CONDITION4:
        return experiment.env_config(condition=4, **overrides)
    informed = CONDITIONS[experiment.condition][1]
    return experiment.env_config(condition=None, perception=case, uncertainty_info=informed,
                                 **overrides)


def driver_env_config(experiments: list[ExperimentConfig], case: str,
                      driver: str = "idm_mask") -> EnvConfig:
    """The env config a scripted driver is tested in on ``case``: the first experiment's
    scenario files and settings, with the uncertainty one-hot for an informed driver."""
    return experiments[0].env_config(condition=None, perception=case,
                                     uncertainty_info=BY_NAME[driver].informed)


def driver_model(driver: str, speed: float | None = None) -> str:
    """A job's model string for a scripted driver (a searched one with its speed [m/s])."""
    if BY_NAME[driver].searched:
        if speed is None:
            raise ValueError(f"{driver} needs its searched speed")
        return f"{DRIVER}{driver}@{speed!r}"
    return f"{DRIVER}{driver}"


def plan(test: TestConfig, experiments: list[ExperimentConfig], models: dict[str, Path],
         blind_speed: float | None = None) -> list[TestJob]:
    """Every (model, case, chunk of episodes) of the protocol (``blind_speed`` [m/s]:
    ``blind_best``'s, from :func:`search_blind_speed`)."""
    jobs = driver_jobs(test, experiments, blind_speed)
    seeds = [test.seed + i for i in range(test.episodes)]
    for exp in experiments:
        cases = list(test.cases)
        if test.condition4 and CONDITIONS[exp.condition][1]:
            cases.append(CONDITION4)
        for case in cases:
            jobs += [dataclasses.replace(j, frame=case in HIDES_F1) for j in _chunks(
                exp.name, str(models[exp.name]), case, test_env_config(exp, case), seeds,
                test.traces, exp.evaluation)]
    for exp in experiments:
        if test.information_controls and "mpc" in test.cases and CONDITIONS[exp.condition][1]:
            for told in CONTROLS:
                config = test_env_config(exp, "mpc", uncertainty={"told": told})
                jobs += [dataclasses.replace(j, protocol=False, told=told) for j in _chunks(
                    exp.name, str(models[exp.name]), "mpc", config, seeds, 0, exp.evaluation)]
    for exp in experiments:
        other = next(e for e in EVALUATIONS if e != exp.evaluation)
        for case in (c for c in test.cases if c in test.both_ways):
            jobs += _chunks(exp.name, str(models[exp.name]), case, test_env_config(exp, case),
                            seeds, 0, other, protocol=False)
    return jobs + final_jobs(test, experiments, models)


def final_jobs(test: TestConfig, experiments: list[ExperimentConfig],
               models: dict[str, Path]) -> list[TestJob]:
    """Each agent's final policy (``final.zip`` beside its chosen model, where training
    saved one) on its own training case, acting as the protocol does."""
    jobs = []
    seeds = [test.seed + i for i in range(test.episodes)]
    for exp in experiments:
        final = ExperimentFolder(Path(models[exp.name]).parent).final
        case = CONDITIONS[exp.condition][0]  # its training case
        if final.is_file() and case in test.cases:
            jobs += [dataclasses.replace(j, protocol=False, final=True) for j in _chunks(
                exp.name, str(final), case, test_env_config(exp, case), seeds, 0,
                exp.evaluation)]
    return jobs


def driver_jobs(test: TestConfig, experiments: list[ExperimentConfig],
                blind_speed: float | None = None) -> list[TestJob]:
    """The scripted drivers' part of the protocol: each on every tested case."""
    jobs = []
    seeds = [test.seed + i for i in range(test.episodes)]
    for driver in test.reference_drivers:
        for case in test.cases:
            jobs += _chunks(driver, driver_model(driver, blind_speed), case,
                            driver_env_config(experiments, case, driver), seeds, test.traces)
    return jobs


def _chunks(name: str, model: str, case: str, config: dict[str, Any], seeds: list[int],
            traces: int, evaluation: str = "deterministic", protocol: bool = True,
            ) -> list[TestJob]:
    return [TestJob(name, model, case, config, tuple(seeds[start:start + CHUNK]), start,
                    traces, evaluation, protocol) for start in range(0, len(seeds), CHUNK)]


def load_policy(model: str, config: EnvConfig, evaluation: str = "deterministic"):
    """A trained model's policy acting as ``evaluation`` says (deterministic or sampled),
    or a reference driver (``driver:NAME``) built for the env of ``config``."""
    if model.startswith(DRIVER):
        from agent.evaluate.drivers import make_driver

        name, _, speed = model.removeprefix(DRIVER).partition("@")
        return make_driver(name, config, float(speed) if speed else None)
    from agent.learners import learner_of_model, model_policy

    try:
        loaded = learner_of_model(model).load(model)
    except Exception as exc:  # a truncated, corrupted or foreign zip: many error types
        raise UserError(f"not a readable model ({type(exc).__name__}: "
                        f"{str(exc).splitlines()[0] if str(exc) else ''}); train it "
                        "again (delete the file)", model) from None
    return model_policy(loaded, evaluation)


@portable_errors
def run_job(job: TestJob) -> tuple[list[dict[str, Any]], list[dict[str, Any]], Any]:
    """Run one chunk in this process: its metric rows, its kept trace rows, and for a
    ``frame`` job the snapshot of the last step of its first collision (or None)."""
    from agent.envs import make_env
    from agent.evaluate.episodes import run_episode
    from agent.learners.policies import configure_torch

    configure_torch()
    env = make_env(job.env_config, render_mode="rgb_array" if job.frame else None)
    policy = load_policy(job.model, env.unwrapped.config, job.evaluation)
    rows, traces, frame = [], [], None
    try:
        for offset, seed in enumerate(job.seeds):
            number = job.first_episode + offset
            episode = run_episode(env, policy, seed)
            key = {"experiment": job.experiment, "case": job.case, "episode": number,
                   "seed": seed}
            rows.append({**key, **episode.metrics})
            if number < job.traces:
                traces += [{**key, **step} for step in episode.trace.rows]
            if job.frame and frame is None and episode.metrics["outcome"] == "collision":
                frame = env.unwrapped.snapshot()
    finally:
        env.close()
    return rows, traces, frame


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def job_key(job: TestJob, digests: dict[str, str]) -> str:
    """What produced a chunk: the model file's hash (or the driver's name), how it acts,
    the env config, the seeds and the traces kept. A saved chunk is reused only under its
    key."""
    model = job.model if job.model.startswith(DRIVER) else digests[job.model]
    text = json.dumps({"model": model, "evaluation": job.evaluation,
                       "env_config": job.env_config.model_dump(mode="json"), "seeds": job.seeds,
                       "traces": job.traces, **({"frame": True} if job.frame else {})},
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _saved(parts: Path, job: TestJob, key: str) -> bool:
    marker = parts / f"{job.stem}.key"
    return ((parts / f"{job.stem}.parquet").is_file() and marker.is_file()
            and marker.read_text(encoding="utf-8").strip() == key)


def search_jobs(test: TestConfig, experiments: list[ExperimentConfig]) -> list[TestJob]:
    """``blind_best``'s search: every speed of ``test.blind_search`` blind, on the
    validation seeds (the first experiment's), never the test's."""
    search = test.blind_search
    first = experiments[0].validation.seed
    seeds = [first + i for i in range(search.episodes)]
    config = driver_env_config(experiments, BLIND, BLIND_BEST)
    return [job for speed in search.speeds for job in _chunks(
        f"{BLIND_BEST}@{speed!r}", driver_model(BLIND_BEST, speed), BLIND, config, seeds, 0)]


def search_blind_speed(test: TestConfig, experiments: list[ExperimentConfig],
                       folder: StudyFolder, workers: int, shared: Path | None = None
                       ) -> float | None:
    """Run (or reuse) ``blind_best``'s search, write its table (:func:`blind_search_table`)
    and return the chosen speed [m/s] (None when the protocol does not test it)."""
    if BLIND_BEST not in test.reference_drivers:
        return None
    jobs = search_jobs(test, experiments)
    run_jobs(jobs, folder, workers, "blind search", shared)
    rows = pd.concat([read_table(folder.test_parts / j.stem) for j in jobs], ignore_index=True)
    table = blind_search_table(rows)
    write_table(table, folder.blind_search)
    return chosen_speed(table)


def blind_search_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Per searched speed [m/s]: its mean return, success and collision shares and mean
    episode length [steps], from the search's episode rows (their ``experiment`` is
    ``blind_best@SPEED``)."""
    speed = rows["experiment"].str.partition("@")[2].astype(float)
    return (rows.assign(speed=speed, success=rows["outcome"] == "success",
                        collision=rows["outcome"] == "collision")
            .groupby("speed", sort=True)
            .agg(mean_return=("return", "mean"), success=("success", "mean"),
                 collision=("collision", "mean"), steps=("steps", "mean"),
                 episodes=("return", "size"))
            .reset_index())


def chosen_speed(table: pd.DataFrame) -> float:
    """The speed of the highest mean return (the lowest such speed on a tie)."""
    best = table["mean_return"].max()
    return float(table.loc[table["mean_return"] == best, "speed"].min())


def run_test_stage(test: TestConfig, experiments: list[ExperimentConfig],
                   models: dict[str, Path] | None, folder: StudyFolder, workers: int,
                   shared: Path | None = None) -> pd.DataFrame:
    """The whole test stage: ``blind_best``'s search, then the protocol (the scripted
    drivers alone when ``models`` is None: a scripted-only study); returns the
    protocol's episodes. ``shared``: the drivers' chunks shared between studies
    (``StudyConfig.driver_parts``)."""
    speed = search_blind_speed(test, experiments, folder, workers, shared)
    jobs = (driver_jobs(test, experiments, speed) if models is None
            else plan(test, experiments, models, speed))
    return run_test(jobs, folder, workers, shared)


def run_test(jobs: list[TestJob], folder: StudyFolder, workers: int,
             shared: Path | None = None) -> pd.DataFrame:
    """Run the jobs not yet saved in the study folder's test parts by what now produces
    them (see :func:`job_key`); gather all into its test tables."""
    run_jobs(jobs, folder, workers, "test", shared)
    return gather(jobs, folder)


def run_jobs(jobs: list[TestJob], folder: StudyFolder, workers: int, desc: str,
             shared: Path | None = None) -> None:
    """Run the jobs not yet saved in the study folder's test parts under their keys; a
    scripted driver's chunk saved in ``shared`` under its key is copied in instead, and
    each one run is saved there too."""
    parts = folder.test_parts
    digests = {m: file_digest(Path(m)) for m in {j.model for j in jobs}
               if not m.startswith(DRIVER) and Path(m).is_file()}
    missing = sorted({j.model for j in jobs} - set(digests) - {j.model for j in jobs
                                                                if j.model.startswith(DRIVER)})
    if missing:
        raise UserError("no trained model; run `pudrive study` first", missing[0])
    keys = {j.stem: job_key(j, digests) for j in jobs}
    if shared is not None:
        for job in jobs:
            if (job.model.startswith(DRIVER) and not _saved(parts, job, keys[job.stem])
                    and _saved(shared, job, keys[job.stem])):
                _copy_chunk(job.stem, shared, parts)
    todo = [j for j in jobs if not _saved(parts, j, keys[j.stem])]
    stale = [j for j in todo if (parts / f"{j.stem}.parquet").is_file()]
    if stale:
        log.warning("test: %d saved chunk(s) were produced by another model or config; "
                    "running them again", len(stale))
    total = sum(len(j.seeds) for j in jobs)
    done = total - sum(len(j.seeds) for j in todo)
    bar = tqdm(total=total, initial=done, desc=desc, unit="episode", dynamic_ncols=True)
    try:
        if todo:
            _run_jobs(todo, parts, keys, workers, bar, shared)
    finally:
        bar.close()  # before any error line


def _run_jobs(todo: list[TestJob], parts: Path, keys: dict[str, str], workers: int,
              bar: tqdm, shared: Path | None) -> None:
    """Run chunks in worker processes, saving each with its key as it finishes (and a
    scripted driver's into ``shared`` too, if given)."""
    context = worker_context(models=True)
    with cf.ProcessPoolExecutor(max_workers=max(1, workers), mp_context=context,
                                initializer=WorkerInit()) as pool:
        futures = {pool.submit(run_job, job): job for job in todo}
        for future in cf.as_completed(futures):
            job = futures[future]
            _save_chunk(job, *future.result(), parts, keys[job.stem])
            if shared is not None and job.model.startswith(DRIVER):
                _copy_chunk(job.stem, parts, shared)
            bar.update(len(job.seeds))


#: The files of a saved chunk (``stem`` + each), its key last: a chunk counts as saved
#: only once its key is there.
CHUNK_FILES = (".parquet", ".csv", ".traces.parquet", ".traces.csv", ".frame.npz", ".key")


def _save_chunk(job: TestJob, rows: list[dict[str, Any]], traces: list[dict[str, Any]],
                frame: Any, parts: Path, key: str) -> None:
    """Write a chunk's rows, traces and snapshot and then its key; a traces or snapshot
    file of an earlier run of the same chunk that this run does not keep is deleted."""
    marker = parts / f"{job.stem}.key"
    marker.unlink(missing_ok=True)
    if traces:
        write_table(traces, parts / f"{job.stem}.traces")
    else:
        for suffix in (".traces.parquet", ".traces.csv"):
            (parts / f"{job.stem}{suffix}").unlink(missing_ok=True)
    if frame is not None:
        save_frame(frame, parts / f"{job.stem}.frame.npz")
    else:
        (parts / f"{job.stem}.frame.npz").unlink(missing_ok=True)
    write_table(rows, parts / job.stem)
    write_text(marker, key + "\n")


def _copy_chunk(stem: str, source: Path, target: Path) -> None:
    """Copy a saved chunk's files from one parts folder to another, its key last (the
    target's files of the chunk that the source lacks are deleted first)."""
    (target / f"{stem}.key").unlink(missing_ok=True)
    for suffix in CHUNK_FILES:
        origin, copy = source / f"{stem}{suffix}", target / f"{stem}{suffix}"
        if origin.is_file():
            data = origin.read_bytes()
            atomic_write(copy, lambda tmp, data=data: tmp.write_bytes(data))
        else:
            copy.unlink(missing_ok=True)


def gather(jobs: list[TestJob], folder: StudyFolder) -> pd.DataFrame:
    """Concatenate the saved parts, in protocol order, into the test tables: the
    protocol's episodes (``episodes``), their kept traces, and the agents' episodes on
    the ``both_ways`` cases acting deterministically and sampled (``both_ways``, with
    an ``evaluation`` column); returns the protocol's episodes."""
    parts = folder.test_parts
    protocol = [j for j in jobs if j.protocol]
    episodes = pd.concat([read_table(parts / j.stem) for j in protocol], ignore_index=True)
    trace_parts = [read_table(parts / f"{j.stem}.traces") for j in protocol
                   if (parts / f"{j.stem}.traces.parquet").is_file()]
    write_table(episodes, folder.episodes)
    if trace_parts:
        write_table(pd.concat(trace_parts, ignore_index=True), folder.traces)
    controls = [j for j in jobs if j.told != "truth"]
    if controls:
        told = {j.experiment for j in controls}
        rows = [read_table(parts / j.stem).assign(told=j.told) for j in controls]
        rows += [read_table(parts / j.stem).assign(told="truth") for j in protocol
                 if j.experiment in told and j.case == "mpc"]
        write_table(pd.concat(rows, ignore_index=True)
                    .sort_values(["experiment", "told", "episode"], kind="stable")
                    .reset_index(drop=True), folder.information_controls)
    _keep_gallery_frames([j for j in protocol if j.frame], episodes, folder)
    _gather_final([j for j in jobs if j.final], protocol, folder)
    both = [(j, read_table(parts / j.stem)) for j in jobs
            if not j.protocol and j.told == "truth" and not j.final]
    if both:
        other = {(j.experiment, j.case) for j, _ in both}
        rows = [frame.assign(evaluation=j.evaluation) for j, frame in both]
        rows += [read_table(parts / j.stem).assign(evaluation=j.evaluation) for j in protocol
                 if (j.experiment, j.case) in other]
        write_table(pd.concat(rows, ignore_index=True)
                    .sort_values(["experiment", "case", "evaluation", "episode"], kind="stable")
                    .reset_index(drop=True), folder.both_ways)
    return episodes


def _gather_final(finals: list[TestJob], protocol: list[TestJob], folder: StudyFolder
                  ) -> None:
    """The ``final_policy`` table: the final policies' episodes and the chosen ones' on
    the same cases (a ``policy`` column: ``chosen`` or ``final``)."""
    if not finals:
        return
    tested = {(j.experiment, j.case) for j in finals}
    rows = [read_table(folder.test_parts / j.stem).assign(policy="final") for j in finals]
    rows += [read_table(folder.test_parts / j.stem).assign(policy="chosen") for j in protocol
             if (j.experiment, j.case) in tested]
    write_table(pd.concat(rows, ignore_index=True)
                .sort_values(["experiment", "policy", "episode"], kind="stable")
                .reset_index(drop=True), folder.final_policy)


def first_collision(episodes: pd.DataFrame, name: str) -> pd.Series | None:
    """Experiment ``name``'s first test collision with f1 hidden (the cases of
    :data:`HIDES_F1` in order, then the lowest episode number): the report's gallery."""
    mine = episodes[(episodes["experiment"] == name) & (episodes["outcome"] == "collision")]
    for case in HIDES_F1:
        rows = mine[mine["case"] == case].sort_values("episode")
        if not rows.empty:
            return rows.iloc[0]
    return None


def save_frame(snapshot, path: Path) -> None:
    """Write a chunk's snapshot atomically."""
    from sumo_scenario.render import save_snapshot

    atomic_write(path, lambda tmp: save_snapshot(snapshot, tmp))


def _keep_gallery_frames(jobs: list[TestJob], episodes: pd.DataFrame, folder: StudyFolder
                         ) -> None:
    """For each experiment, the snapshot of its :func:`first_collision` (the first
    collision of the chunk that holds it) as its gallery frame; none when it has none."""
    parts = folder.test_parts
    for name in sorted({j.experiment for j in jobs}):
        row, target = first_collision(episodes, name), folder.gallery_frame(name)
        chunk = None if row is None else next(
            (j for j in jobs if j.experiment == name and j.case == row["case"]
             and j.first_episode <= int(row["episode"]) < j.first_episode + len(j.seeds)),
            None)
        source = None if chunk is None else parts / f"{chunk.stem}.frame.npz"
        if source is not None and source.is_file():
            data = source.read_bytes()
            atomic_write(target, lambda tmp, data=data: tmp.write_bytes(data))
        else:
            target.unlink(missing_ok=True)
