"""Env throughput against a bare libsumo loop on the same scene, and its scaling with traffic.

Prints, in one run (medians of repeated timings):
- env steps/s with random actions, resets included;
- a bare libsumo loop over the same scene that only sets the ego's speed, steps, and
  reads every vehicle's position;
- their ratio;
- the time of the libsumo calls one env step makes (speed commands, step, collisions,
  subscription) without the env's own work: what any env reading this much pays;
- the time of SUMO's reload of the scene (what a reset cannot avoid) and the env's
  episodes per step under random actions, and from the two and the calls above the
  ceiling of any env on libsumo that reads what this one reads, on these episodes;
- the env's step time with 0, 10, 50 and 200 background vehicles;
- the env's step time when each step follows one forward pass of the experiments' actor
  (batch 1, as in a training rollout), and when it follows a read of as many bytes as the
  actor's weights: what the env costs inside training, and whether the cache explains it;
- a step through a pipe to the env in a worker process (as ``SubprocVecEnv`` runs it),
  the round trip and the worker's own step time, with both sides blocking on the pipe
  as SB3 does, and with both polling it (neither core idles between steps).

Usage: python -m benchmarks.env_throughput [--steps N] [--repeats R] [--json PATH]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.bare_sumo import EPISODE_STEPS, BareSumoLoop
from benchmarks.machine import describe, print_header, print_table, write_json
from sumo_scenario.env import UncertainPerceptionEnv
from sumo_scenario.paths import DATA_DIR

SHIPPED = DATA_DIR / "road.rou.xml"


def env_rate(config: dict, steps: int) -> tuple[float, int]:
    """Env steps/s with uniform random actions, resets included, and the resets made."""
    env = UncertainPerceptionEnv(config)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 1)).astype(np.float32)
    env.reset(seed=0)
    resets = 0
    start = time.perf_counter()
    for i in range(steps):
        _, _, terminated, truncated, _ = env.step(actions[i])
        if terminated or truncated:
            env.reset()
            resets += 1
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate, resets


def bare_rate(config: dict, steps: int) -> float:
    """Steps/s of the bare libsumo loop on the same files (:class:`BareSumoLoop`)."""
    loop = BareSumoLoop(config)
    loop.start()
    start = time.perf_counter()
    for i in range(steps):
        loop.step(3.0 + (i % 10) * 0.1)
        if i % EPISODE_STEPS == EPISODE_STEPS - 1:
            loop.start()
    rate = steps / (time.perf_counter() - start)
    loop.close()
    return rate


def reload_time(config: dict, reloads: int) -> float:
    """Median time [ms] of SUMO reloading the env's scene and taking the ego
    (:meth:`BareSumoLoop.start`): the part of a reset no env on libsumo can avoid."""
    loop = BareSumoLoop(config)
    times = []
    for _ in range(reloads):
        t0 = time.perf_counter()
        loop.start()
        times.append(time.perf_counter() - t0)
    loop.close()
    return statistics.median(times) * 1e3


def sumo_calls_step_time(config: dict, steps: int) -> float:
    """Median time [µs] of the libsumo calls one env step makes, without the env's own
    work: the ego's and the leaders' speed commands, SUMO's step, the collisions and the
    ego's context subscription. What any env on libsumo that reads what this one reads
    pays per step."""
    import libsumo

    env = UncertainPerceptionEnv(config)
    env.reset(seed=0)  # the env's scene and its subscription
    ego, leaders = env.ego_id, [leader.vid for leader in env.controller.leaders]
    vehicle, simulation = libsumo.vehicle, libsumo.simulation
    times = []
    for i in range(steps):
        t0 = time.perf_counter()
        vehicle.setSpeed(ego, 2.0)
        for vid in leaders:
            vehicle.setSpeed(vid, 2.0)
        libsumo.simulationStep()
        simulation.getCollisions()
        vehicle.getContextSubscriptionResults(ego)
        times.append(time.perf_counter() - t0)
        if i % EPISODE_STEPS == EPISODE_STEPS - 1:
            env.reset(seed=0)
    env.close()
    return statistics.median(times) * 1e6


def background_routes(folder: Path, count: int) -> Path:
    """The shipped routes plus ``count`` parked cars, half ahead in the ego lane far
    beyond the leaders, half in the oncoming lane, so they stay in and near the mask."""
    text = SHIPPED.read_text(encoding="utf-8")
    cars = []
    for i in range(count):
        if i % 2 == 0:
            pos, route = 80.0 + 8.0 * (i // 2), "ego_route"
        else:
            pos, route = 980.0 - 8.0 * (i // 2), "oncoming"
        cars.append(f'<vehicle id="bg{i}" type="leader_car" route="{route}" depart="0" '
                    f'departPos="{pos}" departSpeed="0" insertionChecks="none"/>')
    text = text.replace('<route id="ego_route" edges="ego_road"/>',
                        '<route id="ego_route" edges="ego_road"/>'
                        '<route id="oncoming" edges="oncoming_road"/>')
    text = text.replace("</routes>", "".join(cars) + "</routes>")
    path = folder / f"bg{count}.rou.xml"
    path.write_text(text, encoding="utf-8")
    return path


def step_time(config: dict, steps: int) -> float:
    """Median env step time [µs] with a constant gentle throttle (no resets)."""
    env = UncertainPerceptionEnv(config)
    env.reset(seed=0)
    times = []
    action = np.array([0.1], dtype=np.float32)
    for _ in range(steps):
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        times.append(time.perf_counter() - t0)
        if terminated or truncated:
            env.reset(seed=0)
    env.close()
    return statistics.median(times) * 1e6


def actor(config_path: str = "configs/exp1.yaml"):
    """The experiments' rollout step's actor (``FixedStdPolicy.actor_mean`` of a fresh
    model, batch 1, no gradient) and the number of its weights."""
    import torch

    from agent.config import load_experiment
    from agent.envs import EnvFactory, vectorize
    from agent.learners.policies import configure_torch, make_model

    configure_torch()
    config = load_experiment(config_path)
    venv = vectorize([EnvFactory(config.env_config())], config.seed)
    policy = make_model(config, venv, None).policy
    venv.close()
    obs = torch.zeros((1, *policy.observation_space.shape))
    weights = sum(p.numel() for p in [*policy.mlp_extractor.policy_net.parameters(),
                                      *policy.action_net.parameters()])

    def forward() -> None:
        with torch.no_grad():
            policy.actor_mean(obs)

    return forward, weights


def interleaved_step_times(config: dict, steps: int) -> dict[str, float]:
    """Median env step time [µs] alone, after one actor forward, and after reading as
    many bytes as the actor's weights (in turn, step by step, so drift hits all alike)."""
    forward, weights = actor()
    memory = np.ones(weights, dtype=np.float32)
    between = {"alone": lambda: None, "after_actor": forward, "after_read": memory.sum}
    env = UncertainPerceptionEnv(config)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    times: dict[str, list[float]] = {name: [] for name in between}
    for i in range(steps):
        name = list(between)[i % len(between)]
        between[name]()
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        times[name].append(time.perf_counter() - t0)
        if terminated or truncated:
            env.reset()
    env.close()
    return {name: statistics.median(t) * 1e6 for name, t in times.items()} | {
        "actor_weights_MB": weights * 4 / 1e6}


def _pipe_worker(connection, config: dict, poll: bool) -> None:
    """Steps the env for each action received and sends back what the env returned;
    on ``None``, sends the median of its own step times [s] and stops."""
    env = UncertainPerceptionEnv(config)
    env.reset(seed=0)
    connection.send("ready")
    times = []
    while True:
        while poll and not connection.poll(0):
            pass
        action = connection.recv()
        if action is None:
            break
        t0 = time.perf_counter()
        result = env.step(action)
        if result[2] or result[3]:
            env.reset()
        times.append(time.perf_counter() - t0)
        connection.send(result)
    env.close()
    connection.send(statistics.median(times))


def worker_step_times(config: dict, steps: int, poll: bool) -> dict[str, float]:
    """Median round trip [µs] of a step sent to the env in a worker process
    (forkserver, as in training) and the worker's median own step time [µs];
    ``poll``: both sides poll the pipe instead of blocking on it."""
    from agent.lifetime import worker_context

    context = worker_context()
    here, there = context.Pipe()
    worker = context.Process(target=_pipe_worker, args=(there, config, poll))
    worker.start()
    here.recv()
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 1)).astype(np.float32)
    trips = []
    for action in actions:
        t0 = time.perf_counter()
        here.send(action)
        while poll and not here.poll(0):
            pass
        here.recv()
        trips.append(time.perf_counter() - t0)
    here.send(None)
    own = here.recv()
    worker.join()
    return {"round_trip": statistics.median(trips) * 1e6, "worker_step": own * 1e6}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    info = describe()
    print_header(info)
    config = {"condition": 3}
    env_rate(config, 200)  # compiles the mask's kernels (or loads their cache) untimed
    env_runs = [env_rate(config, args.steps) for _ in range(args.repeats)]
    bare_rates = [bare_rate(config, args.steps) for _ in range(args.repeats)]
    env_med = statistics.median(rate for rate, _ in env_runs)
    bare_med = statistics.median(bare_rates)
    calls = statistics.median(sumo_calls_step_time(config, args.steps)
                              for _ in range(args.repeats))
    reload_ms = statistics.median(reload_time(config, 50) for _ in range(args.repeats))
    resets = env_runs[0][1]  # the same actions in every repeat
    floor_us = calls + reload_ms * 1e3 * resets / args.steps
    episode = f"{args.steps / resets:,.0f}" if resets else f"no reset in {args.steps:,}"
    figures = {"env_steps_per_s": env_med, "bare_steps_per_s": bare_med,
               "env_over_bare": env_med / bare_med, "sumo_calls_us": calls,
               "reload_ms": reload_ms, "resets": resets,
               "libsumo_ceiling_steps_per_s": 1e6 / floor_us,
               "step_us": {}, "bare_step_us": {}}
    rows = [("env steps/s (scenario 3, random actions, resets)", f"{env_med:,.0f}"),
            ("bare libsumo loop steps/s, same scene", f"{bare_med:,.0f}"),
            ("env / bare", f"{env_med / bare_med:.2f}"),
            ("libsumo calls of one env step, alone", f"{calls:.1f} us"),
            ("SUMO's reload of the scene (a reset's floor)", f"{reload_ms:.2f} ms"),
            ("env steps per episode, random actions", episode),
            ("ceiling of any env on libsumo reading as much, these episodes",
             f"{1e6 / floor_us:,.0f} steps/s ({floor_us:.1f} us per step)")]
    with tempfile.TemporaryDirectory() as folder:
        for count in (0, 10, 50, 200):
            routes = background_routes(Path(folder), count)
            cfg = {**config, "sumo": {"route_files": [str(routes)],
                                      "net_file": str(DATA_DIR / "road.net.xml")}}
            micros = statistics.median(step_time(cfg, args.steps // 4)
                                       for _ in range(args.repeats))
            bare = 1e6 / statistics.median(bare_rate(cfg, args.steps // 4)
                                           for _ in range(args.repeats))
            figures["step_us"][count], figures["bare_step_us"][count] = micros, bare
            rows.append((f"step time, {count} background vehicles",
                         f"{micros:.1f} us (bare loop {bare:.1f} us, {micros / bare:.2f}x)"))
    mixed = interleaved_step_times(config, 3 * args.steps)
    figures["interleaved_step_us"] = mixed
    rows += [("step time alone (random actions)", f"{mixed['alone']:.1f} us"),
             ("step time after one actor forward", f"{mixed['after_actor']:.1f} us"),
             (f"step time after reading {mixed['actor_weights_MB']:.2f} MB",
              f"{mixed['after_read']:.1f} us")]
    figures["worker_us"] = {mode: worker_step_times(config, args.steps, mode == "polling")
                            for mode in ("blocking", "polling")}
    rows += [(f"step through a pipe to a worker process, {mode}",
              f"{w['round_trip']:.1f} us round trip (the worker's own step "
              f"{w['worker_step']:.1f} us)") for mode, w in figures["worker_us"].items()]
    print(f"medians of {args.repeats} repeats of {args.steps} steps")
    print_table(rows)
    write_json(args.json, info, figures)


if __name__ == "__main__":
    main()
