"""SUMO files: the committed net is current, and bad files give one clear line."""

from __future__ import annotations

import subprocess
import sys

import pytest

from sumo_scenario.checks import check_files
from sumo_scenario.config import SumoConfig
from sumo_scenario.errors import UserError
from sumo_scenario.netbuild import build_net, net_body
from sumo_scenario.paths import DATA_DIR, DEFAULT_SUMOCFG
from sumo_scenario.scenario_files import load_scenario
from tests.scenes import NET, env_config, vehicle, write_routes


def test_committed_net_is_up_to_date(tmp_path):
    fresh = build_net(DATA_DIR / "road.nod.xml", DATA_DIR / "road.edg.xml", tmp_path / "n.net.xml")
    assert net_body(fresh) == net_body(DATA_DIR / "road.net.xml"), (
        "road.net.xml is out of date with its sources: run `pudrive scenario build`")
    # rebuilding leaves the tracked file as it is: no date, no machine's paths in it
    assert fresh.read_bytes() == (DATA_DIR / "road.net.xml").read_bytes()
    assert str(tmp_path) not in fresh.read_text() and str(DATA_DIR) not in fresh.read_text()


def test_shipped_scenario_roles():
    scenario = load_scenario(SumoConfig())
    roles = {v.id: v.role for v in scenario.vehicles}
    assert roles == {"ego": "ego", "b": "follower", "f1": "leader", "f2": "leader"}
    f1 = next(v for v in scenario.leaders if v.id == "f1")
    assert f1.braking is not None and f1.braking.period == 10.0 and f1.braking.decel == 3.0


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "agent.cli", *args], capture_output=True,
                          text=True, check=False)


def test_cli_check_accepts_shipped_files():
    done = cli("scenario", "check", str(DEFAULT_SUMOCFG), str(NET),
               str(DATA_DIR / "road.rou.xml"))
    assert done.returncode == 0, done.stderr
    assert done.stdout.count(": ok") == 3


@pytest.mark.parametrize(("content", "expected"), [
    ("<routes><vehicle id='ego'", "malformed XML"),
    ("<routes><vehicle id='car' route='r' depart='0'/></routes>", "no vehicle with role 'ego'"),
    ("<routes><vehicle id='x' depart='0'><param key='role' value='pilot'/></vehicle></routes>",
     "unknown role 'pilot'"),
    ("<routes><vehicle id='f1' depart='0'><param key='brake.period' value='soon'/>"
     "</vehicle><vehicle id='ego' depart='0'/></routes>", "vehicle f1: brake.period"),
    ("<additional/>", "expected a <routes> file"),
])
def test_cli_check_rejects_bad_route_files(tmp_path, content, expected):
    path = tmp_path / "bad.rou.xml"
    path.write_text(content)
    done = cli("scenario", "check", str(path))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and expected in lines[0], done.stderr
    assert "Traceback" not in done.stderr


def test_check_runs_sumo_on_a_config(tmp_path):
    """A route on an edge the net lacks parses, but SUMO itself refuses it."""
    routes = tmp_path / "r.rou.xml"
    routes.write_text("<routes><route id='r' edges='nowhere'/>"
                      "<vehicle id='ego' route='r' depart='0'/></routes>")
    cfg = tmp_path / "s.sumocfg"
    cfg.write_text(f"<configuration><input><net-file value='{NET}'/>"
                   f"<route-files value='{routes}'/></input></configuration>")
    with pytest.raises(UserError, match="SUMO refused the files"):
        check_files([cfg])


def test_missing_and_broken_files(tmp_path):
    with pytest.raises(UserError, match="file not found"):
        load_scenario(SumoConfig(sumocfg=tmp_path / "none.sumocfg"))
    broken = tmp_path / "broken.net.xml"
    broken.write_text("<net><edge id='e'>")
    done = cli("scenario", "check", str(broken))
    assert done.returncode == 2 and "malformed XML" in done.stderr


def test_env_with_route_file_without_ego(tmp_path, make_env):
    routes = write_routes(tmp_path / "noego.rou.xml", [vehicle("car", 50.0)])
    with pytest.raises(UserError, match="exactly one vehicle must have role 'ego'"):
        make_env(env_config(routes))


def test_check_reports_overlapping_and_close_start_positions(tmp_path):
    # the conftest's cars are 4.8 m long; departPos is the front bumper
    overlap = write_routes(tmp_path / "overlap.rou.xml", [
        vehicle("ego", 30.0, "ego", vtype="ego_car"),
        vehicle("f1", 33.0, "leader"),                      # rear at 28.2 < ego front 30
        vehicle("onc", 33.0, edge="oncoming_road"),         # another lane: no conflict
    ])
    done = cli("scenario", "check", str(overlap))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "overlap.rou.xml" in lines[0] and "ego → f1" in lines[0]
    assert "overlap by 1.8 m" in lines[0]
    close = write_routes(tmp_path / "close.rou.xml", [
        vehicle("b", 24.0, "follower"),                     # gap to the ego 30 − 4.8 − 24 = 1.2
        vehicle("ego", 30.0, "ego", vtype="ego_car"),
        vehicle("f1", 44.8, "leader"),                      # gap 10 m: fine
    ])
    done = cli("scenario", "check", str(close))
    assert done.returncode == 0, done.stderr
    warnings = [ln for ln in done.stdout.splitlines() if "warning" in ln]
    assert len(warnings) == 1 and "b → ego: start gap 1.2 m" in warnings[0]
