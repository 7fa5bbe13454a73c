"""A region that one known block cannot explain, explained by several (or refused).

Blocks that touch or nearly touch on the table come out of clustering as one region.
The block catalogue (each type's footprint, height and whether its top is flat) says
what the region may hold: on a top-down height map of its points, oriented windows of
each catalogue footprint are slid over cells whose heights that type could show (a
flat top at its height; a roof's slopes between its eaves and its ridge); the window
holding most such cells is taken, its cells are explained, and so on while cells are
left (greedy "peeling"). Orientations come from the region's edges: a histogram of the
height map's gradient directions modulo 90°. The explanation's residual compares the
heights its blocks predict with those seen, and counts the footprint cells the camera
should have seen but did not. A second explanation is made that starts from the best
window of another type or orientation; when it explains the region about as well, the
region is refused (the caller reports one OBJECT, saying why) rather than guessed. Points
an explanation leaves outside all its blocks (a block half hidden, or turned unlike the
rest, that the peeling stopped short of) are explained again on their own.

Plain numpy/scipy; no Drake.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import ndimage

from iropro_drake.perception.segmentation.config import Occlusion
from iropro_drake.perception.segmentation.numerics import histogram, histogram_bins, quantile
from iropro_drake.perception.segmentation.rectangles import (
    Rectangle,
    corners,
    crossing,
    distance_to_rectangle,
    min_area_rectangle,
)

# levels_of(uv (N, 2), h (N,)) -> the heights of the flat tops among these points.
LevelsOf = Callable[[np.ndarray, np.ndarray], list[float]]

CELL_M = 0.004  # the height map's cell
TOP_BELOW_M = 0.006  # a flat top's cells lie this far below its height at most
TOP_ABOVE_M = 0.005  # ... and this far above it
MIN_FILL = 0.5  # a window is a block when its fitting cells fill this share of it
LEFT_CELLS = 24  # peeling stops when fewer cells than this are left unexplained
ANGLE_PEAKS = 3  # orientations tried (strongest gradient directions) at most
PEAK_SHARE = 0.2  # ... each at least this share of the strongest one
MAX_ANGLES = 3  # orientations tried in all (the levels' own first)
EXTRA_ANGLES = 2  # ... and, when no window fits what is left, turned to what is left
MAX_HIDDEN = 2  # blocks of one kind hidden under a block seen, at most
SUPPORT_SLACK_M = 0.006  # a block stands on one whose footprint holds its centre within this
# A block placed whose centre is this near the footprint of a block standing on nothing,
# of the kind hidden under it and crossing where that one would be, is that one's end seen.
END_REACH_M = 0.015
PUSH_MAX_M = 0.05  # a seen block is pushed off a hidden one by this much at most
DROP_CROSS_M = 0.015  # a seen block crossing a hidden one by more than this is not there
PUSH_TURN_RAD = np.radians(10.0)  # ... when they lie end to end, turned alike within this
MAX_BLOCKS = 8  # a region holds at most this many blocks
CLOSE_RESIDUAL_M = 0.0008  # two explanations this close (mean residual) are a toss-up
PRUNE_M = 0.0001  # a block the region fits as well without (to this much) is left out
MAX_RESIDUAL_M = 0.012  # an explanation worse than this explains nothing
RESIDUAL_CAP_M = 0.02  # a cell's residual counts at most this much
MIN_EVIDENCE = 0.2  # ... and cells not under a placed block make this share of it
RIDGE_SHARE = 0.2  # ... and its middle rises this share of its slopes above its eaves
PROFILE_M = 0.007  # a peaked top's cells lie this near its slopes on average
RIM_M = 0.003  # a placed block's rim reaches this far past its footprint
# Scores per cell, in tenths (whole numbers: window sums are exact in float32, in any
# order of adding).
ON_TOP, SIDE, CLASH = 10.0, -3.0, -10.0  # on the slot's top; lower (its sides); refuted
COVERED = 4.0  # the score of a footprint cell under a block already placed on it
UNSEEN = -5.0  # the score of a footprint cell the camera should have seen but did not
SCORE_UNIT = 10.0  # a cell that fits, in those tenths
RIVAL_FILL = 0.8  # ... if it fits its window this well
RIVALS = 1  # other first blocks tried for a rival explanation
# The first block is also tried at the ends of the run of windows that tie with its (a
# flat top longer than it) when the run is this many cells long; windows tie when their
# sums fall short of its by less than this share of its cells.
PLATEAU_CELLS = 4
PLATEAU_DROP = 0.05
PLAUSIBLE_SHARE = 0.12  # a shape is tried where its top could fill this share of it
LEFTOVER_MARGIN_M = 0.008  # points this far outside every block placed are left over
LEFT_SHARE = 0.15  # ... and turn the region's grids their way when this share of it


@dataclass(frozen=True)
class Shape:
    """A catalogue block as the camera sees it from above: footprint (x <= y), height
    and whether its top is flat (else a ridge along y, eaves at ``eave``)."""

    type: str
    size: tuple[float, float]
    height: float
    flat: bool = True
    eave: float = 0.0
    on_itself: bool = False  # may stand on a block of its own type
    stands_on: frozenset[str] = frozenset()  # the other types it may stand on (the rules)

    def may_stand_on(self, other: Shape) -> bool:
        return other.type in self.stands_on or (self.on_itself and other.type == self.type)

    def profile(self, local: np.ndarray) -> np.ndarray:
        """Top heights at footprint-local points (N, 2) (x across, y along)."""
        if self.flat:
            return np.full(len(local), self.height)
        across = np.clip(np.abs(local[:, 0]) / (self.size[0] / 2.0), 0.0, 1.0)
        return self.height - (self.height - self.eave) * across


@dataclass(frozen=True)
class Placed:
    """A catalogue block placed: its shape, footprint rectangle in plane coordinates and
    the height of its bottom above the table."""

    shape: Shape
    rectangle: Rectangle
    bottom: float = 0.0

    @property
    def top(self) -> float:
        return self.bottom + self.shape.height


@dataclass(frozen=True)
class Explanation:
    """Blocks that explain a region, with the mean residual (m) of the heights seen."""

    blocks: tuple[Placed, ...]
    residual: float


@dataclass(frozen=True)
class Refusal:
    """A region left as one OBJECT, and why (in plain words)."""

    reason: str
    close: bool = False  # two explanations fit about as well (not: none fits)


class _PerBlock:
    """What was worked out for each block, kept by its identity (the explanations of a
    region share most of their blocks; each is kept with it, so its id stays its own)."""

    def __init__(self):
        self._kept: dict[int, tuple[Placed, object]] = {}

    def of(self, placed: Placed, make: Callable[[], object]):
        kept = self._kept.get(id(placed))
        if kept is None:
            kept = self._kept[id(placed)] = (placed, make())
        return kept[1]


@dataclass(frozen=True)
class _Grid:
    """The region's points binned on a grid turned ``angle`` (max height per cell)."""

    angle: float
    origin: np.ndarray
    heights: np.ndarray  # -inf where no point fell

    def frame(self) -> np.ndarray:
        return self._frame

    @cached_property
    def _frame(self) -> np.ndarray:
        c, s = np.cos(self.angle), np.sin(self.angle)
        return np.array([[c, s], [-s, c]])  # rows: the grid's x and y axes in the plane

    @cached_property
    def centres(self) -> np.ndarray:
        """Each cell's centre (R, C, 2) in the grid's own coordinates."""
        return (np.stack(np.indices(self.heights.shape), -1) + 0.5) * CELL_M + self.origin

    @cached_property
    def plane_centres(self) -> np.ndarray:
        """Each cell's centre (R, C, 2) in plane coordinates."""
        return self.centres @ self._frame

    def around(self, rectangle: Rectangle, reach: float) -> tuple[slice, slice]:
        """The rows and columns of the cells whose centres may lie within ``reach`` of the
        rectangle (a cell more on every side: the rest lie farther). In plain floats: a
        few numpy calls on two values cost more than the cells they save on small grids."""
        (fx0, fx1), (fy0, fy1) = self._frame.tolist()  # the grid's axes in the plane
        (cx, cy), (ax, ay) = rectangle.centre.tolist(), rectangle.axis.tolist()
        half_x, half_y = rectangle.size[0] / 2.0, rectangle.size[1] / 2.0
        spans = []
        for f0, f1, origin, cells in ((fx0, fx1, self.origin[0], self.heights.shape[0]),
                                      (fy0, fy1, self.origin[1], self.heights.shape[1])):
            middle = f0 * cx + f1 * cy  # the centre and the half extent along this axis
            extent = abs(f0 * ax + f1 * ay) * half_x + abs(f1 * ax - f0 * ay) * half_y + reach
            low = math.floor((middle - extent - origin) / CELL_M) - 1
            high = math.ceil((middle + extent - origin) / CELL_M) + 1
            spans.append(slice(min(max(low, 0), cells), min(max(high, 0), cells)))
        return spans[0], spans[1]

    def tops_of(self, placed: Placed) -> tuple[np.ndarray, np.ndarray]:
        """The cells (flat indices) under a block's footprint and the heights of its top
        there, kept: the explanations of one region share most of their blocks."""
        def tops() -> tuple[np.ndarray, np.ndarray]:
            rows, cols = self.around(placed.rectangle, 0.0)
            local = (self.centres[rows, cols] - placed.rectangle.centre) @ _axes(
                placed.rectangle).T
            inside = ((np.abs(local[..., 0]) <= placed.shape.size[0] / 2.0)
                      & (np.abs(local[..., 1]) <= placed.shape.size[1] / 2.0))
            row, col = np.nonzero(inside)
            cells = (row + rows.start) * self.heights.shape[1] + col + cols.start
            return cells, placed.bottom + placed.shape.profile(local[inside])

        return self._tops.of(placed, tops)

    @cached_property
    def _tops(self) -> _PerBlock:
        return _PerBlock()

    def padded(self, pad: int) -> np.ndarray:
        """The heights with ``pad`` empty cells on every side (windows may hang over)."""
        if pad not in self._padded:
            heights = np.full(np.add(self.heights.shape, 2 * pad), -np.inf)
            heights[pad:-pad, pad:-pad] = self.heights
            self._padded[pad] = heights
        return self._padded[pad]

    @cached_property
    def _padded(self) -> dict[int, np.ndarray]:
        return {}


def height_grid(uv: np.ndarray, h: np.ndarray, angle: float, cell: float = CELL_M,
                order: np.ndarray | None = None) -> _Grid:
    """The points binned on a grid turned ``angle``; ``order``: np.argsort(h), if known
    (the grids of one region at several angles sort its points once)."""
    c, s = np.cos(angle), np.sin(angle)
    local = uv @ np.array([[c, -s], [s, c]])
    # Column by column: a reduction along the first axis of (N, 2) is many times slower.
    origin = np.array([local[:, 0].min(), local[:, 1].min()]) - cell
    cells = np.floor((local - origin) / cell).astype(np.int64)
    shape = (int(cells[:, 0].max()) + 2, int(cells[:, 1].max()) + 2)
    grid = np.full(shape, -np.inf)
    order = np.argsort(h) if order is None else order  # later writes win: the highest
    grid[cells[order, 0], cells[order, 1]] = h[order]
    return _Grid(angle, origin, grid)


_ANGLE_EDGES = np.linspace(0.0, np.pi / 2, 91)  # 1° bins, as np.histogram makes them


def edge_angles(grid: _Grid, peaks: int = ANGLE_PEAKS) -> list[float]:
    """The region's strongest edge directions modulo 90° (radians, in [0, π/2)): the
    gradient of its height map (``grid``, unturned), histogrammed in 1° bins weighted by
    strength."""
    heights = np.where(np.isfinite(grid.heights), np.clip(grid.heights, 0.0, 0.2), 0.0)
    gx, gy = ndimage.sobel(heights, 0), ndimage.sobel(heights, 1)
    strength = np.hypot(gx, gy).ravel()
    angle = np.mod(np.arctan2(gy, gx).ravel(), np.pi / 2)
    counts = histogram(histogram_bins(angle, _ANGLE_EDGES), 90, weights=strength)
    smooth = ndimage.convolve1d(counts, np.array([1.0, 2.0, 3.0, 2.0, 1.0]), mode="wrap")
    found: list[float] = []
    for index in np.argsort(-smooth):
        if len(found) == peaks or smooth[index] < PEAK_SHARE * smooth.max():
            break
        if all(min(abs(index - f), 90 - abs(index - f)) > 6 for f in found):
            found.append(int(index))
    return [np.radians(index + 0.5) for index in found]


def _band_angles(uv, h, shapes: list[Shape], levels: list[float]) -> list[float]:
    """The orientation of the points at each flat level and at the region's top (the
    smallest rectangle around them), modulo 90°: one block's top gives its yaw."""
    tops = [*levels, quantile(h, 0.99)]
    angles = []
    for top in sorted(tops, reverse=True):
        band = uv[np.abs(h - top) <= TOP_ABOVE_M]
        rectangle = min_area_rectangle(band) if len(band) >= 3 else None
        if rectangle is not None:
            angles.append(_angle(rectangle))
    return angles


def _distinct(angles: list[float], apart: float = np.radians(3.0)) -> list[float]:
    """The angles (mod 90°) in order, without those within ``apart`` of an earlier one."""
    out: list[float] = []
    for angle in angles:
        if all(min(abs(angle - a), np.pi / 2 - abs(angle - a)) > apart for a in out):
            out.append(angle)
    return out


def _seen_score(heights: np.ndarray, slots: list[_Slot], lowest: float,
                in_view: np.ndarray) -> np.ndarray:
    """Per slot and cell (S, R, C), how well what is seen there fits the slot's block,
    before any block is placed: ON_TOP on its top; 0 where nothing was seen that the
    camera cannot see at this top, or where something taller that could stand on it was
    seen; UNSEEN where the camera would have seen its top (``in_view``, per slot) but saw
    nothing; SIDE lower than its top (its sides, seen at its rim); CLASH where something
    taller that cannot stand on it is seen."""
    top = np.array([slot.top for slot in slots])[:, None, None]
    rise = np.array([0.0 if slot.shape.flat else slot.shape.height - slot.shape.eave
                     for slot in slots])[:, None, None]
    seen = np.isfinite(heights)[None]
    with np.errstate(invalid="ignore"):
        on_top = seen & (heights >= top - rise - TOP_BELOW_M) & (heights <= top + TOP_ABOVE_M)
        taller = seen & (heights > top + TOP_ABOVE_M)
        stands = heights >= top + lowest - TOP_BELOW_M
    score = np.where(on_top, ON_TOP, np.where(seen, SIDE, np.where(in_view, UNSEEN, 0.0)))
    score[taller] = np.where(stands, 0.0, CLASH)[taller]
    return score.astype(np.float32)


def _consistent(seen_score: np.ndarray, slots: list[_Slot], bottoms: np.ndarray,
                tops: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The score of what is seen (``_seen_score``) with the blocks placed: COVERED under
    a placed block that may stand on the slot's block (whose bottom is no lower than its
    top: ``bottoms``/``tops`` are the lowest bottom and highest top of the placed blocks
    over each cell); CLASH where a placed block stands beside it. Also the cells under a
    placed block, per slot."""
    if not np.isfinite(tops[1]).any():  # nothing placed yet
        return seen_score, np.zeros(seen_score.shape, dtype=bool)
    top = np.array([slot.top for slot in slots])[:, None, None]
    height = np.array([slot.shape.height for slot in slots])[:, None, None]
    score = seen_score.copy()
    below, beside = None, None
    for k in (1, 0):  # the rim first: what covers a cell wins over what is beside it
        covered = np.isfinite(tops[k])[None]
        below = covered & (bottoms[k] >= top - TOP_BELOW_M)
        under = covered & (tops[k] <= top - height + TOP_BELOW_M)  # it may stand on them
        beside = covered & ~below & ~under if beside is None else beside
    score[beside] = CLASH
    score[below] = COVERED
    return score, below


def _integrals(score: np.ndarray, pad: int) -> np.ndarray:
    """Summed-area tables of each (R, C) layer of ``score`` padded by ``pad`` zero cells
    on every side (index [k, a, b]: the sum of the padded layer's [:a, :b])."""
    layers, rows, cols = score.shape
    integral = np.zeros((layers, rows + 2 * pad + 1, cols + 2 * pad + 1), dtype=score.dtype)
    inner = score.cumsum(1).cumsum(2)
    integral[:, pad + 1: pad + 1 + rows, pad + 1: pad + 1 + cols] = inner
    integral[:, pad + 1 + rows:, pad + 1: pad + 1 + cols] = inner[:, -1:, :]
    integral[:, :, pad + 1 + cols:] = integral[:, :, pad + cols: pad + cols + 1]
    return integral


def _window_sums(integral: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """Sums over every rows × cols window of each padded score layer (index: the layer,
    then the window's corner)."""
    return (integral[:, rows:, cols:] - integral[:, :-rows, cols:]
            - integral[:, rows:, :-cols] + integral[:, :-rows, :-cols])


@dataclass(frozen=True)
class _Candidate:
    score: float
    placed: Placed
    fill: float  # the share of its window's informative cells that fit it
    window: _Window  # the window it was made from


@dataclass(frozen=True)
class _Slot:
    """A shape with its top at one height (a flat level, or a block's height above one)."""

    shape: Shape
    top: float


class _Shared:
    """What the peelings of one region share: per grid angle, the score of what is seen
    (the camera's view does not change); per grid and set of blocks placed, the best
    windows (peelings from other first blocks, or again with more grids, reach the same
    blocks placed)."""

    def __init__(self):
        self.seen: dict[float, np.ndarray] = {}
        self.windows: dict[tuple, list[_Window]] = {}


def _key(placed: Placed) -> tuple:
    """A placed block by its value (equal blocks cover the same cells)."""
    (x, y), (ax, ay) = placed.rectangle.centre.tolist(), placed.rectangle.axis.tolist()
    return placed.shape.type, placed.bottom, x, y, ax, ay


class _Peeling:
    """The region's grids and what the blocks placed so far cover on each."""

    def __init__(self, grids: list[_Grid], slots: list[_Slot], lowest: float,
                 occluded: Occlusion | None = None, shared: _Shared | None = None):
        self.grids, self.slots, self.lowest = grids, slots, lowest
        self.occluded = occluded
        self._shared = _Shared() if shared is None else shared
        # Per grid: the lowest bottom and highest top of the placed blocks over each cell.
        # [covered, within the rim] per grid.
        self.bottoms = [np.full((2, *g.heights.shape), np.inf) for g in grids]
        self.tops = [np.full((2, *g.heights.shape), -np.inf) for g in grids]
        self.blocks: list[Placed] = []
        self._window_slots: dict[tuple[int, int, bool],
                                 tuple[list[int], list[int] | slice]] | None = None

    def place(self, placed: Placed) -> None:
        self.blocks.append(placed)
        for k in range(len(self.grids)):
            self._cover(k, placed)

    def _cover(self, k: int, placed: Placed) -> None:
        near = self.grids[k].around(placed.rectangle, RIM_M)
        bottoms, tops = self.bottoms[k][:, *near], self.tops[k][:, *near]
        centres = self.grids[k].plane_centres[near]
        local = (centres - placed.rectangle.centre) @ _axes(placed.rectangle).T
        across, along = np.abs(local[..., 0]), np.abs(local[..., 1])
        across -= placed.shape.size[0] / 2.0
        along -= placed.shape.size[1] / 2.0
        reach = np.maximum(across, along)  # a max over the last axis, without its overhead
        # Cells it covers (for what stands on or under it), and those its rim may
        # reach (a window quantised to cells, its sides seen at the rim): no other
        # block beside it lies there.
        for inside, low, high in ((reach <= CELL_M / 2, bottoms[0], tops[0]),
                                  (reach <= RIM_M, bottoms[1], tops[1])):
            low[inside] = np.minimum(low[inside], placed.bottom)
            high[inside] = np.maximum(high[inside], placed.top)

    def add_grid(self, grid: _Grid) -> None:
        """One more orientation, with what the blocks placed so far cover on it."""
        self.grids.append(grid)
        self.bottoms.append(np.full((2, *grid.heights.shape), np.inf))
        self.tops.append(np.full((2, *grid.heights.shape), -np.inf))
        for placed in self.blocks:
            self._cover(len(self.grids) - 1, placed)

    def left_angle(self) -> float | None:
        """The orientation (mod 90°) of the cells seen that no placed block covers, if
        it is none of the grids' (a block turned unlike those placed so far)."""
        grid, tops = self.grids[0], self.tops[0]
        left = np.isfinite(grid.heights) & ~np.isfinite(tops[1])
        rectangle = min_area_rectangle(grid.plane_centres[left]) \
            if left.sum() >= LEFT_CELLS else None
        if rectangle is None:
            return None
        angle = _angle(rectangle)
        known = [g.angle for g in self.grids]
        return None if len(_distinct([*known, angle])) == len(known) else angle

    def left(self) -> int:
        """Cells seen that no placed block covers (the fewest over the grids)."""
        return min(int((np.isfinite(g.heights) & ~np.isfinite(t[1])).sum())
                   for g, t in zip(self.grids, self.tops, strict=True))

    def candidates(self) -> Iterator[_Candidate]:
        """For each grid and slot (both ways round), the window holding most cells that
        fit it (cells under a placed block count COVERED), if it has enough cells not
        under one (MIN_EVIDENCE) and they fit it well enough (MIN_FILL): the best first
        (ties in the order of grids, slots and ways round), each window checked only
        when it is reached (a peeling takes the first)."""
        placed = tuple(sorted(_key(b) for b in self.blocks))
        windows = []
        for k in range(len(self.grids)):
            key = (k, round(self.grids[k].angle, 9), placed)
            if key not in self._shared.windows:
                self._shared.windows[key] = self._best_windows(k)
            windows += self._shared.windows[key]
        for window in sorted(windows, key=lambda w: (-w.score, w.order)):
            candidate = window.candidate
            if candidate is not None:
                yield candidate

    def _best_windows(self, k: int) -> list[_Window]:
        """Grid ``k``'s best window per slot and way round, with the blocks placed."""
        grid, windows = self.grids[k], []
        # A block's window holds at least half of it over the region's grid.
        pad = int(np.ceil(max(max(slot.shape.size) for slot in self.slots) / 2.0 / CELL_M))
        score, below = _consistent(self.seen_score(k), self.slots, self.bottoms[k], self.tops[k])
        evidence = np.zeros((len(self.slots), *(np.add(grid.heights.shape, 2 * pad))),
                            dtype=np.float32)
        evidence[:, pad:-pad, pad:-pad] = np.where(below, 0.0, score)
        integral = _integrals(score, pad)
        for (rows, cols, turned), (layers, within) in self._windows().items():
            # The windows of one footprint, one way round, summed at once.
            sums = _window_sums(integral[within], rows, cols)
            flat = sums.reshape(len(layers), -1)
            best = flat.argmax(axis=1)
            values = flat[np.arange(len(layers)), best].tolist()
            width = sums.shape[2]
            windows += [_Window(values[j], (k, n, turned), grid, self.slots[n],
                                (rows, cols), divmod(corner, width), sums[j], evidence[n], pad)
                        for j, (n, corner) in enumerate(zip(layers, best.tolist(), strict=True))]
        return windows

    def seen_score(self, k: int) -> np.ndarray:
        """``_seen_score`` on grid ``k``, with the cells not seen whose point at each
        slot's lowest top the camera sees (nothing nearer hides it; none without an
        occlusion test). Shared by the peelings of one region (the same slots; the
        camera's view does not change)."""
        key = round(self.grids[k].angle, 9)  # the angle, not the index
        if key not in self._shared.seen:
            grid = self.grids[k]
            tops = [slot.top - (0.0 if slot.shape.flat else slot.shape.height - slot.shape.eave)
                    for slot in self.slots]
            unseen = ~np.isfinite(grid.heights)
            in_view = np.zeros((len(tops), *unseen.shape), dtype=bool)
            if self.occluded is not None and unseen.any():
                uv = grid.plane_centres[unseen]
                distinct = sorted(set(tops))
                hidden = self.occluded(np.tile(uv, (len(distinct), 1)),
                                       np.repeat(distinct, len(uv))).reshape(len(distinct), -1)
                for n, top in enumerate(tops):
                    in_view[n][unseen] = ~hidden[distinct.index(top)]
            self._shared.seen[key] = _seen_score(grid.heights, self.slots, self.lowest,
                                                 in_view)
        return self._shared.seen[key]

    def _windows(self) -> dict[tuple[int, int, bool], tuple[list[int], list[int] | slice]]:
        """The slots by their window in cells (rows, cols, turned): each shape's footprint
        both ways round (once for a square one); with them, the index that picks their
        layers (a slice where they follow each other: a view, not a copy)."""
        if self._window_slots is None:
            groups: dict[tuple[int, int, bool], list[int]] = {}
            for n, slot in enumerate(self.slots):
                square = abs(slot.shape.size[0] - slot.shape.size[1]) < CELL_M
                for turned in (False,) if square else (False, True):
                    across, along = slot.shape.size[::-1] if turned else slot.shape.size
                    key = (max(1, round(across / CELL_M)), max(1, round(along / CELL_M)), turned)
                    groups.setdefault(key, []).append(n)
            self._window_slots = {
                key: (layers, slice(layers[0], layers[-1] + 1)
                      if layers == list(range(layers[0], layers[-1] + 1)) else layers)
                for key, layers in groups.items()}
        return self._window_slots


@dataclass(frozen=True)
class _Window:
    """A slot's best window on one grid (``index``: its corner, padded cells), by its
    summed score, before it is checked."""

    score: float
    order: tuple[int, int, bool]  # grid, slot, turned
    grid: _Grid
    slot: _Slot
    size: tuple[int, int]  # rows, cols
    index: tuple[int, int]
    sums: np.ndarray  # every window's sum on this grid (for the sub-cell peak)
    evidence: np.ndarray  # per cell, its score not under a placed block (padded)
    pad: int

    @cached_property
    def candidate(self) -> _Candidate | None:
        """The window as a block if it is one (and, for a peaked top, if its heights
        rise to a ridge as the shape's do)."""
        (rows, cols), index, slot, grid, turned = self.size, self.index, self.slot, self.grid, \
            self.order[2]
        window = self.evidence[index[0]: index[0] + rows, index[1]: index[1] + cols]
        informative, fill = np.count_nonzero(window), float(window.sum()) / SCORE_UNIT
        if (informative < MIN_EVIDENCE * rows * cols or fill < MIN_FILL * informative
                or not slot.shape.flat and not _ridged(grid, slot, index, rows, cols, self.pad,
                                                       turned)):
            return None
        return _Candidate(self.score, self._placed(np.asarray(index) + _subcell(self.sums, index)),
                          fill / informative, self)

    def _placed(self, corner_cells: np.ndarray) -> Placed:
        """The slot's block in the window whose corner is at these (padded) cells."""
        (rows, cols), slot, grid, turned = self.size, self.slot, self.grid, self.order[2]
        frame = grid.frame()
        corner = (corner_cells - self.pad) * CELL_M + grid.origin
        centre = (corner + np.array([rows, cols]) * CELL_M / 2.0) @ frame
        axis = frame[1] if turned else frame[0]
        rectangle = Rectangle(centre, axis, slot.shape.size)
        return Placed(slot.shape, rectangle, slot.top - slot.shape.height)

    def plateau_ends(self) -> list[Placed]:
        """The blocks at the ends of the run of windows, along each of the grid's axes
        through this one, whose sums tie with its (within PLATEAU_DROP of its cells): a
        flat top longer than the block, as two blocks end to end show where the sensor
        blurs the seam between them."""
        rows, cols = self.size
        drop = PLATEAU_DROP * rows * cols * SCORE_UNIT
        out = []
        for axis in (0, 1):
            line = self.sums[:, self.index[1]] if axis == 0 else self.sums[self.index[0]]
            at = self.index[axis]
            tie = line >= line[at] - drop
            low, high = at, at
            while low > 0 and tie[low - 1]:
                low -= 1
            while high < len(line) - 1 and tie[high + 1]:
                high += 1
            if high - low < PLATEAU_CELLS:
                continue
            for end in {low, high} - {at}:
                corner = np.array(self.index, dtype=float)
                corner[axis] = end
                out.append(self._placed(corner))
        return out


def _ridged(grid: _Grid, slot: _Slot, index, rows: int, cols: int, pad: int,
            turned: bool) -> bool:
    """Whether the window's top cells follow the shape's slopes (within PROFILE_M on
    average, the middle RIDGE_SHARE of the rise above the eaves): a flat top, even at
    mid-slope height, or a rim of sides seen is no roof."""
    window = grid.padded(pad)[index[0]: index[0] + rows, index[1]: index[1] + cols]
    across_cells = cols if turned else rows  # the shape's x (shorter) side
    across = np.abs((np.arange(across_cells) + 0.5) / across_cells * 2.0 - 1.0)
    expected = slot.top - (slot.shape.height - slot.shape.eave) * across
    expected = expected[None, :] if turned else expected[:, None]
    low = slot.top - (slot.shape.height - slot.shape.eave) - TOP_BELOW_M
    with np.errstate(invalid="ignore"):
        on_top = (window >= low) & (window <= slot.top + TOP_ABOVE_M)
    if on_top.sum() == 0:
        return False
    deviation = np.abs(window - expected)[on_top]
    # Its middle rises above its eaves (a flat top at mid-slope height does not).
    across = np.broadcast_to(across[None, :] if turned else across[:, None], window.shape)
    middle, eaves = on_top & (across < 1 / 3), on_top & (across > 2 / 3)
    if not middle.any() or not eaves.any():
        return False
    rise = float(window[middle].mean() - window[eaves].mean())
    return (float(deviation.mean()) <= PROFILE_M
            and rise >= RIDGE_SHARE * (slot.shape.height - slot.shape.eave))


def _subcell(sums: np.ndarray, index) -> np.ndarray:
    """The window's offset (cells, each axis within ±0.5) to the peak of a parabola
    through its sum and its two neighbours' (the cells quantise where a block lies)."""
    offset = np.zeros(2)
    for axis in (0, 1):
        at = list(index)
        if not 0 < at[axis] < sums.shape[axis] - 1:
            continue
        at[axis] -= 1
        before = sums[tuple(at)]
        at[axis] += 2
        after = sums[tuple(at)]
        curve = before - 2.0 * sums[index] + after
        if curve < 0:
            offset[axis] = min(max(0.5 * (before - after) / curve, -0.5), 0.5)  # np.clip
    return offset


def _axes(rectangle: Rectangle) -> np.ndarray:
    """Rows: the rectangle's x (shorter) and y axes."""
    a = rectangle.axis
    return np.array([a, (-a[1], a[0])])


def peel(grids: list[_Grid], slots: list[_Slot], first: Placed | None = None,
         lowest: float = 0.02, occluded: Occlusion | None = None,
         shared: _Shared | None = None, regrid=None) -> list[Placed]:
    """Blocks placed greedily, the window holding most fitting cells first (``first``
    forced), until few cells are left. When no window fits what is left, a grid turned
    to what is left is tried (``regrid(angle)``, EXTRA_ANGLES times at most)."""
    peeling = _Peeling(list(grids), slots, lowest, occluded, shared)
    extra = 0
    while len(peeling.blocks) < MAX_BLOCKS:
        if first is not None and not peeling.blocks:
            choice = first
        else:
            best = next(peeling.candidates(), None)
            angle = None if best is not None or regrid is None or extra == EXTRA_ANGLES \
                else peeling.left_angle()
            if angle is not None:
                extra += 1
                peeling.add_grid(regrid(angle))
                continue
            if best is None:
                break
            choice = best.placed
        peeling.place(choice)
        if peeling.left() < LEFT_CELLS:
            break
    return peeling.blocks


def supported(blocks: list[Placed], tolerance: float = TOP_BELOW_M) -> bool:
    """Whether every block stands on the table or on a block whose top meets its bottom
    and whose footprint holds its centre."""
    return all(_stands(block, blocks, tolerance) for block in blocks)


def _stands(block: Placed, blocks: list[Placed], tolerance: float = TOP_BELOW_M) -> bool:
    """Whether the block stands on the table or on one of the others (its centre over
    the other's footprint, within SUPPORT_SLACK_M: a window placed a few mm off)."""
    return block.bottom <= tolerance or any(
        _stands_on(block, other, tolerance) for other in blocks if other is not block)


def _over(block: Placed, other: Placed) -> bool:
    """Whether the block's centre lies over the other's footprint (within
    SUPPORT_SLACK_M: a window placed a few mm off)."""
    return distance_to_rectangle(block.rectangle.centre[None],
                                 other.rectangle)[0] <= SUPPORT_SLACK_M


def with_hidden(blocks: list[Placed], shapes: list[Shape], uv=None, h=None) -> list[Placed]:
    """The blocks, and under each that stands on nothing seen at a height of whole
    blocks of its own type (a type that may stand on its kind), those blocks (a block
    on an identical one hides it but for its sides); else the one stack of fewest
    hidden blocks (``hidden_stacks``) filling the height down to a block seen under its
    centre, or to the table, under its centre. With the region's points (``uv``, ``h``),
    a block hidden between two seen is slid to its sides seen."""
    out, between = list(blocks), []
    for block in sorted(blocks, key=lambda b: -b.bottom):
        if _stands(block, out):  # this block alone: another may stand on nothing yet
            continue
        count = block.bottom / block.shape.height
        if (block.shape.on_itself and round(count) >= 1
                and abs(count - round(count)) * block.shape.height <= TOP_BELOW_M / 2):
            out += [Placed(block.shape, block.rectangle, k * block.shape.height)
                    for k in range(round(count))]
            continue
        # Else the one stack of fewest flat blocks that it may stand on, making up the
        # height between it and a block seen under its centre, or the table (a cube on
        # two bases hides the upper base but for its rim; a roof off the centre of a
        # cube on a base hides the cube's top), under its centre.
        below = [b for b in out if b is not block and b.top < block.bottom - TOP_BELOW_M
                 and _over(block, b)]
        ground = max(below, key=lambda b: b.top, default=None)
        floor = 0.0 if ground is None else ground.top
        fits = [stack for stack in hidden_stacks(shapes, block.shape)
                if abs(sum(s.height for s in stack) - (block.bottom - floor)) <= TOP_BELOW_M / 2
                and (ground is None or stack[0].may_stand_on(ground.shape))]
        fewest = [stack for stack in fits if len(stack) == min(map(len, fits))]
        if len(fewest) == 1:
            for shape in fewest[0]:
                hidden = Placed(shape, Rectangle(block.rectangle.centre, block.rectangle.axis,
                                                 shape.size), floor)
                # A block of its kind placed where it would be, its centre by the upper
                # block's footprint, is its end seen (a BASE's end beside the ROOF on it,
                # explained as a BASE turned across): it is this one, slid to its sides
                # like one hidden between two seen.
                ends = [b for b in out if b.shape == shape and abs(b.bottom - floor)
                        <= TOP_BELOW_M and _clash(b, hidden) and distance_to_rectangle(
                            b.rectangle.centre[None], block.rectangle)[0] <= END_REACH_M]
                out = [b for b in out if not any(b is e for e in ends)]
                if ground is not None or ends:
                    between.append(hidden)
                out.append(hidden)
                floor += shape.height
    if uv is None:
        return out
    # Each block hidden between two seen is slid to its sides once every block is placed
    # (not to the sides of a neighbour's hidden block, placed after it). One under a block
    # down to the table is not: it is seen by its rim, and its rim is what placed it.
    slid = list(out)
    for k, placed in enumerate(out):
        if any(placed is b for b in between):
            slid[k] = _slid_to_its_sides(placed, slid, uv, h)
    return slid


def _pushed_off_hidden(blocks: list[Placed], hidden: list[Placed]) -> list[Placed]:
    """The blocks, each hidden one under square blocks alone turned a quarter if that
    crosses less into the seen blocks beside it (a square top says nothing of the way it
    is turned), then each seen block that takes the space of a hidden one of its kind end
    to end with it (what stands on the hidden one pins it down) pushed off it along its
    length: a BASE whose top the ROOF on it hides but for its ends, its window slid onto
    the end of the BASE hidden under the CUBE beside it. A push is PUSH_MAX_M at most,
    and only where the block then clashes with no other and what stands on it still
    does."""
    out = list(blocks)
    seen = [b for b in out if not any(b is h for h in hidden)]
    for k, block in enumerate(out):
        if any(block is h for h in hidden):
            turned = _turned_if_freer(block, out, seen)
            hidden = [turned if h is block else h for h in hidden]
            out[k] = turned
    for k, block in enumerate(out):
        if any(block is h for h in hidden):
            continue
        for pinned in hidden:
            if abs(pinned.bottom - block.bottom) > TOP_BELOW_M or not _clash(block, pinned):
                continue
            moved = _pushed_along(block, pinned)
            others = [b for b in out if b is not block]
            if (moved is not None and not any(_clash(moved, b) for b in others)
                    and all(_over(b, moved) for b in others if _stands_on(b, block))):
                out[k] = block = moved
    return out


def _without_blocks_in_hidden_ones(blocks: list[Placed], hidden: list[Placed]) -> list[Placed]:
    """The blocks without each seen one that nothing stands on and that crosses a hidden
    one by more than DROP_CROSS_M, however that one is turned if a square top leaves
    its turn open: what stands on the hidden block pins it down, so nothing else is
    there (a BASE seen in the gap between two stacks, at the foot of both)."""
    def crossed(block: Placed, pinned: Placed) -> float:
        turns = [pinned, _quarter_turned(pinned)] if _turnable(pinned, blocks) else [pinned]
        return min(crossing(block.rectangle, t.rectangle) for t in turns)

    return [b for b in blocks if any(b is h for h in hidden)
            or any(_stands_on(o, b) for o in blocks if o is not b)
            or not any(_clash(b, h) and crossed(b, h) > DROP_CROSS_M for h in hidden)]


def _quarter_turned(block: Placed) -> Placed:
    axis = block.rectangle.axis
    return Placed(block.shape, Rectangle(block.rectangle.centre, np.array([-axis[1], axis[0]]),
                                         block.shape.size), block.bottom)


def _turnable(hidden: Placed, blocks: list[Placed]) -> bool:
    """Whether a hidden block stands under square blocks alone (its turn is open)."""
    on_it = [b for b in blocks if _stands_on(b, hidden)]
    size = hidden.shape.size
    return bool(on_it) and abs(size[0] - size[1]) >= CELL_M and all(
        abs(b.shape.size[0] - b.shape.size[1]) < CELL_M for b in on_it)


def _turned_if_freer(hidden: Placed, blocks: list[Placed], seen: list[Placed]) -> Placed:
    """A hidden block under square blocks alone, turned a quarter if it then crosses
    less into the seen blocks at its level."""
    if not _turnable(hidden, blocks):
        return hidden
    turned = _quarter_turned(hidden)
    level = [b for b in seen if abs(b.bottom - hidden.bottom) <= TOP_BELOW_M]

    def crossed(block: Placed) -> float:
        return sum(crossing(block.rectangle, b.rectangle) for b in level)

    return turned if crossed(turned) < crossed(hidden) else hidden


def _pushed_along(block: Placed, pinned: Placed) -> Placed | None:
    """The block slid along its length, away from ``pinned``, until they no longer cross,
    if they lie end to end (of one kind, turned alike within PUSH_TURN_RAD, their centres
    less than half their width apart across); None if not, or if that is more than
    PUSH_MAX_M."""
    along = np.array([-block.rectangle.axis[1], block.rectangle.axis[0]])
    apart = pinned.rectangle.centre - block.rectangle.centre
    if (pinned.shape != block.shape
            or abs(float(block.rectangle.axis @ pinned.rectangle.axis)) < np.cos(PUSH_TURN_RAD)
            or abs(float(apart @ block.rectangle.axis)) > block.shape.size[0] / 2.0):
        return None
    mine, theirs = corners(block.rectangle) @ along, corners(pinned.rectangle) @ along
    away = (block.rectangle.centre - pinned.rectangle.centre) @ along >= 0
    shift = theirs.max() - mine.min() if away else theirs.min() - mine.max()
    if abs(shift) > PUSH_MAX_M:
        return None
    return Placed(block.shape, Rectangle(block.rectangle.centre + shift * along,
                                         block.rectangle.axis, block.shape.size), block.bottom)


def _clashing(blocks) -> bool:
    """Whether two of the blocks take the same space (``_clash``). Pairs whose centres
    lie farther apart than their half diagonals together cannot cross: they are passed
    over in plain floats (most pairs of a crowded region)."""
    discs = [(*b.rectangle.centre.tolist(), math.hypot(*b.shape.size) / 2.0) for b in blocks]
    return any(math.hypot(discs[k][0] - discs[j][0], discs[k][1] - discs[j][1])
               < discs[k][2] + discs[j][2] and _clash(blocks[k], blocks[j])
               for k in range(len(blocks)) for j in range(k + 1, len(blocks)))


def _clash(a: Placed, b: Placed) -> bool:
    """Whether two blocks take the same space: heights overlapping, and footprints
    crossing by more than RIM_M."""
    return (min(a.top, b.top) - max(a.bottom, b.bottom) > TOP_BELOW_M
            and crossing(a.rectangle, b.rectangle) > RIM_M)


SIDE_POINTS = 20  # a hidden block is slid to its sides seen when this many points show them
SIDE_STEP_M = 0.004  # the slide is searched on this grid, then 1 mm around the best
SIDE_SAMPLE = 100  # ... against this many of the side points at most
SIDE_CAP_M = 0.01
SIDE_SLIDE_M = 0.025  # ... by this much at most along each of its axes
SIDE_FIT_M = 0.0015  # ... when its sides then lie this near its edges (mean) at most


def _slid_to_its_sides(hidden: Placed, placed: list[Placed], uv, h) -> Placed:
    """A block hidden under another, slid (its centre staying under the other's) so that
    its footprint's edges meet the points seen at its height that no other block
    explains: its sides (a CUBE under a ROOF 2 cm off its centre shows its front face)."""
    band = (h > hidden.bottom + TOP_BELOW_M) & (h < hidden.top - TOP_BELOW_M)
    for other in placed:
        if (other is not hidden and other.bottom < hidden.top - TOP_BELOW_M
                and other.top > hidden.bottom + TOP_BELOW_M):
            band &= distance_to_rectangle(uv, other.rectangle) > RIM_M
    if band.sum() < SIDE_POINTS:
        return hidden
    # Turned as what stands on it, or as its sides seen (a BASE turned under a CUBE).
    axes = [hidden.rectangle.axis]
    sides = min_area_rectangle(uv[band])
    if sides is not None:
        axes.append(sides.axis)
    best = min((_side_fit(hidden, axis, uv[band]) for axis in axes), key=lambda f: f[0])
    if best[0] > SIDE_FIT_M:  # what is seen at its height is not its sides alone
        return hidden
    return Placed(hidden.shape, Rectangle(best[1], best[2], hidden.shape.size), hidden.bottom)


def _side_fit(hidden: Placed, axis: np.ndarray, points: np.ndarray):
    """(cost, centre, axis) of the hidden block turned to ``axis``, its centre slid (on a
    grid, up to SIDE_SLIDE_M, the upper block's centre kept inside it) so that the
    points lie on its edges."""
    frame = np.array([axis, (-axis[1], axis[0])])
    points = points[:: max(1, len(points) // SIDE_SAMPLE)]
    local = (points - hidden.rectangle.centre) @ frame.T
    half = np.asarray(hidden.shape.size) / 2.0
    reach = np.minimum(half, SIDE_SLIDE_M)
    coarse = _grid(-reach, reach, SIDE_STEP_M)
    cost = _side_cost(local, half, coarse)
    best = coarse[int(np.argmin(cost))]
    fine = _grid(np.maximum(best - SIDE_STEP_M, -reach), np.minimum(best + SIDE_STEP_M, reach),
                 0.001)
    fine_cost = _side_cost(local, half, fine)
    k = int(np.argmin(fine_cost))
    return float(fine_cost[k]), hidden.rectangle.centre + fine[k] @ frame, axis


def _grid(low, high, step: float) -> np.ndarray:
    axes = [np.arange(low[k], high[k] + 1e-9, step) for k in (0, 1)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 2)


def _side_cost(local: np.ndarray, half: np.ndarray, shifts: np.ndarray) -> np.ndarray:
    """Per shift, the mean distance (capped) of the points to the shifted footprint's
    edges, inside or out (a hair more for a longer shift: the least shift wins ties)."""
    moved = np.abs(local[None, :, :] - shifts[:, None, :])  # (S, N, 2)
    outside = np.linalg.norm(np.maximum(moved - half, 0.0), axis=-1)
    inside = np.min(half - moved, axis=-1)
    off_edge = np.where(outside > 0, outside, np.maximum(inside, 0.0))
    return np.minimum(off_edge, SIDE_CAP_M).mean(axis=1) + 1e-6 * np.linalg.norm(shifts, axis=1)


def hidden_stacks(shapes: list[Shape], on_top: Shape | None = None) -> list[tuple[Shape, ...]]:
    """Stacks (lowest first) of one to MAX_HIDDEN flat blocks that could stand hidden
    under a block: any one flat block, or blocks that stand on their own kind (BASE,
    CUBE: the blocks towers are built of) each on one it may stand on; ``on_top`` (if
    given) may stand on the highest. A shape without rules (``stands_on`` empty) stacks
    on its own kind only."""
    flat = [s for s in shapes if s.flat]
    builders = [s for s in flat if s.on_itself]
    stacks = [(s,) for s in flat]
    grown = [(s,) for s in builders]
    for _ in range(MAX_HIDDEN - 1):
        grown = [(*stack, s) for stack in grown for s in builders if s.may_stand_on(stack[-1])]
        stacks += grown
    if on_top is None or not on_top.stands_on:
        return stacks
    return [stack for stack in stacks if on_top.may_stand_on(stack[-1])]


def residual(grid: _Grid, blocks, occluded: Occlusion | None) -> float:
    """Mean over the region's cells (``grid``, unturned) of |height seen − height the
    blocks predict| (capped), with each footprint cell the camera should have seen but
    did not counted in full."""
    seen = np.isfinite(grid.heights).ravel()
    predicted = np.full(len(seen), -np.inf)
    for placed in blocks:
        inside, tops = grid.tops_of(placed)
        predicted[inside] = np.maximum(predicted[inside], tops)
    observed = grid.heights.ravel()
    placed_over = np.isfinite(predicted)
    # What np.nanmean does, without its copies: the errors summed (0 where no cell
    # counts), over the cells that count.
    errors = np.zeros(len(seen))
    both = seen & placed_over
    errors[both] = np.minimum(np.abs(observed[both] - predicted[both]), RESIDUAL_CAP_M)
    errors[seen & ~placed_over] = RESIDUAL_CAP_M
    missing = placed_over & ~seen
    if occluded is not None and missing.any():
        hidden = occluded(grid.centres.reshape(-1, 2)[missing], predicted[missing])
        missing[np.flatnonzero(missing)[hidden]] = False
    else:
        missing[:] = False
    errors[missing] = RESIDUAL_CAP_M
    return float(errors.sum() / (np.count_nonzero(seen) + np.count_nonzero(missing)))


def explain_region(uv, h, shapes: list[Shape], levels: list[float],
                   occluded: Occlusion | None = None, leftovers: bool = True,
                   levels_of: LevelsOf | None = None):
    """The blocks that explain a region best, or a Refusal saying why none is chosen.

    ``levels`` are the heights of the flat tops seen in it. Explanations are peeled from
    the best window and from the best windows of other types (RIVALS); of those whose
    blocks all stand on something, the least residual wins, unless one with other types
    comes within CLOSE_RESIDUAL_M of it. With ``leftovers``, each patch of points an
    explanation leaves outside its blocks is explained alone and its blocks added; when
    those are turned unlike every grid (a block turned unlike the rest, which the
    peeling covered with a block turned as the others), the region is peeled again
    with their orientations too, and each explanation keeps the better of its two."""
    order = np.argsort(h)
    unturned = height_grid(uv, h, 0.0, order=order)
    angles = _distinct([*_band_angles(uv, h, shapes, levels), *edge_angles(unturned)])
    grids = [height_grid(uv, h, angle, order=order) for angle in angles[:MAX_ANGLES]]
    slots = _slots(grids[0], shapes, levels)
    if not slots:
        return Refusal("no known block's top is seen in it")
    region = _Region(uv, h, order, unturned, shapes, levels, slots, occluded, levels_of)
    found = region.explanations(grids, leftovers)
    known = [g.angle for g in grids]
    turned = _distinct([*known, *(_angle(b.rectangle) for blocks in found for b in blocks),
                        *(a for blocks in found if (a := region.left_angle(blocks)) is not None)])
    residuals: dict[int, float] = {}  # by the identity of each list of blocks (all kept)

    def fit(blocks: list[Placed]) -> float:
        if id(blocks) not in residuals:
            residuals[id(blocks)] = residual(unturned, blocks, occluded)
        return residuals[id(blocks)]

    if leftovers and len(turned) > len(known):
        again = region.explanations(grids + [region.grid(a) for a in turned[len(known):]],
                                    leftovers)
        found = [min((b for b in pair if b), default=pair[0],
                     key=lambda b: (not supported(b), fit(b)))
                 for pair in zip(found, again, strict=False)] + found[len(again):]
    explained = sorted((Explanation(tuple(b), fit(b)) for b in found if b and supported(b)),
                       key=lambda e: e.residual)
    # Two blocks cannot take one space: where some explanations have none that do, the
    # others are no explanations (a BASE hidden under a CUBE across the BASE seen).
    explained = [e for e in explained if not _clashing(e.blocks)] or explained
    if not explained:
        return Refusal("what it stands on cannot be made out" if found
                       else "no known block fits its shape")
    best = _pruned(explained[0], unturned, occluded)
    if best.residual > MAX_RESIDUAL_M:
        return Refusal(f"no set of known blocks fits its shape (best off by "
                       f"{best.residual * 1000:.1f} mm)")
    kinds = _kinds(best.blocks)
    rival = next((e for e in explained[1:] if _kinds(e.blocks) != kinds), None)
    if rival is not None and rival.residual - best.residual < CLOSE_RESIDUAL_M:
        return Refusal(f"it could be {_describe(best.blocks)} or {_describe(rival.blocks)}",
                       close=True)
    return best


def _pruned(explanation: Explanation, grid: _Grid, occluded: Occlusion | None) -> Explanation:
    """The explanation without each block nothing stands on that explains next to
    nothing: the region fits as well without it (within PRUNE_M of the residual)."""
    blocks = list(explanation.blocks)
    for block in sorted(explanation.blocks, key=lambda b: -b.bottom):
        if any(_stands_on(other, block) for other in blocks if other is not block):
            continue
        rest = [b for b in blocks if b is not block]
        if rest and supported(rest) and residual(grid, rest, occluded) <= (
                explanation.residual + PRUNE_M):
            blocks = rest
    if len(blocks) == len(explanation.blocks):
        return explanation
    return Explanation(tuple(blocks), residual(grid, blocks, occluded))


def _stands_on(block: Placed, under: Placed, tolerance: float = TOP_BELOW_M) -> bool:
    """Whether the block stands on ``under``: its bottom at the other's top, its centre
    over the other's footprint (``_over``)."""
    return abs(under.top - block.bottom) <= tolerance and _over(block, under)


def _angle(rectangle: Rectangle) -> float:
    """A rectangle's orientation modulo 90° (radians)."""
    return float(np.mod(np.arctan2(rectangle.axis[1], rectangle.axis[0]), np.pi / 2))


@dataclass(frozen=True)
class _Region:
    """A region's points and what may explain them (its slots on the first grid)."""

    uv: np.ndarray
    h: np.ndarray
    order: np.ndarray  # np.argsort(h)
    unturned: _Grid  # its points on a grid along the plane's axes (for residuals)
    shapes: list[Shape]
    levels: list[float]
    slots: list[_Slot]
    occluded: Occlusion | None
    levels_of: LevelsOf | None = None

    def explanations(self, grids: list[_Grid], leftovers: bool) -> list[list[Placed]]:
        """Blocks peeled on these grids from the best window and from the best windows
        of other types (RIVALS), with the blocks hidden under them (and, with
        ``leftovers``, those of the points left outside them)."""
        shapes, occluded = self.shapes, self.occluded
        lowest = min(shape.height for shape in shapes)
        first = _Peeling(grids, self.slots, lowest, occluded, self._shared).candidates()
        starts, types, ends = [], set(), []
        for candidate in first:
            if len(starts) > RIVALS:
                break
            if candidate.placed.shape.type not in types and (
                    not starts or candidate.fill >= RIVAL_FILL):
                if not starts:
                    ends = candidate.window.plateau_ends()
                starts.append(candidate.placed)
                types.add(candidate.placed.shape.type)
        starts += ends

        found = [self._unclashed(peel(grids, self.slots, start, lowest, occluded, self._shared,
                                      self.grid))
                 for start in starts]
        if leftovers:
            found = [self._with_leftovers(blocks) for blocks in found]
        return found

    def grid(self, angle: float) -> _Grid:
        return height_grid(self.uv, self.h, angle, order=self.order)

    def _unclashed(self, peeled: list[Placed]) -> list[Placed]:
        """The blocks peeled with those hidden under them, without a block seen where a
        hidden one is (``_without_blocks_in_hidden_ones``); or, if it fits the region
        better (supported first, then the residual), with each seen block pushed off
        the hidden ones it takes the space of (``_pushed_off_hidden``). Where two blocks
        then take one space, without the seen blocks nothing stands on that take a
        hidden one's (``_without_seen_in_hidden``), if that is supported and has none."""
        blocks = with_hidden(peeled, self.shapes, self.uv, self.h)
        hidden = [b for b in blocks if not any(b is p for p in peeled)]
        blocks = _without_blocks_in_hidden_ones(blocks, hidden)
        pushed = _pushed_off_hidden(blocks, hidden)
        if not all(a is b for a, b in zip(pushed, blocks, strict=True)):
            blocks = min((blocks, pushed), key=lambda b: (
                not supported(b), residual(self.unturned, b, self.occluded)))
        if not _clashing(blocks):
            return blocks
        apart = self._without_seen_in_hidden(peeled, blocks, hidden)
        return apart if supported(apart) and not _clashing(apart) else blocks

    def _without_seen_in_hidden(self, peeled: list[Placed], blocks: list[Placed],
                                hidden: list[Placed]) -> list[Placed]:
        """The blocks again from those peeled without each seen one that nothing stands on,
        that stands on hidden blocks alone and that takes the space of a hidden one: what
        stands on the hidden one pins it down, while nothing seen holds the seen one up
        (a CUBE's window laid over its top's rim seen past the ROOF on it, 5 cm off the
        cube, hidden under the roof, and a BASE hidden under that window)."""
        def afloat(block: Placed) -> bool:
            return block.bottom > TOP_BELOW_M and not any(
                _stands_on(block, o) for o in peeled if o is not block)

        kept = [b for b in peeled if not afloat(b)
                or any(_stands_on(o, b) for o in blocks if o is not b)
                or not any(_clash(b, h) for h in hidden)]
        return with_hidden(kept, self.shapes, self.uv, self.h)


    def left_angle(self, blocks: list[Placed]) -> float | None:
        """The orientation of the points outside every block (LEFTOVER_MARGIN_M), if
        they are a good share of the region (LEFT_SHARE: the ends of two blocks a block
        turned unlike them covers the middle of, left unexplained)."""
        outside = self.left_over(blocks)
        rectangle = (min_area_rectangle(self.uv[outside])
                     if outside.sum() >= LEFT_SHARE * len(self.uv) else None)
        return None if rectangle is None else _angle(rectangle)

    def left_over(self, blocks: list[Placed]) -> np.ndarray:
        """Which points lie outside every block's footprint (by LEFTOVER_MARGIN_M)."""
        outside = np.ones(len(self.uv), dtype=bool)
        for placed in blocks:
            outside &= self._outside(placed)
        return outside

    def _outside(self, placed: Placed) -> np.ndarray:
        """The points outside one block's footprint (by LEFTOVER_MARGIN_M), kept: the
        explanations of one region share most of their blocks."""
        return self._outside_of.of(placed, lambda: distance_to_rectangle(
            self.uv, placed.rectangle) > LEFTOVER_MARGIN_M)

    @cached_property
    def _outside_of(self) -> _PerBlock:
        return _PerBlock()

    @cached_property
    def _shared(self) -> _Shared:
        return _Shared()

    def _with_leftovers(self, blocks: list[Placed]) -> list[Placed]:
        """The blocks, and those that explain each patch of the region's points left
        outside every block's footprint (a block partly hidden, or turned unlike the
        rest, that the peeling of the whole region stopped short of), explained alone:
        with the region's flat levels and, by ``levels_of``, its own (under a noisy
        sensor the tops of a region of many blocks blur into each other; a patch's alone
        stand out)."""
        if not blocks:
            return blocks
        uv, h = self.uv, self.h
        outside = self.left_over(blocks)
        if outside.sum() < LEFT_CELLS:
            return blocks
        grid = height_grid(uv[outside], h[outside], 0.0)  # unturned: cells straight from uv
        labels, count = ndimage.label(np.isfinite(grid.heights), structure=np.ones((3, 3)))
        cells = np.floor((uv[outside] - grid.origin) / CELL_M).astype(np.int64)
        point_labels = labels[cells[:, 0], cells[:, 1]]
        sizes = np.bincount(labels.ravel(), minlength=count + 1)
        out = list(blocks)
        for label in range(1, count + 1):
            if sizes[label] < LEFT_CELLS:
                continue
            patch = np.flatnonzero(outside)[point_labels == label]
            own = self.levels if self.levels_of is None else with_levels(
                self.levels, self.levels_of(uv[patch], h[patch]))
            verdict = explain_region(uv[patch], h[patch], self.shapes, own, self.occluded,
                                     leftovers=False)
            if isinstance(verdict, Explanation):
                out += verdict.blocks
        return out

def _kinds(blocks) -> list[str]:
    return sorted(b.shape.type for b in blocks)


def _slots(grid: _Grid, shapes: list[Shape], levels: list[float]) -> list[_Slot]:
    """Where each shape's top may be: its height above the table, above a flat level, or
    (a type that stands on its own kind) above hidden blocks of its type; only where the
    region shows enough cells at that top or above it."""
    out = []
    seen = grid.heights[np.isfinite(grid.heights)]
    highest = float(seen.max()) + TOP_ABOVE_M
    # What hidden blocks may make up under a block: one or a small stack (the rules').
    known = sorted({round(sum(s.height for s in stack), 4) for stack in hidden_stacks(shapes)
                    if len(stack) > 1 or stack[0].on_itself})
    tops = [*levels, quantile(seen, 0.98)]
    # What stands at a level (or at the top) may stand on one hidden block of any type.
    hidden = {top - shape.height for top in tops for shape in shapes
              if any(abs(top - shape.height - k) <= TOP_BELOW_M / 2 for k in known)}
    for shape in shapes:
        bottoms = {0.0, *levels, *hidden}
        if shape.on_itself:
            bottoms |= {k * shape.height for k in range(1, int(highest / shape.height))}
        cells = shape.size[0] * shape.size[1] / CELL_M**2
        for top in sorted({round(shape.height + bottom, 3) for bottom in bottoms}):
            if top > highest:
                continue
            low = top - shape.height + (shape.height if shape.flat else shape.eave)
            at_top = (seen >= low - TOP_BELOW_M) & (seen <= top + TOP_ABOVE_M)
            if at_top.sum() >= PLAUSIBLE_SHARE * cells:
                out.append(_Slot(shape, top))
    return out


def with_levels(levels: list[float], more: list[float]) -> list[float]:
    """The levels, and those of ``more`` that are none of them (TOP_BELOW_M apart)."""
    return sorted([*levels, *(m for m in more
                              if all(abs(m - level) > TOP_BELOW_M for level in levels))])


def _describe(blocks) -> str:
    return " and ".join(sorted(b.shape.type.upper() for b in blocks))
