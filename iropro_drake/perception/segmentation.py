"""From world points above the table to boxes: clusters, stacks, oriented rectangles.

Plain numpy/scipy. Clustering is connected components on the organised depth grid
(``scipy.ndimage.label``), cut at depth jumps so that a block seen in front of another
does not merge with it; ``bench/perception.py`` measures it against a KD-tree radius
graph (same clusters, far slower).

A cluster may hold a stack. It is split by its distinct top surfaces: on a top-down
height map of the cluster (max height per cell), every flat level (a cube's or base's top)
ends one object, and a top rising clearly above the highest flat level (a roof's ridge)
is one more object. Cells are assigned to the object whose height band holds them. Cells
on a slope (a roof's sides) never make a flat level: where the grid runs along a ridge,
their heights come in steps of one cell's rise and would look like narrow levels.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy import ndimage
from scipy.spatial import ConvexHull, QhullError

from iropro_drake.perception.geometry import Plane

EIGHT_CONNECTED = np.ones((3, 3), dtype=bool)
# occluded(uv (N, 2), heights (N,)) -> (N,) bool: the camera's view of these plane points
# is blocked by something nearer.
Occlusion = Callable[[np.ndarray, np.ndarray], np.ndarray]
# Along an axis where the visible points span this share of the completed extent, the
# visible extent is kept (see _complete_hidden).
COMPLETE_SHARE = 0.85
# uv(flat pixel indices (N,)) -> (N, 2) plane coordinates of those pixels.
PlaneCoordinates = Callable[[np.ndarray], np.ndarray]


class SegmentationConfig(BaseModel):
    """Thresholds of the segmentation (metres unless named otherwise)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    plane_inlier_m: float = Field(0.006, gt=0)
    plane_max_tilt_rad: float = Field(0.25, gt=0)
    above_plane_m: float = Field(0.008, gt=0)
    depth_jump_m: float = Field(0.015, gt=0)
    min_cluster_pixels: int = Field(60, ge=1)
    max_object_height_m: float = Field(0.2, gt=0)
    resting_max_m: float = Field(0.02, gt=0)
    cell_m: float = Field(0.004, gt=0)
    level_tolerance_m: float = Field(0.004, gt=0)
    min_level_cells: int = Field(20, ge=1)
    level_concentration: float = Field(2.0, gt=0)
    min_peaked_top_m: float = Field(0.012, gt=0)
    min_object_cells: int = Field(12, ge=1)
    band_step_m: float = Field(0.012, gt=0)
    join_gap_m: float = Field(0.025, gt=0)
    join_height_m: float = Field(0.012, gt=0)
    edge_quantile: float = Field(0.003, ge=0, lt=0.5)


@dataclass(frozen=True)
class Box:
    """A box resting on the table or on another box.

    ``X_WB`` has its origin at the box centre, x along the shorter side, z along the table
    normal; ``dims`` = (x, y, z) with x <= y. ``bottom``/``top`` are heights above the
    table plane.
    """

    X_WB: np.ndarray
    dims: tuple[float, float, float]
    bottom: float
    top: float


@dataclass(frozen=True)
class Rectangle:
    """An oriented rectangle in plane coordinates; ``axis`` is the unit x (shorter) side."""

    centre: np.ndarray
    axis: np.ndarray
    size: tuple[float, float]


@dataclass(frozen=True)
class Part:
    """One object of a cluster: its rectangle and bottom and top heights above the table."""

    rectangle: Rectangle
    bottom: float
    top: float


def object_mask(
    heights: np.ndarray, depth: np.ndarray, in_region: np.ndarray, config: SegmentationConfig
) -> np.ndarray:
    """Pixels above the table by the margin and below the tallest stack, inside the
    region, not just behind a depth jump.

    At a depth jump between neighbouring pixels the farther one is dropped: it lies on
    whatever is seen behind an edge, and removing it cuts the grid between objects.
    """
    with np.errstate(invalid="ignore"):
        mask = (
            in_region
            & (heights > config.above_plane_m)
            & (heights <= config.max_object_height_m)
        )
    behind = np.zeros_like(mask)
    jump = config.depth_jump_m
    # The neighbours that 8-connected labelling links: right, down and both diagonals.
    pairs = (
        (np.s_[:, 1:], np.s_[:, :-1]),
        (np.s_[1:, :], np.s_[:-1, :]),
        (np.s_[1:, 1:], np.s_[:-1, :-1]),
        (np.s_[1:, :-1], np.s_[:-1, 1:]),
    )
    with np.errstate(invalid="ignore"):
        for one, other in pairs:
            step = depth[one] - depth[other]
            behind[one] |= step > jump
            behind[other] |= step < -jump
    return mask & ~behind


def clusters(
    mask: np.ndarray, heights: np.ndarray, uv: PlaneCoordinates, config: SegmentationConfig
) -> list[np.ndarray]:
    """Flat pixel indices of each cluster of pixels that can be a resting object.

    ``uv`` gives the plane coordinates of pixels (by flat index). Connected components of
    ``mask``; then a component that does not reach the table (a block whose overhang
    hides the one it stands on, cut from it at the depth jump) joins the components it
    stands on: their tops meet its bottom and its footprint. Dropped: components smaller
    than ``min_cluster_pixels``; components touching a pixel higher than
    ``max_object_height_m`` (the arm reaching over the table: its low part is cut off by
    the height limit but still touches the rest); clusters whose lowest point is more
    than ``resting_max_m`` above the table (a gripper in the air).
    """
    labels, count = ndimage.label(mask, structure=EIGHT_CONNECTED)
    if count == 0:
        return []
    with np.errstate(invalid="ignore"):
        tall = heights > config.max_object_height_m
    next_to_tall = set()
    if tall.any():
        next_to_tall = set(np.unique(labels[ndimage.binary_dilation(tall, EIGHT_CONNECTED)]))
    flat_heights = heights.ravel()
    width = labels.shape[1]
    parts = []
    for k, window in enumerate(ndimage.find_objects(labels), start=1):
        if window is None or k in next_to_tall:
            continue
        rows, cols = np.nonzero(labels[window] == k)
        if len(rows) >= config.min_cluster_pixels:
            parts.append((rows + window[0].start) * width + cols + window[1].start)
    groups = _join_supported(parts, flat_heights, uv, config)
    return [
        pixels for pixels in groups if flat_heights[pixels].min() <= config.resting_max_m
    ]


def _join_supported(
    parts, heights, uv: PlaneCoordinates, config: SegmentationConfig
) -> list[np.ndarray]:
    """Joins each part that does not reach the table with the parts it stands on."""
    # Robust extremes: depth noise makes the plain min/max of many points wander.
    extremes = [trimmed_range(heights[p], 0.01) for p in parts]
    lows = [lo for lo, _ in extremes]
    highs = [hi for _, hi in extremes]
    owner = list(range(len(parts)))

    def root(i: int) -> int:
        while owner[i] != i:
            i = owner[i]
        return i

    for i in sorted(range(len(parts)), key=lambda k: lows[k]):
        if lows[i] <= config.resting_max_m:
            continue
        footprint = min_area_rectangle(uv(parts[i]))
        if footprint is None:
            continue
        for j in range(len(parts)):
            if j == i or abs(highs[j] - lows[i]) > config.join_height_m:
                continue
            tops = parts[j][heights[parts[j]] >= highs[j] - config.level_tolerance_m]
            if _distance_to_rectangle(uv(tops), footprint).min() <= config.join_gap_m:
                owner[root(j)] = root(i)
    groups: dict[int, list[np.ndarray]] = {}
    for i, pixels in enumerate(parts):
        groups.setdefault(root(i), []).append(pixels)
    return [np.concatenate(members) for members in groups.values()]


def _distance_to_rectangle(points: np.ndarray, rectangle: Rectangle) -> np.ndarray:
    axis = rectangle.axis
    local = (points - rectangle.centre) @ np.stack([axis, (-axis[1], axis[0])], axis=1)
    outside = np.maximum(np.abs(local) - np.asarray(rectangle.size) / 2.0, 0.0)
    return np.linalg.norm(outside, axis=1)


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
    cells = np.floor((uv - uv.min(axis=0)) / config.cell_m).astype(np.int64)
    shape = tuple(cells.max(axis=0) + 1)
    height_map = np.full(shape, -np.inf)
    order = np.argsort(h)  # later writes win: each cell keeps its highest point
    height_map[cells[order, 0], cells[order, 1]] = h[order]
    occupied = np.isfinite(height_map)
    flat = ~sloped_cells(height_map, config)[occupied]
    bounds, peaked = _height_bounds(height_map[occupied], flat, h, config)
    tol = config.level_tolerance_m
    objects: list[tuple[Rectangle, float, float]] = []
    step_over = config.band_step_m
    bridge = max(1, int(np.ceil(config.join_gap_m / 2.0 / config.cell_m)))
    last = len(bounds) - 2
    for band, (bottom, top) in enumerate(zip(bounds[:-1], bounds[1:], strict=True)):
        lower = -np.inf if band == 0 else bottom + step_over
        upper = np.inf if band == last else top + step_over
        at_least = occupied & (height_map > lower)
        in_band = at_least & (height_map <= upper)
        if not (peaked and band == last):
            # A flat top: only cells reaching it are its top (not cells holding just the
            # low part of the side of something standing on it).
            in_band &= height_map >= top - tol
        # Parts of one object can lie apart where what stands on it hides the gap.
        bridged = ndimage.binary_dilation(at_least, EIGHT_CONNECTED, iterations=bridge)
        regions, count = ndimage.label(bridged, structure=EIGHT_CONNECTED)
        regions[~at_least] = 0
        for region in range(1, count + 1):
            in_region = regions == region
            top_cells = in_band & in_region
            if top_cells.sum() < config.min_object_cells:
                continue
            # Its top cells, and its sides: points of its region below its top.
            point_in_region = in_region[cells[:, 0], cells[:, 1]]
            on_top = top_cells[cells[:, 0], cells[:, 1]]
            own = on_top | (point_in_region & (h < top - tol) & (h > bottom + tol))
            seen = min_area_rectangle(uv[own], config.edge_quantile)
            if seen is None:
                continue
            rectangle = seen
            above = point_in_region & (h > top + step_over)
            if occluded is not None and above.sum() >= 3:
                rectangle = _complete_hidden(
                    seen, uv[own], h[own], uv[above], top, occluded, config
                )
            objects.append(Part(rectangle, bottom, top))
    return objects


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
    # Points at the foot of the upper object's sides, level with this top or above it,
    # are no part of this object.
    tol = config.level_tolerance_m
    foot = (visible_h >= top - tol) & (_distance_to_rectangle(visible, upper) <= config.cell_m)
    visible, visible_h = visible[~foot], visible_h[~foot]
    visible_top = visible[np.abs(visible_h - top) <= tol]
    if len(visible_top) == 0:
        return visible_rectangle
    mirrored = 2.0 * upper.centre - visible_top
    hidden = mirrored[occluded(mirrored, np.full(len(mirrored), top))]
    if len(hidden) == 0:
        return visible_rectangle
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


def sloped_cells(height_map: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """Cells of a height map on a slope: along a row, column or diagonal, one neighbour
    is higher and the opposite one lower, each by more than half the level tolerance (not
    noise) and less than ``band_step_m`` (not the side of another object)."""
    least, most = config.level_tolerance_m / 2.0, config.band_step_m
    padded = np.pad(height_map, 1, constant_values=-np.inf)
    rows, cols = height_map.shape
    centre = padded[1:-1, 1:-1]

    def shifted(dr: int, dc: int) -> np.ndarray:
        return padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]

    sloped = np.zeros(height_map.shape, dtype=bool)
    with np.errstate(invalid="ignore"):
        for dr, dc in ((1, 0), (0, 1), (1, 1), (1, -1)):
            rise = shifted(dr, dc) - centre
            fall = centre - shifted(-dr, -dc)
            same_way = np.sign(rise) == np.sign(fall)
            sloped |= same_way & (np.minimum(np.abs(rise), np.abs(fall)) > least) & (
                np.maximum(np.abs(rise), np.abs(fall)) < most
            )
    return sloped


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
        refined.append(float(np.median(near)) if len(near) else level)
    top = float(np.quantile(cell_heights, 0.97))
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
    counts, _ = np.histogram(cell_heights, bins=edges)
    flat_heights = cell_heights if flat is None else cell_heights[flat]
    flat_counts, _ = np.histogram(flat_heights, bins=edges)
    half = 4  # bins in one tolerance

    def window(counted: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        cumulative = np.concatenate([[0], np.cumsum(counted)])
        return cumulative[np.clip(hi, 0, len(counts))] - cumulative[np.clip(lo, 0, len(counts))]

    centre = np.arange(len(counts))
    inside = window(flat_counts, centre - half, centre + half + 1)
    beside = window(counts, centre - 3 * half, centre - half) + window(
        counts, centre + half + 1, centre + 3 * half + 1
    )
    is_peak = (inside >= config.min_level_cells) & (
        inside >= config.level_concentration * beside
    )
    narrow = window(flat_counts, centre - 1, centre + 2)  # breaks ties between spiky windows
    levels: list[float] = []
    taken: list[float] = []  # the histogram positions of the peaks kept
    for index in np.lexsort((-narrow, -inside)):
        if not is_peak[index]:
            continue
        start = (edges[index] + edges[index + 1]) / 2.0
        if any(abs(start - other) <= 2.5 * tol for other in taken):
            continue  # a shoulder of a peak already kept
        height = _mean_shift(flat_heights, start, tol)
        if all(abs(height - other) > 2.5 * tol for other in levels):
            levels.append(float(height))
            taken.append(start)
    return sorted(levels)


def _mean_shift(values: np.ndarray, start: float, radius: float, steps: int = 3) -> float:
    """Move ``start`` to the median of the values within ``radius`` of it, a few times."""
    centre = start
    for _ in range(steps):
        near = values[np.abs(values - centre) <= radius]
        if len(near) == 0:
            break
        centre = float(np.median(near))
    return centre


def trimmed_range(values: np.ndarray, share: float) -> tuple[float, float]:
    """The values' range without the lowest and highest ``share`` of them (a partial
    sort: several times cheaper than two quantiles)."""
    n = len(values)
    k = min(int(share * n), (n - 1) // 2)
    low, high = np.partition(values, (k, n - 1 - k))[[k, n - 1 - k]]
    return float(low), float(high)


def min_area_rectangle(points: np.ndarray, edge_quantile: float = 0.0) -> Rectangle | None:
    """Smallest-area rectangle around (N, 2) points (rotating calipers over the hull).

    The hull gives the orientation; the extents along it are then taken between the
    ``edge_quantile`` and 1 - ``edge_quantile`` quantiles so that a few noisy points
    outside an edge do not widen the rectangle.
    """
    try:
        hull = points[ConvexHull(points).vertices]
    except (QhullError, ValueError):
        return None
    edges = np.roll(hull, -1, axis=0) - hull
    angles = np.unique(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2))
    axes = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    normals = np.stack([-axes[:, 1], axes[:, 0]], axis=1)
    along = hull @ axes.T
    across = hull @ normals.T
    areas = (along.max(axis=0) - along.min(axis=0)) * (across.max(axis=0) - across.min(axis=0))
    best = int(np.argmin(areas))
    axis, normal = axes[best], normals[best]
    a_lo, a_hi = trimmed_range(points @ axis, edge_quantile)
    b_lo, b_hi = trimmed_range(points @ normal, edge_quantile)
    centre = (a_lo + a_hi) / 2.0 * axis + (b_lo + b_hi) / 2.0 * normal
    span_a, span_b = float(a_hi - a_lo), float(b_hi - b_lo)
    if span_a <= span_b:
        return Rectangle(centre, axis, (span_a, span_b))
    return Rectangle(centre, normal, (span_b, span_a))


def boxes_in_frame(
    points: np.ndarray,
    heights: np.ndarray,
    mask: np.ndarray,
    plane: Plane,
    config: SegmentationConfig,
    occluded: Occlusion | None = None,
) -> list[Box]:
    """All boxes seen: cluster the mask, split each cluster's stack, place in the world."""
    basis = plane.basis()
    flat_points = points.reshape(-1, 3)
    flat_heights = heights.ravel()

    def uv(pixels: np.ndarray) -> np.ndarray:
        return flat_points[pixels] @ basis[:2].T

    boxes: list[Box] = []
    for pixels in clusters(mask, heights, uv, config):
        for part in split_stack(uv(pixels), flat_heights[pixels], config, occluded):
            boxes.append(box_from_rectangle(part.rectangle, part.bottom, part.top, plane))
    return boxes


def box_from_rectangle(rectangle: Rectangle, bottom: float, top: float, plane: Plane) -> Box:
    """The box over a plane rectangle between two heights above the plane."""
    basis, origin = plane.basis(), plane.origin()
    x_axis = rectangle.axis[0] * basis[0] + rectangle.axis[1] * basis[1]
    normal = basis[2]
    X_WB = np.eye(4)
    X_WB[:3, :3] = np.stack([x_axis, np.cross(normal, x_axis), normal], axis=1)
    centre_in_plane = rectangle.centre[0] * basis[0] + rectangle.centre[1] * basis[1]
    X_WB[:3, 3] = origin + centre_in_plane + normal * (bottom + top) / 2.0
    dims = (rectangle.size[0], rectangle.size[1], top - bottom)
    return Box(X_WB=X_WB, dims=dims, bottom=bottom, top=top)


def box_gap(a: Box, b: Box) -> float:
    """Distance between two boxes' footprints (0 when they overlap), via their corners."""
    gaps = []
    for one, other in ((a, b), (b, a)):
        rectangle = Rectangle(one.X_WB[:2, 3], one.X_WB[:2, 0], one.dims[:2])
        gaps.append(_distance_to_rectangle(footprint_corners(other)[:, :2], rectangle).min())
    return float(min(gaps))


def holds_centre(outer: Box, inner: Box) -> bool:
    """Whether the footprint of ``outer`` holds the centre of ``inner`` (in world xy)."""
    rectangle = Rectangle(outer.X_WB[:2, 3], outer.X_WB[:2, 0], outer.dims[:2])
    return bool(_distance_to_rectangle(inner.X_WB[None, :2, 3], rectangle)[0] == 0.0)


def footprint_corners(box: Box) -> np.ndarray:
    """The four bottom corners of a box in the world (4, 3)."""
    half_x = box.X_WB[:3, 0] * box.dims[0] / 2.0
    half_y = box.X_WB[:3, 1] * box.dims[1] / 2.0
    centre = box.X_WB[:3, 3]
    return np.array([centre + sx * half_x + sy * half_y for sx in (-1, 1) for sy in (-1, 1)])


def merged_box(a: Box, b: Box, plane: Plane) -> Box:
    """One box around two boxes of the same height band (the smallest rectangle)."""
    basis = plane.basis()
    corners = np.vstack([footprint_corners(a), footprint_corners(b)]) @ basis[:2].T
    rectangle = min_area_rectangle(corners)
    return box_from_rectangle(rectangle, min(a.bottom, b.bottom), max(a.top, b.top), plane)

