"""The sweep's Ray executor: each point a one-CPU Ray task on any node of a cluster.

Nothing is assumed shared between the head (where ``pudrive sweep`` runs) and the
nodes but the installed dependencies (the README's install, or the Docker image):

- **the code** goes to every node through Ray's ``runtime_env``: the ``agent`` and
  ``sumo_scenario`` packages as ``py_modules``, and the sweep's working directory as
  ``working_dir`` (what relative SUMO file paths name), less ``excludes``;
- **the point** goes as data: its study and experiment configs resolved on the head,
  and the point's run folder so far when an earlier try left one on the head (it
  resumes);
- **the results come back**: the task runs the study in a scratch folder of its node
  and returns the run folder packed; the head unpacks it into ``OUTPUT/points/NAME``
  as soon as it arrives, with the head's view of the config. A task whose node dies is
  retried on another (``retries``).
"""

from __future__ import annotations

import io
import logging
import shutil
import socket
import tarfile
import tempfile
from pathlib import Path
from typing import Any

from pydantic import Field

from agent.config import ExperimentConfig, StudyConfig, load_study
from agent.run_folder import resolved_study, save_config
from sumo_scenario.config import StrictModel
from sumo_scenario.errors import UserError, one_line

log = logging.getLogger("pudrive")
#: Where a task's point runs on its node (under the node's temporary directory).
SCRATCH_PREFIX = "pudrive-point-"


class RayConfig(StrictModel):
    """What the Ray executor ships to the nodes besides the code."""

    #: The folder every node gets as its tasks' working directory (relative SUMO file
    #: paths are read from it); None ships no folder (then relative paths must exist
    #: on every node).
    working_dir: Path | None = Path(".")
    #: Patterns (``.gitignore`` style) left out of ``working_dir``; the sweep's output
    #: folder is always left out.
    excludes: list[str] = Field(default_factory=lambda: [
        ".git", ".venv", "runs", "results", "__pycache__", "*.zip"])


def runtime_env(config: RayConfig, output: Path) -> dict[str, Any]:
    """The ``runtime_env`` of every point's task."""
    import agent
    import sumo_scenario

    env: dict[str, Any] = {"py_modules": [agent, sumo_scenario],
                           "excludes": list(config.excludes)}
    if config.working_dir is not None:
        folder = config.working_dir.resolve()
        if not folder.is_dir():
            raise UserError(f"the folder to ship does not exist: {folder}",
                            key="ray.working_dir")
        env["working_dir"] = str(folder)
        if output.resolve().is_relative_to(folder):
            env["excludes"].append("/" + output.resolve().relative_to(folder).as_posix())
    return env


def pack(folder: Path) -> bytes:
    """A folder as gzipped tar bytes (its contents, relative to it)."""
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz") as tar:
        for path in sorted(folder.rglob("*")):
            if path.name != ".lock":
                tar.add(path, arcname=path.relative_to(folder).as_posix(), recursive=False)
    return buffer.getvalue()


def unpack(data: bytes, folder: Path) -> None:
    """Extract :func:`pack`'s bytes into ``folder`` (created)."""
    folder.mkdir(parents=True, exist_ok=True)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        tar.extractall(folder, filter="data")


def adopt(data: bytes, output: Path, resolved: dict[str, Any]) -> None:
    """Put a point's returned run folder at ``output`` on the head, replacing an earlier
    try's, with the head's resolved config (its output folder, not the node's)."""
    incoming = output.with_name(output.name + ".incoming")
    shutil.rmtree(incoming, ignore_errors=True)
    unpack(data, incoming)
    save_config(incoming, resolved)
    if output.exists():
        shutil.rmtree(output)
    incoming.rename(output)


def remote_point(resolved: dict[str, Any], name: str, partial: bytes | None
                 ) -> dict[str, Any]:
    """A Ray task: run the point's study in a scratch folder of this node and return
    its run folder packed (``folder``). Raises on failure, so that Ray retries it."""
    import agent
    from agent.run.study import run_resolved

    scratch = Path(tempfile.mkdtemp(prefix=SCRATCH_PREFIX))
    try:
        run = scratch / "run"
        if partial is not None:
            unpack(partial, run)
        study = StudyConfig.model_validate({**resolved["study"], "output": str(run)})
        experiments = [ExperimentConfig.model_validate(e)
                       for e in resolved["experiments"].values()]
        run_resolved(study, experiments, ["pudrive", "sweep-point", name])
        return {"point": name, "status": "done", "error": None, "skipped": False,
                "host": socket.gethostname(),
                "code": str(Path(agent.__file__).resolve().parent),
                "folder": pack(run)}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _resolve(base: str, sets: dict[str, Any]) -> dict[str, Any]:
    study, experiments = load_study(Path(base), sets)
    return resolved_study(study, experiments)


def run_on_ray(jobs: list, address: str | None, retries: int, config: RayConfig,
               root: Path) -> dict[str, dict[str, Any]]:
    """Run the jobs ``(base, overrides, name, values)`` as Ray tasks; each point's result
    by name, as the local executor's, with the ``host`` that ran it and where its
    ``code`` came from."""
    import ray

    _init(ray, address, runtime_env(config, root))
    results: dict[str, dict[str, Any]] = {}
    try:
        task = ray.remote(num_cpus=1, max_retries=retries)(remote_point)
        pending = {}
        for base, sets, name, _ in jobs:
            output = Path(sets["output"])
            resolved = _resolve(base, sets)
            partial = pack(output) if output.is_dir() else None
            ref = task.options(retry_exceptions=True).remote(resolved, name, partial)
            pending[ref] = (name, output, resolved)
        while pending:
            [ref], _ = ray.wait(list(pending), num_returns=1)
            name, output, resolved = pending.pop(ref)
            results[name] = _collect(ray, ref, name, output, resolved)
            log.info("point %s: %s (%d to go)", name, results[name]["status"], len(pending))
    finally:
        ray.shutdown()
    return results


def _collect(ray: Any, ref: Any, name: str, output: Path, resolved: dict[str, Any]
             ) -> dict[str, Any]:
    """A finished task's result; its run folder adopted on the head."""
    try:
        result = ray.get(ref)
    except Exception as exc:  # the point's own error, or Ray's when retries ran out
        log.error("point %s failed: %s", name, one_line(exc))
        return {"point": name, "status": "failed", "error": one_line(exc),
                "skipped": False}
    adopt(result.pop("folder"), output, resolved)
    return result


def _init(ray: Any, address: str | None, env: dict[str, Any]) -> None:
    try:
        ray.init(address=address, include_dashboard=False, log_to_driver=True,
                 ignore_reinit_error=True, logging_level=logging.WARNING,
                 runtime_env=env)
    except Exception as exc:  # Ray raises ConnectionError, RuntimeError, ... here
        where = address or "a local instance"
        raise UserError(f"cannot start or reach Ray at {where}: {one_line(exc)}",
                        key="address") from None
