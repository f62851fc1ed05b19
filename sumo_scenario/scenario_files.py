"""Read and check the user's SUMO files: the ``.sumocfg``, the net and the routes.

Roles are declared in the route XML: ``<param key="role" value="ego|follower|leader"/>``,
or by the conventional ids ``ego``, ``b``, ``f1``, ``f2``. A scripted leader carries its
braking profile as ``brake.*`` parameters (see :class:`BrakingProfile`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, fields, replace
from pathlib import Path

from sumo_scenario.config import EnvConfig, SumoConfig
from sumo_scenario.errors import UserError

ROLES = ("ego", "follower", "leader")
ID_ROLES = {"ego": "ego", "b": "follower", "f1": "leader", "f2": "leader"}


@dataclass(frozen=True)
class BrakingProfile:
    """A leader's periodic braking, read from its ``brake.*`` parameters."""

    cruise_speed: float = 4.0  # [m/s]
    period: float = 10.0  # [s] between brake onsets
    period_jitter: float = 2.0  # [s], each onset shifted by U(−j, j)
    decel: float = 3.0  # [m/s²]
    min_speed: float = 0.5  # [m/s]
    hold: float = 1.5  # [s] at min_speed
    accel: float = 1.5  # [m/s²] back to cruise


@dataclass(frozen=True)
class VehicleSpec:
    """A ``<vehicle>`` of the route file that has a role."""

    id: str
    role: str
    braking: BrakingProfile | None


@dataclass(frozen=True)
class Scenario:
    """The resolved SUMO files and the role vehicles they declare."""

    net_file: Path
    route_files: tuple[Path, ...]
    vehicles: tuple[VehicleSpec, ...]

    @property
    def ego(self) -> VehicleSpec:
        return next(v for v in self.vehicles if v.role == "ego")

    @property
    def leaders(self) -> tuple[VehicleSpec, ...]:
        return tuple(v for v in self.vehicles if v.role == "leader")


def load_scenario(config: SumoConfig) -> Scenario:
    """Resolve the files of ``config`` and read the role vehicles from its routes."""
    net, routes = resolve_files(config)
    for path in (net, *routes):
        if not path.is_file():
            raise UserError("file not found", path)
    vehicles = [spec for path in routes for spec in parse_routes(path)]
    egos = [v.id for v in vehicles if v.role == "ego"]
    if len(egos) != 1:
        found = f"found {len(egos)}: {', '.join(egos)}" if egos else "found none"
        raise UserError(
            f"exactly one vehicle must have role 'ego' (id 'ego' or "
            f"<param key=\"role\" value=\"ego\"/>), {found}",
            routes[0] if len(routes) == 1 else ", ".join(map(str, routes)),
        )
    return Scenario(net, routes, tuple(vehicles))


def resolve_files(config: SumoConfig) -> tuple[Path, tuple[Path, ...]]:
    """The net and route files: the ``.sumocfg``'s, unless the config overrides them."""
    net, routes = config.net_file, config.route_files
    if net is None or routes is None:
        cfg_net, cfg_routes = _read_sumocfg(config.sumocfg)
        net = net or cfg_net
        routes = routes or cfg_routes
    if net is None:
        raise UserError("no <net-file> given", config.sumocfg, "input.net-file")
    if not routes:
        raise UserError("no <route-files> given", config.sumocfg, "input.route-files")
    return Path(net), tuple(Path(r) for r in routes)


def _read_sumocfg(path: Path) -> tuple[Path | None, tuple[Path, ...]]:
    root = parse_xml(path)
    base = path.resolve().parent

    def value(tag: str) -> list[Path]:
        node = root.find(f"input/{tag}")
        if node is None or not node.get("value"):
            return []
        return [base / part.strip() for part in node.get("value", "").split(",") if part.strip()]

    nets = value("net-file")
    return (nets[0] if nets else None), tuple(value("route-files"))


def parse_xml(path: Path) -> ET.Element:
    if not path.is_file():
        raise UserError("file not found", path)
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise UserError(f"malformed XML: {exc}", path) from None


def parse_routes(path: Path) -> list[VehicleSpec]:
    """The vehicles of a route file that have a role, in file order."""
    root = parse_xml(path)
    if root.tag != "routes":
        raise UserError(f"expected a <routes> file, found <{root.tag}>", path)
    specs = []
    for node in root.iter("vehicle"):
        vid = node.get("id")
        if not vid:
            raise UserError("a <vehicle> has no id", path)
        params = {p.get("key", ""): p.get("value", "") for p in node.iter("param")}
        role = params.get("role", ID_ROLES.get(vid))
        if role is None:
            continue
        if role not in ROLES:
            raise UserError(f"unknown role {role!r}; use one of {', '.join(ROLES)}",
                            path, f"vehicle {vid}: role")
        specs.append(VehicleSpec(vid, role,
                                 _braking(params, path, vid) if role == "leader" else None))
    return specs


def _braking(params: dict[str, str], path: Path, vid: str) -> BrakingProfile | None:
    keys = {f"brake.{f.name}": f.name for f in fields(BrakingProfile)}
    known = {*keys, "brake.scripted"}
    unknown = [k for k in params if k.startswith("brake.") and k not in known]
    if unknown:
        raise UserError(f"unknown parameter; known: {', '.join(keys)}, brake.scripted",
                        path, f"vehicle {vid}: {unknown[0]}")
    scripted = params.get("brake.scripted", "true").lower() != "false"
    if not scripted or not any(k in params for k in keys):
        return None
    values = {}
    for key, name in keys.items():
        if key in params:
            number = float_or_none(params[key])
            if number is None or number < 0:
                raise UserError(f"must be a finite, non-negative number, got {params[key]!r}",
                                path, f"vehicle {vid}: {key}")
            values[name] = number
    profile = BrakingProfile(**values)
    if profile.period <= 0 or profile.decel <= 0 or profile.accel <= 0:
        raise UserError("brake.period, brake.decel and brake.accel must be positive",
                        path, f"vehicle {vid}")
    return profile


def float_or_none(text: str | None) -> float | None:
    """``text`` as a finite number (None: absent, not a number, nan or infinite)."""
    try:
        number = float(text) if text is not None else None
    except ValueError:
        return None
    return number if number is None or math.isfinite(number) else None


@dataclass(frozen=True)
class LeaderEnvelope:
    """What the scripted leaders can do at worst: the hardest braking [m/s²] and the
    lowest speed they brake to [m/s] over every leader and every traffic draw."""

    max_decel: float
    min_speed: float


def leader_profiles(config: EnvConfig, scenario: Scenario | None = None,
                    ) -> dict[str, BrakingProfile]:
    """Each scripted leader's braking profile: the route file's ``brake.*`` values with
    ``config.leaders``' overrides applied (one home for that rule; a traffic draw then
    redraws ``DRAWN_BY_TRAFFIC`` per episode)."""
    scenario = scenario or load_scenario(config.sumo)
    given = config.leaders.given()
    return {v.id: replace(v.braking, **given) for v in scenario.leaders
            if v.braking is not None}



def leader_envelope(config: EnvConfig) -> LeaderEnvelope:
    """The leaders' worst case in ``config``'s env (profiles, overrides and draws)."""
    profiles = list(leader_profiles(config).values()) or [BrakingProfile()]
    decel = max(p.decel for p in profiles)
    if config.traffic is not None:
        decel = max(decel, config.traffic.decel[1])
    return LeaderEnvelope(decel, min(p.min_speed for p in profiles))
