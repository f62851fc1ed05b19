"""The real ``pudrive`` CLI as a subprocess, for the whole-program tests: run it, give it
a tiny study, kill it when it gets somewhere, read what it says."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


def pudrive(*args: str, timeout: float = 900, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "agent.cli", *args], capture_output=True,
                          text=True, check=False, timeout=timeout, cwd=ROOT, **kwargs)


def one_line(done: subprocess.CompletedProcess, *parts: str) -> None:
    """Exit status 2 and a single stderr line that names each of ``parts``."""
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr[-2000:]
    for part in parts:
        assert part in lines[0], lines[0]


def read_state(out: Path) -> dict:
    """A training's checkpoint state (``checkpoints/state.json``)."""
    return json.loads((out / "checkpoints" / "state.json").read_text())


def tiny_study(folder: Path, output: Path, experiments: tuple[str, ...] = ("exp3",),
               redundancy_episodes: int = 2, n_envs: int = 1) -> Path:
    """A study config of a few seconds per stage; ``redundancy_episodes=0`` skips the
    redundancy diagnostic, for tests about something else; ``n_envs`` > 1 trains each
    experiment on envs in worker processes."""
    path = folder / "tiny.yaml"
    listed = ", ".join(str(CONFIGS / f"{name}.yaml") for name in experiments)
    path.write_text(
        f"output: {output}\n"
        f"experiments: [{listed}]\n"
        "test: {episodes: 2, cases: [c, mpc], condition4: false, traces: 1,\n"
        "       blind_search: {speeds: [1.0, 3.0], episodes: 1}}\n"
        f"redundancy: {{episodes: {redundancy_episodes}}}\n"
        "overrides:\n"
        "  total_steps: 1024\n"
        f"  n_envs: {n_envs}\n"
        "  ppo: {n_steps: 128, batch_size: 64, n_epochs: 2}\n"
        "  validation: {every_episodes: 1, episodes: 1}\n"
        "  env: {limits: {t_max: 600, t_bound: 100}}\n")
    return path


def session(pid: int) -> list[int]:
    """Live (not zombie) processes of the session ``pid`` leads."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[3]) == pid and fields[0] != "Z":
            found.append(int(entry.name))
    return found


def wait_for(condition, seconds: float = 180) -> None:
    """Poll ``condition()`` until it is true; fail the test after ``seconds``."""
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def kill_when(out: Path, ready, args: list[str], delay: float,
              log: Path | None = None, main_only: bool = False) -> bool:
    """Start ``pudrive study``, wait until ``ready(out)``, then ``delay`` seconds, and
    kill its whole process group; False if the study ended before it was ready. Its
    error output goes to ``log`` if given. ``main_only`` kills the main process alone
    (SIGKILL, no chance to clean up) and checks that its workers, there before, are all
    gone within ten seconds."""
    with open(log or os.devnull, "w") as err:
        proc = subprocess.Popen([sys.executable, "-m", "agent.cli", "study", *args],
                                cwd=ROOT, stdout=subprocess.DEVNULL, stderr=err,
                                start_new_session=True)
    deadline = time.monotonic() + 300
    while not ready(out) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(delay)
    alive = proc.poll() is None
    if alive and main_only:
        assert len(session(proc.pid)) > 2, "no workers to outlive the main process"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        wait_for(lambda: not session(proc.pid), seconds=10)
    elif alive:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    return alive
