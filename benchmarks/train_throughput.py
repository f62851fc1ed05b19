"""PPO training throughput on the real env against a null env with identical spaces.

Both runs use the experiment's network, hyperparameters and number of envs (vectorised as
in training: one env in the trainer's process, more each in a worker process); the null
env returns zeros and ends an episode every 800 steps. The ratio says how much of training
time the simulation costs. Also: the null env whose every step also runs the bare libsumo
loop of ``benchmarks.bare_sumo`` (SUMO's own work and nothing of the env around it): its
ratio to the null env is the ceiling that any env stepping SUMO in the trainer's process
can reach on this machine; the same with its episodes as long as the real env's were in
the same repeat (each reset reloads SUMO, so that ceiling holds for these episodes),
and as long as a whole training's were on average (the trainings of a finished study,
``--study``, by default the committed ``results/study``: early in a training episodes
are shorter than later); the real env in a worker process even when it is the
only one (the price of a process boundary per step, against sharing the trainer's
caches), and the actor's forward pass at batch 1 in torch and through the numpy copy of
its layers that every rollout step runs: torch's fixed cost per call at this size.
The past masks' own cost, on identical episodes (the end-to-end history rows train fresh
policies that drive other episodes): the real env keeping them while its policy is fed the
current frame (the one-frame row's episodes, checked by their lengths and rewards), and
the learner on the null env with their observation, fed whole and encoded.
The stabilised learner (the learner keys of ``configs/study-priced-calibration.yaml``,
its normalisations running as in training) on the real env, on the null env (its own
cost on identical episodes, against the null row) and with the learned Beta.
Every env's throughput is also given against the in-process ceiling (the bare loop with
the real env's episodes), and the update's arithmetic rate [GFLOP/s] beside that of a
one-thread matrix product of the update's size measured in the same run: how close to
this CPU's limit training runs.

``--stabilised-pairs N`` measures only the stabilised learner's two ratios, each the
median of N pairs measured back to back (default and stabilised learner, on the real env
and on the null env): on a machine whose speed drifts within minutes a pair's ratio
holds where the medians of separately timed rows do not. ``--set KEY=VALUE`` (repeated)
gives the stabilised learner more values, e.g. a calibration point's.

Usage: python -m benchmarks.train_throughput [--config configs/exp3.yaml] [--steps N]
       [--repeats R] [--study FOLDER] [--json PATH] [--stabilised-pairs N [--set K=V ...]]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import SubprocVecEnv

from agent.config import deep_merge, flatten, load_experiment, load_study, parse_sets
from agent.envs import EnvFactory, vectorize
from agent.learners.policies import configure_torch, make_model, observation_statistics
from agent.lifetime import worker_context
from agent.tables import read_table
from agent.train.rewards import reward_scaling
from benchmarks.bare_sumo import BareSumoLoop
from benchmarks.machine import describe, print_header, print_table, write_json

#: Steps of the null env's episodes.
NULL_EPISODE_STEPS = 800


class NullEnv(gym.Env):
    """The real env's spaces, no simulation; an episode ends every ``episode_steps``."""

    def __init__(self, observation_space: gym.spaces.Box, action_space: gym.spaces.Box,
                 episode_steps: int = NULL_EPISODE_STEPS):
        self.observation_space = observation_space
        self.action_space = action_space
        self.episode_steps = episode_steps
        self._zeros = np.zeros(observation_space.shape, dtype=np.float32)
        self._t = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._t = 0
        return self._zeros.copy(), {}

    def step(self, action):
        self._t += 1
        return self._zeros.copy(), 0.0, self._t >= self.episode_steps, False, {}


class BareSumoEnv(NullEnv):
    """The null env, each step also driving the bare libsumo loop (the action sets the
    ego's speed), each reset reloading its scene."""

    def __init__(self, observation_space: gym.spaces.Box, action_space: gym.spaces.Box,
                 env_config: dict, episode_steps: int = NULL_EPISODE_STEPS):
        super().__init__(observation_space, action_space, episode_steps)
        self._loop = BareSumoLoop(env_config)

    def reset(self, *, seed=None, options=None):
        self._loop.start()
        return super().reset(seed=seed, options=options)

    def step(self, action):
        self._loop.step(3.0 + 0.1 * float(action[0]))
        return super().step(action)

    def close(self):
        self._loop.close()


class CurrentFrameOnly(gym.ObservationWrapper):
    """The env with past masks, its observation cut to the one-frame layout's (the past
    masks are the layout's tail): the env does all of the history's work, and a policy
    seeded as the one-frame row's acts exactly as that row's, on the same episodes."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self._end = env.unwrapped.layout.past.start
        space = env.observation_space
        self.observation_space = gym.spaces.Box(space.low[:self._end], space.high[:self._end],
                                                dtype=space.dtype)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return observation[:self._end]


class CurrentFrameFactory:
    """Builds :class:`CurrentFrameOnly` around the real env with past masks."""

    def __init__(self, env_config: dict):
        self.real = EnvFactory(env_config)

    def __call__(self) -> CurrentFrameOnly:
        return CurrentFrameOnly(self.real())


class SpacesFactory:
    """Builds ``env_class(observation_space, action_space, *args)`` in any process."""

    def __init__(self, env_class: type[NullEnv], *args):
        self.env_class, self.args = env_class, args

    def __call__(self) -> NullEnv:
        return self.env_class(*self.args)


class EpisodeCounter(BaseCallback):
    """The lengths [steps] of the episodes that start and end within training, and the sum
    of every step's reward: two runs on the same episodes give the same sum exactly."""

    def __init__(self) -> None:
        super().__init__()
        self.lengths: list[int] = []
        self.reward_sum = 0.0
        self._since: list[int | None] = []  # per env: steps since its last end (None: none)

    def _on_step(self) -> bool:
        dones = self.locals["dones"]
        self.reward_sum += float(np.sum(self.locals["rewards"]))
        if not self._since:
            self._since = [None] * len(dones)
        for i, done in enumerate(dones):
            if self._since[i] is not None:
                self._since[i] += 1
            if done:
                if self._since[i] is not None:
                    self.lengths.append(self._since[i])
                self._since[i] = 0
        return True

    def mean_length(self, fallback: int) -> float:
        """The mean episode length, or ``fallback`` if no episode was whole."""
        return statistics.mean(self.lengths) if self.lengths else float(fallback)


class PhaseTimer:
    """Wall time [s] spent in a model's rollout collection and in its updates."""

    def __init__(self, model) -> None:
        self.rollout = self.update = 0.0
        model.collect_rollouts = self._timed(model.collect_rollouts, "rollout")
        model.train = self._timed(model.train, "update")

    def _timed(self, call, phase: str):
        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return call(*args, **kwargs)
            finally:
                setattr(self, phase, getattr(self, phase) + time.perf_counter() - start)

        return timed


def measure(config, factory, steps: int, worker: bool = False) -> dict[str, float]:
    """Steps/s of ``steps`` training steps after one warm-up rollout and update, the
    time per step [µs] in rollouts and in updates, the mean steps per episode that
    ended and the sum of the rewards (``worker``: every env in a worker process, even a
    single one). The observation and reward normalisations run as in training when the
    config has them."""
    factories = [factory for _ in range(config.n_envs)]
    if worker:
        venv = SubprocVecEnv(factories, start_method=worker_context().get_start_method())
        venv.seed(config.seed)
    else:
        venv = vectorize(factories, config.seed)
    venv = reward_scaling(config, venv)
    model = make_model(config, venv, None)
    model.learn(config.ppo.n_steps * config.n_envs,  # warm-up: one rollout and update
                callback=_callbacks(observation_statistics(config)))
    timer, counter = PhaseTimer(model), EpisodeCounter()
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False,
                callback=_callbacks(counter, observation_statistics(config)))
    elapsed = time.perf_counter() - start
    venv.close()
    return {"steps_per_s": steps / elapsed, "rollout_us": timer.rollout / steps * 1e6,
            "update_us": timer.update / steps * 1e6,
            "steps_per_episode": counter.mean_length(steps), "reward_sum": counter.reward_sum}


def _callbacks(*callbacks: BaseCallback | None) -> CallbackList:
    """The trainer's callbacks that are on (``None``: off)."""
    return CallbackList([c for c in callbacks if c is not None])


def over_null_with_one_update(figures: dict[str, dict[str, float]]
                               ) -> tuple[float, dict[str, float]]:
    """Each env's ratio to the null env with the same update time [µs per step] for all:
    the median of every env's. The update is the same computation beside every env (the
    same network, batch and epochs), so its spread between them is the machine's noise;
    what is left to differ is the rollout."""
    update = statistics.median(f["update_us"] for f in figures.values())
    null = figures["null"]["rollout_us"] + update
    return update, {env: null / (f["rollout_us"] + update)
                    for env, f in figures.items() if env != "null"}


def study_episode_steps(study: Path) -> float | None:
    """The mean length [steps] of the training episodes of every experiment in the study
    folder ``study`` (all its trainings' steps over all their episodes), or None if it
    holds no training episodes."""
    files = sorted(study.glob("*/train_episodes.parquet"))
    lengths = [read_table(path.with_suffix(""))["length"] for path in files]
    episodes = sum(len(length) for length in lengths)
    return sum(float(length.sum()) for length in lengths) / episodes if episodes else None


def actor_forward_us(model, repeats: int = 2000) -> dict[str, float]:
    """Median time [µs] of the policy's actor mean at batch 1 in torch and through the
    numpy copy of its layers the rollout acts with (``FixedStdPolicy.numpy_actor``)."""
    import torch

    policy = model.policy
    obs = torch.zeros((1, *model.observation_space.shape))
    numpy_actor, x = policy.numpy_actor(), obs.numpy().copy()

    def torch_forward() -> torch.Tensor:
        with torch.no_grad():
            return policy.actor_mean(obs)

    times = {"torch": [], "numpy": []}
    for _ in range(repeats):
        for name, call in (("torch", torch_forward), ("numpy", lambda: numpy_actor(x))):
            start = time.perf_counter()
            call()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) * 1e6 for name, t in times.items()}


def env_spaces(factory: EnvFactory) -> tuple[gym.spaces.Box, gym.spaces.Box]:
    """The observation and action spaces of the env ``factory`` builds."""
    probe = factory()
    spaces = (probe.observation_space, probe.action_space)
    probe.close()
    return spaces


def history_own_cost(figures: dict[str, dict[str, float]]) -> dict[str, float | bool]:
    """What the past masks cost a training by themselves, on identical episodes: the env's
    extra time [µs per step] (the real env keeping them, its policy fed the current frame,
    against the one-frame row: the same policy on the same episodes, which
    ``same_episodes`` checks by their lengths and rewards), the learner's ratio fed whole
    and encoded to one frame on the null env (the same episodes by construction), and the
    two together: one frame's time per step over that time plus both extras."""
    real, null = figures["real"], figures["null"]
    env_us = 1e6 / figures["history_env"]["steps_per_s"] - 1e6 / real["steps_per_s"]
    own: dict[str, float | bool] = {
        "env_us": env_us,
        "same_episodes": all(figures["history_env"][key] == real[key]
                             for key in ("steps_per_episode", "reward_sum"))}
    one_frame_us = 1e6 / real["steps_per_s"]
    for name, row in (("whole", figures["history_null"]), ("encoded", figures["encoded_null"])):
        learner_us = 1e6 / row["steps_per_s"] - 1e6 / null["steps_per_s"]
        own[f"learner_{name}"] = row["steps_per_s"] / null["steps_per_s"]
        own[name] = one_frame_us / (one_frame_us + env_us + learner_us)
    return own


def update_flops_per_step(model, n_epochs: int) -> float:
    """Floating-point operations of the PPO update per collected env step: each step's
    sample goes through the actor's and the critic's layers ``n_epochs`` times, forward
    (2 per weight) and backward (about twice the forward), i.e. ``6 × weights ×
    n_epochs`` (biases, activations and the optimizer left out)."""
    import torch

    policy = model.policy
    nets = [*policy.mlp_extractor.policy_net, policy.action_net,
            *policy.mlp_extractor.value_net, policy.value_net]
    weights = sum(m.weight.numel() for m in nets if isinstance(m, torch.nn.Linear))
    return 6.0 * weights * n_epochs


def matmul_gflops(batch: int, width: int = 500, repeats: int = 200) -> float:
    """Median GFLOP/s of one-thread float32 matrix products in torch at the update's
    size (``batch`` × ``width`` by ``width`` × ``width``): this CPU's practical peak for
    the update's arithmetic, measured in the same run."""
    import torch

    a, b = torch.rand(batch, width), torch.rand(width, width)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        torch.mm(a, b)
        times.append(time.perf_counter() - start)
    return 2.0 * batch * width * width / statistics.median(times) / 1e9


#: The study whose learner the stabilised row trains (its learner keys only: the env
#: stays the benchmark config's, so that the row's episodes are the real row's kind).
STABILISED_STUDY = Path("configs/study-priced-calibration.yaml")
LEARNER_KEYS = ("policy", "exploration", "learner", "ppo", "evaluation")


def stabilised_overrides(study: Path = STABILISED_STUDY) -> dict:
    """The learner keys of ``study``'s overrides, with its action axis."""
    overrides = load_study(study)[0].overrides
    picked = {k: v for k, v in overrides.items() if k in LEARNER_KEYS}
    action = overrides.get("env", {}).get("action")
    return {**picked, **({"env": {"action": action}} if action else {})}


#: The past masks of the history rows: Roach's offsets (steps back).
HISTORY = (16, 11, 6, 1)
#: Features per past mask of the encoded history row (``learner.past_mask_features``).
PAST_FEATURES = 16


def stabilised_pairs(config_path: str, steps: int, pairs: int, json_path: str | None,
                     sets: dict[str, Any] | None = None) -> None:
    """The stabilised learner (with ``sets``, nested overrides such as a calibration
    point's values, on top) against the default, on the real env and on the null env:
    ``pairs`` pairs each, measured back to back; the medians of the pairs' ratios."""
    info = describe()
    print_header(info)
    configure_torch()
    config = load_experiment(config_path)
    stabilised = load_experiment(config_path, deep_merge(stabilised_overrides(), sets or {}))
    envs = {"real": (EnvFactory(config.env_config()), EnvFactory(stabilised.env_config())),
            "null": (SpacesFactory(NullEnv, *env_spaces(EnvFactory(config.env_config()))),
                     SpacesFactory(NullEnv, *env_spaces(EnvFactory(stabilised.env_config()))))}
    runs: dict[str, list[tuple[dict[str, float], dict[str, float]]]] = {e: [] for e in envs}
    for _ in range(pairs):
        for env, (default_env, stabilised_env) in envs.items():
            runs[env].append((measure(config, default_env, steps),
                              measure(stabilised, stabilised_env, steps)))
    figures: dict[str, Any] = {"pairs": pairs}
    rows = []
    for env, measured in runs.items():
        ratios = [b["steps_per_s"] / a["steps_per_s"] for a, b in measured]
        extra = [b["rollout_us"] + b["update_us"] - a["rollout_us"] - a["update_us"]
                 for a, b in measured]
        figures[f"stabilised_over_{env}"] = statistics.median(ratios)
        figures[f"stabilised_{env}_ratios"] = ratios
        figures[f"stabilised_{env}_extra_us"] = statistics.median(extra)
        for phase in ("rollout", "update"):  # where the extra time goes
            figures[f"stabilised_{env}_extra_{phase}_us"] = statistics.median(
                b[f"{phase}_us"] - a[f"{phase}_us"] for a, b in measured)
        rows.append((f"stabilised learner / default, {env} env, median of {pairs} pairs "
                     f"(min-max) (aim >= 0.95)",
                     f"{statistics.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f}); "
                     f"{statistics.median(extra):+.0f} us per step"))
    print(f"config {config_path}; {steps} steps a measurement; the stabilised learner "
          f"with {json.dumps(sets or {}, sort_keys=True)}")
    figures["sets"] = sets or {}
    figures["stabilised_config"] = {  # what the stabilised rows trained, resolved
        k: v for k, v in flatten(stabilised.model_dump(mode="json")).items()
        if k.split(".")[0] in LEARNER_KEYS or k.startswith("env.")}
    print_table(rows)
    write_json(json_path, info, figures)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="configs/exp3.yaml")
    parser.add_argument("--steps", type=int, default=16384)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--study", type=Path, default=Path("results/study"),
                        help="a finished study whose trainings' mean episode length sets "
                             "the whole-training ceiling row (skipped if it has none)")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    parser.add_argument("--stabilised-pairs", type=int, metavar="N",
                        help="only the stabilised learner's ratios, each the median of N "
                             "back-to-back pairs")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="with --stabilised-pairs: one more value of the stabilised "
                             "learner, e.g. ppo.gae_lambda=0.99 (a calibration point's)")
    args = parser.parse_args()
    if args.stabilised_pairs:
        stabilised_pairs(args.config, args.steps, args.stabilised_pairs, args.json,
                         parse_sets(args.set))
        return
    whole = study_episode_steps(args.study)
    info = describe()
    print_header(info)
    configure_torch()
    config = load_experiment(args.config)
    real = EnvFactory(config.env_config())
    spaces = env_spaces(real)
    null = SpacesFactory(NullEnv, *spaces)
    bare = SpacesFactory(BareSumoEnv, *spaces, config.env_config())
    history = load_experiment(args.config, {"env": {"history": list(HISTORY)}})
    real_history = EnvFactory(history.env_config())
    encoded = load_experiment(args.config, {"env": {"history": list(HISTORY)},
                                            "learner": {"past_mask_features": PAST_FEATURES}})
    history_null = SpacesFactory(NullEnv, *env_spaces(real_history))
    current_frame = CurrentFrameFactory(history.env_config())
    beta = load_experiment(args.config, {"policy": "beta", "env": {"action": "signed"}})
    stabilised = load_experiment(args.config, stabilised_overrides())
    real_stabilised = EnvFactory(stabilised.env_config())
    stabilised_null = SpacesFactory(NullEnv, *env_spaces(real_stabilised))
    stabilised_beta = load_experiment(args.config,
                                      {**stabilised_overrides(), "policy": "beta_learned"})
    real_beta = EnvFactory(beta.env_config())
    runs: dict[str, list[dict[str, float]]] = {"real": [], "null": [], "bare": [],
                                               "bare_episodes": [], "worker": [],
                                               "history": [], "encoded": [], "beta": [],
                                               "stabilised": [], "stabilised_null": [],
                                               "stabilised_beta": [],
                                               "history_env": [], "history_null": [],
                                               "encoded_null": []}
    if whole is not None:
        runs["bare_training"] = []
        bare_training = SpacesFactory(BareSumoEnv, *spaces, config.env_config(),
                                      round(whole))
    for _ in range(args.repeats):  # in turn, so that drift affects all alike
        runs["real"].append(measure(config, real, args.steps))
        runs["null"].append(measure(config, null, args.steps))
        runs["bare"].append(measure(config, bare, args.steps))
        episode = round(runs["real"][-1]["steps_per_episode"])
        bare_episodes = SpacesFactory(BareSumoEnv, *spaces, config.env_config(), episode)
        runs["bare_episodes"].append(measure(config, bare_episodes, args.steps))
        runs["worker"].append(measure(config, real, args.steps, worker=True))
        runs["history"].append(measure(history, real_history, args.steps))
        runs["encoded"].append(measure(encoded, real_history, args.steps))
        runs["beta"].append(measure(beta, real_beta, args.steps))
        runs["stabilised"].append(measure(stabilised, real_stabilised, args.steps))
        runs["stabilised_null"].append(measure(stabilised, stabilised_null, args.steps))
        runs["stabilised_beta"].append(measure(stabilised_beta, real_stabilised, args.steps))
        runs["history_env"].append(measure(config, current_frame, args.steps))
        runs["history_null"].append(measure(history, history_null, args.steps))
        runs["encoded_null"].append(measure(encoded, history_null, args.steps))
        if whole is not None:
            runs["bare_training"].append(measure(config, bare_training, args.steps))
    figures = {env: {key: statistics.median(r[key] for r in rs) for key in rs[0]}
               for env, rs in runs.items()}
    figures["real_over_null"] = figures["real"]["steps_per_s"] / figures["null"]["steps_per_s"]
    figures["bare_over_null"] = figures["bare"]["steps_per_s"] / figures["null"]["steps_per_s"]
    figures["bare_episodes_over_null"] = (figures["bare_episodes"]["steps_per_s"]
                                          / figures["null"]["steps_per_s"])
    figures["worker_over_real"] = (figures["worker"]["steps_per_s"]
                                   / figures["real"]["steps_per_s"])
    figures["history_over_real"] = (figures["history"]["steps_per_s"]
                                    / figures["real"]["steps_per_s"])
    figures["encoded_over_real"] = (figures["encoded"]["steps_per_s"]
                                    / figures["real"]["steps_per_s"])
    figures["beta_over_real"] = figures["beta"]["steps_per_s"] / figures["real"]["steps_per_s"]
    figures["stabilised_over_real"] = (figures["stabilised"]["steps_per_s"]
                                       / figures["real"]["steps_per_s"])
    figures["stabilised_null_over_null"] = (figures["stabilised_null"]["steps_per_s"]
                                            / figures["null"]["steps_per_s"])
    figures["stabilised_beta_over_real"] = (figures["stabilised_beta"]["steps_per_s"]
                                            / figures["real"]["steps_per_s"])
    figures["history_own_cost"] = history_own_cost(figures)
    if whole is not None:
        figures["study_steps_per_episode"] = whole
        figures["bare_training_over_null"] = (figures["bare_training"]["steps_per_s"]
                                              / figures["null"]["steps_per_s"])
    same_update = [env for env in runs if env not in ("history", "encoded", "beta",
                                                      "stabilised", "stabilised_null",
                                                      "stabilised_beta", "history_null",
                                                      "encoded_null")]
    figures["one_update_us"], figures["over_null_one_update"] = over_null_with_one_update(
        {env: figures[env] for env in same_update})
    ceiling = figures["bare_episodes"]["steps_per_s"]  # in-process, these episodes
    figures["over_ceiling"] = {env: figures[env]["steps_per_s"] / ceiling
                               for env in ("real", "worker", "history", "encoded", "beta")}
    venv = vectorize([null], config.seed)
    model = make_model(config, venv, None)
    figures["actor_forward_us"] = actor_forward_us(model)
    flops = update_flops_per_step(model, config.ppo.n_epochs)
    figures["update_gflops"] = flops / figures["one_update_us"] / 1e3
    figures["matmul_gflops"] = matmul_gflops(config.ppo.batch_size)
    venv.close()
    print(f"config {args.config}: {config.n_envs} envs, rollout {config.ppo.n_steps}, "
          f"batch {config.ppo.batch_size}, {config.ppo.n_epochs} epochs; "
          f"medians of {args.repeats} x {args.steps} steps")
    episode = figures["real"]["steps_per_episode"]
    names = {"real": "PPO on the real env", "null": "PPO on the null env",
             "bare": "PPO on the bare libsumo loop",
             "bare_episodes": f"the bare loop, episodes as the real env's ({episode:.0f} steps)",
             "worker": "real env in a worker process",
             "history": f"the real env with past masks {list(HISTORY)} (env.history)",
             "encoded": f"the same, each past mask encoded to {PAST_FEATURES} features "
                        "(learner.past_mask_features)",
             "beta": "the real env, signed axis, Beta policy",
             "stabilised": f"the real env, the stabilised learner of {STABILISED_STUDY}",
             "stabilised_null": "the null env, the same learner (its own cost, on identical "
                                "episodes)",
             "stabilised_beta": "the real env, the same learner with the learned Beta "
                                "(policy: beta_learned)",
             "history_env": "the real env keeping the past masks, the policy fed the current "
                            "frame only (the one-frame row's episodes)",
             "history_null": "the null env with the past masks' observation, fed whole",
             "encoded_null": "the same, encoded"}
    if whole is not None:
        names["bare_training"] = (f"the bare loop, episodes as a whole training's "
                                  f"({whole:.0f} steps, {args.study})")
    rows = [(name, f"{figures[env]['steps_per_s']:,.0f} steps/s (rollout "
             f"{figures[env]['rollout_us']:.0f} us + update "
             f"{figures[env]['update_us']:.0f} us per step)") for env, name in names.items()]
    rows.append(("ratio real / null", f"{figures['real_over_null']:.2f}"))
    rows.append(("ratio bare libsumo loop / null (the ceiling of any env on SUMO)",
                 f"{figures['bare_over_null']:.2f}"))
    rows.append(("ratio bare loop with the real env's episodes / null (the same, these "
                 "episodes)", f"{figures['bare_episodes_over_null']:.2f}"))
    if whole is not None:
        rows.append(("ratio bare loop with a whole training's episodes / null (the same, "
                     "over a training)", f"{figures['bare_training_over_null']:.2f}"))
    rows.append(("ratio worker / real", f"{figures['worker_over_real']:.2f}"))
    rows.append(("ratio history / real", f"{figures['history_over_real']:.2f}"))
    rows.append(("ratio history with encoded past masks / real (aim >= 0.9)",
                 f"{figures['encoded_over_real']:.2f}"))
    rows.append(("ratio Beta policy / real", f"{figures['beta_over_real']:.2f}"))
    rows.append(("ratio stabilised learner / real (aim >= 0.95)",
                 f"{figures['stabilised_over_real']:.2f}"))
    rows.append(("ratio stabilised learner on the null env / null (the learner's own cost, "
                 "aim >= 0.95)", f"{figures['stabilised_null_over_null']:.2f}"))
    rows.append(("ratio stabilised learner with the learned Beta / real",
                 f"{figures['stabilised_beta_over_real']:.2f}"))
    own = figures["history_own_cost"]
    rows.append(("the history's own cost on identical episodes: env [us per step]; learner's "
                 "ratio whole / encoded to one frame (null env); both together, whole / "
                 "encoded (aim >= 0.9)",
                 f"env {own['env_us']:+.0f} us (episodes {own['same_episodes']}); learner "
                 f"{own['learner_whole']:.2f} / {own['learner_encoded']:.2f}; together "
                 f"{own['whole']:.2f} / {own['encoded']:.2f}"))
    one = figures["over_null_one_update"]
    rows.append((f"ratios / null, one update time for all ({figures['one_update_us']:.0f} us, "
                 "the median)", ", ".join(f"{env} {ratio:.2f}" for env, ratio in one.items())))
    rows.append(("ratios / the ceiling (the bare loop with these episodes, in-process)",
                 ", ".join(f"{env} {ratio:.2f}" for env, ratio in
                           figures["over_ceiling"].items())))
    rows.append(("update arithmetic (6 x weights x epochs per step) against a torch matrix "
                 f"product of batch {config.ppo.batch_size} x 500 x 500, one thread",
                 f"{figures['update_gflops']:.2f} GFLOP/s against "
                 f"{figures['matmul_gflops']:.2f} GFLOP/s "
                 f"({figures['update_gflops'] / figures['matmul_gflops']:.0%})"))
    forward = figures["actor_forward_us"]
    rows.append(("actor forward at batch 1", f"torch {forward['torch']:.1f} us, same layers "
                 f"in numpy {forward['numpy']:.1f} us"))
    print_table(rows)
    write_json(args.json, info, figures)


if __name__ == "__main__":
    main()
