"""Compiled kernels of the mask: vehicle rectangles onto the cached sample points.

:class:`sumo_scenario.bev.BevRasterizer` keeps the geometry (the sample offsets, the
static classes of a pose) and calls these once per mask. The arithmetic is that of the
numpy formulation it replaced, operation for operation (no fused multiply-adds, no
fast-math), so the masks are bit-identical: ``tests/test_reference_trace.py`` guards it.
Compiled on first use and cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sumo_scenario.kernel import ANGLE, LANE_POS, ON_LANE, X, Y
from sumo_scenario.perturbation import front_distances, hide

#: Grey values in tie-breaking order (a tie in a supersampled cell goes to the earlier).
PRIORITY = np.array([42, 170, 90, 118, 0], dtype=np.uint8)  # vehicle, line, road, walk, none
VEHICLE = 42
#: grey value → its index in PRIORITY (classes outside it never occur in the static map)
_RANK = np.full(256, len(PRIORITY) - 1, dtype=np.intp)
_RANK[PRIORITY] = np.arange(len(PRIORITY))


@numba.njit(cache=True, nogil=True)
def vehicle_rectangles(position: np.ndarray, angle: np.ndarray, length: np.ndarray,
                       width: np.ndarray, keep: np.ndarray) -> tuple:
    """Centres, unit headings and half sizes of the kept vehicles' rectangles.

    :param position: (V,) complex front-bumper positions [m]; ``angle`` (V,) SUMO's
        navigational angles [deg] (0 = north, clockwise); ``length``, ``width`` [m]
    :param keep: (V,) bool, the vehicles to return
    :return: (centres, headings) complex (K,), (half_lengths, half_widths) float (K,)
    """
    n = int(keep.sum())
    centres = np.empty(n, np.complex128)
    headings = np.empty(n, np.complex128)
    half_lengths = np.empty(n)
    half_widths = np.empty(n)
    j = 0
    for i in range(len(keep)):
        if not keep[i]:
            continue
        centres[j], headings[j] = vehicle_pose(position[i], angle[i], length[i])
        half_lengths[j] = length[i] / 2
        half_widths[j] = width[i] / 2
        j += 1
    return centres, headings, half_lengths, half_widths


@numba.njit(cache=True, nogil=True)
def vehicle_pose(front: complex, angle: float, length: float) -> tuple[complex, complex]:
    """A vehicle's centre [m] and unit heading ``sin θ + i·cos θ`` from its front bumper
    [m], SUMO's navigational angle θ [deg] (0 = north, clockwise) and length [m]."""
    radians = angle * (math.pi / 180.0)
    head = complex(math.sin(radians), math.cos(radians))
    half = length / 2
    return complex(front.real - head.real * half, front.imag - head.imag * half), head


@numba.njit(cache=True, nogil=True)
def rasterise(points: np.ndarray, static: np.ndarray, centres: np.ndarray,
              headings: np.ndarray, half_lengths: np.ndarray, half_widths: np.ndarray,
              samples_per_cell: int, out: np.ndarray) -> None:
    """Write each cell's class into ``out``: a sample inside any rectangle is a vehicle,
    else its static class; a cell takes its samples' majority (ties by PRIORITY).

    :param points: (cells·k²,) complex sample points [m], ordered cell by cell
    :param static: (cells·k²,) uint8 static classes at those points
    :param centres: (V,) complex rectangle centres [m]; ``headings`` their unit headings
    :param half_lengths: (V,) [m]; ``half_widths`` (V,) [m]
    :param samples_per_cell: k²
    :param out: (cells,) uint8, overwritten
    """
    counts = np.zeros(len(PRIORITY), np.intp)
    for cell in range(len(out)):
        counts[:] = 0
        for s in range(cell * samples_per_cell, (cell + 1) * samples_per_cell):
            grey = VEHICLE if _inside(points[s], centres, headings, half_lengths,
                                      half_widths) else static[s]
            if samples_per_cell == 1:
                out[cell] = grey
            else:
                counts[_RANK[grey]] += 1
        if samples_per_cell > 1:
            out[cell] = PRIORITY[np.argmax(counts)]


@numba.njit(cache=True, nogil=True)
def sample_frame(centre: complex, heading: complex, offsets: np.ndarray, grid: np.ndarray,
                 columns: int, origin_x: float, origin_y: float, resolution: float,
                 points: np.ndarray, static: np.ndarray) -> None:
    """The mask's sample points around an ego pose and the static classes there.

    The centre is snapped to the static raster's ``resolution`` [m], so that the samples
    of nearby poses fall on the same raster cells; samples beyond the raster take its
    nearest edge cell (the raster's margin keeps a vehicle's samples inside it).

    :param centre: the ego's centre [m]; ``heading`` its unit heading
    :param offsets: (S,) complex sample offsets in the ego's frame, forward − i·right [m]
    :param grid: the static raster, flattened row by row (``columns`` per row), whose
        lower-left corner is at ``origin_x``, ``origin_y`` [m]
    :param points: (S,) complex, overwritten with the world points [m]
    :param static: (S,) uint8, overwritten with their static classes
    """
    inverse = 1.0 / resolution
    snapped = complex(math.floor(centre.real * inverse + 0.5) * resolution,
                      math.floor(centre.imag * inverse + 0.5) * resolution)
    last = len(grid) - 1
    for s in range(len(offsets)):
        point = snapped + heading * offsets[s]
        points[s] = point
        flat = (int((point.imag - origin_y) * inverse) * columns
                + int((point.real - origin_x) * inverse))
        static[s] = grid[min(max(flat, 0), last)]


@numba.njit(cache=True, nogil=True)
def draw_perceived(case: int, table: np.ndarray, length: np.ndarray, width: np.ndarray,
                   ego: int, offsets: np.ndarray, grid: np.ndarray, columns: int,
                   origin_x: float, origin_y: float, resolution: float,
                   samples_per_cell: int, hidden: np.ndarray, out: np.ndarray,
                   observation: np.ndarray) -> tuple[float, float]:
    """The mask the agent sees around vehicle ``ego``: the vehicles that a case hiding
    the flags ``case`` (:func:`perturbation.hide`) hides left out, the others drawn, straight from
    :class:`kernel.VehicleStates`' table, with the frame of :func:`sample_frame` and the
    rectangles of :func:`vehicle_rectangles`. Returns the bumper gap and the centre
    distance [m] to f1 (:func:`perturbation.front_distances`; NaN if there is none).

    :param hidden: (V,) bool, overwritten with the vehicles left out
    :param out: (cells,) uint8, overwritten with the mask
    :param observation: float32, its first cells overwritten with the mask's values
    """
    # numba's on-disk cache of this function holds ``hide`` compiled in and is keyed by
    # this file alone: a change to ``hide`` must come with a change here (flags since
    # the case table, not case indices)
    f1 = hide(case, table[:, ON_LANE], table[:, LANE_POS], ego, hidden)
    centre, heading = vehicle_pose(complex(table[ego, X], table[ego, Y]), table[ego, ANGLE],
                                   length[ego])
    points = np.empty(len(offsets), np.complex128)
    static = np.empty(len(offsets), np.uint8)
    sample_frame(centre, heading, offsets, grid, columns, origin_x, origin_y, resolution,
                 points, static)
    n = len(hidden)
    position = np.empty(n, np.complex128)
    keep = np.empty(n, np.bool_)
    for i in range(n):
        position[i] = complex(table[i, X], table[i, Y])
        keep[i] = not hidden[i]
    centres, headings, half_lengths, half_widths = vehicle_rectangles(
        position, table[:, ANGLE], length, width, keep)
    rasterise(points, static, centres, headings, half_lengths, half_widths,
              samples_per_cell, out)
    for c in range(len(out)):
        observation[c] = out[c]
    return front_distances(table[:, LANE_POS], length, ego, f1)


@numba.njit(cache=True, nogil=True, inline="always")
def _inside(point: complex, centres: np.ndarray, headings: np.ndarray,
            half_lengths: np.ndarray, half_widths: np.ndarray) -> bool:
    """Whether ``point`` lies inside at least one of the oriented rectangles."""
    for v in range(len(centres)):
        dx = point.real - centres[v].real
        dy = point.imag - centres[v].imag
        hx, hy = headings[v].real, headings[v].imag
        # (dx + i·dy)·conj(h), as numpy multiplies complex numbers
        if abs(dx * hx + dy * hy) <= half_lengths[v] and abs(dy * hx - dx * hy) <= half_widths[v]:
            return True
    return False
