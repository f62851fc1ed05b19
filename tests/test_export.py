"""``pudrive export`` keeps what a reader needs and nothing else, for a study and a sweep,
from the run folder's one layout (``agent.run_folder``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.run.export import export_run

KEPT = ["report.md", "config.yaml", "command.txt", "versions.json", "timings.json",
        "test/episodes.parquet", "test/episodes.csv", "test/both_ways.parquet",
        "test/both_ways.csv", "test/information_controls.parquet",
        "test/information_controls.csv", "redundancy/redundancy.parquet",
        "redundancy/redundancy.csv", "test/gallery/exp1.npz", "figures/outcomes.png",
        "exp1/config.yaml", "exp1/selection.json", "exp1/validation.csv",
        "exp1/validation.parquet", "exp1/train_episodes.csv", "exp1/train_episodes.parquet"]
LEFT = ["exp1/model.zip", "exp1/top/episode_3.pt", "exp1/checkpoints/model-00001.zip",
        "test/traces.parquet", "test/parts/exp1__a__0000.parquet", "videos/exp1_a_ep0.mp4",
        "redundancy/parts/exp1.parquet", "figures/notes.txt"]


CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def make(root: Path, names: list[str], output: Path | None = None) -> None:
    """The files ``names``, each holding its name, but a study folder's ``config.yaml``:
    the smoke study's, resolved (export refuses a folder whose config is not one), with
    ``output`` as its output folder."""
    from agent.config import load_study
    from agent.run_folder import resolved_study, save_config

    for name in names:
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(name)
    if "config.yaml" in names:
        sets = {"output": str(output)} if output else None
        save_config(root, resolved_study(*load_study(CONFIGS / "smoke.yaml", sets)))


def files(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in root.rglob("*")
            if p.is_file() and p.name != ".pudrive"}


def test_a_study_export_holds_the_results_and_no_models_or_traces(tmp_path):
    run = tmp_path / "run"
    make(run, KEPT + LEFT)
    written = export_run(run, tmp_path / "out")
    assert files(tmp_path / "out") == set(KEPT)
    assert len(written) == len(KEPT)
    assert (tmp_path / "out" / "config.yaml").read_bytes() == (run / "config.yaml").read_bytes()
    assert (tmp_path / "out" / "exp1" / "selection.json").read_text() == "exp1/selection.json"


def test_a_sweep_export_keeps_the_sweep_layout(tmp_path):
    sweep = tmp_path / "sweep"
    tables = ["report.md", "points.json", "episodes.parquet", "episodes.csv",
              "success_rates.csv", "criterion.csv", "criterion_per_seed.csv",
              "criterion2_per_seed.csv", "as_trained.csv", "information_per_seed.csv",
              "information_controls_per_seed.csv", "redundancy_per_seed.csv",
              "perception_per_seed.csv", "both_ways.csv", "figures/seed_points.png"]
    make(sweep, [*tables, "success_rates.parquet"])
    make(sweep / "points" / "p000__seed-1", KEPT + LEFT)
    make(sweep / "points" / "p001__seed-2", ["config.yaml"])  # unfinished: no report
    export_run(sweep, tmp_path / "out")
    assert files(tmp_path / "out") == set(tables) | {f"points/p000__seed-1/{n}" for n in KEPT}


@pytest.mark.parametrize("root", ["working directory", "checkout"])
def test_an_export_names_no_absolute_path_of_the_working_directory_or_checkout(
        tmp_path, monkeypatch, root):
    """Exported from a folder outside this checkout, the text names neither that folder
    nor the checkout (a run folder under it, the shipped configs it read)."""
    from agent.provenance import checkout

    assert checkout() == Path(__file__).resolve().parents[1]
    monkeypatch.chdir(tmp_path)
    base = tmp_path if root == "working directory" else checkout()
    run = tmp_path / "run"
    make(run, KEPT, output=base / "runs" / "smoke")
    watch = f"pudrive watch {base / 'runs' / 'study' / 'points' / 'p000'} --case a"
    (run / "report.md").write_text(f"Video: `{watch}`\n")
    export_run(run, tmp_path / "out")
    assert (tmp_path / "out" / "report.md").read_text() == (
        "Video: `pudrive watch runs/study/points/p000 --case a`\n")
    config = (tmp_path / "out" / "config.yaml").read_text()
    assert str(base) in (run / "config.yaml").read_text() and str(base) not in config
    assert "  output: runs/smoke\n" in config
    assert (run / "report.md").read_text() == f"Video: `{watch}`\n"  # the run is untouched


def test_an_exported_study_copied_back_is_the_same_study(tmp_path, monkeypatch):
    """A study naming its experiment by an absolute path in the checkout: exported (the
    path cut to a relative one), the export is the same study to resume or test again,
    as it is with its overrides' reasons edited, while a changed training value still
    makes it another."""
    from agent.config import load_study
    from agent.run_folder import check_same_study, resolved_study, save_config
    from sumo_scenario.errors import UserError

    monkeypatch.chdir(tmp_path)
    study = tmp_path / "study.yaml"
    study.write_text(f"experiments: [{CONFIGS / 'exp1.yaml'}]\n")
    run = tmp_path / "run"
    make(run, ["report.md"])
    save_config(run, resolved_study(*load_study(study)))
    export_run(run, tmp_path / "out")
    assert str(CONFIGS) not in (tmp_path / "out" / "config.yaml").read_text()
    assert check_same_study(tmp_path / "out", resolved_study(*load_study(study))) is None
    with pytest.raises(UserError, match="total_steps"):
        check_same_study(tmp_path / "out",
                         resolved_study(*load_study(study, {"total_steps": 5})))
    # the study's own reasons for its overrides are prose: edited, the study is the same
    study.write_text(study.read_text() + "overrides: {reasons: {total_steps: why}}\n")
    assert check_same_study(tmp_path / "out", resolved_study(*load_study(study))) is None
