"""Typed, validated configuration of the environment.

Configuration is data: YAML or a dict is validated once, here, into frozen models; the
rest of the code trusts them. Every number of specification §1–6 is a default below.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, TypeVar

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    ValidationError,
    model_validator,
)

from sumo_scenario import cases as case_table
from sumo_scenario.errors import UserError
from sumo_scenario.paths import DEFAULT_SUMOCFG
from sumo_scenario.spaces import ACTIONS

#: The fixed cases (``sumo_scenario.cases``): a–e the paper's, then the failures.
Case = Literal[case_table.FIXED]  # type: ignore[valid-type]
#: What the env perceives: a fixed case, the MPC, or the blind control.
Perception = Literal[case_table.PERCEPTIONS]  # type: ignore[valid-type]
EXTRA_CASES = case_table.FAILURES
#: A failure case beyond removed vehicles (``sumo_scenario.failures``).
FailureCase = Literal[case_table.FAILURES]  # type: ignore[valid-type]
BLIND = case_table.BLIND

#: The paper's scenarios 1–4, here *conditions* ("scenario" names the SUMO traffic):
#: (perception, uncertainty information given to the agent).
CONDITIONS: dict[int, tuple[Perception, bool]] = {
    1: ("e", False),
    2: ("mpc", False),
    3: ("mpc", True),
    4: ("e", True),
}


def renamed(data: Any, former: str, now: str) -> Any:
    """``data`` (a config mapping) with the key an earlier version called ``former``
    under its name now, so that saved run folders and older configs still read."""
    if isinstance(data, dict) and former in data and now not in data:
        return {(now if k == former else k): v for k, v in data.items()}
    return data


class StrictModel(BaseModel):
    """A frozen model that rejects unknown keys and infinite or NaN numbers (``inf``
    passes every ``gt=0`` bound and means nothing as a setting)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class SumoConfig(StrictModel):
    """How SUMO is started."""

    #: The SUMO configuration: net and route files (the shipped scenario by default).
    sumocfg: Path = DEFAULT_SUMOCFG
    #: Override the net of the ``.sumocfg`` (resolved against the working directory).
    net_file: Path | None = None
    #: Override the route files of the ``.sumocfg``.
    route_files: tuple[Path, ...] | None = None
    step_length: float = Field(0.05, gt=0, le=1.0)  # [s]
    backend: Literal["libsumo", "traci"] = "libsumo"
    #: Run ``sumo-gui`` (over TraCI) to watch the simulation; needs a display.
    gui: StrictBool = False
    collision_mingap_factor: float = Field(0.0, ge=0)
    #: Vehicles within this distance of the ego are read each step [m]; farther ones are
    #: neither drawn (the mask reaches about 41 m) nor counted as the front vehicle.
    observe_range: float = Field(200.0, gt=0)
    #: Further SUMO command-line options, e.g. ``["--lateral-resolution", "0.8"]``.
    extra_options: tuple[str, ...] = ()


class BevConfig(StrictModel):
    """The bird's-eye semantic mask around the ego."""

    rows: int = Field(25, ge=1)
    cols: int = Field(4, ge=1)
    cell_size: float = Field(2.0, gt=0)  # [m]
    #: Far edge of row 0, ahead of the ego's centre [m].
    ahead: float = 40.0
    #: Left edge of column 0, left of the ego lane's centre line [m].
    left: float = 5.0
    #: Samples per cell side; 1 takes the class at the cell centre, k > 1 the majority
    #: of k×k samples.
    supersample: int = Field(1, ge=1, le=8)
    road_line_width: float = Field(0.15, ge=0)  # [m]
    #: Resolution of the pre-rasterised static map [m].
    static_resolution: float = Field(0.1, gt=0, le=1.0)


class DynamicsConfig(StrictModel):
    """The ego's longitudinal model and action inertia (specification §1–2)."""

    a_max: float = Field(3.5, gt=0)  # [m/s²]
    b_max: float = Field(8.0, gt=0)  # [m/s²]
    v_max: float = Field(13.9, gt=0)  # [m/s]
    #: Weight of the new action in the inertia model; the previous one gets 1 − this.
    inertia: float = Field(0.9, gt=0, le=1)


class RewardConfig(StrictModel):
    """Reward constants (specification §6)."""

    beta: float = 3.0
    beta_tilde: float = 2.0
    alpha: float = Field(50.0, ge=0)
    alpha_tilde: float = Field(100.0, ge=0)


class LimitsConfig(StrictModel):
    """Episode limits, in steps and metres."""

    t_max: int = Field(7500, ge=1, le=1_000_000)  # [steps]
    t_bound: int = Field(500, ge=1)  # [steps]
    min_progress: float = Field(3.0, ge=0)  # [m] to travel by t_bound
    route_length: float = Field(150.0, gt=0)  # [m]

    @model_validator(mode="after")
    def _bound_below_max(self) -> LimitsConfig:
        if self.t_bound > self.t_max:
            raise ValueError(f"t_bound ({self.t_bound}) must not exceed t_max ({self.t_max})")
        return self


class MpcConfig(StrictModel):
    """The mixed perturbation case: cases and interval lengths drawn uniformly."""

    cases: tuple[Case, ...] = Field(case_table.MPC_CASES, min_length=1)
    intervals: tuple[int, ...] = Field((50, 100, 150, 200, 400), min_length=1)  # [steps]

    @model_validator(mode="after")
    def _positive_intervals(self) -> MpcConfig:
        if min(self.intervals) < 1:
            raise ValueError("intervals must be positive numbers of steps")
        return self


class FailureConfig(StrictModel):
    """Perceptual failures beyond removed vehicles (cases g, p, x)."""

    #: Which of them get an entry in the uncertainty component, in this order, after
    #: a–d. A case used by the perception or the MPC must be listed.
    extra_cases: tuple[FailureCase, ...] = ()
    #: g: a phantom car in the ego lane, this far ahead of the ego's centre [m],
    #: drawn per interval from U(min, max), moving with the ego.
    ghost_distance: tuple[float, float] = (8.0, 30.0)
    #: p: each ego-lane vehicle drawn displaced along the lane by U(−s, s) [m], per interval.
    position_error: float = Field(4.0, ge=0)
    #: x: each mask cell becomes road with this probability, every step.
    dropout_rate: float = Field(0.15, ge=0, le=1)

    @model_validator(mode="after")
    def _ordered(self) -> FailureConfig:
        low, high = self.ghost_distance
        if not 0 <= low <= high:
            raise ValueError("ghost_distance must be (min, max) with 0 <= min <= max")
        return self


class EstimatorConfig(StrictModel):
    """Where the uncertainty component comes from: the truth, or an imperfect estimator.

    The estimator reports a case from the true case ``delay`` steps ago: a perturbed
    case is missed (reported as e) with ``miss_rate``, a correct frame is flagged as a
    random perturbed case with ``false_alarm_rate``. The component is the one-hot of the
    report, or with ``confidence`` a probability vector over the perturbed cases:
    ``calibrated`` gives the true posterior under the MPC's uniform prior and these rates;
    a number q puts q on the reported case (and (1 − q)/K on each of the K perturbed
    cases when e is reported): a miscalibrated estimator when q is not its accuracy.
    """

    miss_rate: float = Field(0.0, ge=0, le=1)
    false_alarm_rate: float = Field(0.0, ge=0, le=1)
    #: What an informed agent is told: ``truth`` (through the estimator above);
    #: ``zeros``, "perception correct" at every step (the MPC counterpart of condition 4);
    #: ``random``, a case drawn uniformly from ``mpc.cases`` per MPC interval, the same
    #: schedule of switches as the truth but independent of it (controls for whether the
    #: agent uses its information at all).
    told: Literal["truth", "zeros", "random"] = "truth"
    delay: int = Field(0, ge=0)  # [steps]
    confidence: Literal["one_hot", "calibrated"] | float = "one_hot"

    @model_validator(mode="after")
    def _probability(self) -> EstimatorConfig:
        if isinstance(self.confidence, float) and not 0 <= self.confidence <= 1:
            raise ValueError("confidence must be 'one_hot', 'calibrated' or in [0, 1]")
        return self


class LeaderOverrides(StrictModel):
    """Values that replace the route file's ``brake.*`` parameters of every scripted
    leader (None keeps the file's); for sweeps over the braking profile. Units as
    ``scenario_files.BrakingProfile``: [m/s], [s], [m/s²]."""

    cruise_speed: float | None = Field(None, gt=0)
    period: float | None = Field(None, gt=0)
    period_jitter: float | None = Field(None, ge=0)
    decel: float | None = Field(None, gt=0)
    min_speed: float | None = Field(None, ge=0)
    hold: float | None = Field(None, ge=0)
    accel: float | None = Field(None, gt=0)

    def given(self) -> dict[str, float]:
        """The overridden fields only."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


#: The braking values a traffic draw (``env.traffic``) sets per episode and leader, in
#: the order they are drawn.
DRAWN_BY_TRAFFIC = ("cruise_speed", "period", "decel")


class TrafficDraws(StrictModel):
    """Traffic ahead drawn per episode from the env's seeded RNG (the uncertain-traffic
    scenario): how many of the route file's scripted leaders take part (the nearest
    ones; the others are taken out), their start gaps, cruise speeds and braking. Each
    value is drawn uniformly from its (min, max) range, per episode or per leader; the
    file's other ``brake.*`` values stay. An empty or half-empty mask is then ambiguous:
    the lane may be free, or its cars hidden."""

    #: Leaders ahead in the ego lane (0: an empty lane), at most the file's scripted ones.
    leaders: tuple[int, int] = (0, 3)
    #: Followers behind the ego that take part (the nearest; at most the file's).
    followers: tuple[int, int] = (0, 1)
    #: f1's start gap to the ego, bumper to bumper [m] (the mask reaches 40 m ahead).
    first_gap: tuple[float, float] = (3.0, 80.0)
    #: The start gap between consecutive leaders [m].
    spacing: tuple[float, float] = (5.0, 40.0)
    #: [m/s], per leader: up to near the ego's free speed, so that following a fast
    #: leader and driving on a free lane look alike.
    cruise_speed: tuple[float, float] = (1.5, 12.0)
    period: tuple[float, float] = (6.0, 14.0)  # [s] between brake onsets, per leader
    decel: tuple[float, float] = (1.5, 4.0)  # [m/s²], per leader

    @model_validator(mode="after")
    def _ranges(self) -> TrafficDraws:
        for name in ("leaders", "followers", "first_gap", "spacing", *DRAWN_BY_TRAFFIC):
            low, high = getattr(self, name)
            if not 0 <= low <= high:
                raise ValueError(f"{name} must be (min, max) with 0 <= min <= max")
        for name in DRAWN_BY_TRAFFIC:
            if getattr(self, name)[0] <= 0:
                raise ValueError(f"{name} must be positive")
        return self


class ObservationConfig(StrictModel):
    """Scales of the non-visual observation (the paper's convention)."""

    speed_scale: float = Field(22.0, gt=0)  # [km/h]
    heading_scale: float = Field(20.0, gt=0)  # [deg]
    lateral_scale: float = Field(3.0, gt=0)  # [m]


class EnvConfig(StrictModel):
    """Everything that defines an episode of ``UncertainPerception-v0``.

    Give either ``condition`` (1–4, the paper's scenarios 1–4) or ``perception`` and
    ``uncertainty_info`` explicitly.
    """

    #: The paper's scenario 1–4, a condition here (sets ``perception`` and
    #: ``uncertainty_info``); an earlier version's ``scenario`` key is read as this.
    condition: Literal[1, 2, 3, 4] | None = None
    #: The case in force: a–e, g, p, x, ``blind`` (the control), or ``mpc`` (switching).
    perception: Perception = "e"
    #: Append the uncertainty component (the case's one-hot, or the estimator's vector).
    uncertainty_info: StrictBool = False
    #: ``agent``: the action drives the ego; ``sumo``: SUMO's car-following model drives
    #: it and the action is ignored (a reference driver that shows the scene is drivable).
    ego_driver: Literal["agent", "sumo"] = "agent"
    #: The action type (``sumo_scenario.spaces.ACTIONS``): ``signed``, one value in
    #: [−1, 1], throttle ≥ 0, brake < 0 (the paper's text); ``pedals``, two values in
    #: [−1, 1], throttle and brake, each mapped to [0, 1], the larger applied (the
    #: paper's code). Both then pass the same inertia model.
    action: Literal[tuple(ACTIONS)] = "signed"  # type: ignore[valid-type]
    #: Past masks appended to the observation, as steps back from the current one
    #: (Roach's ``[16, 11, 6, 1]``; empty: the current mask only, the paper's). They come
    #: after the uncertainty information, oldest first; a step before the episode's
    #: first shows the first step's mask.
    history: tuple[int, ...] = ()
    #: Append, last of all, the episode's progress (``travelled / limits.route_length``)
    #: and time (``t / limits.t_max``), both in [0, 1], for a learner's critic only: the
    #: return still to come depends on both (the distance left, the time bonus's weight
    #: and the time limit) and the rest of the observation shows neither. A policy's
    #: actor never reads them (asymmetric actor-critic, Pinto et al. 2018; time in a
    #: time-limited task's values, Pardo et al. 2018); the scripted drivers ignore them.
    critic_state: StrictBool = False
    #: Each start gap (bumper to bumper) is shifted by U(−j, j) per episode [m].
    start_gap_jitter: float = Field(2.0, ge=0)
    sumo: SumoConfig = SumoConfig()
    leaders: LeaderOverrides = LeaderOverrides()
    bev: BevConfig = BevConfig()
    dynamics: DynamicsConfig = DynamicsConfig()
    reward: RewardConfig = RewardConfig()
    limits: LimitsConfig = LimitsConfig()
    mpc: MpcConfig = MpcConfig()
    observation: ObservationConfig = ObservationConfig()
    failures: FailureConfig = FailureConfig()
    uncertainty: EstimatorConfig = EstimatorConfig()
    #: Draw the traffic ahead per episode (None: the route file's, with the jitter).
    traffic: TrafficDraws | None = None

    @model_validator(mode="after")
    def _extra_cases_listed(self) -> EnvConfig:
        used = {self.perception, *(self.mpc.cases if self.perception == "mpc" else ())}
        missing = sorted((used & set(EXTRA_CASES)) - set(self.failures.extra_cases))
        if missing and self.uncertainty_info:
            raise ValueError(f"case(s) {', '.join(missing)} need an uncertainty entry: "
                             "list them in failures.extra_cases")
        return self

    @model_validator(mode="after")
    def _history_steps(self) -> EnvConfig:
        steps = self.history
        if any(k < 1 for k in steps) or len(set(steps)) != len(steps):
            raise ValueError(f"history must list distinct steps back, each >= 1, got "
                             f"{list(steps)}")
        if steps and max(steps) >= self.limits.t_max:
            raise ValueError(f"history reaches {max(steps)} steps back, beyond an episode "
                             f"(limits.t_max = {self.limits.t_max})")
        return self

    @property
    def informed_cases(self) -> tuple[str, ...]:
        """The cases with an entry in the uncertainty component, in order."""
        return (*case_table.ONE_HOT_ORDER, *self.failures.extra_cases)

    @model_validator(mode="before")
    @classmethod
    def _expand_condition(cls, data: Any) -> Any:
        data = renamed(data, "scenario", "condition")
        if not isinstance(data, dict) or data.get("condition") is None:
            return data
        perception, info = CONDITIONS.get(data["condition"], (None, None))
        if perception is None:
            return data  # the Literal check reports it
        for key, value in (("perception", perception), ("uncertainty_info", info)):
            if key in data and data[key] != value:
                raise ValueError(
                    f"condition {data['condition']} means {key}={value!r}, got {data[key]!r}"
                )
        return {**data, "perception": perception, "uncertainty_info": info}


M = TypeVar("M", bound=BaseModel)


def validate(model: type[M], data: Any, source: str | Path = "<config>", prefix: str = "") -> M:
    """Validate ``data`` into ``model``; a failure is one :class:`UserError` line."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        message, key = _first_error(exc, prefix)
        raise UserError(message, source, key) from None


def _first_error(exc: ValidationError, prefix: str) -> tuple[str, str | None]:
    err = exc.errors()[0]
    key = ".".join(str(part) for part in err["loc"])
    key = f"{prefix}.{key}" if prefix and key else (prefix or key or None)
    message = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        message = "unknown key"
    elif err["type"] not in ("value_error", "missing") and "input" in err:
        got = repr(err["input"])
        message += f" (got {got if len(got) <= 80 else got[:77] + '...'})"
    return message, key


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping, with one-line errors for a missing or malformed file."""
    path = Path(path)
    if not path.is_file():
        raise UserError("file not found", path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise UserError(f"{where}malformed YAML: {problem}", path) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise UserError(f"expected a mapping of keys, got {type(data).__name__}", path)
    return data


def load_env_config(path: str | Path) -> EnvConfig:
    """Load an :class:`EnvConfig` from a YAML file."""
    return validate(EnvConfig, read_yaml(path), path)
