"""Frames a reader wants to watch: the road around the ego, the masks, a strip chart.

One frame (``FRAME_SIZE`` pixels, RGB) shows, drawn off-screen with matplotlib's Agg
backend:

- a top-down view of the road around the ego (``BEHIND`` m behind to ``AHEAD`` m ahead)
  in SUMO's coordinates: lanes and sidewalks from the net, every vehicle as its rectangle
  coloured by role, the ones the current case hides as dashed outlines, and the mask's
  footprint;
- the true and the perceived mask, with the case in force and, for an informed agent,
  what the uncertainty component reported;
- a strip chart advancing with time: bumper gap to the true front vehicle, ego speed,
  throttle and brake, the case shaded along the time axis.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sumo_scenario.bev import ROAD, ROAD_LINE, SIDEWALK, UNLABELED, VEHICLE
from sumo_scenario.cases import COLOURS
from sumo_scenario.errors import UserError

FRAME_SIZE = (1024, 576)  # [px] width, height: H.264-friendly (multiples of 16)
DPI = 80
AHEAD, BEHIND = 60.0, 20.0  # [m] of road shown around the ego
ROLE_COLOURS = {"ego": "#1f77b4", "leader": "#d62728", "follower": "#2ca02c",
                "background": "#7f7f7f"}
SURFACE = {"road": "#8c8c8c", "sidewalk": "#c8b99a"}
GROUND = "#e8efe0"


@dataclass(frozen=True)
class Lane:
    """A lane of the net: its centre line [m] and width [m]."""

    shape: np.ndarray  # (n, 2)
    width: float
    kind: str  # "road" or "sidewalk"


@functools.lru_cache(maxsize=4)
def net_lanes(net_file: Path) -> tuple[Lane, ...]:
    """The lanes to draw, read once per net file."""
    import sumolib

    net = sumolib.net.readNet(str(net_file), withInternal=False)
    lanes = []
    for edge in net.getEdges():
        for lane in edge.getLanes():
            sidewalk = lane.allows("pedestrian") and not lane.allows("passenger")
            lanes.append(Lane(np.asarray(lane.getShape(), dtype=float), lane.getWidth(),
                              "sidewalk" if sidewalk else "road"))
    return tuple(lanes)


@dataclass
class Snapshot:
    """What one frame shows: positions in SUMO's frame [m], masks, and the time so far."""

    ego_centre: complex
    ego_heading: complex
    centres: np.ndarray  # (V,) complex
    headings: np.ndarray  # (V,) complex unit headings
    lengths: np.ndarray  # (V,) [m]
    widths: np.ndarray  # (V,) [m]
    roles: list[str]  # per vehicle: ego, leader, follower, background
    ids: list[str]
    hidden: np.ndarray  # (V,) bool: removed from the perceived mask
    true_mask: np.ndarray  # (rows, cols) uint8
    perceived: np.ndarray
    case: str
    reported: str | None  # the case an informed agent was told (None: uninformed)
    time: np.ndarray = field(default_factory=lambda: np.zeros(0))  # [s] per past step
    gap: np.ndarray = field(default_factory=lambda: np.zeros(0))  # [m]
    speed: np.ndarray = field(default_factory=lambda: np.zeros(0))  # [m/s]
    throttle: np.ndarray = field(default_factory=lambda: np.zeros(0))
    brake: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cases: list[str] = field(default_factory=list)  # the case at each past step
    mask_ahead: float = 40.0  # [m] the mask's far edge ahead of the ego's centre
    mask_length: float = 50.0  # [m]
    mask_left: float = 5.0  # [m] left of the ego lane's centre line
    mask_width: float = 8.0  # [m]
    title: str = ""


def save_snapshot(snapshot: Snapshot, path: Path) -> None:
    """Write ``snapshot`` as a NumPy ``.npz`` archive (no pickles), to be drawn later
    (:func:`load_snapshot`)."""
    arrays = {}
    for f in dataclasses.fields(Snapshot):
        value = getattr(snapshot, f.name)
        if f.name == "reported":
            arrays["has_reported"] = np.array(value is not None)
            value = value or ""
        arrays[f.name] = np.asarray(value, dtype=str if f.name in _TEXT_LISTS else None)
    with path.open("wb") as handle:
        np.savez_compressed(handle, **arrays)


def load_snapshot(path: Path) -> Snapshot:
    """A snapshot :func:`save_snapshot` wrote (a damaged file: one :class:`UserError`)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            values = {f.name: data[f.name] for f in dataclasses.fields(Snapshot)}
            has_reported = bool(data["has_reported"])
    except FileNotFoundError:
        raise UserError("file not found", path) from None
    except Exception as exc:  # a cut or foreign file: zipfile, numpy and key errors
        raise UserError(f"not a readable snapshot ({type(exc).__name__}); the file is "
                        "damaged: delete it and run the command that writes it again",
                        path) from None
    for name in ("ego_centre", "ego_heading"):
        values[name] = complex(values[name])
    for name in ("mask_ahead", "mask_length", "mask_left", "mask_width"):
        values[name] = float(values[name])
    for name in ("case", "title"):
        values[name] = str(values[name])
    for name in _TEXT_LISTS:
        values[name] = [str(v) for v in values[name]]
    values["reported"] = str(values["reported"]) if has_reported else None
    return Snapshot(**values)


#: Snapshot fields that are lists of names.
_TEXT_LISTS = ("roles", "ids", "cases")


class FrameRenderer:
    """Draws :class:`Snapshot`\\ s of one net into RGB frames.

    After :meth:`draw`, ``pixels`` maps each vehicle id to its centre's pixel (column,
    row) in the frame, for tests and overlays.
    """

    def __init__(self, net_file: Path, size: tuple[int, int] = FRAME_SIZE):
        self.lanes = net_lanes(Path(net_file).resolve())
        self.size = size
        self.pixels: dict[str, tuple[float, float]] = {}

    def draw(self, s: Snapshot) -> np.ndarray:
        """The frame (height, width, 3) uint8."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        width, height = self.size
        fig = Figure(figsize=(width / DPI, height / DPI), dpi=DPI)
        canvas = FigureCanvasAgg(fig)
        grid = fig.add_gridspec(2, 3, width_ratios=(5.2, 0.9, 0.9), height_ratios=(1.25, 1),
                                left=0.05, right=0.98, top=0.92, bottom=0.08,
                                wspace=0.25, hspace=0.35)
        road = fig.add_subplot(grid[0, 0])
        self._road(road, s)
        for col, (mask, label) in enumerate(((s.true_mask, "true"),
                                             (s.perceived, f"perceived: {s.case}"))):
            ax = fig.add_subplot(grid[:, 1 + col])
            ax.imshow(mask, cmap=_mask_colours(), norm=_mask_norm(), aspect="auto",
                      interpolation="nearest")
            ax.set_title(label, fontsize=9, color=COLOURS.get(s.case, "black")
                         if col else "black")
            ax.set_xticks([])
            ax.set_yticks([0, 10, 20, 24], ["40 m", "20 m", "0 m", "−8 m"], fontsize=7)
        self._strip(fig.add_subplot(grid[1, 0]), s)
        told = "" if s.reported is None else f"   told: {s.reported}"
        fig.suptitle(f"{s.title}   case {s.case}{told}   t = "
                     f"{s.time[-1] if len(s.time) else 0.0:.1f} s", fontsize=10)
        canvas.draw()
        frame = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
        self._record_pixels(road, s, frame.shape[0])
        return frame

    # -- panels ------------------------------------------------------------------------

    def _to_view(self, points: np.ndarray, s: Snapshot) -> np.ndarray:
        """World points (complex) → the view's frame: x along the ego's heading [m],
        y to its left [m]."""
        local = (points - s.ego_centre) * np.conj(s.ego_heading)
        return np.stack([local.real, local.imag], axis=-1)

    def _road(self, ax, s: Snapshot) -> None:
        from matplotlib.patches import Polygon, Rectangle

        ax.set_facecolor(GROUND)
        for lane in sorted(self.lanes, key=lambda ln: ln.kind != "sidewalk"):
            centre = lane.shape[:, 0] + 1j * lane.shape[:, 1]
            line = self._to_view(centre, s)
            direction = np.diff(line, axis=0)
            if not len(direction):
                continue
            normal = np.array([-direction[0, 1], direction[0, 0]])
            normal /= max(np.linalg.norm(normal), 1e-9)
            half = normal * lane.width / 2
            outline = np.vstack([line + half, (line - half)[::-1]])
            ax.add_patch(Polygon(outline, closed=True, color=SURFACE[lane.kind], lw=0))
        ax.add_patch(Rectangle((s.mask_ahead - s.mask_length, s.mask_left - s.mask_width),
                               s.mask_length, s.mask_width, fill=False, ec="#ffd400",
                               lw=1.6, ls="-", label="mask footprint"))
        view = self._to_view(s.centres, s)
        for i in range(len(s.ids)):
            local = s.headings[i] * np.conj(s.ego_heading)
            angle = np.degrees(np.angle(local))
            colour = ROLE_COLOURS[s.roles[i]]
            rect = Rectangle((view[i, 0] - s.lengths[i] / 2, view[i, 1] - s.widths[i] / 2),
                             s.lengths[i], s.widths[i], angle=angle, rotation_point="center",
                             fill=not s.hidden[i], fc=colour, ec=colour,
                             lw=2.0 if s.hidden[i] else 0.5, ls="--" if s.hidden[i] else "-")
            ax.add_patch(rect)
        ax.set_xlim(-BEHIND, AHEAD)
        ax.set_ylim(-9.0, 9.0)
        ax.set_aspect("equal")
        ax.set_xlabel("ahead of the ego [m]", fontsize=8)
        ax.tick_params(labelsize=7)
        handles = [Rectangle((0, 0), 1, 1, color=c) for c in ROLE_COLOURS.values()]
        handles += [Rectangle((0, 0), 1, 1, fill=False, ec="black", ls="--"),
                    Rectangle((0, 0), 1, 1, fill=False, ec="#ffd400")]
        ax.legend(handles, [*ROLE_COLOURS, "hidden", "mask"], fontsize=7, ncol=6,
                  loc="lower left", bbox_to_anchor=(0.0, 1.0), frameon=False)

    def _strip(self, ax, s: Snapshot) -> None:
        t = s.time
        horizon = max(float(t[-1]) if len(t) else 0.0, 10.0)
        for start, end, case in _runs(t, s.cases):
            ax.axvspan(start, end, color=COLOURS.get(case, "#dddddd"), alpha=0.18, lw=0)
        ax.plot(t, s.gap, color="black", lw=1.2, label="gap [m]")
        ax.plot(t, 3.6 * s.speed, color="#1f77b4", lw=1.2, label="speed [km/h]")
        ax.set_xlim(0, horizon)
        ax.set_ylim(0, 52)
        ax.set_xlabel("time [s]", fontsize=8)
        ax.set_ylabel("gap [m], speed [km/h]", fontsize=8)
        ax.tick_params(labelsize=7)
        pedals = ax.twinx()
        pedals.plot(t, s.throttle, color="#2ca02c", lw=0.9, label="throttle")
        pedals.plot(t, -s.brake, color="#d62728", lw=0.9, label="− brake")
        pedals.set_ylim(-1.05, 1.05)
        pedals.set_ylabel("throttle (+), brake (−)", fontsize=8)
        pedals.tick_params(labelsize=7)
        lines = ax.get_lines() + pedals.get_lines()
        ax.legend(lines, [ln.get_label() for ln in lines], fontsize=7, ncol=4,
                  loc="lower left", bbox_to_anchor=(0.0, 1.0), frameon=False)

    def _record_pixels(self, ax, s: Snapshot, height: int) -> None:
        view = self._to_view(s.centres, s)
        xy = ax.transData.transform(view)
        self.pixels = {vid: (float(x), float(height - y))
                       for vid, (x, y) in zip(s.ids, xy, strict=True)}


#: The mask's classes (grey values, the paper's) drawn in colours of their own:
#: unlabeled, vehicle, road, sidewalk, road line.
MASK_CLASSES = ((UNLABELED, "#000000"), (VEHICLE, "#d62728"), (ROAD, "#555555"),
                (SIDEWALK, "#c8b48a"), (ROAD_LINE, "#ffffff"))


@functools.lru_cache(maxsize=1)
def _mask_colours():
    from matplotlib.colors import ListedColormap

    return ListedColormap([colour for _, colour in MASK_CLASSES])


@functools.lru_cache(maxsize=1)
def _mask_norm():
    from matplotlib.colors import BoundaryNorm

    values = [value for value, _ in MASK_CLASSES]
    edges = [-0.5, *((a + b) / 2 for a, b in itertools.pairwise(values)), 255.5]
    return BoundaryNorm(edges, len(values))


def _runs(time: np.ndarray, cases: list[str]) -> list[tuple[float, float, str]]:
    """Contiguous stretches of one case: (start [s], end [s], case)."""
    out: list[tuple[float, float, str]] = []
    for t, case in zip(time, cases, strict=True):
        if out and out[-1][2] == case:
            out[-1] = (out[-1][0], float(t), case)
        else:
            out.append((float(t) if not out else out[-1][1], float(t), case))
    return out
