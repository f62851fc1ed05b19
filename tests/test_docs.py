"""The documentation cannot drift: the configuration page lists every field of every
config model, as the models say."""

from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel

from agent.cli.config_page import SECTIONS, config_reference

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_configuration_page_is_generated_from_the_models():
    page = (DOCS / "configuration.md").read_text(encoding="utf-8")
    assert page == config_reference(), (
        "docs/configuration.md is out of date: python -m agent.cli.config_page > "
        "docs/configuration.md")


def test_every_field_of_every_model_is_listed():
    page = config_reference()
    covered = {model for _, model, _ in SECTIONS}
    for _, model, prefix in SECTIONS:
        for name, field in model.model_fields.items():
            assert f"| `{prefix}{name}` |" in page, f"{prefix}{name}"
            nested = field.annotation
            if isinstance(nested, type) and issubclass(nested, BaseModel):
                assert nested in covered, f"{prefix}{name}: {nested.__name__} has no section"


def test_the_site_builds_strictly(tmp_path):
    """Every page, link, image and API reference resolves (``mkdocs build --strict``)."""
    import os
    import subprocess
    import sys

    root = DOCS.parent
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q",
                           "-f", str(root / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                          capture_output=True, text=True, check=False, timeout=300,
                          cwd=root, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, done.stderr[-3000:]
    assert (tmp_path / "site" / "configuration" / "index.html").is_file()
    assert (tmp_path / "site" / "img" / "mask.png").is_file()


def test_cli_page_is_generated_from_the_parser():
    from agent.cli.cli_page import cli_reference

    page = (DOCS / "cli.md").read_text(encoding="utf-8")
    assert page == cli_reference(), (
        "docs/cli.md is out of date: python -m agent.cli.cli_page > docs/cli.md")
    for command in ("study", "train", "test", "report", "watch", "export", "sweep",
                    "scenario check"):
        assert f"## pudrive {command}\n" in page


def test_readme_and_docs_link_nowhere_outside_the_repository():
    """Every relative link or image of README and docs resolves to a file of the
    repository, and no text points into the folders around a clone."""
    import re

    root = DOCS.parent
    pages = [root / "README.md", *sorted(DOCS.glob("*.md"))]
    link = re.compile(r"\]\(([^)\s]+)\)")
    for page in pages:
        text = page.read_text(encoding="utf-8")
        assert "../shared" not in text and "/work/" not in text, page.name
        for target in link.findall(text):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue  # a web address or an anchor
            path = (page.parent / target.split("#")[0]).resolve()
            assert path.is_relative_to(root), f"{page.name}: {target} leaves the repository"
            assert path.exists(), f"{page.name}: {target} does not exist"


def test_no_commit_hash_or_issue_number_in_the_text_a_user_reads():
    """README, docs, configs and the code's text say what is: no commit a clone may not
    have, no issue of a tracker it cannot open (provenance: each run folder's
    ``versions.json``)."""
    import re

    root = DOCS.parent
    commit = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")
    issue = re.compile(r"\bissues?\s*#?\d+|\bgit show\b", re.IGNORECASE)
    files = [root / "README.md", *DOCS.glob("*.md"), *(root / "configs").glob("*.yaml"),
             *(p for folder in ("agent", "sumo_scenario", "benchmarks", "docker")
               for p in (root / folder).rglob("*") if p.suffix in (".py", ".yaml", ".md")
               or p.name == "Dockerfile")]
    found = [f"{path.relative_to(root)}:{number}: {line.strip()}"
             for path in files
             for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
             if commit.search(line) or issue.search(line)]
    assert not found, "\n".join(found[:10])
