"""Read and check the user's SUMO files: the ``.sumocfg``, the net and the routes.

Roles are declared in the route XML: ``<param key="role" value="ego|follower|leader"/>``,
or by the conventional ids ``ego``, ``b``, ``f1``, ``f2``. A scripted leader carries its
braking profile as ``brake.*`` parameters (see :class:`BrakingProfile`).
"""

from __future__ import annotations

import itertools
import subprocess
import xml.etree.ElementTree as ET
from dataclasses import dataclass, fields
from pathlib import Path

from sumo_scenario.config import SumoConfig
from sumo_scenario.errors import UserError
from sumo_scenario.paths import sumo_binary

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
    root = _parse_xml(path)
    base = path.resolve().parent

    def value(tag: str) -> list[Path]:
        node = root.find(f"input/{tag}")
        if node is None or not node.get("value"):
            return []
        return [base / part.strip() for part in node.get("value", "").split(",") if part.strip()]

    nets = value("net-file")
    return (nets[0] if nets else None), tuple(value("route-files"))


def _parse_xml(path: Path) -> ET.Element:
    if not path.is_file():
        raise UserError("file not found", path)
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise UserError(f"malformed XML: {exc}", path) from None


def parse_routes(path: Path) -> list[VehicleSpec]:
    """The vehicles of a route file that have a role, in file order."""
    root = _parse_xml(path)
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
            number = _float_or_none(params[key])
            if number is None or number < 0:
                raise UserError(f"must be a non-negative number, got {params[key]!r}",
                                path, f"vehicle {vid}: {key}")
            values[name] = number
    profile = BrakingProfile(**values)
    if profile.period <= 0 or profile.decel <= 0 or profile.accel <= 0:
        raise UserError("brake.period, brake.decel and brake.accel must be positive",
                        path, f"vehicle {vid}")
    return profile


def _float_or_none(text: str | None) -> float | None:
    try:
        return float(text) if text is not None else None
    except ValueError:
        return None


def check_files(paths: list[Path], net: Path | None = None) -> list[str]:
    """Validate SUMO files as a user would hand them in; returns one summary line each.

    A ``.sumocfg`` is checked whole (net, routes, roles, and a one-step SUMO dry run);
    a route file for roles and, on ``net`` (default: the shipped net), a SUMO dry run;
    a net file for being a readable SUMO net.
    """
    from sumo_scenario.paths import DATA_DIR

    net = net or DATA_DIR / "road.net.xml"
    if any(not p.name.endswith((".sumocfg", ".net.xml")) for p in paths):
        check_net(net)
    lines = []
    for path in paths:
        name = path.name
        if name.endswith(".sumocfg"):
            scenario = load_scenario(SumoConfig(sumocfg=path))
            check_net(scenario.net_file)
            dry_run(scenario.net_file, scenario.route_files)
            start_episode(SumoConfig(sumocfg=path), path)
            lines.append(f"{path}: ok ({_describe(scenario.vehicles)})")
        elif name.endswith(".net.xml"):
            lanes = check_net(path)
            lines.append(f"{path}: ok (net with {lanes} lanes)")
        else:
            specs = parse_routes(path)
            if not any(s.role == "ego" for s in specs):
                raise UserError("no vehicle with role 'ego' (id 'ego' or "
                                "<param key=\"role\" value=\"ego\"/>)", path)
            egos = [s.id for s in specs if s.role == "ego"]
            if len(egos) > 1:
                raise UserError(f"{len(egos)} vehicles with role 'ego' ({', '.join(egos)}); "
                                "a scenario has one", path)
            close = check_start_gaps(path)
            dry_run(net, (path,))
            start_episode(SumoConfig(net_file=net, route_files=(path,)), path)
            lines.append(f"{path}: ok ({_describe(specs)})")
            lines += [f"{path}: warning: {text}" for text in close]
    return lines


#: [m] a start gap below this may close under the env's default ±2 m start-gap jitter.
CLOSE_GAP = 2.0


def check_start_gaps(path: Path) -> list[str]:
    """Bumper-to-bumper gaps of the vehicles that depart at time 0 on the same edge and
    lane, from their ``departPos`` (the front bumper) and their type's length.

    :raises UserError: when two of them overlap (one's rear behind the next one's front)
    :return: a warning per gap shorter than :data:`CLOSE_GAP`
    """
    root = _parse_xml(path)
    lengths = {t.get("id"): _float_or_none(t.get("length")) or 5.0 for t in root.iter("vType")}
    first_edge = {r.get("id"): (r.get("edges") or "").split(" ")[0] for r in root.iter("route")}
    lanes: dict[tuple[str, str], list[tuple[float, float, str]]] = {}
    for node in root.iter("vehicle"):
        front = _float_or_none(node.get("departPos"))
        if _float_or_none(node.get("depart")) != 0.0 or front is None:
            continue
        edge = first_edge.get(node.get("route"), node.get("route") or "")
        length = lengths.get(node.get("type"), 5.0)
        lanes.setdefault((edge, node.get("departLane", "first")), []).append(
            (front, length, node.get("id", "?")))
    warnings = []
    for (edge, lane), cars in lanes.items():
        cars.sort()
        for (front, _, behind), (next_front, next_length, ahead) in itertools.pairwise(cars):
            gap = next_front - next_length - front
            where = f"edge {edge} lane {lane}: {behind} → {ahead}"
            if gap < 0:
                raise UserError(f"start positions overlap by {-gap:.1f} m ({ahead}'s rear "
                                f"is behind {behind}'s front)", path, where)
            if gap < CLOSE_GAP:
                warnings.append(f"{where}: start gap {gap:.1f} m < {CLOSE_GAP:.0f} m, the "
                                "start-gap jitter may close it")
    return warnings


def _describe(specs: tuple[VehicleSpec, ...] | list[VehicleSpec]) -> str:
    counts = {role: sum(s.role == role for s in specs) for role in ROLES}
    scripted = sum(s.braking is not None for s in specs)
    return (f"{counts['ego']} ego, {counts['follower']} follower(s), "
            f"{counts['leader']} leader(s), {scripted} scripted")


def check_net(path: Path) -> int:
    """Read ``path`` as a SUMO net; returns its number of lanes."""
    import sumolib

    root = _parse_xml(path)
    if root.tag != "net":
        raise UserError(f"expected a SUMO net (<net>), found <{root.tag}>", path)
    try:
        net = sumolib.net.readNet(str(path))
    except Exception as exc:  # sumolib raises assorted errors on a bad net
        raise UserError(f"not a readable SUMO net: {exc}", path) from None
    lanes = sum(len(edge.getLanes()) for edge in net.getEdges())
    if lanes == 0:
        raise UserError("the net has no lanes", path)
    return lanes


def start_episode(config: SumoConfig, path: Path) -> None:
    """Start an episode of the env on these files, as a training would (place the
    vehicles, take the ego's control, find the route's end) and take one step: what the
    env refuses, the check refuses."""
    from sumo_scenario.env import UncertainPerceptionEnv
    from sumo_scenario.errors import SimulationError

    env = UncertainPerceptionEnv({"sumo": config.model_dump(), "perception": "e"})
    try:
        env.reset(seed=0)
        env.step(env.action_space.sample() * 0.0)
    except SimulationError as exc:
        raise UserError(f"SUMO failed on the files: {exc}", path) from None
    finally:
        env.close()


def dry_run(net: Path, routes: tuple[Path, ...]) -> None:
    """Load the files in the ``sumo`` binary for one step; raise SUMO's first error."""
    cmd = [sumo_binary("sumo"), "-n", str(net), "-r", ",".join(map(str, routes)),
           "--end", "1", "--no-step-log", "--no-warnings", "--duration-log.disable"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=120)
    errors = [ln for ln in (done.stderr + done.stdout).splitlines() if ln.startswith("Error")]
    if done.returncode != 0 or errors:
        raise UserError(f"SUMO refused the files: {errors[0] if errors else done.returncode}",
                        routes[0])
