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
region is refused (the caller reports one OBJECT, saying why) rather than guessed.

Plain numpy/scipy; no Drake.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from iropro_drake.perception.segmentation.config import Occlusion
from iropro_drake.perception.segmentation.rectangles import Rectangle

CELL_M = 0.004  # the height map's cell
TOP_BELOW_M = 0.006  # a flat top's cells lie this far below its height at most
TOP_ABOVE_M = 0.005  # ... and this far above it
MIN_FILL = 0.6  # a window is a block when its consistent cells fill this share of it
LEFT_CELLS = 24  # peeling stops when fewer cells than this are left unexplained
ANGLE_PEAKS = 3  # orientations tried (strongest gradient directions) at most
PEAK_SHARE = 0.35  # ... each at least this share of the strongest one
MAX_BLOCKS = 4  # a region holds at most this many blocks
CLOSE_RESIDUAL_M = 0.0008  # two explanations this close (mean residual) are a toss-up
MAX_RESIDUAL_M = 0.012  # an explanation worse than this explains nothing
RESIDUAL_CAP_M = 0.02  # a cell's residual counts at most this much
RIVALS = 1  # other first blocks tried for a rival explanation
PLAUSIBLE_SHARE = 0.5  # a shape is tried where its top could fill this share of it


@dataclass(frozen=True)
class Shape:
    """A catalogue block as the camera sees it from above: footprint (x <= y), height
    and whether its top is flat (else a ridge along y, eaves at ``eave``)."""

    type: str
    size: tuple[float, float]
    height: float
    flat: bool = True
    eave: float = 0.0

    def profile(self, local: np.ndarray) -> np.ndarray:
        """Top heights at footprint-local points (N, 2) (x across, y along)."""
        if self.flat:
            return np.full(len(local), self.height)
        across = np.clip(np.abs(local[:, 0]) / (self.size[0] / 2.0), 0.0, 1.0)
        return self.height - (self.height - self.eave) * across


@dataclass(frozen=True)
class Placed:
    """A catalogue block placed: its shape and footprint rectangle in plane coordinates."""

    shape: Shape
    rectangle: Rectangle


@dataclass(frozen=True)
class Explanation:
    """Blocks that explain a region, with the mean residual (m) of the heights seen."""

    blocks: tuple[Placed, ...]
    residual: float


@dataclass(frozen=True)
class Refusal:
    """A region left as one OBJECT, and why (in plain words)."""

    reason: str


@dataclass(frozen=True)
class _Grid:
    """The region's points binned on a grid turned ``angle`` (max height per cell)."""

    angle: float
    origin: np.ndarray
    heights: np.ndarray  # -inf where no point fell

    def frame(self) -> np.ndarray:
        c, s = np.cos(self.angle), np.sin(self.angle)
        return np.array([[c, s], [-s, c]])  # rows: the grid's x and y axes in the plane


def height_grid(uv: np.ndarray, h: np.ndarray, angle: float, cell: float = CELL_M) -> _Grid:
    c, s = np.cos(angle), np.sin(angle)
    local = uv @ np.array([[c, -s], [s, c]])
    origin = local.min(axis=0) - cell
    cells = np.floor((local - origin) / cell).astype(np.int64)
    shape = tuple(cells.max(axis=0) + 2)
    grid = np.full(shape, -np.inf)
    order = np.argsort(h)  # later writes win: each cell keeps its highest point
    grid[cells[order, 0], cells[order, 1]] = h[order]
    return _Grid(angle, origin, grid)


def edge_angles(uv: np.ndarray, h: np.ndarray, peaks: int = ANGLE_PEAKS) -> list[float]:
    """The region's strongest edge directions modulo 90° (radians, in [0, π/2)): the
    gradient of its height map, histogrammed in 1° bins weighted by strength."""
    grid = height_grid(uv, h, 0.0)
    heights = np.where(np.isfinite(grid.heights), np.clip(grid.heights, 0.0, 0.06), 0.0)
    gx, gy = ndimage.sobel(heights, 0), ndimage.sobel(heights, 1)
    strength = np.hypot(gx, gy).ravel()
    angle = np.mod(np.arctan2(gy, gx).ravel(), np.pi / 2)
    counts, _ = np.histogram(angle, bins=90, range=(0, np.pi / 2), weights=strength)
    smooth = ndimage.convolve1d(counts, np.array([1.0, 2.0, 3.0, 2.0, 1.0]), mode="wrap")
    found: list[float] = []
    for index in np.argsort(-smooth):
        if len(found) == peaks or smooth[index] < PEAK_SHARE * smooth.max():
            break
        if all(min(abs(index - f), 90 - abs(index - f)) > 6 for f in found):
            found.append(int(index))
    return [np.radians(index + 0.5) for index in found]


def _consistent(heights: np.ndarray, shape: Shape) -> np.ndarray:
    """+1 where a cell may be on the shape's top, -1 where it cannot lie in its
    footprint (something taller, or lower than any of its top but above the table),
    0 where nothing was seen."""
    seen = np.isfinite(heights)
    low = (shape.height if shape.flat else shape.eave) - TOP_BELOW_M
    top = seen & (heights >= low) & (heights <= shape.height + TOP_ABOVE_M)
    score = np.where(top, 1.0, np.where(seen, -1.0, 0.0))
    # A block's sides are seen at its footprint's rim, below its top: a mild cost only.
    score[seen & (heights < low)] = -0.3
    return score


def _integral(score: np.ndarray, pad: int) -> np.ndarray:
    """Summed-area table of ``score`` padded by ``pad`` zero cells on every side."""
    rows, cols = score.shape
    integral = np.zeros((rows + 2 * pad + 1, cols + 2 * pad + 1))
    integral[pad + 1: pad + 1 + rows, pad + 1: pad + 1 + cols] = score.cumsum(0).cumsum(1)
    integral[pad + 1 + rows:, pad + 1: pad + 1 + cols] = integral[pad + rows, pad + 1: pad + 1 + cols]
    integral[:, pad + 1 + cols:] = integral[:, pad + cols: pad + cols + 1]
    return integral


def _window_sums(integral: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """Sums over every rows × cols window of the padded score (index: its corner)."""
    return (integral[rows:, cols:] - integral[:-rows, cols:]
            - integral[rows:, :-cols] + integral[:-rows, :-cols])


@dataclass(frozen=True)
class _Candidate:
    score: float
    placed: Placed


def _best_windows(grids: list[_Grid], taken: list[np.ndarray], shapes: list[Shape]):
    """For each grid and shape (both ways round), the window holding most consistent
    cells, cells already explained (``taken``, per grid) counting against it."""
    out = []
    pad = max(round(max(shape.size) / CELL_M) for shape in shapes)
    for grid, used in zip(grids, taken, strict=True):
        frame = grid.frame()
        for shape in shapes:
            score = _consistent(grid.heights, shape)
            score[used] = -1.0
            integral = _integral(score, pad)
            for turned in (False, True):
                w, l = shape.size[::-1] if turned else shape.size
                rows, cols = max(1, round(w / CELL_M)), max(1, round(l / CELL_M))
                sums = _window_sums(integral, rows, cols)
                index = np.unravel_index(int(np.argmax(sums)), sums.shape)
                if sums[index] < MIN_FILL * rows * cols:
                    continue
                corner = (np.asarray(index) - pad) * CELL_M + grid.origin
                centre = (corner + np.array([rows, cols]) * CELL_M / 2.0) @ frame
                axis = frame[1] if turned else frame[0]
                out.append(_Candidate(float(sums[index]),
                                      Placed(shape, Rectangle(centre, axis, shape.size))))
    return out


def _mark(grids: list[_Grid], taken: list[np.ndarray], placed: Placed, grow: float) -> None:
    """Marks the cells of each grid inside the placed footprint (grown by ``grow``)."""
    for grid, used in zip(grids, taken, strict=True):
        rows, cols = np.indices(grid.heights.shape)
        centres = (np.stack([rows, cols], -1) + 0.5) * CELL_M + grid.origin
        local = (centres @ grid.frame() - placed.rectangle.centre) @ _axes(placed.rectangle).T
        used |= np.all(np.abs(local) <= np.asarray(placed.shape.size) / 2.0 + grow, axis=-1)


def _axes(rectangle: Rectangle) -> np.ndarray:
    """Rows: the rectangle's x (shorter) and y axes."""
    a = rectangle.axis
    return np.array([a, (-a[1], a[0])])


def peel(grids: list[_Grid], shapes: list[Shape], first: Placed | None = None):
    """Blocks placed greedily, largest consistent window first (``first`` forced)."""
    taken = [np.zeros(g.heights.shape, dtype=bool) for g in grids]
    blocks: list[Placed] = []
    while len(blocks) < MAX_BLOCKS:
        if first is not None and not blocks:
            choice = first
        else:
            candidates = _best_windows(grids, taken, shapes)
            if not candidates:
                break
            choice = max(candidates, key=lambda c: c.score).placed
        blocks.append(choice)
        _mark(grids, taken, choice, grow=CELL_M)
        left = [np.isfinite(g.heights) & ~used for g, used in zip(grids, taken, strict=True)]
        if min(int(x.sum()) for x in left) < LEFT_CELLS:
            break
    return blocks


def residual(uv, h, blocks, occluded: Occlusion | None) -> float:
    """Mean over the region's cells of |height seen − height the blocks predict| (capped),
    with each footprint cell the camera should have seen but did not counted in full."""
    grid = height_grid(uv, h, 0.0)
    seen = np.isfinite(grid.heights)
    rows, cols = np.indices(seen.shape)
    centres = (np.stack([rows, cols], -1).reshape(-1, 2) + 0.5) * CELL_M + grid.origin
    predicted = np.full(len(centres), -np.inf)
    for placed in blocks:
        local = (centres - placed.rectangle.centre) @ _axes(placed.rectangle).T
        inside = np.all(np.abs(local) <= np.asarray(placed.shape.size) / 2.0, axis=1)
        predicted[inside] = np.maximum(predicted[inside], placed.shape.profile(local[inside]))
    observed = grid.heights.ravel()
    errors = np.full(len(centres), np.nan)
    both = seen.ravel() & np.isfinite(predicted)
    errors[both] = np.minimum(np.abs(observed[both] - predicted[both]), RESIDUAL_CAP_M)
    errors[seen.ravel() & ~np.isfinite(predicted)] = RESIDUAL_CAP_M
    missing = np.isfinite(predicted) & ~seen.ravel()
    if occluded is not None and missing.any():
        hidden = occluded(centres[missing], predicted[missing])
        missing[np.flatnonzero(missing)[hidden]] = False
    else:
        missing[:] = False
    errors[missing] = RESIDUAL_CAP_M
    return float(np.nanmean(errors))


def explain_region(uv, h, shapes: list[Shape], occluded: Occlusion | None = None):
    """The blocks that explain a region best, or a Refusal saying why none is chosen.
    Only shapes no taller than the region's top (with a margin) are tried."""
    grids = [height_grid(uv, h, angle) for angle in edge_angles(uv, h)]
    shapes = _plausible(grids[0], shapes)
    if not shapes:
        return Refusal("no known block's top is seen in it")
    best = peel(grids, shapes)
    if not best:
        return Refusal("no known block fits its shape")
    best_residual = residual(uv, h, best, occluded)
    if best_residual > MAX_RESIDUAL_M:
        return Refusal(f"no set of known blocks fits its shape (best off by "
                       f"{best_residual * 1000:.1f} mm)")
    rival = _rival(uv, h, grids, shapes, best, occluded)
    if rival is not None and rival.residual - best_residual < CLOSE_RESIDUAL_M:
        return Refusal(f"it could be {_describe(best)} or {_describe(rival.blocks)}")
    return Explanation(tuple(best), best_residual)


def _plausible(grid: _Grid, shapes: list[Shape]) -> list[Shape]:
    """The shapes whose top could cover at least half their footprint's cells here."""
    out = []
    for shape in shapes:
        cells = shape.size[0] * shape.size[1] / CELL_M**2
        if (_consistent(grid.heights, shape) > 0).sum() >= PLAUSIBLE_SHARE * cells:
            out.append(shape)
    return out


def _rival(uv, h, grids, shapes, best, occluded) -> Explanation | None:
    """The best explanation that starts from another block than ``best`` does (another
    type, or the same one turned 90° or placed elsewhere), if any differs in its types."""
    taken = [np.zeros(g.heights.shape, dtype=bool) for g in grids]
    first = best[0]
    others = [c for c in _best_windows(grids, taken, shapes) if not _same(c.placed, first)]
    rivals = []
    for candidate in sorted(others, key=lambda c: -c.score)[:RIVALS]:
        blocks = peel(grids, shapes, first=candidate.placed)
        if sorted(b.shape.type for b in blocks) != sorted(b.shape.type for b in best):
            rivals.append(Explanation(tuple(blocks), residual(uv, h, blocks, occluded)))
    return min(rivals, key=lambda e: e.residual, default=None)


def _same(a: Placed, b: Placed, distance: float = 0.01) -> bool:
    aligned = abs(float(a.rectangle.axis @ b.rectangle.axis)) > np.cos(np.radians(10))
    near = np.linalg.norm(a.rectangle.centre - b.rectangle.centre) < distance
    return a.shape.type == b.shape.type and aligned and near


def _describe(blocks) -> str:
    return " and ".join(sorted(b.shape.type.upper() for b in blocks))
