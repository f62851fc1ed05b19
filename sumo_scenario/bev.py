"""The bird's-eye semantic mask: static classes from the SUMO net, vehicles on top.

The static classes (road, sidewalk, road line) are rasterised once per net from the lane
polygons that ``sumolib`` reads, at a fine resolution; each step then only samples that
map at the mask's cell centres (in the ego's frame) and draws the vehicles as oriented
rectangles. Grey values are those the paper's agent saw (CARLA CityScapes palette
through an RGB→grey conversion on BGR data).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from sumo_scenario.config import BevConfig
from sumo_scenario.raster import draw_perceived, rasterise, sample_frame

UNLABELED, VEHICLE, ROAD, SIDEWALK, ROAD_LINE = 0, 42, 90, 118, 170


class StaticMap:
    """A fine raster of the net's static classes in SUMO's x/y coordinates."""

    def __init__(self, net_file: Path, resolution: float = 0.1, line_width: float = 0.15,
                 pad: float = 60.0):
        """:param pad: unlabeled margin around the net [m]; samples beyond it are clamped
        to its edge, so it must exceed the mask's reach from a vehicle on the net."""
        import sumolib

        net = sumolib.net.readNet(str(net_file), withInternal=False)
        (xmin, ymin), (xmax, ymax) = net.getBBoxXY()
        self.resolution = resolution
        self.origin = np.array([xmin - pad, ymin - pad])
        shape = (int(np.ceil((ymax - ymin + 2 * pad) / resolution)),
                 int(np.ceil((xmax - xmin + 2 * pad) / resolution)))
        self.grid = np.full(shape, UNLABELED, dtype=np.uint8)
        lanes = [lane for edge in net.getEdges() for lane in edge.getLanes()]
        sidewalks = [ln for ln in lanes if _is_sidewalk(ln)]
        roads = [ln for ln in lanes if not _is_sidewalk(ln)]
        for lane in sidewalks:
            self._fill(lane.getShape(), lane.getWidth() / 2, SIDEWALK)
        for lane in roads:
            self._fill(lane.getShape(), lane.getWidth() / 2, ROAD)
        if line_width > 0:
            for lane in roads:
                self._draw_lines(lane.getShape(), lane.getWidth() / 2, line_width)

    def _at(self, point: np.ndarray) -> int:
        ix, iy = np.floor((point - self.origin) / self.resolution).astype(int)
        ny, nx = self.grid.shape
        return int(self.grid[iy, ix]) if 0 <= ix < nx and 0 <= iy < ny else UNLABELED

    def _cell_centres(self, lo: np.ndarray, hi: np.ndarray) -> tuple[slice, slice, np.ndarray]:
        i0 = np.maximum(np.floor((lo - self.origin) / self.resolution).astype(int), 0)
        i1 = np.minimum(np.ceil((hi - self.origin) / self.resolution).astype(int),
                        np.array(self.grid.shape[::-1]))
        xs = self.origin[0] + (np.arange(i0[0], i1[0]) + 0.5) * self.resolution
        ys = self.origin[1] + (np.arange(i0[1], i1[1]) + 0.5) * self.resolution
        pts = np.stack(np.meshgrid(xs, ys), axis=-1)
        return slice(i0[1], i1[1]), slice(i0[0], i1[0]), pts

    def _fill(self, shape: list, half_width: float, grey: int) -> None:
        """Paint every cell within ``half_width`` [m] of the polyline ``shape``."""
        points = np.asarray(shape, dtype=float)
        for p0, p1 in itertools.pairwise(points):
            lo, hi = np.minimum(p0, p1) - half_width, np.maximum(p0, p1) + half_width
            rows, cols, pts = self._cell_centres(lo, hi)
            if pts.size == 0:
                continue
            near = _segment_distance(pts, p0, p1) <= half_width
            self.grid[rows, cols][near] = grey

    def _draw_lines(self, shape: list, half_width: float, line_width: float) -> None:
        """Draw the lane's borders that separate it from another road lane."""
        points = np.asarray(shape, dtype=float)
        for p0, p1 in itertools.pairwise(points):
            direction = (p1 - p0) / max(np.linalg.norm(p1 - p0), 1e-9)
            normal = np.array([-direction[1], direction[0]])
            mid = (p0 + p1) / 2
            for side in (1.0, -1.0):
                beyond = mid + side * normal * (half_width + 0.3)
                if self._at(beyond) != ROAD:
                    continue
                offset = side * normal * half_width
                lo = np.minimum(p0, p1) + offset - line_width
                hi = np.maximum(p0, p1) + offset + line_width
                rows, cols, pts = self._cell_centres(lo, hi)
                if pts.size:
                    near = _segment_distance(pts, p0 + offset, p1 + offset) <= line_width / 2
                    self.grid[rows, cols][near] = ROAD_LINE


def _is_sidewalk(lane) -> bool:
    return lane.allows("pedestrian") and not lane.allows("passenger")


def _segment_distance(pts: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Distance [m] of each point of ``pts`` (..., 2) to the segment p0–p1."""
    seg = p1 - p0
    t = np.clip(((pts - p0) @ seg) / max(seg @ seg, 1e-12), 0.0, 1.0)
    return np.linalg.norm(pts - (p0 + t[..., None] * seg), axis=-1)


class BevRasterizer:
    """Renders the mask around the ego from the static map and vehicle rectangles.

    Points in the plane are complex numbers ``x + iy`` [m]; a unit heading ``h`` turns an
    offset ``forward − i·right`` in the ego's frame into the world frame.
    """

    def __init__(self, config: BevConfig, static_map: StaticMap):
        self.config = config
        self.static = static_map
        k, cell = config.supersample, config.cell_size
        sub = (np.arange(k) + 0.5) / k * cell
        rows = config.ahead - cell * np.arange(config.rows)[:, None] - sub[None, :]
        cols = -config.left + cell * np.arange(config.cols)[:, None] + sub[None, :]
        # samples ordered (row, col, sub-row, sub-col): (rows·cols·k·k,)
        fwd = np.broadcast_to(rows[:, None, :, None], (config.rows, config.cols, k, k))
        lat = np.broadcast_to(cols[None, :, None, :], (config.rows, config.cols, k, k))
        #: sample offsets in the ego frame: forward [m] − i·right [m]
        self.offsets = (fwd - 1j * lat).reshape(-1).copy()
        self.reach = float(np.abs(self.offsets).max())  # [m] farthest sample from the centre
        self._samples_per_cell = k * k
        grid = static_map.grid
        #: :func:`raster.sample_frame`'s view of the static map
        self._raster = (grid.reshape(-1), grid.shape[1], float(static_map.origin[0]),
                        float(static_map.origin[1]), static_map.resolution)

    def render(self, ego_centre: complex, ego_heading: complex, centres: np.ndarray,
               headings: np.ndarray, half_lengths: np.ndarray,
               half_widths: np.ndarray) -> np.ndarray:
        """The mask (rows × cols, uint8 grey values).

        :param ego_centre: the ego's centre [m]; ``ego_heading`` its unit heading
        :param centres: (V,) complex centres [m] of the vehicles to draw (ego included)
        :param headings: (V,) their complex unit headings
        :param half_lengths: (V,) half lengths [m]; ``half_widths`` half widths [m]
        """
        points, static = self._frame(ego_centre, ego_heading)
        out = np.empty(self.config.rows * self.config.cols, dtype=np.uint8)
        rasterise(points, static, np.asarray(centres, np.complex128),
                  np.asarray(headings, np.complex128), np.asarray(half_lengths, float),
                  np.asarray(half_widths, float), self._samples_per_cell, out)
        return out.reshape(self.config.rows, self.config.cols)

    def render_perceived(self, case: int, table: np.ndarray, length: np.ndarray,
                         width: np.ndarray, ego: int, hidden: np.ndarray,
                         observation: np.ndarray) -> tuple[np.ndarray, float, float]:
        """The mask around the vehicle at index ``ego`` without those that the case of
        index ``case`` hides, from SUMO's vehicle states (``table``, ``length`` and
        ``width`` [m] as :class:`kernel.VehicleStates` holds them); and the bumper gap
        and centre distance [m] to f1 (:func:`raster.draw_perceived`).

        :param hidden: (V,) bool, overwritten with the vehicles left out
        :param observation: float32, its first rows × cols values overwritten with the
            mask's, row by row
        """
        out = np.empty(self.config.rows * self.config.cols, dtype=np.uint8)
        gap, centre_distance = draw_perceived(
            case, table, length, width, ego, self.offsets, *self._raster,
            self._samples_per_cell, hidden, out, observation)
        return out.reshape(self.config.rows, self.config.cols), gap, centre_distance

    def _frame(self, centre: complex, heading: complex) -> tuple[np.ndarray, np.ndarray]:
        """Sample points [m] and their static classes for an ego pose
        (:func:`raster.sample_frame`)."""
        points = np.empty(len(self.offsets), np.complex128)
        static = np.empty(len(self.offsets), np.uint8)
        sample_frame(complex(centre), complex(heading), self.offsets, *self._raster,
                     points, static)
        return points, static
