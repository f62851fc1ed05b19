"""The Docker image installs and starts pudrive exactly as the README tells a user to."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_main_command() -> list[str]:
    """The README's main-job line, split at ``&&``."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    line = next(ln for ln in text.splitlines()
                if "pudrive study" in ln and ln.startswith("python3 -m venv"))
    return [part.strip() for part in line.split("&&")]


def dockerfile() -> str:
    return (ROOT / "docker" / "Dockerfile").read_text(encoding="utf-8")


def docker_install_commands() -> list[str]:
    """The commands of the Dockerfile's venv-install RUN, index option removed."""
    text = dockerfile().replace("\\\n", " ")
    run = next(ln for ln in text.splitlines() if ln.startswith("RUN python3 -m venv"))
    run = re.sub(r"\$\{TORCH_INDEX_URL:\+[^}]*\}", "", run.removeprefix("RUN "))
    return [" ".join(part.split()) for part in run.split("&&")]


def test_image_installs_as_the_readme_does():
    venv, install, _ = readme_main_command()
    assert docker_install_commands() == [venv, install]


def test_image_entry_is_the_readme_main_job():
    *_, run = readme_main_command()
    program, subcommand = shlex.split(run)[:2]
    entry = json.loads(re.search(r"^ENTRYPOINT (.*)$", dockerfile(), re.M).group(1))
    cmd = json.loads(re.search(r"^CMD (.*)$", dockerfile(), re.M).group(1))
    assert Path(program).name == entry[0] == "pudrive"
    assert cmd[0] == subcommand == "study"


def test_readme_docker_section_builds_this_dockerfile():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "docker build -f docker/Dockerfile" in text
    page = (ROOT / "docs" / "docker.md").read_text(encoding="utf-8")
    assert "docker build -f docker/Dockerfile" in page
    assert "podman build -f docker/Dockerfile" in page


def readme_test_command() -> list[str]:
    """The README's test line, split at ``&&``."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    line = next(ln for ln in text.splitlines()
                if "pytest" in ln and ln.startswith("python3 -m venv"))
    return [part.strip() for part in line.split("&&")]


def test_compose_tests_service_runs_the_readme_test_command():
    import yaml

    compose = yaml.safe_load((ROOT / "docker" / "compose.yaml").read_text(encoding="utf-8"))
    service = compose["services"]["tests"]
    shell, flag, script = service["entrypoint"]
    assert (shell, flag) == ("sh", "-c")
    _, install, run = readme_test_command()
    # the image has its venv and torch already: the same install less the torch pin
    assert [part.strip() for part in script.split("&&")] == [
        " ".join(w for w in install.split() if not w.startswith("torch==")), run]
    mounts = {m.split(":")[1] for m in service["volumes"]}
    assert {"/opt/pudrive/tests", "/opt/pudrive/docker", "/opt/pudrive/docs",
            "/opt/pudrive/mkdocs.yml"} <= mounts
