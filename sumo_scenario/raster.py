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
def draw_vehicles(points: np.ndarray, static: np.ndarray, position: np.ndarray,
                  angle: np.ndarray, length: np.ndarray, width: np.ndarray,
                  keep: np.ndarray, samples_per_cell: int, out: np.ndarray) -> None:
    """:func:`rasterise` straight from SUMO's vehicle states (those in ``keep``), with
    the rectangles of :func:`vehicle_rectangles`."""
    centres, headings, half_lengths, half_widths = vehicle_rectangles(
        position, angle, length, width, keep)
    rasterise(points, static, centres, headings, half_lengths, half_widths,
              samples_per_cell, out)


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
