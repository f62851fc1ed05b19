"""The simulator behind one small interface: only this module talks to SUMO.

``SumoKernel`` starts SUMO in-process through ``libsumo`` (the default) or as a separate
process over TraCI, steps it, reads every vehicle's state through subscriptions, and
applies speed commands. Both backends expose the same TraCI-style calls, so the code path
is one.
"""

from __future__ import annotations

import contextlib
import itertools
import operator
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from sumo_scenario.config import SumoConfig
from sumo_scenario.errors import SimulationError, UserError
from sumo_scenario.paths import sumo_binary
from sumo_scenario.scenario_files import Scenario

#: libsumo/TraCI variable ids (``libsumo.constants``), fixed by the TraCI protocol.
VAR_POSITION, VAR_ANGLE, VAR_SPEED, VAR_LANE_ID, VAR_LANEPOSITION = 0x42, 0x43, 0x40, 0x51, 0x56
SUBSCRIBED = (VAR_POSITION, VAR_ANGLE, VAR_SPEED, VAR_LANE_ID, VAR_LANEPOSITION)
#: One vehicle's subscribed values, in the order a table row takes them.
_ROW_VALUES = operator.itemgetter(VAR_POSITION, VAR_ANGLE, VAR_SPEED, VAR_LANEPOSITION,
                                  VAR_LANE_ID)
CMD_GET_VEHICLE_VARIABLE = 0xA4
SPEED_MODE_NO_CHECKS = 32
LANE_CHANGE_MODE_NONE = 0


#: Columns of :attr:`VehicleStates.table`.
X, Y, ANGLE, SPEED, LANE_POS, ON_LANE = range(6)


@dataclass(slots=True)
class VehicleStates:
    """All vehicles in the simulation after a step (SUMO's coordinates).

    ``table`` holds one row per vehicle, in the order of ``ids``: the front bumper's
    x and y [m], the navigational angle [deg] (0 = north, clockwise), the speed [m/s],
    the front bumper's position along its lane [m], and 1.0 if the vehicle is on the lane
    :meth:`SumoKernel.states` was asked about (else 0.0).
    """

    ids: list[str]
    table: np.ndarray  # (V, 6) float, columns X … ON_LANE
    rows: Any  # SUMO's per-vehicle results, for the lane ids
    length: np.ndarray  # [m]
    width: np.ndarray  # [m]

    def index(self, vid: str) -> int:
        return self.ids.index(vid)

    @property
    def position(self) -> np.ndarray:
        """Complex x + iy [m] of the front bumpers."""
        return self.table[:, X] + 1j * self.table[:, Y]

    @property
    def angle(self) -> np.ndarray:
        return self.table[:, ANGLE]

    @property
    def speed(self) -> np.ndarray:
        return self.table[:, SPEED]

    @property
    def lane_pos(self) -> np.ndarray:
        return self.table[:, LANE_POS]

    @property
    def on_lane(self) -> np.ndarray:
        """Whether each vehicle is on the lane the states were read for."""
        return self.table[:, ON_LANE] != 0

    @property
    def lane(self) -> list[str]:
        return [r[VAR_LANE_ID] for r in self.rows]


class SumoKernel:
    """One running SUMO simulation."""

    _libsumo_owner: ClassVar[SumoKernel | None] = None
    _labels: ClassVar[itertools.count] = itertools.count()

    def __init__(self, config: SumoConfig, scenario: Scenario):
        self.config = config
        self.scenario = scenario
        self.gui = config.gui
        self._sumo: Any = None
        self._errors: tuple[type[BaseException], ...] = ()
        self._sizes: dict[str, tuple[float, float]] = {}
        self._sized_ids: list[str] = []
        self._sized: tuple[np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0))
        self._watched: str | None = None
        self._now = self._delta = 0  # [ms] simulation time and step length

    # -- life cycle -------------------------------------------------------------------

    def command(self, seed: int) -> list[str]:
        """The SUMO command line for an episode with ``seed``."""
        c = self.config
        cmd = [sumo_binary("sumo-gui" if self.gui else "sumo")]
        if c.net_file is None or c.route_files is None:
            cmd += ["-c", str(c.sumocfg)]
        cmd += [
            "-n", str(self.scenario.net_file),
            "-r", ",".join(str(p) for p in self.scenario.route_files),
            "--step-length", repr(c.step_length),
            "--seed", str(seed),
            "--collision.action", "warn",
            "--collision.mingap-factor", repr(c.collision_mingap_factor),
            "--time-to-teleport", "-1",
            "--no-step-log", "true",
            "--no-warnings", "true",
            "--duration-log.disable", "true",
            *c.extra_options,
        ]
        if self.gui:
            cmd += ["--start", "true", "--quit-on-end", "true"]
        return cmd

    def start(self, seed: int) -> None:
        """Start SUMO, or reload the running one, for a new episode with ``seed``."""
        cmd = self.command(seed)
        if self._sumo is None:
            self._claim_libsumo()
        try:
            if self._sumo is not None:
                try:
                    self._sumo.load(cmd[1:])
                except self._errors:  # a dead or failed SUMO: start a fresh one
                    self.close()
                    self._claim_libsumo()
            if self._sumo is None:
                self._open(cmd)
        except Exception as exc:  # libsumo and TraCI raise several kinds here
            self.close()
            raise UserError(f"SUMO could not start: {_sumo_message(exc)}",
                            self.scenario.route_files[0]) from None
        self._sizes.clear()
        self._sized_ids = []
        self._watched = None
        simulation = self._sumo.simulation
        self._now = round(simulation.getTime() * 1000)  # [ms]
        self._delta = round(simulation.getDeltaT() * 1000)  # [ms]

    @property
    def uses_libsumo(self) -> bool:
        return self.config.backend == "libsumo" and not self.gui

    def _claim_libsumo(self) -> None:
        owner = SumoKernel._libsumo_owner
        if self.uses_libsumo and owner is not None and owner is not self:
            raise RuntimeError(
                "a libsumo simulation is already live in this process; libsumo holds one "
                "simulation per process and a second start would silently reset the first: "
                "close the other env first, or run envs in subprocesses (SubprocVecEnv)"
            )

    def _open(self, cmd: list[str]) -> None:
        if self.uses_libsumo:
            import libsumo

            self._errors = (libsumo.TraCIException, libsumo.FatalTraCIError)
            libsumo.start(cmd)
            SumoKernel._libsumo_owner = self
            self._sumo = libsumo
        else:
            import traci

            self._errors = (traci.TraCIException, traci.FatalTraCIError, OSError)
            label = f"pudrive-{next(SumoKernel._labels)}"
            traci.start(cmd, label=label)
            self._sumo = traci.getConnection(label)

    def close(self) -> None:
        """Stop SUMO; safe to call twice."""
        if self._sumo is None:
            return
        with contextlib.suppress(Exception):
            self._sumo.close()
        if SumoKernel._libsumo_owner is self:
            SumoKernel._libsumo_owner = None
        self._sumo = None

    # -- stepping and reading ---------------------------------------------------------

    def step(self) -> None:
        """Advance the simulation by one step."""
        self.guarded(self._sumo.simulationStep)
        self._now += self._delta

    def guarded(self, call, *args):
        """``call(*args)``, with SUMO's errors (a failed or dead SUMO) raised as
        :class:`SimulationError`."""
        try:
            return call(*args)
        except self._errors as exc:
            raise SimulationError(f"SUMO failed during the episode: {_sumo_message(exc)}"
                                  ) from exc

    @property
    def pid(self) -> int | None:
        """The SUMO process id with the TraCI backend (None in-process)."""
        process = getattr(self._sumo, "_process", None)
        return None if process is None else process.pid

    def watch(self, vid: str, radius: float) -> None:
        """From the next step on, :meth:`states` reads the vehicles within ``radius`` [m]
        of ``vid`` (``vid`` included), through one context subscription."""
        self._sumo.vehicle.subscribeContext(vid, CMD_GET_VEHICLE_VARIABLE, radius, SUBSCRIBED)
        self._watched = vid

    def states(self, lane: str | None = None) -> VehicleStates:
        """The watched vehicles' state after the last step (all vehicles before
        ``watch``); ``lane`` is the lane whose vehicles ``on_lane`` marks."""
        return self.guarded(self._read_states, lane)

    def advance(self, speeds: list[tuple[str, float]], lane: str | None
                ) -> tuple[VehicleStates, list[tuple[str, str]]]:
        """Command each (vehicle, speed [m/s]) of ``speeds``, advance one step, and read
        the states (:meth:`states` of ``lane``) and the step's collisions."""
        return self.guarded(self._advance, speeds, lane)

    def _advance(self, speeds: list[tuple[str, float]], lane: str | None
                 ) -> tuple[VehicleStates, list[tuple[str, str]]]:
        set_speed = self._sumo.vehicle.setSpeed
        for vid, speed in speeds:
            set_speed(vid, speed)
        self._sumo.simulationStep()
        self._now += self._delta
        collisions = self._sumo.simulation.getCollisions()
        return (self._read_states(lane),
                [(c.collider, c.victim) for c in collisions] if collisions else [])

    def _read_states(self, lane: str | None) -> VehicleStates:
        if self._watched is None:
            v = self._sumo.vehicle
            results = {vid: {VAR_POSITION: v.getPosition(vid), VAR_ANGLE: v.getAngle(vid),
                             VAR_SPEED: v.getSpeed(vid), VAR_LANE_ID: v.getLaneID(vid),
                             VAR_LANEPOSITION: v.getLanePosition(vid)}
                       for vid in v.getIDList()}
        else:
            results = self._sumo.vehicle.getContextSubscriptionResults(self._watched)
        ids = list(results)
        rows = results.values()
        flat: list[float] = []
        for (x, y), angle, speed, lane_pos, lane_id in map(_ROW_VALUES, rows):
            flat += (x, y, angle, speed, lane_pos, lane_id == lane)
        table = np.array(flat, dtype=float).reshape(-1, 6)
        length, width = self._size_arrays(ids)
        return VehicleStates(ids, table, rows, length, width)

    def _size_arrays(self, ids: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """Lengths and widths [m] of ``ids``, kept while the same vehicles are watched."""
        if ids != self._sized_ids:
            sizes = np.array([self._sizes.get(vid) or self._size(vid) for vid in ids],
                             dtype=float).reshape(-1, 2)
            length, width = sizes[:, 0].copy(), sizes[:, 1].copy()
            length.flags.writeable = width.flags.writeable = False  # shared by steps
            self._sized_ids, self._sized = list(ids), (length, width)
        return self._sized

    def _size(self, vid: str) -> tuple[float, float]:
        size = self._sizes[vid] = (self._sumo.vehicle.getLength(vid),
                                   self._sumo.vehicle.getWidth(vid))
        return size

    def time(self) -> float:
        """Simulation time [s], as SUMO reports it (its integer milliseconds / 1000),
        counted here rather than asked for every step."""
        return self._now / 1000.0

    # -- commands ---------------------------------------------------------------------

    def take_control(self, vid: str) -> None:
        """Let the env set ``vid``'s speed with no SUMO safety checks and no lane changes."""
        self._sumo.vehicle.setSpeedMode(vid, SPEED_MODE_NO_CHECKS)
        self._sumo.vehicle.setLaneChangeMode(vid, LANE_CHANGE_MODE_NONE)

    def set_speed(self, vid: str, speed: float) -> None:
        """Command ``vid`` to drive at ``speed`` [m/s] in the next step."""
        self.guarded(self._sumo.vehicle.setSpeed, vid, speed)

    def release(self, vid: str) -> None:
        """Hand ``vid`` back to SUMO's car-following model."""
        self._sumo.vehicle.setSpeed(vid, -1)

    def move(self, vid: str, lane: str, lane_pos: float) -> None:
        """Place ``vid``'s front bumper at ``lane_pos`` [m] on ``lane``."""
        self._sumo.vehicle.moveTo(vid, lane, lane_pos)

    def remove(self, vid: str) -> None:
        """Take ``vid`` out of the simulation (it is gone from the next step)."""
        self._sumo.vehicle.remove(vid)

    def lane_shape(self, lane: str) -> list[tuple[float, float]]:
        return list(self._sumo.lane.getShape(lane))

    def lane_length(self, lane: str) -> float:
        """The length of ``lane`` [m]."""
        return float(self._sumo.lane.getLength(lane))


def _sumo_message(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[-1]
