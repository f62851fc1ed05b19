"""How long a study's worker takes to start: forkserver with and without the preload.

Every pool and vector env of a study starts its workers from a forkserver
(``agent.lifetime.worker_context``) that has imported PyTorch, SB3, libsumo and the
worker code once (``PRELOAD``), so that a worker is a fork of a loaded interpreter
instead of one that imports them itself; a pool whose workers build or load models also
preloads what PyTorch's optimiser imports the first time one is made (``MODEL_PRELOAD``,
mode ``models``). A study starts dozens of workers (each
training's validator and envs, the test and redundancy pools, the trainings
themselves). Each mode runs in a fresh interpreter (a forkserver is started once per
process, with the preload list in force then): it starts ``--workers`` one-worker pools
one after another, each running a task that imports what a test worker imports, makes
an optimiser (as loading a model does) and returns, and times each from the pool's
creation to the task's result. The first worker's time holds the server's own start
(and, preloaded, its imports).

Usage: python -m benchmarks.worker_startup [--workers N] [--repeats R] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

from benchmarks.machine import describe, print_header, print_table, write_json

#: What a test worker imports before its first episode (the preloaded modules' users).
WORKER_IMPORTS = ("torch", "stable_baselines3", "sumo_scenario.env", "agent.evaluate.testing")
MODES = ("models", "preloaded", "plain")


def _ready() -> int:
    """A worker's first task: import what a test worker needs and make an optimiser, as
    loading a model does."""
    import importlib

    for name in WORKER_IMPORTS:
        importlib.import_module(name)
    import torch

    torch.optim.Adam(torch.nn.Linear(1, 1).parameters())
    return len(sys.modules)


def measure(mode: str, workers: int) -> list[float]:
    """Seconds from each of ``workers`` successive one-worker pools' creation to its first
    result, in this process (call it in a fresh interpreter)."""
    import concurrent.futures as cf
    import multiprocessing
    import time

    from agent.lifetime import START_METHOD, worker_context

    context = (worker_context(models=mode == "models") if mode != "plain"
               else multiprocessing.get_context(START_METHOD))
    times = []
    for _ in range(workers):
        start = time.perf_counter()
        with cf.ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
            pool.submit(_ready).result()
        times.append(time.perf_counter() - start)
    return times


def _in_fresh_interpreter(mode: str, workers: int) -> list[float]:
    code = ("import json, sys; from benchmarks.worker_startup import measure; "
            f"print(json.dumps(measure({mode!r}, {workers})))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=6, help="pools started per run")
    parser.add_argument("--repeats", type=int, default=3, help="runs per mode, alternating")
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)
    info = describe()
    print_header(info)
    runs: dict[str, list[list[float]]] = {mode: [] for mode in MODES}
    for _ in range(args.repeats):
        for mode in MODES:
            runs[mode].append(_in_fresh_interpreter(mode, args.workers))
    figures: dict[str, dict[str, float]] = {}
    for mode in MODES:
        figures[mode] = {
            "first_worker_s": statistics.median(run[0] for run in runs[mode]),
            "later_worker_s": statistics.median(t for run in runs[mode] for t in run[1:])
            if args.workers > 1 else float("nan"),
            "all_workers_s": statistics.median(sum(run) for run in runs[mode]),
        }
    ratio = figures["preloaded"]["all_workers_s"] / figures["plain"]["all_workers_s"]
    figures["preloaded_over_plain"] = {"all_workers": ratio}
    models = figures["models"]["all_workers_s"] / figures["preloaded"]["all_workers_s"]
    figures["models_over_preloaded"] = {"all_workers": models}
    rows = []
    for mode in MODES:
        f = figures[mode]
        rows += [(f"{mode}: first worker (the server's start included)",
                  f"{f['first_worker_s']:.2f} s"),
                 (f"{mode}: each later worker", f"{f['later_worker_s']:.2f} s"),
                 (f"{mode}: {args.workers} workers in a row", f"{f['all_workers_s']:.2f} s")]
    rows.append(("preloaded / plain, all workers", f"{ratio:.2f}"))
    rows.append(("models / preloaded, all workers", f"{models:.2f}"))
    print(f"medians of {args.repeats} runs per mode")
    print_table(rows)
    write_json(args.json, info, figures)


if __name__ == "__main__":
    main()
