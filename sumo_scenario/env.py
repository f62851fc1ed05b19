"""``UncertainPerception-v0``: drive the ego's speed through a perturbed bird's-eye mask.

Each step: the action passes the inertia model and sets the ego's speed; the scenario
controller commands the scripted leaders; SUMO advances one step; the env reads every
vehicle, hides those the current perturbation case removes, rasterises the mask, and
computes the reward and the outcome (specification §1–6).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from sumo_scenario.bev import BevRasterizer, StaticMap
from sumo_scenario.cases import hide_flags
from sumo_scenario.config import BLIND, EXTRA_CASES, BevConfig, EnvConfig, validate
from sumo_scenario.controller import ScenarioController
from sumo_scenario.dynamics import (
    apply_inertia,
    next_speed,
    pedals_for_acceleration,
    split_action,
)
from sumo_scenario.errors import UserError
from sumo_scenario.estimator import UncertaintyEstimator
from sumo_scenario.failures import Drawables, PerceptionFailures
from sumo_scenario.kernel import SumoKernel, VehicleStates
from sumo_scenario.perturbation import MpcSchedule
from sumo_scenario.raster import vehicle_pose, vehicle_rectangles
from sumo_scenario.reward import COLLISION, SUCCESS, TIMEOUT, outcome, reward_terms
from sumo_scenario.scenario_files import leader_profiles, load_scenario
from sumo_scenario.setup import EpisodeSetup
from sumo_scenario.spaces import ACTIONS, ObservationLayout


@functools.lru_cache(maxsize=4)
def _static_map(net_file: Path, mtime: float, bev: BevConfig) -> StaticMap:
    """The net's static raster, built once per net file version and mask geometry."""
    reach = float(np.hypot(max(abs(bev.ahead), abs(bev.ahead - bev.cell_size * bev.rows)),
                           max(abs(bev.left), abs(bev.left - bev.cell_size * bev.cols))))
    return StaticMap(net_file, bev.static_resolution, bev.road_line_width, pad=reach + 5.0)


@dataclass
class EpisodeState:
    """What the env tracks within one episode."""

    seed: int
    schedule: MpcSchedule
    rng: np.random.Generator  # the leaders' jitter
    start_time: float  # [s] simulation time at episode step 0
    ego_lane: str
    target: complex  # loc_f [m], front-bumper position that ends the route
    location: complex  # loc_t [m], the ego's front bumper
    t: int = 0
    ego: int = 0  # the ego's index in ``states``
    case: str = "e"  # in force at step t
    applied: float = 0.0  # a_{t−1}
    pedals: tuple[float, float] = (0.0, 0.0)  # (throttle, brake) of ``applied``
    speed: float = 0.0  # [m/s]
    travelled: float = 0.0  # [m]
    states: VehicleStates | None = None
    # per step, recomputed from lane positions
    gap: float = float("nan")  # [m] bumper to bumper to f1
    centre_distance: float = float("nan")  # [m] centre to centre to f1
    hidden: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    perceived: np.ndarray | None = None  # the mask the agent saw at step t
    reported: str = "e"  # the case the uncertainty component reported at step t
    #: ``uncertainty.told: random``: the case told during each MPC interval
    told: tuple[str, ...] = ()


class UncertainPerceptionEnv(gym.Env):
    """The paper's driving task on a SUMO road.

    :param config: an :class:`EnvConfig`, or a dict validated into one
    :param render_mode: ``"rgb_array"``: :meth:`render` draws the road view, the masks
        and the strip chart (see :mod:`sumo_scenario.render`)
    :param overrides: keys merged into a dict ``config`` (e.g. ``condition=3``)
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, config: EnvConfig | dict | None = None, render_mode: str | None = None,
                 **overrides: Any):
        if isinstance(config, EnvConfig) and not overrides:
            self.config = config
        else:
            base = config.model_dump() if isinstance(config, EnvConfig) else dict(config or {})
            self.config = validate(EnvConfig, {**base, **overrides}, "env config")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise UserError(f"unknown render_mode {render_mode!r}; use 'rgb_array'")
        self.render_mode = render_mode
        cfg = self.config
        self.scenario = load_scenario(cfg.sumo)
        net = self.scenario.net_file.resolve()
        self.bev = BevRasterizer(cfg.bev, _static_map(net, net.stat().st_mtime, cfg.bev))
        if cfg.sumo.observe_range < self.bev.reach + 5.0:
            raise UserError(f"must be at least the mask's reach plus a car ("
                            f"{self.bev.reach + 5.0:.1f} m), got {cfg.sumo.observe_range}",
                            "env config", "sumo.observe_range")
        self.kernel = SumoKernel(cfg.sumo, self.scenario)
        self.controller = ScenarioController(leader_profiles(cfg, self.scenario))
        self.setup = EpisodeSetup(cfg, self.scenario, self.kernel, self.controller.profiles)
        self.ego_id = self.scenario.ego.id
        self._action = ACTIONS[cfg.action]
        self.action_space = self._action.space()
        self.layout = ObservationLayout.of(cfg)
        self.observation_space = self.layout.space(cfg)
        self._cells = self.layout.cells
        self._information = self.layout.information
        self.estimator = UncertaintyEstimator(cfg.uncertainty, cfg.informed_cases,
                                              cfg.mpc.cases)
        self.failures = PerceptionFailures(cfg.failures)
        self._obs = np.zeros(self.observation_space.shape, dtype=np.float32)
        #: Steps back of the past masks, oldest first, and the ring of the last masks.
        self._history_steps = np.array(sorted(cfg.history, reverse=True), dtype=np.int64)
        self._past = np.zeros((max(cfg.history, default=0), self._cells), np.float32)
        self._past_slice = self.layout.past
        #: Where the critic's progress value sits (None without ``critic_state``).
        self._critic_at = self.layout.critic_values.start if self.layout.critic else None
        self._episode: EpisodeState | None = None
        self._roles = {v.id: v.role for v in self.scenario.vehicles}
        self._renderer = None
        #: per step (rgb_array only): time [s], gap [m], speed [m/s], throttle, brake, case
        self._history: list[tuple[float, float, float, float, float, str]] = []

    # -- spaces -----------------------------------------------------------------------

    # -- Gymnasium API ----------------------------------------------------------------

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Start an episode; ``options={"mpc_schedule": records}`` replays a schedule."""
        super().reset(seed=seed)
        episode_seed = seed if seed is not None else int(self.np_random.integers(2**31 - 1))
        place_rng, leader_rng, mpc_rng, estimator_rng, failure_rng, told_rng, traffic_rng = (
            np.random.default_rng(s) for s in np.random.SeedSequence(episode_seed).spawn(7))
        self.estimator.reset(estimator_rng)
        self.failures.reset(failure_rng)
        self.kernel.start(episode_seed % 2**31)
        states, profiles = self.setup.place(place_rng, traffic_rng)
        ego = states.index(self.ego_id)
        lane = states.lane[ego]
        location = complex(states.position[ego])
        self._episode = EpisodeState(
            seed=episode_seed,
            schedule=self._schedule(options, mpc_rng),
            rng=leader_rng,
            start_time=self.kernel.time(),
            ego_lane=lane,
            target=self._target(lane, states.lane_pos[ego]),
            location=location,
            ego=ego,
        )
        if self.config.uncertainty.told == "random":
            cases = self.config.mpc.cases
            self._episode.told = tuple(cases[i] for i in told_rng.integers(
                len(cases), size=len(self._episode.schedule.intervals)))
        self.controller.reset(leader_rng, dict(zip(states.ids, states.speed, strict=True)),
                              profiles)
        obs = self._observe(self._episode, states)
        info = self._info(self._episode, states, None, {})
        info["mpc_schedule"] = self._episode.schedule.records()
        self._history = []
        self._remember(info)
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        ep = self._require_episode()
        cfg = self.config
        dt = cfg.sumo.step_length
        speeds = []
        if cfg.ego_driver == "agent":
            ep.applied = apply_inertia(self._action.to_signed(action), ep.applied,
                                       cfg.dynamics.inertia)
            ep.pedals = split_action(ep.applied)
            speeds.append((self.ego_id, next_speed(ep.speed, *ep.pedals, dt, cfg.dynamics)))
        present = ep.states.ids
        for vid, speed in self.controller.commands(self.kernel.time() - ep.start_time,
                                                   dt, ep.rng).items():
            if vid in present:
                speeds.append((vid, speed))
        states, collisions = self.kernel.advance(speeds, ep.ego_lane)
        ep.t += 1
        if self.ego_id not in states.ids:
            raise UserError(f"the ego '{self.ego_id}' left the simulation before the route "
                            "ended; make its route longer than limits.route_length",
                            self.scenario.route_files[0])
        ep.ego = states.ids.index(self.ego_id)
        partners = [b if a == self.ego_id else a for a, b in collisions
                    if self.ego_id in (a, b)]
        collided = bool(partners)
        v_mom = self._move_ego(ep, states)
        if cfg.ego_driver == "sumo":
            ep.applied = self._sumo_driver_action(ep)
            ep.pedals = split_action(ep.applied)
        result = outcome(ep.t, ep.travelled, collided, cfg.limits)
        terms = reward_terms(ep.t, v_mom, result, cfg.reward, cfg.limits)
        obs = self._observe(ep, states)
        info = self._info(ep, states, result, terms)
        if result is not None:
            info["mpc_schedule"] = ep.schedule.records()
            info["collision_with"] = partners[0] if partners else None
        self._remember(info)
        return (obs, float(sum(terms.values())), result in (SUCCESS, COLLISION, "stuck"),
                result == TIMEOUT, info)

    def render(self) -> np.ndarray | None:
        """The frame of :mod:`sumo_scenario.render` (``FRAME_SIZE``, RGB): the road view,
        the true and perceived masks, and the strip chart of the episode so far."""
        if self.render_mode != "rgb_array" or self._episode is None:
            return None
        return self.frame()

    def frame(self, title: str = "") -> np.ndarray:
        """The current step's frame with ``title`` on top (what :meth:`render` returns;
        the strip chart needs ``render_mode="rgb_array"``, which keeps the history)."""
        from sumo_scenario.render import FrameRenderer

        if self._renderer is None:
            self._renderer = FrameRenderer(self.scenario.net_file)
        return self._renderer.draw(self.snapshot(title))

    def masks(self) -> tuple[np.ndarray, np.ndarray]:
        """The true and the perceived mask of the current step."""
        states = self._require_episode().states
        drawn = self._drawables(states, np.ones(len(states.ids), bool))
        true_mask = self.bev.render(*drawn.args())
        return true_mask, self._episode.perceived

    def snapshot(self, title: str = ""):
        """What a frame of the current step shows (a :class:`render.Snapshot`)."""
        from sumo_scenario.render import Snapshot

        ep = self._require_episode()
        st = ep.states
        ego = st.index(self.ego_id)
        centres, h, _, _ = vehicle_rectangles(st.position, st.angle, st.length, st.width,
                                              np.ones(len(st.ids), bool))
        true_mask, perceived = self.masks()
        rows = list(zip(*self._history, strict=True)) if self._history else [[]] * 6
        b = self.config.bev
        return Snapshot(
            ego_centre=complex(centres[ego]), ego_heading=complex(h[ego]), centres=centres,
            headings=h, lengths=st.length, widths=st.width, ids=list(st.ids),
            roles=[self._roles.get(v, "background") for v in st.ids],
            hidden=ep.hidden.copy() if len(ep.hidden) == len(st.ids) else
            np.zeros(len(st.ids), bool),
            true_mask=true_mask, perceived=perceived, case=ep.case,
            reported=ep.reported if self.config.uncertainty_info else None,
            time=np.array(rows[0], dtype=float), gap=np.array(rows[1], dtype=float),
            speed=np.array(rows[2], dtype=float), throttle=np.array(rows[3], dtype=float),
            brake=np.array(rows[4], dtype=float), cases=list(rows[5]),
            mask_ahead=b.ahead, mask_length=b.rows * b.cell_size, mask_left=b.left,
            mask_width=b.cols * b.cell_size, title=title)

    def _remember(self, info: dict[str, Any]) -> None:
        if self.render_mode == "rgb_array":
            self._history.append((info["time"], info["gap"], info["speed"], info["throttle"],
                                  info["brake"], info["case"]))

    def close(self) -> None:
        self.kernel.close()
        self._episode = None

    def __del__(self) -> None:
        kernel = getattr(self, "kernel", None)
        if kernel is not None:
            kernel.close()

    def _schedule(self, options: dict[str, Any] | None, rng: np.random.Generator) -> MpcSchedule:
        cfg = self.config
        if options and options.get("mpc_schedule") is not None:
            try:
                return MpcSchedule.from_records(options["mpc_schedule"])
            except (ValueError, TypeError) as exc:
                raise UserError(f"bad replayed schedule: {exc}", key="mpc_schedule") from None
        if cfg.perception == "mpc":
            return MpcSchedule.draw(cfg.mpc, rng, cfg.limits.t_max)
        return MpcSchedule.fixed(cfg.perception, cfg.limits.t_max)

    def _target(self, lane: str, lane_pos: float) -> complex:
        """loc_f: the point ``route_length`` [m] ahead of the ego's start on its lane."""
        import sumolib

        shape = self.kernel.lane_shape(lane)
        end = lane_pos + self.config.limits.route_length
        if end > sumolib.geomhelper.polyLength(shape):
            raise UserError(f"lane {lane} ends before the {self.config.limits.route_length} m "
                            "route does; lengthen the road or shorten limits.route_length",
                            self.scenario.net_file)
        return complex(*sumolib.geomhelper.positionAtShapeOffset(shape, end))

    # -- per step -----------------------------------------------------------------------

    def _require_episode(self) -> EpisodeState:
        if self._episode is None:
            raise RuntimeError("call reset() before step()")
        return self._episode

    def _move_ego(self, ep: EpisodeState, states: VehicleStates) -> float:
        """Update the ego's location, speed and odometer; returns v_mom [m/step]."""
        ego = ep.ego
        x, y, _, speed, _, _ = states.table[ego].tolist()
        now = complex(x, y)
        v_mom = abs(ep.target - ep.location) - abs(ep.target - now)
        ep.travelled += abs(now - ep.location)
        ep.location = now
        ep.speed = speed
        return v_mom

    def _sumo_driver_action(self, ep: EpisodeState) -> float:
        """The applied action equivalent to what SUMO's driver did in the last step."""
        previous = ep.states.speed[ep.states.index(self.ego_id)] if ep.states else 0.0
        acc = (ep.speed - previous) / self.config.sumo.step_length
        throttle, brake = pedals_for_acceleration(acc, ep.speed, self.config.dynamics)
        return throttle - brake

    def _observe(self, ep: EpisodeState, states: VehicleStates) -> np.ndarray:
        """Hide what the current case removes, rasterise, and assemble ``o_t``."""
        cfg = self.config
        ep.case = case = ep.schedule.case_at(ep.t)
        ep.states = states
        ep.hidden = np.empty(len(states.ids), dtype=bool)
        ep.perceived, ep.gap, ep.centre_distance = self.bev.render_perceived(
            hide_flags(case), states.table, states.length, states.width, ep.ego,
            ep.hidden, self._obs)
        obs, cells = self._obs, self._cells
        if case in EXTRA_CASES:
            ep.perceived = self._failed_mask(states, case)
            obs[:cells] = ep.perceived.reshape(-1)
        layout = self.layout
        throttle, brake = ep.pedals
        kmh = ep.speed * 3.6
        obs[cells + layout.THROTTLE] = throttle
        obs[cells + layout.BRAKE] = brake
        obs[cells + layout.SPEED_KMH] = kmh
        obs[cells + layout.SPEED_SCALED] = kmh / cfg.observation.speed_scale
        if cfg.uncertainty_info:
            # condition 4 and the blind control tell the agent its perception is correct
            told = cfg.uncertainty.told
            told_correct = cfg.condition == 4 or case == BLIND or told == "zeros"
            if told_correct:
                ep.reported = "e"
            elif told == "random":
                ep.reported = ep.told[ep.schedule.interval_at(ep.t)]
            else:
                ep.reported = self.estimator.report(case)
            obs[self._information] = self.estimator.vector(ep.reported)
        if self._history_steps.size:
            self._add_history(ep.t, obs)
        if (critic := self._critic_at) is not None:
            obs[critic + layout.PROGRESS] = min(ep.travelled / cfg.limits.route_length, 1.0)
            obs[critic + layout.TIME] = ep.t / cfg.limits.t_max
        return obs.copy()

    def _add_history(self, t: int, obs: np.ndarray) -> None:
        """Write the past masks into the tail of ``obs`` and remember step ``t``'s mask.
        The ring holds the masks of steps t − 1 … t − H at index (step mod H); a reset
        fills it with the first mask, which therefore stands for every earlier step."""
        past = self._past
        mask = obs[:self._cells]
        if t == 0:
            past[:] = mask
        obs[self._past_slice] = past[(t - self._history_steps) % len(past)].reshape(-1)
        past[t % len(past)] = mask

    def _drawables(self, states: VehicleStates, keep: np.ndarray) -> Drawables:
        """What the rasteriser draws of the vehicles in ``keep``."""
        ego = states.index(self.ego_id)
        centre, head = vehicle_pose(states.position[ego], states.angle[ego], states.length[ego])
        return Drawables(centre, head, *vehicle_rectangles(states.position, states.angle,
                                                           states.length, states.width, keep))

    def _failed_mask(self, states: VehicleStates, case: str) -> np.ndarray:
        """The mask the agent sees in a failure case (g, p, x): its failure applied."""
        drawn = self._drawables(states, np.ones(len(states.ids), dtype=bool))
        return self.failures.mask(case, drawn, states.ids, states.on_lane,
                                  states.index(self.ego_id),
                                  lambda d: self.bev.render(*d.args()))

    def _info(self, ep: EpisodeState, states: VehicleStates, result: str | None,
              terms: dict[str, float]) -> dict[str, Any]:
        gap = ep.gap
        throttle, brake = ep.pedals
        ego_half = states.length[ep.ego] / 2
        return {
            "outcome": result,
            "reward_terms": terms,
            "case": ep.case,
            "reported_case": ep.reported,
            "step": ep.t,
            "time": ep.t * self.config.sumo.step_length,
            "throttle": throttle,
            "brake": brake,
            "travelled": ep.travelled,
            "gap": gap,
            "centre_distance": ep.centre_distance,
            # the true front vehicle's rear lies within the mask's reach ahead
            "front_in_reach": bool(gap + ego_half < self.config.bev.ahead),
            "speed": ep.speed,
            "episode_seed": ep.seed,
        }
