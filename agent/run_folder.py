"""Reading a study's run folder: the resolved study and experiments saved in it.

The one place that knows the layout of ``config.yaml`` in a run folder, shared by the
study (which writes it), the report, the test command, the sweep and ``watch``.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from agent.config import ExperimentConfig, StudyConfig
from sumo_scenario.errors import UserError


def load_resolved(root: Path) -> tuple[StudyConfig, list[ExperimentConfig]]:
    """The study and experiments as saved in a run folder."""
    path = root / "config.yaml"
    if not path.is_file():
        raise UserError("not a study run folder (no config.yaml)", root)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        study = StudyConfig.model_validate(data["study"])
        experiments = [ExperimentConfig.model_validate(e) for e in data["experiments"].values()]
    except (yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        raise UserError(f"not a run folder of this version ({type(exc).__name__}); run "
                        "the study again into a new folder", path) from None
    return study, experiments
