"""Run folders: their layout (:class:`StudyFolder`, :class:`ExperimentFolder`: every
stage and command finds a run's files there), which folders are pudrive's, of which
config, and the saved config.

The one rule for "this folder is a pudrive run folder of this config", used by every
command that writes or reads one (study, train, test, report, watch, export, sweep):

- A run folder is **created by pudrive**: a new or empty folder is claimed (a marker
  file, ``.pudrive``, says what kind of run it holds); a folder that holds anything
  else is refused, unless it is a run folder of an earlier version (its saved config
  reads as this kind's, then it is claimed too).
- A run is **resumed or reused only with the same resolved config**: the config saved
  in the folder is compared with the new one before anything is skipped or written;
  the keys that only say how to run (workers, cores, output) and the prose reasons do
  not count. A changed test protocol (``test``, ``redundancy``) keeps the trainings:
  the study is tested again, each saved test chunk reused only under its own key.
- Every command that writes into it holds the folder's lock; a study's experiment
  folder is locked through its study's.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from agent.config import ExperimentConfig, StudyConfig, flatten
from agent.provenance import without_local_paths
from agent.tables import folder_lock, read_json, with_suffix, write_json, write_text
from sumo_scenario.errors import UserError

MARKER = ".pudrive"
KINDS = ("study", "experiment", "sweep", "export")
#: Files a folder may hold before pudrive claims it (its own lock of an earlier try).
HARMLESS = {".lock"}
#: Study keys that say how to run, not what: they may change between resumes.
EXECUTION_KEYS = ("output", "workers", "cores", "test_workers", "driver_parts")
#: Study keys whose results are saved chunk by chunk under keys of their own (the test
#: protocol and the redundancy diagnostic): a change tests the same trainings again.
PROTOCOL_KEYS = ("test", "redundancy")
#: Keys of a study's stages' wall times [s] in its timings.json; a retest forgets TEST_TIMES.
TRAIN_TIME, TEST_TIME, REDUNDANCY_TIME = "train_s", "test_s", "redundancy_s"
TEST_TIMES = (TEST_TIME, REDUNDANCY_TIME)


class ExperimentFolder:
    """The files of one experiment's run folder."""

    def __init__(self, root: Path):
        self.root = root
        self.config = root / "config.yaml"
        self.tensorboard = root / "tensorboard"
        self.checkpoints = root / "checkpoints"
        #: The bookkeeping of the last checkpoint; it names its model file.
        self.state = self.checkpoints / "state.json"
        self.top = root / "top"
        self.train_episodes = root / "train_episodes"
        self.validation = root / "validation"
        #: One row per PPO update (``agent.train.diagnostics``).
        self.updates = root / "updates"
        self.model = root / "model.zip"
        #: The policy as training left it (tested beside the chosen ``model``).
        self.final = root / "final.zip"
        self.selection = root / "selection.json"

    def candidate(self, name: str) -> str:
        """How a kept policy's file ``name`` is recorded: relative to the experiment
        folder, so that a run folder moved, exported or returned by a Ray node still
        finds its candidates."""
        return (self.top / name).relative_to(self.root).as_posix()

    def candidate_file(self, recorded: str) -> Path:
        """The file of a candidate recorded as ``recorded`` (:meth:`candidate`; one saved
        by an earlier version names it absolutely)."""
        return self.root / recorded

    def checkpoint(self, generation: int) -> Path:
        """The resumable model of checkpoint number ``generation``."""
        return self.checkpoints / f"model-{generation:05d}.zip"

    def resume_file(self, generation: int) -> Path:
        """What else checkpoint ``generation`` needs to continue exactly: the random
        number generators' states and the training envs' current episodes."""
        return self.checkpoints / f"resume-{generation:05d}.pkl"

    @property
    def done(self) -> bool:
        return self.model.is_file() and self.selection.is_file()

    def results(self) -> list[Path]:
        """What a reader needs (``pudrive export``): the config, the selection and the
        training bookkeeping; not the model, checkpoints or candidates."""
        return [self.config, self.selection,
                *(with_suffix(s, x) for s in (self.validation, self.train_episodes)
                  for x in (".csv", ".parquet")),
                *(path for x in (".csv", ".parquet")
                  if (path := with_suffix(self.updates, x)).is_file())]


class StudyFolder:
    """The files of a study run folder: every stage and command finds them here."""

    def __init__(self, root: Path):
        self.root = root
        self.config = root / "config.yaml"
        self.command = root / "command.txt"
        self.versions = root / "versions.json"
        self.timings = root / "timings.json"
        #: A scripted-only study's task figures (``agent.analyse.worth.task_figures``).
        self.yardsticks = root / "yardsticks.json"
        self.report = root / "report.md"
        self.figures = root / "figures"
        self.videos = root / "videos"
        #: The test stage's folder, its cached chunks (``parts``) and its tables (stems:
        #: ``.parquet`` and ``.csv``).
        self.test = root / "test"
        self.test_parts = self.test / "parts"
        self.episodes = self.test / "episodes"
        self.traces = self.test / "traces"
        self.both_ways = self.test / "both_ways"
        #: Each agent's final policy beside its chosen one, on its own training case.
        self.final_policy = self.test / "final_policy"
        self.information_controls = self.test / "information_controls"
        #: ``blind_best``'s search on the validation seeds (``testing.blind_search_table``).
        self.blind_search = self.test / "blind_search"
        #: The test's snapshots of each agent's gallery episode (:meth:`gallery_frame`).
        self.gallery = self.test / "gallery"
        #: The redundancy diagnostic's folder, its cached parts and its table.
        self.redundancy = root / "redundancy"
        self.redundancy_parts = self.redundancy / "parts"
        self.redundancy_table = self.redundancy / "redundancy"

    def experiment(self, name: str) -> ExperimentFolder:
        """The folder of experiment ``name``."""
        return ExperimentFolder(self.root / name)

    def gallery_frame(self, name: str) -> Path:
        """The last step of experiment ``name``'s first test collision with f1 hidden,
        as the test stage saved it (``sumo_scenario.render.save_snapshot``)."""
        return self.gallery / f"{name}.npz"

    def results(self) -> list[Path]:
        """What a reader needs to check the run's numbers (``pudrive export``): the
        report, the configs and run info, the tables, the gallery's snapshots; not models,
        checkpoints or per-step traces. Figures: :attr:`figures`."""
        tables = (self.episodes, self.both_ways, self.final_policy,
                  self.information_controls, self.blind_search, self.redundancy_table)
        return [self.report, self.config, self.command, self.versions, self.timings,
                self.yardsticks,
                *(with_suffix(s, x) for s in tables for x in (".parquet", ".csv")),
                *sorted(self.gallery.glob("*.npz"))]

    def forget_tests(self) -> None:
        """Delete what a test stage and the report derive from the test's saved chunks
        (the report, the test and redundancy tables, the gallery's snapshots), keeping the
        chunks: before a study is tested under another protocol, so that no table of the
        former protocol outlives it and the folder is unfinished until the new report."""
        tables = (self.episodes, self.traces, self.both_ways, self.final_policy,
                  self.information_controls, self.blind_search, self.redundancy_table)
        for path in (self.report, self.yardsticks,
                     *(with_suffix(s, x) for s in tables for x in (".parquet", ".csv")),
                     *self.gallery.glob("*.npz")):
            path.unlink(missing_ok=True)
        self._forget_test_times()

    def _forget_test_times(self) -> None:
        """Drop the test stages' wall times (:data:`TEST_TIMES`), keeping the others'."""
        if not self.timings.is_file():
            return
        kept = {k: v for k, v in read_json(self.timings).items() if k not in TEST_TIMES}
        write_json(self.timings, kept)

    @property
    def finished(self) -> bool:
        """Whether the study ran to its report."""
        return self.report.is_file() and self.episodes.with_suffix(".parquet").is_file()


class SweepFolder:
    """The files of a sweep's folder: each point's study folder, and the tables (stems),
    figures and report that compare the points."""

    def __init__(self, root: Path):
        self.root = root
        #: The scripted drivers' test chunks its local points share
        #: (``StudyConfig.driver_parts``).
        self.driver_parts = root / "driver_parts"
        self.points_file = root / "points.json"
        self.points = root / "points"
        self.report = root / "report.md"
        self.figures = root / "figures"
        self.episodes = root / "episodes"
        self.both_ways = root / "both_ways"
        self.success_rates = root / "success_rates"
        self.criterion = root / "criterion"
        self.criterion_per_seed = root / "criterion_per_seed"
        self.criterion2_per_seed = root / "criterion2_per_seed"
        self.as_trained = root / "as_trained"
        self.information_per_seed = root / "information_per_seed"
        self.information_controls_per_seed = root / "information_controls_per_seed"
        self.redundancy_per_seed = root / "redundancy_per_seed"
        self.perception_per_seed = root / "perception_per_seed"

    def point(self, name: str) -> Path:
        """The study folder of point ``name``."""
        return self.points / name

    def results(self) -> list[Path]:
        """What a reader needs (``pudrive export``), beside each point's
        :meth:`StudyFolder.results` and the figures."""
        csv_only = (self.success_rates, self.criterion, self.criterion_per_seed,
                    self.perception_per_seed, self.criterion2_per_seed, self.as_trained,
                    self.information_per_seed, self.information_controls_per_seed,
                    self.redundancy_per_seed, self.both_ways)
        return [self.report, self.points_file, with_suffix(self.episodes, ".parquet"),
                with_suffix(self.episodes, ".csv"),
                *(with_suffix(s, ".csv") for s in csv_only)]


def kind_of(root: Path) -> str | None:
    """The kind of run the folder's marker names (None: no marker)."""
    path = root / MARKER
    if not path.is_file():
        return None
    try:
        kind = json.loads(path.read_text(encoding="utf-8")).get("kind")
    except (json.JSONDecodeError, AttributeError, UnicodeDecodeError):
        raise UserError("unreadable run folder marker; delete it if this is a run "
                        "folder of pudrive", path) from None
    if kind not in KINDS:
        raise UserError(f"unknown run folder kind {kind!r}", path)
    return kind


def _legacy(root: Path, kind: str) -> bool:
    """Whether ``root`` is a run folder of ``kind`` from before markers."""
    if kind == "sweep":
        return (root / "points.json").is_file()
    if kind == "export":
        return (root / "report.md").is_file() and (
            (root / "points.json").is_file() or (root / "config.yaml").is_file())
    path = root / "config.yaml"
    if not path.is_file():
        return False
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if kind == "study":
            StudyConfig.model_validate(data["study"])
        else:
            ExperimentConfig.model_validate(data)
    except (yaml.YAMLError, KeyError, TypeError, ValueError, UnicodeDecodeError):
        return False
    return True


def _a(word: str) -> str:
    """``word`` with its indefinite article."""
    return f"{'an' if word[0] in 'aeiou' else 'a'} {word}"


def check_owner(root: Path, kind: str, source: str | Path | None = None,
                key: str | None = "output") -> None:
    """Refuse ``root`` unless it is new, empty, or a pudrive run folder of ``kind``
    (writes nothing)."""
    if str(root).strip() in ("", "."):
        raise UserError("must name a run folder, not the current directory", source, key)
    if root.exists() and not root.is_dir():
        raise UserError(f"{root} is a file, not a folder", source, key)
    if not root.is_dir():
        return
    found = kind_of(root)
    if found == "export" and kind == "sweep" and (root / "points.json").is_file():
        return  # an exported sweep: a sweep run into it skips the points it holds
    if found is not None:
        if found != kind:
            raise UserError(f"{root} is a pudrive {found} folder, not {_a(kind)} folder; "
                            "use another output folder", source, key)
        return
    contents = {p.name for p in root.iterdir()} - HARMLESS
    if contents and not _legacy(root, kind):
        raise UserError(f"{root} holds files pudrive did not write ({sorted(contents)[0]}, "
                        "...); use a new or empty folder", source, key)


def claim(root: Path, kind: str, source: str | Path | None = None,
          key: str | None = "output") -> None:
    """:func:`check_owner`, then create ``root`` if needed and mark it as ``kind``."""
    check_owner(root, kind, source, key)
    try:
        root.mkdir(parents=True, exist_ok=True)
        if kind_of(root) is None:
            write_text(root / MARKER, json.dumps({"kind": kind}) + "\n")
    except OSError as exc:
        raise UserError(f"cannot create the output folder {root}: {exc.strerror}", source,
                        key) from None


@contextlib.contextmanager
def claimed(root: Path, kind: str, source: str | Path | None = None,
            key: str | None = "output", lock: bool = True) -> Iterator[None]:
    """Check, create and lock ``root`` as a run folder of ``kind`` for the duration
    (``lock`` False: not locked, for a reader that writes only files of its own, each
    atomically, beside a run that holds the lock)."""
    check_owner(root, kind, source, key)
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create the output folder {root}: {exc.strerror}", source,
                        key) from None
    with folder_lock(root) if lock else contextlib.nullcontext():
        claim(root, kind, source, key)
        yield


def study_of(folder: Path) -> Path | None:
    """The study run folder that ``folder`` is an experiment folder of, if any."""
    parent = folder.resolve().parent
    with contextlib.suppress(UserError):
        if kind_of(parent) == "study" or _legacy(parent, "study"):
            return parent
    return None


def resolved_study(study: StudyConfig, experiments: list[ExperimentConfig]
                   ) -> dict[str, Any]:
    """What ``config.yaml`` of a study run folder holds."""
    return {"study": study.model_dump(mode="json"),
            "experiments": {e.name: e.model_dump(mode="json") for e in experiments}}


def _comparable_study(data: dict[str, Any]) -> dict[str, Any]:
    """A saved or new study config without what does not change results."""
    study = {k: v for k, v in (data.get("study") or {}).items() if k not in EXECUTION_KEYS}
    with contextlib.suppress(ValueError, TypeError):  # keys added since: their defaults
        study = {k: v for k, v in StudyConfig.model_validate(
            {**data.get("study", {}), "experiments": data["study"]["experiments"]})
            .model_dump(mode="json").items() if k not in EXECUTION_KEYS}
    if isinstance(study.get("overrides"), dict):  # the reasons of deviations are prose
        study["overrides"] = {k: v for k, v in study["overrides"].items() if k != "reasons"}
    experiments = {}
    for name, exp in (data.get("experiments") or {}).items():
        with contextlib.suppress(ValueError, TypeError):
            exp = ExperimentConfig.model_validate(exp).model_dump(mode="json")
        experiments[name] = {k: v for k, v in exp.items() if k != "reasons"}
    return _without_local_paths({"study": study, "experiments": experiments})


def _without_local_paths(value: Any) -> Any:
    """``value`` with the working directory and checkout cut from its strings, as an
    export cuts them (:func:`agent.provenance.without_local_paths`): an exported folder
    copied back compares equal to the run it came from."""
    if isinstance(value, str):
        return without_local_paths(value)
    if isinstance(value, dict):
        return {k: _without_local_paths(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_without_local_paths(v) for v in value]
    return value


def check_same_config(path: Path, resolved: dict[str, Any]) -> None:
    """Refuse to resume or reuse a run folder whose training had another config (a key
    the saved config lacks, added to the models since, counts at its default; the
    ``reasons`` of deviations are prose and do not count)."""
    if not path.is_file():
        return
    try:
        saved = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError:
        raise UserError("the saved config is damaged (not YAML); use another output folder "
                        "or delete this one", path) from None
    try:  # keys added since count at their defaults
        saved = ExperimentConfig.model_validate(saved).model_dump(mode="json")
    except (ValueError, TypeError) as exc:
        raise UserError(f"the saved config is damaged or not this version's "
                        f"({type(exc).__name__}); use another output folder or delete this "
                        "one", path) from None
    saved = _without_local_paths({k: v for k, v in (saved or {}).items()
                                  if k != "reasons"})  # prose, not results
    resolved = _without_local_paths({k: v for k, v in resolved.items() if k != "reasons"})
    if saved != resolved:
        flat_saved, flat_now = flatten(saved or {}), flatten(resolved)
        key = next((k for k in sorted(set(flat_saved) | set(flat_now))
                    if flat_saved.get(k) != flat_now.get(k)), "?")
        raise UserError(f"this folder holds a training with another config "
                        f"({_difference(key, flat_saved, flat_now)}); use another output "
                        "folder or delete this one", path, key)


def _difference(key: str, saved: dict[str, Any], now: dict[str, Any]) -> str:
    """How the saved config's ``key`` differs from now (a key it lacks: it is damaged,
    cut short, or older than the key)."""
    if key not in saved:
        return (f"{key} missing there, {now.get(key)!r} now: the saved config is damaged or "
                "older than the key")
    return f"{key}: {saved.get(key)!r} there, {now.get(key)!r} now"


def check_same_study(root: Path, resolved: dict[str, Any]) -> str | None:
    """Refuse to resume or reuse a study run folder whose trainings had another config
    (before anything in it is skipped or written); return how the study differs beyond
    its trainings (its test protocol, the :data:`PROTOCOL_KEYS`, or overrides that
    resolve to the same experiments), or None: such a change tests the trainings again,
    reusing every saved chunk whose key is unchanged."""
    saved = _saved_comparable(root)
    if saved is None:
        return None
    now = _comparable_study(resolved)
    trained_saved, trained_now = _trained(saved), _trained(now)
    if trained_saved != trained_now:
        raise UserError(f"this folder holds a study with another config "
                        f"({_first_difference(trained_saved, trained_now)}); use another "
                        "output folder or delete this one", root / "config.yaml",
                        _first_key(trained_saved, trained_now))
    return _first_difference(saved, now) if saved != now else None


def _saved_comparable(root: Path) -> dict[str, Any] | None:
    """A study run folder's saved config as :func:`_comparable_study` (None: none saved)."""
    path = root / "config.yaml"
    if not path.is_file():
        return None
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError):
        raise UserError("the saved config is damaged (not YAML); use another output folder "
                        "or delete this one", path) from None
    try:
        return _comparable_study(resolved_study(*_saved_study(data, path)))
    except UserError as exc:
        raise UserError(f"the saved config is damaged or not this version's: {exc.message}; "
                        "use another output folder or delete this one", path) from None


def _trained(comparable: dict[str, Any]) -> dict[str, Any]:
    """A comparable study config without its test protocol: what its trainings read. The
    overrides count through the experiments they resolve to: a sweep point's values and
    a study's overrides that give the same experiments give the same trainings."""
    return {"study": {k: v for k, v in comparable["study"].items()
                      if k not in (*PROTOCOL_KEYS, "overrides")},
            "experiments": comparable["experiments"]}


def _first_key(saved: dict[str, Any], now: dict[str, Any]) -> str:
    """The first dotted key whose value differs between two configs."""
    flat_saved, flat_now = flatten(saved), flatten(now)
    return next((k for k in sorted(set(flat_saved) | set(flat_now))
                 if flat_saved.get(k) != flat_now.get(k)), "?")


def _first_difference(saved: dict[str, Any], now: dict[str, Any]) -> str:
    """``key: X there, Y now`` for the first key that differs."""
    return _difference(_first_key(saved, now), flatten(saved), flatten(now))


def require_study(root: Path) -> Path:
    """``root`` if it is a study run folder (marked, or of an earlier version)."""
    if not (root / "config.yaml").is_file():
        raise UserError("not a study run folder (no config.yaml)", root)
    found = kind_of(root)
    if found not in (None, "study"):
        raise UserError(f"a pudrive {found} folder, not a study run folder", root)
    return root


def load_resolved(root: Path) -> tuple[StudyConfig, list[ExperimentConfig]]:
    """The study and experiments as saved in a run folder; every experiment the study
    names must be there (a config cut short is refused, not read as a smaller study)."""
    path = root / "config.yaml"
    if not path.is_file():
        raise UserError("not a study run folder (no config.yaml)", root)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise UserError(f"not a run folder of this version ({type(exc).__name__}); run "
                        "the study again into a new folder", path) from None
    return _saved_study(data, path)


def _saved_study(data: Any, path: Path) -> tuple[StudyConfig, list[ExperimentConfig]]:
    """The study and experiments of a study run folder's ``config.yaml`` as read
    (``data``); one that does not validate, or names more experiments than it holds (cut
    short), is refused."""
    try:
        study = StudyConfig.model_validate(data["study"])
        experiments = [ExperimentConfig.model_validate(e) for e in data["experiments"].values()]
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise UserError(f"not a run folder of this version ({type(exc).__name__}); run "
                        "the study again into a new folder", path) from None
    if len(experiments) != len(study.experiments):
        raise UserError(f"names {len(study.experiments)} experiment files but holds "
                        f"{len(experiments)} experiment configs: the file is incomplete; "
                        "run the study again", path)
    return study, experiments


def save_config(root: Path, resolved: dict[str, Any]) -> None:
    """Write a study run folder's ``config.yaml``."""
    write_text(StudyFolder(root).config, yaml.safe_dump(resolved, sort_keys=False))


def value_text(value: Any) -> str:
    """A point's value as the report and the folder names show it (a list of files by
    their stems, joined by ``+``)."""
    if isinstance(value, list | tuple):
        return "+".join(Path(str(v)).stem for v in value)
    return str(value)
