"""``pudrive scenario check``: the SUMO files a user edits, checked as a training would
use them (roles, start gaps, SUMO's own dry run, one step of an episode)."""

from __future__ import annotations

import itertools
import subprocess
from pathlib import Path

from sumo_scenario.config import EnvConfig, SumoConfig
from sumo_scenario.env import UncertainPerceptionEnv
from sumo_scenario.errors import SimulationError, UserError
from sumo_scenario.paths import DATA_DIR, sumo_binary
from sumo_scenario.scenario_files import (
    ROLES,
    VehicleSpec,
    float_or_none,
    load_scenario,
    parse_routes,
    parse_xml,
)


def check_files(paths: list[Path], net: Path | None = None) -> list[str]:
    """Validate SUMO files as a user would hand them in; returns one summary line each.

    A ``.sumocfg`` is checked whole (net, routes, roles, and a one-step SUMO dry run);
    a route file for roles and, on ``net`` (default: the shipped net), a SUMO dry run;
    a net file for being a readable SUMO net.
    """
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
    root = parse_xml(path)
    lengths = {t.get("id"): float_or_none(t.get("length")) or 5.0 for t in root.iter("vType")}
    first_edge = {r.get("id"): (r.get("edges") or "").split(" ")[0] for r in root.iter("route")}
    lanes: dict[tuple[str, str], list[tuple[float, float, str]]] = {}
    for node in root.iter("vehicle"):
        front = float_or_none(node.get("departPos"))
        if float_or_none(node.get("depart")) != 0.0 or front is None:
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

    root = parse_xml(path)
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


def start_episode(config: SumoConfig | EnvConfig, path: Path | None = None) -> None:
    """Start an episode of the env on these files (or on a whole env config), as a
    training would (place the vehicles, draw the traffic, take the ego's control, find the
    route's end) and take one step: what the env refuses, the check refuses."""
    env_config = config if isinstance(config, EnvConfig) else EnvConfig(
        sumo=config, perception="e")
    env = UncertainPerceptionEnv(env_config)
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
