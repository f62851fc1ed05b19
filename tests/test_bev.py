"""Mask geometry: vehicles at known offsets land in the expected cells with the right grey."""

from __future__ import annotations

import numpy as np
import pytest

from sumo_scenario.bev import ROAD, SIDEWALK, UNLABELED, VEHICLE, BevRasterizer, StaticMap
from sumo_scenario.config import BevConfig
from tests.scenes import (
    EGO_FRONT,
    LENGTH,
    NET,
    env_config,
    front_for,
    rows_covering,
    vehicle,
    write_routes,
)


@pytest.fixture
def scene(tmp_path):
    """Ego, one car 20 m ahead (centre to centre), one oncoming car 10 m ahead."""
    return write_routes(tmp_path / "scene.rou.xml", [
        vehicle("ego", EGO_FRONT, "ego", vtype="ego_car"),
        vehicle("ahead", front_for(20.0)),
        # oncoming: the front bumper points west, so its centre is 2.4 m east of it
        vehicle("oncoming", 1000.0 - (EGO_FRONT - LENGTH / 2 + 10.0 - LENGTH / 2),
                edge="oncoming_road"),
    ])


def test_vehicles_land_in_expected_cells(make_env, scene):
    env = make_env(env_config(scene))
    obs, _ = env.reset(seed=0)
    mask = obs[:100].reshape(25, 4)
    vehicle_cells = {(int(r), int(c)) for r, c in zip(*np.nonzero(mask == VEHICLE), strict=True)}
    expected = ({(r, 2) for r in rows_covering(0.0)}            # the ego
                | {(r, 2) for r in rows_covering(20.0)}         # the car ahead
                | {(r, 0) for r in rows_covering(10.0)})        # the oncoming car, column 0
    assert vehicle_cells == expected
    assert rows_covering(0.0) == [19, 20]


def test_static_classes_by_column(make_env, scene):
    env = make_env(env_config(scene))
    obs, _ = env.reset(seed=0)
    mask = obs[:100].reshape(25, 4)
    free = mask != VEHICLE
    for col, grey in ((0, ROAD), (1, ROAD), (2, ROAD), (3, SIDEWALK)):
        assert set(mask[free[:, col], col]) == {grey}, f"column {col}"


def test_rasterizer_rotated_vehicle_and_supersampling():
    static = StaticMap(NET, 0.1, 0.15)
    bev = BevRasterizer(BevConfig(), static)
    ego_c, east, north = 100.0 - 1.75j, 1.0 + 0j, 1j
    one = np.array([1.0])
    # a car turned across the lane, centred on row 14 (11 m ahead): 4.8 m wide sideways,
    # it covers the columns centred 2 m left, on, and 2 m right of the ego lane
    mask = bev.render(ego_c, east, np.array([111.0 - 1.75j]), np.array([north]), 2.4 * one,
                      0.925 * one)
    assert {int(c) for c in np.nonzero(mask[14] == VEHICLE)[0]} == {1, 2, 3}
    assert not (mask[[13, 15]] == VEHICLE).any()
    # seen by an ego 11 m beyond it heading west, the car is again on row 14; the car
    # spans y −4.15…0.65 m, which for this ego is 2.4 m left to 2.4 m right: columns 1–3
    west = bev.render(122.0 - 1.75j, -east, np.array([111.0 - 1.75j]), np.array([north]),
                      2.4 * one, 0.925 * one)
    assert {int(c) for c in np.nonzero(west[14] == VEHICLE)[0]} == {1, 2, 3}
    # its left is now the sidewalk (y −3.75 m) and, beyond it, unlabeled ground (y −5.75 m)
    assert (west[0, 0], west[0, 1], west[0, 3]) == (UNLABELED, SIDEWALK, ROAD)
    # supersampled, a cell takes its majority class: a thin sliver of car does not count
    fine = BevRasterizer(BevConfig(supersample=4), static)
    sliver = fine.render(ego_c, east, np.array([110.0 - 3.65j]), np.array([east]), 2.4 * one,
                         0.15 * one)
    coarse = bev.render(ego_c, east, np.array([110.0 - 3.75j]), np.array([east]), 2.4 * one,
                        0.15 * one)
    assert not (sliver[:, 3] == VEHICLE).any()
    assert (coarse[:, 3] == VEHICLE).any()


def test_edited_net_is_rasterised(tmp_path):
    """A net with a wider ego lane moves the sidewalk out of column 3."""
    from sumo_scenario.netbuild import build_net
    from sumo_scenario.paths import DATA_DIR

    edges = (DATA_DIR / "road.edg.xml").read_text().replace('width="3.5"', 'width="6.0"')
    (tmp_path / "wide.edg.xml").write_text(edges)
    net = build_net(DATA_DIR / "road.nod.xml", tmp_path / "wide.edg.xml", tmp_path / "wide.net.xml")
    static = StaticMap(net, 0.1, 0.15)
    bev = BevRasterizer(BevConfig(), static)
    empty = np.zeros(0)
    mask = bev.render(100.0 - 3.0j, 1.0 + 0j, empty.astype(complex), empty.astype(complex),
                      empty, empty)
    assert set(mask[:, 3]) == {ROAD}
