"""One cluster to the objects stacked in it, bottom up.

A cluster is split by its distinct top surfaces: on a top-down height map of the cluster
(max height per cell), every flat level (a cube's or base's top) ends one object, and a
top rising clearly above the highest flat level (a roof's ridge) is one more object.
Cells are assigned to the object whose height band holds them. Cells on a slope (a roof's
sides) never make a flat level: where the grid runs along a ridge, their heights come in
steps of one cell's rise and would look like narrow levels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from iropro_drake.perception.segmentation.config import (
    EIGHT_CONNECTED,
    Occlusion,
    SegmentationConfig,
)
from iropro_drake.perception.segmentation.numerics import (
    histogram,
    histogram_bins,
    median,
    quantile,
)
from iropro_drake.perception.segmentation.rectangles import (
    Rectangle,
    corners,
    distance_to_rectangle,
    min_area_rectangle,
    trimmed_range,
)

# Along an axis where the visible points span this share of the completed extent, the
# visible extent is kept (see _complete_hidden).
COMPLETE_SHARE = 0.85


@dataclass(frozen=True)
class Part:
    """One object of a cluster: its rectangle and bottom and top heights above the table;
    ``covered``: something stands on it, hiding part of it (its size is less sure);
    ``peaked``: its top was taken as a ridge, no flat level (no stack of flat blocks)."""

    rectangle: Rectangle
    bottom: float
    top: float
    covered: bool = False
    peaked: bool = False


def split_stack(
    uv: np.ndarray,
    h: np.ndarray,
    config: SegmentationConfig,
    occluded: Occlusion | None = None,
) -> list[Part]:
    """Objects of one cluster, bottom up.

    ``uv`` are plane coordinates (N, 2) and ``h`` heights above the plane (N,). An object
    under another is partly hidden by it; with ``occluded`` (which plane points the
    camera cannot see) its hidden far side is completed (see ``_complete_hidden``).
    """
    height_map, cells = top_down_heights(uv, h, config.cell_m)
    occupied = np.isfinite(height_map)
    flat = ~sloped_cells(height_map, config)[occupied]
    bounds, peaked = _height_bounds(height_map[occupied], flat, h, config)
    stack = _Stack(uv, h, cells, height_map.shape, config, occluded)
    last = len(bounds) - 2
    # Top down, so that a roof's rectangle, once its hidden side is completed, counts
    # (by its corners) as what stands on the object under it.
    bands = list(enumerate(zip(bounds[:-1], bounds[1:], strict=True)))
    for band, (bottom, top) in reversed(bands):
        lower = -np.inf if band == 0 else bottom + config.band_step_m
        upper = np.inf if band == last else top + config.band_step_m
        ridged = peaked and band == last
        at_least = occupied & (height_map > lower)
        in_band = at_least & (height_map <= upper)
        if not ridged:
            # A flat top: only cells reaching it are its top (not cells holding just the
            # low part of the side of something standing on it).
            in_band &= height_map >= top - config.level_tolerance_m
        stack.band(at_least, in_band, bottom, top, ridged)
    return stack.objects[::-1]


class _Stack:
    """The objects of one cluster found so far, band by band from the top (see
    ``split_stack``), and the completed corners of those above the current band."""

    def __init__(self, uv, h, cells, shape, config: SegmentationConfig,
                 occluded: Occlusion | None):
        self.uv, self.h, self.config, self.occluded = uv, h, config, occluded
        # Each point's cell as an index into the flattened grid: a grid's values at the
        # points are then one take.
        self.cell = cells[:, 0] * shape[1] + cells[:, 1]
        self.objects: list[Part] = []
        self.completed_above = np.empty((0, 2))
        self.bridge = max(1, int(np.ceil(config.join_gap_m / 2.0 / config.cell_m)))

    def band(self, at_least, in_band, bottom: float, top: float, ridged: bool) -> None:
        """One height band: an object per region of cells reaching it (parts of one
        object can lie apart where what stands on it hides the gap between them)."""
        # Dilating ``bridge`` times by the 3x3 square is one dilation by the square
        # 2 * bridge + 1 wide: a maximum filter, separable (half the time), along each
        # axis in turn (what maximum_filter does, without its checks).
        width = 2 * self.bridge + 1
        bridged = ndimage.maximum_filter1d(at_least, width, axis=0, mode="constant", cval=False)
        bridged = ndimage.maximum_filter1d(bridged, width, axis=1, mode="constant", cval=False)
        regions, count = ndimage.label(bridged, structure=EIGHT_CONNECTED)
        regions[~at_least] = 0
        # For all regions at once: their top cells counted, each point's region, and
        # which points a region's object owns (on a top cell, or on a side below it)
        # and which stand higher.
        top_cells = np.bincount(regions[in_band], minlength=count + 1)
        point_region = np.take(regions, self.cell)
        h, tol = self.h, self.config.level_tolerance_m
        own = np.take(in_band, self.cell) | ((h < top - tol) & (h > bottom + tol))
        higher = h > top + self.config.band_step_m
        completed_here = []
        for region in np.flatnonzero(top_cells[1:] >= self.config.min_object_cells) + 1:
            in_region = point_region == region
            self._region(in_region & own, in_region & higher, bottom, top, ridged,
                         completed_here)
        self.completed_above = np.concatenate([self.completed_above, *completed_here])

    def _region(self, own, higher, bottom, top, ridged, completed_here) -> None:
        """The object of one region: its top cells, and its sides (points of the region
        below its top), completed where hidden by what stands higher."""
        uv, h, config = self.uv, self.h, self.config
        # np.compress: the rows of an (N, 2) array a mask picks, in a fifth of the time
        # of uv[own].
        own_uv = np.compress(own, uv, axis=0)
        seen = min_area_rectangle(own_uv, config.edge_quantile)
        if seen is None:
            return
        rectangle = seen
        above = np.compress(higher, uv, axis=0)
        if self.occluded is not None and ridged:
            rectangle, _ = _complete_ridge(seen, own_uv, h[own], top, self.occluded, config)
            completed_here.append(corners(rectangle))
        elif self.occluded is not None and len(above) >= 3:
            above = np.concatenate([above, _near(self.completed_above, above, config)])
            rectangle = _complete_hidden(seen, own_uv, h[own], above, top, self.occluded,
                                         config)
        self.objects.append(Part(rectangle, bottom, top, covered=len(above) >= 3,
                                 peaked=ridged))


def _near(points: np.ndarray, others: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """The points within the join gap of the rectangle around ``others``."""
    if len(points) == 0:
        return points
    around = min_area_rectangle(others)
    if around is None:
        return points[:0]
    return np.compress(distance_to_rectangle(points, around) <= config.join_gap_m, points, axis=0)


def _complete_ridge(
    seen: Rectangle,
    points: np.ndarray,
    heights: np.ndarray,
    top: float,
    occluded: Occlusion,
    config: SegmentationConfig,
) -> tuple[Rectangle, np.ndarray]:
    """A peaked top (a roof's ridge) and the points hidden behind it.

    Seen from one side at a low angle, a roof's far slope and wall lie behind its ridge.
    The ridge line runs through its highest points, along their main direction; the
    points are mirrored through it, and the mirrored points the camera cannot see extend
    it. The rectangle is aligned with the ridge. Returns it and those hidden points.
    """
    ridge = np.compress(heights >= top - config.level_tolerance_m, points, axis=0)
    if len(ridge) < 3:
        return seen, np.empty((0, 2))
    centre = ridge.mean(axis=0)
    _, vectors = np.linalg.eigh(np.cov((ridge - centre).T))
    along = vectors[:, 1]
    across = np.array([-along[1], along[0]])
    offset = (points - centre) @ across
    mirrored = points - 2.0 * offset[:, None] * across
    hidden = np.compress(occluded(mirrored, heights), mirrored, axis=0)
    everything = np.concatenate([points, hidden])
    extents = []
    for axis in (across, along):
        lo, hi = trimmed_range(everything @ axis, config.edge_quantile)
        extents.append((axis, lo, hi))
    middle = sum((lo + hi) / 2.0 * axis for axis, lo, hi in extents)
    (a, a_lo, a_hi), (b, b_lo, b_hi) = sorted(extents, key=lambda e: e[2] - e[1])
    return Rectangle(middle, a, (float(a_hi - a_lo), float(b_hi - b_lo))), hidden


def _complete_hidden(
    visible_rectangle: Rectangle,
    visible: np.ndarray,
    visible_h: np.ndarray,
    above: np.ndarray,
    top: float,
    occluded: Occlusion,
    config: SegmentationConfig,
) -> Rectangle:
    """The rectangle of a partly hidden object under others.

    Its visible top is mirrored through the centre of the rectangle around what stands
    on it (stacks are built roughly centred); the mirrored points the camera cannot see
    extend it. Along an axis where the visible points already span nearly the whole
    extended extent, the visible extent is kept: the mirror would only add twice the
    stacking offset there.
    """
    upper = min_area_rectangle(above)
    if upper is None:
        return visible_rectangle
    # Points at the foot of the upper object's sides, level with this top or above it
    # (or just below it, by noise), are no part of this object.
    tol = config.level_tolerance_m
    foot = (visible_h >= top - 2 * tol) & (
        distance_to_rectangle(visible, upper) <= config.cell_m
    )
    visible, visible_h = np.compress(~foot, visible, axis=0), visible_h[~foot]
    visible_top = np.compress(np.abs(visible_h - top) <= tol, visible, axis=0)
    if len(visible_top) == 0:
        return visible_rectangle
    mirrored = 2.0 * upper.centre - visible_top
    hidden = np.compress(occluded(mirrored, np.full(len(mirrored), top)), mirrored, axis=0)
    if len(hidden) == 0:
        return min_area_rectangle(visible, config.edge_quantile) or visible_rectangle
    union = min_area_rectangle(np.concatenate([visible, hidden]), config.edge_quantile)
    if union is None:
        return visible_rectangle
    axes = np.stack([union.axis, (-union.axis[1], union.axis[0])])
    centre, size = np.zeros(2), []
    for axis, span in zip(axes, union.size, strict=True):
        lo, hi = trimmed_range(visible @ axis, config.edge_quantile)
        if hi - lo < COMPLETE_SHARE * span:
            mid = float(union.centre @ axis)
            lo, hi = mid - span / 2.0, mid + span / 2.0
        centre += (lo + hi) / 2.0 * axis
        size.append(float(hi - lo))
    if size[0] <= size[1]:
        return Rectangle(centre, axes[0], (size[0], size[1]))
    return Rectangle(centre, axes[1], (size[1], size[0]))


def region_levels(uv: np.ndarray, h: np.ndarray, config: SegmentationConfig) -> list[float]:
    """Heights of the flat tops in a region's points (see ``flat_levels``)."""
    height_map = top_down_heights(uv, h, config.cell_m)[0]
    occupied = np.isfinite(height_map)
    flat = ~sloped_cells(height_map, config)[occupied]
    return flat_levels(height_map[occupied], config, flat)


def top_down_heights(uv: np.ndarray, h: np.ndarray, cell: float):
    """The highest point per cell of a grid over the points, and each point's cell."""
    # Per column: reducing an (N, 2) array along its first axis is ten times slower.
    u, v = uv[:, 0], uv[:, 1]
    cells = np.floor((uv - np.array([u.min(), v.min()])) / cell).astype(np.int64)
    rows, cols = cells[:, 0].max() + 1, cells[:, 1].max() + 1
    height_map = np.full(rows * cols, -np.inf)
    order = np.argsort(h)  # later writes win: each cell keeps its highest point
    height_map[(cells[:, 0] * cols + cells[:, 1])[order]] = h[order]
    return height_map.reshape(rows, cols), cells


def sloped_cells(height_map: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """Cells of a height map on a slope: along a row, column or diagonal, one neighbour
    is higher and the opposite one lower, each by more than half the level tolerance (not
    noise) and less than ``band_step_m`` (not the side of another object)."""
    least, most = config.level_tolerance_m / 2.0, config.band_step_m
    rows, cols = height_map.shape
    padded = np.full((rows + 2, cols + 2), -np.inf)
    padded[1:-1, 1:-1] = height_map
    centre = padded[1:-1, 1:-1]

    def shifted(dr: int, dc: int) -> np.ndarray:
        return padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]

    # The four directions stacked, so that each test runs once over all of them (in
    # place: the stacks are copies).
    directions = ((1, 0), (0, 1), (1, 1), (1, -1))
    rise = np.stack([shifted(dr, dc) for dr, dc in directions])
    fall = np.stack([shifted(-dr, -dc) for dr, dc in directions])
    with np.errstate(invalid="ignore"):
        rise -= centre
        np.subtract(centre, fall, out=fall)
        # One sign: where the size tests below pass, both are finite and nonzero, and
        # their product is positive just when their signs agree.
        same_way = rise * fall > 0
        np.abs(rise, out=rise)
        np.abs(fall, out=fall)
        sloped = same_way & (np.minimum(rise, fall) > least) & (np.maximum(rise, fall) < most)
    return sloped.any(axis=0)


def _height_bounds(
    cell_heights: np.ndarray, flat: np.ndarray, h: np.ndarray, config: SegmentationConfig
):
    """Heights separating stacked objects (0, each flat level, and a peaked top if any)
    and whether the last is a peaked top (a roof's ridge) rather than a flat level.
    ``flat`` marks the cells not on a slope (see ``sloped_cells``)."""
    levels = flat_levels(cell_heights, config, flat)
    tol = config.level_tolerance_m
    refined = []
    for level in levels:
        near = h[np.abs(h - level) <= tol]
        refined.append(median(near) if len(near) else level)
    top = quantile(cell_heights, 0.97)
    bounds = [0.0, *refined]
    peaked = top > bounds[-1] + config.min_peaked_top_m or len(bounds) == 1
    if peaked:
        bounds.append(top)
    return bounds, peaked


def flat_levels(
    cell_heights: np.ndarray, config: SegmentationConfig, flat: np.ndarray | None = None
) -> list[float]:
    """Heights of flat tops, ascending: histogram peaks that are dense and concentrated.

    A flat top puts many cells within ±tolerance of one height; a slope (a roof) or a
    side spreads them evenly, so a peak must hold ``level_concentration`` times as many
    cells as the two bands of the same width beside it together. With ``flat`` (a mask
    over the cells), only flat cells count inside a peak (and give its height), all
    cells beside it.
    """
    tol = config.level_tolerance_m
    step = tol / 4.0
    edges = np.arange(0.0, cell_heights.max() + 4 * tol + step, step)
    bins = histogram_bins(cell_heights, edges)
    counts = histogram(bins, len(edges) - 1)
    flat_heights = cell_heights if flat is None else cell_heights[flat]
    flat_counts = counts if flat is None else histogram(bins[flat], len(edges) - 1)
    half = 4  # bins in one tolerance
    cumulative = _window_sums(counts, 3 * half)
    flat_cumulative = _window_sums(flat_counts, 3 * half)

    def window(sums: np.ndarray, lo: int, hi: int) -> np.ndarray:
        """Per bin, the count of the bins from it + lo to it + hi - 1 (those there)."""
        pad = 3 * half
        return sums[pad + hi : pad + hi + len(counts)] - sums[pad + lo : pad + lo + len(counts)]

    inside = window(flat_cumulative, -half, half + 1)
    beside = window(cumulative, -3 * half, -half) + window(cumulative, half + 1, 3 * half + 1)
    is_peak = (inside >= config.min_level_cells) & (
        inside >= config.level_concentration * beside
    )
    narrow = window(flat_cumulative, -1, 2)  # breaks ties between spiky windows
    levels: list[float] = []
    taken: list[float] = []  # the histogram positions of the peaks kept
    order = np.lexsort((-narrow, -inside))
    ordered = None  # the flat heights sorted, once a peak needs them
    for index in order[is_peak[order]].tolist():
        start = (edges[index] + edges[index + 1]) / 2.0
        if any(abs(start - other) <= 2.5 * tol for other in taken):
            continue  # a shoulder of a peak already kept
        # From the densest bin of the window: a window reaching a few stray cells below
        # a level would start, and could end, the shift between them.
        lo = max(index - half, 0)
        densest = lo + int(np.argmax(flat_counts[lo : index + half + 1]))
        if ordered is None:
            ordered = np.sort(flat_heights)
        height = _mean_shift(ordered, (edges[densest] + edges[densest + 1]) / 2.0, tol)
        if all(abs(height - other) > 2.5 * tol for other in levels):
            levels.append(float(height))
            taken.append(start)
    return sorted(levels)


def _window_sums(counts: np.ndarray, pad: int) -> np.ndarray:
    """The cumulative counts (0 first) padded by ``pad`` on each side with their first
    and last: differences of its slices are windowed sums clipped to the histogram."""
    sums = np.zeros(len(counts) + 1 + 2 * pad, dtype=counts.dtype)
    np.cumsum(counts, out=sums[pad + 1 : pad + 1 + len(counts)])
    sums[pad + 1 + len(counts) :] = sums[pad + len(counts)]
    return sums


def _mean_shift(ordered: np.ndarray, start: float, radius: float, steps: int = 3) -> float:
    """Move ``start`` to the median of the values within ``radius`` of it, a few times.
    ``ordered``: the values sorted; those within the radius of a point are a run of them
    (``|value - centre|`` only grows away from it), whose median is its middle."""
    centre = start
    for _ in range(steps):
        near = np.flatnonzero(np.abs(ordered - centre) <= radius)
        if len(near) == 0:
            break
        first, count = int(near[0]), len(near)
        middle = first + count // 2
        if count % 2:
            centre = float(ordered[middle])
        else:
            centre = float((ordered[middle - 1] + ordered[middle]) / 2)
    return centre
