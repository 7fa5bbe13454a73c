"""Pixels above the table to clusters that can be resting objects.

Connected components on the organised depth grid (``scipy.ndimage.label``), cut at depth
jumps so that a block seen in front of another does not merge with it;
``bench/perception.py`` measures it against a KD-tree radius graph (same clusters, far
slower).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from iropro_drake.perception.segmentation.config import (
    EIGHT_CONNECTED,
    CameraView,
    PlaneCoordinates,
    SegmentationConfig,
)
from iropro_drake.perception.segmentation.rectangles import (
    Rectangle,
    corners,
    distance_to_rectangle,
    min_area_rectangle,
    trimmed_range,
)

# A cluster seen only high up stands on the table out of sight when the camera sees the
# table through at most this share of the points along its near sides, low down.
FOOT_OPEN_SHARE = 0.5
FOOT_STEP_M = 0.005  # between the points tested along its sides
# ... each this far below its lowest point seen: just under it, where the ray past its
# near side meets the side of a block it stands on set back under it (halfway down to
# the table, that ray meets such a side a few mm above the table: as if it saw the table).
FOOT_BELOW_M = 0.005


def object_mask(
    heights: np.ndarray, depth: np.ndarray, in_region: np.ndarray, config: SegmentationConfig
) -> np.ndarray:
    """Pixels above the table by the margin and below the tallest stack, inside the
    region, not just behind a depth jump.

    At a depth jump between neighbouring pixels the farther one is dropped: it lies on
    whatever is seen behind an edge, and removing it cuts the grid between objects. A
    pixel with no return (depth 0) makes no jump: its neighbours are kept.
    """
    # Tested at the pixels of the region alone (few of the window's).
    candidates = np.flatnonzero(in_region)
    lifted = heights.ravel()[candidates]
    with np.errstate(invalid="ignore"):
        candidates = candidates[(lifted > config.above_plane_m)
                                & (lifted <= config.max_object_height_m)]
    candidates = candidates[~_behind_jump(depth, candidates, config.depth_jump_m)]
    mask = np.zeros(heights.shape, dtype=bool)
    mask.ravel()[candidates] = True  # a flat view: .flat[indices] is several times slower
    return mask


def _behind_jump(depth: np.ndarray, pixels: np.ndarray, jump: float) -> np.ndarray:
    """Whether each pixel (flat index) has a neighbour, of the 8 that labelling links,
    nearer by more than ``jump``. A neighbour with no return (depth 0 or NaN) makes no
    jump."""
    if len(pixels) == 0:
        return np.zeros(0, dtype=bool)
    rows, cols = np.divmod(pixels, depth.shape[1])
    # The pixels' bounding box grown by one, with no return past the image's border:
    # every neighbour lies in it, and all eight are looked up at once.
    top, left = rows.min() - 1, cols.min() - 1
    box = np.zeros((rows.max() - top + 2, cols.max() - left + 2), dtype=depth.dtype)
    seen = (slice(max(top, 0), min(top + box.shape[0], depth.shape[0])),
            slice(max(left, 0), min(left + box.shape[1], depth.shape[1])))
    box[seen[0].start - top:seen[0].stop - top,
        seen[1].start - left:seen[1].stop - left] = depth[seen]
    steps = np.array([dr * box.shape[1] + dc for dr in (-1, 0, 1) for dc in (-1, 0, 1)
                      if dr or dc])
    # (8, N): one neighbour a row (N rows of 8 are several times slower to work on).
    neighbours = box.ravel()[(rows - top) * box.shape[1] + cols - left + steps[:, None]]
    here = depth.ravel()[pixels] - np.float32(jump)
    with np.errstate(invalid="ignore"):
        nearer = neighbours < here
        nearer &= neighbours > 0
    return nearer.any(axis=0)


def clusters(
    mask: np.ndarray,
    heights: np.ndarray,
    uv: PlaneCoordinates,
    config: SegmentationConfig,
    at_edge: np.ndarray | None = None,
    view: CameraView | None = None,
) -> list[np.ndarray]:
    """Flat pixel indices of each cluster of pixels that can be a resting object.

    ``uv`` gives the plane coordinates of pixels (by flat index). Connected components of
    ``mask``; then a component that does not reach the table (a block whose overhang
    hides the one it stands on, cut from it at the depth jump) joins the components it
    stands on: their tops meet its bottom and its footprint (or, hidden by its overhang,
    lie under it up to ``overhang_gap_m`` lower). Dropped: components smaller
    than ``min_cluster_pixels``; components touching a pixel higher than
    ``max_object_height_m`` (the arm reaching over the table: its low part is cut off by
    the height limit but still touches the rest); clusters whose lowest point is more
    than ``resting_max_m`` above the table (a gripper in the air), unless they reach a
    pixel of ``at_edge`` (a block cut by the image's edge may have its foot out of view)
    or, by ``view``, the camera does not see through where their foot would be (a block
    behind a taller one, its top seen), or a component too small to keep lies under them
    by the table (the foot of what they stand on: ``_over_a_foot``), or they are a piece
    of a block kept, cut from it by what stands on it (``_with_pieces``).
    """
    # Labelled within the mask's bounding box alone (the same components, numbered
    # alike): labelling and finding them cost per pixel of the grid, most of it empty.
    box = _bounding_box(mask)
    if box is None:
        return []
    labels, count = ndimage.label(mask[box], structure=EIGHT_CONNECTED)
    next_to_tall = _next_to_tall(heights, labels, box, config.max_object_height_m)
    flat_heights = heights.ravel()
    # Each component's pixels in raster order: the box's pixels sorted by component, in a
    # stable sort (a radix sort for 16-bit keys); no pass over the box per component.
    in_box = np.flatnonzero(mask[box])
    owners = labels.ravel()[in_box]
    order = np.argsort(owners.astype(np.uint16) if count < 2**16 else owners, kind="stable")
    rows, cols = np.divmod(in_box[order], labels.shape[1])
    pixels = (rows + box[0].start) * mask.shape[1] + cols + box[1].start
    ends = np.cumsum(np.bincount(owners, minlength=count + 1)).tolist()
    labelled = [k for k in range(1, count + 1) if k not in next_to_tall]
    parts = [pixels[ends[k - 1]:ends[k]] for k in labelled
             if ends[k] - ends[k - 1] >= config.min_cluster_pixels]
    groups = _join_supported(parts, flat_heights, uv, config)
    edge = np.zeros(flat_heights.shape, dtype=bool) if at_edge is None else at_edge.ravel()
    # The components too small to be objects (views of the sorted pixels: no copies).
    feet = [pixels[ends[k - 1]:ends[k]] for k in labelled
            if ends[k] - ends[k - 1] < config.min_cluster_pixels]
    lows = [flat_heights[pixels].min() for pixels in groups]
    # Each raised group's footprint, worked out once for the tests of what it stands on.
    footprints = [min_area_rectangle(uv(pixels)) if low > config.resting_max_m else None
                  for pixels, low in zip(groups, lows, strict=True)]
    standing = [
        low <= config.resting_max_m or edge[pixels].any()
        or (view is not None and _foot_hidden(footprint, low, view))
        or _over_a_foot(footprint, low, feet, flat_heights, uv, config)
        for pixels, low, footprint in zip(groups, lows, footprints, strict=True)
    ]
    kept = _with_pieces(groups, standing, lows, footprints, uv, config)
    return [pixels for pixels, keep in zip(groups, kept, strict=True) if keep]


def _with_pieces(groups: list[np.ndarray], standing: list[bool], lows: list[float],
                 footprints: list[Rectangle | None], uv: PlaneCoordinates,
                 config: SegmentationConfig) -> list[bool]:
    """``standing``, and each group that stands on nothing seen whose lowest point is
    that of a group standing (within ``join_height_m``), beside it (within
    ``join_gap_m``): two pieces of one block that what stands on it cuts apart (a CUBE
    on a BASE on a BASE set off under it, the lowest one hidden: the upper BASE's far
    end seen apart from the rest) stand on the same. ``lows``: each group's lowest
    point; ``footprints``: each raised group's."""
    out = list(standing)
    for i, pixels in enumerate(groups):
        if standing[i]:
            continue
        for j, footprint in enumerate(footprints):
            if not standing[j] or lows[j] <= config.resting_max_m \
                    or abs(float(lows[i]) - float(lows[j])) > config.join_height_m:
                continue
            if footprint is not None and (
                    distance_to_rectangle(uv(pixels), footprint).min() <= config.join_gap_m):
                out[i] = True
                break
    return out


def _next_to_tall(heights: np.ndarray, labels: np.ndarray, box: tuple[slice, slice],
                  max_height: float) -> set[int]:
    """The components (labelled within ``box``) touching a pixel higher than
    ``max_height``; worked out on the box grown by a pixel alone (all that touches it)."""
    grown = tuple(slice(max(s.start - 1, 0), min(s.stop + 1, n))
                  for s, n in zip(box, heights.shape, strict=True))
    with np.errstate(invalid="ignore"):
        tall = heights[grown] > max_height
    if not tall.any():
        return set()
    near_tall = ndimage.binary_dilation(tall, EIGHT_CONNECTED)
    inner = tuple(slice(s.start - g.start, s.stop - g.start)
                  for s, g in zip(box, grown, strict=True))
    return set(np.unique(labels[near_tall[inner]]).tolist())


def _bounding_box(mask: np.ndarray) -> tuple[slice, slice] | None:
    """The rows and columns holding the mask's pixels (None if it has none)."""
    rows = np.flatnonzero(mask.any(axis=1))
    if len(rows) == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1)


def _foot_hidden(footprint: Rectangle | None, lowest: float, view: CameraView) -> bool:
    """Whether the camera sees the table through hardly any point along the near sides
    of a group's footprint, below its lowest point seen: something is
    there, out of sight (the far sides are hidden by the top itself either way), or the
    side of what it stands on, set back a little (a CUBE on a CUBE 6 mm off it, away
    from the camera, whose lower part a house before it hides; a BASE on a BASE 7 mm
    off it towards the camera, the lower one's end seen in slivers too small to be
    clusters). Tested just under the lowest point (FOOT_BELOW_M)."""
    if footprint is None:
        return False
    sides = _along_sides(footprint, FOOT_STEP_M)
    near = sides[(sides - footprint.centre) @ (view.foot - footprint.centre) > 0.0]
    if len(near) == 0:
        return False
    low = np.full(len(near), lowest - FOOT_BELOW_M)
    return bool(view.sees_table(near, low).mean() <= FOOT_OPEN_SHARE)


def _over_a_foot(footprint: Rectangle | None, lowest: float, feet: list[np.ndarray],
                 heights: np.ndarray, uv: PlaneCoordinates, config: SegmentationConfig) -> bool:
    """Whether a component too small to be an object, reaching the table, lies under a
    group's footprint and at most ``overhang_gap_m`` below its lowest point: the foot
    of what they stand on, seen under their overhang (a CUBE 14 mm off the one under
    it, towards the camera, hides all of that one but a strip of its side by the table,
    cut from it at the depth jump)."""
    if footprint is None:
        return False
    for foot in feet:
        low, high = heights[foot].min(), heights[foot].max()
        if low > config.resting_max_m or not 0.0 < lowest - high <= config.overhang_gap_m:
            continue
        if distance_to_rectangle(uv(foot), footprint).max() <= 0.0:
            return True
    return False


def _along_sides(rectangle: Rectangle, step: float) -> np.ndarray:
    """Points along a rectangle's sides, about ``step`` apart (its corners included)."""
    around = corners(rectangle)[[0, 2, 3, 1]]  # in turn round the rectangle
    points = []
    for a, b in zip(around, np.roll(around, -1, axis=0), strict=True):
        count = max(int(np.ceil(np.linalg.norm(b - a) / step)), 1)
        points.append(a + np.outer(np.arange(count) / count, b - a))
    return np.concatenate(points)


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
            # Its bottom meets j's top; or, under its overhang, j's top seen lower (the
            # overhang hides the rest of j's side): then j's top lies under it.
            meets = abs(highs[j] - lows[i]) <= config.join_height_m
            hidden = 0.0 < lows[i] - highs[j] <= config.overhang_gap_m
            if j == i or not (meets or hidden):
                continue
            tops = parts[j][heights[parts[j]] >= highs[j] - config.level_tolerance_m]
            reach = config.join_gap_m if meets else 0.0
            if distance_to_rectangle(uv(tops), footprint).min() <= reach:
                owner[root(j)] = root(i)
    groups: dict[int, list[np.ndarray]] = {}
    for i, pixels in enumerate(parts):
        groups.setdefault(root(i), []).append(pixels)
    return [np.concatenate(members) for members in groups.values()]

