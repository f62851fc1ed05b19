"""``report.md`` of a scripted-only study (``scripted_only: true``): a task's yardsticks.

The scripted drivers on the study's paired test episodes, what seeing and being told are
worth to them, and whether the task meets the criteria of a task in which they are worth
something (:func:`agent.analyse.worth.task_figures`). No agent is trained; it is the
calibration of a task before any training (``docs/calibration.md``).
"""

from __future__ import annotations

from pathlib import Path

from agent.analyse import information, worth
from agent.analyse.report import blind_search_lines, metric_table, outcome_table
from agent.run_folder import StudyFolder, load_resolved
from agent.tables import read_table, write_json, write_text
from agent.yardsticks import described


def write_scripted_report(root: Path) -> Path:
    """Write ``report.md`` and ``yardsticks.json`` (the task figures) for ``root``."""
    study, experiments = load_resolved(root)
    folder = StudyFolder(root)
    episodes = read_table(folder.episodes)
    step = information.step_length(experiments)
    lines = ["# The task's scripted yardsticks", "",
             "A scripted-only study: no agent was trained. Scripted drivers on "
             f"{study.test.episodes} paired test episodes per case (seeds {study.test.seed}–"
             f"{study.test.seed + study.test.episodes - 1}): "
             + described(study.test.reference_drivers)
             + ".", "",
             *worth.section(episodes, {}, step), *blind_search_lines(root)]
    try:
        figures = worth.task_figures(episodes, step)
    except ValueError as exc:
        lines += [f"The task criteria are not evaluated: {exc}.", ""]
    else:
        write_json(folder.yardsticks, figures)
        lines += ["## Does the task make seeing and being told worth something?", "",
                  *worth.task_table([(root.name, figures)]), ""]
    lines += ["## Outcomes", "", outcome_table(episodes), "", "## Behaviour", "",
              metric_table(episodes), ""]
    write_text(folder.report, "\n".join(lines))
    return folder.report
