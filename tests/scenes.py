"""Small real SUMO scenes for the tests: route files on the shipped net, env configs on
them, and where a vehicle lands in the mask."""

from __future__ import annotations

from pathlib import Path

from sumo_scenario.paths import DATA_DIR

NET = DATA_DIR / "road.net.xml"
VTYPE = ('<vType id="car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5" '
         'emergencyDecel="9" maxSpeed="13.9" sigma="0"/>')
EGO_TYPE = ('<vType id="ego_car" length="4.8" width="1.85" minGap="0" accel="3.5" decel="8" '
            'emergencyDecel="8" maxSpeed="13.9" sigma="0"/>')


def vehicle(vid: str, pos: float, role: str | None = None, edge: str = "ego_road",
            vtype: str = "car", extra: str = "") -> str:
    """A ``<vehicle>`` standing still at ``pos`` [m, front bumper] at time 0."""
    route = "ego_route" if edge == "ego_road" else "oncoming_route"
    param = f'<param key="role" value="{role}"/>' if role else ""
    return (f'<vehicle id="{vid}" type="{vtype}" route="{route}" depart="0" departLane="best" '
            f'departPos="{pos}" departSpeed="0" insertionChecks="none">{param}{extra}</vehicle>')


def write_routes(path: Path, vehicles: list[str], flows: str = "") -> Path:
    """A route file with the ego and oncoming routes and the given vehicles."""
    path.write_text(
        "<routes>" + VTYPE + EGO_TYPE
        + '<route id="ego_route" edges="ego_road"/>'
        + '<route id="oncoming_route" edges="oncoming_road"/>'
        + "".join(vehicles) + flows + "</routes>",
        encoding="utf-8",
    )
    return path


def env_config(routes: Path, **overrides) -> dict:
    """An env config dict on the shipped net with the given route file."""
    base = {"sumo": {"net_file": str(NET), "route_files": [str(routes)]},
            "start_gap_jitter": 0.0}
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            base[key] = {**base[key], **value}
        else:
            base[key] = value
    return base


EGO_FRONT = 30.0  # [m] along ego_road
LENGTH = 4.8


def rows_covering(centre_ahead: float, half: float = LENGTH / 2) -> list[int]:
    """Rows whose centre (39 − 2r m ahead of the ego centre) lies on the vehicle."""
    return [r for r in range(25) if abs(39 - 2 * r - centre_ahead) <= half]


def front_for(centre_ahead: float) -> float:
    """Front-bumper lane position of a vehicle whose centre is ``centre_ahead`` m ahead."""
    return EGO_FRONT - LENGTH / 2 + centre_ahead + LENGTH / 2
