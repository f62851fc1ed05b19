"""An episode's set-up at t = 0: the vehicles the route file inserts, their start gaps
jittered, or the traffic ahead and behind drawn (``env.traffic``), and the checks that
refuse files whose episodes would differ from what they say.

The env calls :meth:`EpisodeSetup.place` at every reset (the set-up hook HighwayEnv
calls ``_create_vehicles``): a new drawn-traffic scenario is a change here, not in the
env.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sumo_scenario.config import DRAWN_BY_TRAFFIC, EnvConfig
from sumo_scenario.errors import UserError
from sumo_scenario.kernel import SumoKernel, VehicleStates
from sumo_scenario.scenario_files import BrakingProfile, Scenario


class EpisodeSetup:
    """Places one episode's vehicles in ``kernel``'s simulation.

    :param profiles: the scripted leaders' braking profiles from the route file (a
        traffic draw redraws ``DRAWN_BY_TRAFFIC`` of the leaders it keeps)
    """

    def __init__(self, config: EnvConfig, scenario: Scenario, kernel: SumoKernel,
                 profiles: dict[str, BrakingProfile]):
        self.config = config
        self.scenario = scenario
        self.kernel = kernel
        self.profiles = profiles
        self.ego = scenario.ego.id

    def place(self, rng: np.random.Generator, traffic_rng: np.random.Generator
                        ) -> tuple[VehicleStates, dict | None]:
        """Insert the t = 0 vehicles, shift each start gap by the jitter (or draw the
        traffic ahead), hold them still; returns the states and the episode's leader
        profiles (None: the file's)."""
        k = self.kernel
        k.step()  # SUMO inserts the vehicles that depart at 0
        states = k.states()
        self._check_inserted(states)
        ego = states.index(self.ego)
        for vid, shift in self._gap_shifts(states, ego, rng).items():
            i = states.index(vid)
            k.move(vid, states.lane[i], states.lane_pos[i] + shift)
        profiles, removed = None, set()
        if self.config.traffic is not None:
            profiles, removed = self._draw_traffic(states, ego, traffic_rng)
        role_ids = [v.id for v in self.scenario.vehicles
                    if v.id in states.ids and v.id not in removed]
        for vid in role_ids:
            k.set_speed(vid, float(states.speed[states.index(vid)]))
        if self.config.ego_driver == "agent":
            k.take_control(self.ego)
        k.step()  # apply the moves
        self._check_still_there(k.states(), role_ids)
        for vid in role_ids:
            if vid != self.ego and vid not in self.profiles:
                k.release(vid)
        if self.config.ego_driver == "sumo":
            k.release(self.ego)
        k.watch(self.ego, self.config.sumo.observe_range)
        k.step()  # the first step the context subscription reports
        return k.states(states.lane[ego]), profiles  # the ego keeps its lane

    def _check_inserted(self, states: VehicleStates) -> None:
        """Refuse route files whose episodes would differ from what they say: a role
        vehicle SUMO did not insert at time 0, or a leader or follower off the ego's lane
        (an ego routed elsewhere drives alone)."""
        where = self.scenario.route_files[0]
        for spec in self.scenario.vehicles:
            if spec.id not in states.ids:
                raise UserError(f"the {spec.role} '{spec.id}' was not inserted at time 0 "
                                "(check its depart, departPos against its route's length, "
                                "and route)", where)
        lane = states.lane[states.index(self.ego)]
        for spec in self.scenario.vehicles:
            found = states.lane[states.index(spec.id)]
            if spec.role != "ego" and found != lane:
                raise UserError(f"the {spec.role} '{spec.id}' starts on lane {found}, not on "
                                f"the ego's lane {lane}", where)

    def _check_still_there(self, states: VehicleStates, role_ids: list[str]) -> None:
        """Refuse a role vehicle that left the simulation at its first step (inserted past
        the end of its route)."""
        roles = {v.id: v.role for v in self.scenario.vehicles}
        for vid in role_ids:
            if vid not in states.ids:
                raise UserError(f"the {roles[vid]} '{vid}' left the simulation at its first "
                                "step (check its departPos against its route's length)",
                                self.scenario.route_files[0])

    def _draw_traffic(self, states: VehicleStates, ego: int, rng: np.random.Generator
                      ) -> tuple[dict, set[str]]:
        """``traffic``'s draws: keep the nearest n scripted leaders ahead in the ego lane
        at drawn gaps and the nearest m followers behind, take the others out; returns
        the kept leaders' profiles and the removed ids."""
        t = self.config.traffic
        lane, here = states.lane[ego], states.lane_pos[ego]
        scripted = [vid for vid in self.profiles if vid in states.ids
                    and states.lane[states.index(vid)] == lane
                    and states.lane_pos[states.index(vid)] > here]
        scripted.sort(key=lambda vid: states.lane_pos[states.index(vid)])
        behind = [v.id for v in self.scenario.vehicles if v.role == "follower"
                  and v.id in states.ids and states.lane[states.index(v.id)] == lane
                  and states.lane_pos[states.index(v.id)] <= here]
        behind.sort(key=lambda vid: -states.lane_pos[states.index(vid)])
        self._check_draws(states, scripted, len(behind), lane, here)
        count = int(rng.integers(t.leaders[0], min(t.leaders[1], len(scripted)) + 1))
        front, profiles = here, {}
        for n, vid in enumerate(scripted[:count]):
            i = states.index(vid)
            gap = rng.uniform(*(t.first_gap if n == 0 else t.spacing))
            front += gap + float(states.length[i])
            self.kernel.move(vid, lane, front)
            profiles[vid] = dataclasses.replace(self.profiles[vid], **{
                name: float(rng.uniform(*getattr(t, name))) for name in DRAWN_BY_TRAFFIC})
        removed = set(scripted[count:])
        kept = int(rng.integers(t.followers[0], min(t.followers[1], len(behind)) + 1))
        removed |= set(behind[kept:])
        for vid in sorted(removed):
            self.kernel.remove(vid)
        return profiles, removed

    def _check_draws(self, states: VehicleStates, scripted: list[str], followers: int,
                     lane: str, here: float) -> None:
        """Refuse traffic draws the route file cannot give (more leaders ahead or
        followers behind than it holds) or that would place a leader, at the largest
        gaps, past the end of the ego's lane or beyond the observed range (where it drops
        out of the episode): the same for every episode, so the first reset, and
        ``scenario check``, refuse them."""
        t, where = self.config.traffic, self.scenario.route_files[0]
        for key, low, found, what in (("leaders", t.leaders[0], len(scripted),
                                       "scripted leaders ahead of the ego"),
                                      ("followers", t.followers[0], followers,
                                       "followers behind the ego")):
            if low > found:
                raise UserError(f"draws at least {low}, but the route file has {found} "
                                f"{what}", where, f"env.traffic.{key}")
        drawn = scripted[:t.leaders[1]]
        if drawn:
            farthest = (here + t.first_gap[1] + (len(drawn) - 1) * t.spacing[1]
                        + sum(float(states.length[states.index(v)]) for v in drawn))
            reach = here + self.config.sumo.observe_range
            road = self.kernel.lane_length(lane)
            if farthest > min(road, reach):
                beyond = (f"past the end of the ego's lane ({road:.0f} m)" if road < reach
                          else f"beyond what the env observes ({reach:.0f} m, "
                               "sumo.observe_range ahead of the ego)")
                raise UserError(f"at the largest gaps the farthest leader would start at "
                                f"{farthest:.0f} m, {beyond}; lower first_gap, spacing or "
                                "leaders", where, "env.traffic")

    def _gap_shifts(self, states: VehicleStates, ego: int,
                    rng: np.random.Generator) -> dict[str, float]:
        """Lane-position shifts [m] that change every start gap by U(−j, j)."""
        jitter = self.config.start_gap_jitter
        roles = {v.id for v in self.scenario.vehicles if v.role != "ego"}
        lane, here = states.lane[ego], states.lane_pos[ego]
        ids = [v for i, v in enumerate(states.ids) if v in roles and states.lane[i] == lane]
        ahead = sorted((v for v in ids if states.lane_pos[states.index(v)] > here),
                       key=lambda v: states.lane_pos[states.index(v)])
        behind = sorted((v for v in ids if states.lane_pos[states.index(v)] <= here),
                        key=lambda v: -states.lane_pos[states.index(v)])
        shifts: dict[str, float] = {}
        for chain, sign in ((ahead, 1.0), (behind, -1.0)):
            total = 0.0
            for vid in chain:
                total += sign * rng.uniform(-jitter, jitter)
                shifts[vid] = total
        return shifts
