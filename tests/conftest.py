"""Shared fixtures: small real SUMO scenarios written into a temporary folder."""

from __future__ import annotations

from pathlib import Path

import pytest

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


@pytest.fixture
def make_env():
    """Build ``UncertainPerceptionEnv``s and close them after the test."""
    from sumo_scenario.env import UncertainPerceptionEnv

    made = []

    def factory(config: dict | None = None, **kwargs):
        env = UncertainPerceptionEnv(config, **kwargs)
        made.append(env)
        return env

    yield factory
    for env in made:
        env.close()


#: What in a test's source (or its fixtures') means it runs the real CLI as a process.
WHOLE_PROGRAM = ("pudrive(", '"agent.cli"', "tiny_study(", "tiny_sweep(", "_run(")


def pytest_collection_modifyitems(config, items) -> None:
    """Mark the whole-program tests (``-m "not whole_program"``: the quick loop)."""
    import inspect

    for item in items:
        function = getattr(item, "function", None)
        sources = [function, *(item._fixtureinfo.name2fixturedefs.get(name, [None])[-1].func
                               for name in getattr(item, "fixturenames", ())
                               if item._fixtureinfo.name2fixturedefs.get(name))]
        text = ""
        for source in sources:
            try:
                text += inspect.getsource(source)
            except (OSError, TypeError):
                continue
        if any(sign in text for sign in WHOLE_PROGRAM):
            item.add_marker(pytest.mark.whole_program)
