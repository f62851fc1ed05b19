"""The configuration reference (``docs/configuration.md``), generated from the models.

Every key of every config model, with its type, default, bounds and the comment that
documents it in the source, so the page cannot drift from the code (a test compares the
committed page with this output). Regenerate with::

    python -m agent.cli.config_page > docs/configuration.md
"""

from __future__ import annotations

import inspect
import re
import sys
from pathlib import Path
from typing import Any, get_args, get_origin

from pydantic import BaseModel

from agent.analyse.calibration import CriterionConfig
from agent.config import (
    BlindSearchConfig,
    ExperimentConfig,
    ExplorationConfig,
    LearnerConfig,
    PPOConfig,
    RecurrentConfig,
    RedundancyConfig,
    StudyConfig,
    TestConfig,
    ValidationConfig,
)
from agent.provenance import checkout
from agent.run.ray_executor import RayConfig
from agent.run.sweep import SweepConfig
from sumo_scenario.config import (
    BevConfig,
    DynamicsConfig,
    EnvConfig,
    EstimatorConfig,
    FailureConfig,
    LeaderOverrides,
    LimitsConfig,
    MpcConfig,
    ObservationConfig,
    RewardConfig,
    SumoConfig,
    TrafficDraws,
)

#: (section title, model, the key prefix it sits under in a config file)
SECTIONS: tuple[tuple[str, type[BaseModel], str], ...] = (
    ("Study (`configs/study.yaml`)", StudyConfig, ""),
    ("Test protocol", TestConfig, "test."),
    ("The blind yardstick's search", BlindSearchConfig, "test.blind_search."),
    ("Redundancy diagnostic", RedundancyConfig, "redundancy."),
    ("Experiment (`configs/base.yaml`, `configs/expN.yaml`)", ExperimentConfig, ""),
    ("Learner (what every `algorithm` reads)", LearnerConfig, "learner."),
    ("PPO update", PPOConfig, "ppo."),
    ("Exploration", ExplorationConfig, "exploration."),
    ("Validation and selection", ValidationConfig, "validation."),
    ("Recurrent learner (`algorithm: recurrent_ppo`)", RecurrentConfig, "recurrent."),
    ("Sweep (`configs/sweep.yaml`, `configs/calibration*.yaml`)", SweepConfig, ""),
    ("Ray executor (what ships to the nodes)", RayConfig, "ray."),
    ("Calibration criterion", CriterionConfig, "criterion."),
    ("Environment (an experiment's `env:`)", EnvConfig, "env."),
    ("SUMO", SumoConfig, "env.sumo."),
    ("Leader overrides", LeaderOverrides, "env.leaders."),
    ("Mask", BevConfig, "env.bev."),
    ("Dynamics", DynamicsConfig, "env.dynamics."),
    ("Reward", RewardConfig, "env.reward."),
    ("Limits", LimitsConfig, "env.limits."),
    ("Mixed perturbation case", MpcConfig, "env.mpc."),
    ("Observation scales", ObservationConfig, "env.observation."),
    ("Perceptual failures", FailureConfig, "env.failures."),
    ("Uncertainty estimator", EstimatorConfig, "env.uncertainty."),
    ("Drawn traffic (the uncertain-traffic scenario)", TrafficDraws, "env.traffic."),
)
BOUNDS = (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤"), ("min_length", "at least"))


def field_comments(model: type[BaseModel]) -> dict[str, str]:
    """The ``#:`` lines above each field and a trailing ``# …`` comment, from the source."""
    lines = inspect.getsource(model).splitlines()
    out: dict[str, str] = {}
    pending: list[str] = []
    for line in lines:
        text = line.strip()
        if text.startswith("#:"):
            pending.append(text[2:].strip())
            continue
        match = re.match(r"^(\w+)\s*:\s*[^=]+(=.*)?$", text)
        if match and not text.startswith(("def ", "return", "class ")):
            trailing = text.split("#", 1)[1].strip() if "  #" in line else ""
            out[match.group(1)] = " ".join([*pending, trailing]).strip()
        pending = []
    return out


def type_name(annotation: Any) -> str:
    """A short readable type: ``int``, ``float | None``, ``one of 'a', 'b'``."""
    origin = get_origin(annotation)
    if annotation is type(None):
        return "none"
    if origin is None:
        return getattr(annotation, "__name__", str(annotation))
    args = get_args(annotation)
    if str(origin).endswith("Literal"):
        return "one of " + ", ".join(repr(a) for a in args)
    if origin is tuple:
        return f"list of {type_name(args[0])}" if args else "list"
    if origin is dict:
        return "mapping"
    return " or ".join(type_name(a) for a in args)


def bounds(field) -> str:
    found = []
    for item in field.metadata:
        for attribute, sign in BOUNDS:
            value = getattr(item, attribute, None)
            if value is not None:
                found.append(f"{sign} {value}")
    return ", ".join(found)


def default(field) -> str:
    if field.is_required():
        return "required"
    value = field.get_default(call_default_factory=True)
    if isinstance(value, BaseModel):
        return "(section below)"
    if isinstance(value, tuple):
        value = list(value)
    if isinstance(value, Path):
        return f"`{_shown_path(value)}`"
    return f"`{value!r}`"


def _shown_path(path: Path) -> str:
    """A path inside the repository relative to it (the page must not name a machine)."""
    root = checkout()
    try:
        return str(path.resolve().relative_to(root)) if root else str(path)
    except ValueError:
        return str(path)


def section(title: str, model: type[BaseModel], prefix: str) -> list[str]:
    comments = field_comments(model)
    lines = [f"## {title}", "", (inspect.getdoc(model) or "").split("\n\n")[0], "",
             "| key | type | default | bounds | meaning |", "|---|---|---|---|---|"]
    for name, field in model.model_fields.items():
        meaning = comments.get(name, "").replace("|", "\\|")
        kind = type_name(field.annotation).replace("|", "\\|")
        lines.append(f"| `{prefix}{name}` | {kind} | {default(field)} "
                     f"| {bounds(field)} | {meaning} |")
    return [*lines, ""]


def config_reference() -> str:
    """The whole page, as Markdown."""
    lines = ["# Configuration reference", "",
             "Generated from the config models by `python -m agent.cli.config_page` (a test keeps "
             "this page equal to the models). Keys are dotted as `--set` takes them; a key "
             "under `env.` goes in an experiment's `env:` mapping (or `--set env.…` for "
             "every experiment of a study).", ""]
    for title, model, prefix in SECTIONS:
        lines += section(title, model, prefix)
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    sys.stdout.write(config_reference())
